"""Deep Deterministic Policy Gradient (lecture 4.5): targets (eq. 4.6), critic loss (eq. 4.7),
actor loss (eq. 4.8), soft target updates (eq. 4.9, 4.10), and the agent built from them.

The three exercise functions come first; ``DDPGAgent`` below calls them (or a student's
versions passed as ``td_target_fn=``, ``critic_loss_fn=``, ``actor_loss_fn=``,
``soft_update_fn=``, ``noise_step_fn=``), so every update reads against its equation.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from rlcourse.agents.networks import soft_update
from rlcourse.exploration import GaussianNoise, OrnsteinUhlenbeckNoise, ou_noise_step

__all__ = [
    "ddpg_targets",
    "critic_loss",
    "actor_loss",
    "DDPGConfig",
    "DDPG_PRESETS",
    "Actor",
    "Critic",
    "DDPGAgent",
]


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
    """Eq. 4.7: L = (1/M) Σ (y_i − Q(S_i, A_i))².

    obs (B, n_obs), actions (B, n_act), targets (B,).
    """
    q = critic(obs, actions).squeeze(-1)  # (B, 1) -> (B,): else y - q broadcasts to (B, B)
    return ((targets - q) ** 2).mean()  # eq. 4.7


def actor_loss(actor: nn.Module, critic: nn.Module, obs: Tensor) -> Tensor:
    """Eq. 4.8 as a loss: −(1/M) Σ Q(S_i, π(S_i)).

    Minimising it moves θ along (1/M) Σ ∇_A Q(S_i, A)·∇_θ π(S_i), the sampled policy gradient.
    """
    return -critic(obs, actor(obs)).mean()  # eq. 4.8


@dataclass
class DDPGConfig:
    """DDPG hyperparameters. Defaults are the fast swing-up settings (preset "pendulum")."""

    actor_hidden: tuple[int, ...] = (64, 64)
    """Widths of the actor's hidden ReLU layers (MATLAB swing-up: 400, 300)."""
    critic_hidden: tuple[int, ...] = (64, 64)
    """Widths of the critic's hidden ReLU layers; the action joins the observation at the input."""
    actor_lr: float = 1e-3
    """Adam learning rate of the actor (MATLAB: 1e-4). Usual range 1e-4 to 3e-3."""
    critic_lr: float = 1e-3
    """Adam learning rate of the critic (MATLAB: 1e-3)."""
    weight_decay: float = 0.0
    """L2 regularisation factor of both optimisers (MATLAB's default: 1e-4)."""
    grad_clip: float | None = None
    """Clip each network's gradient L2 norm to this (MATLAB's GradientThreshold 1); None: off."""
    gamma: float = 0.99
    """Discount factor γ of eq. 4.6."""
    tau: float = 5e-3
    """Smoothing factor τ of the soft target updates, eq. 4.9-4.10 (MATLAB: 1e-3)."""
    buffer_size: int = 100_000
    """Capacity of the circular experience buffer (MATLAB: 1e6)."""
    batch_size: int = 256
    """Mini-batch size M (MATLAB: 128 swing-up, 64 ACC)."""
    learning_starts: int = 1_000
    """Warm-up: uniformly random actions and no learning for this many steps (MATLAB: 0)."""
    gradient_steps: int = 1
    """Gradient updates (critic, actor, targets) per environment step (MATLAB: 1)."""
    noise: str = "gaussian"
    """Exploration noise model: "gaussian" or "ou" (Ornstein-Uhlenbeck, MATLAB's default)."""
    noise_std: float = 0.3
    """Standard deviation σ of the noise, in action units (MATLAB: 0.6)."""
    noise_std_min: float = 0.0
    """Floor of σ after decay."""
    noise_std_decay: float = 0.0
    """Per-step decay rate: σ ← max(σ·(1 − decay), σ_min) (MATLAB: 1e-5)."""
    ou_theta: float = 0.15
    """Mean-attraction constant of the OU process."""
    sample_time: float = 0.05
    """Sample time dt of the OU process, the environment's step (s)."""
    obs_scale: tuple[float, ...] | None = None
    """Observations are multiplied by this inside both networks (None: 1); e.g. 1/8 for θ̇."""
    reward_scale: float = 1.0
    """Rewards are multiplied by this before eq. 4.6; q0() divides it out again."""

    def __post_init__(self) -> None:
        if self.noise not in ("gaussian", "ou"):
            raise ValueError(f'noise must be "gaussian" or "ou", got {self.noise!r}')
        if self.batch_size < 1 or self.buffer_size < self.batch_size:
            raise ValueError("need 1 <= batch_size <= buffer_size")
        if not 0.0 < self.tau <= 1.0 or not 0.0 <= self.gamma <= 1.0:
            raise ValueError("need 0 < tau <= 1 and 0 <= gamma <= 1")
        self.actor_hidden, self.critic_hidden = tuple(self.actor_hidden), tuple(self.critic_hidden)
        if self.obs_scale is not None:
            self.obs_scale = tuple(float(v) for v in self.obs_scale)


