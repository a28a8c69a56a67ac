"""Train an agent on an environment and simulate a policy: the Python version of MATLAB's
``train(agent, env, rlTrainingOptions(...))`` and ``sim(env, agent)``.

``train`` runs episodes, hands every transition to ``agent.observe`` (the agent learns when
it decides to), shows a tqdm bar and, in a notebook, a live plot like MATLAB's Episode
Manager, and stops on MATLAB's stop criteria. It returns a ``TrainingHistory``.
``simulate`` runs one deterministic episode of any object with ``act(obs, explore=False)``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from rlcourse.progress import progress_bar

__all__ = [
    "TrainingOptions",
    "TrainingHistory",
    "TrainingDivergedError",
    "Trajectory",
    "train",
    "simulate",
    "evaluate",
    "run_episode",
    "stop_metric",
    "STOP_CRITERIA",
]

StopCriteria = Literal[
    "AverageReward",
    "EpisodeReward",
    "AverageSteps",
    "GlobalStepCount",
    "EpisodeCount",
    "EvaluationStatistic",
]
STOP_CRITERIA: tuple[str, ...] = StopCriteria.__args__  # type: ignore[attr-defined]  # Literal


class TrainingDivergedError(RuntimeError):
    """The loss or a network parameter became NaN or infinite during training."""


@dataclasses.dataclass
class TrainingOptions:
    """Settings of ``train``, mirroring MATLAB's ``rlTrainingOptions`` (same defaults)."""

    max_episodes: int = 500
    """Episodes to run at most (MaxEpisodes)."""
    max_steps_per_episode: int = 500
    """Steps after which an episode is cut (MaxStepsPerEpisode). The cut is a truncation:
    the agent still bootstraps from the last state. The env's own time limit also applies."""
    score_averaging_window: int = 5
    """Episodes in the running average of rewards and steps (ScoreAveragingWindowLength)."""
    stop_criteria: StopCriteria | tuple[StopCriteria, ...] | None = "AverageSteps"
    """What to compare with ``stop_value`` after every episode (StopTrainingCriteria):
    "AverageReward", "EpisodeReward", "AverageSteps", "GlobalStepCount", "EpisodeCount",
    "EvaluationStatistic" (the mean return of the last evaluation), or None (run all
    episodes). Training stops when the value is ≥ ``stop_value``. The averages only count
    once a full window of episodes exists. A tuple of criteria (with a tuple of values) stops
    when all of them hold, e.g. ``("AverageReward", "EvaluationStatistic")``."""
    stop_value: float | tuple[float, ...] = 500.0
    """Threshold for ``stop_criteria`` (StopTrainingValue); a tuple for a tuple of criteria."""
    evaluation_episodes: int | None = None
    """Deterministic (greedy) evaluation episodes run every ``evaluation_frequency`` training
    episodes (rlEvaluator NumEpisodes); None: no evaluation."""
    evaluation_frequency: int = 10
    """Training episodes between evaluations (rlEvaluator EvaluationFrequency)."""
    evaluation_reset_options: tuple[dict[str, Any], ...] | None = None
    """Reset options of the evaluation episodes, used in turn (e.g. ACC lead-car starts
    ``({"x0_lead": 41.0}, {"x0_lead": 50.0}, ...)``); None: the env's own reset."""
    evaluation_seed: int = 1_000_000
    """Evaluation episode k resets its env with seed ``evaluation_seed + k``."""
    keep_best: bool = False
    """At the end, put the agent back as it was after its best evaluation (MATLAB saves such
    agents with SaveAgentCriteria "EvaluationStatistic"); needs ``evaluation_episodes``."""

    def __post_init__(self) -> None:
        for name in ("max_episodes", "max_steps_per_episode", "score_averaging_window"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        criteria, values = self.stop_rules()
        for name in criteria:
            if name not in STOP_CRITERIA:
                raise ValueError(
                    f"unknown stop_criteria {name!r}: use one of {STOP_CRITERIA} or None"
                )
        if len(values) != len(criteria):
            raise ValueError(
                f"{len(criteria)} stop criteria need {len(criteria)} stop values, got {values!r}"
            )
        if "EvaluationStatistic" in criteria and not self.evaluation_episodes:
            raise ValueError("stop_criteria='EvaluationStatistic' needs evaluation_episodes ≥ 1")
        if self.keep_best and not self.evaluation_episodes:
            raise ValueError("keep_best=True needs evaluation_episodes ≥ 1 to know which is best")

    def stop_rules(self) -> tuple[tuple[str, ...], tuple[float, ...]]:
        """The stop criteria and their values as two tuples (empty when there is none)."""
        if self.stop_criteria is None:
            return (), ()
        if isinstance(self.stop_criteria, str):
            criteria: tuple[str, ...] = (self.stop_criteria,)
        else:
            criteria = tuple(self.stop_criteria)
        values = (
            self.stop_value if isinstance(self.stop_value, tuple | list) else (self.stop_value,)
        )
        return criteria, tuple(float(v) for v in values)


@dataclasses.dataclass
class TrainingHistory:
    """What ``train`` records, one entry per episode (MATLAB's trainStats)."""

    episode_rewards: list[float] = dataclasses.field(default_factory=list)
    """Total reward of each training episode (with exploration)."""
    average_rewards: list[float] = dataclasses.field(default_factory=list)
    """Mean of the last ``score_averaging_window`` episode rewards."""
    q0: list[float] = dataclasses.field(default_factory=list)
    """The critic's estimate of the return from each episode's first observation."""
    losses: list[float] = dataclasses.field(default_factory=list)
    """Mean of the agent's logged "loss" in each episode (its learning step's), NaN if none."""
    steps: list[int] = dataclasses.field(default_factory=list)
    """Steps of each episode."""
    elapsed: list[float] = dataclasses.field(default_factory=list)
    """Wall time in seconds from the start of training to the end of each episode."""
    logs: dict[str, list[float]] = dataclasses.field(default_factory=dict)
    """Per-episode means of every value the agent logged (loss, epsilon, ...)."""
    evaluations: list[tuple[int, float]] = dataclasses.field(default_factory=list)
    """(episodes trained so far, mean deterministic return) of each evaluation."""
    best_evaluation: tuple[int, float] | None = None
    """The evaluation the agent was restored to by ``keep_best`` (None: not used)."""
    total_steps: int = 0
    """Environment steps over all episodes."""
    wall_time: float = 0.0
    """Seconds the whole training took."""
    stop_reason: str = ""
    """Why training ended, e.g. "AverageReward -1087.2 >= -1100" or "max_episodes reached"."""

    @property
    def episodes(self) -> int:
        """Number of episodes run."""
        return len(self.episode_rewards)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (for JSON)."""
        return dataclasses.asdict(self)


@dataclasses.dataclass
class Trajectory:
    """One simulated episode."""

    observations: np.ndarray
    """(T + 1, *obs_shape): the start observation and the one after every step."""
    actions: np.ndarray
    """(T, *action_shape): the actions taken."""
    rewards: np.ndarray
    """(T,): the rewards received."""
    infos: list[dict[str, Any]]
    """The env's info dict after reset and after every step (T + 1 entries)."""
    terminated: bool
    """True if the episode reached a terminal state."""
    truncated: bool
    """True if it was cut by a time limit or ``max_steps``."""

    @property
    def total_reward(self) -> float:
        """Sum of the rewards (the episode return)."""
        return float(np.sum(self.rewards))

    def __len__(self) -> int:
        return len(self.rewards)


def simulate(
    policy: Any,
    env: gym.Env,
    *,
    max_steps: int | None = None,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
) -> Trajectory:
    """Run one episode with ``policy.act(obs, explore=False)`` and record it (MATLAB's ``sim``).

    ``policy`` is any object with ``act(obs, explore=False)``; one that keeps state across an
    episode (an agent, a sequence of actions) also has ``begin_episode()``, called after the
    reset. ``max_steps`` cuts the episode (MATLAB's MaxSteps); the env's time limit also
    applies. ``seed`` and ``options`` go to ``env.reset`` (e.g. ``options={"x0_lead": 80.0}``).
    """
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "begin_episode"):
        policy.begin_episode()
    observations, actions, rewards, infos = [obs], [], [], [info]
    terminated = truncated = False
    while not (terminated or truncated):
        action = policy.act(obs, explore=False)
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        actions.append(action)
        rewards.append(float(reward))
        infos.append(info)
        if max_steps is not None and len(rewards) >= max_steps:
            truncated = truncated or not terminated
            break
    return Trajectory(
        observations=np.asarray(observations),
        actions=np.asarray(actions),
        rewards=np.asarray(rewards, dtype=np.float64),
        infos=infos,
        terminated=bool(terminated),
        truncated=bool(truncated),
    )


