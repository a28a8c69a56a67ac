"""Checks of notebook 01_concepts: correct alternatives pass, realistic mistakes are named."""

import pytest
from check_impls import bad
from check_impls import concepts as impls
from check_impls.harness import first_line, params, run

NAMES = list(impls.CORRECT)


@pytest.mark.parametrize("name, fn", params(impls.CORRECT))
def test_correct_implementation_passes(name, fn):
    message, printed = run(name, fn)
    assert message is None, message
    assert printed.startswith("✓ Exercise 1.") and printed.count("\n") == 1


@pytest.mark.parametrize("name, fn, symptom", params(impls.WRONG))
def test_wrong_implementation_is_named(name, fn, symptom):
    message, _ = run(name, fn)
    assert message is not None, f"{fn.__name__} passed the check"
    assert symptom in first_line(message), message
    assert "hint" in message or "expected" in message or "note" in message


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("bad_fn, symptom", [pytest.param(*b, id=b[0].__name__) for b in bad.BAD])
def test_bad_code_ends_as_assertion(name, bad_fn, symptom, monkeypatch, capsys):
    monkeypatch.setenv("RLCOURSE_CHECK_TIMEOUT", "0.15")
    message, printed = run(name, bad_fn)
    assert message is not None
    assert symptom in first_line(message), message
    assert len(printed) < 1000 and len(capsys.readouterr().out) < 1000


def test_every_check_counts_its_catalogue():
    for name in NAMES:
        assert len(impls.CORRECT[name]) >= 3 and len(impls.WRONG[name]) >= 5, name
