"""A stronger ACC feedback-law reference: analytic policy gradients through the car model.

``policy_search_acc`` finds a good network by sampling (the cross-entropy method). This script
starts from that network and follows the gradient of the return itself: the car model is
linear and the network is smooth, so the return over the seven judged lead starts is
differentiable in the network's weights everywhere except at the two steps of the reward, the
bonus M = 1[e² ≤ 0.25] and the mode switch at d_rel = d_safe. Both are replaced by sigmoids
(``acc_batch.rollout(smooth=(τ_b, τ_d))``) and annealed from wide to sharp, as
``optimum_acc`` does for action sequences; torch backpropagates through all 600 steps, Adam
takes the step. After every few steps the network is scored with the exact steps, and the best
network so far is kept; at the end it is re-simulated in ``rlcourse/AdaptiveCruiseControl-v0``
and that return is reported and stored under ``acc_policy_gradient`` (MATLAB's observation)
or ``acc_policy_gradient_radar`` in ``results/optimum.json``.

Run (after ``policy_search_acc`` with the same ``--observation``):
``python -m benchmarks.policy_gradient_acc [--observation radar]`` (about 10 CPU minutes);
``--start gradient`` goes on from the stored result (its command and CPU time are added to the
stored chain).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from benchmarks.acc_batch import TanhNetwork, resimulate, rollout
from benchmarks.acc_problem import SCHEDULE
from benchmarks.common import ACC_STARTS, OPTIMUM_FILE, machine, update_optimum_file
from benchmarks.policy_search_acc import RESULT_KEYS as SEARCH_KEYS
from benchmarks.policy_search_acc import print_row

RESULT_KEYS = {"matlab": "acc_policy_gradient", "radar": "acc_policy_gradient_radar"}


def start_network(observation: str, start: str) -> tuple[TanhNetwork, np.ndarray, float]:
    """The stored network this run starts from, and its env mean: the cross-entropy search's
    best (``start="search"``) or this script's own last result (``"gradient"``, to go on)."""
    key = (SEARCH_KEYS if start == "search" else RESULT_KEYS)[observation]
    stored = json.loads(OPTIMUM_FILE.read_text()).get(key) if OPTIMUM_FILE.exists() else None
    if stored is None or "theta" not in stored:
        script = "policy_search_acc" if start == "search" else "policy_gradient_acc"
        raise SystemExit(
            f"no network stored under {key!r} in {OPTIMUM_FILE}: run "
            f"python -m benchmarks.{script} --observation {observation} first"
        )
    net = TanhNetwork(observation, stored["hidden"])
    return net, np.asarray(stored["theta"]), float(stored["mean"])


def ascend(
    net: TanhNetwork,
    theta0: np.ndarray,
    steps_per_width: int,
    lr: float,
    score_every: int,
    first_width: int = 0,
) -> tuple[np.ndarray, float, list]:
    """Adam on the smoothed mean return through ``SCHEDULE``'s widths from ``first_width`` on,
    then ``steps_per_width`` more steps at the sharpest; returns the best network by the exact
    batched return."""
    starts = torch.tensor(ACC_STARTS)
    theta = torch.tensor(theta0[None], dtype=torch.float64, requires_grad=True)
    optimiser = torch.optim.Adam([theta], lr=lr)

    def exact() -> float:
        with torch.no_grad():
            return float(rollout(net, theta, starts).mean())

    best, best_theta, log = exact(), theta0.copy(), []
    widths = [*SCHEDULE[first_width:], SCHEDULE[-1]]
    for stage, width in enumerate(widths):
        for step in range(steps_per_width):
            optimiser.zero_grad()
            loss = -rollout(net, theta, starts, smooth=width).mean()  # ascend the return
            loss.backward()
            torch.nn.utils.clip_grad_norm_([theta], 100.0)  # a long rollout can spike
            optimiser.step()
            if (step + 1) % score_every == 0:
                value = exact()
                if value > best:
                    best, best_theta = value, theta.detach().numpy()[0].copy()
        log.append({"tau_b": width[0], "tau_d": width[1], "best_exact": round(best, 2)})
        print(f"stage {stage} (τ_b {width[0]}, τ_d {width[1]}): best {best:+.1f}", flush=True)
    return best_theta, best, log


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--observation", choices=sorted(RESULT_KEYS), default="matlab")
    parser.add_argument("--steps-per-width", type=int, default=150)
    parser.add_argument("--lr", type=float, default=3e-3, help="Adam's step size")
    parser.add_argument("--score-every", type=int, default=5, help="exact scoring interval")
    parser.add_argument(
        "--first-width",
        type=int,
        default=0,
        help=f"skip the widest widths: start at schedule index 0 … {len(SCHEDULE) - 1}",
    )
    parser.add_argument(
        "--start",
        choices=("search", "gradient"),
        default="search",
        help="start from the search's best network, or go on from this script's last result",
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    start = time.process_time()
    net, theta0, start_mean = start_network(args.observation, args.start)
    theta, _, log = ascend(
        net, theta0, args.steps_per_width, args.lr, args.score_every, args.first_width
    )
    result = resimulate(net, theta, ACC_STARTS)
    seconds = time.process_time() - start
    print_row(f"policy gradient ({args.observation})", result)
    print(f"from {args.start}'s {start_mean:+.1f}; {seconds:.0f} CPU s")
    command = (
        f"python -m benchmarks.policy_gradient_acc --observation {args.observation} "
        f"--steps-per-width {args.steps_per_width} --lr {args.lr:g} "
        f"--score-every {args.score_every} --first-width {args.first_width} --start {args.start}"
    )
    if args.start == "gradient":  # the whole chain, so that a rerun can follow it
        previous = json.loads(OPTIMUM_FILE.read_text())[RESULT_KEYS[args.observation]]
        command = f"{previous['command']} && {command}"
        seconds += previous["cpu_seconds"]
    update_optimum_file(
        RESULT_KEYS[args.observation],
        {
            **result,
            "start_mean": start_mean,
            "log": log,
            "hidden": net.shapes[0][1],
            "theta": [float(v) for v in theta],
            "cpu_seconds": round(seconds, 1),
            "command": command,
            "machine": machine(),
        },
    )


if __name__ == "__main__":
    main()
