"""Partial credit for a mistake the check names, declared in the official notebook."""

from __future__ import annotations

import copy
from pathlib import Path

import nbformat
import pytest
from lms_fixtures import course_with_question, student
from test_build_course import FAKE, _demo_cells, _write
from test_grading import GOOD_EG, WRONG_EG, WRONG_QR, grade, read_rows

from rlcourse.grading import build
from rlcourse.grading.build import BuildError
from rlcourse.grading.partial import partial_points, read_partial
from rlcourse.grading.restore import official_notebook
from rlcourse.grading.types import ExerciseGrade

NB = "01_concepts"
MISTAKE = "uses u instead of u²"  # what check_quadratic_reward names for WRONG_QR


def _course(partial: dict) -> nbformat.NotebookNode:
    nb = copy.deepcopy(course_with_question())
    for cell in nb.cells:
        rl = cell.metadata.get("rlcourse", {})
        if rl.get("role") == "check" and rl.get("exercise") == "quadratic_reward":
            rl["partial"] = partial
    return nb


def test_declarations_are_checked() -> None:
    assert read_partial(None, 3, "x") == {}
    assert read_partial({" off by one ": 1}, 3, "x") == {"off by one": 1.0}
    for bad in ({"a": 3}, {"a": 0}, {"a": True}, {"a": "1"}, {"": 1}, {}, ["a"]):
        with pytest.raises(ValueError, match="x:"):
            read_partial(bad, 3, "x")


def test_points_for_a_named_mistake_only() -> None:
    table = {"bootstraps from a terminal state": 1.0, "terminal": 0.5}
    first = "Exercise 2.3 dqn_targets: Bootstraps from a terminal state\n  input ..."
    assert partial_points(table, "fail", first) == (1.0, "bootstraps from a terminal state")
    assert partial_points(table, "fail", "Exercise 2.3 dqn_targets: wrong value") == (0.0, "")
    assert partial_points(table, "error", first) == (0.0, "")  # only a fail the check measured
    assert partial_points({}, "fail", first) == (0.0, "")
    # the mistake must be on the first line, not in an echoed input further down
    assert partial_points(table, "fail", "Exercise 2.3: wrong value\nhint terminal") == (0.0, "")
    graded = ExerciseGrade("dqn_targets", "2.2", 3.0, "fail", earned=1.0)
    assert graded.points == 1.0
    assert ExerciseGrade("dqn_targets", "2.2", 3.0, "pass").points == 3.0
    assert ExerciseGrade("dqn_targets", "2.2", 3.0, "fail").points == 0.0  # the default


def test_official_notebook_and_build_carry_the_declaration(tmp_path: Path) -> None:
    official = official_notebook(_course({MISTAKE: 1}), NB)
    assert {ex.name: ex.partial for ex in official.exercises} == {
        "quadratic_reward": {MISTAKE: 1.0},
        "epsilon_greedy": {},
    }
    with pytest.raises(ValueError, match="less than the exercise's 2 points"):
        official_notebook(_course({MISTAKE: 2}), NB)
    cells = _demo_cells()
    cells[6].metadata["rlcourse"] = {"partial": {"halves the wrong way": 1}}
    _write(tmp_path / "solutions", cells)
    (path,) = build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
    check = nbformat.read(path, as_version=4).cells[6]
    assert check.metadata["rlcourse"]["partial"] == {"halves the wrong way": 1.0}
    cells[6].metadata["rlcourse"] = {"partial": {"halves the wrong way": 5}}
    _write(tmp_path / "solutions", cells)
    with pytest.raises(BuildError, match="less than the exercise's 2 points"):
        build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)


def test_grade_gives_partial_credit_and_keeps_the_status(tmp_path: Path) -> None:
    course = tmp_path / "course"
    course.mkdir()
    nbformat.write(_course({MISTAKE: 1}), course / f"{NB}.ipynb")
    root = tmp_path / "submissions"
    (root / "uses_u").mkdir(parents=True)
    (root / "uses_u" / f"{NB}.ipynb").write_bytes(student(WRONG_QR, GOOD_EG))
    (root / "both_wrong").mkdir()
    (root / "both_wrong" / f"{NB}.ipynb").write_bytes(student(WRONG_QR, WRONG_EG))
    out = tmp_path / "grades.csv"
    result = grade(root, course, out, "--jobs", "1")
    assert result.returncode == 0, result.stderr[-3000:]
    rows = {r["student"]: r for r in read_rows(out)}
    assert rows["uses_u"]["1.2 quadratic_reward"] == "fail"  # the status stays a fail
    assert (rows["uses_u"]["points"], rows["uses_u"]["max_points"]) == ("4", "5")
    assert f"partial credit 1/2 for '{MISTAKE}'" in rows["uses_u"]["reasons"]
    assert rows["both_wrong"]["points"] == "1"
