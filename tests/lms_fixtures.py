"""Realistic Moodle and Canvas exports of a small class, built from the synthetic course.

The course is the synthetic ``01_concepts`` of ``test_grading`` (1.2 quadratic_reward, 2
points; 1.4 epsilon_greedy, 3 points) plus one question answered in writing (``1.5``, 2
points), marked as the answer cells of the course are marked.
"""

from __future__ import annotations

import copy
import functools
import io
import json
import zipfile
from pathlib import Path

import nbformat
from test_grading import GOOD_EG, GOOD_QR, NB, WRONG_EG, WRONG_QR, course_notebook

QUESTION = "1.5"
PROMPT = "**Question 1.5.** Why does SARSA walk further from the cliff than Q-learning?"
PLACEHOLDER = "*Write your answer here.*"


def course_with_question() -> nbformat.NotebookNode:
    """The course notebook with a written-answer question after exercise 1.2's check."""
    return copy.deepcopy(_course())


@functools.cache
def _course() -> nbformat.NotebookNode:
    nb = course_notebook()  # one build: the cell ids stay the same for every student
    where = next(
        i for i, c in enumerate(nb.cells) if c.metadata.get("rlcourse", {}).get("role") == "check"
    )
    prompt = nbformat.v4.new_markdown_cell(PROMPT)
    prompt["id"] = "q15-prompt"
    answer = nbformat.v4.new_markdown_cell(
        PLACEHOLDER,
        metadata={"rlcourse": {"role": "answer", "question": QUESTION, "points": 2}},
    )
    answer["id"] = "q15-answer"
    nb.cells[where + 1 : where + 1] = [prompt, answer]
    return nb


def write_course(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    nbformat.write(course_with_question(), folder / f"{NB}.ipynb")
    return folder


def student(qr: str | None = GOOD_QR, eg: str | None = GOOD_EG, answer: str | None = None) -> bytes:
    """A student's saved notebook (JSON bytes)."""
    nb = course_with_question()
    for cell in nb.cells:
        rl = cell.metadata.get("rlcourse", {})
        if rl.get("role") == "exercise":
            new = {"quadratic_reward": qr, "epsilon_greedy": eg}[rl["exercise"]]
            if new is not None:
                cell.source = new
        if rl.get("role") == "answer" and answer is not None:
            cell.source = answer
    return nbformat.writes(nb).encode("utf-8")


def honest() -> bytes:
    return student(answer="SARSA learns the value of its ε-greedy policy, which may slip.")


def wrong() -> bytes:
    return student(WRONG_QR, WRONG_EG, answer="No idea.")


def no_metadata(data: bytes) -> bytes:
    """The same notebook with its notebook-level metadata gone (only the file name helps)."""
    nb = json.loads(data)
    nb["metadata"] = {}
    return json.dumps(nb).encode("utf-8")


def _zip(entries: list[tuple[str, bytes, tuple[int, ...]]]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data, when in entries:
            zf.writestr(zipfile.ZipInfo(name, date_time=when), data)
    return buf.getvalue()


EARLY, LATE = (2026, 3, 1, 10, 0, 0), (2026, 3, 2, 18, 30, 0)


def moodle_export() -> bytes:
    """Moodle "download all submissions": folders of both naming eras, a flat file, strays."""
    return _zip(
        [
            ("Zoë Ångström_101_assignsubmission_file/01_concepts.ipynb", honest(), EARLY),
            ("Bob Wrong_102_assignsubmission_file_/01_concepts.ipynb", wrong(), EARLY),
            # a name with no Latin letters, a renamed notebook (found by metadata), a PDF
            ("王芳_103_assignsubmission_file/concepts final.ipynb", honest(), EARLY),
            ("王芳_103_assignsubmission_file/notes.pdf", b"%PDF-1.4 notes", EARLY),
            # two uploads of the same notebook: the later one counts
            ("Dup Student_104_assignsubmission_file/01_concepts.ipynb", wrong(), EARLY),
            ("Dup Student_104_assignsubmission_file/01_concepts (1).ipynb", honest(), LATE),
            ("Eve Text_105_assignsubmission_onlinetext_/onlinetext.html", b"<p>hi</p>", EARLY),
            ("Flat Person_106_assignsubmission_file_01_concepts.ipynb", honest(), EARLY),
            ("stray.txt", b"left here by someone", EARLY),
        ]
    )


def canvas_export() -> bytes:
    """Canvas "download submissions": LATE flag, resubmission -1, mangled names, strays."""
    return _zip(
        [
            ("angstromzoe_2001_9001_01_concepts.ipynb", honest(), EARLY),
            ("wrongbob_LATE_2002_9002_01_concepts.ipynb", wrong(), EARLY),
            # Canvas drops letters outside ASCII: 王芳's sortable name leaves nothing
            ("_2003_9003_concepts_final.ipynb", honest(), EARLY),
            ("_2003_9004_notes.pdf", b"%PDF-1.4 notes", EARLY),
            ("dupstudent_2004_9005_01_concepts.ipynb", wrong(), EARLY),
            ("dupstudent_2004_9010_01_concepts-1.ipynb", honest(), EARLY),
            # renamed and stripped of its metadata: nothing says which notebook it is
            ("lostmetajo_2005_9011_my_work.ipynb", no_metadata(honest()), EARLY),
            ("readme.txt", b"not a submission", EARLY),
        ]
    )
