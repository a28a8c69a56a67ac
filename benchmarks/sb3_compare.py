"""rlcourse against Stable-Baselines3 on the course's tasks, under MATLAB's stop rules.

One command per comparison (3 seeds in one run, torch on one thread for every learner)::

    nice -n 15 python -m benchmarks.sb3_compare pendulum-ddpg   # DDPG vs SB3 SAC, TD3, DDPG
    nice -n 15 python -m benchmarks.sb3_compare pendulum-dqn    # DQN vs SB3 DQN (discrete)
    nice -n 15 python -m benchmarks.sb3_compare acc-ddpg        # DDPG vs SB3 SAC, TD3 (ACC)
    nice -n 15 python -m benchmarks.sb3_compare pendulum-ddpg-variants   # the preset, varied
    nice -n 15 python -m benchmarks.sb3_compare pendulum-dqn-variants

Each run trains until the stop rule is met (MATLAB's: average of 5 episodes ≥ −740 for the
continuous swing-up, ≥ −1100 for the discrete one; one episode ≥ 260 for ACC) or until the
step cap, then evaluates the final policy deterministically (pendulum: from hanging; ACC: mean
over the lead starts 41, 50, …, 100 m). It prints a Markdown table and writes
``benchmarks/results/<task>.json`` and ``<task>.png`` (learning curves).

``--algos`` and ``--seeds`` run a subset; runs already in the JSON are kept unless
``--rerun``, so a comparison can be built up one job at a time on a busy machine.
SB3 is a benchmark-only dependency: ``pip install stable-baselines3==2.9.2``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from benchmarks.common import (
    ACC_ID,
    PENDULUM_DISCRETE_ID,
    PENDULUM_ID,
    RESULTS_DIR,
    RunRecord,
    StopRule,
    classical_controller,
    evaluation_return,
    load_records,
    optimum_return,
    plot_curves,
    results_table,
    save_records,
    single_thread,
)

# RL-Zoo's Pendulum-v1 settings (rl-baselines3-zoo hyperparams/{sac,td3,ddpg}.yml).
ZOO_SAC_PENDULUM: dict[str, Any] = {"learning_rate": 1e-3}
ZOO_TD3_PENDULUM: dict[str, Any] = {
    "gamma": 0.98,
    "buffer_size": 200_000,
    "learning_starts": 10_000,
    "noise_std": 0.1,
    "train_freq": 1,
    "gradient_steps": 1,
    "learning_rate": 1e-3,
    "policy_kwargs": {"net_arch": [400, 300]},
}
# No RL-Zoo entry exists for a discrete pendulum: Zoo's Acrobot-v1 DQN (a swing-up task too).
ZOO_DQN_ACROBOT: dict[str, Any] = {
    "learning_rate": 6.3e-4,
    "batch_size": 128,
    "buffer_size": 50_000,
    "learning_starts": 0,
    "gamma": 0.99,
    "target_update_interval": 250,
    "train_freq": 4,
    "gradient_steps": -1,
    "exploration_fraction": 0.12,
    "exploration_final_eps": 0.1,
    "policy_kwargs": {"net_arch": [256, 256]},
}


# One or two fields of the tuned preset changed (label -> overrides); "" is the preset itself.
DDPG_VARIANTS: dict[str, dict[str, Any]] = {
    "": {},
    ", γ = 0.995": {"gamma": 0.995},
    ", τ = 0.01": {"tau": 0.01},
    ", reward scale 0.1": {"reward_scale": 0.1},
    ", noise floor σ = 0.3": {"noise_std_min": 0.3},
    ", critic step 3e-3": {"critic_learning_rate": 3e-3},
    ", 3 updates per step": {"gradient_steps": 3},
    ", 64-64 nets, 3 updates per step": {
        "actor_hidden": (64, 64),
        "critic_hidden": (64, 64),
        "gradient_steps": 3,
    },
}
DQN_VARIANTS: dict[str, dict[str, Any]] = {
    "": {},
    ", γ = 0.995": {"gamma": 0.995},
    ", τ = 0.005": {"tau": 0.005},
    ", ε floor 0.05": {"epsilon_min": 0.05},
    ", 4 mini-batches per step": {"gradient_steps": 4},
}


@dataclass(frozen=True)
class Learner:
    """One algorithm of a comparison: how to build it and its env-step cap."""

    name: str
    cap: int
    kind: str  # "rlcourse-ddpg", "rlcourse-dqn", or an SB3 class name
    settings: dict[str, Any] = field(default_factory=dict)
    """SB3: the model's keyword arguments. rlcourse: {"preset": name}, and optionally
    {"overrides": {field: value}} to change fields of that preset (a variant)."""

    def overrides(self) -> dict[str, Any]:
        return dict(self.settings.get("overrides", {}))


@dataclass(frozen=True)
class Comparison:
    env_id: str
    rule: StopRule
    episode_steps: int
    learners: tuple[Learner, ...]
    ylim: tuple[float, float] | None = None


COMPARISONS: dict[str, Comparison] = {
    "pendulum-ddpg": Comparison(
        PENDULUM_ID,
        StopRule(-740.0, 5),
        400,
        (
            Learner("rlcourse DDPG", 60_000, "rlcourse-ddpg", {"preset": "pendulum"}),
            Learner("SB3 SAC", 30_000, "SAC", ZOO_SAC_PENDULUM),
            Learner("SB3 TD3", 60_000, "TD3", ZOO_TD3_PENDULUM),
            Learner("SB3 DDPG", 60_000, "DDPG", ZOO_TD3_PENDULUM),
        ),
        ylim=(-4500.0, -500.0),
    ),
    "pendulum-dqn": Comparison(
        PENDULUM_DISCRETE_ID,
        StopRule(-1100.0, 5),
        400,
        (
            Learner("rlcourse DQN", 100_000, "rlcourse-dqn", {"preset": "pendulum"}),
            Learner("SB3 DQN", 100_000, "DQN", ZOO_DQN_ACROBOT),
        ),
        ylim=(-4500.0, -500.0),
    ),
    "acc-ddpg": Comparison(
        ACC_ID,
        StopRule(260.0, 1),
        600,
        (
            # one cap for all: 60 episodes, the budget the SB3 runs could get on this machine
            Learner("rlcourse DDPG", 36_000, "rlcourse-ddpg", {"preset": "acc"}),
            Learner("SB3 SAC", 36_000, "SAC", ZOO_SAC_PENDULUM),
            Learner("SB3 TD3", 36_000, "TD3", ZOO_TD3_PENDULUM),
        ),
        ylim=(-3000.0, 500.0),
    ),
}


def _variants_of(task: str, variants: dict[str, dict[str, Any]]) -> Comparison:
    """``task``'s comparison with its rlcourse learner once per variant (label -> overrides of
    its preset) in place of all the learners: same rule, cap and evaluation."""
    base = COMPARISONS[task]
    first = base.learners[0]
    learners = tuple(
        replace(first, name=f"{first.name}{label}", settings={**first.settings, "overrides": o})
        for label, o in variants.items()
    )
    return replace(base, learners=learners)


# Do any of these end closer to the optimum at no more steps? (RESULTS.md, "Swing-up: how
# close to −680.2?")
COMPARISONS["pendulum-ddpg-variants"] = _variants_of("pendulum-ddpg", DDPG_VARIANTS)
COMPARISONS["pendulum-dqn-variants"] = _variants_of("pendulum-dqn", DQN_VARIANTS)


class _SB3Policy:
    """An SB3 model as a course policy (``act(obs, explore=False)``), for ``evaluate``."""

    def __init__(self, model: Any) -> None:
        self.model = model

    def act(self, obs: np.ndarray, explore: bool = False) -> Any:
        action, _ = self.model.predict(obs, deterministic=not explore)
        return action


def run_sb3(learner: Learner, comparison: Comparison, seed: int) -> RunRecord:
    """Train one SB3 model until the stop rule or the cap; record its curve and final return."""
    import stable_baselines3 as sb3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.noise import NormalActionNoise

    record = RunRecord(learner.name, seed)
    rule = comparison.rule

    class StopOnRule(BaseCallback):
        """Records each finished episode (from Monitor) and stops when the rule is met."""

        def _on_training_start(self) -> None:
            self.start, self.cpu_start = time.perf_counter(), time.process_time()

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", []):
                episode = info.get("episode")
                if episode is not None:
                    seconds = time.perf_counter() - self.start
                    cpu = time.process_time() - self.cpu_start
                    if record.record_episode(episode["r"], self.num_timesteps, seconds, cpu, rule):
                        return False  # MATLAB's stop rule met: end training here
            return True

    env = Monitor(gym.make(comparison.env_id))
    settings = dict(learner.settings)
    noise_std = settings.pop("noise_std", None)
    if noise_std is not None:
        n = env.action_space.shape[0]  # SB3 adds the noise to the action scaled to [-1, 1]
        settings["action_noise"] = NormalActionNoise(np.zeros(n), noise_std * np.ones(n))
    model = getattr(sb3, learner.kind)("MlpPolicy", env, seed=seed, device="cpu", **settings)
    start, cpu_start = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=learner.cap, callback=StopOnRule(), progress_bar=False)
    record.wall_time = time.perf_counter() - start
    record.cpu_time = time.process_time() - cpu_start
    record.total_steps = int(model.num_timesteps)
    record.final_return = evaluation_return(_SB3Policy(model), comparison.env_id)
    env.close()
    return record


class _CpuClock:
    """A stand-in for train's live plot that notes the process CPU time after each episode."""

    def __init__(self) -> None:
        self.cpu: list[float] = []

    def update(self, history: Any, force: bool = False) -> None:
        if not force:
            self.cpu.append(time.process_time())

    def close(self) -> None:
        pass


