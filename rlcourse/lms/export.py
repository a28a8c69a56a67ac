"""``python -m rlcourse export-grades grades.csv --lms moodle|canvas --out FILE``.

Turns the gradebook into the file the LMS imports, one row per student of ``students.csv``
(written by ``collect``), the points summed over the notebooks of the assignment
(``--notebook``, repeatable; default every notebook in the gradebook), and out of the course's
points for those notebooks (a notebook not handed in counts 0). With ``--out-of N`` the grade
is rescaled to 0..N. Marks given by hand (``--manual marks.csv``, or merged earlier by
``grade --manual``) are included.

Moodle: the assignment's **offline grading worksheet** (enable "Offline grading worksheet" under
the assignment's feedback types; upload it under "Upload grading worksheet"). Moodle matches
its rows by ``Identifier`` = ``Participant N``, the participant number of the submission
download, so no e-mail or username is needed; ``Feedback comments`` carries each student's
feedback. Moodle's gradebook CSV import needs a user field (e-mail, username, ID number)
that the submission download does not contain, so it is not used.

Canvas: the **gradebook CSV** (Grades → Import): ``Student, ID, SIS User ID, SIS Login ID,
Section`` and one column named as Canvas names the assignment, ``Name (assignment id)``
(``--assignment``; copy it from a gradebook export), with the ``Points Possible`` row. Canvas
matches rows by ``ID`` (the user id of the submission download). The gradebook import takes no
comments: send the feedback files of ``grade --feedback DIR``.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from rlcourse.lms.collect import LMSES, read_roster

__all__ = ["StudentTotal", "export_grades", "student_totals"]

_CANVAS_ASSIGNMENT = re.compile(r"^.+ \((\d+)\)$")


@dataclass
class StudentTotal:
    """One student's grade for the assignment, with the feedback text."""

    points: float = 0.0
    max_points: float = 0.0
    feedback: list[str] = field(default_factory=list)


def _fmt(x: float) -> str:
    return f"{round(x, 4):g}"


def _course_max(course_dir: Path) -> tuple[dict[str, float], dict[str, list[str]]]:
    """Points per notebook (exercises and questions marked by hand), and its questions."""
    from rlcourse.grading.manual import course_questions
    from rlcourse.grading.restore import load_course

    course = load_course(course_dir)
    top = {name: float(sum(ex.points for ex in nb.exercises)) for name, nb in course.items()}
    questions: dict[str, list[str]] = {}
    for q in course_questions(course_dir).values():
        top[q.notebook] = top.get(q.notebook, 0.0) + q.points
        questions.setdefault(q.notebook, []).append(q.question)
    return top, questions


