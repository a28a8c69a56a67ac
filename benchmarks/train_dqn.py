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
        options = task.options(quick=False, preset=args.preset)
        if args.episodes is not None:
            options = dataclasses.replace(options, max_episodes=args.episodes)
        if args.stop_value is not None:
            options = dataclasses.replace(options, stop_value=args.stop_value)
        start = time.perf_counter()
        history = task.train(agent, options, seed=seed, progress=False)
        result = task.evaluate(agent, seed=seed + 100)
        rule = task.first_meets_matlab_rule(history)
        print(
            json.dumps(
                {
                    "task": args.task,
                    "seed": seed,
                    "episodes": history.episodes,
                    "steps": history.total_steps,
                    "wall_time": round(time.perf_counter() - start, 1),
                    "stop_reason": history.stop_reason,
                    "matlab_rule": rule,
                    "final_return": round(result["return"], 1),
                    "last_average": round(history.average_rewards[-1], 1),
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
