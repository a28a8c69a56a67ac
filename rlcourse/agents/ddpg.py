"""Deep Deterministic Policy Gradient (lecture 4.5): targets (eq. 4.6), critic loss (eq. 4.7)
and actor loss (eq. 4.8)."""

from __future__ import annotations

import torch
from torch import Tensor, nn

__all__ = ["ddpg_targets", "critic_loss", "actor_loss"]


def ddpg_targets(
    rewards: Tensor,
    next_obs: Tensor,
    terminated: Tensor,
    gamma: float,
    actor_target: nn.Module,
    critic_target: nn.Module,
) -> Tensor:
    """Eq. 4.6: y = R + γ·Q_t(S', π_t(S')), or y = R when S' is terminal; no gradient.

    rewards (B,), next_obs (B, n_obs), terminated (B,) bool or 0/1. Both networks are the
    *target* copies. ``critic_target(obs, action)`` returns (B, 1); the result is (B,).
    """
    with torch.no_grad():
        next_actions = actor_target(next_obs)  # π_t(S')
        next_q = critic_target(next_obs, next_actions).squeeze(-1)  # Q_t(S', π_t(S')), (B,)
        not_done = 1.0 - terminated.to(rewards.dtype)
        return rewards + gamma * not_done * next_q  # eq. 4.6


def critic_loss(critic: nn.Module, obs: Tensor, actions: Tensor, targets: Tensor) -> Tensor:
    """Eq. 4.7: L = (1/M) Σ (y_i − Q(S_i, A_i))². obs (B, n_obs), actions (B, n_act), targets (B,)."""
    q = critic(obs, actions).squeeze(-1)  # (B, 1) -> (B,): else y - q broadcasts to (B, B)
    return ((targets - q) ** 2).mean()  # eq. 4.7


def actor_loss(actor: nn.Module, critic: nn.Module, obs: Tensor) -> Tensor:
    """Eq. 4.8 as a loss: −(1/M) Σ Q(S_i, π(S_i)).

    Minimising it moves θ along (1/M) Σ ∇_A Q(S_i, A)·∇_θ π(S_i), the sampled policy gradient.
    """
    return -critic(obs, actor(obs)).mean()  # eq. 4.8
