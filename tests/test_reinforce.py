"""ReinforceAgent: learns in end_episode from returns-to-go; the student's returns_fn is used."""

import gymnasium as gym
import numpy as np
import pytest
import torch

from rlcourse import tasks
from rlcourse.agents.reinforce import ReinforceAgent, discounted_returns
from rlcourse.training import TrainingOptions, train


def _agent(**kwargs):
    env = gym.make("CartPole-v1")
    return ReinforceAgent(env.observation_space, env.action_space, seed=0, **kwargs), env


def _params(agent):
    return [p.detach().clone() for p in agent.policy.parameters()]


def test_learns_only_at_the_end_of_an_episode():
    agent, env = _agent()
    before = _params(agent)
    obs, _ = env.reset(seed=0)
    agent.begin_episode()
    for _ in range(5):
        action = agent.act(obs)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        assert agent.observe(obs, action, reward, next_obs, terminated, truncated) == {}
        obs = next_obs
    assert all(torch.equal(a, b) for a, b in zip(before, _params(agent), strict=True))
    log = agent.end_episode()
    assert np.isfinite(log["loss"])
    assert not all(torch.equal(a, b) for a, b in zip(before, _params(agent), strict=True))


def test_student_returns_fn_is_called_with_the_episode_rewards():
    calls = []

    def counting(rewards, gamma):
        calls.append((np.array(rewards), gamma))
        return discounted_returns(rewards, gamma)

    agent, env = _agent(returns_fn=counting)
    history = train(agent, env, TrainingOptions(max_episodes=3, stop_criteria=None), progress=False)
    assert [len(r) for r, _ in calls] == history.steps
    assert all(g == 0.99 and np.all(r == 1.0) for r, g in calls)


def test_a_wrong_returns_fn_changes_learning():
    def constant(rewards, gamma):
        return np.ones(len(rewards))  # standardised to zero: no gradient signal at all

    agent, env = _agent(returns_fn=constant)
    before = _params(agent)
    train(agent, env, TrainingOptions(max_episodes=3, stop_criteria=None), progress=False)
    assert all(torch.allclose(a, b) for a, b in zip(before, _params(agent), strict=True))


def test_wrong_returns_shape_is_a_clear_error():
    agent, env = _agent(returns_fn=lambda rewards, gamma: np.zeros(2))
    with pytest.raises(ValueError, match="one return-to-go per step"):
        train(agent, env, TrainingOptions(max_episodes=1, stop_criteria=None), progress=False)


def test_greedy_action_is_the_most_probable():
    agent, _ = _agent()
    obs = np.array([0.01, 0.2, -0.03, -0.4], dtype=np.float32)
    logits = agent.policy(torch.as_tensor(obs)).detach().numpy()
    assert agent.act(obs, explore=False) == int(np.argmax(logits))


def test_learns_cartpole_in_a_few_seconds():
    task = tasks.get("cartpole-reinforce")
    agent = task.make_agent(seed=0)
    task.train(agent, TrainingOptions(max_episodes=50, stop_criteria=None), seed=0, progress=False)
    assert task.evaluate(agent, seed=0)["return"] >= 150  # random play lasts about 20 steps


@pytest.mark.slow
def test_learns_cartpole():
    task = tasks.get("cartpole-reinforce")
    agent = task.make_agent(seed=0)
    history = task.train(agent, task.options(quick=False), seed=0, progress=False)
    assert history.average_rewards[-1] >= 475
    assert task.evaluate(agent, seed=1)["return"] >= 400
