"""An experiment over seeds, drawn: each variant's median curve and its spread."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["plot_over_seeds"]


def plot_over_seeds(
    exp: Any,
    *,
    metric: str = "average_rewards",
    variants: list[str] | None = None,
    ax: Axes | None = None,
    title: str | None = None,
    reference: float | None = None,
    reference_label: str = "best known",
) -> Figure:
    """Per variant of ``exp`` (a :class:`rlcourse.experiments.Experiment`): the median over
    seeds of ``metric`` per episode (thick), each seed's curve (thin) and the min–max band.

    Runs that stopped early are drawn as long as they ran; the band covers only the episodes
    every seed reached. ``reference`` draws a dotted line (e.g. the best known return).
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 4.2))
    else:
        fig = ax.figure
    for k, label in enumerate(variants or exp.variants):
        color = f"C{k}"
        curves = [np.asarray(getattr(h, metric), dtype=float) for h in exp.histories[label]]
        for curve in curves:
            ax.plot(np.arange(1, len(curve) + 1), curve, color=color, lw=0.7, alpha=0.45)
        common = min(len(c) for c in curves)
        if common:
            stack = np.stack([c[:common] for c in curves])
            episodes = np.arange(1, common + 1)
            ax.fill_between(episodes, stack.min(0), stack.max(0), color=color, alpha=0.15)
            finals = exp.final(label)
            ax.plot(
                episodes,
                np.median(stack, axis=0),
                color=color,
                lw=2.2,
                label=f"{label} (evaluation, median of {len(finals)}: {np.median(finals):.0f})",
            )
    if reference is not None:
        ax.axhline(reference, color="k", ls=":", lw=1.2, label=f"{reference_label} {reference:g}")
    ax.set_xlabel("episode")
    ax.set_ylabel(metric.replace("_", " "))
    ax.set_title(title or exp.description or exp.name)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig
