"""collect (Moodle and Canvas exports → class folder) and export-grades (gradebook → LMS file)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from lms_fixtures import canvas_export, honest, moodle_export, write_course, wrong
from test_grading import grade, read_rows

from rlcourse.grading.submissions import discover
from rlcourse.lms.collect import collect, identify_notebook, parse_canvas, parse_moodle, safe_name
from rlcourse.lms.export import export_grades

NB = "01_concepts"


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "rlcourse", *args], capture_output=True, text=True, timeout=600
    )


@pytest.fixture()
def course(tmp_path: Path) -> Path:
    return write_course(tmp_path / "course")


def _collected(tmp_path: Path, course: Path, lms: str) -> Path:
    tmp_path.mkdir(parents=True, exist_ok=True)
    export = tmp_path / f"{lms}.zip"
    export.write_bytes(moodle_export() if lms == "moodle" else canvas_export())
    out = tmp_path / "submissions"
    result = _cli("collect", str(export), "--lms", lms, "--out", str(out), "--course", str(course))
    assert result.returncode == 0, result.stderr
    return out


def _roster(out: Path) -> dict[str, dict[str, str]]:
    with open(out / "students.csv", newline="", encoding="utf-8") as f:
        return {r["folder"]: r for r in csv.DictReader(f)}


def test_parsers_read_both_eras_of_moodle_and_canvas_names() -> None:
    assert parse_moodle("A B_12_assignsubmission_file/sub/x.ipynb")["file"] == "sub/x.ipynb"
    assert parse_moodle("A_B_12_assignsubmission_file_/x.ipynb")["name"] == "A_B"
    flat = parse_moodle("A B_12_assignsubmission_file_02_dqn.ipynb")
    assert (flat["id"], flat["file"]) == ("12", "02_dqn.ipynb")
    assert parse_moodle("loose.ipynb") is None
    late = parse_canvas("doejane_LATE_77_880_02_dqn-1.ipynb")
    assert (late["late"], late["id"], late["seq"], late["file"]) == (
        "LATE",
        "77",
        "880",
        "02_dqn-1.ipynb",
    )
    assert parse_canvas("doejane_77_880_my_file.ipynb")["file"] == "my_file.ipynb"
    assert parse_canvas("readme.txt") is None
    assert safe_name("Zoë Ångström", "x") == "zoe_angstrom"
    assert safe_name("王芳", "student_7") == "student_7"
    assert safe_name("../../etc", "x") == "etc"


def test_notebooks_are_identified_by_metadata_then_by_file_name() -> None:
    known = [NB, "02_dqn"]
    assert identify_notebook(honest(), "whatever.ipynb", known) == NB
    assert identify_notebook(b"{}", "02_dqn (1).ipynb", known) == "02_dqn"
    assert identify_notebook(b"{}", "02_dqn-2.ipynb", known) == "02_dqn"
    assert identify_notebook(b"not json", "notes.ipynb", known) is None
    assert identify_notebook(honest(), "01_concepts.pdf", known) is None


def test_collect_moodle(tmp_path: Path, course: Path) -> None:
    out = _collected(tmp_path, course, "moodle")
    roster = _roster(out)
    assert {r["lms_id"]: f for f, r in roster.items()} == {
        "101": "zoe_angstrom",
        "102": "bob_wrong",
        "103": "student_103",
        "104": "dup_student",
        "105": "eve_text",
        "106": "flat_person",
    }
    assert roster["student_103"]["name"] == "王芳"  # the original name is kept in the roster
    assert (out / "zoe_angstrom" / f"{NB}.ipynb").read_bytes() == honest()
    assert (out / "student_103" / f"{NB}.ipynb").read_bytes() == honest()  # renamed file
    assert (out / "student_103" / "notes.pdf").exists()  # kept beside it
    assert (out / "dup_student" / f"{NB}.ipynb").read_bytes() == honest()  # newest upload
    assert (out / "_unmatched" / "dup_student" / "01_concepts.ipynb").read_bytes() == wrong()
    assert (out / "flat_person" / f"{NB}.ipynb").exists()
    assert (out / "eve_text" / "onlinetext.html").exists()
    assert list((out / "_unmatched").glob("stray*.txt"))
    report = (out / "collect_report.md").read_text(encoding="utf-8")
    for member in ("stray.txt", "notes.pdf", "onlinetext.html", "01_concepts.ipynb"):
        assert member in report
    assert "older copy of 01_concepts" in report
    # the grader sees the students, not the roster, the report or the unmatched files
    found, stray = discover(out, [NB])
    assert sorted(s.student for s in found) == [
        "bob_wrong",
        "dup_student",
        "flat_person",
        "student_103",
        "zoe_angstrom",
    ]
    assert sorted((s.student, s.name) for s in stray) == [
        ("eve_text", "onlinetext.html"),
        ("student_103", "notes.pdf"),
    ]


def test_collect_canvas(tmp_path: Path, course: Path) -> None:
    out = _collected(tmp_path, course, "canvas")
    roster = _roster(out)
    assert {r["lms_id"]: (f, r["late"]) for f, r in roster.items()} == {
        "2001": ("angstromzoe", ""),
        "2002": ("wrongbob", "yes"),
        "2003": ("student_2003", ""),
        "2004": ("dupstudent", ""),
        "2005": ("lostmetajo", ""),
    }
    # the higher attachment id is the newer upload, whatever the file name says
    assert (out / "dupstudent" / f"{NB}.ipynb").read_bytes() == honest()
    assert (out / "_unmatched" / "dupstudent" / "01_concepts.ipynb").read_bytes() == wrong()
    assert (out / "student_2003" / f"{NB}.ipynb").exists()
    assert (out / "lostmetajo" / "my_work.ipynb").exists()  # kept; grade lists it as stray
    report = (out / "collect_report.md").read_text(encoding="utf-8")
    assert "readme.txt" in report and "Marked late by Canvas: wrongbob" in report


def test_collect_refuses_bad_input(tmp_path: Path, course: Path) -> None:
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable zip"):
        collect(bad, "moodle", tmp_path / "a", course)
    with pytest.raises(ValueError, match="unknown LMS"):
        collect(bad, "blackboard", tmp_path / "b", course)
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("x")
    export = tmp_path / "m.zip"
    export.write_bytes(moodle_export())
    with pytest.raises(FileExistsError, match="not empty"):
        collect(export, "moodle", full, course)
    # the other LMS's zip: said so, and nothing is written
    with pytest.raises(ValueError, match="follow Moodle's: use --lms moodle"):
        collect(export, "canvas", tmp_path / "c", course)
    canvas = tmp_path / "c.zip"
    canvas.write_bytes(canvas_export())
    with pytest.raises(ValueError, match="follow Canvas's: use --lms canvas"):
        collect(canvas, "moodle", tmp_path / "c", course)
    assert not (tmp_path / "c").exists()


def _gradebook(path: Path, rows: list[dict[str, str]]) -> Path:
    fields = ["student", "notebook", "status", "points", "max_points", "reasons", "file"]
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fields)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _row(student: str, points: str, reasons: str = "", status: str = "graded") -> dict[str, str]:
    return {
        "student": student,
        "notebook": NB,
        "status": status,
        "points": points,
        "max_points": "5",
        "reasons": reasons,
        "file": "x",
    }


def test_export_moodle_worksheet_and_canvas_gradebook(tmp_path: Path, course: Path) -> None:
    """Rows keyed by the LMS's identifiers; a student with nothing graded gets 0."""
    moodle = _collected(tmp_path / "m", course, "moodle")
    book = _gradebook(
        tmp_path / "grades.csv",
        [
            _row("zoe_angstrom", "5"),
            _row("bob_wrong", "0", "1.2 fail: uses u where u² belongs"),
            _row("student_103", "2"),
        ],
    )
    out = tmp_path / "moodle.csv"
    warnings = export_grades(book, "moodle", out, roster=moodle / "students.csv", course_dir=course)
    # question 1.5 is marked by hand and nobody has a mark yet: each student and the user are told
    assert any("3 answer(s) to mark by hand have no mark yet" in w for w in warnings), warnings
    assert any("grades_answers/marks.csv" in w for w in warnings), warnings
    with open(out, newline="", encoding="utf-8") as f:
        rows = {r["Identifier"]: r for r in csv.DictReader(f)}
    assert "Not marked yet (0 for now): 1.5" in rows["Participant 101"]["Feedback comments"]
    assert "Not marked yet" not in rows["Participant 105"]["Feedback comments"]  # nothing in
    assert set(rows) == {f"Participant {n}" for n in range(101, 107)}
    zoe = rows["Participant 101"]
    assert (zoe["Full name"], zoe["Grade"], zoe["Maximum Grade"]) == ("Zoë Ångström", "5", "7")
    assert "uses u where u² belongs" in rows["Participant 102"]["Feedback comments"]
    assert rows["Participant 105"]["Grade"] == "0"
    assert "not handed in" in rows["Participant 105"]["Feedback comments"]
    scaled = tmp_path / "scaled.csv"
    export_grades(
        book, "moodle", scaled, roster=moodle / "students.csv", course_dir=course, out_of=100
    )
    with open(scaled, newline="", encoding="utf-8") as f:
        assert {r["Identifier"]: r["Grade"] for r in csv.DictReader(f)}[
            "Participant 103"
        ] == "28.5714"

    canvas = _collected(tmp_path / "c", course, "canvas")
    book = _gradebook(tmp_path / "cgrades.csv", [_row("angstromzoe", "5"), _row("wrongbob", "0")])
    out = tmp_path / "canvas.csv"
    with pytest.raises(ValueError, match="--assignment"):
        export_grades(book, "canvas", out, roster=canvas / "students.csv", course_dir=course)
    export_grades(
        book,
        "canvas",
        out,
        roster=canvas / "students.csv",
        course_dir=course,
        assignment="Notebook 1 (5501)",
    )
    lines = list(csv.reader(out.open(newline="", encoding="utf-8")))
    assert lines[0] == [
        "Student",
        "ID",
        "SIS User ID",
        "SIS Login ID",
        "Section",
        "Notebook 1 (5501)",
    ]
    assert lines[1] == ["Points Possible", "", "", "", "", "7"]
    assert {r[1]: r[5] for r in lines[2:]} == {
        "2001": "5",
        "2002": "0",
        "2003": "0",
        "2004": "0",
        "2005": "0",
    }
    with pytest.raises(ValueError, match="collected from canvas, not moodle"):
        export_grades(book, "moodle", out, roster=canvas / "students.csv", course_dir=course)


