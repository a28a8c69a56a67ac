"""solutions/ carries course/'s nbgrader metadata; written-answer cells in the build."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_markdown_cell
from test_build_course import COURSE, FAKE, SOLUTIONS, _demo_cells, _write

from rlcourse.grading import build
from rlcourse.grading.build import BuildError


def _answer(**meta) -> nbformat.NotebookNode:
    return new_markdown_cell(
        "Model answer: doubling is linear.", metadata={"rlcourse": {"role": "answer", **meta}}
    )


def _with_question(tmp_path: Path, **meta) -> Path:
    cells = _demo_cells()
    cells[4:4] = [new_markdown_cell("**Question 1.3.** Why?"), _answer(**meta)]
    return _write(tmp_path / "solutions", cells)


def test_real_solutions_carry_the_nbgrader_metadata_of_course() -> None:
    for path in sorted(SOLUTIONS.glob(build.NOTEBOOK_GLOB)):
        solution = nbformat.read(path, as_version=4)
        course = nbformat.read(COURSE / path.name, as_version=4)
        got = [c.metadata.get("nbgrader") for c in solution.cells]
        assert got == [c.metadata.get("nbgrader") for c in course.cells], path.name
        assert any(g and g["solution"] for g in got) and any(g and g["grade"] for g in got)
    assert build.solutions_out_of_step(SOLUTIONS) == {}, "run `python -m rlcourse build-course`"


def test_build_writes_nbgrader_metadata_into_solutions_and_nothing_else(tmp_path: Path) -> None:
    path = _write(tmp_path / "solutions", _demo_cells())
    before = nbformat.read(path, as_version=4)
    assert build.solutions_out_of_step(tmp_path / "solutions", FAKE)
    build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
    after = nbformat.read(path, as_version=4)
    course = nbformat.read(tmp_path / "course" / path.name, as_version=4)
    for old, new, built in zip(before.cells, after.cells, course.cells, strict=True):
        assert new.metadata.get("nbgrader") == built.metadata.get("nbgrader")
        rest = {k: v for k, v in new.metadata.items() if k != "nbgrader"}
        assert rest == old.metadata and new.source == old.source
        assert new.get("outputs") == old.get("outputs")
    assert build.solutions_out_of_step(tmp_path / "solutions", FAKE) == {}
    # a stale nbgrader label on a cell that is not graded any more is removed
    raw = json.loads(path.read_text())
    raw["cells"][4]["metadata"]["nbgrader"] = {"grade": True, "points": 9}
    path.write_text(json.dumps(raw))
    (lagging,) = build.solutions_out_of_step(tmp_path / "solutions", FAKE).values()
    assert "nbgrader" not in json.loads(lagging)["cells"][4]["metadata"]
    args = argparse.Namespace(
        solutions=str(tmp_path / "solutions"), course=str(tmp_path / "course"), check=True
    )
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(build, "_load_exercises", lambda exercises=None: FAKE)
        assert build.run(args) == 1


def test_answer_cells_get_placeholder_and_manual_grading_metadata(tmp_path: Path) -> None:
    _with_question(tmp_path, question="1.3", points=2)
    (path,) = build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
    cell = nbformat.read(path, as_version=4).cells[5]
    assert cell.source == build.ANSWER_PLACEHOLDER  # the model answer stays in solutions/
    assert "Model answer" not in path.read_text()
    assert cell.metadata["rlcourse"] == {"role": "answer", "question": "1.3", "points": 2}
    assert cell.metadata["nbgrader"] == {
        "grade": True,
        "grade_id": "answer_1_3",
        "locked": False,
        "points": 2,
        "schema_version": 3,
        "solution": True,
        "task": False,
    }


@pytest.mark.parametrize(
    ("meta", "message"),
    [
        ({}, "needs its question number"),
        ({"question": "1.3", "points": -1}, "give a number ≥ 0"),
        ({"question": "1.3", "points": "two"}, "give a number ≥ 0"),
    ],
)
def test_bad_answer_cells_are_refused(tmp_path: Path, meta, message) -> None:
    _with_question(tmp_path, **meta)
    with pytest.raises(BuildError, match=message):
        build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
