"""The course's training tasks: environment + agent preset + training options + evaluation.

``python -m rlcourse train TASK`` and ``evaluate`` use this registry; so can notebooks::

    task = rlcourse.tasks.get("pendulum-dqn")
    agent = task.make_agent(seed=0)
    history = task.train(agent, seed=0)
    task.evaluate(agent)  # {"return": ..., "returns": [...]}
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from rlcourse.acc_metrics import intrusion
from rlcourse.agents.base import AgentConfig, BaseAgent
from rlcourse.agents.ddpg import DDPG_PRESETS, DDPGAgent
from rlcourse.agents.dqn import DQN_PRESETS, DQNAgent
from rlcourse.agents.reinforce import REINFORCE_PRESETS, ReinforceAgent
from rlcourse.agents.tabular import QLearningAgent, SarsaAgent
from rlcourse.config import quick_mode
from rlcourse.references import ACC_BEST_KNOWN_MEAN, PENDULUM_BEST_KNOWN
from rlcourse.training import (
    TrainingHistory,
    TrainingOptions,
    Trajectory,
    evaluate,
    stop_metric,
    train,
)

__all__ = ["Task", "TASKS", "get", "names", "ACC_LEAD_STARTS", "ACC_VALIDATION_STARTS"]

ACC_LEAD_STARTS: tuple[float, ...] = (41.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)
"""Lead-car start positions (m) an ACC agent is judged over; MATLAB's demonstration uses 80 m."""
ACC_VALIDATION_STARTS: tuple[float, ...] = (
    43.0, 46.0, 53.0, 57.0, 63.0, 67.0, 73.0, 77.0, 83.0, 87.0, 93.0, 97.0
)  # fmt: skip
"""Other starts, for choosing the best agent during training, so the judged ones stay unseen:
two begin in spacing control (as 41 m does; 12% of MATLAB's resets), the rest in speed control."""
MATLAB_AVERAGING_WINDOW = 5
"""MATLAB's ScoreAveragingWindowLength in all three examples (the window of ``matlab_rule``)."""


