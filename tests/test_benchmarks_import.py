"""Every benchmark script imports on a plain course install, and the swing-up optimiser's
model is the env's plant: a refactor of the env must not leave a benchmark broken unseen."""

from __future__ import annotations

import importlib
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import rlcourse  # noqa: F401  (registers the environments)

BENCHMARKS = sorted(
    p.stem for p in (Path(__file__).parents[1] / "benchmarks").glob("*.py") if p.stem != "__init__"
)
OPTIONAL = {"acc_structure": "osqp"}  # benchmark-only packages, not in environment.txt


@pytest.mark.parametrize("name", BENCHMARKS)
def test_benchmark_module_imports(name):
    if name in OPTIONAL:
        pytest.importorskip(OPTIONAL[name], reason=f"benchmarks.{name} needs {OPTIONAL[name]}")
    importlib.import_module(f"benchmarks.{name}")


def test_pendulum_optimiser_model_steps_like_the_env():
    from benchmarks import optimum_pendulum as op

    env = gym.make("rlcourse/PendulumSwingUp-v0")
    env.reset(seed=0)
    theta, omega = np.pi, 0.0
    for u in np.random.default_rng(0).uniform(-2.0, 2.0, 40).astype(np.float32):
        theta, omega, _ = op._step(theta, omega, float(u))
        env.step(np.array([u]))
        inner = env.unwrapped
        assert (theta, omega) == pytest.approx((inner.theta, inner.theta_dot), abs=1e-9)
