"""DQN on CartPole-v1 over three seeds, 150 episodes: notebook 02's settings; the same without a
target network (τ = 1: the target critic is a copy of the critic after every step, so the
targets move with it); with MATLAB's default τ = 0.001; and with a smaller critic (24 × 48
hidden units, MATLAB's pendulum critic, instead of 64 × 64). Shipped as the experiment
``cartpole-target-network`` that notebook 02 draws. About 20 CPU-minutes, single-threaded
(one seed per process: ``--seeds 0`` ... and ``--merge`` the three files):

    OMP_NUM_THREADS=1 python -m benchmarks.experiment_dqn_cartpole [--episodes N] [--out PATH]
"""

from __future__ import annotations

import argparse
import dataclasses

import gymnasium as gym

from rlcourse import experiments
from rlcourse.agents.dqn import DQN_PRESETS, DQNAgent, DQNConfig
from rlcourse.config import use_single_thread
from rlcourse.training import TrainingOptions, evaluate, train

NAME = "cartpole-target-network"
NOTEBOOK = dataclasses.replace(DQN_PRESETS["cartpole"], max_grad_norm=None)
"""What notebook 02 trains with: the CartPole preset without gradient clipping (MATLAB's
default GradientThreshold is Inf; the student's learning step does not clip)."""
VARIANTS: dict[str, DQNConfig] = {
    "target network, τ = 0.005 (notebook 02)": NOTEBOOK,
    "no target network (τ = 1)": dataclasses.replace(NOTEBOOK, tau=1.0),
    "target network, τ = 0.001 (MATLAB's default)": dataclasses.replace(NOTEBOOK, tau=1e-3),
    "smaller critic, 24 × 48 (MATLAB's pendulum critic)": dataclasses.replace(
        NOTEBOOK, hidden_sizes=(24, 48)
    ),
}


def options(episodes: int) -> TrainingOptions:
    """The notebook's own stop rule (5-episode average of 475) with ``episodes`` at most."""
    return TrainingOptions(
        max_episodes=episodes,
        max_steps_per_episode=500,
        score_averaging_window=5,
        stop_criteria="AverageReward",
        stop_value=475,
    )


def train_one(config: DQNConfig, seed: int, episodes: int) -> tuple:
    env = gym.make("CartPole-v1")
    agent = DQNAgent(env.observation_space, env.action_space, config, seed=seed)
    history = train(agent, env, options(episodes), seed=seed, progress=False)
    returns = evaluate(agent, env, episodes=5, seed=100 + seed)
    return history, sum(returns) / len(returns)


def merge(paths: list[str], out: str | None) -> None:
    """Join runs of the same variants on different seeds (e.g. one process per seed)."""
    parts = [experiments.load(p) for p in paths]
    first = parts[0]
    for part in parts[1:]:
        if part.variants != first.variants or part.settings != first.settings:
            raise ValueError(f"{part.name}: other variants or settings than {paths[0]}")
        first.seeds += part.seeds
        for label in first.variants:
            first.histories[label] += part.histories[label]
            first.evaluations[label] += part.evaluations[label]
    experiments.save(first, out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--variants", nargs="*", default=None, help="labels (default: all)")
    parser.add_argument("--out", default=None, help="file to write (default: the shipped one)")
    parser.add_argument(
        "--merge",
        nargs="+",
        default=None,
        help="files of single-seed runs to join into one (seeds in order)",
    )
    args = parser.parse_args()
    if args.merge:
        merge(args.merge, args.out)
        return
    use_single_thread()
    chosen = {k: v for k, v in VARIANTS.items() if not args.variants or k in args.variants}
    experiments.run(
        NAME,
        chosen,
        lambda config, seed: train_one(config, seed, args.episodes),
        seeds=args.seeds,
        description="DQN on CartPole-v1: the target network, τ and the critic's size, 3 seeds",
        command="python -m benchmarks.experiment_dqn_cartpole",
        settings={
            "task": "CartPole-v1",
            "preset": "cartpole",
            "max_episodes": args.episodes,
            "stop": "5-episode average reward ≥ 475",
            "evaluation": "5 greedy episodes",
        },
        out=args.out,
    )


if __name__ == "__main__":
    main()
