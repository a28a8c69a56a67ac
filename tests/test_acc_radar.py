"""The ACC env's ``observation="radar"``, the "acc-radar" preset and the acc-ddpg-radar task."""

from __future__ import annotations

import json
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import rlcourse  # noqa: F401  (registers the envs)
from rlcourse import checkpoint, tasks
from rlcourse.__main__ import main
from rlcourse.agents.ddpg import DDPG_PRESETS, DDPGAgent
from rlcourse.envs.acc import AdaptiveCruiseControlEnv
from rlcourse.envs.acc_model import safe_distance

ENV_ID = "rlcourse/AdaptiveCruiseControl-v0"


def _radar_from_state(env: gym.Env) -> tuple[float, float]:
    """d_rel − d_safe (m) and v_lead − v_ego (m/s) from the env's own car states."""
    acc = env.unwrapped
    (x_ego, v_ego, _), (x_lead, v_lead, _) = acc.ego, acc.lead
    d_rel = x_lead - x_ego
    return d_rel - safe_distance(v_ego, acc.t_gap, acc.d_default), v_lead - v_ego


def _actions(n: int, seed: int = 0) -> np.ndarray:
    # beyond the bounds too: the env clips
    return np.random.default_rng(seed).uniform(-3.5, 3.0, size=(n, 1)).astype(np.float32)


def test_radar_space_and_reset_values_from_the_state():
    env = gym.make(ENV_ID, observation="radar")
    assert env.observation_space == gym.spaces.Box(-np.inf, np.inf, (5,), np.float32)
    obs, info = env.reset(options={"x0_lead": 80.0})
    assert obs.shape == (5,) and obs.dtype == np.float32
    gap, closing = _radar_from_state(env)
    assert obs[3] == np.float32(gap) and obs[4] == np.float32(closing)
    # by hand: d_rel = 80 − 10 = 70, d_safe = 1.4·20 + 10 = 38; v_lead − v_ego = 25 − 20
    np.testing.assert_allclose(obs, [10.0, 0.0, 20.0, 32.0, 5.0])
    assert gap == info["d_rel"] - info["d_safe"]


def test_radar_entries_follow_the_state_through_both_modes():
    env = gym.make(ENV_ID, observation="radar")
    obs, _ = env.reset(options={"x0_lead": 60.0})
    noise = np.random.default_rng(0).normal(scale=1.0, size=600)
    modes = set()
    for n in noise:
        action = np.array([0.5 * obs[0] + n], dtype=np.float32)  # a P controller on e, noisy
        obs, _, terminated, truncated, info = env.step(action)
        gap, closing = _radar_from_state(env)
        assert obs[3] == np.float32(gap) and obs[4] == np.float32(closing)
        if abs(gap) > 1e-3:  # the sign says the mode: spacing control when d_rel < d_safe
            assert (obs[3] < 0) == (info["d_rel"] < info["d_safe"])
            modes.add(bool(obs[3] < 0))
        if terminated or truncated:
            break
    assert modes == {True, False}, "the rollout must visit both modes"


def test_first_three_entries_are_the_default_observation():
    matlab, radar = gym.make(ENV_ID), gym.make(ENV_ID, observation="radar")
    a, _ = matlab.reset(seed=5)
    b, _ = radar.reset(seed=5)  # the same random lead start
    np.testing.assert_array_equal(b[:3], a)
    for action in _actions(600, seed=1):
        a, r_a, term_a, trunc_a, _ = matlab.step(action)
        b, r_b, term_b, trunc_b, _ = radar.step(action)
        np.testing.assert_array_equal(b[:3], a)  # bit for bit
        assert (r_a, term_a, trunc_a) == (r_b, term_b, trunc_b)
        if term_a or trunc_a:
            break


def test_default_observation_is_unchanged():
    default, explicit = gym.make(ENV_ID), gym.make(ENV_ID, observation="matlab")
    assert default.unwrapped.observation == "matlab"
    assert default.observation_space == gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
    obs, _ = default.reset(seed=2)
    np.testing.assert_array_equal(obs, explicit.reset(seed=2)[0])
    for action in _actions(100, seed=2):
        obs, *_ = default.step(action)
        acc = default.unwrapped
        expected = np.array([acc.e, acc.e_integral, acc.ego[1]], dtype=np.float32)  # [e, ∫e, v]
        assert obs.dtype == np.float32
        np.testing.assert_array_equal(obs, expected)
        np.testing.assert_array_equal(obs, explicit.step(action)[0])


@pytest.mark.parametrize("make", [AdaptiveCruiseControlEnv, lambda **kw: gym.make(ENV_ID, **kw)])
def test_unknown_observation_is_refused_with_the_choices(make):
    with pytest.raises(
        ValueError, match=r"unknown observation 'lidar': use one of 'matlab', 'radar'"
    ):
        make(observation="lidar")


def test_check_env_passes_for_the_radar_observation():
    env = gym.make(ENV_ID, observation="radar")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    # as for the default (tests/test_env_checker.py): the bounds are physical, obs unbounded
    allowed = ("symmetric and normalized space", "infinity")
    unexpected = [str(w.message) for w in caught if not any(p in str(w.message) for p in allowed)]
    assert not unexpected


