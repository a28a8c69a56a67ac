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


@pytest.mark.parametrize("gamma", [1.0, 0.99])
def test_pendulum_optimiser_gradient_matches_finite_differences(gamma):
    from benchmarks import optimum_pendulum as op

    v = np.random.default_rng(1).uniform(-1.5, 1.5, 60)  # inside the bounds: clip is smooth
    _, grad = op.episode_return(v, True, op.GATE_ANGLE, gamma)
    for t in (0, 17, 59):
        step = np.zeros_like(v)
        step[t] = 1e-6
        up, _ = op.episode_return(v + step, False, op.GATE_ANGLE, gamma)
        down, _ = op.episode_return(v - step, False, op.GATE_ANGLE, gamma)
        assert grad[t] == pytest.approx((up - down) / 2e-6, rel=1e-4, abs=1e-6)


def test_discounting_weights_late_rewards_less():
    from benchmarks import optimum_pendulum as op

    v = np.zeros(100)  # hanging still: every reward is -π²
    undiscounted, _ = op.episode_return(v, False)
    discounted, _ = op.episode_return(v, False, op.GATE_ANGLE, 0.99)
    assert undiscounted == pytest.approx(-100 * np.pi**2)
    assert discounted == pytest.approx(-(np.pi**2) * (1 - 0.99**100) / (1 - 0.99))


def test_swingup_plateau_records_a_greedy_return_per_episode():
    from benchmarks import swingup_plateau

    record = swingup_plateau.run("dqn", 0, 2)
    assert len(record["greedy_returns"]) == 2
    assert record["best"] == max(record["greedy_returns"])
    assert record["plateau"] == float(np.median(record["greedy_returns"]))


@pytest.mark.parametrize("task", ["pendulum-ddpg", "pendulum-dqn"])
def test_variant_comparisons_change_only_their_presets_fields(task):
    import dataclasses

    from benchmarks.sb3_compare import COMPARISONS
    from rlcourse.agents.ddpg import DDPG_PRESETS
    from rlcourse.agents.dqn import DQN_PRESETS

    base, variants = COMPARISONS[task], COMPARISONS[f"{task}-variants"]
    assert (variants.env_id, variants.rule, variants.episode_steps) == (
        base.env_id,
        base.rule,
        base.episode_steps,
    )
    presets = DDPG_PRESETS if task.endswith("ddpg") else DQN_PRESETS
    first = base.learners[0]
    assert variants.learners[0].name == first.name and not variants.learners[0].overrides()
    for learner in variants.learners:
        assert (learner.kind, learner.cap) == (first.kind, first.cap)
        preset = presets[learner.settings["preset"]]
        config = dataclasses.replace(preset, **learner.overrides())  # a typo'd field raises
        changed = {f.name for f in dataclasses.fields(preset)} - {
            f.name
            for f in dataclasses.fields(preset)
            if getattr(config, f.name) == getattr(preset, f.name)
        }
        assert changed == set(learner.overrides()), learner.name


def test_report_names_each_cpu_with_its_files(tmp_path, monkeypatch):
    import json

    from benchmarks import report

    def machine(cpu):
        return {
            "cpu": cpu,
            "nproc": 2,
            "python": "3.11",
            "torch": "2.13.0+cpu",
            "stable_baselines3": "2.9.2",
            "torch_threads": 1,
            "load_average_at_start": 1.0,
        }

    monkeypatch.setattr(report, "RESULTS_DIR", tmp_path)
    (tmp_path / "a.json").write_text(json.dumps({"machine": machine("Intel X")}))
    assert report._machine_lines()[0].startswith("- CPU: Intel X, ")
    (tmp_path / "b.json").write_text(json.dumps({"machine": machine("AMD Y")}))
    assert report._machine_lines()[0].startswith("- CPU: Intel X (a.json); AMD Y (b.json), ")
