"""The DQN learning step (exercise 2.6): what its check hands the student's function, and DQNAgent
running a given learning step (the optimizer's transport is tested in test_optimizer_transport)."""

import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch

from rlcourse.agents.dqn import DQN_PRESETS, DQNAgent, DQNConfig, dqn_learn_step, dqn_loss
from rlcourse.checks.calling import run_calls
from rlcourse.checks.dqn import _learn_case
from rlcourse.checks.nets import CheckQNet
from rlcourse.training import TrainingOptions, train


def test_the_check_networks_keep_their_stale_gradient_through_pickling():
    plain, checked = torch.nn.Linear(3, 2), CheckQNet(seed=1)
    for net in (plain, checked):
        for p in net.parameters():
            p.grad = torch.full_like(p, 0.5)
    assert all(p.grad is None for p in pickle.loads(pickle.dumps(plain)).parameters())
    copy = pickle.loads(pickle.dumps(checked))
    assert all(torch.equal(p.grad, torch.full_like(p, 0.5)) for p in copy.parameters())


def test_the_check_case_reaches_the_kernel_intact():
    """What the student's function receives: a warm Adam bound to the critic it is given."""
    case = _learn_case(np.random.default_rng(0))
    seen = {}

    def probe(q_network, target_network, optimizer, batch, gamma, tau):
        params = list(q_network.parameters())
        seen["bound"] = all(
            a is b for a, b in zip(optimizer.param_groups[0]["params"], params, strict=True)
        )
        seen["stale"] = all(p.grad is not None for p in params)
        seen["steps"] = [int(optimizer.state[p]["step"]) for p in params]
        return 0.0

    names = ("q_network", "target_network", "optimizer", "batch", "gamma", "tau")
    batch = pickle.loads(pickle.dumps([(tuple(case[n] for n in names), {}, {})]))
    run_calls(probe, batch, 2.0)
    assert seen == {"bound": True, "stale": True, "steps": [3, 3, 3, 3]}


# --------------------------------------------------------------------------- the agent's hook

CARTPOLE = dataclasses.replace(DQN_PRESETS["cartpole"], max_grad_norm=None, learning_starts=64)


def _trained(**kwargs):
    env = gym.make("CartPole-v1")
    agent = DQNAgent(env.observation_space, env.action_space, CARTPOLE, seed=3, **kwargs)
    options = TrainingOptions(max_episodes=6, max_steps_per_episode=200, stop_criteria=None)
    history = train(agent, env, options, seed=3, progress=False)
    return agent, history


def test_the_reference_learning_step_trains_exactly_like_the_agents_own():
    own, h_own = _trained()
    given, h_given = _trained(learn_step_fn=dqn_learn_step)
    assert given.learn_steps == own.learn_steps > 50
    assert h_given.episode_rewards == h_own.episode_rewards
    for a, b in zip(own.q_network.parameters(), given.q_network.parameters(), strict=True):
        assert torch.equal(a, b)
    for a, b in zip(
        own.target_network.parameters(), given.target_network.parameters(), strict=True
    ):
        assert torch.equal(a, b)
    assert given.epsilon == own.epsilon < 1.0


def test_the_learning_step_function_is_really_used():
    calls = []

    def counting(*args):
        calls.append(len(args))
        return dqn_learn_step(*args)

    agent, _ = _trained(learn_step_fn=counting)
    assert calls == [6] * agent.learn_steps


@pytest.mark.parametrize(
    "change, word",
    [
        ({"double_dqn": True}, "double_dqn"),
        ({"max_grad_norm": 10.0}, "max_grad_norm"),
        ({"target_update_frequency": 4}, "target_update_frequency"),
    ],
)
def test_settings_a_learning_step_would_ignore_are_refused(change, word):
    env = gym.make("CartPole-v1")
    config = dataclasses.replace(CARTPOLE, **change)
    with pytest.raises(ValueError, match=word):
        DQNAgent(env.observation_space, env.action_space, config, learn_step_fn=dqn_learn_step)


def test_a_learning_step_excludes_the_pieces_it_replaces():
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match="loss_fn"):
        DQNAgent(
            env.observation_space,
            env.action_space,
            DQNConfig(max_grad_norm=None),
            learn_step_fn=dqn_learn_step,
            loss_fn=lambda q, a, y: dqn_loss(q, a, y),
        )
