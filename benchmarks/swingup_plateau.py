"""Where the tuned swing-up learners level off when nothing stops them.

``sb3_compare`` stops each run at MATLAB's rule and judges the policy it stops with. This
script asks the other question: trained for a fixed number of episodes with no stop rule,
how good does the greedy policy get? After every training episode it runs one greedy episode
from the hanging start (the evaluation every agent is judged by) and records its return::

    OMP_NUM_THREADS=1 python -m benchmarks.swingup_plateau            # both presets, seeds 0 1
    OMP_NUM_THREADS=1 python -m benchmarks.swingup_plateau --algos ddpg --seeds 2 --episodes 30
    OMP_NUM_THREADS=1 python -m benchmarks.swingup_plateau --algos ddpg --seeds 0 --gamma 0.998

It writes ``benchmarks/results/swingup-plateau.json`` (runs already there are kept unless
``--rerun``) and prints, per run, the best greedy return and the median of the last ten.
About 110 CPU s per DDPG run and 50 per DQN run of 50 episodes, torch on one thread.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import time
from pathlib import Path

import gymnasium as gym

from benchmarks.common import (
    PENDULUM_DISCRETE_ID,
    PENDULUM_ID,
    RESULTS_DIR,
    machine,
    single_thread,
)
from rlcourse.agents.ddpg import DDPG_PRESETS, DDPGAgent
from rlcourse.agents.dqn import DQN_PRESETS, DQNAgent
from rlcourse.references import PENDULUM_BEST_KNOWN
from rlcourse.training import TrainingOptions, train

OUT = RESULTS_DIR / "swingup-plateau.json"
LEARNERS = {
    "ddpg": (PENDULUM_ID, DDPGAgent, DDPG_PRESETS["pendulum"]),
    "dqn": (PENDULUM_DISCRETE_ID, DQNAgent, DQN_PRESETS["pendulum"]),
}
LAST = 10
"""The plateau is the median greedy return of the last this many episodes."""


def run(algo: str, seed: int, episodes: int, gamma: float | None = None) -> dict:
    """Train the tuned preset ``episodes`` episodes of 400 steps, a greedy episode after each;
    ``gamma`` replaces the preset's discount factor (None: the preset's, 0.99)."""
    env_id, agent_class, config = LEARNERS[algo]
    if gamma is not None:
        config = dataclasses.replace(config, gamma=gamma)
    env = gym.make(env_id)
    agent = agent_class(env.observation_space, env.action_space, config, seed=seed)
    options = TrainingOptions(
        max_episodes=episodes,
        max_steps_per_episode=400,
        stop_criteria=None,
        evaluation_episodes=1,
        evaluation_frequency=1,
    )
    cpu = time.process_time()
    history = train(agent, env, options, seed=seed, progress=False, live_plot=False)
    greedy = [value for _, value in history.evaluations]
    return {
        "algo": algo,
        "seed": seed,
        "episodes": episodes,
        "gamma": config.gamma,
        "greedy_returns": greedy,
        "best": max(greedy),
        "plateau": statistics.median(greedy[-LAST:]),
        "cpu_s": time.process_time() - cpu,
    }


def _key(record: dict) -> tuple:
    return (record["algo"], record["seed"], record["episodes"], record["gamma"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algos", nargs="+", choices=sorted(LEARNERS), default=sorted(LEARNERS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--gamma", type=float, default=None, help="instead of the preset's γ")
    parser.add_argument("--rerun", action="store_true", help="redo runs already in the file")
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    single_thread()
    data = json.loads(args.out.read_text()) if args.out.exists() else {"runs": []}
    for algo in args.algos:
        for seed in args.seeds:
            gamma = args.gamma if args.gamma is not None else LEARNERS[algo][2].gamma
            key = (algo, seed, args.episodes, gamma)
            done = [r for r in data["runs"] if _key(r) == key]
            if done and not args.rerun:
                continue
            record = run(algo, seed, args.episodes, args.gamma)
            data["runs"] = [r for r in data["runs"] if _key(r) != key] + [record]
            data["machine"] = machine()
            args.out.write_text(json.dumps(data, indent=1))
            print(
                f"{algo} seed {seed}, γ = {gamma}, {args.episodes} episodes "
                f"({record['cpu_s']:.0f} CPU s): "
                f"best greedy {record['best']:.1f}, median of the last {LAST} "
                f"{record['plateau']:.1f} (best known {PENDULUM_BEST_KNOWN})",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
