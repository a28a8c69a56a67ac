"""One path from a check to its verdict, for the notebooks and for the grader."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from typing import Any

from rlcourse.checks.display import raising
from rlcourse.checks.feedback import headline, seeded
from rlcourse.checks.registry import EXERCISES

__all__ = ["VERDICTS", "verdict"]

VERDICTS = ("pass", "fail", "not started", "error")


def verdict(
    name: str,
    fn: Any,
    *,
    seed: int | None = None,
    check: Callable[[Any], None] | None = None,
) -> tuple[str, str]:
    """Run the check of exercise ``name`` on ``fn`` quietly and say what it found.

    Returns ``(status, message)``: ``("pass", the success line)``, ``("fail", the whole
    failure message)``, ``("not started", ...)`` when ``fn`` still raises the placeholder's
    NotImplementedError, or ``("error", ...)`` when the check itself crashed (a check registered
    with :func:`~rlcourse.checks.registry.exercise` never does). ``seed``: the grading seed the
    cases are drawn from (None: the fixed cases a notebook shows). ``check``: another check to
    run instead of the registered one.
    """
    if check is None:
        if name not in EXERCISES:
            raise KeyError(f"unknown exercise {name!r}; known: {', '.join(EXERCISES)}")
        check = EXERCISES[name].check
    printed = io.StringIO()
    try:
        with seeded(seed), raising(), contextlib.redirect_stdout(printed):
            check(fn)
    except AssertionError as exc:
        message = str(exc).strip() or "the check failed"
        started = "not implemented yet" not in headline(message)
        return ("fail" if started else "not started"), message
    except Exception as exc:  # noqa: BLE001 - a check that crashes must not crash its caller
        return "error", f"check_{name} raised {exc!r}"
    return "pass", printed.getvalue().strip()