def evaluate(
    policy: Any,
    env: gym.Env,
    *,
    episodes: int = 1,
    seed: int | None = None,
    reset_options: tuple[dict[str, Any], ...] | list[dict[str, Any]] | None = None,
    max_steps: int | None = None,
    on_episode: Callable[[Trajectory], Any] | None = None,
) -> list[float]:
    """Deterministic returns of ``episodes`` simulated episodes.

    Episode k resets with seed ``seed + k`` (if a seed is given) and with
    ``reset_options[k % len(reset_options)]`` (if given). ``on_episode(trajectory)`` is
    called after each episode with its ``Trajectory`` (e.g. to measure more than the return).
    """
    returns = []
    for k in range(episodes):
        options = reset_options[k % len(reset_options)] if reset_options else None
        episode_seed = None if seed is None else seed + k
        trajectory = simulate(policy, env, max_steps=max_steps, seed=episode_seed, options=options)
        returns.append(trajectory.total_reward)
        if on_episode is not None:
            on_episode(trajectory)
    return returns


def _snapshot(agent: Any) -> dict[str, Any]:
    """A deep copy of the agent's state without its experience buffer (for ``keep_best``)."""
    state = {k: v for k, v in agent.state_dict().items() if k != "buffer"}
    return copy.deepcopy(state)


