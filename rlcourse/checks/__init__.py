"""The autograder: one check per exercise, with feedback that points at the mistake.

``check_<name>(fn)`` prints one line when ``fn`` is right and raises an ``AssertionError``
naming the symptom, the input, the expected and the got value and a hint tied to the
lecture's equation when it is wrong. Student code is only ever called through
:mod:`rlcourse.checks.sandbox`; :func:`verdict` turns a check into (status, message) for the
notebooks' summaries and for the grader.

>>> from rlcourse.checks import check_decay_epsilon
>>> check_decay_epsilon(lambda eps, r, eps_min: max(eps * (1 - r), eps_min))
✓ Exercise 2.1 decay_epsilon: all 6 cases pass
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from rlcourse.checks.acc import *  # noqa: F403
from rlcourse.checks.concepts import *  # noqa: F403
from rlcourse.checks.ddpg import *  # noqa: F403
from rlcourse.checks.dqn import *  # noqa: F403
from rlcourse.checks.feedback import headline, seeded
from rlcourse.checks.hints import hint
from rlcourse.checks.pendulum import *  # noqa: F403
from rlcourse.checks.registry import EXERCISES, NOTEBOOKS, ExerciseInfo
from rlcourse.checks.verdict import verdict

__all__ = [
    "EXERCISES",
    "NOTEBOOKS",
    "ExerciseInfo",
    "hint",
    "seeded",
    "solution_or_reference",
    "summary",
    "verdict",
]
__all__ += [f"check_{name}" for name in EXERCISES]


def _ordered() -> None:
    """Keep EXERCISES in notebook order, then exercise number (the contract's order)."""

    def key(info: ExerciseInfo) -> tuple[int, int]:
        return NOTEBOOKS.index(info.notebook), int(info.number.split(".")[1])

    items = sorted(EXERCISES.values(), key=key)
    EXERCISES.clear()
    EXERCISES.update((info.name, info) for info in items)


_ordered()


TABLE_WIDTH = 90
"""The longest line of the :func:`summary` table (the reason of a failure is shortened)."""


def _symptom(detail: str) -> str:
    """What a check's message says is wrong: its headline without ``Exercise N.M name: ``."""
    return headline(detail).split(": ", 1)[-1]


def _shorten(text: str, width: int) -> str:
    """``text`` cut to at most ``width`` characters, ending in "…" when it was cut."""
    if len(text) <= width:
        return text
    return text[: max(width - 1, 0)].rstrip() + "…"


def solution_or_reference(name: str, fn: Any) -> Callable[..., Any]:
    """``fn`` when it passes its check, else the reference implementation (with one line saying
    so), so the rest of a notebook runs while an exercise is unfinished."""
    if name not in EXERCISES:
        raise KeyError(f"unknown exercise {name!r}; known: {', '.join(EXERCISES)}")
    info = EXERCISES[name]
    status, detail = verdict(name, fn)
    if status == "pass":
        return fn
    if status == "not started":
        state = "is not implemented yet"
    else:
        why = _shorten(_symptom(detail), 70)
        state = f"does not pass its check yet ({why})"
    print(
        f"Exercise {info.number} {name} {state} — using the reference implementation so the "
        "rest of this notebook runs."
    )
    return info.reference


def summary(namespace: Mapping[str, Any], notebook: str = "02_dqn") -> dict[str, str]:
    """Print a small table of ``notebook``'s exercises (pass / fail / not started), using the
    functions found in ``namespace`` (e.g. ``globals()``); return name → status."""
    if notebook not in NOTEBOOKS:
        raise ValueError(f"unknown notebook {notebook!r}; expected one of {', '.join(NOTEBOOKS)}")
    rows = [info for info in EXERCISES.values() if info.notebook == notebook]
    statuses: dict[str, str] = {}
    marks = {"pass": "✓ pass", "fail": "✗ fail", "not started": "· not started", "error": "✗ error"}
    width = max(len(info.name) for info in rows)
    print(f"{notebook}: exercises")
    for info in rows:
        fn = namespace.get(info.name)
        if fn is None:
            status, detail = "not started", f"no function named {info.name} found"
        else:
            status, detail = verdict(info.name, fn)
        statuses[info.name] = status
        row = f"  {info.number:<4} {info.name:<{width}}  {marks[status]:<14}"
        why = "" if status == "pass" else _shorten(_symptom(detail), TABLE_WIDTH - len(row) - 2)
        print(f"{row}  {why}".rstrip())
    passed = sum(s == "pass" for s in statuses.values())
    points = sum(info.points for info in rows if statuses[info.name] == "pass")
    total = sum(info.points for info in rows)
    print(f"  {passed} of {len(rows)} exercises pass ({points}/{total} points)")
    print(
        f"Before you hand in: save this notebook, then run `python -m rlcourse validate "
        f"{notebook}.ipynb` to grade the saved file as the grader will."
    )
    return statuses
