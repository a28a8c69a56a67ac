"""build-course: course/ is exactly what the build writes from solutions/, no solution in it."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from rlcourse.grading import build
from rlcourse.grading.build import BEGIN_SOLUTION, END_SOLUTION, BuildError

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "solutions"
COURSE = ROOT / "course"
SOLUTION_NOTEBOOKS = sorted(SOLUTIONS.glob(build.NOTEBOOK_GLOB))


def _exercises():
    from rlcourse.checks import EXERCISES

    return EXERCISES


# -- the committed course/ -------------------------------------------------------------------


def test_course_equals_a_fresh_build():
    stale = build.outdated(SOLUTIONS, COURSE)
    assert not stale, (
        f"course/ differs from a fresh build for {stale}: never edit course/ by hand; "
        "run `python -m rlcourse build-course` after changing solutions/"
    )


def test_build_course_check_command_agrees(capsys):
    args = argparse.Namespace(solutions=str(SOLUTIONS), course=str(COURSE), check=True)
    assert build.run(args) == 0, capsys.readouterr().out


def _region_lines(source: str) -> list[str]:
    lines, inside = [], False
    for line in source.splitlines():
        if line.strip().startswith(BEGIN_SOLUTION):
            inside = True
        elif line.strip().startswith(END_SOLUTION):
            inside = False
        elif inside and line.strip() and not line.strip().startswith("#"):
            lines.append(line.strip())
    return lines


@pytest.mark.parametrize("solution", SOLUTION_NOTEBOOKS, ids=lambda p: p.stem)
def test_solution_regions_never_leak_into_course(solution):
    course_text = (COURSE / solution.name).read_text(encoding="utf-8")
    assert BEGIN_SOLUTION not in course_text and END_SOLUTION not in course_text
    solution_nb = nbformat.read(solution, as_version=4)
    course_nb = nbformat.reads(course_text, as_version=4)
    assert len(course_nb.cells) == len(solution_nb.cells)
    checked = 0
    for sol_cell, course_cell in zip(solution_nb.cells, course_nb.cells, strict=True):
        region = _region_lines(sol_cell.source)
        if not region:
            continue
        kept = {line.strip() for line in course_cell.source.splitlines()}
        leaked = [line for line in region if line in kept and not line.startswith('"""')]
        assert not leaked, f"{solution.name}: solution lines in the student notebook: {leaked}"
        number = course_cell.metadata["rlcourse"]["number"]
        assert f'raise NotImplementedError("Exercise {number}: ' in course_cell.source
        compile(course_cell.source, f"{solution.name}:{number}", "exec")  # still valid Python
        checked += 1
    assert checked > 0


@pytest.mark.parametrize("solution", SOLUTION_NOTEBOOKS, ids=lambda p: p.stem)
def test_course_notebooks_have_no_outputs(solution):
    course_nb = nbformat.read(COURSE / solution.name, as_version=4)
    nbformat.validate(course_nb)
    for cell in course_nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None
            assert "execution" not in cell.metadata


@pytest.mark.parametrize("solution", SOLUTION_NOTEBOOKS, ids=lambda p: p.stem)
def test_course_metadata_marks_every_exercise_and_locks_its_check(solution):
    notebook = solution.stem
    course_nb = nbformat.read(COURSE / solution.name, as_version=4)
    assert course_nb.metadata["rlcourse"] == {"notebook": notebook, "course": "rlcourse"}
    expected = {n: e for n, e in _exercises().items() if e.notebook == notebook}
    assert expected, f"no exercises registered for {notebook}"
    roles = [c.metadata.get("rlcourse", {}).get("role") for c in course_nb.cells]
    code_roles = [r for c, r in zip(course_nb.cells, roles, strict=True) if c.cell_type == "code"]
    assert all(r in build.ROLES for r in code_roles)
    assert code_roles[0] == "setup" and code_roles[-1] == "summary"
    exercise_cells, check_cells = {}, {}
    for cell in course_nb.cells:
        meta = cell.metadata.get("rlcourse", {})
        if meta.get("role") == "exercise":
            exercise_cells[meta["exercise"]] = cell
        elif meta.get("role") == "check":
            check_cells[meta["exercise"]] = cell
    assert set(exercise_cells) == set(expected) == set(check_cells)
    for name, info in expected.items():
        ex, chk = exercise_cells[name], check_cells[name]
        assert (
            ex.metadata["rlcourse"]["number"] == chk.metadata["rlcourse"]["number"] == info.number
        )
        assert ex.metadata["nbgrader"] == {
            "grade": False,
            "grade_id": f"exercise_{name}",
            "locked": False,
            "schema_version": 3,
            "solution": True,
            "task": False,
        }
        assert chk.metadata["nbgrader"] == {
            "grade": True,
            "grade_id": f"check_{name}",
            "locked": True,
            "points": info.points,
            "schema_version": 3,
            "solution": False,
            "task": False,
        }
        assert chk.metadata["editable"] is False and chk.metadata["deletable"] is False
        assert f"check_{name}({name})" in chk.source