@dataclasses.dataclass(frozen=True)
class Task:
    """One trainable task of the course."""

    name: str
    """Registry key, e.g. "pendulum-dqn"."""
    env_id: str
    """Gymnasium id of the environment."""
    agent_class: type[BaseAgent]
    """The agent's class."""
    presets: Mapping[str, AgentConfig] | None
    """The agent's presets (name → config), or None: the config's defaults."""
    default_preset: str | None
    """Preset used when none is given."""
    options_full: TrainingOptions
    """Training options of a real run."""
    options_quick: TrainingOptions
    """Training options with ``RLCOURSE_QUICK=1`` or ``--quick`` (seconds)."""
    preset_options: tuple[tuple[str, TrainingOptions], ...] = ()
    """Full training options that replace ``options_full`` for particular presets."""
    matlab_rule: tuple[str, float] | None = None
    """MATLAB's stop rule (criteria, value) for this task, reported even when the preset's
    options stop on something else (see ``first_meets_matlab_rule``)."""
    evaluation_episodes: int = 1
    """Deterministic evaluation episodes (ignored when ``evaluation_reset_options`` is set)."""
    evaluation_reset_options: tuple[dict[str, Any], ...] | None = None
    """One evaluation episode per entry, reset with these options."""
    evaluation_max_steps: int | None = None
    """Cut evaluation episodes after this many steps (CliffWalking has no time limit)."""
    stop_value: float | None = None
    """The stop threshold drawn on training plots."""
    optimum: float | None = None
    """The best known return (``rlcourse.references``), drawn on training plots."""
    description: str = ""
    """One line for ``--help``."""
    env_kwargs: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    """Arguments of ``gym.make(env_id, ...)``, e.g. ``{"observation": "radar"}``."""
    episode_metrics: Callable[[Trajectory], Mapping[str, float]] | None = None
    """Measures of an evaluation episode beside its return (name → value), e.g.
    ``rlcourse.acc_metrics.intrusion``; ``evaluate`` reports each as a list, one per episode."""

    def make_env(self, **kwargs: Any) -> gym.Env:
        """A fresh environment of this task (``kwargs`` override ``env_kwargs``)."""
        import rlcourse.envs  # noqa: F401  (registers the course's environments)

        return gym.make(self.env_id, **{**self.env_kwargs, **kwargs})

    def preset_names(self) -> list[str]:
        """Names accepted by ``make_agent(preset=...)``."""
        return sorted(self.presets) if self.presets else []

    def config(self, preset: str | None = None) -> Any:
        """The config of ``preset`` (default: ``default_preset``), or None for the defaults."""
        preset = preset or self.default_preset
        if self.presets is None:
            if preset is not None:
                raise ValueError(f"task {self.name!r} has no presets; got preset {preset!r}")
            return None
        if preset not in self.presets:
            raise ValueError(
                f"unknown preset {preset!r} for {self.name!r}: use one of {sorted(self.presets)}"
            )
        return self.presets[preset]

    def make_agent(
        self, preset: str | None = None, seed: int = 0, config: Any = None, **agent_kwargs: Any
    ) -> Any:
        """A new agent for this task's spaces; ``agent_kwargs`` are function overrides."""
        env = self.make_env()
        try:
            config = config if config is not None else self.config(preset)
            return self.agent_class(
                env.observation_space, env.action_space, config=config, seed=seed, **agent_kwargs
            )
        finally:
            env.close()

    def options(self, quick: bool | None = None, preset: str | None = None) -> TrainingOptions:
        """The training options: quick ones when ``quick`` (default: ``RLCOURSE_QUICK``)."""
        if quick_mode() if quick is None else quick:
            return self.options_quick
        return dict(self.preset_options).get(preset or self.default_preset or "", self.options_full)

    def first_meets_matlab_rule(self, history: TrainingHistory) -> dict[str, Any] | None:
        """When ``history`` first met ``matlab_rule``: episodes, steps, wall time; else None."""
        if self.matlab_rule is None:
            return None
        criteria, value = self.matlab_rule
        for n in range(1, history.episodes + 1):
            metric = stop_metric(criteria, MATLAB_AVERAGING_WINDOW, history, episodes=n)
            if metric is not None and metric >= value:
                return {
                    "criteria": criteria,
                    "value": value,
                    "episodes": n,
                    "steps": int(sum(history.steps[:n])),
                    "wall_time_s": round(history.elapsed[n - 1], 2),
                }
        return {"criteria": criteria, "value": value, "episodes": None}

    def train(
        self,
        agent: Any,
        options: TrainingOptions | None = None,
        *,
        seed: int = 0,
        progress: bool = True,
        live_plot: Any = None,
    ) -> TrainingHistory:
        """``rlcourse.training.train`` on a fresh env of this task."""
        env = self.make_env()
        try:
            options = options if options is not None else self.options()
            return train(agent, env, options, seed=seed, progress=progress, live_plot=live_plot)
        finally:
            env.close()

    def evaluate(self, agent: Any, *, seed: int = 0, episodes: int | None = None) -> dict[str, Any]:
        """Deterministic evaluation: ``{"return": mean, "returns": [...], ...}``.

        ACC: one episode per lead start in ``ACC_LEAD_STARTS``, plus ``"return_80m"``
        (MATLAB's demonstration start) and, per start like ``"returns"``, ``"time_inside_s"``
        and ``"max_intrusion_m"`` (``episode_metrics``). Other tasks: ``episodes`` seeded
        episodes.
        """
        measured: list[Mapping[str, float]] = []  # one entry per episode

        def measure(trajectory: Trajectory) -> None:
            measured.append(self.episode_metrics(trajectory))

        env = self.make_env()
        try:
            if self.evaluation_reset_options:
                n = len(self.evaluation_reset_options)
                reset_options = self.evaluation_reset_options
            else:
                n, reset_options = episodes or self.evaluation_episodes, None
            returns = evaluate(
                agent,
                env,
                episodes=n,
                seed=seed,
                reset_options=reset_options,
                max_steps=self.evaluation_max_steps,
                on_episode=None if self.episode_metrics is None else measure,
            )
        finally:
            env.close()
        result: dict[str, Any] = {"return": float(np.mean(returns)), "returns": returns}
        for key in measured[0] if measured else ():
            result[key] = [metrics[key] for metrics in measured]
        if self.evaluation_reset_options:
            result["reset_options"] = list(self.evaluation_reset_options)
            for options, value in zip(self.evaluation_reset_options, returns, strict=True):
                if options.get("x0_lead") == 80.0:
                    result["return_80m"] = value
        return result


