"""What every agent offers the training loop (``rlcourse.training.train``) and ``simulate``.

An agent is trained by stepping an environment and handing each transition to ``observe``;
it decides when to learn (every step for DQN and DDPG, at the end of an episode for
REINFORCE). Actions are in the environment's own format (an ``int`` for ``Discrete``, a float32
array of the action shape for ``Box``).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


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
