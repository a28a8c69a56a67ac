"""The adaptive cruise control env: the python-control car model, reward, termination, reset."""

from __future__ import annotations

import math

import control
import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

import rlcourse  # noqa: F401  (registers the envs)
from rlcourse.envs.acc import AdaptiveCruiseControlEnv, car_state_space, discrete_car
from rlcourse.envs.acc_model import car_transfer_function


def _placed(
    ego: tuple[float, float], lead: tuple[float, float], **kwargs
) -> AdaptiveCruiseControlEnv:
    """An env whose cars are at (position, velocity), each cruising steadily."""
    env = AdaptiveCruiseControlEnv(**kwargs)
    env.reset(seed=0)
    env.ego = (ego[0], ego[1], ego[1])
    env.lead = (lead[0], lead[1], lead[1])
    env._measure()
    return env


def test_registered_with_600_steps_and_matlab_spaces():
    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")
    assert env.spec.max_episode_steps == 600
    assert env.action_space == gym.spaces.Box(-3.0, 2.0, (1,), np.float32)
    assert env.observation_space.shape == (3,) and env.observation_space.dtype == np.float32
    obs, info = env.reset(options={"x0_lead": 80.0})
    # d_rel = 70 ≥ d_safe = 10 + 1.4·20 = 38: speed control, e = 30 − 20
    np.testing.assert_allclose(obs, [10.0, 0.0, 20.0])
    assert info["d_rel"] == 70.0 and info["d_safe"] == pytest.approx(38.0)
    assert (info["v_ego"], info["v_lead"], info["v_ref"]) == (20.0, 25.0, 30.0)


def test_car_model_is_the_matlab_transfer_function():
    car = car_state_space()
    assert car.state_labels == ["position", "velocity", "v_command"]
    to_velocity = control.minreal(control.ss2tf(car[1, 0]), verbose=False)
    expected = car_transfer_function()  # 1/(s(0.5s + 1)), acceleration → velocity
    for s in (0.3j, 1.0 + 2.0j, 5.0):
        assert complex(to_velocity(s)) == pytest.approx(complex(expected(s)))
        assert complex(control.ss2tf(car[0, 0])(s)) == pytest.approx(complex(expected(s)) / s)


def test_discretisation_is_the_exact_zero_order_hold():
    car, ts = car_state_space(), 0.1
    n = car.nstates
    # ZOH from the matrix exponential of [[A, B], [0, 0]]·Ts, computed independently
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n:] = car.A, car.B
    expm = scipy.linalg.expm(block * ts)
    sampled = discrete_car(ts)
    assert sampled.dt == ts
    np.testing.assert_allclose(sampled.A, expm[:n, :n], atol=1e-12)
    np.testing.assert_allclose(sampled.B, expm[:n, n:], atol=1e-12)


def test_rollout_matches_forced_response_on_the_discretised_model():
    env = AdaptiveCruiseControlEnv()
    obs, info = env.reset(options={"x0_lead": 60.0})
    rng = np.random.default_rng(0)
    actions = rng.uniform(-4.0, 3.0, size=300)  # beyond the bounds too: the env clips
    ego, lead = [(info["x_ego"], info["v_ego"])], [(info["x_lead"], info["v_lead"])]
    for a in actions:
        obs, _, terminated, _, info = env.step(np.array([a], dtype=np.float32))
        ego.append((info["x_ego"], info["v_ego"]))
        lead.append((info["x_lead"], info["v_lead"]))
        assert not terminated

    sysd, ts = discrete_car(0.1), 0.1
    t = np.arange(len(actions) + 1) * ts
    u_ego = np.clip(np.append(actions.astype(np.float32), 0.0), -3.0, 2.0)
    u_lead = 0.6 * np.sin(0.2 * t)  # sampled at each step's start, held by the discrete model
    ego_ref = control.forced_response(sysd, T=t, U=u_ego, X0=[10.0, 20.0, 20.0])
    lead_ref = control.forced_response(sysd, T=t, U=u_lead, X0=[60.0, 25.0, 25.0])
    np.testing.assert_allclose(np.array(ego), ego_ref.states[:2].T, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(lead), lead_ref.states[:2].T, rtol=0, atol=1e-9)


def test_lead_acceleration_is_sampled_and_held():
    env = AdaptiveCruiseControlEnv()
    env.reset(options={"x0_lead": 80.0})
    for k in range(100):
        _, _, _, _, info = env.step(np.zeros(1, dtype=np.float32))
        assert info["a_lead"] == pytest.approx(0.6 * math.sin(0.2 * k * 0.1))
        assert info["time"] == pytest.approx((k + 1) * 0.1)


