"""Adaptive-cruise-control figures, laid out like the MATLAB example's scopes.

Every function takes a trajectory as returned by ``rlcourse.training.simulate`` on
``rlcourse/AdaptiveCruiseControl-v0``: ``actions`` (ego acceleration commands, m/s²) and
``infos`` (dicts with ``d_rel, d_safe, v_ego, v_lead, v_ref``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "AccSignals",
    "acc_signals",
    "mode_phases",
    "describe_phases",
    "plot_acc",
    "plot_mode_regions",
    "plot_returns_by_start",
]

DT = 0.1  # s, the ACC environment's sample time
SPACING_COLOR = "tab:orange"
_INFO_KEYS = ("d_rel", "d_safe", "v_ego", "v_lead", "v_ref")


@dataclass(frozen=True)
class AccSignals:
    """The signals of one ACC episode, as numpy arrays of the same length N.

    Attributes:
        t: time in s at the end of each step (dt, 2·dt, …).
        v_ego, v_lead, v_ref: ego, lead and reference velocity in m/s.
        d_rel, d_safe: relative and safe distance in m.
        accel: ego acceleration command in m/s², held over the step ending at ``t``.
        spacing: True where the ego car is in spacing control (d_rel < d_safe).
    """

    t: np.ndarray
    v_ego: np.ndarray
    v_lead: np.ndarray
    v_ref: np.ndarray
    d_rel: np.ndarray
    d_safe: np.ndarray
    accel: np.ndarray
    spacing: np.ndarray


def acc_signals(trajectory: Any, dt: float = DT) -> AccSignals:
    """Velocities, distances, acceleration and mode of an ACC trajectory.

    Uses the ``infos`` recorded after each step (a leading info from ``reset`` is dropped
    when there is one more info than actions).
    """
    actions = np.asarray(trajectory.actions, dtype=float).reshape(len(trajectory.actions), -1)
    infos = list(trajectory.infos)
    if len(infos) == len(actions) + 1:
        infos = infos[1:]
    if len(infos) != len(actions) or not infos:
        raise ValueError(
            f"got {len(infos)} infos for {len(actions)} actions: pass a non-empty trajectory "
            "of rlcourse/AdaptiveCruiseControl-v0"
        )
    missing = [key for key in _INFO_KEYS if key not in infos[0]]
    if missing:
        raise ValueError(f"infos lack {missing}: expected the ACC environment's info dicts")
    values = {key: np.array([float(info[key]) for info in infos]) for key in _INFO_KEYS}
    return AccSignals(
        t=dt * np.arange(1, len(infos) + 1),
        accel=actions[:, 0],
        spacing=values["d_rel"] < values["d_safe"],
        **values,
    )


def mode_phases(trajectory: Any, dt: float = DT) -> list[tuple[str, float, float]]:
    """The stretches of speed and spacing control: ``[(mode, t_start, t_end), ...]`` in s."""
    s = acc_signals(trajectory, dt)
    return [
        (mode, round(float(s.t[i] - dt), 6), round(float(s.t[j - 1]), 6))
        for mode, i, j in _phase_indices(s)
    ]


def _phase_indices(s: AccSignals) -> list[tuple[str, int, int]]:
    """(mode, i, j) for every run of samples i..j-1 in the same mode."""
    phases = []
    start = 0
    for k in range(1, len(s.t) + 1):
        if k == len(s.t) or s.spacing[k] != s.spacing[start]:
            phases.append(("spacing" if s.spacing[start] else "speed", start, k))
            start = k
    return phases


def describe_phases(trajectory: Any, dt: float = DT) -> str:
    """One line per mode phase with what the ego car did in it (for printing in a notebook)."""
    s = acc_signals(trajectory, dt)
    lines = []
    for mode, i, j in _phase_indices(s):
        margin = s.d_rel[i:j] - s.d_safe[i:j]
        error = np.abs(s.v_ref[i:j] - s.v_ego[i:j])
        target = "v_set" if mode == "speed" else "min(v_lead, v_set)"
        lines.append(
            f"{s.t[i] - dt:5.1f}–{s.t[j - 1]:5.1f} s  {mode:7s} control (tracks {target}): "
            f"v_ego {s.v_ego[i]:5.2f} → {s.v_ego[j - 1]:5.2f} m/s, "
            f"d_rel − d_safe {margin.min():+6.2f} … {margin.max():+6.2f} m, "
            f"mean |e| {error.mean():.2f} m/s"
        )
    return "\n".join(lines)


def _spans(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i, j) where ``mask`` is True."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def plot_acc(
    trajectory: Any,
    dt: float = DT,
    v_set: float = 30.0,
    title: str = "Adaptive cruise control",
) -> Figure:
    """Velocities (with v_ref), distance against safe distance and acceleration over time.

    Stretches of spacing control (d_rel < d_safe) are shaded on every axis; the rest is speed
    control.

    Args:
        trajectory: one ACC trajectory.
        dt: sample time in s.
        v_set: the driver-set speed in m/s, drawn as a dotted line.
        title: figure title.
    """
    s = acc_signals(trajectory, dt)
    fig, (ax_v, ax_d, ax_a) = plt.subplots(3, 1, figsize=(8, 7), sharex=True, layout="constrained")
    for ax in (ax_v, ax_d, ax_a):
        for i, j in _spans(s.spacing):
            ax.axvspan(s.t[i] - dt, s.t[j - 1], color=SPACING_COLOR, alpha=0.12, lw=0)
        ax.grid(alpha=0.3)
    ax_v.plot(s.t, s.v_ego, label="ego car v_ego", color="tab:blue")
    ax_v.plot(s.t, s.v_lead, label="lead car v_lead", color="tab:red")
    ax_v.plot(s.t, s.v_ref, label="reference v_ref", color="k", ls="--", lw=1)
    ax_v.axhline(v_set, color="0.5", ls=":", lw=1, label=f"driver-set v_set = {v_set:g} m/s")
    ax_v.set_ylabel("velocity (m/s)")
    ax_d.plot(s.t, s.d_rel, label="relative distance d_rel", color="tab:blue")
    ax_d.plot(s.t, s.d_safe, label="safe distance d_safe", color="tab:green", ls="--")
    ax_d.set_ylabel("distance (m)")
    ax_a.stairs(
        s.accel,
        np.concatenate([[s.t[0] - dt], s.t]),
        baseline=None,
        color="tab:blue",
        label="ego command u",
    )
    ax_a.plot(s.t, np.gradient(s.v_ego, dt), color="tab:purple", lw=1, label="ego actual dv_ego/dt")
    ax_a.axhline(2.0, color="0.5", ls=":", lw=1)
    ax_a.axhline(-3.0, color="0.5", ls=":", lw=1, label="limits −3, +2 m/s²")
    ax_a.set_ylabel("acceleration (m/s²)")
    ax_a.set_xlabel("time t (s)")
    patch = plt.Rectangle((0, 0), 1, 1, color=SPACING_COLOR, alpha=0.25)
    handles, labels = ax_v.get_legend_handles_labels()
    ax_v.legend(handles + [patch], labels + ["spacing control (shaded)"], fontsize="small")
    ax_d.legend(loc="best", fontsize="small")
    ax_a.legend(loc="best", fontsize="small")
    fig.suptitle(title)
    return fig


def plot_returns_by_start(
    starts: Sequence[float],
    returns: Mapping[str, Sequence[float]],
    title: str = "ACC episode return by lead-car start",
    stop_value: float | None = 260.0,
) -> Figure:
    """Episode return against the lead car's start position, one marker line per controller.

    Args:
        starts: lead-car start positions x0_lead in m.
        returns: label → one return per start.
        title: figure title.
        stop_value: MATLAB's stop value (one episode ≥ 260), drawn when not None.
    """
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    for label, values in returns.items():
        if len(values) != len(starts):
            raise ValueError(f"{label!r} has {len(values)} returns for {len(starts)} starts")
        ax.plot(starts, values, "o-", label=label)
    if stop_value is not None:
        ax.axhline(
            stop_value, color="0.4", ls="--", lw=1, label=f"MATLAB stop value {stop_value:g}"
        )
    ax.set_xlabel("lead-car start x0_lead (m); the ego car starts at 10 m")
    ax.set_ylabel("episode return (600 steps)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def plot_mode_regions(
    safe_distance_fn: Callable[[float], float],
    trajectories: Mapping[str, Any] | None = None,
    v_range: tuple[float, float] = (0.0, 35.0),
    d_range: tuple[float, float] = (0.0, 100.0),
    dt: float = DT,
    title: str = "Which mode is active: speed or spacing control",
) -> Figure:
    """The (v_ego, d_rel) plane split by d_safe(v_ego): spacing control below, speed above.

    Args:
        safe_distance_fn: v_ego (m/s) → d_safe (m), e.g. ``safe_distance``.
        trajectories: optional label → ACC trajectory, drawn as paths through the plane.
        v_range, d_range: axis ranges in m/s and m.
        dt: sample time in s.
        title: axes title.
    """
    v = np.linspace(*v_range, 200)
    d_safe = np.array([float(safe_distance_fn(float(speed))) for speed in v])
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    ax.fill_between(v, d_range[0], d_safe, color=SPACING_COLOR, alpha=0.2, label="spacing control")
    ax.fill_between(v, d_safe, d_range[1], color="tab:blue", alpha=0.08, label="speed control")
    ax.plot(v, d_safe, color="tab:green", ls="--", label="safe distance d_safe(v_ego)")
    for label, trajectory in (trajectories or {}).items():
        s = acc_signals(trajectory, dt)
        (line,) = ax.plot(s.v_ego, s.d_rel, lw=1.5, label=label)
        ax.plot(s.v_ego[0], s.d_rel[0], "o", color=line.get_color())
    ax.set_xlim(*v_range)
    ax.set_ylim(*d_range)
    ax.set_xlabel("ego velocity v_ego (m/s)")
    ax.set_ylabel("relative distance d_rel (m)")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize="small")
    return fig
