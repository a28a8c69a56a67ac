"""Hints in two steps: the message names the idea and the equation; the code only on asking."""

import math

import numpy as np
import pytest

import rlcourse.checks
from rlcourse.checks.feedback import LAST_HINTS, headline


def _message(check, fn) -> str:
    with pytest.raises(AssertionError) as failure:
        check(fn)
    return str(failure.value)


def _dqn_loss_with_max(q_values, actions, targets):
    return ((targets - q_values.max(dim=1).values) ** 2).mean()


def _reward_without_wrap(theta, theta_dot, u_prev):
    return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def _epsilon_greedy_always_greedy(q_values, epsilon, rng):
    rng.random()
    return int(np.argmax(q_values))


CASES = [
    # (exercise, wrong function, the mistake named, what the first hint must not give away,
    #  what the exact fix shows)
    (
        "dqn_loss",
        _dqn_loss_with_max,
        "uses max_a Q(S, a) where the taken action's value Q(S, A) belongs",
        "gather(",
        "q_values.gather(1, actions.unsqueeze(1)).squeeze(1)",
    ),
    (
        "pendulum_reward",
        _reward_without_wrap,
        "does not wrap θ to [−π, π]",
        "% (2",
        "(theta + math.pi) % (2 * math.pi) - math.pi",
    ),
]


@pytest.mark.parametrize(("name", "fn", "mistake", "secret", "fix"), CASES)
def test_first_hint_teaches_and_the_second_gives_the_fix(capsys, name, fn, mistake, secret, fix):
    check = getattr(rlcourse.checks, f"check_{name}")
    message = _message(check, fn)
    assert mistake in headline(message)  # the known mistake is still named
    hint_text = message.split("  hint", 1)[1]
    assert "eq. 4." in hint_text  # the idea, tied to the lecture's equation
    assert secret not in message  # ... but not the code
    assert f'rlcourse.checks.hint("{name}", 2)' in message
    capsys.readouterr()
    rlcourse.checks.hint(name)
    first = capsys.readouterr().out
    assert "eq. 4." in first and secret not in first
    rlcourse.checks.hint(name, 2)
    assert fix in capsys.readouterr().out


def test_the_fix_of_epsilon_greedy_is_only_in_the_second_hint(capsys):
    message = _message(rlcourse.checks.check_epsilon_greedy, _epsilon_greedy_always_greedy)
    assert "rng.integers(" not in message
    rlcourse.checks.hint("epsilon_greedy", 2)
    assert "rng.integers(len(q_values))" in capsys.readouterr().out


def test_a_passing_check_leaves_nothing_to_hint(capsys):
    def pendulum_reward(theta, theta_dot, u_prev):
        theta = (theta + math.pi) % (2 * math.pi) - math.pi
        return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)

    _message(rlcourse.checks.check_pendulum_reward, _reward_without_wrap)
    rlcourse.checks.check_pendulum_reward(pendulum_reward)
    assert "pendulum_reward" not in LAST_HINTS
    capsys.readouterr()
    rlcourse.checks.hint("pendulum_reward", 2)
    assert "no failed check" in capsys.readouterr().out


def test_bad_hint_requests_say_what_to_do():
    with pytest.raises(KeyError, match="unknown exercise 'dqn_los'"):
        rlcourse.checks.hint("dqn_los")
    with pytest.raises(ValueError, match="1 \\(the idea\\) or 2 \\(the exact fix\\)"):
        rlcourse.checks.hint("dqn_loss", 3)


def test_a_hint_extended_by_the_check_keeps_its_fix(capsys):
    def vacuum_policy(rng, p_forward, max_turn):
        if rng.random() > p_forward:  # the wrong way round
            return ("forward", 0.0)
        return ("rotate", float(rng.uniform(-max_turn, max_turn)))

    message = _message(rlcourse.checks.check_vacuum_policy, vacuum_policy)
    assert "Is the comparison the wrong way round?" in " ".join(message.split())
    assert "rng.random() < p_forward" not in message
    rlcourse.checks.hint("vacuum_policy", 2)
    assert "if rng.random() < p_forward:" in capsys.readouterr().out
