"""The robot vacuum env of lecture 4.1.4: motion, walls, dust, actions, speed."""

from __future__ import annotations

import math
import time

import gymnasium as gym
import numpy as np
import pytest

import rlcourse  # noqa: F401  (registers the envs)
from rlcourse.envs.vacuum import VacuumRoomEnv
from rlcourse.envs.vacuum_model import vacuum_policy

FORWARD = (0, np.zeros(1, dtype=np.float32))


def _rotate(angle: float) -> tuple[int, np.ndarray]:
    return (1, np.array([angle], dtype=np.float32))


def test_registered_for_30_minutes_with_tuple_actions():
    env = gym.make("rlcourse/VacuumRoom-v0")
    assert env.spec.max_episode_steps == 1800
    assert isinstance(env.action_space, gym.spaces.Tuple)
    assert env.action_space[0] == gym.spaces.Discrete(2)
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(obs, [2.5, 2.0, 1.0, 0.0])
    assert info["dust_collected"] == 0.0 and info["fraction_cleaned"] == 0.0


def test_forward_moves_along_the_heading_and_rotate_turns_in_place():
    env = VacuumRoomEnv()
    env.reset(options={"x": 2.0, "y": 2.0, "heading": 0.0})
    obs, *_ = env.step(FORWARD)
    np.testing.assert_allclose(obs[:2], [2.3, 2.0], atol=1e-6)
    obs, *_ = env.step(_rotate(math.pi / 2))
    np.testing.assert_allclose(obs, [2.3, 2.0, 0.0, 1.0], atol=1e-6)
    obs, *_ = env.step(FORWARD)
    np.testing.assert_allclose(obs[:2], [2.3, 2.3], atol=1e-6)


def test_the_robot_stops_at_a_wall():
    env = VacuumRoomEnv()
    env.reset(options={"x": 4.0, "y": 1.0, "heading": math.radians(30)})
    xs = []
    for _ in range(20):
        obs, *_ = env.step(FORWARD)
        xs.append(obs[0])
        assert env.robot_radius - 1e-9 <= env.x <= env.width - env.robot_radius + 1e-9
        assert env.robot_radius - 1e-9 <= env.y <= env.height - env.robot_radius + 1e-9
    assert xs[-1] == pytest.approx(env.width - env.robot_radius)
    assert xs[-1] == xs[-2]  # facing the wall, it stays put


def test_one_forward_step_cleans_exactly_the_swept_capsule():
    env = VacuumRoomEnv()
    env.reset(options={"x": 1.03, "y": 2.01, "heading": 0.4})
    before = env.dust.copy()
    _, reward, _, _, info = env.step(FORWARD)
    x0, y0, x1, y1 = 1.03, 2.01, env.x, env.y
    # brute force over every cell centre: distance to the segment ≤ robot radius
    expected = 0
    for j in range(env.ny):
        for i in range(env.nx):
            cx, cy = (i + 0.5) * 0.1, (j + 0.5) * 0.1
            t = ((cx - x0) * (x1 - x0) + (cy - y0) * (y1 - y0)) / 0.3**2
            t = min(max(t, 0.0), 1.0)
            hit = math.hypot(cx - x0 - t * (x1 - x0), cy - y0 - t * (y1 - y0)) <= 0.17
            expected += hit
            assert (env.dust[j, i] == 0.0) == hit
    assert reward == expected == before.sum() - env.dust.sum()
    assert info["dust_collected"] == reward


def test_reward_is_the_dust_picked_up_and_never_twice():
    env = VacuumRoomEnv()
    env.reset(seed=0)
    _, first, *_ = env.step(_rotate(0.5))  # the disc under the robot at the start
    _, again, *_ = env.step(_rotate(-0.5))
    assert first > 0 and again == 0.0
    total = first
    rng = np.random.default_rng(0)
    for _ in range(300):
        _, reward, _, _, info = env.step(vacuum_policy(rng, 0.7, math.pi / 2))
        total += reward
    assert info["dust_collected"] == pytest.approx(total)
    assert info["fraction_cleaned"] == pytest.approx(total / env.total_dust)
    assert env.dust.sum() == pytest.approx(env.total_dust - total)


def test_policy_pairs_and_space_samples_are_the_same_actions():
    a, b = VacuumRoomEnv(), VacuumRoomEnv()
    a.reset(seed=0)
    b.reset(seed=0)
    for move, angle in [("forward", 0.0), ("rotate", 1.0), ("forward", 0.0), ("rotate", -2.5)]:
        obs_a, r_a, *_ = a.step((move, angle))
        obs_b, r_b, *_ = b.step((0, np.zeros(1)) if move == "forward" else _rotate(angle))
        np.testing.assert_array_equal(obs_a, obs_b)
        assert r_a == r_b


def test_turns_beyond_pi_are_clipped():
    a, b = VacuumRoomEnv(), VacuumRoomEnv()
    a.reset()
    b.reset()
    a.step(("rotate", 10.0))
    b.step(("rotate", math.pi))
    assert a.heading == b.heading


@pytest.mark.parametrize(
    ("action", "message"),
    [
        ("forward", "not a pair"),
        (("jump", 0.0), "unknown"),
        ((2, np.zeros(1)), "out of range"),
        ((1, np.array([np.nan])), "finite"),
        ((1, np.zeros(2)), r"shape \(2,\)"),
        ((0.5, 0.0), "not 0/1"),
    ],
)
def test_invalid_actions_raise(action, message):
    env = VacuumRoomEnv()
    env.reset()
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_a_full_episode_is_fast_and_keeps_the_path():
    env = gym.make("rlcourse/VacuumRoom-v0")
    rng = np.random.default_rng(1)
    start = time.perf_counter()
    env.reset(seed=1)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, info = env.step(vacuum_policy(rng, 0.8, math.pi / 2))
        assert not terminated
        steps += 1
    elapsed = time.perf_counter() - start
    assert steps == 1800
    assert elapsed < 1.0
    path = env.unwrapped.path
    assert path.shape == (1801, 2)
    assert 0.5 < info["fraction_cleaned"] < 1.0  # erratic, but it covers most of the floor


def test_random_start_is_seeded():
    env = VacuumRoomEnv(random_start=True)
    first = env.reset(seed=5)[0]
    assert not np.array_equal(first, env.reset(seed=6)[0])
    np.testing.assert_array_equal(first, env.reset(seed=5)[0])
    assert env.observation_space.contains(first)
