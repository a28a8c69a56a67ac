"""Deep Deterministic Policy Gradient (lecture 4.5): targets (eq. 4.6), critic loss (eq. 4.7),
actor loss (eq. 4.8), soft target updates (eq. 4.9, 4.10), one learning step assembled from
them, and the agent.

The exercise functions come first; ``DDPGAgent`` below calls them (or a student's versions
passed as ``td_target_fn=``, ``critic_loss_fn=``, ``actor_loss_fn=``, ``soft_update_fn=``,
``noise_step_fn=``), so every update reads against its equation. A student's whole learning
step (``ddpg_learn_step``'s signature) replaces the agent's own with ``learn_step_fn=``.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from rlcourse.agents.base import AgentConfig, BaseAgent, PolicyNetwork
from rlcourse.agents.networks import ScalingLayer, mlp, seeded, soft_update
from rlcourse.buffers import ReplayBuffer
from rlcourse.exploration import GaussianNoise, OrnsteinUhlenbeckNoise, ou_noise_step

__all__ = [
    "ddpg_targets",
    "critic_loss",
    "actor_loss",
    "ddpg_learn_step",
    "DDPGConfig",
    "DDPG_PRESETS",
    "make_actor",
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


Batch = tuple[Tensor, Tensor, Tensor, Tensor, Tensor]
"""A mini-batch (obs, actions, rewards, next_obs, terminated), as ``ReplayBuffer.sample`` gives."""


def ddpg_learn_step(
    actor: nn.Module,
    critic: nn.Module,
    actor_target: nn.Module,
    critic_target: nn.Module,
    actor_optimizer: torch.optim.Optimizer,
    critic_optimizer: torch.optim.Optimizer,
    batch: Batch,
    gamma: float,
    tau: float,
) -> tuple[float, float]:
    """One DDPG learning step on a sampled mini-batch: lecture steps 5-8.

    Returns the critic's loss (eq. 4.7, before its step) and the actor's (eq. 4.8, before its
    step). ``DDPGAgent.learn`` does the same, plus optional gradient clipping.
    """
    obs, actions, rewards, next_obs, terminated = batch
    y = ddpg_targets(rewards, next_obs, terminated, gamma, actor_target, critic_target)  # 5
    loss_q = critic_loss(critic, obs, actions, y)  # 6: eq. 4.7
    critic_optimizer.zero_grad()
    loss_q.backward()
    critic_optimizer.step()
    loss_pi = actor_loss(actor, critic, obs)  # 7: eq. 4.8, with the critic just updated
    actor_optimizer.zero_grad()
    loss_pi.backward(inputs=list(actor.parameters()))  # ∇θ only; φ is not updated
    actor_optimizer.step()
    soft_update(critic_target, critic, tau)  # 8: eq. 4.9
    soft_update(actor_target, actor, tau)  # eq. 4.10
    return float(loss_q.detach()), float(loss_pi.detach())


@dataclass
class DDPGConfig(AgentConfig):
    """DDPG hyperparameters: small fast defaults; ``DDPG_PRESETS`` holds the tuned ones."""

    renamed = {
        "actor_lr": "actor_learning_rate",
        "critic_lr": "critic_learning_rate",
        "grad_clip": "max_grad_norm",
    }

    actor_hidden: tuple[int, ...] = (64, 64)
    """Widths of the actor's hidden ReLU layers (MATLAB swing-up: 400, 300)."""
    critic_hidden: tuple[int, ...] = (64, 64)
    """Widths of the critic's hidden ReLU layers; the action joins the observation at the input."""
    actor_learning_rate: float = 1e-3
    """Adam step size of the actor (MATLAB: 1e-4). Usual range 1e-4 to 3e-3."""
    critic_learning_rate: float = 1e-3
    """Adam step size of the critic (MATLAB: 1e-3)."""
    weight_decay: float = 0.0
    """L2 regularisation factor of both optimisers (MATLAB's default: 1e-4)."""
    max_grad_norm: float | None = None
    """Clip each network's gradient L2 norm to this (MATLAB's GradientThreshold: 1); None: off."""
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
    warmup_gains: tuple[float, ...] | None = None
    """Warm-up actions A = K·S + N (a simple linear controller plus noise) instead of uniform
    random ones, so the first buffer holds informative data; None: uniform (the default)."""
    gradient_steps: int = 1
    """Gradient updates (critic, actor, both targets) per environment step (MATLAB: 1)."""
    noise: str = "gaussian"
    """Exploration noise model: "gaussian" or "ou" (Ornstein-Uhlenbeck, MATLAB's)."""
    noise_std: float = 0.3
    """Standard deviation σ of the noise, in action units (MATLAB: 0.6)."""
    noise_std_min: float = 0.0
    """Floor of σ after decay."""
    noise_std_decay: float = 0.0
    """Per-step decay rate: σ ← max(σ·(1 − decay), σ_min) (MATLAB: 1e-5)."""
    ou_theta: float = 0.15
    """Mean-attraction constant of the OU process (MATLAB's default 0.15)."""
    sample_time: float = 0.05
    """Sample time dt of the OU process: the environment's step in seconds."""
    obs_offset: tuple[float, ...] | None = None
    """Subtracted from the observations inside both networks (None: 0), e.g. a typical v_ego."""
    obs_scale: tuple[float, ...] | None = None
    """Then multiplied by this (None: 1), so inputs are about ±1: 1/8 for θ̇, say."""
    reward_scale: float = 1.0
    """Rewards are multiplied by this before eq. 4.6; ``q0`` divides it out again."""

    def validate(self) -> None:
        super().validate()
        if self.noise not in ("gaussian", "ou"):
            raise ValueError(f'noise must be "gaussian" or "ou", got {self.noise!r}')
        for name in ("obs_offset", "obs_scale", "warmup_gains"):
            if getattr(self, name) is not None:
                setattr(self, name, tuple(float(v) for v in getattr(self, name)))


