"""Where the course's presets depart from MATLAB's settings, measured over seeds 0, 1, 2.

For one task, the course's preset trains as shipped and with one group of MATLAB's values
put back at a time (the values come from the task's MATLAB preset, so they are not typed
twice); everything else stays as shipped. Each run uses the task's own training options, with
the episode budget cut to ``max_episodes``, and is then evaluated greedily as the task judges
its shipped agent (``Task.evaluate``)::

    OMP_NUM_THREADS=1 python -m benchmarks.experiment_departures pendulum-dqn
    OMP_NUM_THREADS=1 python -m benchmarks.experiment_departures pendulum-ddpg
    OMP_NUM_THREADS=1 python -m benchmarks.experiment_departures acc-ddpg

writes ``rlcourse/experiments/<task>-departures.json`` (``--out`` elsewhere; ``--seeds``,
``--max-episodes`` and ``--variants`` for a smoke run). On two cores, run two halves of the
variants at once and join them::

    ... pendulum-ddpg --variants "as shipped" "τ = 0.001 (MATLAB)" --out /tmp/a.json &
    ... pendulum-ddpg --variants "MATLAB's noise" "MATLAB's networks and learning settings" \
        --out /tmp/b.json
    python -m benchmarks.experiment_departures pendulum-ddpg --merge /tmp/a.json /tmp/b.json

The double-DQN and warm-up departures have experiments of their own
(``experiment_pendulum_dqn``, ``experiment_acc_warmup``).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any, NamedTuple

from rlcourse import experiments, tasks
from rlcourse.config import use_single_thread

SHIPPED = "as shipped"
DDPG_LEARNING = (
    "actor_hidden",
    "critic_hidden",
    "actor_learning_rate",
    "critic_learning_rate",
    "weight_decay",
    "buffer_size",
    "batch_size",
)
"""The DDPG settings that buy speed on a CPU: network sizes, step sizes, regularisation, buffer."""


class Study(NamedTuple):
    preset: str
    """The course's preset of the task."""
    matlab_preset: str
    """The preset that holds MATLAB's values."""
    groups: dict[str, tuple[str, ...]]
    """Variant label → the config fields set back to MATLAB's value together."""
    max_episodes: int
    """Episode budget per run (the run stops earlier if the task's stop rule is met)."""
    extra: dict[str, dict[str, Any]] = {}
    """Variant label → other values to try (not MATLAB's), e.g. a larger τ."""
    options: dict[str, Any] = {}
    """Training options replaced for every run (e.g. a sparser greedy evaluation)."""


STUDIES: dict[str, Study] = {
    # The three departures of notebook 04's DQN that are not about speed are γ (question 4.4),
    # double DQN (experiment_pendulum_dqn) and ε_min (here); the rest buy speed, as one group.
    "pendulum-dqn": Study(
        preset="pendulum",
        matlab_preset="pendulum-matlab",
        groups={
            "ε_min = 0.01 (MATLAB)": ("epsilon_min",),
            "MATLAB's critic and learning settings": (
                "hidden_sizes",
                "learning_rate",
                "batch_size",
                "buffer_size",
                "learning_starts",
                "gradient_steps",
                "tau",
                "epsilon_decay",
                "max_grad_norm",
            ),
        },
        max_episodes=40,
    ),
    "pendulum-ddpg": Study(
        preset="pendulum",
        matlab_preset="pendulum-matlab",
        groups={
            "τ = 0.001 (MATLAB)": ("tau",),
            "MATLAB's noise": ("noise_std", "ou_theta", "noise_std_decay", "noise_std_min"),
            "MATLAB's networks and learning settings": (
                *DDPG_LEARNING,
                "max_grad_norm",
                "learning_starts",
                "gradient_steps",
                "obs_scale",
            ),
        },
        extra={"τ = 0.05": {"tau": 0.05}},  # a faster target than the preset's, for 03's sweep
        max_episodes=25,
    ),
    # The warm-up (learning_starts, warmup_gains) is experiment_acc_warmup's.
    "acc-ddpg": Study(
        preset="acc",
        matlab_preset="acc-matlab",
        groups={
            "MATLAB's noise (σ = 0.6)": ("noise_std", "noise_std_decay", "noise_std_min"),
            "MATLAB's networks and learning settings": (
                *DDPG_LEARNING,
                "tau",
                "obs_offset",
                "obs_scale",
            ),
        },
        max_episodes=20,
        options={"evaluation_frequency": 5},
    ),
}


