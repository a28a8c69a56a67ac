"""The program Gradescope's ``run_autograder`` starts: grade one submission, write results.json.

Paths follow Gradescope's autograder layout under ``$RLCOURSE_AUTOGRADER_ROOT`` (default
``/autograder``, changed by the tests): the official notebooks in ``source/course/``, the
assignment's settings in ``source/rlcourse-autograder.json``, the student's upload in
``submission/`` (any folder depth), the result in ``results/results.json``.

Every notebook of the upload is identified as in ``collect`` (metadata, then file name) and
graded by :func:`rlcourse.grading.grade.grade_class`, the same code and decisions as
``rlcourse grade``. One Gradescope test per exercise of the assignment's notebooks: score,
max_score, status and the check's full message as its output.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

__all__ = ["SANDBOX", "grade_upload", "main", "results_document"]

ROOT_VARIABLE = "RLCOURSE_AUTOGRADER_ROOT"
CONFIG = "rlcourse-autograder.json"
# The OS sandbox of `rlcourse grade --sandbox`: "auto" runs each kernel under bubblewrap where
# the image allows it and grades unsandboxed otherwise (with a warning in every row's record).
SANDBOX = "auto"


def _first_line(text: str) -> str:
    from rlcourse.checks.feedback import headline

    return headline(text)


def results_document(
    rows: list[Any], notebooks: list[str], course: dict[str, Any], visibility: str, seconds: float
) -> dict[str, Any]:
    """Gradescope's results.json for the graded ``rows`` of one upload."""
    tests: list[dict[str, Any]] = []
    lines: list[str] = []
    by_notebook = {r.notebook: r for r in rows if r.status != "stray"}
    for name in notebooks:
        row = by_notebook.get(name)
        for ex in course[name].exercises:
            graded = None
            if row is not None:
                graded = next((e for e in row.exercises if e.name == ex.name), None)
            score = 0.0
            if row is None:
                status, output = "missing", f"{name}.ipynb was not in your submission"
            elif row.status != "graded":
                status, output = "error", f"{name}.ipynb could not be graded: {row.error}"
            elif graded is None:
                status, output = "missing", "not found"
            else:  # partial credit included (a fail may earn some points)
                status, output, score = graded.status, graded.message, float(graded.points)
                if status != "pass" and graded.reason != _first_line(graded.message):
                    output = f"{graded.reason}\n\n{graded.message}".strip()
            tests.append(
                {
                    "name": f"{ex.number} {ex.name}",
                    "number": ex.number,
                    "score": score,
                    "max_score": float(ex.points),
                    "status": "passed" if status == "pass" else "failed",
                    "output": output if status == "pass" else f"{status}: {output}",
                    "visibility": visibility,
                }
            )
        if row is not None:
            lines.append(f"{name}: {row.points:g}/{row.max_points:g} points")
    for r in rows:
        if r.status == "stray":
            lines.append(f"not graded: {Path(r.file).name}: {r.error}")
    for r in rows:
        lines.extend(f"note ({r.notebook}): {n}" for n in r.notes)
    return {
        "score": sum(t["score"] for t in tests),
        "execution_time": round(seconds, 1),
        "output": "\n".join(lines) or "no notebook of the course was found in the submission",
        "visibility": visibility,
        "stdout_visibility": "hidden",
        "tests": tests,
    }


def grade_upload(root: Path) -> dict[str, Any]:
    """Grade ``root/submission`` against ``root/source``; return the results document."""
    from rlcourse.grading.grade import grade_class
    from rlcourse.grading.types import Settings
    from rlcourse.lms.collect import identify_notebook

    began = time.monotonic()
    source = root / "source"
    config = json.loads((source / CONFIG).read_text(encoding="utf-8"))
    course_dir = source / "course"
    known = sorted(p.stem for p in course_dir.glob("[0-9][0-9]_*.ipynb"))
    notebooks = config.get("notebooks") or known
    with tempfile.TemporaryDirectory(prefix="rlcourse-gradescope-") as tmp:
        student = Path(tmp) / "class" / "submission"
        student.mkdir(parents=True)
        files = sorted(p for p in (root / "submission").rglob("*") if p.is_file())
        for path in files:
            if any(part.startswith(".") or part == "__MACOSX" for part in path.parts):
                continue
            name = identify_notebook(path.read_bytes(), path.name, known)
            target = student / (f"{name}.ipynb" if name else path.name)
            if target.exists():  # two uploads of one notebook: the later path wins, noted
                target = student / path.name
            shutil.copyfile(path, target)
        settings = Settings(**config.get("settings", {}))
        rows, course, _meta = grade_class(
            student.parent,
            course_dir,
            jobs=1,
            settings=settings,
            progress=False,
            sandbox=SANDBOX,
        )
    return results_document(
        rows, notebooks, course, config.get("visibility", "visible"), time.monotonic() - began
    )


def main() -> int:
    """Grade, and always leave a results.json (a failure is a 0 with the reason)."""
    root = Path(os.environ.get(ROOT_VARIABLE, "/autograder"))
    results = root / "results"
    results.mkdir(parents=True, exist_ok=True)
    try:
        document = grade_upload(root)
        status = 0
    except Exception as exc:  # noqa: BLE001 - the student must see a result, not a crash
        traceback.print_exc()
        document = {
            "score": 0.0,
            "output": f"the autograder could not grade this submission: {exc!r}; "
            "tell your instructor",
            "tests": [],
        }
        status = 1
    (results / "results.json").write_text(json.dumps(document, indent=1), encoding="utf-8")
    return status


if __name__ == "__main__":
    sys.exit(main())
