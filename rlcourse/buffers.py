"""The circular experience buffer of DQN and DDPG (lecture 4.4.1 and 4.5.3).

A preallocated numpy ring buffer: ``add`` copies one transition into slot ``pos`` and moves
``pos`` on; once ``capacity`` transitions are stored (``full``), the oldest is overwritten.
``sample`` draws a mini-batch uniformly *with replacement*, as MATLAB's ExperienceBuffer does,
from an explicit ``np.random.Generator`` so that training is reproducible.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch
from torch import Tensor

__all__ = ["ReplayBatch", "ReplayBuffer"]


class ReplayBatch(NamedTuple):
    """A mini-batch of M transitions (S_i, A_i, R_i, S'_i, terminal_i) as torch tensors."""

    obs: Tensor
    """(M, *obs_shape) float32: S_i."""
    actions: Tensor
    """(M, *action_shape) float32 for continuous actions, (M,) int64 for discrete ones: A_i."""
    rewards: Tensor
    """(M,) float32: R_i."""
    next_obs: Tensor
    """(M, *obs_shape) float32: S'_i."""
    terminated: Tensor
    """(M,) float32, 1.0 where S'_i is terminal (a time-limit truncation is *not* terminal)."""


class ReplayBuffer:
    """Circular buffer of the last ``capacity`` transitions.

    Parameters
    ----------
    capacity : int
        Number of transitions kept (MATLAB's ExperienceBufferLength).
    obs_shape : tuple of int
        Shape of one observation, e.g. ``(3,)``.
    action_shape : tuple of int
        Shape of one action: ``()`` for a discrete action index, ``(1,)`` for one torque.
    action_dtype : numpy dtype
        ``np.int64`` for discrete actions, ``np.float32`` (default) for continuous ones.
    """

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        action_shape: tuple[int, ...] = (),
        action_dtype: type | np.dtype = np.float32,
    ) -> None:
        if int(capacity) < 1:
            raise ValueError(f"capacity must be a positive integer, got {capacity}")
        self.capacity = int(capacity)
        self.obs_shape = tuple(obs_shape)
        self.action_shape = tuple(action_shape)
        self.action_dtype = np.dtype(action_dtype)
        self.obs = np.zeros((self.capacity, *self.obs_shape), dtype=np.float32)
        self.next_obs = np.zeros((self.capacity, *self.obs_shape), dtype=np.float32)
        self.actions = np.zeros((self.capacity, *self.action_shape), dtype=self.action_dtype)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.terminated = np.zeros(self.capacity, dtype=np.float32)
        self.pos = 0  # the slot the next transition goes into
        self.full = False  # True once every slot holds a transition

    def __len__(self) -> int:
        return self.capacity if self.full else self.pos

    def add(
        self,
        obs: np.ndarray,
        action: Any,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        """Copy one transition into the buffer, overwriting the oldest one when full."""
        self.obs[self.pos] = np.asarray(obs, dtype=np.float32).reshape(self.obs_shape)
        self.next_obs[self.pos] = np.asarray(next_obs, dtype=np.float32).reshape(self.obs_shape)
        self.actions[self.pos] = np.asarray(action, dtype=self.action_dtype).reshape(
            self.action_shape
        )
        self.rewards[self.pos] = reward
        self.terminated[self.pos] = float(terminated)
        self.pos = (self.pos + 1) % self.capacity
        self.full = self.full or self.pos == 0

    def sample(self, batch_size: int, rng: np.random.Generator) -> ReplayBatch:
        """A mini-batch of ``batch_size`` transitions drawn uniformly with replacement."""
        if len(self) == 0:
            raise ValueError("cannot sample from an empty replay buffer: add transitions first")
        idx = rng.integers(0, len(self), size=batch_size)
        actions = torch.from_numpy(self.actions[idx])
        return ReplayBatch(
            obs=torch.from_numpy(self.obs[idx]),
            actions=actions if self.action_dtype.kind in "iu" else actions.float(),
            rewards=torch.from_numpy(self.rewards[idx]),
            next_obs=torch.from_numpy(self.next_obs[idx]),
            terminated=torch.from_numpy(self.terminated[idx]),
        )

    def state_dict(self) -> dict[str, Any]:
        """The stored transitions (only the filled part) and the write position."""
        n = len(self)
        return {
            "capacity": self.capacity,
            "pos": self.pos,
            "full": self.full,
            "obs": torch.from_numpy(self.obs[:n].copy()),
            "actions": torch.from_numpy(self.actions[:n].copy()),
            "rewards": torch.from_numpy(self.rewards[:n].copy()),
            "next_obs": torch.from_numpy(self.next_obs[:n].copy()),
            "terminated": torch.from_numpy(self.terminated[:n].copy()),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what ``state_dict`` returned (the capacity must match)."""
        if int(state["capacity"]) != self.capacity:
            raise ValueError(
                f"replay buffer capacity {state['capacity']} does not match {self.capacity}"
            )
        n = state["obs"].shape[0]
        for name in ("obs", "actions", "rewards", "next_obs", "terminated"):
            getattr(self, name)[:n] = state[name].numpy()
        self.pos, self.full = int(state["pos"]), bool(state["full"])
