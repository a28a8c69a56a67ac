"""Figures of notebook 01 (and the noise figure of 03): the robot vacuum's path over its dust
map, reward shapes, CliffWalking with learned paths, action-noise paths.

Every function draws on ``ax`` when given (else on a new figure) and returns the axes, so a
notebook can combine them in subplots.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle

__all__ = [
    "CLIFF_SHAPE",
    "plot_vacuum_run",
    "plot_reward_shapes",
    "plot_cliff_paths",
    "plot_noise_paths",
]

CLIFF_SHAPE = (4, 12)  # Gymnasium's CliffWalking grid: 4 rows, 12 columns, start 36, goal 47


def _axes(ax: Axes | None, figsize: tuple[float, float]) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def plot_vacuum_run(
    positions: np.ndarray,
    dust: np.ndarray,
    room_size: tuple[float, float],
    *,
    collected: float | None = None,
    title: str = "Robot vacuum: one stochastic run",
    ax: Axes | None = None,
) -> Axes:
    """The robot's path drawn over the dust left on the floor.

    Args:
        positions: (T, 2) robot positions (x, y) in m, one row per step.
        dust: (ny, nx) dust still on the floor per cell at the end (any unit, e.g. g), row 0 at
            y = 0.
        room_size: (width, height) of the room in m.
        collected: total dust picked up, shown in the title when given.
        title: figure title.
        ax: axes to draw on.
    """
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != 2:
        raise ValueError(f"positions have shape {positions.shape}, expected (T, 2) rows (x, y)")
    dust = np.asarray(dust, dtype=float)
    if dust.ndim != 2:
        raise ValueError(f"dust has shape {dust.shape}, expected a 2-D map (ny, nx)")
    width, height = room_size
    ax = _axes(ax, (6.0, 5.0))
    image = ax.imshow(
        dust,
        origin="lower",
        extent=(0.0, width, 0.0, height),
        cmap="YlOrBr",
        vmin=0.0,
        interpolation="nearest",
    )
    ax.figure.colorbar(image, ax=ax, label="dust left per cell (units)")
    ax.plot(positions[:, 0], positions[:, 1], color="tab:blue", lw=0.8, label="path")
    ax.plot(*positions[0], "o", color="tab:green", ms=8, label="start")
    ax.plot(*positions[-1], "s", color="tab:red", ms=8, label="end")
    if collected is not None:
        title = f"{title}\n(dust collected: {collected:.1f})"
    ax.set(title=title, xlabel="x (m)", ylabel="y (m)", xlim=(0, width), ylim=(0, height))
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize="small", framealpha=0.9)
    return ax


def plot_reward_shapes(
    error: np.ndarray,
    rewards: Mapping[str, np.ndarray],
    *,
    xlabel: str = "error e",
    title: str = "Reward design: continuous QR term plus discrete terms",
    ax: Axes | None = None,
) -> Axes:
    """Rewards as functions of the error, one labelled curve each.

    Args:
        error: (N,) error values on the x axis.
        rewards: label → (N,) reward values for ``error``. The first entry is the reference
            (e.g. the plain QR reward): drawn dashed in black, on top of the others.
    """
    ax = _axes(ax, (6.0, 3.5))
    for k, (label, values) in enumerate(rewards.items()):
        style = {"color": "k", "ls": "--", "lw": 1.5, "zorder": 3} if k == 0 else {"lw": 2.0}
        ax.plot(error, np.asarray(values, dtype=float), label=label, **style)
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.set(title=title, xlabel=xlabel, ylabel="reward r")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return ax


def _cell_centre(state: int, shape: tuple[int, int]) -> tuple[float, float]:
    row, col = divmod(int(state), shape[1])
    return col + 0.5, shape[0] - row - 0.5  # row 0 is the top row of the grid


def plot_cliff_paths(
    paths: Mapping[str, Sequence[int]],
    *,
    shape: tuple[int, int] = CLIFF_SHAPE,
    title: str = "CliffWalking: greedy paths after training",
    ax: Axes | None = None,
) -> Axes:
    """The CliffWalking grid (start S, goal G, the cliff) with one path per label.

    Args:
        paths: label → sequence of visited states (``row * n_cols + col``), start first.
        shape: (rows, cols) of the grid.
    """
    rows, cols = shape
    ax = _axes(ax, (8.0, 3.2))
    for col in range(1, cols - 1):  # the cliff: bottom row between start and goal
        ax.add_patch(Rectangle((col, 0), 1, 1, color="0.35"))
    ax.text(cols / 2, 0.5, "cliff (−100, back to start)", ha="center", va="center", color="w")
    start, goal = (rows - 1) * cols, rows * cols - 1
    for state, text in ((start, "S"), (goal, "G")):
        ax.text(*_cell_centre(state, shape), text, ha="center", va="center", weight="bold")
    offsets = np.linspace(-0.15, 0.15, max(len(paths), 1))
    for (label, states), offset in zip(paths.items(), offsets, strict=False):
        xy = np.array([_cell_centre(s, shape) for s in states]) + offset
        ax.plot(xy[:, 0], xy[:, 1], "-o", ms=3, lw=2, label=f"{label} ({len(states) - 1} steps)")
    ax.set_xticks(range(cols + 1))
    ax.set_yticks(range(rows + 1))
    ax.grid(color="0.8")
    ax.set(title=title, xlabel="column", ylabel="row (from the bottom)", xlim=(0, cols))
    ax.set_ylim(0, rows)
    ax.set_aspect("equal")
    ax.tick_params(labelbottom=False, labelleft=False, length=0)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return ax


def plot_noise_paths(
    t: np.ndarray,
    paths: Mapping[str, np.ndarray],
    *,
    title: str = "Exploration noise added to the actor's action",
    ylabel: str = "noise N (action units)",
    ax: Axes | None = None,
) -> Axes:
    """Noise sequences against time, one labelled line each.

    Args:
        t: (N,) time in s.
        paths: label → (N,) noise values.
    """
    ax = _axes(ax, (7.0, 3.2))
    for label, values in paths.items():
        ax.plot(t, np.asarray(values, dtype=float), lw=1.0, label=label)
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.set(title=title, xlabel="time t (s)", ylabel=ylabel)
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return ax
