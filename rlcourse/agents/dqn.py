"""Deep Q-network (lecture 4.4): targets (eq. 4.2) and loss (eq. 4.3)."""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["dqn_targets", "dqn_loss"]


def dqn_targets(
    rewards: Tensor, next_q_target: Tensor, terminated: Tensor, gamma: float
) -> Tensor:
    """Eq. 4.2: y = R + γ·max_a' Q_t(S', a'), or y = R when S' is terminal.

    Parameters
    ----------
    rewards : Tensor, shape (B,)
    next_q_target : Tensor, shape (B, n_actions)
        The *target* critic's values Q_t(S', ·).
    terminated : Tensor, shape (B,), bool or 0/1
        True where S' is a terminal state. A time-limit truncation is not terminal and
        still bootstraps.
    gamma : float
        Discount factor γ.

    Returns
    -------
    Tensor, shape (B,)
    """
    not_done = 1.0 - terminated.to(rewards.dtype)
    best_next = next_q_target.max(dim=1).values  # max_a' Q_t(S', a'), shape (B,)
    return rewards + gamma * not_done * best_next  # eq. 4.2


def dqn_loss(q_values: Tensor, actions: Tensor, targets: Tensor) -> Tensor:
    """Eq. 4.3: L = (1/M) Σ (y_i − Q(S_i, A_i))², for the actions actually taken.

    q_values: (B, n_actions) from the online critic; actions: (B,) int64; targets: (B,).
    """
    q_taken = q_values.gather(1, actions.long().unsqueeze(1)).squeeze(1)  # Q(S_i, A_i), (B,)
    return ((targets - q_taken) ** 2).mean()  # eq. 4.3
