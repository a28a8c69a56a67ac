"""Notebook 05's observation experiment: the ACC DDPG agent trained on each observation, 3 seeds.

The same preset, budget and keep-best rule, trained as ``python -m rlcourse train`` trains the
two ACC tasks — ``acc-ddpg`` (MATLAB's observation [e, ∫e, v_ego]) and ``acc-ddpg-radar``
(with d_rel − d_safe and v_lead − v_ego) — on seeds 0, 1 and 2, each agent then judged over the
seven lead starts (``Task.evaluate``: the return, the time inside the safe distance and the
deepest intrusion from each start, stored in ``settings["per_start"]``). One seed says little
on this task (the shipped agents' seeds differ by tens); three say whether the observation
changes what the agent learns. On one thread (``OMP_NUM_THREADS=1``), one variant per process::

    python -m benchmarks.experiment_acc_observations --variants matlab --out /tmp/m.json
    python -m benchmarks.experiment_acc_observations --variants radar --out /tmp/r.json
    python -m benchmarks.experiment_acc_observations --merge /tmp/m.json /tmp/r.json

writes ``rlcourse/experiments/acc-observations.json`` (about 6 CPU minutes per run here).
"""

from __future__ import annotations

import argparse
import time

from rlcourse import experiments, tasks
from rlcourse.acc_metrics import INTRUSION_KEYS
from rlcourse.config import use_single_thread

NAME = "acc-observations"
VARIANTS = {"matlab": "acc-ddpg", "radar": "acc-ddpg-radar"}  # observation -> task
LABELS = {"matlab": "MATLAB's observation", "radar": "radar observation"}
PER_START = ("returns", *INTRUSION_KEYS)  # the lists Task.evaluate gives, one per start
COMMAND = (
    "OMP_NUM_THREADS=1 python -m benchmarks.experiment_acc_observations --variants matlab "
    "--out /tmp/m.json && OMP_NUM_THREADS=1 python -m benchmarks.experiment_acc_observations "
    "--variants radar --out /tmp/r.json && python -m benchmarks.experiment_acc_observations "
    "--merge /tmp/m.json /tmp/r.json"
)


def run(observations: list[str], seeds: list[int], out: str | None) -> experiments.Experiment:
    # filled while the runs go; experiments.run copies the settings after the last run
    per_start: dict[str, list[dict]] = {}
    cpu: dict[str, float] = {}

    def train(name: str, seed: int):
        task = tasks.get(name)
        agent = task.make_agent(seed=seed)
        start = time.process_time()
        history = task.train(agent, task.options(quick=False), seed=seed, progress=False)
        result = task.evaluate(agent)
        seconds = time.process_time() - start
        label = LABELS[_observation(name)]
        per_start.setdefault(label, []).append({key: result[key] for key in PER_START})
        cpu[label] = round(cpu.get(label, 0.0) + seconds, 1)
        print(f"{name} seed {seed}: mean {result['return']:+.1f} over the 7 starts "
              f"({seconds:.0f} CPU s)", flush=True)  # fmt: skip
        return history, result["return"]

    return experiments.run(
        NAME,
        {LABELS[o]: VARIANTS[o] for o in observations},
        train,
        seeds=seeds,
        description="the ACC DDPG agent trained on MATLAB's and on the radar observation",
        command=COMMAND,
        settings={
            "tasks": {LABELS[o]: VARIANTS[o] for o in observations},
            "per_start": per_start,
            "cpu_seconds": cpu,
            "lead_starts": list(tasks.ACC_LEAD_STARTS),
        },
        out=out,
    )


def _observation(task_name: str) -> str:
    return next(o for o, name in VARIANTS.items() if name == task_name)


def merge(paths: list[str], out: str | None) -> experiments.Experiment:
    """One experiment from files of disjoint observations over the same seeds."""
    parts = [experiments.load(p) for p in paths]
    first = parts[0]
    for part in parts[1:]:
        if part.name != NAME or part.seeds != first.seeds:
            raise SystemExit(f"{part.name} seeds {part.seeds}: not joinable with {paths[0]}")
        if set(part.variants) & set(first.variants):
            raise SystemExit(f"variants {part.variants} overlap {first.variants}")
        first.histories.update(part.histories)
        first.evaluations.update(part.evaluations)
        for key in ("tasks", "per_start", "cpu_seconds"):
            first.settings[key].update(part.settings[key])
    experiments.save(first, out)
    return first


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", nargs="+", choices=sorted(VARIANTS), default=sorted(VARIANTS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", default=None, help="file to write (default: the shipped one)")
    parser.add_argument("--merge", nargs="+", default=None, help="join files of disjoint variants")
    args = parser.parse_args()
    if args.merge:
        exp = merge(args.merge, args.out)
    else:
        use_single_thread()
        exp = run(args.variants, args.seeds, args.out)
    for label in exp.variants:
        print(f"{label:22s} means {[round(x, 1) for x in exp.final(label)]}, "
              f"median {exp.median(label):+.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