def _check_values(values: dict[str, float], where: str) -> None:
    """Stop on a logged value (a loss) that is NaN or infinite."""
    for name, value in values.items():
        if not math.isfinite(value):
            raise TrainingDivergedError(
                f"training diverged {where}: {name} is {value}. Check your loss/target functions, "
                "or lower the learning rate or enable gradient clipping"
            )


def _check_agent(agent: Any, where: str) -> None:
    """Stop when the agent reports a learnt value (a weight, a Q entry) that is not finite."""
    what = agent.nonfinite()
    if what is not None:
        raise TrainingDivergedError(
            f"training diverged {where}: {what} holds NaN or inf. Lower the learning rate or "
            "enable gradient clipping"
        )


def _stop_reason(options: TrainingOptions, history: TrainingHistory) -> str | None:
    """Why to stop now (every criterion holds), or None to continue."""
    criteria, values = options.stop_rules()
    reasons = []
    for name, value in zip(criteria, values, strict=True):
        metric = stop_metric(name, options.score_averaging_window, history)
        if metric is None or metric < value:
            return None
        reasons.append(f"{name} {metric:.4g} >= {value:g}")
    return " and ".join(reasons) if reasons else None


def stop_metric(
    criteria: str, window: int, history: TrainingHistory, episodes: int | None = None
) -> float | None:
    """The value a stop criterion compares with its stop value, after the first ``episodes``
    episodes of ``history`` (default: all); None while an average lacks a full ``window``."""
    n = history.episodes if episodes is None else episodes
    full_window = n >= window
    if criteria == "AverageReward":  # mean of the last `window` episode rewards
        return float(np.mean(history.episode_rewards[n - window : n])) if full_window else None
    if criteria == "AverageSteps":
        return float(np.mean(history.steps[n - window : n])) if full_window else None
    if criteria == "EpisodeReward":
        return history.episode_rewards[n - 1] if n else None
    if criteria == "GlobalStepCount":
        return float(sum(history.steps[:n]))
    if criteria == "EpisodeCount":
        return float(n)
    if criteria == "EvaluationStatistic":
        done = [value for episode, value in history.evaluations if episode <= n]
        return done[-1] if done else None
    return None