def _opts(**kwargs: Any) -> TrainingOptions:
    return TrainingOptions(**kwargs)


_PENDULUM_DQN_MATLAB = _opts(
    max_episodes=1000, max_steps_per_episode=500, stop_criteria="AverageReward", stop_value=-1100.0
)
_PENDULUM_DDPG_MATLAB = _opts(
    max_episodes=5000, max_steps_per_episode=400, stop_criteria="AverageReward", stop_value=-740.0
)
# The tuned DQN swing-up stops on MATLAB's rule *and*, like MATLAB R2024a's evaluator-based
# examples, on one greedy evaluation episode per training episode (the start is fixed, so one
# suffices) returning at least -750: the agent it ends with is then a good one.
_PENDULUM_DQN_TUNED = _opts(
    max_episodes=300,
    max_steps_per_episode=500,
    stop_criteria=("AverageReward", "EvaluationStatistic"),
    stop_value=(-1100.0, -750.0),
    evaluation_episodes=1,
    evaluation_frequency=1,
)
_ACC_MATLAB = _opts(
    max_episodes=5000, max_steps_per_episode=600, stop_criteria="EpisodeReward", stop_value=260.0
)
# The tuned ACC run trains a fixed budget and keeps the agent of its best greedy evaluation on
# the validation starts: MATLAB's rule (one episode ≥ 260) fires only on starts near 41 m, so
# it says little about the other starts (see notebook 05); it is still reported.
_ACC_TUNED = _opts(
    max_episodes=150,
    max_steps_per_episode=600,
    stop_criteria=None,
    evaluation_episodes=len(ACC_VALIDATION_STARTS),
    evaluation_frequency=2,
    evaluation_reset_options=tuple({"x0_lead": x} for x in ACC_VALIDATION_STARTS),
    keep_best=True,
)

_ACC_DDPG = Task(
    name="acc-ddpg",
    env_id="rlcourse/AdaptiveCruiseControl-v0",
    agent_class=DDPGAgent,
    presets=DDPG_PRESETS,
    default_preset="acc",
    options_full=_ACC_MATLAB,
    matlab_rule=("EpisodeReward", 260.0),
    options_quick=_opts(max_episodes=2, max_steps_per_episode=600, stop_criteria=None),
    preset_options=(("acc", _ACC_TUNED),),
    evaluation_reset_options=tuple({"x0_lead": x} for x in ACC_LEAD_STARTS),
    episode_metrics=intrusion,
    stop_value=260.0,
    optimum=ACC_BEST_KNOWN_MEAN,
    description="DDPG adaptive cruise control (MATLAB stop: one episode ≥ 260)",
)