def variants(task: tasks.Task, study: Study) -> dict[str, dict[str, Any]]:
    """Variant label → the fields it changes (MATLAB's values, or the study's extras)."""
    ours, matlab = task.config(study.preset), task.config(study.matlab_preset)
    changed: dict[str, dict[str, Any]] = {SHIPPED: {}}
    for label, fields in study.groups.items():
        changed[label] = {
            f: getattr(matlab, f) for f in fields if getattr(matlab, f) != getattr(ours, f)
        }
        if not changed[label]:
            raise ValueError(f"{label}: the preset already has MATLAB's values of {fields}")
    changed.update(study.extra)
    return changed


def merge(paths: list[str]) -> experiments.Experiment:
    """One experiment from runs of disjoint variants with the same settings and seeds."""
    parts = [experiments.load(p) for p in paths]
    first = parts[0]
    fixed = {k: v for k, v in first.settings.items() if k not in ("changed", "cpu_seconds")}
    for part in parts[1:]:
        same = {k: v for k, v in part.settings.items() if k not in ("changed", "cpu_seconds")}
        if part.name != first.name or part.seeds != first.seeds or same != fixed:
            raise SystemExit(f"{part.name}: other task, seeds or settings than {paths[0]}")
        if set(part.variants) & set(first.variants):
            raise SystemExit(f"{part.name}: variants {part.variants} overlap {first.variants}")
        first.histories.update(part.histories)
        first.evaluations.update(part.evaluations)
        first.settings["changed"].update(part.settings["changed"])
        first.settings["cpu_seconds"] += part.settings["cpu_seconds"]
    task = first.settings["task"]
    order = list(variants(tasks.get(task), STUDIES[task]))
    first.histories = {k: first.histories[k] for k in order if k in first.histories}
    first.evaluations = {k: first.evaluations[k] for k in first.histories}
    first.settings["changed"] = {k: first.settings["changed"][k] for k in first.histories}
    return first


def _jsonable(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", choices=sorted(STUDIES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--max-episodes", type=int, default=None)
    parser.add_argument("--variants", nargs="+", default=None, help="a subset of the labels")
    parser.add_argument("--out", default=None, help="file to write (default: the shipped one)")
    parser.add_argument("--merge", nargs="+", default=None, help="join files of disjoint variants")
    args = parser.parse_args()
    if args.merge:
        print(f"wrote {experiments.save(merge(args.merge), args.out)}")
        return
    use_single_thread()
    task, study = tasks.get(args.task), STUDIES[args.task]
    max_episodes = args.max_episodes or study.max_episodes
    options = dataclasses.replace(
        task.options(quick=False, preset=study.preset), max_episodes=max_episodes, **study.options
    )
    changed = {
        label: fields
        for label, fields in variants(task, study).items()
        if args.variants is None or label in args.variants
    }
    configs = {
        label: dataclasses.replace(task.config(study.preset), **fields)
        for label, fields in changed.items()
    }

    def train(config, seed):
        agent = task.make_agent(seed=seed, config=config)
        start = time.process_time()
        history = task.train(agent, options, seed=seed, progress=False)
        evaluation = task.evaluate(agent)["return"]
        cpu = time.process_time() - start
        print(f"  seed {seed}: {history.episodes} episodes, {cpu:.0f} CPU s, "
              f"greedy return {evaluation:.1f} ({history.stop_reason})", flush=True)  # fmt: skip
        return history, evaluation

    start = time.process_time()
    exp = experiments.run(
        f"{args.task}-departures",
        configs,
        train,
        seeds=args.seeds,
        description=f"{args.task}: the course's preset against MATLAB's settings, group by group",
        command=f"OMP_NUM_THREADS=1 python -m benchmarks.experiment_departures {args.task}",
        settings={
            "task": args.task,
            "preset": study.preset,
            "matlab_preset": study.matlab_preset,
            "changed": {k: {f: _jsonable(v) for f, v in c.items()} for k, c in changed.items()},
            "max_episodes": max_episodes,
            "stop_rule": f"{options.stop_criteria} {options.stop_value}",
            "evaluation": "Task.evaluate: the greedy return the shipped agent is judged by",
        },
        out=args.out,
    )
    exp.settings["cpu_seconds"] = round(time.process_time() - start, 1)
    experiments.save(exp, args.out)
    for label in exp.variants:
        episodes = [h.episodes for h in exp.histories[label]]
        returns = [round(x, 1) for x in exp.final(label)]
        print(f"{label:40s} episodes {episodes}, greedy returns {returns}, "
              f"median {exp.median(label):.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
