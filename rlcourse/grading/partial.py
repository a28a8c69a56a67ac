"""Partial credit for a mistake the check can name; all or nothing stays the default.

An official check cell may declare, in its metadata, points for a failed exercise whose check
names a given mistake::

    "rlcourse": {"role": "check", "exercise": "dqn_targets",
                 "partial": {"bootstraps from a terminal state": 2}}

A ``fail`` whose message's first line (``Exercise 2.3 dqn_targets: bootstraps from a terminal
state``) contains the declared mistake (case-insensitive) earns those points; several
matching mistakes earn the largest. A pass earns all the points; ``error``, ``timeout``,
``missing`` and a fail naming no declared mistake earn none. Each declared value is more than
0 and less than the exercise's points. The points come from ``course/`` only, never from a
submission.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["partial_points", "read_partial"]


def read_partial(declared: Any, points: float, where: str) -> dict[str, float]:
    """The ``partial`` metadata of a check cell, checked: mistake → points."""
    if declared is None:
        return {}
    if not isinstance(declared, Mapping) or not declared:
        raise ValueError(f"{where}: 'partial' must map a mistake's words to points")
    table: dict[str, float] = {}
    for mistake, value in declared.items():
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not (isinstance(mistake, str) and mistake.strip()):
            raise ValueError(f"{where}: a partial-credit mistake must be non-empty text")
        if not ok or not math.isfinite(value) or not 0 < value < points:
            raise ValueError(
                f"{where}: partial credit {value!r} for {mistake!r} must be more than 0 and "
                f"less than the exercise's {points:g} points"
            )
        table[mistake.strip()] = float(value)
    return table


def partial_points(partial: Mapping[str, float], status: str, message: str) -> tuple[float, str]:
    """(points, the mistake they are for) of a non-passing exercise; (0, "") by default."""
    if status != "fail" or not partial:
        return 0.0, ""
    from rlcourse.checks.feedback import headline

    first = headline(message).lower()  # a long first line is wrapped in the message
    found = [(points, m) for m, points in partial.items() if m.lower() in first]
    return max(found) if found else (0.0, "")
