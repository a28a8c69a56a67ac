"""``safe_distance_reward`` (exercise 5.8's reference) and the ``SafeDistanceReward`` wrapper."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import rlcourse  # noqa: F401  (registers the envs)
from rlcourse.envs.acc import SafeDistanceReward
from rlcourse.envs.acc_model import acc_reward, safe_distance_reward

ENV_ID = "rlcourse/AdaptiveCruiseControl-v0"


def test_reference_adds_nothing_outside_and_grows_with_depth_inside():
    assert safe_distance_reward(0.3, -0.5, 50.0, 40.0) == acc_reward(0.3, -0.5)
    assert safe_distance_reward(0.3, -0.5, 40.0, 40.0) == acc_reward(0.3, -0.5)
    costs = [acc_reward(0.3, -0.5) - safe_distance_reward(0.3, -0.5, 40.0 - d, 40.0) for d in
             (1.0, 5.0, 10.0)]  # fmt: skip
    np.testing.assert_allclose(costs, [0.1, 2.5, 10.0])  # w·depth², w = 0.1 per m²


def test_wrapper_pays_the_designed_reward_and_keeps_matlabs_in_info():
    plain = gym.make(ENV_ID, observation="radar")
    wrapped = SafeDistanceReward(gym.make(ENV_ID, observation="radar"), safe_distance_reward)
    plain.reset(options={"x0_lead": 41.0})  # starts 7 m inside the safe distance
    wrapped.reset(options={"x0_lead": 41.0})
    actions = np.random.default_rng(0).uniform(-3.0, 2.0, size=(300, 1)).astype(np.float32)
    inside = outside = 0
    for action in actions:
        obs_p, r_plain, term_p, _, info_p = plain.step(action)
        obs_w, r_wrapped, term_w, _, info = wrapped.step(action)
        np.testing.assert_array_equal(obs_p, obs_w)  # the wrapper changes the reward only
        assert info["matlab_reward"] == r_plain
        e = info["v_ref"] - info["v_ego"]
        want = safe_distance_reward(e, info["a_ego"], info["d_rel"], info["d_safe"])
        assert r_wrapped == pytest.approx(want, abs=1e-12)
        if info["d_rel"] < info["d_safe"]:
            assert r_wrapped < r_plain
            inside += 1
        else:
            assert r_wrapped == r_plain
            outside += 1
        assert term_p == term_w
        if term_p:
            break
    assert inside > 0 and outside > 0  # both branches were met


def test_wrapper_refuses_a_reward_that_is_not_a_function():
    with pytest.raises(TypeError, match=r"reward_fn\(e, u_prev, d_rel, d_safe\)"):
        SafeDistanceReward(gym.make(ENV_ID), 0.1)


def test_the_wrapped_env_can_be_remade_from_its_spec():
    # training builds its evaluation env with gym.make(env.spec): it must pay the same reward
    env = SafeDistanceReward(gym.make(ENV_ID, observation="radar"), safe_distance_reward)
    again = gym.make(env.spec)
    assert isinstance(again, SafeDistanceReward) and again.reward_fn is safe_distance_reward
    assert again.unwrapped.observation == "radar"
    for e in (env, again):
        e.reset(options={"x0_lead": 41.0})
    step = np.array([0.5], dtype=np.float32)
    assert env.step(step)[1] == again.step(step)[1]
