"""Steps per second of the course's environments, against Gymnasium and python-control.

Run ``python benchmarks/env_throughput.py`` (``--seconds`` per measurement, ``--repeats``).
Compared in one run, single-threaded, best of several repeats:

- ``rlcourse/PendulumSwingUp-v0`` (RK4, 5 substeps) against Gymnasium's ``Pendulum-v1``
  (one semi-implicit Euler step), both through ``gym.make`` with the same wrappers;
- ``rlcourse/AdaptiveCruiseControl-v0`` (cached ZOH matrices) against the same env advanced
  with one ``control.forced_response`` call per step on the same discretised model.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

os.environ.setdefault("OMP_NUM_THREADS", "1")  # single-threaded, before numpy loads

import control  # noqa: E402
import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import rlcourse  # noqa: E402, F401  (registers the envs)
from rlcourse.envs.acc import AdaptiveCruiseControlEnv  # noqa: E402


class ForcedResponseACC(AdaptiveCruiseControlEnv):
    """The ACC env, but each step calls ``control.forced_response`` once (both cars at once)."""

    def __init__(self) -> None:
        super().__init__()
        self.pair = control.append(self.model, self.model)  # 6 states: ego, then lead
        self._t = np.array([0.0, self.ts])

    def _advance_cars(self, a_ego, a_lead):
        u = np.array([[a_ego, a_ego], [a_lead, a_lead]])
        response = control.forced_response(self.pair, T=self._t, U=u, X0=[*self.ego, *self.lead])
        x = response.states[:, -1]
        return tuple(x[:3].tolist()), tuple(x[3:].tolist())


def _actions(env: gym.Env, n: int = 1024) -> list:
    env.action_space.seed(0)
    return [env.action_space.sample() for _ in range(n)]


def steps_per_second(env: gym.Env, actions: list, seconds: float) -> float:
    """Steps/s of one run of about ``seconds`` (resets at episode ends are counted in)."""
    steps, start = 0, time.perf_counter()
    while True:
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        steps += len(actions)
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return steps / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="length of one measurement")
    parser.add_argument("--repeats", type=int, default=5, help="measurements per env (best kept)")
    args = parser.parse_args()

    runs: dict[str, Callable[[], gym.Env]] = {
        "Pendulum-v1 (Gymnasium)": lambda: gym.make("Pendulum-v1"),
        "rlcourse/PendulumSwingUp-v0": lambda: gym.make("rlcourse/PendulumSwingUp-v0"),
        "rlcourse/PendulumSwingUpDiscrete-v0": lambda: gym.make(
            "rlcourse/PendulumSwingUpDiscrete-v0"
        ),
        "rlcourse/AdaptiveCruiseControl-v0": lambda: gym.make("rlcourse/AdaptiveCruiseControl-v0"),
        "ACC, forced_response per step": lambda: gym.wrappers.TimeLimit(ForcedResponseACC(), 600),
        "rlcourse/VacuumRoom-v0": lambda: gym.make("rlcourse/VacuumRoom-v0"),
    }
    envs = {name: make() for name, make in runs.items()}
    actions = {name: _actions(env) for name, env in envs.items()}
    for env in envs.values():
        env.reset(seed=0)
    # Round-robin: every env is measured once per round, so a change in machine load during
    # the run affects all of them alike; the best round of each is kept.
    rates = dict.fromkeys(envs, 0.0)
    for _ in range(args.repeats):
        for name, env in envs.items():
            seconds = args.seconds / 4 if "forced_response" in name else args.seconds
            rates[name] = max(rates[name], steps_per_second(env, actions[name], seconds))
    print(f"{'environment':40s} {'steps/s':>12s}")
    for name, rate in rates.items():
        print(f"{name:40s} {rate:12,.0f}")

    pendulum = rates["rlcourse/PendulumSwingUp-v0"] / rates["Pendulum-v1 (Gymnasium)"]
    discrete = rates["rlcourse/PendulumSwingUpDiscrete-v0"] / rates["Pendulum-v1 (Gymnasium)"]
    acc = rates["rlcourse/AdaptiveCruiseControl-v0"] / rates["ACC, forced_response per step"]
    vacuum_episode = 1800 / rates["rlcourse/VacuumRoom-v0"]
    print()
    print(f"PendulumSwingUp-v0 / Pendulum-v1:          {pendulum:6.2f}x  (target >= 1.0)")
    print(f"PendulumSwingUpDiscrete-v0 / Pendulum-v1:  {discrete:6.2f}x")
    print(f"ACC cached ZOH / forced_response per step: {acc:6.1f}x  (target >= 30)")
    print(f"VacuumRoom-v0: one 1800-step episode in    {vacuum_episode * 1000:6.1f} ms")


if __name__ == "__main__":
    main()
