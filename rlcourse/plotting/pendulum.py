"""Pendulum swing-up figures: the signals over time, a filmstrip of poses, and learning curves
against the task's references.

The animation is ``rlcourse.plotting.animation.pendulum_animation``.

Every function takes a trajectory as returned by ``rlcourse.training.simulate`` (anything with
``observations`` and ``actions``; observations are ``[sin θ, cos θ, θ̇]``, θ = 0 upright) or a
dict of them, labelled, to compare controllers on the same axes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, MultipleLocator

from rlcourse.envs.pendulum_model import DISCRETE_TORQUES
from rlcourse.references import PENDULUM_BEST_KNOWN

__all__ = [
    "PendulumSignals",
    "pendulum_signals",
    "continuous_angle",
    "swing_up_stats",
    "plot_swing_up",
    "plot_filmstrip",
    "REWARD_REFERENCES",
    "draw_reward_references",
    "plot_learning_against_references",
]

DT = 0.05  # s, the pendulum environment's sample time

# Episode returns worth drawing on a pendulum learning curve (docs/reference.md).
REWARD_REFERENCES: dict[str, float] = {
    "MATLAB DQN stop value (−1100)": -1100.0,
    "MATLAB DDPG stop value (−740)": -740.0,
    f"best found, trajectory optimisation ({PENDULUM_BEST_KNOWN:.1f})": PENDULUM_BEST_KNOWN,
}


@dataclass(frozen=True)
class PendulumSignals:
    """The signals of one swing-up, as numpy arrays.

    Attributes:
        t: (N+1,) time of each state in s, starting at 0.
        theta: (N+1,) angle from upright in rad, wrapped to [−π, π).
        theta_dot: (N+1,) angular velocity in rad/s.
        torque: (N,) torque in N·m held from ``t[k]`` to ``t[k+1]``.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    torque: np.ndarray


def pendulum_signals(trajectory: Any, dt: float = DT) -> PendulumSignals:
    """Time, wrapped angle, angular velocity and torque of a pendulum trajectory.

    Args:
        trajectory: has ``observations`` ((N+1, 3) or (N, 3) rows ``[sin θ, cos θ, θ̇]``) and
            ``actions`` (N torques in N·m, or N discrete indices into (−2, 0, 2) N·m).
        dt: sample time in s.
    """
    obs = np.asarray(trajectory.observations, dtype=float)
    if obs.ndim != 2 or obs.shape[1] != 3:
        raise ValueError(
            f"observations have shape {obs.shape}, expected (N, 3) rows [sin θ, cos θ, θ̇]: "
            "pass a trajectory of a rlcourse pendulum environment"
        )
    actions = np.asarray(trajectory.actions)
    if actions.dtype.kind in "iu":  # a discrete agent: action indices, not torques
        torque = np.asarray(DISCRETE_TORQUES, dtype=float)[actions.reshape(-1)]
    else:
        torque = actions.astype(float).reshape(len(actions), -1)[:, 0]
    theta = np.arctan2(obs[:, 0], obs[:, 1])
    theta = np.where(theta >= np.pi, theta - 2 * np.pi, theta)  # [−π, π), as angle_wrap
    t = dt * np.arange(len(obs))
    if len(obs) == len(torque):  # observations after each step only: time starts at dt
        t = t + dt
    return PendulumSignals(t=t, theta=theta, theta_dot=obs[:, 2], torque=torque)


