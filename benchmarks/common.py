"""Shared pieces of the benchmark scripts: tasks, evaluation, stop rules, tables, machine info.

Run the scripts from the repository root as modules, e.g. ``python -m benchmarks.optimum``.
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import rlcourse  # noqa: F401  (registers the environments)
from rlcourse.baselines import AccPIController, EnergyLQRController
from rlcourse.training import evaluate

RESULTS_DIR = Path(__file__).resolve().parent / "results"
OPTIMUM_FILE = RESULTS_DIR / "optimum.json"

PENDULUM_ID = "rlcourse/PendulumSwingUp-v0"
PENDULUM_DISCRETE_ID = "rlcourse/PendulumSwingUpDiscrete-v0"
ACC_ID = "rlcourse/AdaptiveCruiseControl-v0"
ACC_STARTS: tuple[float, ...] = (41.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)


def single_thread() -> None:
    """One torch thread for every learner (same conditions for rlcourse and SB3)."""
    torch.set_num_threads(1)


def machine() -> dict[str, Any]:
    """The machine a result was measured on: core count, CPU model, versions."""
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import stable_baselines3

        sb3 = stable_baselines3.__version__
    except ImportError:
        sb3 = "not installed"
    return {
        "nproc": os.cpu_count(),
        "cpu": model,
        "python": platform.python_version(),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "stable_baselines3": sb3,
        "load_average_at_start": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
    }


# -- evaluation ---------------------------------------------------------------------------


class SequencePolicy:
    """A fixed action sequence as an open-loop policy (the step is counted by ``act``); the
    plants are deterministic, so replaying a recorded sequence replays its episode."""

    def __init__(self, u: np.ndarray) -> None:
        self.u, self.t = np.asarray(u, dtype=np.float64), 0

    def begin_episode(self) -> None:
        self.t = 0

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        a = self.u[min(self.t, len(self.u) - 1)]
        self.t += 1
        return np.array([a], dtype=np.float32)


def evaluation_return(policy: Any, env_id: str) -> float:
    """The deterministic evaluation return of ``policy`` (anything with ``act(obs, explore)``).

    Pendulum tasks: one episode from the hanging start. ACC: the mean over the lead starts
    41, 50, …, 100 m (one start alone says little: see docs/reference.md).
    """
    env = gym.make(env_id)
    try:
        if env_id == ACC_ID:
            options = [{"x0_lead": x0} for x0 in ACC_STARTS]
            returns = evaluate(policy, env, episodes=len(options), seed=0, reset_options=options)
        else:
            returns = evaluate(policy, env, episodes=1, seed=0)
    finally:
        env.close()
    return float(np.mean(returns))


def acc_returns(policy: Any) -> list[float]:
    """Deterministic return of ``policy`` for each lead start in ``ACC_STARTS``."""
    env = gym.make(ACC_ID)
    options = [{"x0_lead": x0} for x0 in ACC_STARTS]
    return evaluate(policy, env, episodes=len(options), seed=0, reset_options=options)


def classical_controller(env_id: str) -> Any:
    """The classical controller of a task (rlcourse.baselines), as a policy."""
    if env_id == PENDULUM_ID:
        return EnergyLQRController()
    if env_id == PENDULUM_DISCRETE_ID:
        return EnergyLQRController(torques=(-2.0, 0.0, 2.0))
    if env_id == ACC_ID:
        return AccPIController()
    raise ValueError(f"no classical controller for {env_id!r}")


def optimum_return(env_id: str) -> float | None:
    """The best return found by ``benchmarks.optimum`` (None if it has not been run)."""
    if not OPTIMUM_FILE.exists():
        return None
    data = json.loads(OPTIMUM_FILE.read_text())
    key = {PENDULUM_ID: "pendulum", PENDULUM_DISCRETE_ID: "pendulum", ACC_ID: "acc"}[env_id]
    entry = data.get(key)
    if entry is None:
        return None
    return float(entry["mean"] if key == "acc" else entry["return"])


def update_optimum_file(key: str, entry: dict[str, Any]) -> None:
    """Store one task's optimum (``"pendulum"`` or ``"acc"``) in ``results/optimum.json``."""
    data = json.loads(OPTIMUM_FILE.read_text()) if OPTIMUM_FILE.exists() else {}
    data[key] = entry
    data["machine"] = machine()
    OPTIMUM_FILE.parent.mkdir(parents=True, exist_ok=True)
    OPTIMUM_FILE.write_text(json.dumps(data, indent=1))