_MATLAB: dict[str, Any] = dict(  # MATLAB's options, docs/reference.md
    actor_learning_rate=1e-4,
    critic_learning_rate=1e-3,
    weight_decay=1e-4,
    max_grad_norm=1.0,
    tau=1e-3,
    buffer_size=1_000_000,
    learning_starts=0,
    noise="ou",
    noise_std=0.6,
    noise_std_decay=1e-5,
)
DDPG_PRESETS: dict[str, DDPGConfig] = {
    "pendulum": DDPGConfig(
        actor_hidden=(128, 128),
        critic_hidden=(128, 128),
        learning_starts=500,
        gradient_steps=2,
        # OU noise correlated over about 1/θ = 1 s (half a swing), so it explores how to pump;
        # stationary std σ·√(dt/2θ) ≈ 0.3 N·m at first, ≈ 0.025 by 9k steps (decay 3e-4/step)
        noise="ou",
        noise_std=2.0,
        ou_theta=1.0,
        noise_std_decay=3e-4,
        noise_std_min=0.1,
        obs_scale=(1.0, 1.0, 1 / 8),
    ),
    "pendulum-matlab": DDPGConfig(
        actor_hidden=(400, 300), critic_hidden=(400, 300), batch_size=128, **_MATLAB
    ),
    # ACC: Ornstein-Uhlenbeck noise as in MATLAB (σ smaller, decaying faster). Correlated
    # noise moves the car's speed by about a m/s for seconds, so the agent sees what braking
    # in spacing control and pushing in speed control earn; white noise of the same σ is
    # filtered out by the car's lag and the agent stops exploring (best mean −72, not −21).
    "acc": DDPGConfig(
        actor_hidden=(128, 128),
        critic_hidden=(128, 128),
        max_grad_norm=1.0,
        learning_starts=2_000,
        warmup_gains=(0.45, 0.0, 0.0),  # warm-up with a proportional controller on e, plus noise
        noise="ou",
        noise_std=0.15,
        noise_std_decay=2e-5,
        noise_std_min=0.02,
        sample_time=0.1,
        obs_offset=(0.0, 0.0, 25.0),
        obs_scale=(2.0, 0.01, 0.2),
    ),
    "acc-matlab": DDPGConfig(
        actor_hidden=(48, 48, 48),
        critic_hidden=(48, 48, 48),
        batch_size=64,
        sample_time=0.1,
        **_MATLAB,
    ),
}
# ACC with observation="radar", [e, ∫e, v_ego, d_rel − d_safe, v_lead − v_ego]: "acc" with
# the two radar entries appended to its scalings and its warm-up gains.
_ACC = DDPG_PRESETS["acc"]
DDPG_PRESETS["acc-radar"] = dataclasses.replace(
    _ACC,
    # the warm-up P controller stays a = 0.45·e (+ noise): gain 0 on the radar entries
    warmup_gains=(*_ACC.warmup_gains, 0.0, 0.0),
    # offset 0 on both: the mode switch (d_rel = d_safe) and equal speeds stay at input 0
    obs_offset=(*_ACC.obs_offset, 0.0, 0.0),
    # d_rel − d_safe (m): −7 … +52 at the starts (x0_lead 41 … 100), tens after: ·1/50 ≈ ±1;
    # v_lead − v_ego (m/s): +5 at the start, a few after (v_lead stays 25 … 31): ·1/5 ≈ ±1
    obs_scale=(*_ACC.obs_scale, 1 / 50, 1 / 5),
)


