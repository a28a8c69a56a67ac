"""Tabular Q-learning vs SARSA on CliffWalking: the off- vs on-policy contrast."""

import gymnasium as gym
import numpy as np
import pytest

from rlcourse.agents.tabular import (
    QLearningAgent,
    SarsaAgent,
    TabularConfig,
    q_learning_update,
    sarsa_update,
)
from rlcourse.exploration import epsilon_greedy
from rlcourse.training import TrainingOptions, simulate, train

OPTIONS = TrainingOptions(max_episodes=300, max_steps_per_episode=500, stop_criteria=None)
START, GOAL = 36, 47
CLIFF = set(range(37, 47))


def _trained(cls, seed=0, options=OPTIONS, **kwargs):
    env = gym.make("CliffWalking-v1")
    agent = cls(env.observation_space, env.action_space, seed=seed, **kwargs)
    train(agent, env, options, seed=seed, progress=False)
    return agent, env


def test_q_learning_takes_the_optimal_cliff_edge_path():
    agent, env = _trained(QLearningAgent)
    trajectory = simulate(agent, env, max_steps=100)
    assert trajectory.total_reward == -13.0  # the shortest path: up, 11 steps right, down
    assert agent.greedy_path(env) == [36, 24, *range(25, 36), 47]


def test_sarsa_takes_the_safer_path():
    agent, env = _trained(SarsaAgent)
    trajectory = simulate(agent, env, max_steps=100)
    path = agent.greedy_path(env)
    assert path[-1] == GOAL and trajectory.terminated  # reaches the goal
    assert -100 < trajectory.total_reward < -13.0  # longer than the edge path, no fall
    assert not CLIFF & set(path)
    rows = [s // 12 for s in path[1:-2]]
    assert min(rows) <= 1  # it climbs away from the cliff row (row 3) before crossing


def test_student_update_function_is_used():
    calls = []

    def counting_update(*args):
        calls.append(args)
        q_learning_update(*args)

    agent, _ = _trained(QLearningAgent, update_fn=counting_update)
    assert len(calls) > 1000
    Q, s, a, r, s_next, terminated, alpha, gamma = calls[0]
    assert Q is agent.Q and alpha == 0.5 and gamma == 1.0


def test_a_wrong_update_changes_what_is_learnt():
    def never_learns(Q, s, a, r, s_next, terminated, alpha, gamma):
        pass

    options = TrainingOptions(max_episodes=10, max_steps_per_episode=200, stop_criteria=None)
    agent, env = _trained(QLearningAgent, options=options, update_fn=never_learns)
    assert np.all(agent.Q == 0.0)
    assert simulate(agent, env, max_steps=100).total_reward != -13.0


def test_student_policy_function_is_used():
    calls = []

    def counting_policy(q_values, epsilon, rng):
        calls.append(epsilon)
        return epsilon_greedy(q_values, epsilon, rng)

    env = gym.make("CliffWalking-v1")
    agent = SarsaAgent(
        env.observation_space,
        env.action_space,
        TabularConfig(epsilon=0.2),
        policy_fn=counting_policy,
    )
    train(agent, env, TrainingOptions(max_episodes=5, stop_criteria=None), progress=False)
    assert calls and set(calls) == {0.2}


def test_sarsa_bootstraps_from_the_action_it_then_takes():
    env = gym.make("CliffWalking-v1")
    seen = []

    def spy(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
        seen.append((s_next, a_next))
        sarsa_update(Q, s, a, r, s_next, a_next, terminated, alpha, gamma)

    agent = SarsaAgent(env.observation_space, env.action_space, update_fn=spy, seed=1)
    obs, _ = env.reset(seed=0)
    agent.begin_episode()
    for _ in range(20):
        action = agent.act(obs)
        if seen:
            assert (obs, action) == seen[-1]  # the a' of the last update is the action taken
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.observe(obs, action, reward, next_obs, terminated, truncated)
        obs = next_obs


def test_epsilon_decays_per_episode_to_its_floor():
    env = gym.make("CliffWalking-v1")
    config = TabularConfig(epsilon=0.5, epsilon_decay=0.5, epsilon_min=0.1)
    agent = QLearningAgent(env.observation_space, env.action_space, config)
    history = train(agent, env, TrainingOptions(max_episodes=5, stop_criteria=None), progress=False)
    assert history.logs["epsilon"] == pytest.approx([0.25, 0.125, 0.1, 0.1, 0.1])


def test_tabular_agents_reject_continuous_spaces():
    env = gym.make("CartPole-v1")
    with pytest.raises(TypeError, match="Discrete observation space"):
        QLearningAgent(env.observation_space, env.action_space)