def _make_live_plot(live_plot: Any, options: TrainingOptions) -> Any:
    if live_plot is False:
        return None
    from rlcourse.plotting import training as training_plots

    if live_plot is None:
        if not training_plots.in_notebook():
            return None
        live_plot = True
    if live_plot is True:
        criteria, values = options.stop_rules()
        rewards = [v for c, v in zip(criteria, values, strict=True) if "Reward" in c]
        stop = rewards[0] if rewards else None
        return training_plots.LivePlot(stop_value=stop)
    return live_plot  # an object with update(history) and close()


@dataclasses.dataclass
class _Episode:
    """What one training episode gave: its return, steps, Q0 and the means of the logs."""

    reward: float
    steps: int
    q0: float
    means: dict[str, float]


def run_episode(
    agent: Any, env: gym.Env, options: TrainingOptions, episode: int, seed: int | None
) -> _Episode:
    """One exploring episode: every transition goes to ``agent.observe`` (it learns when it
    decides to), then ``agent.end_episode``; a logged value or a learnt one that stops being
    finite raises ``TrainingDivergedError``."""
    obs, _ = env.reset(seed=seed)
    agent.begin_episode()
    q0 = float(agent.q0(obs))
    episode_reward, steps, logs = 0.0, 0, defaultdict(list)
    for step in range(1, options.max_steps_per_episode + 1):
        action = agent.act(obs, explore=True)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        # the episode cut of max_steps_per_episode is a truncation: still bootstrap
        truncated = truncated or step == options.max_steps_per_episode
        log = agent.observe(obs, action, float(reward), next_obs, terminated, truncated)
        for key, value in log.items():
            logs[key].append(float(value))
        _check_values(log, f"in episode {episode}, step {step}")
        episode_reward += float(reward)
        steps += 1
        obs = next_obs
        if terminated or truncated:
            break
    for key, value in agent.end_episode().items():
        logs[key].append(float(value))
    means = {k: float(np.mean(v)) for k, v in logs.items()}
    _check_values(means, f"in episode {episode}")
    _check_agent(agent, f"in episode {episode}")
    return _Episode(episode_reward, steps, q0, means)


def _record(history: TrainingHistory, result: _Episode, window: int) -> None:
    """Append one episode to ``history`` (a log the agent skipped this episode is NaN)."""
    episode = history.episodes + 1
    history.episode_rewards.append(result.reward)
    history.average_rewards.append(float(np.mean(history.episode_rewards[-window:])))
    history.q0.append(result.q0)
    history.losses.append(result.means.get("loss", float("nan")))
    history.steps.append(result.steps)
    history.total_steps += result.steps
    for key, value in result.means.items():
        history.logs.setdefault(key, [float("nan")] * (episode - 1)).append(value)
    for values in history.logs.values():
        if len(values) < episode:
            values.append(float("nan"))