TASKS: dict[str, Task] = {
    task.name: task
    for task in [
        Task(
            name="cliffwalking-qlearning",
            env_id="CliffWalking-v1",
            agent_class=QLearningAgent,
            presets=None,
            default_preset=None,
            options_full=_opts(max_episodes=500, max_steps_per_episode=500, stop_criteria=None),
            options_quick=_opts(max_episodes=300, max_steps_per_episode=500, stop_criteria=None),
            evaluation_max_steps=100,
            optimum=-13.0,
            description="tabular Q-learning on CliffWalking (off-policy: the cliff-edge path)",
        ),
        Task(
            name="cliffwalking-sarsa",
            env_id="CliffWalking-v1",
            agent_class=SarsaAgent,
            presets=None,
            default_preset=None,
            options_full=_opts(max_episodes=500, max_steps_per_episode=500, stop_criteria=None),
            options_quick=_opts(max_episodes=300, max_steps_per_episode=500, stop_criteria=None),
            evaluation_max_steps=100,
            optimum=-13.0,
            description="tabular SARSA on CliffWalking (on-policy: the safer path)",
        ),
        Task(
            name="cartpole-reinforce",
            env_id="CartPole-v1",
            agent_class=ReinforceAgent,
            presets=REINFORCE_PRESETS,
            default_preset="cartpole",
            options_full=_opts(
                max_episodes=1000,
                stop_criteria="AverageReward",
                stop_value=475.0,
                score_averaging_window=10,
            ),
            options_quick=_opts(max_episodes=30, stop_criteria=None),
            evaluation_episodes=5,
            stop_value=475.0,
            optimum=500.0,
            description="REINFORCE (policy gradient, returns-to-go) on CartPole-v1",
        ),
        Task(
            name="cartpole-dqn",
            env_id="CartPole-v1",
            agent_class=DQNAgent,
            presets=DQN_PRESETS,
            default_preset="cartpole",
            options_full=_opts(
                max_episodes=500,
                stop_criteria="AverageReward",
                stop_value=475.0,
                score_averaging_window=10,
            ),
            options_quick=_opts(max_episodes=20, stop_criteria=None),
            evaluation_episodes=5,
            stop_value=475.0,
            optimum=500.0,
            description="DQN on CartPole-v1",
        ),
        Task(
            name="pendulum-dqn",
            env_id="rlcourse/PendulumSwingUpDiscrete-v0",
            agent_class=DQNAgent,
            presets=DQN_PRESETS,
            default_preset="pendulum",
            options_full=_PENDULUM_DQN_MATLAB,
            options_quick=_opts(max_episodes=3, stop_criteria=None),
            preset_options=(("pendulum", _PENDULUM_DQN_TUNED),),
            matlab_rule=("AverageReward", -1100.0),
            stop_value=-1100.0,
            optimum=PENDULUM_BEST_KNOWN,
            description="DQN swing-up, torques {-2, 0, 2}: stops at average of 5 ≥ -1100 "
            "(MATLAB) and a greedy episode ≥ -750",
        ),
        Task(
            name="pendulum-ddpg",
            env_id="rlcourse/PendulumSwingUp-v0",
            agent_class=DDPGAgent,
            presets=DDPG_PRESETS,
            default_preset="pendulum",
            options_full=_PENDULUM_DDPG_MATLAB,
            matlab_rule=("AverageReward", -740.0),
            options_quick=_opts(max_episodes=3, stop_criteria=None),
            stop_value=-740.0,
            optimum=PENDULUM_BEST_KNOWN,
            description="DDPG swing-up, torque in [-2, 2] (MATLAB stop: average of 5 ≥ -740)",
        ),
        _ACC_DDPG,
        dataclasses.replace(
            _ACC_DDPG,
            name="acc-ddpg-radar",
            env_kwargs={"observation": "radar"},
            default_preset="acc-radar",
            preset_options=(("acc-radar", _ACC_TUNED),),
            description="acc-ddpg observing also the radar's d_rel − d_safe and v_lead − v_ego",
        ),
    ]
}


def names() -> list[str]:
    """The registered task names."""
    return list(TASKS)


def get(name: str) -> Task:
    """The task called ``name``; a clear error lists the known ones."""
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}: choose one of {', '.join(TASKS)}")
    return TASKS[name]
