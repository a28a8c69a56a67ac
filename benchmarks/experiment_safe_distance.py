"""Notebook 05's reward-design experiment: the radar agent trained with a safe-distance cost.

MATLAB's reward −(0.1·e² + u²) + M never mentions the gap, so its agents drive inside the safe
distance for long (notebook 05, section 3). ``rlcourse.envs.acc_model.safe_distance_reward``
adds −w·max(0, d_safe − d_rel)² (w = 0.1 per m²). Only the radar observation shows the gap, so
the experiment trains the ``acc-ddpg-radar`` task's agent — same preset, seed, budget and
keep-best rule as ``python -m rlcourse train acc-ddpg-radar --seed 0`` — on the env wrapped in
``SafeDistanceReward``, and judges it with MATLAB's reward over the seven lead starts, beside
the agent trained with MATLAB's reward (that run's checkpoint, whose history it also stores)::

    OMP_NUM_THREADS=1 python -m rlcourse train acc-ddpg-radar --seed 0 --out /tmp/acc-ddpg-radar.pt
    OMP_NUM_THREADS=1 python -m benchmarks.experiment_safe_distance /tmp/acc-ddpg-radar.pt

writes ``rlcourse/experiments/acc-safe-distance.json`` (``--out`` elsewhere; ``--episodes`` for
a smoke run). For each agent it stores, per lead start, the MATLAB return, the time inside the
safe distance and the deepest intrusion (``Task.evaluate``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from rlcourse import experiments, histories, tasks
from rlcourse.acc_metrics import INTRUSION_KEYS
from rlcourse.checkpoint import load as load_agent
from rlcourse.config import use_single_thread
from rlcourse.envs.acc import SafeDistanceReward
from rlcourse.envs.acc_model import SAFE_DISTANCE_WEIGHT, safe_distance_reward
from rlcourse.training import train

NAME = "acc-safe-distance"
TASK = "acc-ddpg-radar"
MATLAB = "MATLAB's reward"
SAFE = "MATLAB's reward − w·max(0, d_safe − d_rel)²"
PER_START = ("returns", *INTRUSION_KEYS)  # the lists Task.evaluate gives, one per start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", help="the .pt of python -m rlcourse train acc-ddpg-radar")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=None, help="default: the task's")
    parser.add_argument("--out", default=None, help="file to write (default: the shipped one)")
    args = parser.parse_args()
    use_single_thread()
    task = tasks.get(TASK)
    checkpoint = Path(args.checkpoint)
    manifest = json.loads(checkpoint.with_suffix(".json").read_text())
    if manifest["task"] != TASK:
        raise SystemExit(f"{checkpoint} is an agent of {manifest['task']!r}, not of {TASK!r}")
    matlab_agent = load_agent(checkpoint)
    matlab_history = histories.load(histories.path_for(checkpoint))

    options = task.options(quick=False)
    if args.episodes is not None:
        options = dataclasses.replace(options, max_episodes=args.episodes)
    agent = task.make_agent(seed=args.seed)
    env = SafeDistanceReward(task.make_env(), safe_distance_reward)
    start = time.process_time()
    history = train(agent, env, options, seed=args.seed, progress=False)
    cpu = time.process_time() - start
    env.close()

    judged = {MATLAB: task.evaluate(matlab_agent), SAFE: task.evaluate(agent)}
    for label, result in judged.items():
        print(f"{label}: MATLAB return {result['return']:+.1f}, inside d_safe "
              f"{sum(result['time_inside_s']):.0f} s in all, deepest "
              f"{max(result['max_intrusion_m']):.1f} m")  # fmt: skip
    command = (
        f"OMP_NUM_THREADS=1 python -m rlcourse train {TASK} --seed {manifest['seed']} "
        f"--out /tmp/{checkpoint.name} && OMP_NUM_THREADS=1 python -m "
        f"benchmarks.experiment_safe_distance /tmp/{checkpoint.name}"
    )
    exp = experiments.Experiment(
        name=NAME,
        description="the radar agent trained with MATLAB's reward and with a safe-distance cost",
        command=command + (f" --episodes {args.episodes}" if args.episodes else ""),
        seeds=[args.seed],
        histories={MATLAB: [matlab_history], SAFE: [history]},
        evaluations={label: [result["return"]] for label, result in judged.items()},
        settings={
            "task": TASK,
            "preset": task.default_preset,
            "weight_per_m2": SAFE_DISTANCE_WEIGHT,
            "lead_starts": list(tasks.ACC_LEAD_STARTS),
            "per_start": {
                label: {key: result[key] for key in PER_START} for label, result in judged.items()
            },
            "cpu_seconds": round(cpu, 1),
            "judged_by": "MATLAB's reward (Task.evaluate on the unwrapped env)",
        },
    )
    print(f"wrote {experiments.save(exp, args.out)} ({cpu:.0f} CPU s of training)")


if __name__ == "__main__":
    main()
