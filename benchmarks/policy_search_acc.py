"""How good can an ACC *policy* be? A direct search over feedback laws of the agent's observation.

The optimum of ``optimum_acc`` plans each episode knowing where the lead car starts. A policy
cannot: with MATLAB's observation [e, ∫e, v_ego] it does not see the gap. From every start of
48 m or more the ego car begins in speed control, where e = v_set − v_ego and ∫e do not depend
on the gap, so until the mode switches the observations — and therefore the actions — are the
same for all those starts. ``--observation radar`` adds the radar's d_rel − d_safe and
v_lead − v_ego, from which a policy can tell the starts apart.

This script measures what a policy of each observation reaches, without any learning
algorithm in the way: the cross-entropy method (sample a population of weight vectors, keep
the best eighth, refit a diagonal Gaussian, repeat) over a tanh network
obs → 16 → 16 → 1 → 2.5·tanh − 0.5 (the actor's output range), scored by the mean return over
the seven judged lead starts, all episodes of a population simulated at once
(``acc_batch.rollout``). The best network is then re-simulated in
``rlcourse/AdaptiveCruiseControl-v0``; that return is reported and stored, with the network's
weights (``theta``, the start of ``policy_gradient_acc``), under ``acc_policy_search`` (MATLAB's
observation) or ``acc_policy_search_radar`` in ``results/optimum.json``. It is a lower bound on
the best policy of this form.

Run: ``python -m benchmarks.policy_search_acc [--observation radar]`` (a few CPU minutes).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from benchmarks.acc_batch import TanhNetwork, resimulate, rollout
from benchmarks.common import ACC_STARTS, machine, update_optimum_file

RESULT_KEYS = {"matlab": "acc_policy_search", "radar": "acc_policy_search_radar"}


def search(observation: str, hidden: int, generations: int, population: int, seed: int) -> dict:
    """The cross-entropy method; returns the best network, re-simulated in the env."""
    rng = np.random.default_rng(seed)
    net, starts = TanhNetwork(observation, hidden), torch.tensor(ACC_STARTS)
    mean, std = np.zeros(net.size), np.full(net.size, 0.5)
    best_score, best_theta, log = -np.inf, mean, []
    for generation in range(generations):
        theta = mean + std * rng.standard_normal((population, net.size))
        with torch.no_grad():
            scores = rollout(net, torch.from_numpy(theta), starts).mean(dim=1).numpy()
        elite = theta[np.argsort(scores)[-population // 8 :]]
        if scores.max() > best_score:
            best_score, best_theta = float(scores.max()), theta[scores.argmax()].copy()
        mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.02  # refit, keep some spread
        log.append(round(best_score, 2))
        if generation % 50 == 0:
            print(f"generation {generation}: best mean return so far {best_score:+.1f}", flush=True)
    result = resimulate(net, best_theta, ACC_STARTS)
    return {**result, "log": log, "hidden": hidden, "theta": [float(v) for v in best_theta]}


def print_row(label: str, result: dict) -> None:
    """One markdown row per result: the return from each start, then the time inside d_safe
    (s) and the deepest intrusion (m) from each start."""
    print("| x0_lead | " + " | ".join(f"{x:.0f}" for x in ACC_STARTS) + " | mean |")
    print("|---|" + "---|" * (len(ACC_STARTS) + 1))
    print(
        f"| {label} | "
        + " | ".join(f"{r:+.1f}" for r in result["returns"])
        + f" | {result['mean']:+.1f} |"
    )
    print(
        "| inside d_safe (s) / deepest (m) | "
        + " | ".join(
            f"{t:.1f} / {d:.1f}"
            for t, d in zip(result["time_inside_s"], result["max_intrusion_m"], strict=True)
        )
        + " | |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--observation", choices=sorted(RESULT_KEYS), default="matlab")
    parser.add_argument("--hidden", type=int, default=16, help="width of both hidden layers")
    parser.add_argument("--generations", type=int, default=600)
    parser.add_argument("--population", type=int, default=64)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(1)
    start = time.process_time()
    result = search(args.observation, args.hidden, args.generations, args.population, args.seed)
    seconds = time.process_time() - start
    print_row(f"policy search ({args.observation})", result)
    print(f"({seconds:.0f} CPU s)")
    command = (
        f"python -m benchmarks.policy_search_acc --observation {args.observation} "
        f"--hidden {args.hidden} --generations {args.generations} "
        f"--population {args.population} --seed {args.seed}"
    )
    update_optimum_file(
        RESULT_KEYS[args.observation],
        {**result, "cpu_seconds": round(seconds, 1), "command": command, "machine": machine()},
    )


if __name__ == "__main__":
    main()
