"""Time inside the safe distance and the deepest intrusion (``rlcourse.acc_metrics``), in ACC
evaluation (``Task.evaluate``) and in ``python -m rlcourse evaluate``."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import rlcourse  # noqa: F401  (registers the envs)
from rlcourse import checkpoint, tasks
from rlcourse.__main__ import main
from rlcourse.acc_metrics import INTRUSION_KEYS, intrusion
from rlcourse.training import evaluate, simulate

ENV_ID = "rlcourse/AdaptiveCruiseControl-v0"


class _Constant:
    """Always the same acceleration (m/s²)."""

    def __init__(self, a: float) -> None:
        self.a = np.array([a], dtype=np.float32)

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        return self.a


def test_coasting_from_80_m_never_enters_the_safe_distance():
    # u = 0: the ego car keeps 20 m/s, the lead car 25 m/s or more: the gap only opens
    trajectory = simulate(_Constant(0.0), gym.make(ENV_ID), options={"x0_lead": 80.0})
    assert len(trajectory) == 600
    assert intrusion(trajectory) == {"time_inside_s": 0.0, "max_intrusion_m": 0.0}


def test_a_tailgater_intrudes_and_the_numbers_are_the_infos():
    # +1 m/s² from 60 m: the ego car soon drives faster than the lead and closes in
    trajectory = simulate(_Constant(1.0), gym.make(ENV_ID), options={"x0_lead": 60.0})
    metrics = intrusion(trajectory)
    inside = [i for i in trajectory.infos[1:] if i["d_rel"] < i["d_safe"]]
    assert len(inside) > 10
    assert metrics["time_inside_s"] == pytest.approx(0.1 * len(inside))
    deepest = max(i["d_safe"] - i["d_rel"] for i in trajectory.infos)
    assert metrics["max_intrusion_m"] == pytest.approx(deepest) and deepest > 1.0


def test_time_counts_steps_and_depth_counts_the_start():
    # from 41 m the ego car starts inside: d_safe − d_rel = 1.4·20 + 10 − 31 = 7 m; braking
    # hard opens the gap and shrinks d_safe, so the start is the deepest sample
    trajectory = simulate(_Constant(-3.0), gym.make(ENV_ID), options={"x0_lead": 41.0})
    metrics = intrusion(trajectory)
    assert metrics["max_intrusion_m"] == pytest.approx(7.0)
    steps_inside = sum(i["d_rel"] < i["d_safe"] for i in trajectory.infos[1:])
    assert 0 < steps_inside < len(trajectory)
    assert metrics["time_inside_s"] == pytest.approx(0.1 * steps_inside)


@pytest.mark.parametrize("name", ["acc-ddpg", "acc-ddpg-radar"])
def test_acc_evaluation_adds_the_metrics_per_start(name):
    task = tasks.get(name)
    agent = task.make_agent(seed=0)
    result = task.evaluate(agent)
    starts = task.evaluation_reset_options
    env = task.make_env()
    expected = [intrusion(simulate(agent, env, seed=k, options=o)) for k, o in enumerate(starts)]
    for key in INTRUSION_KEYS:
        assert result[key] == [m[key] for m in expected]
    # the keys that were there before are unchanged
    returns = evaluate(agent, env, episodes=len(starts), seed=0, reset_options=starts)
    assert result["returns"] == returns
    assert result["return"] == pytest.approx(np.mean(result["returns"]))
    assert result["return_80m"] == result["returns"][4]


def test_other_tasks_have_no_intrusion_keys():
    task = tasks.get("cliffwalking-qlearning")
    result = task.evaluate(task.make_agent(seed=0))
    assert not set(INTRUSION_KEYS) & set(result)


def test_cli_prints_the_metrics_beside_each_return(tmp_path, capsys):
    task = tasks.get("acc-ddpg")
    agent = task.make_agent(seed=0)
    path = checkpoint.save(agent, tmp_path / "acc.pt", task="acc-ddpg")
    result = task.evaluate(agent)
    assert main(["evaluate", str(path)]) == 0
    lines = re.findall(r"^x0_lead=.*$", capsys.readouterr().out, re.MULTILINE)
    assert len(lines) == len(tasks.ACC_LEAD_STARTS)
    pattern = r"x0_lead=(\S+): (\S+)   inside d_safe +(\S+) s, deepest +(\S+) m"
    for k, line in enumerate(lines):
        start, value, seconds, depth = re.fullmatch(pattern, line).groups()
        assert float(start) == tasks.ACC_LEAD_STARTS[k]
        assert float(value) == pytest.approx(result["returns"][k], abs=0.005)
        assert float(seconds) == pytest.approx(result["time_inside_s"][k], abs=0.05)
        assert float(depth) == pytest.approx(result["max_intrusion_m"][k], abs=0.005)
