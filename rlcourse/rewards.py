"""Reward design (lecture 4.1.7): a continuous quadratic-regulator reward plus discrete terms."""

from __future__ import annotations

__all__ = ["quadratic_reward", "shaped_reward"]


def quadratic_reward(error: float, action: float, q: float, r: float) -> float:
    """Continuous QR reward ``-(q·e² + r·u²)``; its highest value, 0, means no error and no effort.

    Parameters
    ----------
    error : float
        Tracking error e.
    action : float
        Control effort u.
    q, r : float
        Non-negative weights on the squared error and the squared effort.
    """
    return -(q * error**2 + r * action**2)  # -(q e² + r u²)


def shaped_reward(
    error: float, action: float, violated: bool, q: float, r: float, penalty: float
) -> float:
    """QR reward plus a discrete penalty: ``-(q·e² + r·u²) - penalty`` when ``violated``."""
    reward = quadratic_reward(error, action, q, r)
    if violated:
        reward -= penalty  # discontinuous term: a negative reward for breaking a constraint
    return reward
