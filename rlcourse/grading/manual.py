"""Answers marked by hand: collect free-text answers, merge the instructor's marks.

A written answer is a cell (usually markdown) of the official notebook whose metadata marks it::

    "metadata": {"rlcourse": {"role": "answer", "question": "3.1", "points": 2}}

The markdown cell just before it is the question's prompt; the answer cell's text as
distributed is its placeholder (an answer left as it was is "not answered"). ``grade`` writes,
beside the gradebook, ``<gradebook>_answers/question-3.1.md``: the prompt, then every student's
answer, side by side, and ``marks.csv``, a template with one row per student and question::

    student,notebook,question,points,max_points,comment

The instructor fills in ``points`` (blank: not marked yet) and ``comment``;
``grade ... --manual marks.csv`` (or ``export-grades ... --manual marks.csv``) adds the marks to
the gradebook in columns of their own (``Q3.1``, ``manual_points``, ``manual_max``,
``total_points``, ``total_max``, ``manual_comments``). The automatic columns are never
changed.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "MANUAL_COLUMNS",
    "Question",
    "collect_answers",
    "course_questions",
    "merge_marks",
    "read_marks",
    "review_path",
    "write_review",
]

ANSWER_ROLE = "answer"
MANUAL_COLUMNS = ("manual_points", "manual_max", "total_points", "total_max", "manual_comments")
NOT_ANSWERED = "(not answered: the answer cell is as it was distributed)"
NO_CELL = "(no answer cell found: its cell metadata was removed; read the notebook by hand)"


@dataclass(frozen=True)
class Question:
    """A question answered in writing, from the official notebook."""

    notebook: str
    question: str  # "3.1"
    points: float
    prompt: str
    placeholder: str


def _source(cell: dict[str, Any]) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else str(src)


def _answer_meta(cell: dict[str, Any]) -> dict[str, Any] | None:
    meta = cell.get("metadata", {})
    rl = meta.get("rlcourse", {}) if isinstance(meta, dict) else {}
    if isinstance(rl, dict) and rl.get("role") == ANSWER_ROLE and rl.get("question") is not None:
        return rl
    return None


def _read(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text(encoding="utf-8"))


def course_questions(course_dir: str | Path) -> dict[str, Question]:
    """Every written-answer question of the official notebooks, by question number."""
    questions: dict[str, Question] = {}
    for path in sorted(Path(course_dir).glob("[0-9][0-9]_*.ipynb")):
        cells = _read(path).get("cells", [])
        prompt = ""
        for cell in cells:
            meta = _answer_meta(cell)
            if meta is None:
                if cell.get("cell_type") == "markdown":
                    prompt = _source(cell)
                continue
            qid = str(meta["question"])
            points = float(meta.get("points", 1))
            if qid in questions:
                raise ValueError(f"{path.name}: question {qid} appears twice in the course")
            if not math.isfinite(points) or points < 0:
                raise ValueError(f"{path.name}: question {qid} has invalid points {points!r}")
            questions[qid] = Question(path.stem, qid, points, prompt.strip(), _source(cell))
    return questions


def collect_answers(
    submissions: str | Path, course_dir: str | Path
) -> dict[str, list[tuple[str, str]]]:
    """Question → ``[(student, answer text)]`` over every submission of its notebook."""
    from rlcourse.grading.submissions import discover

    questions = course_questions(course_dir)
    notebooks = sorted({p.stem for p in Path(course_dir).glob("[0-9][0-9]_*.ipynb")})
    found, _ = discover(submissions, notebooks)
    answers: dict[str, list[tuple[str, str]]] = {q: [] for q in questions}
    for sub in found:
        mine = [q for q in questions.values() if q.notebook == sub.notebook]
        if not mine:
            continue
        try:
            cells = _read(sub.path).get("cells", [])
        except (OSError, ValueError, AttributeError):
            cells = []
        texts: dict[str, str] = {}
        for cell in cells if isinstance(cells, list) else []:
            meta = _answer_meta(cell) if isinstance(cell, dict) else None
            if meta is not None:
                texts[str(meta["question"])] = _source(cell)
        for q in mine:
            text = texts.get(q.question)
            if text is None:
                text = NO_CELL
            elif text.strip() == q.placeholder.strip() or not text.strip():
                text = NOT_ANSWERED
            answers[q.question].append((sub.student, text))
    return answers


def review_path(gradebook: str | Path) -> Path:
    """``grades.csv`` → ``grades_answers/`` beside it."""
    gradebook = Path(gradebook)
    return gradebook.with_name(gradebook.stem + "_answers")


def _quote(text: str) -> str:
    return "\n".join("> " + line if line.strip() else ">" for line in text.strip().splitlines())


def write_review(submissions: str | Path, course_dir: str | Path, folder: str | Path) -> list[Path]:
    """One Markdown review page per question and a ``marks.csv`` template in ``folder``."""
    questions = course_questions(course_dir)
    if not questions:
        return []
    answers = collect_answers(submissions, course_dir)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for qid, q in sorted(questions.items()):
        lines = [
            f"# Question {qid} ({q.notebook}, {q.points:g} points): marked by hand",
            "",
            _quote(q.prompt) if q.prompt else "",
            "",
            f"{len(answers[qid])} answer(s). Enter the marks in `marks.csv` beside this page.",
            "",
        ]
        for student, text in answers[qid]:
            lines += [f"## {student}", "", text.strip(), "", "---", ""]
        path = folder / f"question-{qid}.md"
        path.write_text("\n".join(lines), encoding="utf-8")
        written.append(path)
    template = folder / "marks.csv"
    given = _marks_given(template)  # grading again keeps the marks already entered
    with open(template, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["student", "notebook", "question", "points", "max_points", "comment"])
        for qid, q in sorted(questions.items()):
            for student, _ in answers[qid]:
                points, comment = given.pop((student, qid), ("", ""))
                writer.writerow([student, q.notebook, qid, points, f"{q.points:g}", comment])
        for (student, qid), (points, comment) in sorted(given.items()):  # kept, never dropped
            notebook = questions[qid].notebook if qid in questions else ""
            top = f"{questions[qid].points:g}" if qid in questions else ""
            writer.writerow([student, notebook, qid, points, top, comment])
    written.append(template)
    return written


def _marks_given(path: Path) -> dict[tuple[str, str], tuple[str, str]]:
    """(student, question) → (points, comment) of the rows of an earlier ``marks.csv`` that
    hold a mark or a comment; nothing if there is none."""
    if not path.is_file():
        return {}
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return {
        (row.get("student") or "", row.get("question") or ""): (
            (row.get("points") or "").strip(),
            (row.get("comment") or "").strip(),
        )
        for row in rows
        if (row.get("points") or "").strip() or (row.get("comment") or "").strip()
    }


def read_marks(
    path: str | Path, questions: dict[str, Question]
) -> dict[tuple[str, str], tuple[float | None, str]]:
    """``marks.csv`` as (student, question) → (points or None if blank, comment), checked."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found (the marks CSV: student,question,points,...)")
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.DictReader(f)
        missing = {"student", "question", "points"} - set(reader.fieldnames or [])
        if missing:
            raise ValueError(
                f"{path}: missing column(s) {', '.join(sorted(missing))}; expected "
                "student,notebook,question,points,max_points,comment (the marks.csv template)"
            )
        marks: dict[tuple[str, str], tuple[float | None, str]] = {}
        for line, row in enumerate(reader, start=2):
            student, qid = (row.get("student") or "").strip(), (row.get("question") or "").strip()
            where = f"{path}, line {line}"
            if qid not in questions:
                known = ", ".join(sorted(questions)) or "none"
                raise ValueError(f"{where}: no question {qid!r} in the course (known: {known})")
            if (student, qid) in marks:
                raise ValueError(f"{where}: a second mark for {student}, question {qid}")
            raw = (row.get("points") or "").strip()
            points = None
            if raw:
                try:
                    points = float(raw)
                except ValueError:
                    raise ValueError(f"{where}: points {raw!r} is not a number") from None
                top = questions[qid].points
                if not (math.isfinite(points) and 0 <= points <= top):
                    raise ValueError(f"{where}: points {raw} outside 0..{top:g} for {qid}")
            marks[(student, qid)] = (points, (row.get("comment") or "").strip())
    return marks


