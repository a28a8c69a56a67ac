"""The robot vacuum's stochastic policy (lecture 4.1.4)."""

from __future__ import annotations

import numpy as np

__all__ = ["vacuum_policy"]


def vacuum_policy(rng: np.random.Generator, p_forward: float, max_turn: float) -> tuple[str, float]:
    """Move forward with probability p, else rotate by an angle drawn uniformly in [−r, r].

    Returns ``("forward", 0.0)`` or ``("rotate", angle)``, angle in radians.
    """
    if rng.random() < p_forward:
        return ("forward", 0.0)
    return ("rotate", float(rng.uniform(-max_turn, max_turn)))