_MATLAB = dict(  # fmt: skip
    actor_lr=1e-4,
    critic_lr=1e-3,
    weight_decay=1e-4,
    grad_clip=1.0,
    tau=1e-3,
    buffer_size=1_000_000,
    learning_starts=0,
    noise="ou",
    noise_std=0.6,
    noise_std_decay=1e-5,
)
DDPG_PRESETS: dict[str, DDPGConfig] = {
    "pendulum": DDPGConfig(obs_scale=(1.0, 1.0, 1 / 8)),
    "pendulum-matlab": DDPGConfig(
        actor_hidden=(400, 300), critic_hidden=(400, 300), batch_size=128, **_MATLAB
    ),
    "acc": DDPGConfig(sample_time=0.1, obs_scale=(0.1, 0.02, 1 / 30)),
    "acc-matlab": DDPGConfig(
        actor_hidden=(48, 48, 48),
        critic_hidden=(48, 48, 48),
        batch_size=64,
        sample_time=0.1,
        **_MATLAB,
    ),
}


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers += [nn.Linear(sizes[i], sizes[i + 1]), nn.ReLU()]
    return nn.Sequential(*layers[:-1])  # no ReLU after the output layer


class Actor(nn.Module):
    """π(S; θ): obs (B, n_obs) → action (B, n_act) = tanh(·)·scale + bias, inside [low, high]."""

    def __init__(
        self,
        n_obs: int,
        low: np.ndarray,
        high: np.ndarray,
        hidden: tuple[int, ...],
        obs_scale: np.ndarray,
    ) -> None:
        super().__init__()
        self.net = _mlp([n_obs, *hidden, len(low)])
        self.register_buffer("obs_scale", torch.as_tensor(obs_scale, dtype=torch.float32))
        # asymmetric bounds, e.g. ACC [-3, 2]: scale 2.5, bias -0.5 (MATLAB's scalingLayer)
        self.register_buffer("action_scale", torch.as_tensor((high - low) / 2, dtype=torch.float32))
        self.register_buffer("action_bias", torch.as_tensor((high + low) / 2, dtype=torch.float32))

    def forward(self, obs: Tensor) -> Tensor:
        return torch.tanh(self.net(obs * self.obs_scale)) * self.action_scale + self.action_bias


class Critic(nn.Module):
    """Q(S, A; φ): obs (B, n_obs), action (B, n_act) → (B, 1), the action rescaled to [-1, 1]."""

    def __init__(
        self,
        n_obs: int,
        low: np.ndarray,
        high: np.ndarray,
        hidden: tuple[int, ...],
        obs_scale: np.ndarray,
    ) -> None:
        super().__init__()
        self.net = _mlp([n_obs + len(low), *hidden, 1])
        self.register_buffer("obs_scale", torch.as_tensor(obs_scale, dtype=torch.float32))
        self.register_buffer("action_scale", torch.as_tensor((high - low) / 2, dtype=torch.float32))
        self.register_buffer("action_bias", torch.as_tensor((high + low) / 2, dtype=torch.float32))

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        a = (action - self.action_bias) / self.action_scale
        return self.net(torch.cat([obs * self.obs_scale, a], dim=-1))


