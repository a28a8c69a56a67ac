"""Train DQN on the discrete swing-up (or CartPole) for several seeds and report the numbers
the issue asks for: steps, episodes and wall time to MATLAB's stop rule, final greedy return.

    python benchmarks/train_dqn.py --task pendulum-dqn --seeds 0 1 2
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

from rlcourse import tasks
from rlcourse.config import use_single_thread


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="pendulum-dqn")
    parser.add_argument("--preset", default=None)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=None)
    parser.add_argument("--set", nargs="*", default=[], help="config overrides key=value")
    parser.add_argument("--stop-value", type=float, default=None, help="override the stop value")
    parser.add_argument("--rule", type=float, default=-1100.0, help="MATLAB rule to time")
    args = parser.parse_args()
    use_single_thread()
    task = tasks.get(args.task)
    for seed in args.seeds:
        agent = task.make_agent(preset=args.preset, seed=seed)
        for item in args.set:
            key, value = item.split("=")
            field_type = type(getattr(agent.config, key))
            new = eval(value) if field_type in (tuple, type(None)) else field_type(value)  # noqa: S307
            agent = task.make_agent(
                preset=args.preset,
                seed=seed,
                config=dataclasses.replace(agent.config, **{key: new}),
            )
        options = task.options(quick=False)
        if args.episodes is not None:
            options = dataclasses.replace(options, max_episodes=args.episodes)
        if args.stop_value is not None:
            options = dataclasses.replace(options, stop_value=args.stop_value)
        start = time.perf_counter()
        history = task.train(agent, options, seed=seed, progress=False)
        result = task.evaluate(agent, seed=seed + 100)
        window = options.score_averaging_window
        reached = [
            i
            for i, avg in enumerate(history.average_rewards)
            if i + 1 >= window and avg >= args.rule
        ]
        first = reached[0] if reached else None
        print(
            json.dumps(
                {
                    "task": args.task,
                    "seed": seed,
                    "episodes": history.episodes,
                    "steps": history.total_steps,
                    "wall_time": round(time.perf_counter() - start, 1),
                    "stop_reason": history.stop_reason,
                    "rule_episodes": None if first is None else first + 1,
                    "rule_steps": None if first is None else sum(history.steps[: first + 1]),
                    "rule_time": None if first is None else round(history.elapsed[first], 1),
                    "final_return": round(result["return"], 1),
                    "last_average": round(history.average_rewards[-1], 1),
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
