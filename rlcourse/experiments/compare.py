"""Read a shipped experiment as a table: each variant against the one it departs from.

Three seeds say little on their own, so every difference of medians is printed with whether
the two variants' ranges over the seeds overlap (a difference of medians between overlapping
ranges is not one that these seeds show)::

    print(compare(exp, rule=task.first_meets_matlab_rule))
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.training import TrainingHistory

__all__ = ["compare"]


def _gap(a: list[float], b: list[float]) -> str:
    """Median of ``b`` minus median of ``a``, and whether the seeds' ranges overlap."""
    gap = float(np.median(b) - np.median(a))
    if max(b) < min(a):
        where = "every seed below every seed of the baseline"
    elif min(b) > max(a):
        where = "every seed above every seed of the baseline"
    else:
        where = "the seeds' ranges overlap"
    return f"{gap:+.1f} ({where})"


def compare(
    exp: Any,
    baseline: str | None = None,
    *,
    rule: Callable[[TrainingHistory], dict[str, Any] | None] | None = None,
    variants: list[str] | None = None,
) -> str:
    """One block per variant of ``exp``: greedy return per seed and its median, episodes
    trained and (with ``rule``, e.g. ``Task.first_meets_matlab_rule``) the episode at which
    the rule was first met ("—": not met). ``variants``: a subset, in its order (default all).
    Every variant but ``baseline`` (default: the first) also gets its difference of medians
    from the baseline, and whether their ranges over the seeds overlap."""
    baseline = baseline or exp.variants[0]
    base = exp.final(baseline)
    lines = []
    for label in variants or exp.variants:
        returns = exp.final(label)
        runs = exp.histories[label]
        lines.append(f"{label} (the baseline)" if label == baseline else label)
        lines.append(
            f"    greedy return {[round(x, 1) for x in returns]}, median {np.median(returns):.1f}"
        )
        if label != baseline:
            lines.append(f"    median minus the baseline's: {_gap(base, returns)}")
        trained = f"    episodes trained {[h.episodes for h in runs]}"
        if rule is not None:
            met = [(rule(h) or {}).get("episodes") for h in runs]
            trained += f", MATLAB's rule met at episode {['—' if m is None else m for m in met]}"
        lines.append(trained)
    return "\n".join(lines)
