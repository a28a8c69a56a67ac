"""Every exercise check, for all five notebooks: correct alternatives pass, realistic mistakes are
named in the first line of the message, and bad student code always ends as an AssertionError."""

import pytest
from check_impls import acc, bad, concepts, ddpg, dqn, pendulum
from check_impls.harness import assert_fits, first_line, params, run

from rlcourse.checks import EXERCISES

NOTEBOOKS = [concepts, dqn, ddpg, pendulum, acc]  # 01 .. 05, each with CORRECT and WRONG tables
CORRECT = {name: fns for module in NOTEBOOKS for name, fns in module.CORRECT.items()}
WRONG = {name: fns for module in NOTEBOOKS for name, fns in module.WRONG.items()}


@pytest.mark.parametrize("name, fn", params(CORRECT))
def test_correct_implementation_passes(name, fn):
    message, printed = run(name, fn)
    assert message is None, message
    number = EXERCISES[name].number
    assert printed.startswith(f"✓ Exercise {number} ") and printed.count("\n") == 1


@pytest.mark.parametrize("name, fn, symptom", params(WRONG))
def test_wrong_implementation_is_named(name, fn, symptom):
    message, _ = run(name, fn)
    assert message is not None, f"{fn.__name__} passed the check"
    assert symptom in first_line(message), message
    assert "hint" in message or "expected" in message or "note" in message
    assert_fits(message)  # readable in nbgrader's 90-column validator, nothing cut


@pytest.mark.parametrize("name", list(CORRECT))
@pytest.mark.parametrize("bad_fn, symptom", [pytest.param(*b, id=b[0].__name__) for b in bad.BAD])
def test_bad_code_ends_as_assertion(name, bad_fn, symptom, monkeypatch, capsys):
    # a short limit only where the bad code never returns; the others must not be cut short on a
    # loaded machine (a SystemExit that took 0.15 s to reach reads as an endless loop)
    never_returns = "did not return within" in symptom
    monkeypatch.setenv("RLCOURSE_CHECK_TIMEOUT", "0.15" if never_returns else "2")
    message, printed = run(name, bad_fn)
    assert message is not None
    assert symptom in first_line(message), message
    assert_fits(message)
    assert len(printed) < 1000 and len(capsys.readouterr().out) < 1000


def test_every_exercise_has_its_catalogue():
    assert set(CORRECT) == set(EXERCISES) == set(WRONG)
    for name in EXERCISES:
        assert len(CORRECT[name]) >= 3 and len(WRONG[name]) >= 5, name