class _ReplayBuffer:
    """Circular experience buffer (stand-in until rlcourse.buffers exists)."""

    def __init__(self, capacity: int, n_obs: int, n_act: int) -> None:
        self.capacity, self.pos, self.full = capacity, 0, False
        self.obs = np.zeros((capacity, n_obs), np.float32)
        self.next_obs = np.zeros((capacity, n_obs), np.float32)
        self.actions = np.zeros((capacity, n_act), np.float32)
        self.rewards = np.zeros(capacity, np.float32)
        self.terminated = np.zeros(capacity, np.float32)

    def __len__(self) -> int:
        return self.capacity if self.full else self.pos

    def add(self, obs, action, reward, next_obs, terminated) -> None:  # noqa: ANN001
        i = self.pos
        self.obs[i], self.actions[i], self.rewards[i] = obs, action, reward
        self.next_obs[i], self.terminated[i] = next_obs, terminated
        self.pos = (self.pos + 1) % self.capacity
        self.full = self.full or self.pos == 0

    def sample(self, batch_size: int, rng: np.random.Generator) -> tuple[Tensor, ...]:
        idx = rng.integers(len(self), size=batch_size)  # uniform, with replacement (MATLAB)
        return tuple(
            torch.from_numpy(a[idx])
            for a in (self.obs, self.actions, self.rewards, self.next_obs, self.terminated)
        )

    def state_dict(self) -> dict[str, Any]:
        n = len(self)
        return {
            "pos": self.pos,
            "full": self.full,
            "obs": self.obs[:n].copy(),
            "actions": self.actions[:n].copy(),
            "rewards": self.rewards[:n].copy(),
            "next_obs": self.next_obs[:n].copy(),
            "terminated": self.terminated[:n].copy(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        n = len(state["rewards"])
        for k in ("obs", "actions", "rewards", "next_obs", "terminated"):
            getattr(self, k)[:n] = state[k]
        self.pos, self.full = int(state["pos"]), bool(state["full"])


class DDPGAgent:
    """DDPG (lecture 4.5): actor π(S;θ), critic Q(S,A;φ), their target copies and a buffer.

    Parameters
    ----------
    observation_space, action_space : gymnasium.spaces.Box
        Flat Box spaces; the action bounds may be asymmetric (ACC: [-3, 2]).
    config : DDPGConfig, optional
        Hyperparameters (see ``DDPG_PRESETS``); default ``DDPGConfig()``.
    seed : int
        Seeds network initialisation, noise and mini-batch sampling: same seed, same run.
    td_target_fn, critic_loss_fn, actor_loss_fn, soft_update_fn, noise_step_fn : callable
        Replace ``ddpg_targets`` (eq. 4.6), ``critic_loss`` (4.7), ``actor_loss`` (4.8),
        ``soft_update`` (4.9, 4.10) and ``ou_noise_step`` with versions of the same signature.
    """

    def __init__(
        self,
        observation_space: gym.spaces.Box,
        action_space: gym.spaces.Box,
        config: DDPGConfig | None = None,
        *,
        seed: int = 0,
        td_target_fn: Callable[..., Tensor] = ddpg_targets,
        critic_loss_fn: Callable[..., Tensor] = critic_loss,
        actor_loss_fn: Callable[..., Tensor] = actor_loss,
        soft_update_fn: Callable[..., None] = soft_update,
        noise_step_fn: Callable[..., np.ndarray] = ou_noise_step,
    ) -> None:
        if not isinstance(action_space, gym.spaces.Box) or len(action_space.shape) != 1:
            raise TypeError(f"DDPG needs a flat Box action space, got {action_space}")
        if not isinstance(observation_space, gym.spaces.Box) or len(observation_space.shape) != 1:
            raise TypeError(f"DDPG needs a flat Box observation space, got {observation_space}")
        self.config = cfg = copy.deepcopy(config) if config is not None else DDPGConfig()
        self.observation_space, self.action_space, self.seed = observation_space, action_space, seed
        self.td_target_fn, self.critic_loss_fn, self.actor_loss_fn = (
            td_target_fn,
            critic_loss_fn,
            actor_loss_fn,
        )
        self.soft_update_fn = soft_update_fn
        n_obs, n_act = observation_space.shape[0], action_space.shape[0]
        self.low = action_space.low.astype(np.float64)
        self.high = action_space.high.astype(np.float64)
        if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high))):
            raise ValueError("DDPG needs finite action bounds to scale its tanh output")
        obs_scale = np.ones(n_obs) if cfg.obs_scale is None else np.asarray(cfg.obs_scale)
        if obs_scale.shape != (n_obs,):
            raise ValueError(f"obs_scale has {obs_scale.size} entries, expected {n_obs}")
        with torch.random.fork_rng():  # seeded initialisation, global torch RNG untouched
            torch.manual_seed(seed)
            self.actor = Actor(n_obs, self.low, self.high, cfg.actor_hidden, obs_scale)
            self.critic = Critic(n_obs, self.low, self.high, cfg.critic_hidden, obs_scale)
        self.actor_target = copy.deepcopy(self.actor)  # θ_t = θ
        self.critic_target = copy.deepcopy(self.critic)  # φ_t = φ
        self.actor_optimizer = torch.optim.Adam(
            self.actor.parameters(), lr=cfg.actor_lr, weight_decay=cfg.weight_decay
        )
        self.critic_optimizer = torch.optim.Adam(
            self.critic.parameters(), lr=cfg.critic_lr, weight_decay=cfg.weight_decay
        )
        self.rng = np.random.default_rng(seed)
        self.buffer = _ReplayBuffer(cfg.buffer_size, n_obs, n_act)
        if cfg.noise == "ou":
            self.noise: OrnsteinUhlenbeckNoise | GaussianNoise = OrnsteinUhlenbeckNoise(
                n_act,
                cfg.noise_std,
                theta=cfg.ou_theta,
                dt=cfg.sample_time,
                sigma_min=cfg.noise_std_min,
                sigma_decay=cfg.noise_std_decay,
                rng=self.rng,
                step_fn=noise_step_fn,
            )
        else:
            self.noise = GaussianNoise(
                n_act,
                cfg.noise_std,
                sigma_min=cfg.noise_std_min,
                sigma_decay=cfg.noise_std_decay,
                rng=self.rng,
            )
        self.total_steps = 0  # environment steps observed
        self.updates = 0  # gradient steps taken

    # -- acting ---------------------------------------------------------------------------
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """A = π(S; θ) + N clipped to the bounds when exploring, else π(S; θ). float32 (n_act,)."""
        if explore and self.total_steps < self.config.learning_starts:
            return self.rng.uniform(self.low, self.high).astype(np.float32)  # warm-up
        with torch.no_grad():
            a = self.actor(torch.as_tensor(obs, dtype=torch.float32).reshape(1, -1))[0].numpy()
        if explore:
            a = a + self.noise()  # A = π(S; θ) + N
        return np.clip(a, self.low, self.high).astype(np.float32)

    def q0(self, obs: np.ndarray) -> float:
        """Q(S, π(S)) for ``obs`` in reward units (MATLAB's "Episode Q0")."""
        with torch.no_grad():
            s = torch.as_tensor(obs, dtype=torch.float32).reshape(1, -1)
            return float(self.critic(s, self.actor(s))) / self.config.reward_scale

    def begin_episode(self) -> None:
        """Restart the noise process at its mean (σ keeps decaying across episodes)."""
        self.noise.reset()

    def end_episode(self) -> dict[str, float]:
        """DDPG learns every step, not at episode ends."""
        return {}

    # -- learning -------------------------------------------------------------------------
    def observe(
        self,
        obs: np.ndarray,
        action: Any,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
    ) -> dict[str, float]:
        """Store (S, A, R, S', terminated) and take ``gradient_steps`` updates once warmed up.

        Only ``terminated`` stops bootstrapping; a truncated (time-limit) S' still bootstraps.
        """
        self.buffer.add(obs, action, reward, next_obs, terminated)
        self.total_steps += 1
        cfg = self.config
        if self.total_steps < cfg.learning_starts or len(self.buffer) < cfg.batch_size:
            return {}
        logs: dict[str, float] = {}
        for _ in range(cfg.gradient_steps):
            logs = self.update()
        return logs

    def update(self) -> dict[str, float]:
        """One DDPG update on a uniformly sampled mini-batch (lecture steps 4-8)."""
        cfg = self.config
        obs, actions, rewards, next_obs, terminated = self.buffer.sample(cfg.batch_size, self.rng)
        y = self.td_target_fn(
            rewards * cfg.reward_scale,
            next_obs,
            terminated,
            cfg.gamma,
            self.actor_target,
            self.critic_target,
        )  # eq. 4.6
        loss_q = self.critic_loss_fn(self.critic, obs, actions, y)  # eq. 4.7
        self.critic_optimizer.zero_grad()
        loss_q.backward()
        self._clip(self.critic)
        self.critic_optimizer.step()
        loss_pi = self.actor_loss_fn(self.actor, self.critic, obs)  # eq. 4.8
        self.actor_optimizer.zero_grad()
        loss_pi.backward()  # also fills the critic's .grad; zeroed before its next step
        self._clip(self.actor)
        self.actor_optimizer.step()
        self.soft_update_fn(self.critic_target, self.critic, cfg.tau)  # eq. 4.9
        self.soft_update_fn(self.actor_target, self.actor, cfg.tau)  # eq. 4.10
        self.updates += 1
        loss_q, loss_pi = float(loss_q.detach()), float(loss_pi.detach())
        if not (np.isfinite(loss_q) and np.isfinite(loss_pi)):
            raise FloatingPointError(f"DDPG diverged: critic loss {loss_q}, actor loss {loss_pi}")
        return {"critic_loss": loss_q, "actor_loss": loss_pi}

    def _clip(self, net: nn.Module) -> None:
        if self.config.grad_clip is not None:
            nn.utils.clip_grad_norm_(net.parameters(), self.config.grad_clip)

    # -- checkpoints ----------------------------------------------------------------------
    _NETS = (
        "actor",
        "critic",
        "actor_target",
        "critic_target",
        "actor_optimizer",
        "critic_optimizer",
    )

    def state_dict(self, include_buffer: bool = True) -> dict[str, Any]:
        """Everything needed to act and to resume training identically."""
        state: dict[str, Any] = {name: getattr(self, name).state_dict() for name in self._NETS}
        state.update(
            config=asdict(self.config),
            total_steps=self.total_steps,
            updates=self.updates,
            rng=self.rng.bit_generator.state,
            noise={"x": getattr(self.noise, "x", None), "sigma": self.noise.sigma},
        )
        if include_buffer:
            state["buffer"] = self.buffer.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a ``state_dict()``; the config must describe the same networks."""
        for name in self._NETS:
            getattr(self, name).load_state_dict(state[name])
        self.total_steps, self.updates = int(state["total_steps"]), int(state["updates"])
        self.rng.bit_generator.state = state["rng"]
        if state["noise"]["x"] is not None and hasattr(self.noise, "x"):
            self.noise.x = np.array(state["noise"]["x"], dtype=np.float64)
        self.noise.sigma = np.array(state["noise"]["sigma"], dtype=np.float64)
        if "buffer" in state:
            self.buffer.load_state_dict(state["buffer"])