def _fmt(x: float) -> str:
    return f"{x:g}"


def merge_marks(gradebook: str | Path, marks_csv: str | Path, course_dir: str | Path) -> int:
    """Add the marks of ``marks_csv`` to ``gradebook`` (rewritten in place); returns how many.

    Merging again replaces the earlier manual columns; the automatic columns stay as they are.
    """
    questions = course_questions(course_dir)
    if not questions:
        raise ValueError(f"the course in {course_dir} has no questions marked by hand")
    marks = read_marks(marks_csv, questions)
    path = Path(gradebook)
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        fields = list(reader.fieldnames or [])
        rows = list(reader)
    manual = {f"Q{q}" for q in questions} | set(MANUAL_COLUMNS)
    auto_fields = [c for c in fields if c not in manual]
    present = {(r["student"], r["notebook"]) for r in rows if r.get("status") != "stray"}
    for (student, qid), _ in marks.items():
        if (student, questions[qid].notebook) not in present:
            raise ValueError(
                f"{marks_csv}: {student} has no {questions[qid].notebook} row in {path}; "
                "check the student's folder name"
            )
    qcols = [f"Q{q}" for q in sorted(questions)]
    for row in rows:
        mine = [q for q in questions.values() if q.notebook == row.get("notebook")]
        for q in questions.values():
            row[f"Q{q.question}"] = ""
        if row.get("status") == "stray" or not mine:
            row.update(dict.fromkeys(MANUAL_COLUMNS, ""))
            continue
        got, comments = 0.0, []
        for q in mine:
            points, comment = marks.get((row["student"], q.question), (None, ""))
            row[f"Q{q.question}"] = "" if points is None else _fmt(points)
            got += points or 0.0
            if comment or points is not None:
                shown = "not marked" if points is None else f"{_fmt(points)}/{_fmt(q.points)}"
                comments.append(f"{q.question} ({shown}): {comment}".rstrip(": "))
        top = sum(q.points for q in mine)
        row["manual_points"], row["manual_max"] = _fmt(got), _fmt(top)
        row["total_points"] = _fmt(float(row.get("points") or 0) + got)
        row["total_max"] = _fmt(float(row.get("max_points") or 0) + top)
        row["manual_comments"] = " | ".join(comments)
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, [*auto_fields, *qcols, *MANUAL_COLUMNS], extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    return sum(1 for points, _ in marks.values() if points is not None)