# -- stop rules and run records -----------------------------------------------------------


@dataclass(frozen=True)
class StopRule:
    """MATLAB's stop criterion: the mean of the last ``window`` episode rewards ≥ ``value``."""

    value: float
    window: int = 5

    def met(self, episode_rewards: Sequence[float]) -> bool:
        """True once the last ``window`` episodes average at least ``value``."""
        if len(episode_rewards) < self.window:
            return False
        return float(np.mean(episode_rewards[-self.window :])) >= self.value

    def describe(self) -> str:
        if self.window == 1:
            return f"one episode ≥ {self.value:g}"
        return f"average of {self.window} episodes ≥ {self.value:g}"


@dataclass
class RunRecord:
    """One training run: its learning curve, when it met the stop rule, its final return."""

    algo: str
    seed: int
    episode_rewards: list[float] = field(default_factory=list)
    episode_end_steps: list[int] = field(default_factory=list)
    episode_end_times: list[float] = field(default_factory=list)
    episode_end_cpu: list[float] = field(default_factory=list)
    stop_step: int | None = None
    stop_time: float | None = None
    stop_cpu: float | None = None
    total_steps: int = 0
    wall_time: float = 0.0
    cpu_time: float = 0.0
    final_return: float = float("nan")

    def record_episode(
        self, reward: float, steps: int, seconds: float, cpu: float, rule: StopRule
    ) -> bool:
        """Append one episode (its reward, and the env steps, wall and CPU seconds at its end);
        return True (and remember when) if the stop rule is now met."""
        self.episode_rewards.append(float(reward))
        self.episode_end_steps.append(int(steps))
        self.episode_end_times.append(float(seconds))
        self.episode_end_cpu.append(float(cpu))
        if self.stop_step is None and rule.met(self.episode_rewards):
            self.stop_step, self.stop_time, self.stop_cpu = int(steps), float(seconds), float(cpu)
            return True
        return False

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunRecord:
        return cls(**data)


# -- tables ---------------------------------------------------------------------------------


def _median(values: Sequence[float | None]) -> float | None:
    """Median, counting a run that never met the rule (None) as +inf."""
    if not values:
        return None
    finite = [math.inf if v is None else float(v) for v in values]
    m = statistics.median(finite)
    return None if math.isinf(m) else m


def _fmt(value: float | None, spec: str = ".0f", missing: str = "not met") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return missing
    return format(value, spec)