# -- the build itself, on small synthetic notebooks ------------------------------------------

FAKE = {
    "double": {"notebook": "01_demo", "number": "1.1", "title": "return 2 * x", "points": 1},
    "halve": {"notebook": "01_demo", "number": "1.2", "title": "return x / 2", "points": 2},
}

EXERCISE_DOUBLE = '''def double(x):
    """Twice x."""
    ### BEGIN SOLUTION
    y = 2 * x
    return y
    ### END SOLUTION'''


def _demo_cells(**overrides):
    cells = [
        new_markdown_cell("# Demo"),
        new_code_cell("import math", metadata={"rlcourse": {"role": "setup"}}),
        new_code_cell(EXERCISE_DOUBLE, metadata={"rlcourse": {"role": "exercise"}}),
        new_code_cell("rlcourse.checks.check_double(double)"),
        new_code_cell("print(double(3))"),
        new_code_cell(
            "def halve(x):\n    ### BEGIN SOLUTION\n    return x / 2\n    ### END SOLUTION"
        ),
        new_code_cell("rlcourse.checks.check_halve(halve)"),
        new_code_cell('rlcourse.checks.summary(globals(), notebook="01_demo")'),
    ]
    for index, cell in overrides.items():
        cells[int(index.removeprefix("cell"))] = cell
    return cells


def _write(folder: Path, cells, name="01_demo") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    nb = new_notebook(cells=cells)
    cells[2].outputs = [nbformat.v4.new_output("stream", text="secret output")]
    cells[2].execution_count = 7
    cells[2].metadata["execution"] = {"iopub.status.busy": "2024-01-01T00:00:00"}
    path = folder / f"{name}.ipynb"
    nbformat.write(nb, path)
    return path


def test_build_replaces_regions_and_keeps_def_and_docstring(tmp_path):
    _write(tmp_path / "solutions", _demo_cells())
    (path,) = build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
    nb = nbformat.read(path, as_version=4)
    assert nb.cells[2].source == (
        'def double(x):\n    """Twice x."""\n    # YOUR CODE HERE\n'
        '    raise NotImplementedError("Exercise 1.1: return 2 * x")'
    )
    assert "y = 2 * x" not in path.read_text()
    assert "secret output" not in path.read_text()
    assert nb.cells[2].outputs == [] and nb.cells[2].execution_count is None
    assert "execution" not in nb.cells[2].metadata
    roles = [c.metadata.get("rlcourse", {}).get("role") for c in nb.cells]
    assert roles == [None, "setup", "exercise", "check", "use", "exercise", "check", "summary"]
    assert nb.cells[6].metadata["nbgrader"]["points"] == 2
    namespace: dict = {}
    exec(nb.cells[2].source, namespace)
    with pytest.raises(NotImplementedError, match="Exercise 1.1"):
        namespace["double"](1)