def run_rlcourse(learner: Learner, comparison: Comparison, seed: int) -> RunRecord:
    """Train a course agent with ``rlcourse.training.train`` under the same rule and cap."""
    from rlcourse.training import TrainingOptions, train

    env = gym.make(comparison.env_id)
    if learner.kind == "rlcourse-ddpg":
        from rlcourse.agents.ddpg import DDPG_PRESETS, DDPGAgent

        config = replace(DDPG_PRESETS[learner.settings["preset"]], **learner.overrides())
        agent = DDPGAgent(env.observation_space, env.action_space, config, seed=seed)
    else:
        from rlcourse.agents.dqn import DQN_PRESETS, DQNAgent

        config = replace(DQN_PRESETS[learner.settings["preset"]], **learner.overrides())
        agent = DQNAgent(env.observation_space, env.action_space, config, seed=seed)
    rule = comparison.rule
    options = TrainingOptions(
        max_episodes=learner.cap // comparison.episode_steps,
        max_steps_per_episode=comparison.episode_steps,
        score_averaging_window=rule.window,
        stop_criteria="AverageReward" if rule.window > 1 else "EpisodeReward",
        stop_value=rule.value,
    )
    clock = _CpuClock()
    cpu_start = time.process_time()
    history = train(agent, env, options, seed=seed, progress=False, live_plot=clock)
    record = RunRecord(learner.name, seed)
    record.cpu_time = time.process_time() - cpu_start
    steps = np.cumsum(history.steps)
    cpu = np.asarray(clock.cpu) - cpu_start
    for reward, step, seconds, c in zip(
        history.episode_rewards, steps, history.elapsed, cpu[: len(steps)], strict=True
    ):
        record.record_episode(reward, int(step), seconds, float(c), rule)
    record.total_steps, record.wall_time = int(history.total_steps), float(history.wall_time)
    record.final_return = evaluation_return(agent, comparison.env_id)
    env.close()
    return record