def results_table(
    records: Sequence[RunRecord],
    reference_algo: str,
    optimum: float | None,
    classical: float | None,
    caps: dict[str, int],
) -> str:
    """A Markdown table: per seed and median, steps/time to the stop rule, final return, gaps,
    and the ratios ``reference_algo``/SB3 of the median steps and times."""
    algos = list(dict.fromkeys(r.algo for r in records))
    lines = [
        "| algorithm | seed | env steps to stop rule | CPU time to stop rule (s) "
        "| wall time to stop rule (s) | final eval return | gap to optimum | gap to classical |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def gap(value: float, ref: float | None) -> str:
        return "n/a" if ref is None or math.isnan(value) else f"{value - ref:+.0f}"

    medians: dict[str, tuple[float | None, float | None, float | None, float]] = {}
    totals: dict[str, tuple[float, float]] = {}  # median CPU and wall s of runs that missed
    for algo in algos:
        runs = [r for r in records if r.algo == algo]
        for r in sorted(runs, key=lambda r: r.seed):
            cap = caps.get(algo, r.total_steps)
            lines.append(
                f"| {algo} | {r.seed} | {_fmt(r.stop_step, 'd', f'not met in {cap}')} "
                f"| {_fmt(r.stop_cpu, '.0f', f'> {r.cpu_time:.0f}')} "
                f"| {_fmt(r.stop_time, '.0f', f'> {r.wall_time:.0f}')} | {r.final_return:.1f} "
                f"| {gap(r.final_return, optimum)} | {gap(r.final_return, classical)} |"
            )
        if any(r.stop_step is None for r in runs):
            totals[algo] = (
                float(statistics.median(r.cpu_time for r in runs)),
                float(statistics.median(r.wall_time for r in runs)),
            )
        m_steps = _median([r.stop_step for r in runs])
        m_cpu = _median([r.stop_cpu for r in runs])
        m_time = _median([r.stop_time for r in runs])
        m_final = float(statistics.median(r.final_return for r in runs))
        medians[algo] = (m_steps, m_cpu, m_time, m_final)
        lines.append(
            f"| **{algo}** | median | {_fmt(m_steps, '.0f')} | {_fmt(m_cpu, '.0f')} "
            f"| {_fmt(m_time, '.0f')} "
            f"| {m_final:.1f} | {gap(m_final, optimum)} | {gap(m_final, classical)} |"
        )
    if reference_algo in medians:
        ref_steps, ref_cpu, ref_time, _ = medians[reference_algo]
        lines += [
            "",
            f"| ratio {reference_algo} / the others (medians) | env steps | CPU time | wall time |",
            "|---|---|---|---|",
        ]
        for algo in algos:
            if algo == reference_algo:
                continue
            steps, cpu, seconds, _ = medians[algo]
            names = (reference_algo, algo)
            lines.append(
                f"| {reference_algo} / {algo} "
                f"| {_ratio(ref_steps, steps, caps.get(algo), *names)} "
                f"| {_ratio(ref_cpu, cpu, totals.get(algo, (None, None))[0], *names)} "
                f"| {_ratio(ref_time, seconds, totals.get(algo, (None, None))[1], *names)} |"
            )
    refs = []
    if optimum is not None:
        refs.append(f"optimum (trajectory optimisation) {optimum:.1f}")
    if classical is not None:
        refs.append(f"classical controller {classical:.1f}")
    if refs:
        lines += ["", "References on the same evaluation: " + "; ".join(refs) + "."]
    return "\n".join(lines)


def _ratio(
    ours: float | None,
    theirs: float | None,
    their_spent: float | None,
    reference: str,
    other: str,
) -> str:
    """ours/theirs; when the other never met the rule, an upper bound from what it spent."""
    if ours is None:
        return f"{reference} did not meet the rule"
    if theirs is None:
        if their_spent:
            return f"< {ours / their_spent:.2f} ({other} did not meet the rule)"
        return f"{other} did not meet the rule"
    return f"{ours / theirs:.2f}"


def save_records(path: Path, task: str, records: Sequence[RunRecord], extra: dict) -> None:
    """Write the runs of a comparison (and the machine) as JSON."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"task": task, "machine": machine(), **extra, "runs": [r.to_dict() for r in records]}
    path.write_text(json.dumps(data, indent=1))


def load_records(path: Path) -> list[RunRecord]:
    """The runs stored by ``save_records`` (empty if the file does not exist)."""
    if not path.exists():
        return []
    return [RunRecord.from_dict(r) for r in json.loads(path.read_text())["runs"]]


def plot_curves(
    records: Sequence[RunRecord],
    path: Path,
    title: str,
    rule: StopRule,
    optimum: float | None,
    classical: float | None,
    ylim: tuple[float, float] | None = None,
) -> None:
    """Learning curves (episode reward against env steps, one line per run) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    algos = list(dict.fromkeys(r.algo for r in records))
    colours = dict(zip(algos, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))
    for algo in algos:
        for i, r in enumerate(sorted((r for r in records if r.algo == algo), key=lambda r: r.seed)):
            ax.plot(
                r.episode_end_steps,
                r.episode_rewards,
                color=colours[algo],
                lw=1.0,
                alpha=0.8,
                label=algo if i == 0 else None,
            )
            if r.stop_step is not None:
                ax.axvline(r.stop_step, color=colours[algo], lw=0.6, ls=":")
    ax.axhline(rule.value, color="k", ls="--", lw=1, label=f"stop rule: {rule.describe()}")
    if optimum is not None:
        ax.axhline(optimum, color="tab:green", lw=1, label=f"optimum {optimum:.0f}")
    if classical is not None:
        ax.axhline(classical, color="tab:gray", lw=1, label=f"classical {classical:.0f}")
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("training episode reward")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
