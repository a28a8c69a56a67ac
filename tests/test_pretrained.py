"""The shipped agents load and reach their targets on fresh seeds (no skipping: a missing
file is a failure)."""

import pytest

from rlcourse import pretrained, references, tasks
from rlcourse.baselines import AccPIController
from rlcourse.tasks import ACC_LEAD_STARTS
from rlcourse.training import evaluate

# name -> the bar on the evaluation return each shipped agent must reach
TARGETS = {
    "pendulum-dqn": -1100.0,  # MATLAB's DQN stop value
    "pendulum-ddpg": -740.0,  # MATLAB's DDPG stop value
    # ACC, mean over the seven lead starts: each shipped agent must beat the tuned PI
    # controller on e (mean -175.0, docs/reference.md), at every start (test below). The goal
    # of coming within 10 of the best feedback law of its observation is not met; it is the
    # strict xfail below, so the day an agent reaches it the suite says so.
    "acc-ddpg": -175.0,
    "acc-ddpg-radar": -175.0,
}
ACC_AGENTS = {"acc-ddpg": "matlab", "acc-ddpg-radar": "radar"}  # agent -> its observation


@pytest.mark.parametrize("name", pretrained.NAMES)
def test_pretrained_agent_reaches_its_target(name):
    agent = pretrained.load(name)  # FileNotFoundError (a failure) if it was not produced
    assert agent.checkpoint_info["task"] == name
    task = tasks.get(name)
    for seed in (11, 12):  # fresh seeds, not the training seed
        result = task.evaluate(agent, seed=seed)
        assert result["return"] >= TARGETS[name], (name, seed, result)
    if name in ACC_AGENTS:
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


@pytest.mark.parametrize("name", pretrained.NAMES)
def test_evaluation_is_the_one_its_manifest_records(name):
    # A trained agent's deterministic evaluation is the same on every CPU to far better than
    # 0.01 (unlike a training run): notebooks 04 and 05 print it, and nbval compares it.
    result = tasks.get(name).evaluate(pretrained.load(name))
    recorded = pretrained.manifest(name)["evaluation"]
    assert result["return"] == pytest.approx(recorded["return"], abs=0.01)
    if "returns" in recorded:
        assert result["returns"] == pytest.approx(recorded["returns"], abs=0.01)


@pytest.mark.parametrize("name", ACC_AGENTS)
def test_acc_agent_beats_the_pi_controller_at_every_start(name):
    task = tasks.get(name)
    starts = task.evaluation_reset_options
    agent_returns = task.evaluate(pretrained.load(name))["returns"]
    matlab_env = tasks.get("acc-ddpg").make_env()  # the PI controller reads [e, ∫e, v_ego]
    pi_returns = evaluate(AccPIController(), matlab_env, episodes=7, reset_options=starts)
    for start, ours, pi in zip(starts, agent_returns, pi_returns, strict=True):
        assert ours > pi, (start, ours, pi)


@pytest.mark.xfail(
    strict=True,
    reason="each shipped ACC agent's mean (its manifest's evaluation) is more than 10 below the "
    "best feedback law of its observation (rlcourse.references.ACC_BEST_FEEDBACK_LAW)",
)
@pytest.mark.parametrize("name", ACC_AGENTS)
def test_acc_agent_comes_within_10_of_the_best_feedback_law(name):
    result = tasks.get(name).evaluate(pretrained.load(name), seed=11)
    assert result["return"] >= references.ACC_BEST_FEEDBACK_LAW[ACC_AGENTS[name]] - 10.0, result


def test_unknown_name_is_a_clear_error():
    with pytest.raises(ValueError, match="choose one of"):
        pretrained.load("pendulum-ppo")
