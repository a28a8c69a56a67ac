"""Time DDPG on the continuous swing-up and on adaptive cruise control, several seeds.

For each seed: train with the task's MATLAB stop rule (swing-up: average of 5 episode rewards
≥ −740; ACC: one episode ≥ 260), then report the environment steps, episodes and wall time
until the rule fired and the final deterministic return (ACC: per lead start and mean).

    python -m benchmarks.train_ddpg --task pendulum-ddpg --seeds 0 1 2
    python -m benchmarks.train_ddpg --task acc-ddpg --seeds 0 1 2
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
from typing import Any

from rlcourse import tasks
from rlcourse.config import use_single_thread


def run_seed(
    task: tasks.Task, seed: int, preset: str | None, episodes: int | None, overrides: dict
) -> dict[str, Any]:
    """Train one seed to the task's stop rule (or the episode cap) and evaluate it."""
    config = dataclasses.replace(task.config(preset), **overrides)
    agent = task.make_agent(seed=seed, config=config)
    options = task.options(quick=False, preset=preset)
    if episodes is not None:
        options = dataclasses.replace(options, max_episodes=episodes)
    history = task.train(agent, options, seed=seed, progress=False)
    result = task.evaluate(agent, seed=seed + 100)
    met = not history.stop_reason.startswith("max_episodes")
    return {
        "seed": seed,
        "met": met,
        "episodes": history.episodes,
        "steps": history.total_steps,
        "wall_time": round(history.wall_time, 1),
        "final_return": round(result["return"], 1),
        "returns": [round(r, 1) for r in result["returns"]],
        "stop_reason": history.stop_reason,
    }


def table(rows: list[dict[str, Any]], acc: bool) -> str:
    """A Markdown table, one row per seed plus the median."""
    head = "| seed | stop rule met | env steps | episodes | wall time (s) | final return |"
    if acc:
        head += " returns at 41, 50, …, 100 m |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        line = (
            f"| {r['seed']} | {'yes' if r['met'] else 'no'} | {r['steps']} | {r['episodes']} "
            f"| {r['wall_time']:.1f} | {r['final_return']:.1f} |"
        )
        lines.append(line + (f" {', '.join(f'{x:.0f}' for x in r['returns'])} |" if acc else ""))
    med = {
        k: statistics.median(r[k] for r in rows)
        for k in ("steps", "episodes", "wall_time", "final_return")
    }
    lines.append(
        f"| median | {sum(r['met'] for r in rows)}/{len(rows)} | {med['steps']:.0f} "
        f"| {med['episodes']:.0f} | {med['wall_time']:.1f} | {med['final_return']:.1f} |"
        + (" |" if acc else "")
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="pendulum-ddpg", choices=["pendulum-ddpg", "acc-ddpg"])
    parser.add_argument("--preset", default=None, help="DDPG_PRESETS name (default: task's)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=None, help="episode cap per seed")
    parser.add_argument("--set", default="{}", help='config overrides as JSON, {"tau": 0.01}')
    parser.add_argument("--json", default=None, help="also write the rows to this JSON file")
    args = parser.parse_args()
    use_single_thread()
    task = tasks.get(args.task)
    overrides = {k: tuple(v) if isinstance(v, list) else v for k, v in json.loads(args.set).items()}
    rows = []
    for seed in args.seeds:
        rows.append(run_seed(task, seed, args.preset, args.episodes, overrides))
        print(json.dumps(rows[-1]), flush=True)
    print(
        f"\n{args.task}, preset {args.preset or task.default_preset}, "
        f"load average {os.getloadavg()[0]:.1f} at the end\n"
    )
    print(table(rows, acc=args.task == "acc-ddpg"))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"task": args.task, "preset": args.preset, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
