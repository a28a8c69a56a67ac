"""What every agent offers the training loop (``rlcourse.training.train``) and ``simulate``.

An agent is trained by stepping an environment and handing each transition to ``observe``;
it decides when to learn (every step for DQN and DDPG, at the end of an episode for
REINFORCE). Actions are in the environment's own format (an ``int`` for ``Discrete``, a float32
array of the action shape for ``Box``).

Besides the ``Agent`` protocol this module holds what the concrete agents share:

- ``BaseAgent``: keeps the spaces, the seed and the numpy ``rng``; gives default
  ``begin_episode``/``end_episode``/``q0``, ``save`` (via ``rlcourse.checkpoint``) and ``seed``.
- ``PolicyNetwork``: what ``policy_network()`` returns so that ``rlcourse.deploy`` can export a
  greedy DQN critic or a DDPG actor to numpy.
- ``describe_space`` / ``space_from_description``: spaces as plain data, stored in checkpoints.

State-dict convention (checkpoints rely on it): ``state_dict()`` returns plain data (tensors,
numbers, strings, lists, dicts); an experience buffer goes under the key ``"buffer"`` (so a
checkpoint can leave it out to stay small); ``load_state_dict`` accepts a state without it.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from torch import nn

__all__ = [
    "Agent",
    "BaseAgent",
    "PolicyNetwork",
    "describe_space",
    "space_from_description",
]


@runtime_checkable
class Agent(Protocol):
    """The interface ``train`` and ``simulate`` rely on."""

    def act(self, obs: np.ndarray, explore: bool = True) -> Any:
        """The action for ``obs``: exploring (ε-greedy, noise) when ``explore``, else greedy."""

    def observe(
        self,
        obs: np.ndarray,
        action: Any,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
    ) -> dict[str, float]:
        """Store one transition and learn from it if it is time; returns logged values
        (e.g. ``{"loss": ...}``), possibly empty."""

    def begin_episode(self) -> None:
        """Called before each episode (resets noise processes, episode buffers)."""

    def end_episode(self) -> dict[str, float]:
        """Called after each episode; an on-policy agent learns here. Returns logged values."""

    def q0(self, obs: np.ndarray) -> float:
        """The critic's estimate of the value of ``obs`` (MATLAB's "Episode Q0"), or NaN."""

    def save(self, path: str) -> None:
        """Write a checkpoint that ``load`` restores exactly."""

    def seed(self, seed: int) -> None:
        """Restart the agent's own random stream (exploration, sampling) from ``seed``."""

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: weights, optimiser, ε/noise, rng, buffer."""

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what ``state_dict`` returned."""


@dataclasses.dataclass
class PolicyNetwork:
    """A policy as one ``nn.Sequential`` of ``Linear``, ``ReLU``, ``Tanh`` and
    ``rlcourse.agents.networks.ScalingLayer`` modules (nested ``Sequential`` allowed).

    ``kind="greedy"``: the network maps obs (B, n_obs) to Q values (B, n_actions) and the action
    is their argmax (DQN). ``kind="deterministic"``: it maps obs to the action (B, *action_shape)
    itself (DDPG's actor, with tanh and the scaling to the action bounds inside).
    """

    network: nn.Sequential
    kind: Literal["greedy", "deterministic"]


class BaseAgent:
    """Shared plumbing of the course's agents (not needed to satisfy ``Agent``)."""

    config: Any

    def __init__(self, observation_space: gym.Space, action_space: gym.Space, *, seed: int = 0):
        self.observation_space = observation_space
        self.action_space = action_space
        self.seed_value = int(seed)
        self.rng = np.random.default_rng(seed)

    def seed(self, seed: int) -> None:
        """Restart the agent's own random stream from ``seed`` (network weights unchanged)."""
        self.seed_value = int(seed)
        self.rng = np.random.default_rng(seed)

    def begin_episode(self) -> None:
        """Nothing to reset by default."""

    def end_episode(self) -> dict[str, float]:
        """Nothing to learn at the end of an episode by default."""
        return {}

    def q0(self, obs: np.ndarray) -> float:
        """No critic by default: NaN."""
        return float("nan")

    def save(self, path: str, task: str | None = None) -> None:
        """Write a checkpoint with ``rlcourse.checkpoint.save``."""
        from rlcourse import checkpoint

        checkpoint.save(self, path, task=task)

    def _rng_state(self) -> dict[str, Any]:
        return {"seed": self.seed_value, "rng": self.rng.bit_generator.state}

    def _load_rng_state(self, state: dict[str, Any]) -> None:
        self.seed_value = int(state["seed"])
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]


def describe_space(space: gym.Space) -> dict[str, Any]:
    """A ``Box`` or ``Discrete`` space as plain data (for checkpoints)."""
    if isinstance(space, gym.spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, gym.spaces.Box):
        return {
            "type": "Box",
            "low": space.low.tolist(),
            "high": space.high.tolist(),
            "shape": list(space.shape),
            "dtype": str(space.dtype),
        }
    raise TypeError(f"cannot store a {type(space).__name__} space: only Box and Discrete")


def space_from_description(desc: dict[str, Any]) -> gym.Space:
    """Rebuild a space written by ``describe_space``."""
    if desc["type"] == "Discrete":
        return gym.spaces.Discrete(int(desc["n"]), start=int(desc["start"]))
    if desc["type"] == "Box":
        dtype = np.dtype(desc["dtype"])
        low = np.asarray(desc["low"], dtype=dtype).reshape(desc["shape"])
        high = np.asarray(desc["high"], dtype=dtype).reshape(desc["shape"])
        return gym.spaces.Box(low, high, dtype=dtype)
    raise ValueError(f"unknown space type {desc['type']!r}")