def test_integral_of_error_is_forward_euler():
    env = AdaptiveCruiseControlEnv()
    obs, _ = env.reset(options={"x0_lead": 50.0})
    for _ in range(50):
        prev = obs
        obs, *_ = env.step(np.array([1.0], dtype=np.float32))
        # ∫e_{k+1} = ∫e_k + Ts·e_k (the error of the previous sample)
        assert obs[1] == pytest.approx(prev[1] + 0.1 * prev[0], rel=1e-6)


@pytest.mark.parametrize(
    ("v_ego", "bonus"),
    [(29.51, 1.0), (29.49, 0.0), (30.49, 1.0), (30.51, 0.0), (30.0, 1.0)],
)
def test_reward_matches_hand_computation_either_side_of_the_bonus_band(v_ego, bonus):
    env = _placed(ego=(0.0, v_ego), lead=(1000.0, 25.0))  # far ahead: speed control, v_ref = 30
    _, reward, _, _, info = env.step(np.zeros(1, dtype=np.float32))
    assert info["v_ego"] == pytest.approx(v_ego) and info["v_ref"] == 30.0  # cruising steadily
    e = 30.0 - v_ego
    assert reward == pytest.approx(-(0.1 * e**2 + 0.0**2) + bonus, abs=1e-9)


def test_reward_uses_the_clipped_action_just_applied():
    env = _placed(ego=(0.0, 30.0), lead=(1000.0, 25.0))
    _, reward, _, _, info = env.step(np.array([7.0], dtype=np.float32))  # clipped to 2
    assert info["a_ego"] == 2.0
    e = info["v_ref"] - info["v_ego"]
    assert e**2 <= 0.25  # one step of 2 m/s² cannot leave the band yet
    assert reward == pytest.approx(-(0.1 * e**2 + 2.0**2) + 1.0)


def test_spacing_mode_tracks_the_slower_lead():
    env = _placed(ego=(0.0, 25.0), lead=(30.0, 22.0))  # d_rel 30 < d_safe 45
    _, _, _, _, info = env.step(np.zeros(1, dtype=np.float32))
    assert info["d_rel"] < info["d_safe"]
    assert info["v_ref"] == pytest.approx(info["v_lead"])


def test_modes_switch_in_matlabs_demonstration():
    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")
    env.reset(options={"x0_lead": 80.0})
    modes = []
    for _ in range(600):
        _, _, terminated, truncated, info = env.step(np.array([2.0], dtype=np.float32))
        spacing = info["d_rel"] < info["d_safe"]
        expected = min(info["v_lead"], 30.0) if spacing else 30.0
        assert info["v_ref"] == pytest.approx(expected)
        modes.append(spacing)
        if terminated or truncated:
            break
    assert not modes[0] and any(modes), "full throttle must reach the spacing mode"
    assert terminated, "full throttle ends by hitting the lead car"
    assert info["d_rel"] < 0


def test_terminates_when_the_ego_car_goes_backwards():
    env = _placed(ego=(0.0, 1.0), lead=(500.0, 25.0))
    for _ in range(100):
        _, _, terminated, _, info = env.step(np.array([-3.0], dtype=np.float32))
        assert terminated == (info["v_ego"] < 0)
        if terminated:
            break
    assert terminated


def test_terminates_on_a_collision():
    env = _placed(ego=(0.0, 30.0), lead=(5.0, 20.0))
    for _ in range(20):
        _, _, terminated, _, info = env.step(np.zeros(1, dtype=np.float32))
        assert terminated == (info["d_rel"] < 0)
        if terminated:
            break
    assert terminated


def test_random_lead_start_is_seeded_and_in_41_to_100():
    env = AdaptiveCruiseControlEnv()
    starts = [env.reset(seed=seed)[1]["x_lead"] for seed in range(300)]
    assert set(starts) <= set(range(41, 101))
    assert len(set(starts)) > 50 and min(starts) < 45 and max(starts) > 96
    assert [env.reset(seed=seed)[1]["x_lead"] for seed in range(300)] == starts
    assert env.reset(seed=1, options={"x0_lead": 80})[1]["x_lead"] == 80.0


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.array([np.nan], dtype=np.float32), "nan"),
        (np.array([-np.inf], dtype=np.float32), "inf"),
        (np.zeros(2, dtype=np.float32), r"shape \(2,\), expected \(1,\)"),
    ],
)
def test_invalid_actions_raise(action, message):
    env = AdaptiveCruiseControlEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_reset_rejects_unknown_or_bad_options():
    env = AdaptiveCruiseControlEnv()
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"x_lead": 80.0})
    with pytest.raises(ValueError, match="finite"):
        env.reset(options={"x0_lead": float("inf")})


def test_student_reward_drives_the_env():
    env = AdaptiveCruiseControlEnv(reward_fn=lambda e, u_prev: e + 100.0 * u_prev)
    obs, _ = env.reset(options={"x0_lead": 80.0})
    next_obs, reward, *_ = env.step(np.array([0.5], dtype=np.float32))
    assert reward == pytest.approx(float(next_obs[0]) + 50.0, abs=1e-5)
