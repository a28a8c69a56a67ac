"""The shipped agents load and reach their targets on fresh seeds (no skipping: a missing
file is a failure)."""

import pytest

from rlcourse import pretrained, tasks
from rlcourse.tasks import ACC_LEAD_STARTS

# name -> (the bar on the evaluation return, what is evaluated)
TARGETS = {
    "pendulum-dqn": -1100.0,  # MATLAB's DQN stop value
    "pendulum-ddpg": -740.0,  # MATLAB's DDPG stop value
    "acc-ddpg": 50.0,  # mean over the seven lead starts
}


@pytest.mark.parametrize("name", pretrained.NAMES)
def test_pretrained_agent_reaches_its_target(name):
    agent = pretrained.load(name)  # FileNotFoundError (a failure) if it was not produced
    assert agent.checkpoint_info["task"] == name
    task = tasks.get(name)
    for seed in (11, 12):  # fresh seeds, not the training seed
        result = task.evaluate(agent, seed=seed)
        assert result["return"] >= TARGETS[name], (name, seed, result)
    if name == "acc-ddpg":
        assert len(result["returns"]) == len(ACC_LEAD_STARTS)


@pytest.mark.parametrize("name", pretrained.NAMES)
def test_manifest_records_how_it_was_made(name):
    m = pretrained.manifest(name)
    assert m["command"].startswith(f"python -m rlcourse train {name} ")
    assert f"--seed {m['seed']}" in m["command"]
    for key in ("steps", "episodes", "wall_time_s"):
        assert m[key] > 0
    assert m["evaluation"]["return"] >= TARGETS[name]
    assert pretrained.path(name).stat().st_size < 2_000_000  # small enough to ship


def test_unknown_name_is_a_clear_error():
    with pytest.raises(ValueError, match="choose one of"):
        pretrained.load("pendulum-ppo")
