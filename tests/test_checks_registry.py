"""The registry, solution_or_reference, summary, and fresh cases under a grading seed."""

import time

import numpy as np
import pytest
import torch
from check_impls import acc, dqn
from check_impls.harness import first_line, run

import rlcourse.checks as checks

CONTRACT = {
    "01_concepts": [
        "vacuum_policy",
        "quadratic_reward",
        "shaped_reward",
        "epsilon_greedy",
        "predict_greedy_frequency",
        "q_learning_update",
        "sarsa_update",
        "predict_cliff_paths",
    ],
    "02_dqn": [
        "decay_epsilon",
        "predict_epsilon_floor",
        "dqn_targets",
        "dqn_loss",
        "soft_update",
        "dqn_learn_step",
    ],
    "03_ddpg": [
        "discounted_returns",
        "ddpg_targets",
        "critic_loss",
        "actor_loss",
        "ou_noise_step",
        "predict_ou_correlation_time",
        "ddpg_learn_step",
        "predict_broadcast_bug",
    ],
    "04_pendulum": [
        "pendulum_acceleration",
        "pendulum_reward",
        "torque_from_index",
        "discount_weight_ratio",
        "torque_jumps_cause",
    ],
    "05_acc": [
        "car_transfer_function",
        "safe_distance",
        "reference_velocity",
        "predict_acc_mode",
        "acc_reward",
        "acc_is_done",
        "predict_tailgating_return",
        "safe_distance_reward",
    ],
}


def test_registry_follows_the_contract_order_and_numbers():
    expected = [
        (nb, f"{k + 1}.{i + 1}", name)
        for k, (nb, names) in enumerate(CONTRACT.items())
        for i, name in enumerate(names)
    ]
    got = [(info.notebook, info.number, name) for name, info in checks.EXERCISES.items()]
    assert got == expected
    for name, info in checks.EXERCISES.items():
        assert info.points == 1 and callable(info.reference) and info.title
        assert info.check is getattr(checks, f"check_{name}")


def _warm_torch_optimizers():
    """A torch optimizer's first step in a process imports parts of torch (seconds, once):
    not the time of a check (the sandbox does the same before its time limits)."""
    p = torch.zeros(1, requires_grad=True)
    p.grad = torch.ones(1)
    torch.optim.Adam([p]).step()


@pytest.mark.parametrize("name", list(checks.EXERCISES))
def test_reference_passes_quickly(name):
    _warm_torch_optimizers()
    start = time.process_time()  # CPU time: other processes on a busy machine do not count
    message, printed = run(name, checks.EXERCISES[name].reference)
    elapsed = time.process_time() - start
    assert message is None, message
    assert printed.startswith(f"✓ Exercise {checks.EXERCISES[name].number} {name}: ")
    assert elapsed < 1.0, f"{name} took {elapsed:.2f} s"


@pytest.mark.parametrize("name", list(checks.EXERCISES))
def test_same_check_twice_gives_the_same_message(name):
    def wrong(*args, **kwargs):
        return 0.5

    first, _ = run(name, wrong)
    second, _ = run(name, wrong)
    assert first is not None and first == second


@pytest.mark.parametrize("seed", ["1", "777", "31337"])
@pytest.mark.parametrize("name", list(checks.EXERCISES))
def test_reference_passes_under_grading_seeds(name, seed):
    with checks.seeded(int(seed)):
        message, _ = run(name, checks.EXERCISES[name].reference)
    assert message is None, message


def _memorising(name):
    """An 'answer' hard-coded from the feedback: it knows the reference's outputs only for the
    inputs the default (notebook) cases use, and returns something else otherwise."""
    reference = checks.EXERCISES[name].reference
    seen = {}

    def recorder(*args, **kwargs):
        key = repr((args, sorted(kwargs.items())))
        seen[key] = reference(*args, **kwargs)
        return seen[key]

    run(name, recorder)

    def cheat(*args, **kwargs):
        return seen.get(repr((args, sorted(kwargs.items()))), 0.123)

    return cheat


@pytest.mark.parametrize(
    "name", ["acc_reward", "pendulum_reward", "decay_epsilon", "quadratic_reward", "safe_distance"]
)
def test_answers_hard_coded_from_feedback_fail_under_a_grading_seed(name):
    cheat = _memorising(name)
    assert run(name, cheat)[0] is None  # it does fool the notebook's fixed cases...
    with checks.seeded(2024):
        message, _ = run(name, cheat)  # ...but not the grader's fresh ones
    assert message is not None


