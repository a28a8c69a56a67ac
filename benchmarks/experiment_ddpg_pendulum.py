"""Notebook 03's shipped experiment: DDPG on the pendulum swing-up, over three seeds.

``ddpg-broadcast-bug``: the critic loss of eq. 4.7 written right, and with the planted
``[B, 1] − [B]`` bug (the critic's (B, 1) output minus the (B,) targets broadcasts to a
(B, B) matrix, so every Q(S_i, A_i) is regressed onto every target y_j).

Every run trains the course's preset ``DDPG_PRESETS["pendulum"]`` for a fixed number of
episodes (no early stop, so the curves compare episode by episode), single-threaded, then
evaluates the greedy actor on three swing-ups from hanging; about 9 CPU-seconds per episode
(two mini-batches of 256 per sample), some 19 CPU-minutes for the six runs::

    OMP_NUM_THREADS=1 python -m benchmarks.experiment_ddpg_pendulum --episodes 20 --seeds 0 1 2

The τ sweep that notebook 03 draws is part of ``experiment_departures pendulum-ddpg``. The
script prints each run's CPU time, and the file keeps the total.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import gymnasium as gym
import numpy as np

import rlcourse.envs  # noqa: F401 - registers rlcourse/PendulumSwingUp-v0
from rlcourse import experiments
from rlcourse.agents.ddpg import DDPG_PRESETS, DDPGAgent, critic_loss
from rlcourse.config import use_single_thread
from rlcourse.training import TrainingOptions, evaluate, train

EPISODES = 20
SEEDS = (0, 1, 2)
COMMAND = "python -m benchmarks.experiment_ddpg_pendulum"


def broadcast_critic_loss(critic, obs, actions, targets):
    """Eq. 4.7 with the planted bug: (B,) − (B, 1) broadcasts to (B, B)."""
    return ((targets - critic(obs, actions)) ** 2).mean()


def train_one(variant: dict, seed: int):
    """Train the pendulum preset with ``variant`` = {"config": {...}, "agent": {...}}."""
    env = gym.make("rlcourse/PendulumSwingUp-v0")
    config = dataclasses.replace(DDPG_PRESETS["pendulum"], **variant.get("config", {}))
    agent = DDPGAgent(
        env.observation_space, env.action_space, config, seed=seed, **variant.get("agent", {})
    )
    options = TrainingOptions(max_episodes=EPISODES, max_steps_per_episode=400, stop_criteria=None)
    start = time.process_time()
    history = train(agent, env, options, seed=seed, progress=False)
    returns = evaluate(agent, env, episodes=3, seed=10_000 + seed)
    print(
        f"  seed {seed}: {time.process_time() - start:.0f} CPU-s, greedy {np.mean(returns):.0f}",
        flush=True,
    )
    return history, float(np.mean(returns))


SETTINGS = {
    "task": "rlcourse/PendulumSwingUp-v0",
    "preset": "pendulum",
    "episodes": EPISODES,
    "steps_per_episode": 400,
    "evaluation": "mean greedy return of 3 swing-ups from hanging (seeds 10000 + seed ...)",
}

EXPERIMENTS = {
    "broadcast": dict(
        name="ddpg-broadcast-bug",
        description="DDPG pendulum swing-up: eq. 4.7 right, and with the [B, 1] − [B] "
        "broadcast bug in the critic loss",
        variants={
            "critic loss right": {"agent": {"critic_loss_fn": critic_loss}},
            "critic loss (B, 1) − (B,)": {"agent": {"critic_loss_fn": broadcast_critic_loss}},
        },
    ),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=sorted(EXPERIMENTS), default=None)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    parser.add_argument("--episodes", type=int, default=EPISODES)
    args = parser.parse_args()
    SETTINGS["episodes"] = args.episodes
    use_single_thread()
    for key, spec in EXPERIMENTS.items():
        if args.only not in (None, key):
            continue
        print(spec["name"])
        start = time.process_time()
        exp = experiments.run(
            spec["name"],
            spec["variants"],
            train_one,
            seeds=args.seeds,
            description=spec["description"],
            command=f"{COMMAND} --only {key} --episodes {args.episodes} --seeds "
            + " ".join(str(s) for s in args.seeds),
            settings=SETTINGS,
        )
        exp.settings["cpu_seconds"] = round(time.process_time() - start, 1)
        experiments.save(exp)
        for label in exp.variants:
            print(f"  {label}: greedy return per seed {[round(x) for x in exp.final(label)]}")


if __name__ == "__main__":
    main()
