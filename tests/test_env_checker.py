"""Every registered env passes Gymnasium's check_env and is deterministic under a seed."""

from __future__ import annotations

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlcourse  # noqa: F401  (registers the envs)
from rlcourse.envs import ENV_IDS

# Warnings check_env is expected to give, and why they are fine here.
ALLOWED = {
    # the torque and acceleration bounds are physical (±2 N·m, [-3, 2] m/s², ±π rad)
    "rlcourse/PendulumSwingUp-v0": ["symmetric and normalized space", "infinity"],
    # θ̇ is unbounded: the MATLAB model has no speed limit
    "rlcourse/PendulumSwingUpDiscrete-v0": ["infinity"],
    # the ACC observations are unbounded, as MATLAB's rlNumericSpec([3 1])
    "rlcourse/AdaptiveCruiseControl-v0": ["symmetric and normalized space", "infinity"],
    "rlcourse/VacuumRoom-v0": ["symmetric and normalized space"],
}


SECTIONS = (
    "## Description",
    "## Action Space",
    "## Observation Space",
    "## Rewards",
    "## Starting State",
    "## Episode End",
    "## Transition Dynamics",
    "## Arguments",
    "## Version History",
)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_classes_document_the_gymnasium_sections(env_id):
    doc = type(gym.make(env_id).unwrapped).__doc__
    missing = [section for section in SECTIONS if section not in doc]
    assert not missing


def test_env_classes_are_importable_from_the_package():
    from rlcourse.envs import AdaptiveCruiseControlEnv, PendulumSwingUpEnv, VacuumRoomEnv

    assert gym.make("rlcourse/PendulumSwingUp-v0").unwrapped.__class__ is PendulumSwingUpEnv
    assert AdaptiveCruiseControlEnv.__name__ == "AdaptiveCruiseControlEnv"
    assert VacuumRoomEnv.__name__ == "VacuumRoomEnv"
    with pytest.raises(AttributeError):
        rlcourse.envs.NoSuchEnv  # noqa: B018


def test_all_four_ids_are_registered():
    assert set(ENV_IDS) == set(ALLOWED)
    for env_id in ENV_IDS:
        assert env_id in gym.registry


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes_with_only_the_expected_warnings(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    unexpected = [
        str(w.message)
        for w in caught
        if not any(re.search(pattern, str(w.message)) for pattern in ALLOWED[env_id])
    ]
    assert not unexpected


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_spaces_are_float32(env_id):
    env = gym.make(env_id)
    assert env.observation_space.dtype == np.float32
    boxes = (
        env.action_space.spaces
        if isinstance(env.action_space, gym.spaces.Tuple)
        else [env.action_space]
    )
    for space in boxes:
        if isinstance(space, gym.spaces.Box):
            assert space.dtype == np.float32


def _rollout(env_id: str, seed: int, steps: int = 150, **kwargs) -> list:
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    trace = [obs.tolist()]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        trace.append((obs.tolist(), reward, terminated))
        if terminated or truncated:
            obs, _ = env.reset()
            trace.append(obs.tolist())
    return trace


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_gives_identical_trajectories(env_id):
    kwargs = {"random_start": True} if "Pendulum" in env_id or "Vacuum" in env_id else {}
    first = _rollout(env_id, 3, **kwargs)
    assert _rollout(env_id, 3, **kwargs) == first
    assert _rollout(env_id, 4, **kwargs) != first
