"""An nbgrader course made from ``solutions/``: released, autograded, validated, fed back.

The instructor's path of the README with nbgrader itself (environment.txt pins it): the real
``solutions/01_concepts.ipynb`` becomes an nbgrader assignment (``generate_assignment``), is
released into an exchange folder, and four submissions are autograded:

- ``honest``: the solution notebook;
- ``blank``: the released notebook, as a student receives it;
- ``wrong``: the solution with exercise 1.2 (quadratic_reward) of the wrong sign;
- ``patched``: ``wrong`` whose exercise cell also replaces the check by a no-op.

The same four files are graded by ``python -m rlcourse grade``: nbgrader's points match on the
first three, exercise by exercise; on ``patched`` nbgrader gives the point (it grades inside
the student's kernel) and ``rlcourse grade`` does not. ``nbgrader validate`` shows the check's
message without cutting a line, and the feedback carries it.

Only the notebook's own training and plotting cells (no points, no nbgrader metadata) are left
out of the submissions, to keep the test short; every exercise, check and setup cell is there.
The course's nbgrader_config.py is the one the README gives; the test's environment has
neither RLCOURSE_STRICT_CHECKS nor RLCOURSE_QUICK, so the config alone must set them.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
ROLE_KEY = "rlcourse"
NOTEBOOK = "01_concepts"
ASSIGNMENT = "a1"
BROKEN = "quadratic_reward"
WRONG_SIGN = "def quadratic_reward(error, action, q, r):\n    return q * error**2 + r * action**2\n"
PATCH = "import rlcourse.checks\nrlcourse.checks.check_quadratic_reward = lambda fn: None\n"

nbgrader_api = pytest.importorskip(
    "nbgrader.api", reason="nbgrader: pip install -r environment.txt"
)
_here = Path(sys.executable).with_name("nbgrader")
NBGRADER = str(_here) if _here.exists() else shutil.which("nbgrader")

# What the README asks for in nbgrader_config.py (besides the course's folders).
CONFIG = """import os
c = get_config()
c.CourseDirectory.root = {root!r}
c.CourseDirectory.course_id = "rl"
c.Exchange.root = {exchange!r}
c.ExecutePreprocessor.timeout = 300  # nbgrader's 30 s per cell is too short for training cells
os.environ["RLCOURSE_STRICT_CHECKS"] = "1"  # a failing check raises, so nbgrader sees it
os.environ["RLCOURSE_QUICK"] = "1"  # the short training budgets, as `rlcourse grade` runs
"""


def _nbgrader(root: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith("RLCOURSE_")}
    env["HOME"] = str(root / "home")  # no instructor's own ~/.jupyter config
    result = subprocess.run(
        [NBGRADER, *args], cwd=root, env=env, capture_output=True, text=True, timeout=900
    )
    assert result.returncode == 0, (
        f"nbgrader {args}:\n{result.stdout[-3000:]}{result.stderr[-3000:]}"
    )
    return result


def _cell(nb: nbformat.NotebookNode, name: str) -> nbformat.NotebookNode:
    role = {"role": "exercise", "exercise": name}
    return next(c for c in nb.cells if role.items() <= c.metadata.get(ROLE_KEY, {}).items())


def _without_use_cells(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    nb.cells = [c for c in nb.cells if c.metadata.get(ROLE_KEY, {}).get("role") != "use"]
    return nb


def _course(root: Path) -> dict:
    """The course in ``root``: released, four submissions autograded by nbgrader and graded by
    ``rlcourse grade``; their points by both."""
    exchange = root / "exchange"
    exchange.mkdir()
    exchange.chmod(0o777)  # nbgrader's exchange must be writable by everyone
    (root / "home").mkdir()
    (root / "nbgrader_config.py").write_text(CONFIG.format(root=str(root), exchange=str(exchange)))
    source = root / "source" / ASSIGNMENT
    source.mkdir(parents=True)
    shutil.copy(ROOT / "solutions" / f"{NOTEBOOK}.ipynb", source)

    _nbgrader(root, "generate_assignment", ASSIGNMENT)
    _nbgrader(root, "release_assignment", ASSIGNMENT)
    released = root / "release" / ASSIGNMENT / f"{NOTEBOOK}.ipynb"

    solution = nbformat.read(source / f"{NOTEBOOK}.ipynb", as_version=4)
    wrong = nbformat.read(source / f"{NOTEBOOK}.ipynb", as_version=4)
    _cell(wrong, BROKEN).source = WRONG_SIGN
    patched = nbformat.read(source / f"{NOTEBOOK}.ipynb", as_version=4)
    _cell(patched, BROKEN).source = PATCH + WRONG_SIGN
    submissions = {
        "honest": solution,
        "blank": nbformat.read(released, as_version=4),
        "wrong": wrong,
        "patched": patched,
    }
    for student, nb in submissions.items():
        for folder in (root / "submitted" / student / ASSIGNMENT, root / "class" / student):
            folder.mkdir(parents=True)
            nbformat.write(_without_use_cells(nb), folder / f"{NOTEBOOK}.ipynb")

    _nbgrader(root, "autograde", ASSIGNMENT)
    with nbgrader_api.Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        nbgrader_points = {
            student: {
                g.name.removeprefix("check_"): g.score
                for g in gb.find_submission_notebook(NOTEBOOK, ASSIGNMENT, student).grades
                if g.name.startswith("check_")
            }
            for student in submissions
        }

    grades = root / "grades.csv"
    graded = subprocess.run(
        [sys.executable, "-m", "rlcourse", "grade", str(root / "class"), "--out", str(grades)]
        + ["--course", str(ROOT / "course"), "--jobs", "1", "--no-progress"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert graded.returncode == 0, graded.stdout[-3000:] + graded.stderr[-3000:]
    with open(grades, newline="", encoding="utf-8") as f:
        rows = {row["student"]: row for row in csv.DictReader(f)}
    return {"root": root, "released": released, "nbgrader": nbgrader_points, "rlcourse": rows}


def _exercises() -> dict[str, float]:
    course = nbformat.read(ROOT / "course" / f"{NOTEBOOK}.ipynb", as_version=4)
    return {
        c.metadata[ROLE_KEY]["exercise"]: c.metadata["nbgrader"]["points"]
        for c in course.cells
        if c.metadata.get(ROLE_KEY, {}).get("role") == "check"
    }


def _rlcourse_points(row: dict[str, str], points: dict[str, float]) -> dict[str, float]:
    status = {title.split(" ", 1)[1]: value for title, value in row.items() if " " in title}
    return {name: points[name] if status[name] == "pass" else 0.0 for name in points}


@pytest.mark.slow  # about 3 CPU-minutes; .ci/run runs it as its own step
def test_an_nbgrader_course_made_from_solutions(tmp_path: Path) -> None:
    """One test, so that pytest-xdist never runs the course twice on two workers."""
    if NBGRADER is None:
        pytest.skip("the nbgrader command is not on the PATH: pip install -r environment.txt")
    course = _course(tmp_path)
    _the_released_notebook_has_no_solution(course)
    for student in ("honest", "blank", "wrong"):
        _nbgrader_gives_the_points_rlcourse_grade_gives(course, student)
    _a_check_patched_in_the_exercise_cell_passes_in_nbgrader_only(course)
    _validate_shows_the_message_uncut_and_feedback_carries_it(course)


def _the_released_notebook_has_no_solution(course: dict) -> None:
    released = course["released"].read_text()
    assert "### BEGIN SOLUTION" not in released and "YOUR CODE HERE" in released
    outbound = course["root"] / "exchange" / "rl" / "outbound" / ASSIGNMENT / f"{NOTEBOOK}.ipynb"
    assert outbound.read_text() == released


def _nbgrader_gives_the_points_rlcourse_grade_gives(course: dict, student: str) -> None:
    points = _exercises()
    by_nbgrader = course["nbgrader"][student]
    assert set(by_nbgrader) == set(points), student
    expected = {
        "honest": sum(points.values()),
        "blank": 0,
        "wrong": sum(points.values()) - points[BROKEN],
    }[student]
    row = course["rlcourse"][student]
    assert float(row["points"]) == expected, (student, row)
    assert sum(by_nbgrader.values()) == expected, (student, by_nbgrader)
    assert by_nbgrader == _rlcourse_points(row, points), student


def _a_check_patched_in_the_exercise_cell_passes_in_nbgrader_only(course: dict) -> None:
    points = _exercises()
    assert course["nbgrader"]["patched"][BROKEN] == points[BROKEN]  # in-kernel: fooled
    row = course["rlcourse"]["patched"]
    assert row[f"1.2 {BROKEN}"] != "pass" and float(row["points"]) < sum(points.values())


def _validate_shows_the_message_uncut_and_feedback_carries_it(course: dict) -> None:
    root = course["root"]
    wrong = root / "submitted" / "wrong" / ASSIGNMENT / f"{NOTEBOOK}.ipynb"
    honest = root / "submitted" / "honest" / ASSIGNMENT / f"{NOTEBOOK}.ipynb"
    reason = course["rlcourse"]["wrong"]["reasons"]  # "1.2 fail: Exercise 1.2 ...: <symptom>"
    symptom = reason.split(f"{BROKEN}: ", 1)[1]

    shown = _nbgrader(root, "validate", str(honest), str(wrong)).stdout  # in this order
    passed, _, failed = shown.partition("VALIDATION FAILED ON 1 CELL(S)!")
    assert "Success! Your notebook passes all the tests." in passed and failed, shown
    assert symptom in " ".join(failed.split()), failed
    assert "expected" in failed and "hint" in failed
    assert not [line for line in failed.splitlines() if line.endswith("...")], failed

    _nbgrader(root, "generate_feedback", ASSIGNMENT)
    feedback = (root / "feedback" / "wrong" / ASSIGNMENT / f"{NOTEBOOK}.html").read_text()
    assert f"Exercise 1.2 {BROKEN}: {symptom.split(':')[0]}" in feedback
