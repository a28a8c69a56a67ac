"""Are the ACC feedback-law references fitted to the judged starts? Both policies on other starts.

``policy_search_acc`` and ``policy_gradient_acc`` choose the feedback law by its mean over the
seven judged lead starts (41, 50, …, 100 m), so that mean may flatter it: the agents are judged
on the same starts but never trained on them. This script re-simulates, in the env, each best
feedback law and the shipped agent of the same observation on three sets of starts: the seven
judged ones, the twelve validation starts the agents' keep-best rule uses, and every start the
env draws (41 … 100 m). If the laws were fitted to the judged starts, their lead over the agent
would shrink on the others::

    python -m benchmarks.acc_heldout

writes ``benchmarks/results/acc-heldout.json`` (a few CPU seconds).
"""

from __future__ import annotations

import json
from typing import Any

import gymnasium as gym
import numpy as np

from benchmarks.acc_batch import NetworkPolicy, TanhNetwork
from benchmarks.common import ACC_ID, OPTIMUM_FILE, RESULTS_DIR, machine, single_thread
from rlcourse import pretrained, tasks
from rlcourse.envs.acc_model import ERROR_BONUS_THRESHOLD
from rlcourse.training import Trajectory, simulate

RESULTS_FILE = RESULTS_DIR / "acc-heldout.json"
LAWS = {"matlab": "acc_policy_gradient", "radar": "acc_policy_gradient_radar"}  # optimum.json
AGENTS = {"matlab": "acc-ddpg", "radar": "acc-ddpg-radar"}  # shipped agents
START_SETS: dict[str, tuple[float, ...]] = {
    "judged": tasks.ACC_LEAD_STARTS,
    "validation": tasks.ACC_VALIDATION_STARTS,
    "all": tuple(float(x) for x in range(41, 101)),  # 40 + U{1, …, 60}, the env's draw
}


def law(observation: str) -> NetworkPolicy:
    """The best feedback law of ``observation`` stored in ``results/optimum.json``."""
    stored = json.loads(OPTIMUM_FILE.read_text())[LAWS[observation]]
    return NetworkPolicy(TanhNetwork(observation, stored["hidden"]), np.asarray(stored["theta"]))


def reward_parts(trajectory: Trajectory) -> dict[str, float]:
    """An episode's return r = −(0.1·e² + u²) + M summed term by term: the steps that earned the
    bonus M (|e| ≤ 0.5 m/s), the error cost Σ 0.1·e² and the effort cost Σ u²."""
    after = trajectory.infos[1:]  # the reward of a step is computed on the sample after it
    errors = np.array([info["v_ref"] - info["v_ego"] for info in after])  # e (m/s)
    efforts = np.array([info["a_ego"] for info in after])  # u_{t−1}, the applied acceleration
    return {
        "bonus_steps": float(np.sum(errors**2 <= ERROR_BONUS_THRESHOLD)),
        "error_cost": float(np.sum(0.1 * errors**2)),
        "effort_cost": float(np.sum(efforts**2)),
    }


def episodes(policy: Any, observation: str, starts: tuple[float, ...]) -> dict[float, Trajectory]:
    """One deterministic episode of ``policy`` from each lead start, in the env, by start."""
    env = gym.make(ACC_ID, observation=observation)
    return {x: simulate(policy, env, options={"x0_lead": x}) for x in starts}


def measure() -> dict:
    """{observation: {"law" | "agent": {start set: mean return, "parts": {...}}}}; the parts
    (``reward_parts``) are the means over the judged starts. Every start is simulated once:
    the judged and the validation starts are among all sixty."""
    found: dict = {}
    for observation in LAWS:
        policies = {"law": law(observation), "agent": pretrained.load(AGENTS[observation])}
        found[observation] = {}
        for who, policy in policies.items():
            runs = episodes(policy, observation, START_SETS["all"])
            means = {
                name: float(np.mean([runs[x].total_reward for x in starts]))
                for name, starts in START_SETS.items()
            }
            parts = [reward_parts(runs[x]) for x in START_SETS["judged"]]
            means["parts"] = {key: float(np.mean([p[key] for p in parts])) for key in parts[0]}
            found[observation][who] = means
    return found


def main() -> None:
    single_thread()  # as in the learning runs, so the machine line holds for every file
    found = measure()
    for observation, means in found.items():
        for name in START_SETS:
            law_mean, agent_mean = means["law"][name], means["agent"][name]
            print(f"{observation:6s} {name:10s} law {law_mean:+7.1f}  agent {agent_mean:+7.1f}  "
                  f"gap {law_mean - agent_mean:5.1f}")  # fmt: skip
        for who in ("law", "agent"):
            print(
                f"{observation:6s} {who:5s} judged starts, mean per episode: "
                + ", ".join(f"{k} {v:.1f}" for k, v in means[who]["parts"].items())
            )
    RESULTS_FILE.write_text(
        json.dumps(
            {
                "machine": machine(),
                "command": "python -m benchmarks.acc_heldout",
                "starts": {k: list(v) for k, v in START_SETS.items()},
                "means": found,
            },
            indent=1,
        )
        + "\n"
    )
    print(f"wrote {RESULTS_FILE}")


if __name__ == "__main__":
    main()