def test_canvas_export_collected_graded_and_exported(tmp_path: Path, course: Path) -> None:
    """The whole way: Canvas zip → collect → grade → Canvas gradebook CSV."""
    out = _collected(tmp_path, course, "canvas")
    book = tmp_path / "grades.csv"
    result = grade(out, course, book, "--jobs", "1")
    assert result.returncode == 0, result.stderr[-3000:]
    rows = {(r["student"], r["status"]): r for r in read_rows(book)}
    assert rows[("angstromzoe", "graded")]["points"] == "5"
    assert rows[("dupstudent", "graded")]["points"] == "5"  # the newest upload was graded
    assert rows[("student_2003", "graded")]["points"] == "5"
    assert rows[("wrongbob", "graded")]["points"] == "0"
    assert rows[("lostmetajo", "stray")]["file"].endswith("my_work.ipynb")
    assert not any(r["student"] in ("_unmatched", "") for r in read_rows(book))
    canvas = tmp_path / "canvas.csv"
    exported = _cli(
        "export-grades",
        str(book),
        "--lms",
        "canvas",
        "--students",
        str(out / "students.csv"),
        "--course",
        str(course),
        "--assignment",
        "Notebook 1 (5501)",
        "--out",
        str(canvas),
    )
    assert exported.returncode == 0, exported.stderr
    lines = list(csv.reader(canvas.open(newline="", encoding="utf-8")))
    assert {r[1]: r[5] for r in lines[2:]} == {
        "2001": "5",
        "2002": "0",
        "2003": "5",
        "2004": "5",
        "2005": "0",
    }
    details = json.loads(book.with_name("grades_details.json").read_text(encoding="utf-8"))
    assert details["rows"]


def test_export_refuses_a_missing_roster(tmp_path: Path, course: Path) -> None:
    book = _gradebook(tmp_path / "grades.csv", [_row("a", "1")])
    result = _cli(
        "export-grades",
        str(book),
        "--lms",
        "moodle",
        "--students",
        str(tmp_path / "nope.csv"),
        "--course",
        str(course),
        "--out",
        str(tmp_path / "m.csv"),
    )
    assert result.returncode == 2
    assert "written by `python -m rlcourse collect`" in result.stderr