class _Evaluation:
    """The greedy evaluations during training (MATLAB's rlEvaluator) and, for ``keep_best``,
    the agent's state after the best one."""

    def __init__(self, options: TrainingOptions, eval_env: gym.Env) -> None:
        self.options, self.env = options, eval_env
        self.best: tuple[tuple[int, float], dict[str, Any]] | None = None

    def after(self, episode: int, agent: Any, history: TrainingHistory) -> None:
        """Evaluate when ``episode`` is due; remember the best state if asked to."""
        o = self.options
        if episode % o.evaluation_frequency != 0:
            return
        returns = evaluate(
            agent,
            self.env,
            episodes=o.evaluation_episodes,
            seed=o.evaluation_seed,
            reset_options=o.evaluation_reset_options,
            max_steps=o.max_steps_per_episode,
        )
        history.evaluations.append((episode, float(np.mean(returns))))
        if o.keep_best and (self.best is None or history.evaluations[-1][1] > self.best[0][1]):
            self.best = (history.evaluations[-1], _snapshot(agent))

    def restore_best(self, agent: Any, history: TrainingHistory) -> None:
        """Put the agent back as it was after its best evaluation (``keep_best``)."""
        if self.best is not None:
            history.best_evaluation, state = self.best
            agent.load_state_dict(state)


def train(
    agent: Any,
    env: gym.Env,
    options: TrainingOptions | None = None,
    *,
    seed: int | None = 0,
    progress: bool = True,
    live_plot: Any = None,
    eval_env: gym.Env | None = None,
) -> TrainingHistory:
    """Train ``agent`` on ``env`` until a stop criterion fires or ``max_episodes`` ran.

    Parameters
    ----------
    agent
        Any object following ``rlcourse.agents.base.Agent``.
    env
        A Gymnasium environment; its action space must match the agent's.
    options
        ``TrainingOptions`` (MATLAB's rlTrainingOptions defaults when None).
    seed
        Seeds the env on the first episode (``env.reset(seed=seed)``) and restarts the agent's
        random stream (``agent.seed(seed)``): same seed, same machine → same history.
        None leaves both as they are (to continue a run).
    progress
        Show a tqdm bar with the episode, its reward and the running average.
    live_plot
        None: a live training plot in Jupyter notebooks only; True/False to force it on/off;
        or an object with ``update(history)`` and ``close()``.
    eval_env
        Environment for the evaluation episodes (default: a fresh ``gym.make(env.spec)``, so
        that seeding the evaluation episodes leaves the training env's random stream alone).

    Raises
    ------
    TrainingDivergedError
        When a logged loss or a learnt value (``agent.nonfinite()``) becomes NaN or infinite.
    """
    options = options if options is not None else TrainingOptions()
    if seed is not None:
        agent.seed(seed)
        env.action_space.seed(seed)
    history = TrainingHistory()
    plot = _make_live_plot(live_plot, options)
    evaluation = None
    if options.evaluation_episodes:
        if eval_env is None:
            eval_env = gym.make(env.spec) if env.spec is not None else env
        evaluation = _Evaluation(options, eval_env)
    start = time.perf_counter()
    bar = progress_bar(options.max_episodes, enabled=progress)
    try:
        for episode in range(1, options.max_episodes + 1):
            result = run_episode(agent, env, options, episode, seed if episode == 1 else None)
            _record(history, result, options.score_averaging_window)
            if evaluation is not None:
                evaluation.after(episode, agent, history)
            history.elapsed.append(time.perf_counter() - start)

            bar.update(1)
            postfix = {
                "reward": f"{result.reward:.1f}",
                "average": f"{history.average_rewards[-1]:.1f}",
            }
            bar.set_postfix(postfix, refresh=False)  # a plain dict keeps this order
            if plot is not None:
                plot.update(history)
            reason = _stop_reason(options, history)
            if reason is not None:
                history.stop_reason = reason
                break
        else:
            history.stop_reason = f"max_episodes ({options.max_episodes}) reached"
        if evaluation is not None:
            evaluation.restore_best(agent, history)
    finally:
        bar.close()
        history.wall_time = time.perf_counter() - start
        if plot is not None:
            if getattr(plot, "interval", None) is not None:  # a LivePlot: draw the final state
                plot.update(history, force=True)
            plot.close()
    return history