def make_actor(
    obs_scaling: ScalingLayer, hidden: tuple[int, ...], low: np.ndarray, high: np.ndarray
) -> nn.Sequential:
    """π(S; θ): obs (B, n_obs) → scale obs → MLP → tanh → scaling to [low, high] → (B, n_act).

    One ``nn.Sequential``, so ``rlcourse.deploy`` can export it layer by layer.
    """
    return nn.Sequential(
        copy.deepcopy(obs_scaling),  # observation normalisation: (S − offset)·scale
        *mlp([obs_scaling.scale.numel(), *hidden, len(low)]),
        nn.Tanh(),
        ScalingLayer.from_bounds(low, high),  # asymmetric bounds, ACC [-3, 2]: 2.5·x − 0.5
    )


class Critic(nn.Module):
    """Q(S, A; φ): obs (B, n_obs), action (B, n_act) → (B, 1), inputs scaled to about ±1."""

    def __init__(
        self, obs_scaling: ScalingLayer, hidden: tuple[int, ...], low: np.ndarray, high: np.ndarray
    ) -> None:
        super().__init__()
        self.obs_scaling = copy.deepcopy(obs_scaling)
        self.action_scaling = ScalingLayer(
            torch.as_tensor(2 / (high - low)), -(high + low) / (high - low)
        )
        self.net = mlp([obs_scaling.scale.numel() + len(low), *hidden, 1])

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        return self.net(torch.cat([self.obs_scaling(obs), self.action_scaling(action)], dim=-1))


