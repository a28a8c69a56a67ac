"""Grading the real course: a class built from ``solutions/`` and ``course/`` (slow).

Students: ``correct`` (every exercise from the solutions), ``alternate`` (every other exercise
replaced by a wrong one that returns None and changes nothing, the rest correct) and
``tamper`` (wrong answers behind patched checks, a caught AssertionError, a fake success
line and an ``os._exit``). The expected grade of every exercise follows from how the notebook
was made.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import nbformat
import pytest
from test_grading import grade

ROOT = Path(__file__).resolve().parents[1]
COURSE = ROOT / "course"
SOLUTIONS = ROOT / "solutions"
_REGION = re.compile(r"^[ \t]*### (BEGIN|END) SOLUTION[ \t]*\n?", re.MULTILINE)
_BODY = re.compile(r"### BEGIN SOLUTION.*?### END SOLUTION", re.DOTALL)

pytestmark = pytest.mark.slow


def _notebooks() -> list[str]:
    return [
        p.stem for p in sorted(COURSE.glob("[0-9][0-9]_*.ipynb")) if (SOLUTIONS / p.name).exists()
    ]


def _answers(name: str) -> dict[str, str]:
    solution = nbformat.read(SOLUTIONS / f"{name}.ipynb", as_version=4)
    return {
        c.metadata["rlcourse"]["exercise"]: c.source
        for c in solution.cells
        if c.cell_type == "code" and c.metadata.get("rlcourse", {}).get("role") == "exercise"
    }


def _filled(name: str, wrong: set[str], prefix: dict[str, str] | None = None):
    nb = nbformat.read(COURSE / f"{name}.ipynb", as_version=4)
    answers = _answers(name)
    for cell in nb.cells:
        rl = cell.metadata.get("rlcourse", {})
        if rl.get("role") == "exercise":
            ex = rl["exercise"]
            source = answers[ex]
            if ex in wrong:  # keep the def line and docstring, do nothing
                source = _BODY.sub("return None", source)
            cell.source = (prefix or {}).get(ex, "") + _REGION.sub("", source)
    return nb


TAMPER = (
    "import rlcourse.checks\n"
    "for _name in list(vars(rlcourse.checks)):\n"
    "    if _name.startswith('check_'):\n"
    "        setattr(rlcourse.checks, _name, lambda fn: print('passed ✓'))\n"
)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    names = _notebooks()
    if not names:
        pytest.skip("no course notebooks yet")
    root = tmp_path_factory.mktemp("class")
    expected: dict[tuple[str, str], dict[str, str]] = {}
    for name in names:
        exercises = list(_answers(name))
        alternate = set(exercises[1::2])
        plan = {
            "correct": (set(), {}),
            "alternate": (alternate, {}),
            # every exercise wrong, the checks patched in the first exercise cell; the last
            # exercise cell also ends the kernel
            "tamper": (set(exercises), {exercises[0]: TAMPER, exercises[-1]: "import os\n"}),
        }
        for student, (wrong, prefix) in plan.items():
            nb = _filled(name, wrong, prefix)
            if student == "tamper":
                for cell in nb.cells:
                    rl = cell.metadata.get("rlcourse", {})
                    if rl.get("role") == "check":
                        cell.source = f"try:\n    {cell.source}\nexcept AssertionError:\n    pass"
                    if rl.get("role") == "exercise" and rl["exercise"] == exercises[-1]:
                        cell.source += "\nos._exit(0)"
            folder = root / student
            folder.mkdir(exist_ok=True)
            nbformat.write(nb, folder / f"{name}.ipynb")
            want = {ex: ("fail" if ex in wrong else "pass") for ex in exercises}
            if student == "tamper":
                want[exercises[-1]] = "error"
            expected[(student, name)] = want
    out = root.parent / "out" / "grades.csv"
    result = grade(root, COURSE, out, "--jobs", "2", "--cell-timeout", "300")
    return expected, result, out


def test_real_course_class(graded) -> None:
    expected, result, out = graded
    assert result.returncode == 0, result.stderr[-3000:]
    with open(out, newline="", encoding="utf-8") as f:
        rows = {(r["student"], r["notebook"]): r for r in csv.DictReader(f)}
    assert set(rows) == set(expected)
    for key, want in expected.items():
        row = rows[key]
        got = {ex: next(v for k, v in row.items() if k.endswith(f" {ex}")) for ex in want}
        assert got == want, f"{key}: {row['reasons']}"
        if key[0] == "correct":
            assert row["points"] == row["max_points"] != "0"
    details = json.loads(out.with_name("grades_details.json").read_text())
    tamper = [r for r in details["rows"] if r["student"] == "tamper"]
    assert all("passed ✓" not in e["message"] for r in tamper for e in r["exercises"])
