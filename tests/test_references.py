"""The course's reference values come from the repository's own artefacts, and what the prose
says of them is true.

- ``rlcourse.references`` agrees with ``benchmarks/results/optimum.json``, the file the
  benchmark commands write, and the tasks draw those values;
- every number the notebooks' markdown or ``docs/reference.md`` quotes from a run or an artefact
  matches it; the notebooks quote no full-budget run that a rerun could make false;
- nothing in the repository cites a file outside it.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import nbformat
import numpy as np
import pytest

from rlcourse import pretrained, references, tasks

ROOT = Path(__file__).resolve().parents[1]
OPTIMUM = json.loads((ROOT / "benchmarks" / "results" / "optimum.json").read_text())
NOTEBOOKS = ("01_concepts", "02_dqn", "03_ddpg", "04_pendulum", "05_acc")


def _plain(text: str) -> str:
    """Unicode minus as ASCII, so "−680.2" and "-680.2" compare equal."""
    return text.replace("\u2212", "-")


def _notebook(name: str):
    return nbformat.read(ROOT / "solutions" / f"{name}.ipynb", as_version=4)


def _markdown(name: str) -> str:
    return _plain("\n".join(c.source for c in _notebook(name).cells if c.cell_type == "markdown"))


def _printed(name: str, pattern: str) -> float:
    """The number that ``pattern``'s group captures in the notebook's committed stdout; nbval
    compares those outputs verbatim (the cells are not NBVAL_IGNORE_OUTPUT), so they are what
    the code computes."""
    for cell in _notebook(name).cells:
        if cell.cell_type != "code" or "NBVAL_IGNORE_OUTPUT" in cell.source:
            continue
        text = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")
        match = re.search(pattern, text)
        if match:
            return float(match.group(1))
    raise AssertionError(f"{name}: no compared output matches {pattern!r}")


# --- the constants and their artefact --------------------------------------------------------


def test_pendulum_best_known_is_the_benchmark_optimum():
    entry = OPTIMUM["pendulum"]
    assert references.PENDULUM_BEST_KNOWN == round(entry["return"], 1)
    assert entry["command"].startswith("python -m benchmarks.optimum_pendulum")
    assert len(entry["actions"]) == 400 and np.max(np.abs(entry["actions"])) <= 2.0


def test_pendulum_discounted_values_are_the_benchmark_runs():
    runs = OPTIMUM["pendulum_discounted"]
    assert set(references.PENDULUM_DISCOUNTED) == {float(g) for g in runs}
    for gamma, values in references.PENDULUM_DISCOUNTED.items():
        entry = runs[str(gamma)]
        assert entry["command"] == f"python -m benchmarks.optimum_pendulum --gamma {gamma}"
        assert values == {
            "best_known": round(entry["optimum_discounted"], 1),
            "best_for_gamma": round(entry["found_discounted"], 1),
            "best_for_gamma_return": round(entry["found_return"], 1),
        }
        assert round(entry["optimum_return"], 1) == references.PENDULUM_BEST_KNOWN


def test_acc_best_known_are_the_benchmark_optima():
    starts = {s["x0_lead"]: s for s in OPTIMUM["acc"]["starts"]}
    assert tuple(references.ACC_BEST_KNOWN) == tasks.ACC_LEAD_STARTS == tuple(starts)
    for x0, value in references.ACC_BEST_KNOWN.items():
        assert value == round(starts[x0]["return"], 1), x0
    assert references.ACC_BEST_KNOWN_MEAN == round(OPTIMUM["acc"]["mean"], 1)
    assert references.ACC_BEST_KNOWN_MEAN == round(
        np.mean(list(references.ACC_BEST_KNOWN.values())), 1
    )
    assert references.ACC_POLICY_SEARCH_MEAN == round(OPTIMUM["acc_policy_search"]["mean"], 1)


@pytest.mark.parametrize("observation", ["matlab", "radar"])
def test_best_feedback_laws_are_the_benchmarks_and_beat_the_search(observation):
    suffix = "" if observation == "matlab" else "_radar"
    gradient, search = (
        OPTIMUM[f"acc_policy_gradient{suffix}"],
        OPTIMUM[f"acc_policy_search{suffix}"],
    )
    assert references.ACC_BEST_FEEDBACK_LAW[observation] == round(gradient["mean"], 1)
    assert gradient["mean"] == pytest.approx(np.mean(gradient["returns"]))
    assert gradient["mean"] >= search["mean"]  # it starts from the search's best and keeps the best
    assert gradient["mean"] < references.ACC_BEST_KNOWN_MEAN  # a policy cannot beat the planner
    for law in (gradient, search):
        assert law["command"].startswith("python -m benchmarks.policy_")
        assert f"--observation {observation}" in law["command"]
        assert len(law["returns"]) == len(law["time_inside_s"]) == len(tasks.ACC_LEAD_STARTS)


def test_tasks_draw_the_best_known_returns():
    for name in ("pendulum-dqn", "pendulum-ddpg"):
        assert tasks.get(name).optimum == references.PENDULUM_BEST_KNOWN
    assert tasks.get("acc-ddpg").optimum == references.ACC_BEST_KNOWN_MEAN


# --- what the prose quotes -------------------------------------------------------------------

# (notebook, text quoted in its markdown, where the value comes from)
QUOTES = [
    ("03_ddpg", f"{references.PENDULUM_BEST_KNOWN:.1f}", references.PENDULUM_BEST_KNOWN),
    ("04_pendulum", f"{references.PENDULUM_BEST_KNOWN:.1f}", references.PENDULUM_BEST_KNOWN),
    ("04_pendulum", "-3947.8", lambda: _printed("04_pendulum", r"doing nothing: +return +(\S+)")),
    (
        "04_pendulum",
        "-734.5",
        lambda: _printed("04_pendulum", r"energy shaping \+ LQR: return (\S+)"),
    ),
    ("05_acc", "+18.0", references.ACC_POLICY_SEARCH_MEAN),
    ("05_acc", "+336.7", lambda: OPTIMUM["acc_policy_search"]["returns"][0]),  # 41 m
    ("05_acc", "-30.3", lambda: OPTIMUM["acc_policy_search"]["returns"][4]),  # 80 m
    ("05_acc", "+212", lambda: _printed("05_acc", r"initial error 10\.0 m/s .*? (\S+)\n")),
    ("05_acc", "+479", lambda: _printed("05_acc", r"initial error  5\.0 m/s .*? (\S+)\n")),
]


@pytest.mark.parametrize(
    ("name", "quoted", "source"), QUOTES, ids=[f"{q[0]}:{q[1]}" for q in QUOTES]
)
def test_notebook_prose_quotes_its_sources(name, quoted, source):
    value = source() if callable(source) else source
    assert quoted in _markdown(name), f"{name}: the markdown no longer quotes {quoted}"
    decimals = len(quoted.partition(".")[2])
    assert float(quoted) == pytest.approx(round(value, decimals), abs=1e-9), (name, quoted, value)


def test_prose_on_reaching_260_matches_the_best_found():
    # 05, section 7 and docs/reference.md: the best found sequences reach 260 only from 41 m
    assert [x for x, v in references.ACC_BEST_KNOWN.items() if v >= 260.0] == [41.0]
    assert "reach 260 only from\n41 m" in _markdown("05_acc")


STALE = (
    "-708",  # an old, worse estimate of the swing-up's best return
    "in our full-budget run",
    "in our run",
)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_prose_quotes_no_full_budget_run(name):
    text = _markdown(name).lower()
    for phrase in STALE:
        assert phrase not in text, f"{name}: the markdown says {phrase!r}"


def test_reference_page_quotes_the_constants():
    page = _plain((ROOT / "docs" / "reference.md").read_text())
    assert f"**{references.PENDULUM_BEST_KNOWN:.1f}**" in page
    acc_row = " | ".join(f"{v:+.1f}" for v in references.ACC_BEST_KNOWN.values())
    assert f"| {acc_row} | **{references.ACC_BEST_KNOWN_MEAN:+.1f}** |" in page
    search = " | ".join(f"{v:+.1f}" for v in OPTIMUM["acc_policy_search"]["returns"])
    assert f"| {search} | **{references.ACC_POLICY_SEARCH_MEAN:+.1f}** |" in page
    for pattern in (r"doing nothing: +return +(\S+)", r"energy shaping \+ LQR: return (\S+)"):
        assert f"| {_printed('04_pendulum', pattern):.1f} |" in page, pattern


# --- the course stands alone ------------------------------------------------------------------

# the course's own design notes, not shipped: split so that this file does not cite them itself
OUTSIDE = tuple(
    "".join(parts)
    for parts in (
        ("bounds", ".md"),
        ("matlab-", "reference"),
        ("DESIGN", ".md"),
        ("STYLE", ".md"),
        ("exercises", ".md"),
        ("/work/", "shared"),
        ("course ", "spec"),
    )
)


def test_nothing_cites_a_file_outside_the_repository():
    tracked = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    if tracked.returncode != 0:  # not a git checkout (an sdist): read the folders instead
        files = [p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*") if p.is_file()]
    else:
        files = tracked.stdout.split()
    suffixes = (".py", ".md", ".ipynb", ".txt", ".toml", ".json", ".cfg", ".yml", ".yaml")
    found = []
    for name in files:
        if not name.endswith(suffixes) or name.startswith(".git/"):
            continue
        text = (ROOT / name).read_text(errors="replace")
        found += [f"{name}: {word}" for word in OUTSIDE if word in text]
    assert not found, "cites a file that is not in the repository:\n" + "\n".join(found)


# (text the README's ACC summary quotes, where the value comes from)
README_QUOTES = [
    ("+30.3", lambda: references.ACC_BEST_FEEDBACK_LAW["matlab"]),
    ("+49.6", lambda: references.ACC_BEST_FEEDBACK_LAW["radar"]),
    ("-15.5", lambda: pretrained.manifest("acc-ddpg")["evaluation"]["return"]),
    ("-38.8", lambda: pretrained.manifest("acc-ddpg-radar")["evaluation"]["return"]),
]


@pytest.mark.parametrize(("quoted", "source"), README_QUOTES, ids=[q[0] for q in README_QUOTES])
def test_readme_quotes_its_sources(quoted, source):
    summary = _plain((ROOT / "README.md").read_text())
    summary = summary[summary.index("- **Adaptive cruise control**") :]
    assert quoted in summary.split("\n\n")[0], f"the README's ACC summary no longer quotes {quoted}"
    assert float(quoted) == pytest.approx(round(source(), 1), abs=1e-9)
