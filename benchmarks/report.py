"""Write the measured tables into ``benchmarks/RESULTS.md`` (between its GENERATED markers).

Every number comes from the JSON files the benchmark commands wrote under
``benchmarks/results/``; the notes around the markers are written by hand.
Run: ``python -m benchmarks.report``.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np

from benchmarks.common import (
    ACC_ID,
    ACC_STARTS,
    OPTIMUM_FILE,
    PENDULUM_DISCRETE_ID,
    PENDULUM_ID,
    RESULTS_DIR,
    classical_controller,
    evaluation_return,
    load_records,
    optimum_return,
    results_table,
)
from benchmarks.sb3_compare import COMPARISONS
from rlcourse.baselines import AccPIController
from rlcourse.training import evaluate

RESULTS_MD = Path(__file__).resolve().parent / "RESULTS.md"
BEGIN, END = "<!-- BEGIN GENERATED -->", "<!-- END GENERATED -->"
# keys of results/optimum.json written by policy_search_acc and policy_gradient_acc
FEEDBACK_LAWS = {
    "acc_policy_search": "best feedback law of [e, ∫e, v_ego] found by direct search",
    "acc_policy_gradient": "the same, improved by policy gradients through the car model",
    "acc_policy_search_radar": "best feedback law of the radar observation, direct search",
    "acc_policy_gradient_radar": "the same, improved by policy gradients through the car model",
}


def _machine_lines() -> list[str]:
    seen = []
    for path in sorted(RESULTS_DIR.glob("*.json")):
        machine = json.loads(path.read_text()).get("machine")
        if machine:
            seen.append((path.name, machine))
    if not seen:
        return ["No results yet."]
    m = seen[0][1]
    threads = sorted({mm["torch_threads"] for n, mm in seen if n != OPTIMUM_FILE.name})
    by_cpu: dict[str, list[str]] = {}
    for name, mm in seen:
        by_cpu.setdefault(mm["cpu"], []).append(name)
    cpus = (
        m["cpu"]
        if len(by_cpu) == 1
        else "; ".join(f"{cpu} ({', '.join(names)})" for cpu, names in by_cpu.items())
    )
    lines = [
        f"- CPU: {cpus}, `nproc` = {m['nproc']}; Python {m['python']}, torch {m['torch']}, "
        f"Stable-Baselines3 {m['stable_baselines3']}; torch threads in the learning runs: "
        f"{', '.join(map(str, threads))}.",
        "- The machine was shared with up to 8 engineers' jobs (1-minute load average 4–10 on "
        "2 cores during the runs; the learning runs were started with `nice -n 15`). CPU time "
        "of the process is the fair clock here; wall times are inflated and vary with the load.",
    ]
    loads = ", ".join(f"{n}: {mm.get('load_average_at_start'):.1f}" for n, mm in seen)
    lines.append(f"- 1-minute load average when each results file was last written: {loads}.")
    return lines


def _optimum_lines() -> list[str]:
    if not OPTIMUM_FILE.exists():
        return [
            "Not computed yet: run `python -m benchmarks.optimum_pendulum` and "
            "`python -m benchmarks.optimum_acc`."
        ]
    data = json.loads(OPTIMUM_FILE.read_text())
    lines = []
    pendulum = data.get("pendulum")
    if pendulum:
        env = gym.make(PENDULUM_ID)
        nothing = evaluate(_Zero(), env, episodes=1)[0]
        classical = evaluation_return(classical_controller(PENDULUM_ID), PENDULUM_ID)
        discrete = evaluation_return(
            classical_controller(PENDULUM_DISCRETE_ID), PENDULUM_DISCRETE_ID
        )
        lines += [
            "### Pendulum swing-up (from hanging, 400 steps)",
            "",
            "| policy | return |",
            "|---|---|",
            f"| optimum found (`{pendulum['command'].strip()}`) | {pendulum['return']:.2f} |",
            f"| energy shaping + LQR (`EnergyLQRController`) | {classical:.2f} |",
            f"| energy shaping + LQR on the discrete env (torques −2, 0, 2) | {discrete:.2f} |",
            f"| doing nothing | {nothing:.2f} |",
            "",
            f"The optimum's trajectory is upright within 0.1 rad after "
            f"{pendulum['upright_time_s']:.2f} s, max |θ̇| {pendulum['max_speed']:.2f} rad/s "
            f"(found in {pendulum['seconds']:.0f} s).",
            "",
        ]
    acc = data.get("acc")
    if acc:
        by_start = {r["x0_lead"]: r for r in acc["starts"]}
        pi = evaluate(
            AccPIController(),
            gym.make(ACC_ID),
            episodes=len(ACC_STARTS),
            reset_options=[{"x0_lead": x} for x in ACC_STARTS],
        )
        header = " | ".join(f"{x:.0f}" for x in ACC_STARTS)
        best = [by_start.get(x, {}).get("return", float("nan")) for x in ACC_STARTS]
        lines += [
            "### Adaptive cruise control (600 steps, per lead start x0_lead in m)",
            "",
            f"| policy | {header} | mean |",
            "|---|" + "---|" * (len(ACC_STARTS) + 1),
            "| best found here (`"
            + "`; `".join(sorted({r["command"] for r in acc["starts"]}))
            + "`) | "
            + " | ".join(f"{b:+.1f}" for b in best)
            + f" | {np.nanmean(best):+.1f} |",
            "| PI on e, kp 0.45 (`AccPIController`) | "
            + " | ".join(f"{p:+.1f}" for p in pi)
            + f" | {np.mean(pi):+.1f} |",
        ]
        laws = [(FEEDBACK_LAWS[key], data[key]) for key in FEEDBACK_LAWS if key in data]
        for label, law in laws:
            lines.append(
                f"| {label} (`{law['command']}`) | "
                + " | ".join(f"{r:+.1f}" for r in law["returns"])
                + f" | {law['mean']:+.1f} |"
            )
        intruding = [(label, law) for label, law in laws if "time_inside_s" in law]
        if intruding:
            lines += [
                "",
                "Time inside the safe distance (s) / deepest intrusion (m) of each feedback law "
                "(the reward does not ask for the distance):",
                "",
                f"| policy | {header} |",
                "|---|" + "---|" * len(ACC_STARTS),
            ]
            for label, law in intruding:
                lines.append(
                    f"| {label} | "
                    + " | ".join(
                        f"{t:.1f} / {d:.1f}"
                        for t, d in zip(law["time_inside_s"], law["max_intrusion_m"], strict=True)
                    )
                    + " |"
                )
        lines.append("")
    return lines


def _acc_agent_lines() -> list[str]:
    """The shipped ACC agents beside the best feedback laws: on held-out starts
    (``acc_heldout``), and with other learners (``experiment_acc_learners``)."""
    lines: list[str] = []
    heldout = RESULTS_DIR / "acc-heldout.json"
    if heldout.exists():
        data = json.loads(heldout.read_text())
        lines += [
            f"### Held-out starts (`{data['command']}`)",
            "",
            "Mean return over each set of lead starts: the best feedback law of the observation "
            "(chosen on the judged starts) and the shipped agent (trained on random ones).",
            "",
            "| observation | starts | best feedback law | shipped agent | gap |",
            "|---|---|---|---|---|",
        ]
        for observation, means in data["means"].items():
            for name, starts in data["starts"].items():
                law, agent = means["law"][name], means["agent"][name]
                lines.append(
                    f"| {observation} | {name} ({len(starts)}) | {law:+.1f} | {agent:+.1f} "
                    f"| {law - agent:.1f} |"
                )
        lines += [
            "",
            "Where the return goes, per episode over the judged starts "
            "(r = −(0.1·e² + u²) + M summed term by term):",
            "",
            "| observation | policy | steps with the bonus (of 600) | Σ 0.1·e² | Σ u² |",
            "|---|---|---|---|---|",
        ]
        for observation, means in data["means"].items():
            for who, label in (("law", "best feedback law"), ("agent", "shipped agent")):
                parts = means[who]["parts"]
                lines.append(
                    f"| {observation} | {label} | {parts['bonus_steps']:.1f} "
                    f"| {parts['error_cost']:.1f} | {parts['effort_cost']:.1f} |"
                )
        lines.append("")
    learners = RESULTS_DIR / "acc-learners.json"
    if learners.exists():
        runs = json.loads(learners.read_text())["runs"]
        preset = {
            (r["observation"], r["seed"]): r["mean"] for r in runs if r["variant"] == "preset"
        }
        lines += [
            "### Other learners (`python -m benchmarks.experiment_acc_learners`)",
            "",
            "Mean return over the seven judged starts; each variant changes one thing in the "
            "shipped task's training (150 episodes, keep-best), against the preset on the same "
            "seed.",
            "",
            "| observation | variant | seed | mean | against the preset | CPU s |",
            "|---|---|---|---|---|---|",
        ]
        sources = sorted({r["source"] for r in runs if "source" in r})
        for r in sorted(runs, key=lambda r: (r["observation"], r["seed"])):
            base = preset.get((r["observation"], r["seed"]))
            change = "" if base is None or r["variant"] == "preset" else f"{r['mean'] - base:+.1f}"
            mark = " " + "†" * (sources.index(r["source"]) + 1) if "source" in r else ""
            lines.append(
                f"| {r['observation']} | {r['variant']}{mark} | {r['seed']} | {r['mean']:+.1f} "
                f"| {change} | {r['cpu_seconds']:.0f} |"
            )
        lines += ["", *(f"{'†' * (i + 1)} {text}." for i, text in enumerate(sources)), ""]
    return lines


class _Zero:
    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        return np.zeros(1, dtype=np.float32)


def _comparison_lines() -> list[str]:
    lines = []
    for task, comparison in COMPARISONS.items():
        path = RESULTS_DIR / f"{task}.json"
        records = load_records(path)
        lines += [f"### {task}: {comparison.env_id}", ""]
        if not records:
            lines += ["Not run yet.", ""]
            continue
        order = {learner.name: i for i, learner in enumerate(comparison.learners)}
        records.sort(key=lambda r: (order.get(r.algo, 99), r.seed))
        caps = {learner.name: learner.cap for learner in comparison.learners}
        classical = evaluation_return(classical_controller(comparison.env_id), comparison.env_id)
        lines += [
            f"Stop rule: {comparison.rule.describe()}. Command: "
            f"`nice -n 15 python -m benchmarks.sb3_compare {task}`. Step caps: "
            + ", ".join(f"{name} {cap}" for name, cap in caps.items())
            + ".",
            "",
            results_table(
                records,
                comparison.learners[0].name,
                optimum_return(comparison.env_id),
                classical,
                caps,
            ),
            "",
            f"![{task} learning curves](results/{task}.png)",
            "",
        ]
    return lines


def main() -> int:
    body = [
        "## Machine",
        "",
        *_machine_lines(),
        "",
        "## Optimum and classical controllers",
        "",
        *_optimum_lines(),
        "## ACC agents and the best feedback laws",
        "",
        *_acc_agent_lines(),
        "## Learning: rlcourse against Stable-Baselines3",
        "",
        *_comparison_lines(),
    ]
    generated = BEGIN + "\n" + "\n".join(body) + "\n" + END
    text = (
        RESULTS_MD.read_text()
        if RESULTS_MD.exists()
        else f"# Benchmark results\n\n{BEGIN}\n{END}\n"
    )
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    RESULTS_MD.write_text(head + generated + tail)
    print(f"wrote {RESULTS_MD}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