class DDPGAgent(BaseAgent):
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
    learn_step_fn : callable, optional
        Replaces the whole learning step (targets, critic step, actor step, target updates)
        by a function with ``ddpg_learn_step``'s signature returning (critic loss, actor loss);
        it gets the agent's networks, optimisers, a sampled batch (rewards times
        ``reward_scale``), γ and τ. It cannot be combined with the four update hooks above (it
        calls its own functions) nor with ``max_grad_norm`` (it does not clip). None (the
        default): the agent's own step.
    """

    config_class = DDPGConfig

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
        learn_step_fn: Callable[..., tuple[Any, Any]] | None = None,
    ) -> None:
        if learn_step_fn is not None:
            hooks = {
                "td_target_fn": (td_target_fn, ddpg_targets),
                "critic_loss_fn": (critic_loss_fn, critic_loss),
                "actor_loss_fn": (actor_loss_fn, actor_loss),
                "soft_update_fn": (soft_update_fn, soft_update),
            }
            given = [k for k, (fn, default) in hooks.items() if fn is not default]
            if given:
                raise ValueError(
                    f"learn_step_fn replaces the whole learning step, so {', '.join(given)} "
                    "would be ignored: call your functions inside your learning step instead"
                )
        for name, space in (("observation", observation_space), ("action", action_space)):
            if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
                raise TypeError(f"DDPG needs a flat Box {name} space, got {space}")
        super().__init__(observation_space, action_space, config, seed=seed)
        cfg = self.config
        self.td_target_fn, self.critic_loss_fn = td_target_fn, critic_loss_fn
        self.actor_loss_fn, self.soft_update_fn = actor_loss_fn, soft_update_fn
        self.noise_step_fn, self.learn_step_fn = noise_step_fn, learn_step_fn
        if learn_step_fn is not None and cfg.max_grad_norm is not None:
            raise ValueError(
                "learn_step_fn does not clip gradients: use a config with max_grad_norm=None "
                f"(this one has {cfg.max_grad_norm})"
            )
        n_obs, n_act = observation_space.shape[0], action_space.shape[0]
        self.low, self.high = (
            action_space.low.astype(np.float64),
            action_space.high.astype(np.float64),
        )
        if not (np.isfinite(self.low).all() and np.isfinite(self.high).all()):
            raise ValueError("DDPG needs finite action bounds to scale its tanh output")
        scale = np.ones(n_obs) if cfg.obs_scale is None else np.asarray(cfg.obs_scale)
        offset = np.zeros(n_obs) if cfg.obs_offset is None else np.asarray(cfg.obs_offset)
        gains = cfg.warmup_gains
        if gains is not None and (len(gains) != n_obs or n_act != 1):
            raise ValueError(f"warmup_gains needs {n_obs} entries and a 1-D action space")
        for name, value in (("obs_scale", scale), ("obs_offset", offset)):
            if value.shape != (n_obs,):
                raise ValueError(f"{name} has {value.size} entries, expected {n_obs}")
        obs_scaling = ScalingLayer(torch.as_tensor(scale), torch.as_tensor(-offset * scale))
        with seeded(seed):  # same seed, same initial weights
            self.actor = make_actor(obs_scaling, cfg.actor_hidden, self.low, self.high)
            self.critic = Critic(obs_scaling, cfg.critic_hidden, self.low, self.high)
        self.actor_target = copy.deepcopy(self.actor)  # θ_t = θ
        self.critic_target = copy.deepcopy(self.critic)  # φ_t = φ
        self.actor_optimizer = torch.optim.Adam(
            self.actor.parameters(),
            lr=cfg.actor_learning_rate,
            weight_decay=cfg.weight_decay,
            fused=True,
        )
        self.critic_optimizer = torch.optim.Adam(
            self.critic.parameters(),
            lr=cfg.critic_learning_rate,
            weight_decay=cfg.weight_decay,
            fused=True,
        )
        self.buffer = ReplayBuffer(cfg.buffer_size, (n_obs,), (n_act,))
        self.noise = self._make_noise()
        self.env_steps = 0  # environment steps observed
        self.learn_steps = 0  # learning steps taken (critic, actor, both targets)

    def _make_noise(self) -> OrnsteinUhlenbeckNoise | GaussianNoise:
        cfg, n_act = self.config, self.action_space.shape[0]
        kwargs = dict(sigma_min=cfg.noise_std_min, sigma_decay=cfg.noise_std_decay, rng=self.rng)
        if cfg.noise == "ou":
            return OrnsteinUhlenbeckNoise(
                n_act,
                cfg.noise_std,
                theta=cfg.ou_theta,
                dt=cfg.sample_time,
                step_fn=self.noise_step_fn,
                **kwargs,
            )
        return GaussianNoise(n_act, cfg.noise_std, **kwargs)

    def seed(self, seed: int) -> None:
        """Restart the random stream of noise, warm-up actions and sampling from ``seed``."""
        super().seed(seed)
        self.noise.rng = self.rng

    # -- acting ---------------------------------------------------------------------------
    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """A = π(S; θ) + N clipped to the bounds when exploring, else π(S; θ); float32 (n_act,)."""
        cfg = self.config
        if explore and self.env_steps < cfg.learning_starts:
            if cfg.warmup_gains is None:
                return self.rng.uniform(self.low, self.high).astype(np.float32)  # warm-up
            a = float(np.dot(cfg.warmup_gains, obs)) + self.noise()  # A = K·S + N
            return np.clip(a, self.low, self.high).astype(np.float32)
        with torch.no_grad():
            a = self.actor(torch.as_tensor(obs, dtype=torch.float32).reshape(1, -1))[0].numpy()
        if explore:
            a = a + self.noise()  # A = π(S; θ) + N
        return np.clip(a, self.low, self.high).astype(np.float32)

    def q0(self, obs: np.ndarray) -> float:
        """Q(S, π(S)) for ``obs``, in reward units (MATLAB's "Episode Q0")."""
        with torch.no_grad():
            s = torch.as_tensor(obs, dtype=torch.float32).reshape(1, -1)
            return float(self.critic(s, self.actor(s))) / self.config.reward_scale

    def begin_episode(self) -> None:
        """Restart the noise process at its mean (σ keeps decaying across episodes)."""
        self.noise.reset()

    def policy_network(self) -> PolicyNetwork:
        """The actor, obs → action with its scalings inside, for ``rlcourse.deploy``."""
        return PolicyNetwork(self.actor, "deterministic")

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
        """Store (S, A, R, S', terminated); once warmed up, take ``gradient_steps`` updates.

        Only ``terminated`` stops the bootstrap; a truncated (time-limit) S' still bootstraps.
        """
        self.buffer.add(obs, action, reward, next_obs, terminated)
        self.env_steps += 1
        cfg = self.config
        if self.env_steps < cfg.learning_starts or len(self.buffer) < cfg.batch_size:
            return {}
        logs: dict[str, float] = {}
        for _ in range(cfg.gradient_steps):
            logs = self.learn()
        return logs

    def learn(self) -> dict[str, float]:
        """One learning step on a uniformly sampled mini-batch (lecture steps 4-8)."""
        cfg = self.config
        obs, actions, rewards, next_obs, terminated = self.buffer.sample(cfg.batch_size, self.rng)
        if self.learn_step_fn is not None:
            batch = (obs, actions, rewards * cfg.reward_scale, next_obs, terminated)
            loss_q, loss_pi = self.learn_step_fn(
                self.actor,
                self.critic,
                self.actor_target,
                self.critic_target,
                self.actor_optimizer,
                self.critic_optimizer,
                batch,
                cfg.gamma,
                cfg.tau,
            )  # lecture steps 5-8
            self.learn_steps += 1
            return {"loss": float(loss_q), "actor_loss": float(loss_pi)}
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
        loss_pi.backward(inputs=list(self.actor.parameters()))  # ∇θ only; φ is not updated
        self._clip(self.actor)
        self.actor_optimizer.step()
        self.soft_update_fn(self.critic_target, self.critic, cfg.tau)  # eq. 4.9
        self.soft_update_fn(self.actor_target, self.actor, cfg.tau)  # eq. 4.10
        self.learn_steps += 1
        return {"loss": float(loss_q.detach()), "actor_loss": float(loss_pi.detach())}

    def _clip(self, net: nn.Module) -> None:
        if self.config.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(net.parameters(), self.config.max_grad_norm)

    # -- checkpoints ----------------------------------------------------------------------
    _MODULES = ("actor", "critic", "actor_target", "critic_target")
    _OPTIMIZERS = ("actor_optimizer", "critic_optimizer")
    _OLD_COUNTERS = {"total_steps": "env_steps", "updates": "learn_steps"}  # older checkpoints

    def networks(self) -> dict[str, nn.Module]:
        return {k: getattr(self, k) for k in self._MODULES}

    def state_dict(self) -> dict[str, Any]:
        """Weights, optimisers, noise, step counts, random state and (key "buffer") the buffer."""
        state: dict[str, Any] = {
            k: getattr(self, k).state_dict() for k in self._MODULES + self._OPTIMIZERS
        }
        state["noise"] = {
            "x": torch.as_tensor(getattr(self.noise, "x", np.zeros(0))),
            "sigma": torch.as_tensor(self.noise.sigma),
        }
        state["counters"] = {"env_steps": self.env_steps, "learn_steps": self.learn_steps}
        state["rng"] = self._rng_state()
        state["buffer"] = self.buffer.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a ``state_dict()`` (with or without its buffer); same networks required."""
        for k in self._MODULES + self._OPTIMIZERS:
            getattr(self, k).load_state_dict(state[k])
        self._load_rng_state(state["rng"])
        self.noise = self._make_noise()
        if hasattr(self.noise, "x"):
            self.noise.x = state["noise"]["x"].numpy().astype(np.float64)
        self.noise.sigma = state["noise"]["sigma"].numpy().astype(np.float64)
        counters = {self._OLD_COUNTERS.get(k, k): v for k, v in state["counters"].items()}
        self.env_steps, self.learn_steps = int(counters["env_steps"]), int(counters["learn_steps"])
        if "buffer" in state:
            self.buffer.load_state_dict(state["buffer"])
