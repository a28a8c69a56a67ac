"""Notebook 05's warm-up experiment: how the ACC preset's first 2000 steps are driven, 3 seeds.

The shipped ACC agent (preset ``DDPG_PRESETS["acc"]``) does not learn during its first
``learning_starts`` = 2000 steps (3⅓ episodes); it drives with a proportional controller on the
velocity error plus the preset's OU noise, A = 0.45·e + N, and fills the replay buffer with what
it sees. MATLAB has no warm-up: its agent learns from the first step. Three variants of the
preset, everything else unchanged, each trained for ``EPISODES`` episodes on seeds 0, 1 and 2:

- "P-controller warm-up (shipped)": the preset as shipped;
- "uniform random warm-up": the same 2000 steps with actions drawn uniformly from [−3, 2] m/s²
  (``warmup_gains=None``), the usual DDPG warm-up;
- "no warm-up (MATLAB)": the actor (plus noise) drives and learns from the first step
  (``learning_starts=0``).

Each run keeps the agent of its best greedy evaluation on the validation starts (every
``EVAL_EVERY`` episodes), as the shipped training does, and is then judged greedily over the
seven lead-car starts of ``rlcourse.tasks.ACC_LEAD_STARTS`` (mean return). On one thread::

    OMP_NUM_THREADS=1 python -m benchmarks.experiment_acc_warmup

writes ``rlcourse/experiments/acc-warmup.json`` (``--out`` elsewhere, ``--seeds``,
``--episodes`` and ``--variants`` for a smoke run).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from rlcourse import experiments, tasks
from rlcourse.agents.ddpg import DDPG_PRESETS
from rlcourse.config import use_single_thread

NAME = "acc-warmup"
COMMAND = "OMP_NUM_THREADS=1 python -m benchmarks.experiment_acc_warmup"
EPISODES = 10
"""Episodes per run (600 samples each; the shipped agent trained 150): the 2000 warm-up steps
are a third of a run, and the nine runs stay within about 15 CPU minutes."""
EVAL_EVERY = 5
"""Greedy evaluation on the validation starts every this many episodes (shipped: 2)."""

PRESET = DDPG_PRESETS["acc"]
SHIPPED = "P-controller warm-up (shipped)"
VARIANTS = {
    SHIPPED: PRESET,
    "uniform random warm-up": dataclasses.replace(PRESET, warmup_gains=None),
    "no warm-up (MATLAB)": dataclasses.replace(PRESET, learning_starts=0),
}
CHANGED = {
    "uniform random warm-up": {"warmup_gains": None},
    "no warm-up (MATLAB)": {"learning_starts": 0},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=EPISODES)
    parser.add_argument("--variants", nargs="+", default=None, help="a subset of the labels")
    parser.add_argument("--out", default=None, help="file to write (default: the shipped one)")
    args = parser.parse_args()
    use_single_thread()
    task = tasks.get("acc-ddpg")
    options = dataclasses.replace(
        task.options(quick=False, preset="acc"),
        max_episodes=args.episodes,
        evaluation_frequency=EVAL_EVERY,
    )
    variants = {k: v for k, v in VARIANTS.items() if args.variants is None or k in args.variants}

    def train(config, seed):
        agent = task.make_agent(seed=seed, config=config)
        start = time.process_time()
        history = task.train(agent, options, seed=seed, progress=False)
        evaluation = task.evaluate(agent)["return"]
        print(f"seed {seed}: {history.episodes} episodes, {time.process_time() - start:.0f} CPU s, "
              f"mean greedy return over the 7 starts {evaluation:.1f}", flush=True)  # fmt: skip
        return history, evaluation

    start = time.process_time()
    exp = experiments.run(
        NAME,
        variants,
        train,
        seeds=args.seeds,
        description="DDPG on ACC: how the first 2000 steps are driven, 3 seeds",
        command=COMMAND,
        settings={
            "task": "acc-ddpg",
            "preset": "acc",
            "changed": {k: v for k, v in CHANGED.items() if k in variants},
            "episodes": args.episodes,
            "learning_starts": PRESET.learning_starts,
            "warmup_gains": list(PRESET.warmup_gains),
            "keep_best": (
                f"best greedy evaluation on the validation starts, every {EVAL_EVERY} episodes"
            ),
            "evaluation": "mean greedy return over rlcourse.tasks.ACC_LEAD_STARTS after training",
        },  # fmt: skip
        out=args.out,
    )
    print(f"{len(exp.variants) * len(exp.seeds)} runs in {time.process_time() - start:.0f} CPU s")
    for label in exp.variants:
        print(f"{label:32s} greedy returns {[round(x, 1) for x in exp.final(label)]}, "
              f"median {exp.median(label):.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