def swing_up_stats(
    trajectory: Any, dt: float = DT, tolerance: float = 0.1, settled_after: float = 8.0
) -> dict[str, float]:
    """A few numbers that describe a swing-up, for printing beside its plot.

    Returns:
        ``time_to_upright`` (s, first time |θ| < ``tolerance`` rad; NaN if never),
        ``mean_angle`` (rad, mean θ after ``settled_after`` s), ``max_abs_angle`` (rad, after
        ``settled_after`` s), ``torque_jumps`` (changes of torque by more than 0.5 N·m from
        one sample to the next after ``settled_after`` s: chattering) and
        ``mean_abs_torque`` (N·m, after ``settled_after`` s).
    """
    s = pendulum_signals(trajectory, dt)
    up = np.flatnonzero(np.abs(s.theta) < tolerance)
    late = s.t > settled_after
    late_torque = s.torque[s.t[: len(s.torque)] >= settled_after]
    if not late.any() or late_torque.size == 0:
        raise ValueError(f"the trajectory ends before settled_after = {settled_after} s")
    return {
        "time_to_upright": float(s.t[up[0]]) if up.size else float("nan"),
        "mean_angle": round(float(np.mean(s.theta[late])), 12) + 0.0,  # no "−0.000"
        "max_abs_angle": float(np.max(np.abs(s.theta[late]))),
        "torque_jumps": int(np.sum(np.abs(np.diff(late_torque)) > 0.5)),
        "mean_abs_torque": float(np.mean(np.abs(late_torque))),
    }


def _as_dict(trajectories: Any) -> dict[str, Any]:
    if isinstance(trajectories, Mapping):
        return dict(trajectories)
    return {"": trajectories}


def continuous_angle(theta: np.ndarray) -> np.ndarray:
    """θ without the jumps of wrapping, shifted by a multiple of 2π so that it ends in [−π, π).

    A pendulum that ends upright ends at 0; one that swung over the top on the way starts at
    ±3π instead of ±π, which shows the full turn instead of hiding it in a jump.
    """
    theta = np.unwrap(np.asarray(theta, dtype=float))
    return theta - 2 * np.pi * np.round(theta[-1] / (2 * np.pi))


def plot_swing_up(
    trajectories: Any,
    dt: float = DT,
    title: str = "Pendulum swing-up",
) -> Figure:
    """Angle, angular velocity and torque against time, one line per trajectory.

    Args:
        trajectories: one trajectory, or a dict label → trajectory to compare controllers.
        dt: sample time in s.
        title: figure title.

    Returns:
        The figure (three stacked axes sharing the time axis).
    """
    fig, (ax_theta, ax_rate, ax_torque) = plt.subplots(
        3, 1, figsize=(8, 6.5), sharex=True, layout="constrained"
    )
    for label, trajectory in _as_dict(trajectories).items():
        s = pendulum_signals(trajectory, dt)
        (line,) = ax_theta.plot(s.t, continuous_angle(s.theta), label=label or None)
        ax_rate.plot(s.t, s.theta_dot, color=line.get_color(), label=label or None)
        # the torque is held over each step: draw it as a staircase
        edges = dt * np.arange(len(s.torque) + 1)
        ax_torque.stairs(s.torque, edges, color=line.get_color(), baseline=None, lw=1.0)
    ax_theta.axhline(0.0, color="0.5", lw=0.8, ls="--")
    ax_theta.yaxis.set_major_locator(MultipleLocator(np.pi / 2))
    ax_theta.yaxis.set_major_formatter(FuncFormatter(_pi_label))
    ax_theta.set_ylabel("angle θ (rad, unwrapped)\n0 = upright, ±π = hanging")
    ax_rate.set_ylabel("angular velocity θ̇ (rad/s)")
    ax_torque.set_ylabel("torque τ (N·m)")
    ax_torque.set_ylim(-2.3, 2.3)
    ax_torque.set_xlabel("time t (s)")
    for ax in (ax_theta, ax_rate, ax_torque):
        ax.grid(alpha=0.3)
    if len(_as_dict(trajectories)) > 1 or "" not in _as_dict(trajectories):
        ax_theta.legend(loc="upper right", fontsize="small")
    fig.suptitle(title)
    return fig


def _pi_label(value: float, _position: int) -> str:
    """Tick label for a multiple of π/2: "0", "π/2", "−π", "3π/2", ..."""
    halves = int(round(value / (np.pi / 2)))
    if halves == 0:
        return "0"
    sign = "−" if halves < 0 else ""
    halves = abs(halves)
    if halves % 2 == 0:
        whole = halves // 2
        return f"{sign}{'' if whole == 1 else whole}π"
    return f"{sign}{'' if halves == 1 else halves}π/2"


