"""The checked-question helpers: a right answer passes, anything else names what to do."""

import pytest

from rlcourse.checks.feedback import Check, CheckFailure
from rlcourse.checks.questions import expect_choice, expect_number

CHOICES = {"edge": "next to the cliff", "safe": "the top row"}
WHY = {"safe": "look at the greedy path, not the path walked while exploring."}


def _choice(fn):
    expect_choice(Check("q_path", fn), CHOICES, "edge", WHY)


def test_right_choice_passes_in_any_case(capsys):
    _choice(lambda: " Edge ")
    assert '"edge": next to the cliff' in capsys.readouterr().out


def test_wrong_choice_gets_its_explanation_not_the_answer():
    with pytest.raises(CheckFailure) as info:
        _choice(lambda: "safe")
    assert "greedy path" in str(info.value)
    assert '"edge"' not in str(info.value).split("hint", 1)[0]


@pytest.mark.parametrize("answer", ["middle", 3, None])
def test_an_answer_outside_the_choices_lists_them(answer):
    with pytest.raises(CheckFailure) as info:
        _choice(lambda: answer)
    assert '"edge": next to the cliff; "safe": the top row' in str(info.value)


def test_unanswered_question_says_not_implemented():
    def blank():
        raise NotImplementedError("Exercise 1.8: your prediction")

    with pytest.raises(CheckFailure, match="not implemented yet"):
        _choice(blank)


def test_choices_without_explanations_are_refused():
    with pytest.raises(ValueError):
        expect_choice(Check("q_path", lambda: "edge"), CHOICES, "edge", {})


def test_number_within_tolerance_passes_and_outside_fails(capsys):
    expect_number(Check("q_n", lambda: 41.0), 40.0, atol=1.5, hint="count the steps")
    with pytest.raises(CheckFailure, match="count the steps"):
        expect_number(Check("q_n", lambda: 45), 40.0, atol=1.5, hint="count the steps")
    with pytest.raises(CheckFailure):
        expect_number(Check("q_n", lambda: "forty"), 40.0, atol=1.5, hint="count the steps")
