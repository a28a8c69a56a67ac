"""Small, seeded networks the deep-RL checks hand to student code.

They check their inputs and say what is wrong (a swapped ``critic(action, obs)`` call gets a
message, not a matrix-multiplication error), and the critic returns ``(B, 1)`` on purpose so
that the ``[B, 1] − [B]`` broadcasting bug shows. Module-level classes, so they pickle for the
grader's remote calls.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

__all__ = ["CheckActor", "CheckCritic", "CheckMLP", "CheckQNet"]


def _init(module: nn.Module, seed: int) -> None:
    gen = torch.Generator().manual_seed(int(seed))
    with torch.no_grad():
        for p in module.parameters():
            p.copy_(torch.randn(p.shape, generator=gen, dtype=p.dtype) * 0.6)


def _check_batch(name: str, x: Tensor, width: int, what: str) -> None:
    if not isinstance(x, Tensor):
        raise TypeError(f"{name} expects a torch tensor for {what}, got {type(x).__name__}")
    if x.ndim != 2 or x.shape[1] != width:
        raise ValueError(f"{name} expects {what} of shape (B, {width}), got {tuple(x.shape)}")


class CheckMLP(nn.Module):
    """A two-layer network ``n_in → 4 → n_out`` (the soft-update check's online/target pair)."""

    def __init__(self, n_in: int = 3, n_out: int = 2, seed: int = 0) -> None:
        super().__init__()
        self.body = nn.Sequential(nn.Linear(n_in, 4), nn.Tanh(), nn.Linear(4, n_out))
        _init(self, seed)

    def forward(self, x: Tensor) -> Tensor:
        return self.body(x)


class CheckQNet(CheckMLP):
    """A critic Q(S, ·): obs (B, n_obs) → (B, n_actions), for the DQN learning-step check.

    Its parameters may hold a gradient left over from an earlier learning step (as an agent's
    do); unlike a plain module's, that ``.grad`` survives pickling, so the student's kernel
    receives it too and a missing ``optimizer.zero_grad()`` shows.
    """

    def __init__(self, n_obs: int = 3, n_actions: int = 2, seed: int = 0) -> None:
        super().__init__(n_obs, n_actions, seed)
        self.n_obs = n_obs

    def forward(self, obs: Tensor) -> Tensor:
        _check_batch("q_network(obs)", obs, self.n_obs, "obs")
        return self.body(obs)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_stale_grads"] = [
            None if p.grad is None else p.grad.clone() for p in self.parameters()
        ]
        return state

    def __setstate__(self, state: dict) -> None:
        stale = state.pop("_stale_grads", None)
        super().__setstate__(state)
        for p, g in zip(self.parameters(), stale or [], strict=False):
            p.grad = g


class CheckActor(nn.Module):
    """Deterministic actor π(S): obs (B, n_obs) → action (B, n_act) in [−2, 2]."""

    def __init__(self, n_obs: int = 3, n_act: int = 1, seed: int = 0) -> None:
        super().__init__()
        self.n_obs, self.n_act = n_obs, n_act
        self.hidden = nn.Linear(n_obs, 5)
        self.out = nn.Linear(5, n_act)
        _init(self, seed)

    def forward(self, obs: Tensor) -> Tensor:
        _check_batch("actor(obs)", obs, self.n_obs, "obs")
        return 2.0 * torch.tanh(self.out(torch.tanh(self.hidden(obs))))


class CheckCritic(nn.Module):
    """Critic Q(S, A): ``critic(obs, action)`` with obs (B, n_obs), action (B, n_act) → (B, 1)."""

    def __init__(self, n_obs: int = 3, n_act: int = 1, seed: int = 0) -> None:
        super().__init__()
        self.n_obs, self.n_act = n_obs, n_act
        self.hidden = nn.Linear(n_obs + n_act, 6)
        self.out = nn.Linear(6, 1)
        _init(self, seed)

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        if isinstance(obs, Tensor) and isinstance(action, Tensor):
            swapped = (
                obs.ndim == 2
                and action.ndim == 2
                and obs.shape[1] == self.n_act
                and action.shape[1] == self.n_obs
                and self.n_obs != self.n_act
            )
            if swapped:
                raise ValueError(
                    f"critic(obs, action) expects obs (B, {self.n_obs}) then action "
                    f"(B, {self.n_act}); got {tuple(obs.shape)} and {tuple(action.shape)} — "
                    "are the arguments swapped?"
                )
        _check_batch("critic(obs, action)", obs, self.n_obs, "obs")
        _check_batch("critic(obs, action)", action, self.n_act, "action")
        if obs.shape[0] != action.shape[0]:
            raise ValueError(
                f"critic(obs, action) got {obs.shape[0]} observations but {action.shape[0]} actions"
            )
        h = torch.tanh(self.hidden(torch.cat([obs, action], dim=1)))
        return self.out(h)  # (B, 1), as a network ending in nn.Linear(..., 1) returns