RUNNERS: dict[bool, Callable[[Learner, Comparison, int], RunRecord]] = {
    True: run_rlcourse,
    False: run_sb3,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("task", choices=sorted(COMPARISONS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--algos", nargs="+", default=None, help="subset, e.g. 'SB3 SAC'")
    parser.add_argument("--rerun", action="store_true", help="redo runs already in the JSON")
    parser.add_argument("--report-only", action="store_true", help="table and plot, no runs")
    parser.add_argument("--cap", type=int, default=None, help="override every step cap (smoke)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)

    single_thread()
    comparison = COMPARISONS[args.task]
    if args.cap is not None:
        comparison = replace(
            comparison, learners=tuple(replace(x, cap=args.cap) for x in comparison.learners)
        )
    path = args.out_dir / f"{args.task}.json"
    records = load_records(path)
    learners = [
        learner
        for learner in comparison.learners
        if args.algos is None or learner.name in args.algos or learner.kind in args.algos
    ]
    if not args.report_only:
        for learner in learners:
            for seed in args.seeds:
                done = [r for r in records if (r.algo, r.seed) == (learner.name, seed)]
                if done and not args.rerun:
                    continue
                records = [r for r in records if (r.algo, r.seed) != (learner.name, seed)]
                runner = RUNNERS[learner.kind.startswith("rlcourse")]
                record = runner(learner, comparison, seed)
                print(
                    f"{learner.name} seed {seed}: stop rule met at {record.stop_step} steps "
                    f"({record.stop_cpu} CPU s), {record.total_steps} steps in "
                    f"{record.wall_time:.0f} s ({record.cpu_time:.0f} CPU s), "
                    f"final return {record.final_return:.1f}",
                    flush=True,
                )
                records.append(record)
                save_records(path, args.task, records, {"rule": comparison.rule.describe()})

    optimum = optimum_return(comparison.env_id)
    classical = evaluation_return(classical_controller(comparison.env_id), comparison.env_id)
    order = {learner.name: i for i, learner in enumerate(comparison.learners)}
    records.sort(key=lambda r: (order.get(r.algo, 99), r.seed))
    caps = {learner.name: learner.cap for learner in comparison.learners}
    reference = comparison.learners[0].name
    print(f"\n## {args.task} on {comparison.env_id}: stop rule {comparison.rule.describe()}\n")
    print(results_table(records, reference, optimum, classical, caps))
    plot_curves(
        records,
        args.out_dir / f"{args.task}.png",
        f"{args.task}: {comparison.env_id}",
        comparison.rule,
        optimum,
        classical,
        comparison.ylim,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
