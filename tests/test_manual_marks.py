"""Answers marked by hand: review pages, the marks template, merging into gradebook and LMS."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from lms_fixtures import PROMPT, QUESTION, student, write_course
from test_grading import WRONG_EG, grade, read_rows

from rlcourse.grading import gradebook
from rlcourse.grading.manual import (
    NO_CELL,
    NOT_ANSWERED,
    collect_answers,
    course_questions,
    merge_marks,
    read_marks,
    write_review,
)
from rlcourse.grading.restore import load_course
from rlcourse.grading.types import ExerciseGrade, SubmissionGrade
from rlcourse.lms.export import export_grades

NB = "01_concepts"


def _lost_metadata() -> bytes:
    nb = json.loads(student(answer="I answered, but my cell lost its metadata."))
    for cell in nb["cells"]:
        cell["metadata"].pop("rlcourse", None)
    return json.dumps(nb).encode()


@pytest.fixture()
def course(tmp_path: Path) -> Path:
    return write_course(tmp_path / "course")


@pytest.fixture()
def klass(tmp_path: Path) -> Path:
    root = tmp_path / "submissions"
    files = {
        "ana": student(answer="SARSA **evaluates** the ε-greedy policy it follows."),
        "ben": student(eg=WRONG_EG),  # left the answer as distributed
        "cy": _lost_metadata(),
    }
    for name, data in files.items():
        (root / name).mkdir(parents=True)
        (root / name / f"{NB}.ipynb").write_bytes(data)
    return root


def test_questions_come_from_the_answer_cells_of_the_course(course: Path) -> None:
    questions = course_questions(course)
    assert list(questions) == [QUESTION]
    q = questions[QUESTION]
    assert (q.notebook, q.points, q.prompt) == (NB, 2.0, PROMPT)


def test_review_page_puts_every_answer_side_by_side(tmp_path: Path, course: Path, klass) -> None:
    answers = dict(collect_answers(klass, course)[QUESTION])
    assert answers["ana"].startswith("SARSA **evaluates**")
    assert answers["ben"] == NOT_ANSWERED
    assert answers["cy"] == NO_CELL
    written = write_review(klass, course, tmp_path / "review")
    page = (tmp_path / "review" / f"question-{QUESTION}.md").read_text(encoding="utf-8")
    assert PROMPT in page and "2 points" in page
    assert page.index("## ana") < page.index("## ben") < page.index("## cy")
    with open(written[-1], newline="", encoding="utf-8") as f:
        template = list(csv.DictReader(f))
    assert [(r["student"], r["question"], r["max_points"]) for r in template] == [
        ("ana", QUESTION, "2"),
        ("ben", QUESTION, "2"),
        ("cy", QUESTION, "2"),
    ]
    # grading again (`grade --manual grades_answers/marks.csv`) keeps the marks entered there
    rows = [
        ("ana", "2", "clear"),
        ("ben", "", ""),
        ("cy", "0", "no answer cell"),
        ("gone", "1", ""),
    ]
    _marks(written[-1], rows)
    write_review(klass, course, tmp_path / "review")
    with open(written[-1], newline="", encoding="utf-8") as f:
        again = [(r["student"], r["points"], r["comment"]) for r in csv.DictReader(f)]
    assert again == rows  # a mark of a student no longer in the class is kept too


def _marks(path: Path, rows: list[tuple[str, str, str]]) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["student", "notebook", "question", "points", "max_points", "comment"])
        for who, points, comment in rows:
            writer.writerow([who, NB, QUESTION, points, "2", comment])
    return path


def test_bad_marks_are_refused_with_the_line(tmp_path: Path, course: Path) -> None:
    questions = course_questions(course)
    cases = {
        "points 3 outside 0..2": [("ana", "3", "")],
        "is not a number": [("ana", "two", "")],
        "a second mark for ana": [("ana", "1", ""), ("ana", "2", "")],
    }
    for message, rows in cases.items():
        with pytest.raises(ValueError, match=message):
            read_marks(_marks(tmp_path / "m.csv", rows), questions)
    wrong_q = tmp_path / "q.csv"
    wrong_q.write_text("student,question,points\nana,9.9,1\n", encoding="utf-8")
    with pytest.raises(ValueError, match="no question '9.9'"):
        read_marks(wrong_q, questions)
    no_points = tmp_path / "n.csv"
    no_points.write_text("student,question\nana,1.5\n", encoding="utf-8")
    with pytest.raises(ValueError, match="missing column"):
        read_marks(no_points, questions)


def _book(path: Path, course_dir: Path) -> Path:
    """A gradebook as `grade` writes it: ana all right, ben 1.4 wrong, a stray file."""
    course = load_course(course_dir)
    rows = []
    for who, eg in (("ana", "pass"), ("ben", "fail")):
        row = SubmissionGrade(who, NB, f"{who}/{NB}.ipynb")
        row.exercises = [
            ExerciseGrade("quadratic_reward", "1.2", 2.0, "pass"),
            ExerciseGrade(
                "epsilon_greedy", "1.4", 3.0, eg, "" if eg == "pass" else "never explores"
            ),
        ]
        rows.append(row)
    rows.append(SubmissionGrade("ben", "notes.pdf", "ben/notes.pdf", "stray", "not a notebook"))
    gradebook.write_csv(path, rows, course)
    return path


def test_merge_adds_columns_and_never_changes_an_automatic_result(
    tmp_path: Path, course: Path
) -> None:
    book = _book(tmp_path / "grades.csv", course)
    before = read_rows(book)
    marks = _marks(tmp_path / "marks.csv", [("ana", "1.5", "good"), ("ben", "", "")])
    assert merge_marks(book, marks, course) == 1
    after = read_rows(book)
    for old, new in zip(before, after, strict=True):
        assert {k: new[k] for k in old} == old  # every automatic column as it was
    ana, ben, stray = after
    assert (ana[f"Q{QUESTION}"], ana["manual_points"], ana["total_points"], ana["total_max"]) == (
        "1.5",
        "1.5",
        "6.5",
        "7",
    )
    assert ana["manual_comments"] == "1.5 (1.5/2): good"
    assert (ben[f"Q{QUESTION}"], ben["total_points"]) == ("", "2")  # not marked yet
    assert stray["total_points"] == ""
    # marked again (a second look): the manual columns are replaced, not added twice
    merge_marks(book, _marks(marks, [("ana", "2", ""), ("ben", "0.5", "")]), course)
    again = read_rows(book)
    assert list(again[0]).count(f"Q{QUESTION}") == 1
    assert (again[0]["total_points"], again[1]["total_points"]) == ("7", "2.5")
    # and into the LMS file
    roster = tmp_path / "students.csv"
    roster.write_text(
        "folder,name,lms,lms_id,late,notebooks\nana,Ana A,moodle,7,,01_concepts\n"
        "ben,Ben B,moodle,8,,01_concepts\n",
        encoding="utf-8",
    )
    out = tmp_path / "moodle.csv"
    export_grades(book, "moodle", out, roster=roster, course_dir=course)
    with open(out, newline="", encoding="utf-8") as f:
        rows = {r["Identifier"]: r for r in csv.DictReader(f)}
    assert rows["Participant 7"]["Grade"] == "7" and rows["Participant 8"]["Grade"] == "2.5"
    assert "Marked by hand: 1.5 (0.5/2)" in rows["Participant 8"]["Feedback comments"]
    with pytest.raises(ValueError, match="has no 01_concepts row"):
        merge_marks(book, _marks(tmp_path / "x.csv", [("zed", "1", "")]), course)


def test_grade_writes_review_pages_and_merges_marks(tmp_path: Path, course: Path) -> None:
    root = tmp_path / "submissions"
    (root / "ana").mkdir(parents=True)
    (root / "ana" / f"{NB}.ipynb").write_bytes(student(eg=WRONG_EG, answer="Because of ε."))
    marks = _marks(tmp_path / "marks.csv", [("ana", "2", "clear")])
    out = tmp_path / "out" / "grades.csv"
    result = grade(root, course, out, "--jobs", "1", "--manual", str(marks))
    assert result.returncode == 0, result.stderr[-3000:]
    (row,) = read_rows(out)
    assert (row["1.2 quadratic_reward"], row["1.4 epsilon_greedy"]) == ("pass", "fail")
    assert (row["points"], row["max_points"]) == ("2", "5")  # automatic, unchanged
    assert (row[f"Q{QUESTION}"], row["total_points"], row["total_max"]) == ("2", "4", "7")
    page = out.with_name("grades_answers") / f"question-{QUESTION}.md"
    assert "Because of ε." in page.read_text(encoding="utf-8")
    bad = grade(root, course, tmp_path / "o2.csv", "--manual", str(tmp_path / "missing.csv"))
    assert bad.returncode == 2 and "missing.csv not found" in bad.stderr