def _draw_pose(ax: Axes, theta: float, length: float = 1.0) -> None:
    x, y = length * np.sin(theta), length * np.cos(theta)  # θ = 0 points up
    ax.plot([0.0, x], [0.0, y], color="tab:blue", lw=3, solid_capstyle="round")
    ax.plot(x, y, "o", color="tab:red", ms=9)
    ax.plot(0.0, 0.0, "ko", ms=4)
    ax.set_xlim(-1.25 * length, 1.25 * length)
    ax.set_ylim(-1.25 * length, 1.25 * length)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def plot_filmstrip(
    trajectory: Any,
    times: Sequence[float] | None = None,
    n_frames: int = 8,
    dt: float = DT,
    title: str = "Swing-up, pose by pose",
) -> Figure:
    """A row of pendulum poses at chosen times, each labelled with time and torque.

    Args:
        trajectory: one pendulum trajectory.
        times: times in s to draw (nearest sample); default ``n_frames`` evenly spaced
            over the first 8 s (where the swing-up happens).
        n_frames: number of poses when ``times`` is not given.
        dt: sample time in s.
        title: figure title.
    """
    s = pendulum_signals(trajectory, dt)
    if times is None:
        times = np.linspace(s.t[0], min(s.t[-1], 8.0), n_frames)
    indices = [int(np.argmin(np.abs(s.t - time))) for time in times]
    fig, axes = plt.subplots(
        1, len(indices), figsize=(1.3 * len(indices), 2.0), layout="constrained", squeeze=False
    )
    for ax, k in zip(axes[0], indices, strict=True):
        _draw_pose(ax, s.theta[k])
        torque = round(float(s.torque[min(k, len(s.torque) - 1)]), 1) + 0.0  # no "−0.0"
        ax.set_title(f"t = {s.t[k]:.1f} s\nτ = {torque:+.1f} N·m", fontsize="small")
    fig.suptitle(title)
    return fig


def draw_reward_references(
    ax: Axes, references: Mapping[str, float] | None = None, colors: Sequence[str] | None = None
) -> None:
    """Horizontal reference lines (MATLAB stop values, best found return) on a reward plot."""
    references = REWARD_REFERENCES if references is None else references
    colors = colors or ["tab:orange", "tab:green", "tab:purple", "tab:brown"]
    for (label, value), color in zip(references.items(), colors, strict=False):
        ax.axhline(value, color=color, ls="--", lw=1.2, label=label)


def plot_learning_against_references(
    runs: Mapping[str, Any],
    *,
    references: Mapping[str, float] | None = None,
    ax: Axes | None = None,
    title: str = "Full training runs against the references",
) -> Figure:
    """Training runs on one axes, episode by episode, with the swing-up's reference returns.

    Args:
        runs: label → ``TrainingHistory`` (e.g. ``rlcourse.histories.pretrained(name)``). Per
            run: each episode's return (thin), the running average the stop rules use (thick)
            and the greedy evaluations made during training, if any (dots).
        references: label → return, drawn dashed (default ``REWARD_REFERENCES``).
        ax: axes to draw on; a new figure when None.
        title: axes title.
    """
    if not runs:
        raise ValueError("runs is empty: pass e.g. {'DQN': rlcourse.histories.pretrained(...)}")
    if ax is None:
        fig, ax = plt.subplots(figsize=(9, 4.8), layout="constrained")
    else:
        fig = ax.figure
    for k, (label, history) in enumerate(runs.items()):
        color = f"C{k}"
        episodes = np.arange(1, len(history.episode_rewards) + 1)
        ax.plot(episodes, history.episode_rewards, color=color, lw=0.8, alpha=0.5)
        ax.plot(episodes, history.average_rewards, color=color, lw=2.2,
                label=f"{label}: running average ({len(episodes)} episodes)")  # fmt: skip
        if history.evaluations:
            at, returns = zip(*history.evaluations, strict=True)
            ax.plot(at, returns, "o", color=color, ms=4, label=f"{label}: greedy evaluation")
    draw_reward_references(ax, references, colors=["tab:red", "tab:green", "tab:purple"])
    ax.set_xlabel("episode")
    ax.set_ylabel("return (400 samples)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="lower right")
    return fig
