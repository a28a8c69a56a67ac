"""Deploy: the exported numpy policy matches the torch policy and runs without torch."""

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
import torch

from rlcourse.agents.dqn import DQN_PRESETS, DQNAgent
from rlcourse.agents.reinforce import ReinforceAgent
from rlcourse.deploy import export_policy, load_policy
from rlcourse.training import TrainingOptions, train


def _observations(space, n=200, seed=0):
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(space.low), space.low, -10.0)
    high = np.where(np.isfinite(space.high), space.high, 10.0)
    return rng.uniform(low, high, size=(n, *space.shape)).astype(np.float32)


def _dqn():
    env = gym.make("rlcourse/PendulumSwingUpDiscrete-v0")
    agent = DQNAgent(env.observation_space, env.action_space, DQN_PRESETS["pendulum"], seed=3)
    options = TrainingOptions(max_episodes=1, max_steps_per_episode=100, stop_criteria=None)
    train(agent, env, options, progress=False)
    return agent


def _ddpg_acc():
    from rlcourse.agents.ddpg import DDPGAgent

    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")  # asymmetric bounds [-3, 2]
    return DDPGAgent(env.observation_space, env.action_space, seed=1)


def _reinforce():
    env = gym.make("CartPole-v1")
    return ReinforceAgent(env.observation_space, env.action_space, seed=2)


def test_dqn_export_matches_greedy_actions_and_q_values(tmp_path):
    agent = _dqn()
    policy = load_policy(export_policy(agent, tmp_path))
    obs = _observations(agent.observation_space)
    for o in obs:
        assert policy(o) == agent.act(o, explore=False)
    forward = policy.__globals__["forward"]
    q_torch = agent.q_network(torch.as_tensor(obs)).detach().numpy()
    q_numpy = np.stack([forward(o) for o in obs])
    np.testing.assert_allclose(q_numpy, q_torch, atol=1e-5)


def test_reinforce_export_matches_greedy_actions(tmp_path):
    agent = _reinforce()
    policy = load_policy(export_policy(agent, tmp_path))
    for o in _observations(agent.observation_space):
        assert policy(o) == agent.act(o, explore=False)


def test_ddpg_export_matches_actor_with_asymmetric_bounds(tmp_path):
    agent = _ddpg_acc()
    policy = load_policy(export_policy(agent, tmp_path))
    obs = _observations(agent.observation_space) * 3.0  # reach saturation of the tanh
    actions = np.stack([policy(o) for o in obs])
    expected = np.stack([np.asarray(agent.act(o, explore=False)) for o in obs])
    assert actions.shape == expected.shape == (len(obs), 1)
    np.testing.assert_allclose(actions, expected, atol=1e-5)
    assert actions.min() >= -3.0 and actions.max() <= 2.0


def test_exported_policy_runs_where_torch_cannot_be_imported(tmp_path):
    agent = _dqn()
    export_policy(agent, tmp_path)
    obs = _observations(agent.observation_space, n=20)
    script = (
        "import sys, json\n"
        "sys.modules['torch'] = None  # any 'import torch' now raises ImportError\n"
        f"sys.path.insert(0, {str(tmp_path)!r})\n"
        "from evaluate_policy import evaluate_policy\n"
        f"obs = json.loads({json.dumps(json.dumps(obs.tolist()))})\n"
        "print(json.dumps([evaluate_policy(o) for o in obs]))\n"
        "assert 'rlcourse' not in sys.modules\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=tmp_path
    )
    assert json.loads(out.stdout) == [agent.act(o, explore=False) for o in obs]


def test_unsupported_layers_and_agents_are_rejected(tmp_path):
    class Odd:
        action_space = gym.spaces.Discrete(2)

        def policy_network(self):
            from rlcourse.agents.base import PolicyNetwork

            return PolicyNetwork(
                torch.nn.Sequential(torch.nn.Linear(2, 2), torch.nn.GELU()), "greedy"
            )

    with pytest.raises(TypeError, match="GELU"):
        export_policy(Odd(), tmp_path)
    with pytest.raises(TypeError, match="policy_network"):
        export_policy(object(), tmp_path)
    with pytest.raises(FileNotFoundError, match="export_policy"):
        load_policy(tmp_path / "empty")
