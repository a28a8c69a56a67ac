"""REINFORCE, the policy-based agent: returns-to-go."""

from __future__ import annotations

import numpy as np

__all__ = ["discounted_returns"]


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """Returns-to-go G_t = r_t + γ·G_{t+1} (G after the last step is 0), one per step.

    rewards: (T,) rewards of one episode. Returns a new float64 array of shape (T,).
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    returns = np.zeros_like(rewards)
    g = 0.0
    for t in range(len(rewards) - 1, -1, -1):  # sweep backwards through the episode
        g = rewards[t] + gamma * g
        returns[t] = g
    return returns
