"""Read a shipped experiment as a table: each variant against the one it departs from.

Three seeds say little on their own, so every difference of medians is printed next to the
spread over the seeds of one variant, and called *within* or *beyond* it::

    print(compare(exp, rule=task.first_meets_matlab_rule))
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.training import TrainingHistory

__all__ = ["compare"]


def _gap(a: list[float], b: list[float]) -> str:
    """Median of ``b`` minus median of ``a``, against the larger spread (max − min) of the two."""
    gap = float(np.median(b) - np.median(a))
    spread = max(float(np.ptp(a)), float(np.ptp(b)))
    where = "within" if abs(gap) <= spread else "beyond"
    return f"{gap:+.1f} ({where} the seeds' spread {spread:.1f})"


def compare(
    exp: Any,
    baseline: str | None = None,
    *,
    rule: Callable[[TrainingHistory], dict[str, Any] | None] | None = None,
) -> str:
    """One block per variant of ``exp``: greedy return per seed and its median, episodes
    trained and (with ``rule``, e.g. ``Task.first_meets_matlab_rule``) the episode at which
    the rule was first met ("—": not met).
    Every variant but ``baseline`` (default: the first) also gets its difference of medians
    from the baseline, within or beyond the spread over seeds."""
    baseline = baseline or exp.variants[0]
    base = exp.final(baseline)
    lines = []
    for label in exp.variants:
        returns = exp.final(label)
        runs = exp.histories[label]
        lines.append(label)
        lines.append(
            f"    greedy return {[round(x, 1) for x in returns]}, median {np.median(returns):.1f}"
        )
        if label != baseline:
            lines.append(f"    median minus {baseline!r}: {_gap(base, returns)}")
        trained = f"    episodes trained {[h.episodes for h in runs]}"
        if rule is not None:
            met = [(rule(h) or {}).get("episodes") for h in runs]
            trained += f", MATLAB's rule met at episode {['—' if m is None else m for m in met]}"
        lines.append(trained)
    return "\n".join(lines)
