"""Shared test helpers: run a check and return its message (or None when it passed)."""

from __future__ import annotations

import contextlib
import io

import rlcourse.checks as checks
from rlcourse.checks.feedback import headline


def run(name: str, fn) -> tuple[str | None, str]:
    """Run ``check_<name>(fn)``: ``(None, printed)`` on success, ``(message, printed)`` on an
    AssertionError. Any other exception propagates (and fails the test)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            getattr(checks, f"check_{name}")(fn)
        except AssertionError as exc:
            return str(exc), out.getvalue()
    return None, out.getvalue()


def first_line(message: str) -> str:
    """The message's first line; a long one is wrapped over several lines of the message."""
    return headline(message)


def params(table: dict) -> list:
    """pytest parameters (name, fn[, expected]) with readable ids."""
    import pytest

    out = []
    for name, items in table.items():
        for item in items:
            fn = item[0] if isinstance(item, tuple) else item
            out.append(
                pytest.param(
                    name,
                    *(item if isinstance(item, tuple) else (item,)),
                    id=f"{name}-{fn.__name__}",
                )
            )
    return out


def assert_fits(message: str) -> None:
    """Every line of a check message fits nbgrader's validator uncut (``feedback.WIDTH``),
    the first one also after the ``CheckFailure: `` that IPython writes before it."""
    from rlcourse.checks.feedback import WIDTH

    lines = message.splitlines()
    too_long = [line for line in lines if len(line) > WIDTH]
    assert not too_long, f"lines longer than {WIDTH} columns: {too_long}"
    assert len("CheckFailure: " + lines[0]) <= WIDTH, lines[0]
