"""The swing-up findings in benchmarks/RESULTS.md ("how close to −680.2?") against the files
their commands wrote: every number the paragraph quotes is recomputed here from
``benchmarks/results``, so a rerun that changes one makes this fail until the prose follows."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"


def _load(name: str) -> dict:
    return json.loads((RESULTS / name).read_text())


def _section() -> str:
    text = (ROOT / "benchmarks" / "RESULTS.md").read_text().replace("\u2212", "-")
    start = text.index("- **Swing-up: how close to -680.2?**")
    end = text.index("\n- **", start + 1)
    return " ".join(text[start:end].split())  # one line: the wrapping may fall anywhere


def _runs(name: str) -> dict[str, list[dict]]:
    by_algo: dict[str, list[dict]] = {}
    for run in _load(name)["runs"]:
        by_algo.setdefault(run["algo"], []).append(run)
    return by_algo


def _median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def _plateau(algo: str, seed: int, gamma: float = 0.99) -> dict:
    runs = _load("swingup-plateau.json")["runs"]
    (run,) = [r for r in runs if (r["algo"], r["seed"], r["gamma"]) == (algo, seed, gamma)]
    return run


def _discounted(gamma: str) -> dict:
    return _load("optimum.json")["pendulum_discounted"][gamma]


DDPG = "pendulum-ddpg-variants.json"
DQN = "pendulum-dqn-variants.json"
QUOTES = {
    "DDPG preset, final": lambda: _median(_runs(DDPG)["rlcourse DDPG"], "final_return"),
    "DQN preset, final": lambda: _median(_runs(DQN)["rlcourse DQN"], "final_return"),
    "DDPG, critic step": lambda: _median(
        _runs(DDPG)["rlcourse DDPG, critic step 3e-3"], "final_return"
    ),
    "DDPG, τ = 0.01": lambda: _median(_runs(DDPG)["rlcourse DDPG, τ = 0.01"], "final_return"),
    "DQN, τ = 0.005": lambda: _median(_runs(DQN)["rlcourse DQN, τ = 0.005"], "final_return"),
    "best single run": lambda: max(
        r["final_return"] for f in (DDPG, DQN) for runs in _runs(f).values() for r in runs
    ),
    "DDPG plateau best 0": lambda: _plateau("ddpg", 0)["best"],
    "DDPG plateau best 1": lambda: _plateau("ddpg", 1)["best"],
    "DDPG plateau 0": lambda: _plateau("ddpg", 0)["plateau"],
    "DDPG plateau 1": lambda: _plateau("ddpg", 1)["plateau"],
    "DQN plateau best 0": lambda: _plateau("dqn", 0)["best"],
    "DQN plateau best 1": lambda: _plateau("dqn", 1)["best"],
    "DQN plateau 0": lambda: _plateau("dqn", 0)["plateau"],
    "DQN plateau 1": lambda: _plateau("dqn", 1)["plateau"],
    "γ 0.99 optimum": lambda: _discounted("0.99")["optimum_discounted"],
    "γ 0.99 found": lambda: _discounted("0.99")["found_discounted"],
    "γ 0.99 found, undiscounted": lambda: _discounted("0.99")["found_return"],
    "γ 0.995 optimum": lambda: _discounted("0.995")["optimum_discounted"],
    "γ 0.995 found": lambda: _discounted("0.995")["found_discounted"],
    "γ 0.995 found, undiscounted": lambda: _discounted("0.995")["found_return"],
    "γ 0.998 optimum": lambda: _discounted("0.998")["optimum_discounted"],
    "γ 0.998 found": lambda: _discounted("0.998")["found_discounted"],
    "γ 0.998 found, undiscounted": lambda: _discounted("0.998")["found_return"],
    "DDPG γ 0.998 plateau": lambda: _plateau("ddpg", 0, 0.998)["plateau"],
    "DDPG γ 0.998 best": lambda: _plateau("ddpg", 0, 0.998)["best"],
    "γ 0.99 difference": lambda: (
        _discounted("0.99")["optimum_discounted"] - _discounted("0.99")["found_discounted"]
    ),
    "γ 0.995 difference": lambda: (
        _discounted("0.995")["optimum_discounted"] - _discounted("0.995")["found_discounted"]
    ),
}


@pytest.mark.parametrize("label", list(QUOTES))
def test_the_paragraph_quotes_its_artefact(label):
    value = f"{QUOTES[label]():.1f}"
    assert value in _section(), f"RESULTS.md's swing-up paragraph should quote {value} ({label})"


def test_the_step_counts_are_the_runs():
    section = _section()
    ddpg, dqn = _runs(DDPG), _runs(DQN)
    for runs in (ddpg["rlcourse DDPG"], dqn["rlcourse DQN"], ddpg["rlcourse DDPG, τ = 0.01"]):
        steps = f"{_median(runs, 'stop_step'):,.0f}".replace(",", " ")
        assert steps in section, steps
    assert len([r for f in (DDPG, DQN) for v in _runs(f).values() for r in v]) == 39
    assert "Of the 39 runs, none reached -694" in section
    assert all(r["final_return"] < -694 for f in (DDPG, DQN) for v in _runs(f).values() for r in v)


def test_no_plateau_came_within_two_percent():
    runs = _load("swingup-plateau.json")["runs"]
    assert {(r["algo"], r["seed"]) for r in runs} >= {
        ("ddpg", 0),
        ("ddpg", 1),
        ("dqn", 0),
        ("dqn", 1),
    }
    assert all(max(r["greedy_returns"]) < -680.2 * 1.02 for r in runs)


def test_the_optimum_is_also_best_discounted():
    for gamma in ("0.99", "0.995", "0.998"):
        entry = _discounted(gamma)
        assert entry["optimum_discounted"] > entry["found_discounted"]
        assert entry["optimum_return"] == pytest.approx(_load("optimum.json")["pendulum"]["return"])


def test_the_sac_rerun_on_the_same_machine():
    runs = _runs("amd-epyc/pendulum-ddpg.json")
    assert (
        {r["seed"] for r in runs["rlcourse DDPG"]}
        == {r["seed"] for r in runs["SB3 SAC"]}
        == {0, 1, 2}
    )
    # a run that never met the rule counts as +inf, as in benchmarks.common.results_table
    cpu = {a: statistics.median(r["stop_cpu"] or float("inf") for r in v) for a, v in runs.items()}
    steps = {
        a: statistics.median(r["stop_step"] or float("inf") for r in v) for a, v in runs.items()
    }
    section = _section()
    assert f"median of {cpu['SB3 SAC']:.0f} CPU s" in section
    assert (
        f"DDPG {cpu['rlcourse DDPG']:.0f}, **ratio {cpu['rlcourse DDPG'] / cpu['SB3 SAC']:.2f}**"
        in section
    )
    assert f"steps ratio {steps['rlcourse DDPG'] / steps['SB3 SAC']:.2f}" in section
    machine = _load("amd-epyc/pendulum-ddpg.json")["machine"]["cpu"]
    assert machine == "AMD EPYC" and machine in section


def test_the_dqn_preset_runs_lie_in_the_quoted_range():
    finals = [r["final_return"] for r in _runs(DQN)["rlcourse DQN"]]
    assert "stopped between -856 and -874" in _section()
    assert all(-874 <= f <= -856 for f in finals), finals
