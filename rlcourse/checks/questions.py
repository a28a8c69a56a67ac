"""Checked questions: a prediction or an experiment's conclusion, answered by a function.

A question is an exercise like any other (registered with :func:`registry.exercise`, graded by
the same path, counted in the summary), whose student code is a function of no arguments that
returns the answer::

    def predict_cliff_path():
        \"\"\"Which row will the greedy Q-learning agent walk: "edge" or "safe"?\"\"\"
        ### BEGIN SOLUTION
        return "edge"
        ### END SOLUTION

The check calls it once, in the sandbox, and compares the answer:

- :func:`expect_choice` for a multiple-choice answer: the answer is normalised (``str``,
  stripped, lower case), an answer that is not one of the choices lists the choices, and a
  wrong choice gets the explanation written for that choice (why it is tempting, what to look
  at), never the right answer.
- :func:`expect_number` for a numeric answer: within a tolerance, with a hint that says how to
  obtain the number (which cell, which quantity), never the number.
"""

from __future__ import annotations

from collections.abc import Mapping

from rlcourse.checks.feedback import Check, as_number, fmt

__all__ = ["expect_choice", "expect_number"]


def _answer(c: Check) -> object:
    """Call the question's function (no arguments) once; fail as any exercise would."""
    return c.call((), {}).value


def expect_choice(
    c: Check,
    choices: Mapping[str, str],
    correct: str,
    why_not: Mapping[str, str],
) -> None:
    """Pass when the answer is ``correct`` (one of ``choices``: key → what it means).

    ``why_not`` maps each wrong key to the hint shown when it is chosen.
    """
    if correct not in choices or set(why_not) != set(choices) - {correct}:
        raise ValueError("each wrong choice needs its explanation, and only the wrong ones")
    got = _answer(c)
    listed = "; ".join(f'"{k}": {v}' for k, v in choices.items())
    if not isinstance(got, str):
        c.fail(
            f"the answer is {fmt(got)}, expected one of the choices as a string",
            hint=f"return one of: {listed}.",
        )
    key = got.strip().lower()
    if key not in choices:
        c.fail(
            f"{got!r} is not one of the choices",
            hint=f"return one of: {listed}.",
        )
    if key != correct:
        c.fail(f'"{key}" ({choices[key]}) is not what happens', hint=why_not[key])
    c.passed(f'"{key}": {choices[key]}')


def expect_number(
    c: Check,
    expected: float,
    *,
    rtol: float = 0.0,
    atol: float = 0.0,
    hint: str,
    unit: str = "",
) -> None:
    """Pass when the answer is a number within ``atol + rtol·|expected|`` of ``expected``."""
    got = _answer(c)
    x, problem = as_number(got)
    if problem or x is None:
        c.fail(problem or "the answer is not a number", hint=hint)
    tolerance = atol + rtol * abs(expected)
    if not abs(x - expected) <= tolerance:
        c.fail(f"{fmt(x)}{unit} is not the value this question asks for", hint=hint)
    c.passed(f"{fmt(x)}{unit}")
