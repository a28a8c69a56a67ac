"""Torch optimisers as arguments of a checked call: they step the modules of the same call, here
and through a remote proxy, and come back as plain data (class, hyper-parameters, owned
parameters by name, state such as Adam's step counts)."""

import numpy as np
import pytest
import torch
from test_checks_sandbox import FakeRemote, ForgedRemote

from rlcourse.checks import sandbox
from rlcourse.checks.nets import CheckCritic
from rlcourse.checks.optimizers import describe, optimizer_value
from rlcourse.checks.values import ModuleValue, OptimizerValue

OBS, ACT = torch.full((4, 3), 0.5), torch.full((4, 1), -0.3)


def one_step(critic, opt):
    opt.zero_grad()
    critic(OBS, ACT).pow(2).mean().backward()
    opt.step()
    return opt.param_groups[0]["params"][0] is critic.hidden.weight


def fresh():
    critic = CheckCritic(seed=3)
    return critic, torch.optim.Adam(critic.parameters(), lr=0.01, betas=(0.8, 0.9))


@pytest.mark.parametrize("where", ["here", "remote"])
def test_optimizer_steps_the_modules_of_its_call_and_comes_back_as_state(where):
    critic, opt = fresh()
    fn = one_step if where == "here" else FakeRemote(one_step)
    res = sandbox.call(fn, critic, opt)
    assert res.ok and res.value is True  # the kernel's copy owns the kernel's parameters
    after = res.args[1]
    assert isinstance(after, OptimizerValue) and after.type == "torch.optim.adam.Adam"
    names = tuple(f"0.{k}" for k, _ in critic.named_parameters())
    assert after.params() == names
    assert after.steps() == dict.fromkeys(names, 1)
    assert after.groups[0]["lr"] == 0.01 and after.groups[0]["betas"] == (0.8, 0.9)
    assert opt.state == {}  # the caller's optimiser did not step

    one_step(critic, opt)  # the same step here gives the same state and parameters
    ours = optimizer_value(opt, {"0": critic})
    assert ours.params() == names and ours.steps() == after.steps()
    for name in names:
        for key in ("exp_avg", "exp_avg_sq"):
            assert np.allclose(ours.state[name][key], after.state[name][key], atol=1e-7)
    moved = res.args[0]
    assert isinstance(moved, ModuleValue)
    for k, p in critic.named_parameters():
        assert np.allclose(moved.params[k], p.detach().numpy(), atol=1e-7)


def test_calls_sharing_an_optimizer_continue_its_state():
    critic, opt = fresh()
    results = sandbox.call_many(one_step, [((critic, opt), {})] * 3)
    assert [set(r.args[1].steps().values()) for r in results] == [{1}, {2}, {3}]


def test_an_optimizer_never_stepped_has_no_state_and_zero_steps():
    critic, opt = fresh()
    res = sandbox.call(lambda m, o: None, critic, opt)
    assert res.args[1].state == {} and set(res.args[1].steps().values()) == {0}


def test_parameters_of_no_module_argument_are_named_by_group_and_position():
    critic, opt = fresh()
    res = sandbox.call(lambda o: None, opt)  # the critic is not an argument of this call
    assert res.args[0].params() == tuple(f"?0.{k}" for k in range(4))


def test_keyword_arguments_name_their_parameters():
    critic, opt = fresh()
    res = sandbox.call(lambda net=None, o=None: None, net=critic, o=opt)
    assert res.kwargs["o"].params()[0] == "net.hidden.weight"


def test_record_grads_option_returns_the_gradients_the_call_left():
    critic, opt = fresh()
    target = CheckCritic(seed=4)

    def leaky(critic, target):
        (critic(OBS, ACT) - target(OBS, ACT)).pow(2).mean().backward()

    res = sandbox.call_with(leaky, (critic, target), record_grads=True)
    assert set(res.grads) == {f"{i}.{k}" for i in "01" for k, _ in critic.named_parameters()}
    assert all(np.any(g) for g in res.grads.values())
    res = sandbox.call_with(lambda c, t: None, (critic, target), record_grads=True)
    assert all(g is None for g in res.grads.values())


def test_describe_names_class_hyper_parameters_and_owner():
    critic, opt = fresh()
    assert describe(opt, "the critic") == (
        "Adam(lr=0.01, betas=(0.8, 0.9), eps=1e-08) over the critic's parameters"
    )
    res = sandbox.call(lambda o: None, opt)
    assert describe(res.args[0], "the critic") == describe(opt, "the critic")
    with pytest.raises(TypeError, match="expected a torch.optim.Optimizer"):
        optimizer_value(critic, {})


def _optimizer_record(state):
    return {"kind": "optimizer", "type": "Adam", "groups": [{"hyper": {}, "params": ["0.w"]}],
            "state": state}  # fmt: skip


@pytest.mark.parametrize(
    "record",
    [
        _optimizer_record({"0.w": {"step": "one"}}),
        _optimizer_record({"0.w": {"exp_avg": {"kind": "pickle", "data": b"x"}}}),
        _optimizer_record([]),
        {
            "kind": "optimizer",
            "type": "Adam",
            "groups": [{"hyper": {"params": 1}, "params": []}],
            "state": {},
        },  # fmt: skip
        {"kind": "optimizer", "type": "Adam", "groups": "all", "state": {}},
    ],
)
def test_malformed_optimizer_records_are_invalid(record):
    results = sandbox.call_many(ForgedRemote(lambda n: [{"value": record}] * n), [((), {})])
    assert results[0].error is not None and results[0].error.type == "InvalidResult"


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
