"""Tabular temporal-difference learning: Q-learning (off-policy) and SARSA (on-policy)."""

from __future__ import annotations

import numpy as np

__all__ = ["q_learning_update", "sarsa_update"]


def q_learning_update(
    Q: np.ndarray,
    s: int,
    a: int,
    r: float,
    s_next: int,
    terminated: bool,
    alpha: float,
    gamma: float,
) -> None:
    """Off-policy TD update of ``Q[s, a]`` in place, towards r + γ·max_a' Q[s', a'].

    A terminal next state has no future value, so the target is r alone there.
    """
    future = 0.0 if terminated else np.max(Q[s_next])  # no bootstrap from a terminal state
    td_target = r + gamma * future
    Q[s, a] += alpha * (td_target - Q[s, a])


def sarsa_update(
    Q: np.ndarray,
    s: int,
    a: int,
    r: float,
    s_next: int,
    a_next: int,
    terminated: bool,
    alpha: float,
    gamma: float,
) -> None:
    """On-policy TD update of ``Q[s, a]`` in place, towards r + γ·Q[s', a'] for the action a'
    the policy actually takes next."""
    future = 0.0 if terminated else Q[s_next, a_next]  # no bootstrap from a terminal state
    td_target = r + gamma * future
    Q[s, a] += alpha * (td_target - Q[s, a])
