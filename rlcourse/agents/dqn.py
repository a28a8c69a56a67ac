"""Deep Q-network (lecture 4.4): targets (eq. 4.2), loss (eq. 4.3) and the DQN agent.

Read top to bottom: the two exercise functions, the config, the presets, the agent (critic
Q(S, ·), target critic, experience buffer, ε-greedy acting, learning steps every few env steps).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from rlcourse.agents.base import AgentConfig, BaseAgent, PolicyNetwork
from rlcourse.agents.networks import q_network, seeded, soft_update
from rlcourse.buffers import ReplayBuffer
from rlcourse.exploration import decay_epsilon, epsilon_greedy

__all__ = ["dqn_targets", "dqn_loss", "dqn_learn_step", "DQNConfig", "DQN_PRESETS", "DQNAgent"]


def dqn_targets(rewards: Tensor, next_q_target: Tensor, terminated: Tensor, gamma: float) -> Tensor:
    """Eq. 4.2: y = R + γ·max_a' Q_t(S', a'), or y = R when S' is terminal.

    Parameters
    ----------
    rewards : Tensor, shape (B,)
    next_q_target : Tensor, shape (B, n_actions)
        The *target* critic's values Q_t(S', ·). With double DQN the agent passes shape
        (B, 1): Q_t(S', a*) for the online critic's choice a*, so the max returns it.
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


def dqn_learn_step(
    q_network: nn.Module,
    target_network: nn.Module,
    optimizer: torch.optim.Optimizer,
    batch: Any,
    gamma: float,
    tau: float,
) -> float:
    """Steps 5-7 of the DQN algorithm (lecture 4.4.2) on one sampled mini-batch.

    ``batch`` has ``obs``, ``actions``, ``rewards``, ``next_obs`` and ``terminated`` (a
    :class:`rlcourse.buffers.ReplayBatch`); ``optimizer`` steps ``q_network``'s parameters.
    Changes both networks and the optimizer in place; returns the loss before the step.
    """
    with torch.no_grad():  # step 5: the targets are constants, no gradient into φ_t
        next_q_target = target_network(batch.next_obs)  # Q_t(S', ·), (M, n_actions)
        targets = dqn_targets(batch.rewards, next_q_target, batch.terminated, gamma)  # eq. 4.2
    loss = dqn_loss(q_network(batch.obs), batch.actions, targets)  # eq. 4.3
    optimizer.zero_grad()  # step 6: one gradient step on L
    loss.backward()
    optimizer.step()
    soft_update(target_network, q_network, tau)  # step 7, eq. 4.4, after the critic moved
    return float(loss.item())


@dataclasses.dataclass
class DQNConfig(AgentConfig):
    """Hyperparameters of ``DQNAgent``. Defaults: MATLAB's rlDQNAgentOptions / the pendulum
    example's critic; see ``DQN_PRESETS`` for tuned settings."""

    hidden_sizes: tuple[int, ...] = (24, 48)
    """Widths of the critic's hidden ReLU layers (MATLAB's pendulum critic: 24, 48)."""
    learning_rate: float = 1e-3
    """Adam step size of the critic (LearnRate); 1e-4 to 1e-2."""
    gamma: float = 0.99
    """Discount factor γ of eq. 4.2 (DiscountFactor)."""
    batch_size: int = 64
    """Mini-batch size M of eq. 4.3 (MiniBatchSize)."""
    buffer_size: int = 10_000
    """Capacity of the circular experience buffer (ExperienceBufferLength)."""
    learning_starts: int = 64
    """Transitions stored before the first learning step (MATLAB: one mini-batch)."""
    train_frequency: int = 1
    """Environment steps between learning steps (MATLAB: 1)."""
    gradient_steps: int = 1
    """Learning steps (mini-batches) taken each time learning is due (MATLAB: 1)."""
    double_dqn: bool = False
    """Double DQN: the online critic picks argmax_a' Q(S', a'), the target critic values it
    (MATLAB's UseDoubleDQN; it curbs the max's overestimation). False: eq. 4.2 as printed."""
    tau: float = 1e-3
    """Smoothing factor τ of the soft target update, eq. 4.4 (TargetSmoothFactor); 1 copies."""
    target_update_frequency: int = 1
    """Learning steps between target updates (TargetUpdateFrequency)."""
    epsilon: float = 1.0
    """Initial probability ε of a random action, eq. 4.1."""
    epsilon_decay: float = 0.005
    """Decay rate r of eq. 4.5, applied once per learning step (EpsilonDecay)."""
    epsilon_min: float = 0.01
    """Floor of ε (EpsilonMin)."""
    max_grad_norm: float | None = 1.0
    """Clip the critic's gradient to this L2 norm (GradientThreshold); None: no clipping."""
    weight_decay: float = 0.0
    """L2 regularisation of the critic's weights (L2RegularizationFactor)."""


DQN_PRESETS: dict[str, DQNConfig] = {
    # CartPole-v1: a wider critic and a faster target; average 475 after about 35k steps.
    "cartpole": DQNConfig(
        hidden_sizes=(64, 64),
        learning_rate=1e-3,
        batch_size=64,
        buffer_size=50_000,
        learning_starts=1_000,
        tau=0.005,
        epsilon_decay=0.001,
        epsilon_min=0.02,
        max_grad_norm=10.0,
    ),
    # Discrete swing-up, tuned for env steps at a CPU cost below SB3's: double DQN, two
    # mini-batches of 128 per env step, ε floor 0.1 (the rule then needs a policy that
    # tolerates 10% random torques). MATLAB's rule in 8.8k-10.8k steps, greedy return -720 to
    # -738 (benchmarks/sb3_compare.py pendulum-dqn, seeds 0-2).
    "pendulum": DQNConfig(
        hidden_sizes=(128, 128),
        learning_rate=5e-4,
        batch_size=128,
        buffer_size=50_000,
        learning_starts=1_000,
        train_frequency=1,
        gradient_steps=2,
        double_dqn=True,
        tau=0.01,
        epsilon_decay=0.0005,
        epsilon_min=0.1,
        max_grad_norm=10.0,
    ),
    # MATLAB's DQN pendulum example (rlQValueRepresentation era, docs/reference.md).
    "pendulum-matlab": DQNConfig(
        hidden_sizes=(24, 48),
        learning_rate=1e-3,
        gamma=0.9,
        batch_size=64,
        buffer_size=3_000,
        learning_starts=64,
        tau=1e-3,
        epsilon=1.0,
        epsilon_decay=0.005,
        epsilon_min=0.01,
        max_grad_norm=1.0,
    ),
}


def _check_learn_step_settings(c: DQNConfig, replaced_pieces: bool) -> None:
    """A learning-step function does steps 5-7 itself: refuse settings it would ignore."""
    problems = []
    if replaced_pieces:
        problems.append("td_target_fn / loss_fn / soft_update_fn (call them inside it instead)")
    if c.double_dqn:
        problems.append("double_dqn=True (set double_dqn=False)")
    if c.max_grad_norm is not None:
        problems.append(f"max_grad_norm={c.max_grad_norm} (set max_grad_norm=None)")
    if c.target_update_frequency != 1:
        problems.append(f"target_update_frequency={c.target_update_frequency} (set it to 1)")
    if problems:
        raise ValueError(
            "learn_step_fn does the whole update (targets, loss, gradient step, soft update), "
            "so it cannot be combined with: " + "; ".join(problems)
        )


class DQNAgent(BaseAgent):
    """DQN (lecture 4.4.2): ε-greedy acting, a circular buffer, critic updates as configured.

    Every piece of the update can be replaced by a student's function with the same
    signature: ``td_target_fn`` (``dqn_targets``, eq. 4.2), ``loss_fn`` (``dqn_loss``, 4.3),
    ``soft_update_fn`` (``soft_update``, 4.4), ``decay_epsilon_fn`` (``decay_epsilon``, 4.5),
    ``policy_fn`` (``epsilon_greedy``, 4.1).

    ``learn_step_fn`` (``dqn_learn_step``'s signature) replaces steps 5-7 as a whole: it gets
    the critic, the target critic, the optimizer, the mini-batch, γ and τ and returns the loss.
    It then does all of the update, so it excludes the three functions it replaces, double
    DQN, gradient clipping and a target update frequency other than 1. Without it (the
    default) the agent runs its own step, with those options.
    """

    config_class = DQNConfig

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        config: DQNConfig | None = None,
        *,
        seed: int = 0,
        td_target_fn: Callable[[Tensor, Tensor, Tensor, float], Tensor] = dqn_targets,
        loss_fn: Callable[[Tensor, Tensor, Tensor], Tensor] = dqn_loss,
        soft_update_fn: Callable[[nn.Module, nn.Module, float], None] = soft_update,
        decay_epsilon_fn: Callable[[float, float, float], float] = decay_epsilon,
        policy_fn: Callable[[np.ndarray, float, np.random.Generator], int] = epsilon_greedy,
        learn_step_fn: Callable[..., float] | None = None,
    ) -> None:
        if not isinstance(action_space, gym.spaces.Discrete):
            raise TypeError(f"DQNAgent needs a Discrete action space, got {action_space}")
        if not isinstance(observation_space, gym.spaces.Box) or len(observation_space.shape) != 1:
            raise TypeError(f"DQNAgent needs a 1-D Box observation space, got {observation_space}")
        super().__init__(observation_space, action_space, config, seed=seed)
        c = self.config
        if learn_step_fn is not None:
            _check_learn_step_settings(
                c,
                td_target_fn is not dqn_targets
                or loss_fn is not dqn_loss
                or soft_update_fn is not soft_update,
            )
        self.learn_step_fn = learn_step_fn
        self.td_target_fn, self.loss_fn = td_target_fn, loss_fn
        self.soft_update_fn, self.decay_epsilon_fn = soft_update_fn, decay_epsilon_fn
        self.policy_fn = policy_fn
        n_obs, n_actions = observation_space.shape[0], int(action_space.n)
        with seeded(seed):
            self.q_network = q_network(n_obs, n_actions, c.hidden_sizes)  # Q(S, ·; φ)
        self.target_network = copy.deepcopy(self.q_network)  # Q_t(S, ·; φ_t), φ_t = φ at start
        self.target_network.requires_grad_(False)
        self.optimizer = torch.optim.Adam(
            self.q_network.parameters(), lr=c.learning_rate, weight_decay=c.weight_decay
        )
        self.buffer = ReplayBuffer(c.buffer_size, (n_obs,), (), np.int64)
        self.epsilon = c.epsilon
        self.env_steps = 0
        self.learn_steps = 0

    def _q_values(self, obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(obs, dtype=np.float32)).unsqueeze(0)
            return self.q_network(x)[0].numpy()

    def act(self, obs: np.ndarray, explore: bool = True) -> int:
        """Eq. 4.1 when ``explore``: random with probability ε, else argmax_A Q(S, A)."""
        q_values = self._q_values(obs)
        a = self.policy_fn(q_values, self.epsilon, self.rng) if explore else np.argmax(q_values)
        return int(a) + int(self.action_space.start)

    def q0(self, obs: np.ndarray) -> float:
        """max_A Q(S, A): the critic's estimate of the return from ``obs``."""
        return float(np.max(self._q_values(obs)))

    def observe(
        self,
        obs: np.ndarray,
        action: Any,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
    ) -> dict[str, float]:
        """Store (S, A, R, S') and learn once the buffer holds enough transitions.

        Only ``terminated`` is stored: a time-limit truncation still bootstraps from S'.
        """
        self.buffer.add(
            obs, int(action) - int(self.action_space.start), reward, next_obs, terminated
        )
        self.env_steps += 1
        c = self.config
        ready = len(self.buffer) >= max(c.learning_starts, c.batch_size)
        info: dict[str, float] = {}
        if ready and self.env_steps % c.train_frequency == 0:
            for _ in range(c.gradient_steps):
                info = self.learn()
        return info

    def learn(self) -> dict[str, float]:
        """One learning step: steps 4-8 of the DQN algorithm (lecture 4.4.2)."""
        c = self.config
        batch = self.buffer.sample(c.batch_size, self.rng)  # M experiences, uniformly
        if self.learn_step_fn is not None:  # steps 5-7 by the given function
            loss_value = float(
                self.learn_step_fn(
                    self.q_network, self.target_network, self.optimizer, batch, c.gamma, c.tau
                )
            )
            self.learn_steps += 1
            self.epsilon = float(
                self.decay_epsilon_fn(self.epsilon, c.epsilon_decay, c.epsilon_min)
            )
            return {"loss": loss_value, "epsilon": self.epsilon}
        with torch.no_grad():
            next_q_target = self.target_network(batch.next_obs)  # Q_t(S', ·), (M, n_actions)
            if c.double_dqn:  # keep only Q_t(S', argmax_a' Q(S', a')): the max then picks it
                best = self.q_network(batch.next_obs).argmax(dim=1, keepdim=True)  # (M, 1)
                next_q_target = next_q_target.gather(1, best)  # (M, 1)
            td_target = self.td_target_fn(batch.rewards, next_q_target, batch.terminated, c.gamma)
        q_values = self.q_network(batch.obs)  # Q(S, ·), (M, n_actions)
        loss = self.loss_fn(q_values, batch.actions, td_target.detach())  # eq. 4.3
        self.optimizer.zero_grad()
        loss.backward()
        if c.max_grad_norm is not None:
            nn.utils.clip_grad_norm_(self.q_network.parameters(), c.max_grad_norm)
        self.optimizer.step()
        self.learn_steps += 1
        if self.learn_steps % c.target_update_frequency == 0:
            self.soft_update_fn(self.target_network, self.q_network, c.tau)  # eq. 4.4
        self.epsilon = float(self.decay_epsilon_fn(self.epsilon, c.epsilon_decay, c.epsilon_min))
        return {"loss": float(loss.item()), "epsilon": self.epsilon}  # eq. 4.5 above

    def networks(self) -> dict[str, nn.Module]:
        return {"q_network": self.q_network, "target_network": self.target_network}

    def policy_network(self) -> PolicyNetwork:
        """The greedy policy for ``rlcourse.deploy``: argmax of the critic's outputs."""
        return PolicyNetwork(network=copy.deepcopy(self.q_network), kind="greedy")

    def state_dict(self) -> dict[str, Any]:
        return {
            "q_network": self.q_network.state_dict(),
            "target_network": self.target_network.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "epsilon": self.epsilon,
            "env_steps": self.env_steps,
            "learn_steps": self.learn_steps,
            "buffer": self.buffer.state_dict(),
            **self._rng_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.q_network.load_state_dict(state["q_network"])
        self.target_network.load_state_dict(state["target_network"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.epsilon = float(state["epsilon"])
        self.env_steps, self.learn_steps = int(state["env_steps"]), int(state["learn_steps"])
        if "buffer" in state:
            self.buffer.load_state_dict(state["buffer"])
        self._load_rng_state(state)