def test_grading_seed_changes_the_numbers_shown(monkeypatch):
    message_default, _ = run("acc_reward", acc.ar_linear_u)
    with checks.seeded(5):
        message_graded, _ = run("acc_reward", acc.ar_linear_u)
    assert first_line(message_default) == first_line(message_graded)
    assert message_default != message_graded
    # the seed is passed, never read from the environment (a kernel could set or read that)
    monkeypatch.setenv("RLCOURSE_GRADING_SEED", "5")
    assert run("acc_reward", acc.ar_linear_u)[0] == message_default
    status, message = checks.verdict("acc_reward", acc.ar_linear_u, seed=5)
    assert (status, message) == ("fail", message_graded)


def test_verdict_names_every_outcome():
    def not_started(epsilon, decay_rate, epsilon_min):
        raise NotImplementedError("Exercise 2.1: write decay_epsilon")

    status, message = checks.verdict("decay_epsilon", checks.EXERCISES["decay_epsilon"].reference)
    assert status == "pass" and message.startswith("✓ Exercise 2.1 decay_epsilon")
    status, message = checks.verdict("decay_epsilon", lambda e, r, m: e)
    assert status == "fail" and message.startswith("Exercise 2.1 decay_epsilon: ")
    assert "\n" in message  # the whole message, not only its first line
    assert checks.verdict("decay_epsilon", not_started)[0] == "not started"

    def crashing_check(fn):
        raise RuntimeError("a bug in the check")

    status, message = checks.verdict("decay_epsilon", len, check=crashing_check)
    assert status == "error" and "a bug in the check" in message
    with pytest.raises(KeyError, match="unknown exercise"):
        checks.verdict("no_such_exercise", len)


def test_check_rejects_a_non_function():
    message, _ = run("dqn_targets", None)
    assert "expected your function" in first_line(message)
    message, _ = run("dqn_targets", 3.0)
    assert "expected your function" in first_line(message)


def test_solution_or_reference_returns_a_passing_function(capsys):
    assert checks.solution_or_reference("decay_epsilon", dqn.de_ok) is dqn.de_ok
    assert capsys.readouterr().out == ""


def test_solution_or_reference_falls_back_with_one_line(capsys):
    fn = checks.solution_or_reference("decay_epsilon", dqn.de_no_floor)
    assert fn is checks.EXERCISES["decay_epsilon"].reference
    out = capsys.readouterr().out.strip().splitlines()
    assert out == [
        "Exercise 2.1 decay_epsilon does not pass its check yet (goes below ε_min: the floor "
        "max(…, ε_min) is missing) — using the reference implementation so the rest of this "
        "notebook runs."
    ]


def test_solution_or_reference_says_a_stub_is_not_implemented_yet(capsys):
    def decay_epsilon(epsilon, decay_rate, epsilon_min):
        raise NotImplementedError("Exercise 2.1: write the ε decay here")

    fn = checks.solution_or_reference("decay_epsilon", decay_epsilon)
    assert fn is checks.EXERCISES["decay_epsilon"].reference
    out = capsys.readouterr().out.strip().splitlines()
    assert out == [
        "Exercise 2.1 decay_epsilon is not implemented yet — using the reference "
        "implementation so the rest of this notebook runs."
    ]


def test_solution_or_reference_rejects_unknown_names():
    with pytest.raises(KeyError, match="unknown exercise"):
        checks.solution_or_reference("nope", dqn.de_ok)


def test_summary_table(capsys):
    def not_started(*args, **kwargs):
        raise NotImplementedError("Exercise 2.4")

    namespace = {
        "decay_epsilon": dqn.de_ok,
        "dqn_targets": dqn.dt_terminal,
        "dqn_loss": not_started,
    }
    statuses = checks.summary(namespace, notebook="02_dqn")
    assert statuses == {
        "decay_epsilon": "pass",
        "dqn_targets": "fail",
        "dqn_loss": "not started",
        "soft_update": "not started",
        "dqn_learn_step": "not started",
        "predict_epsilon_floor": "not started",
    }
    out = capsys.readouterr().out
    assert "bootstraps from a terminal state" in out
    assert "1 of 6 exercises pass (1/6 points)" in out
    assert "python -m rlcourse validate 02_dqn.ipynb" in out  # how to check the saved file


def test_summary_rejects_unknown_notebooks():
    with pytest.raises(ValueError, match="unknown notebook"):
        checks.summary({}, notebook="99_nope")


def test_checks_never_print_more_than_one_line(capsys):
    for info in checks.EXERCISES.values():
        info.check(info.reference)
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(checks.EXERCISES)


def test_float_results_as_numpy_scalars_and_tensors_are_accepted():
    import torch

    def as_tensor(e, u_prev):
        return torch.tensor([acc.ar_ok(e, u_prev)])

    def as_array(e, u_prev):
        return np.array(acc.ar_ok(e, u_prev))

    assert run("acc_reward", as_tensor)[0] is None
    assert run("acc_reward", as_array)[0] is None
