"""The DQN learning step (exercise 2.5): a torch optimizer crosses the check's process boundary
(pickled there with its module, back as plain data), and DQNAgent runs a given learning step."""

import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch

from rlcourse.agents.dqn import DQN_PRESETS, DQNAgent, DQNConfig, dqn_learn_step, dqn_loss
from rlcourse.checks import sandbox
from rlcourse.checks.calling import run_calls
from rlcourse.checks.dqn import _learn_case
from rlcourse.checks.nets import CheckQNet
from rlcourse.checks.values import ModuleValue, OptimizerValue
from rlcourse.grading import plaindata
from rlcourse.training import TrainingOptions, train


class PickledRemote(sandbox.Remote):
    """The grader's path without a kernel: the batch pickled at once, run elsewhere, the
    records back through plain data."""

    def __init__(self, fn):
        self.fn = fn

    def run_batch(self, calls, timeout):
        records = run_calls(self.fn, pickle.loads(pickle.dumps(calls)), timeout)
        return plaindata.loads(plaindata.dumps(records))


def _one_step(net, opt, x):
    opt.zero_grad()
    net(x).pow(2).mean().backward()
    opt.step()


def test_an_optimizer_crosses_with_its_module_and_comes_back_as_state():
    net = torch.nn.Linear(3, 2)
    opt = torch.optim.Adam(net.parameters(), lr=0.05, betas=(0.8, 0.99))
    x = torch.ones(4, 3)
    _one_step(net, opt, x)  # one step before the call: Adam has state to carry
    res = sandbox.call_many(PickledRemote(_one_step), [((net, opt, x), {})])[0]
    assert res.ok, res.error
    net_after, opt_after = res.args[0], res.args[1]
    assert isinstance(opt_after, OptimizerValue) and opt_after.type == "torch.optim.adam.Adam"
    assert opt_after.hyper[0]["lr"] == 0.05 and opt_after.hyper[0]["betas"] == (0.8, 0.99)
    assert opt_after.params == ((0, 1),) and opt_after.steps() == [2, 2]
    _one_step(net, opt, x)  # the same second step here
    want = opt.state[net.weight]
    assert np.array_equal(opt_after.state[0]["exp_avg"], want["exp_avg"].numpy())
    assert np.array_equal(opt_after.state[0]["exp_avg_sq"], want["exp_avg_sq"].numpy())
    # the optimizer on the other side stepped the module passed with it, not a copy
    assert isinstance(net_after, ModuleValue)
    assert np.array_equal(net_after.params["weight"], net.weight.detach().numpy())
    assert net_after.grads["weight"] is not None


def test_an_optimizer_that_never_stepped_has_empty_state():
    net = torch.nn.Linear(2, 1)
    opt = torch.optim.SGD(net.parameters(), lr=0.1)
    res = sandbox.call_many(PickledRemote(lambda n, o: None), [((net, opt), {})])[0]
    assert res.args[1].state == ({}, {}) and res.args[1].steps() == [0, 0]
    assert res.args[0].grads == {"weight": None, "bias": None}


def test_a_forged_optimizer_record_is_refused():
    from rlcourse.checks.decoding import records_to_results

    forged = {"kind": "optimizer", "type": "x", "groups": [{"hyper": {}, "params": [1, 0]}]}
    forged["state"] = [{}, {}]
    (res,) = records_to_results([{"value": forged}], 1)
    assert res.error is not None and res.error.type == "InvalidResult"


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
        seen["bound"] = all(a is b for a, b in zip(optimizer.param_groups[0]["params"], params))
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


def test_an_optimizers_first_step_is_warmed_up_outside_the_time_limit():
    """The first step of a torch optimizer in a process takes seconds (imports): the kernel
    warms each optimizer kind up before the student's timed call (checked in a fresh process,
    under a time limit well below that cost)."""
    import subprocess
    import sys

    code = (
        "import pickle, torch\n"
        "from rlcourse.checks.calling import run_calls\n"
        "net = torch.nn.Linear(2, 1)\n"
        "opt = torch.optim.Adam(net.parameters())\n"
        "def step(n, o):\n"
        "    o.zero_grad(); n(torch.ones(1, 2)).sum().backward(); o.step()\n"
        "(rec,) = run_calls(step, [((net, opt), {}, {})], 0.5)\n"
        "assert not rec['timed_out'] and rec['error'] is None, rec\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "ok", out.stderr
