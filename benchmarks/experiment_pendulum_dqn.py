"""Notebook 04's DQN experiment: the swing-up with and without double DQN, seeds 0, 1, 2.

Two variants of the shipped preset ``DQN_PRESETS["pendulum"]``, each trained with the shipped
agent's stop rule (average of 5 episodes ≥ −1100 and one greedy episode ≥ −750), then
evaluated greedily from the hanging start:

- "double DQN (shipped)": the preset as shipped;
- "eq. 4.2 (no double DQN)": the target of eq. 4.2 as printed, the max over the target
  network (``double_dqn=False``); everything else as shipped.

A run that does not meet the rule stops at ``MAX_EPISODES`` episodes (400 samples each), so
the six runs stay within about 15 CPU minutes on one thread::

    OMP_NUM_THREADS=1 python -m benchmarks.experiment_pendulum_dqn

writes ``rlcourse/experiments/pendulum-dqn-double.json``. ``--out`` writes elsewhere;
``--seeds`` and ``--max-episodes`` make a smoke run; ``--cache DIR`` keeps each finished run
there and reuses it when the script is run again (an interrupted run resumes).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from rlcourse import experiments, histories, tasks
from rlcourse.agents.dqn import DQN_PRESETS
from rlcourse.config import use_single_thread

NAME = "pendulum-dqn-double"
COMMAND = "OMP_NUM_THREADS=1 python -m benchmarks.experiment_pendulum_dqn"
MAX_EPISODES = 40
"""Episodes (400 samples each) after which a run that has not met the stop rule is cut."""

PRESET = DQN_PRESETS["pendulum"]
VARIANTS = {
    "double DQN (shipped)": PRESET,
    "eq. 4.2 (no double DQN)": dataclasses.replace(PRESET, double_dqn=False),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--max-episodes", type=int, default=MAX_EPISODES)
    parser.add_argument("--variants", nargs="+", default=None, help="a subset of the labels")
    parser.add_argument("--out", default=None, help="file to write (default: the shipped one)")
    parser.add_argument("--cache", default=None, help="folder that keeps each finished run")
    args = parser.parse_args()
    use_single_thread()
    task = tasks.get("pendulum-dqn")
    options = dataclasses.replace(task.options(quick=False), max_episodes=args.max_episodes)
    variants = {k: v for k, v in VARIANTS.items() if args.variants is None or k in args.variants}

    cache = Path(args.cache) if args.cache else None

    def train(config, seed):
        key = f"{'double' if config.double_dqn else 'eq42'}-{args.max_episodes}-seed{seed}"
        if cache is not None and (cache / f"{key}.json").is_file():
            stored = json.loads((cache / f"{key}.json").read_text())
            print(f"seed {seed}: reusing {cache / key}.json", flush=True)
            return histories.from_dict(stored["history"]), stored["evaluation"]
        agent = task.make_agent(seed=seed, config=config)
        start = time.process_time()
        history = task.train(agent, options, seed=seed, progress=False)
        evaluation = task.evaluate(agent)["return"]
        print(f"seed {seed}: {history.episodes} episodes, {time.process_time() - start:.0f} CPU s, "
              f"greedy return {evaluation:.1f} ({history.stop_reason})", flush=True)  # fmt: skip
        if cache is not None:
            cache.mkdir(parents=True, exist_ok=True)
            record = {"history": histories.to_dict(history), "evaluation": evaluation}
            (cache / f"{key}.json").write_text(json.dumps(record))
        return history, evaluation

    start = time.process_time()
    exp = experiments.run(
        NAME,
        variants,
        train,
        seeds=args.seeds,
        description="DQN swing-up with and without double DQN, 3 seeds",
        command=COMMAND,
        settings={
            "task": "pendulum-dqn",
            "preset": "pendulum",
            "changed": {"eq. 4.2 (no double DQN)": {"double_dqn": False}},
            "stop_rule": "average of 5 ≥ −1100 and one greedy episode ≥ −750",
            "max_episodes": args.max_episodes,
            "evaluation": "one greedy episode from the hanging start after training",
        },  # fmt: skip
        out=args.out,
    )
    print(f"{len(exp.variants) * len(exp.seeds)} runs in {time.process_time() - start:.0f} CPU s")
    for label in exp.variants:
        episodes = [h.episodes for h in exp.histories[label]]
        returns = [round(x, 1) for x in exp.final(label)]
        print(
            f"{label:24s} episodes {episodes}, greedy returns {returns}, "
            f"median {exp.median(label):.1f}"
        )


if __name__ == "__main__":
    main()