def _rollout(seed: int, steps: int = 300) -> list:
    env = gym.make(ENV_ID, observation="radar")
    env.action_space.seed(seed)
    trace = [env.reset(seed=seed)[0].tolist()]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        trace.append((obs.tolist(), reward, terminated))
        if terminated or truncated:
            trace.append(env.reset()[0].tolist())
    return trace


def test_radar_env_is_deterministic_under_a_seed():
    first = _rollout(3)
    assert _rollout(3) == first
    assert _rollout(4) != first


# --- the preset -------------------------------------------------------------------------------


def test_radar_preset_warms_up_like_acc():
    # the warm-up is a = K·S + N; with zero gains on the radar entries it is "acc"'s a = 0.45·e + N
    matlab, radar = gym.make(ENV_ID), gym.make(ENV_ID, observation="radar")
    acc = DDPGAgent(matlab.observation_space, matlab.action_space, DDPG_PRESETS["acc"], seed=0)
    ours = DDPGAgent(radar.observation_space, radar.action_space, DDPG_PRESETS["acc-radar"], seed=0)
    obs_m, _ = matlab.reset(options={"x0_lead": 80.0})
    obs_r, _ = radar.reset(options={"x0_lead": 80.0})
    for _ in range(200):  # well inside learning_starts
        a_m, a_r = acc.act(obs_m), ours.act(obs_r)
        np.testing.assert_array_equal(a_r, a_m)
        obs_m, *_ = matlab.step(a_m)
        obs_r, *_ = radar.step(a_r)


def test_radar_preset_scales_the_radar_entries_to_about_one():
    cfg = DDPG_PRESETS["acc-radar"]
    env = gym.make(ENV_ID, observation="radar")
    agent = DDPGAgent(env.observation_space, env.action_space, cfg, seed=0)
    scaled = []
    for x0_lead in tasks.ACC_LEAD_STARTS:
        obs, _ = env.reset(options={"x0_lead": x0_lead})
        for _ in range(600):  # the warm-up controller's episodes
            scaled.append((obs - np.array(cfg.obs_offset)) * np.array(cfg.obs_scale))
            obs, _, terminated, truncated, _ = env.step(agent.act(obs))
            if terminated or truncated:
                break
    radar = np.abs(np.array(scaled)[:, 3:])
    assert radar.max() < 1.5, radar.max(axis=0)  # no input far beyond ±1
    assert (radar.max(axis=0) > 0.3).all(), radar.max(axis=0)  # and none squashed to ~0
    # the actor's own input layer applies the same (S − offset)·scale
    inputs = agent.actor[0](torch.as_tensor(obs[None])).detach().numpy()[0]
    expected = (obs - np.array(cfg.obs_offset)) * np.array(cfg.obs_scale)
    np.testing.assert_allclose(inputs, expected, rtol=1e-6, atol=1e-6)


# --- the task and its checkpoint -------------------------------------------------------------


def test_radar_task_is_acc_ddpg_on_the_radar_observation():
    radar, acc = tasks.get("acc-ddpg-radar"), tasks.get("acc-ddpg")
    assert radar.make_env().observation_space.shape == (5,)
    assert acc.make_env().observation_space.shape == (3,)  # acc-ddpg keeps MATLAB's
    assert radar.make_agent(seed=0).observation_space.shape == (5,)
    assert radar.evaluation_reset_options == acc.evaluation_reset_options
    assert radar.matlab_rule == acc.matlab_rule and radar.optimum == acc.optimum
    assert radar.options(quick=False) == acc.options(quick=False)  # the tuned run
    matlab = radar.options(quick=False, preset="acc-matlab")
    assert matlab == acc.options(quick=False, preset="acc-matlab")  # MATLAB's rule
    assert radar.options(quick=True) == acc.options(quick=True)


def test_radar_task_trains_quick_and_its_checkpoint_evaluates(tmp_path, capsys):
    out = tmp_path / "radar.pt"
    assert main(["train", "acc-ddpg-radar", "--quick", "--out", str(out), "--no-progress"]) == 0
    manifest = json.loads(out.with_suffix(".json").read_text())
    assert manifest["task"] == "acc-ddpg-radar" and manifest["preset"] == "acc-radar"
    agent = checkpoint.load(out)
    assert agent.checkpoint_info["task"] == "acc-ddpg-radar"
    assert agent.observation_space.shape == (5,)
    capsys.readouterr()
    assert main(["evaluate", str(out)]) == 0
    printed = capsys.readouterr().out
    assert len(re.findall(r"^x0_lead=", printed, re.MULTILINE)) == len(tasks.ACC_LEAD_STARTS)
    mean = float(re.search(r"mean return: (\S+)", printed)[1])
    assert mean == pytest.approx(manifest["evaluation"]["return"], abs=0.01)  # the same agent
    # on the task of another observation: a clear error, not a shape error inside torch
    assert main(["evaluate", str(out), "--task", "acc-ddpg"]) == 2
    err = capsys.readouterr().err
    assert "(5,)" in err and "(3,)" in err and "'acc-ddpg-radar'" in err