def test_build_is_byte_identical_when_repeated_even_without_cell_ids(tmp_path):
    path = _write(tmp_path / "solutions", _demo_cells())
    raw = json.loads(path.read_text())
    for cell in raw["cells"]:
        cell.pop("id", None)
    raw["nbformat_minor"] = 4  # an older notebook without cell ids
    path.write_text(json.dumps(raw))
    first = build.render_course(tmp_path / "solutions", FAKE)
    second = build.render_course(tmp_path / "solutions", FAKE)
    assert first == second
    ids = [c["id"] for c in json.loads(first["01_demo.ipynb"])["cells"]]
    assert ids == [f"01_demo-{i:03d}" for i in range(8)]


def test_outdated_detects_a_hand_edited_course_file(tmp_path):
    _write(tmp_path / "solutions", _demo_cells())
    (path,) = build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
    assert build.outdated(tmp_path / "solutions", tmp_path / "course", exercises=FAKE) == []
    path.write_text(path.read_text().replace("YOUR CODE HERE", "my edit"))
    assert build.outdated(tmp_path / "solutions", tmp_path / "course", exercises=FAKE) == [
        "01_demo.ipynb"
    ]


def test_stale_course_notebooks_are_removed(tmp_path):
    _write(tmp_path / "solutions", _demo_cells())
    (tmp_path / "course").mkdir()
    (tmp_path / "course" / "09_gone.ipynb").write_text("{}")
    build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
    assert sorted(p.name for p in (tmp_path / "course").iterdir()) == ["01_demo.ipynb"]


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"cell3": new_code_cell("print('no check here')")}, "must be its check cell"),
        ({"cell3": new_code_cell("rlcourse.checks.check_halve(halve)")}, "must be its check"),
        ({"cell5": new_code_cell("def halve(x):\n    ### BEGIN SOLUTION\n    return x")}, "closed"),
        ({"cell5": new_code_cell("x = 1"), "cell6": new_code_cell("print(x)")}, "no exercise cell"),
        ({"cell7": new_code_cell("print('no summary')")}, "summary cell"),
        (
            {"cell7": new_code_cell('rlcourse.checks.summary(globals(), notebook="02_x")')},
            "01_demo",
        ),
        ({"cell1": new_code_cell("import math", metadata={"rlcourse": {"role": "x"}})}, "role"),
        (
            {
                "cell2": new_code_cell(
                    EXERCISE_DOUBLE, metadata={"rlcourse": {"exercise": "triple"}}
                )
            },
            "triple",
        ),
        ({"cell4": new_markdown_cell("### BEGIN SOLUTION\nx\n### END SOLUTION")}, "outside"),
    ],
    ids=[
        "no-check-after-exercise",
        "check-of-another-exercise",
        "unclosed-region",
        "missing-exercise",
        "no-summary",
        "summary-of-another-notebook",
        "unknown-role",
        "unknown-exercise",
        "region-in-markdown",
    ],
)
def test_invalid_solution_notebooks_are_refused(tmp_path, overrides, message):
    _write(tmp_path / "solutions", _demo_cells(**overrides))
    with pytest.raises(BuildError, match=message):
        build.build_course(tmp_path / "solutions", tmp_path / "course", exercises=FAKE)
    assert not (tmp_path / "course").exists()  # nothing written by a failing build


def test_cli_check_fails_until_rebuilt(tmp_path, capsys, monkeypatch):
    from rlcourse.__main__ import main

    solutions, course = tmp_path / "solutions", tmp_path / "course"
    _write(solutions, _demo_cells())
    monkeypatch.setattr(build, "_load_exercises", lambda exercises=None: exercises or FAKE)
    argv = ["build-course", "--solutions", str(solutions), "--course", str(course)]
    assert main([*argv, "--check"]) == 1
    assert main(argv) == 0
    assert main([*argv, "--check"]) == 0
    assert "up to date" in capsys.readouterr().out


def test_cli_reports_a_broken_solution_notebook(tmp_path, capsys):
    from rlcourse.__main__ import main

    (tmp_path / "solutions").mkdir()
    (tmp_path / "solutions" / "01_demo.ipynb").write_text("{not json")
    argv = ["build-course", "--solutions", str(tmp_path / "solutions")]
    assert main([*argv, "--course", str(tmp_path / "course")]) == 2
    assert "not a readable notebook" in capsys.readouterr().err