def student_totals(
    gradebook: str | Path,
    course_dir: str | Path,
    students: list[str],
    notebooks: list[str] | None = None,
) -> tuple[dict[str, StudentTotal], list[str]]:
    """Per student folder: points, maximum and feedback lines; and warnings for the user."""
    top, questions = _course_max(Path(course_dir))
    with open(gradebook, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if rows and not {"student", "notebook", "status", "points"} <= set(rows[0]):
        raise ValueError(f"{gradebook}: not a gradebook written by `rlcourse grade`")
    chosen = notebooks or sorted({r["notebook"] for r in rows if r["status"] != "stray"})
    unknown = [n for n in chosen if n not in top]
    if unknown:
        raise ValueError(f"unknown notebook(s) {', '.join(unknown)}; the course has {sorted(top)}")
    totals = {s: StudentTotal(max_points=sum(top[n] for n in chosen)) for s in students}
    warnings = []
    unmarked = 0
    seen: dict[str, set[str]] = {}
    for row in rows:
        student, notebook = row["student"], row["notebook"]
        if row["status"] == "stray" or notebook not in chosen:
            continue
        if student not in totals:
            warnings.append(f"{student} is in the gradebook but not in students.csv: left out")
            continue
        merged = row.get("total_points", "")
        points = float(merged if merged not in ("", None) else row["points"] or 0)
        total = totals[student]
        total.points += points
        seen.setdefault(student, set()).add(notebook)
        line = f"{notebook}: {_fmt(points)}/{_fmt(top[notebook])} points"
        if row["status"] == "invalid":
            line += f". Not graded: {row['reasons']}"
        elif row["reasons"]:
            line += f". {row['reasons']}"
        if row.get("manual_comments"):
            line += f". Marked by hand: {row['manual_comments']}"
        waiting = [q for q in questions.get(notebook, []) if not (row.get(f"Q{q}") or "").strip()]
        if waiting and row["status"] != "invalid":
            line += f". Not marked yet (0 for now): {', '.join(waiting)}"
            unmarked += len(waiting)
        total.feedback.append(line)
    for student, total in totals.items():
        for notebook in chosen:
            if notebook not in seen.get(student, set()):
                total.feedback.append(f"{notebook}: not handed in (0/{_fmt(top[notebook])})")
    if unmarked:
        from rlcourse.grading.manual import review_path

        warnings.append(
            f"{unmarked} answer(s) to mark by hand have no mark yet and count 0: fill in "
            f"{review_path(gradebook) / 'marks.csv'} and pass it with --manual"
        )
    return totals, warnings


def export_grades(
    gradebook: str | Path,
    lms: str,
    out: str | Path,
    *,
    roster: str | Path,
    course_dir: str | Path = "course",
    notebooks: list[str] | None = None,
    assignment: str | None = None,
    out_of: float | None = None,
) -> list[str]:
    """Write the LMS's import file; returns warnings to show the user."""
    if lms not in LMSES:
        raise ValueError(f"unknown LMS {lms!r}; use one of {', '.join(LMSES)}")
    if lms == "canvas" and (assignment is None or not _CANVAS_ASSIGNMENT.match(assignment)):
        raise ValueError(
            "Canvas needs --assignment 'Name (id)', exactly the assignment's column title in a "
            "gradebook export, e.g. --assignment 'Notebook 2 (123456)'"
        )
    if out_of is not None and not out_of > 0:
        raise ValueError(f"--out-of must be positive, not {out_of}")
    people = read_roster(roster)
    other = {row["lms"] for row in people.values()} - {lms}
    if other:
        raise ValueError(f"{roster} was collected from {', '.join(sorted(other))}, not {lms}")
    totals, warnings = student_totals(gradebook, course_dir, list(people), notebooks)
    maximum = next(iter(totals.values())).max_points if totals else 0.0
    scale = (out_of / maximum) if out_of and maximum else 1.0
    top = out_of if out_of else maximum
    with open(out, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        if lms == "moodle":
            writer.writerow(
                ["Identifier", "Full name", "Grade", "Maximum Grade", "Feedback comments"]
            )
            for folder, person in people.items():
                t = totals[folder]
                writer.writerow(
                    [
                        f"Participant {person['lms_id']}",
                        person["name"],
                        _fmt(t.points * scale),
                        _fmt(top),
                        "\n".join(t.feedback),
                    ]
                )
        else:
            writer.writerow(["Student", "ID", "SIS User ID", "SIS Login ID", "Section", assignment])
            writer.writerow(["Points Possible", "", "", "", "", _fmt(top)])
            for folder, person in people.items():
                t = totals[folder]
                name = person["name"] or folder
                writer.writerow([name, person["lms_id"], "", "", "", _fmt(t.points * scale)])
    return warnings


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``python -m rlcourse export-grades``."""
    parser.add_argument("gradebook", type=Path, help="grades.csv written by `rlcourse grade`")
    parser.add_argument("--lms", required=True, choices=LMSES, help="the LMS to import into")
    parser.add_argument("--out", type=Path, required=True, help="the import file to write")
    parser.add_argument(
        "--students",
        type=Path,
        default=Path("submissions/students.csv"),
        help="roster written by `rlcourse collect` (default %(default)s)",
    )
    parser.add_argument("--course", type=Path, default=Path("course"), help="official notebooks")
    parser.add_argument(
        "--notebook",
        action="append",
        default=None,
        help="a notebook of this assignment (repeat; default: all in the gradebook)",
    )
    parser.add_argument("--assignment", default=None, help="Canvas: 'Assignment name (id)'")
    parser.add_argument("--out-of", type=float, default=None, help="rescale the grade to 0..N")
    parser.add_argument(
        "--manual", type=Path, default=None, help="marks.csv to merge into the gradebook first"
    )


def run(args: argparse.Namespace) -> int:
    """Entry point of ``python -m rlcourse export-grades``."""
    try:
        if args.manual is not None:
            from rlcourse.grading.manual import merge_marks

            merged = merge_marks(args.gradebook, args.manual, args.course)
            print(f"merged {merged} mark(s) from {args.manual} into {args.gradebook}")
        warnings = export_grades(
            args.gradebook,
            args.lms,
            args.out,
            roster=args.students,
            course_dir=args.course,
            notebooks=args.notebook,
            assignment=args.assignment,
            out_of=args.out_of,
        )
    except (FileNotFoundError, ValueError) as exc:
        print(f"export-grades: {exc}", file=sys.stderr)
        return 2
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"wrote {args.out} ({args.lms})")
    if args.lms == "canvas":
        print("Canvas's gradebook import takes no comments: send `grade --feedback DIR` files.")
    return 0
