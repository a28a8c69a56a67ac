"""Build the student notebooks in ``course/`` from the instructor notebooks in ``solutions/``.

``python -m rlcourse build-course`` (or :func:`build_course`) reads every
``solutions/NN_name.ipynb`` and writes ``course/NN_name.ipynb``:

- each ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` region of an exercise cell becomes
  ``raise NotImplementedError("Exercise N.M: ...")`` at the region's indentation (the ``def``
  line and docstring above the region stay);
- outputs and execution counts are cleared, run-time cell metadata is dropped;
- every cell gets the grading metadata the grader reads (below), check cells are locked.

How the build knows a cell's role
---------------------------------
In ``solutions/``, mark each code cell with ``cell.metadata["rlcourse"] = {"role": ROLE}``,
ROLE one of ``setup`` (imports), ``exercise`` (holds the solution region; also give
``"exercise": "<function name>"``), ``check`` (calls ``rlcourse.checks.check_<name>(<name>)``),
``use`` (trains, simulates, plots) and ``summary`` (the last code cell, calling
``rlcourse.checks.summary(globals(), notebook="NN_name")``). An exercise cell may also give
``"todo"``, the text of its ``NotImplementedError`` (default: the exercise's title). Unmarked
code cells are classified from their source (solution region → exercise, ``check_<name>(`` →
check, ``summary(`` → summary, code before the first exercise → setup, else use).

The build refuses (``BuildError``, naming the notebook and cell) a notebook where an exercise
is not in ``rlcourse.checks.EXERCISES`` for that notebook, an exercise of the notebook has no
cell or two, a solution region is unbalanced or outside an exercise cell, the first code cell
after an exercise cell is not its check cell, a check cell has no exercise before it, or the
summary cell is missing, not last, or names another notebook.

Metadata written to ``course/`` (contract, read by the grader)
----------------------------------------------------------------
- notebook: ``metadata["rlcourse"] = {"notebook": "02_dqn", "course": "rlcourse"}``;
- code cells: ``metadata["rlcourse"] = {"role": ...}``, exercise and check cells add
  ``"exercise"`` and ``"number"``;
- exercise cells: nbgrader ``{"grade": false, "grade_id": "exercise_<name>", "locked": false,
  "solution": true, "task": false, "schema_version": 3}``;
- check cells: nbgrader ``{"grade": true, "grade_id": "check_<name>", "locked": true,
  "points": P, "solution": false, "task": false, "schema_version": 3}`` and
  ``"editable": false, "deletable": false``.
- a check cell's ``"partial"`` (mistake → points, see :mod:`.partial`) is kept in its
  ``metadata["rlcourse"]``: partial credit for a mistake the check names;
- written-answer cells (markdown, marked in ``solutions/`` with ``{"role": "answer",
  "question": "3.1", "points": 2}``, optionally ``"placeholder"``): ``metadata["rlcourse"]``
  ``{"role": "answer", "question": ..., "points": ...}`` and nbgrader's manually graded
  answer ``{"grade": true, "grade_id": "answer_3_1", "locked": false, "points": P,
  "solution": true, "task": false, "schema_version": 3}`` (nbgrader's ids allow letters,
  digits, ``_`` and ``-`` only, so any other character of the number becomes ``_``); the
  solution's model answer is replaced by the placeholder (default ``*Write your answer
  here.*``).

The solution notebooks carry the same nbgrader cell metadata (the build writes it into
``solutions/`` too, changing nothing else), so ``nbgrader generate_assignment`` works from
``solutions/``.

The output is deterministic: the same solutions give byte-identical course files.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import nbformat

from rlcourse.grading.partial import read_partial

__all__ = [
    "BuildError",
    "ROLES",
    "build_course",
    "build_notebook",
    "solution_in_step",
    "solutions_out_of_step",
    "configure",
    "run",
    "strip_solutions",
]

BEGIN_SOLUTION = "### BEGIN SOLUTION"
END_SOLUTION = "### END SOLUTION"
ROLES = ("setup", "exercise", "check", "use", "summary")
NOTEBOOK_GLOB = "[0-9][0-9]_*.ipynb"
NBGRADER_SCHEMA = 3
KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
KEPT_CELL_METADATA = ("tags",)  # everything else (execution timings, collapsed, ...) is dropped
ANSWER_PLACEHOLDER = "*Write your answer here.*"  # a written answer's cell in course/

_DEF_RE = re.compile(r"^\s*def\s+([A-Za-z_]\w*)\s*\(", re.MULTILINE)
_CHECK_RE = re.compile(r"\bcheck_([A-Za-z_]\w*)\s*\(")
_SUMMARY_RE = re.compile(r"\bsummary\s*\(")


class BuildError(ValueError):
    """A solution notebook cannot be turned into a student notebook; the message says why."""


@dataclass(frozen=True)
class _Exercise:
    name: str
    number: str
    title: str
    points: float


def _field(info: Any, key: str, default: Any = None) -> Any:
    """Read ``key`` from an EXERCISES entry, whether it is a mapping or an object."""
    if isinstance(info, Mapping):
        return info.get(key, default)
    return getattr(info, key, default)


def _load_exercises(exercises: Mapping[str, Any] | None) -> Mapping[str, Any]:
    if exercises is not None:
        return exercises
    from rlcourse.checks import EXERCISES  # imported late: the checks import torch

    return EXERCISES


def _exercises_of(notebook: str, exercises: Mapping[str, Any]) -> dict[str, _Exercise]:
    found: dict[str, _Exercise] = {}
    for name, info in exercises.items():
        if _field(info, "notebook") != notebook:
            continue
        points = _field(info, "points", 1)
        found[name] = _Exercise(
            name=name,
            number=str(_field(info, "number")),
            title=str(_field(info, "title", name)),
            points=int(points) if float(points).is_integer() else float(points),
        )
    numbers = [ex.number for ex in found.values()]
    if len(set(numbers)) != len(numbers):
        raise BuildError(f"{notebook}: exercise numbers are not unique: {numbers}")
    return found


def _placeholder(indent: str, number: str, todo: str) -> list[str]:
    message = json.dumps(f"Exercise {number}: {todo}", ensure_ascii=False)
    return [f"{indent}# YOUR CODE HERE", f"{indent}raise NotImplementedError({message})"]


def strip_solutions(source: str, number: str, todo: str, *, where: str = "cell") -> str:
    """Replace every solution region of ``source`` by a ``NotImplementedError`` placeholder.

    The placeholder keeps the indentation of the ``### BEGIN SOLUTION`` line, so a region
    inside a function body stays inside it.

    Raises
    ------
    BuildError
        When a region is not closed, an end marker has no begin, or there is no region.
    """
    out: list[str] = []
    inside = False
    regions = 0
    for lineno, line in enumerate(source.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith(BEGIN_SOLUTION):
            if inside:
                raise BuildError(f"{where}, line {lineno}: nested '{BEGIN_SOLUTION}'")
            inside = True
            regions += 1
            indent = line[: len(line) - len(line.lstrip())]
            out.extend(_placeholder(indent, number, todo))
        elif stripped.startswith(END_SOLUTION):
            if not inside:
                raise BuildError(f"{where}, line {lineno}: '{END_SOLUTION}' without a begin")
            inside = False
        elif not inside:
            out.append(line)
    if inside:
        raise BuildError(f"{where}: '{BEGIN_SOLUTION}' is never closed by '{END_SOLUTION}'")
    if regions == 0:
        raise BuildError(f"{where}: an exercise cell needs a '{BEGIN_SOLUTION}' region")
    return "\n".join(out)


def _has_solution(source: str) -> bool:
    return BEGIN_SOLUTION in source or END_SOLUTION in source


def _infer_role(source: str, seen_exercise: bool) -> str:
    if _has_solution(source):
        return "exercise"
    if _CHECK_RE.search(source):
        return "check"
    if _SUMMARY_RE.search(source):
        return "summary"
    return "use" if seen_exercise else "setup"


def _exercise_name(source: str, known: Mapping[str, _Exercise], where: str) -> str:
    names = [n for n in _DEF_RE.findall(source) if n in known]
    if len(names) != 1:
        raise BuildError(
            f"{where}: cannot tell which exercise this cell is; set "
            'metadata["rlcourse"]["exercise"] to one of ' + ", ".join(known)
        )
    return names[0]


def _classify(nb: Any, notebook: str, known: Mapping[str, _Exercise]) -> list[dict[str, Any]]:
    """The rlcourse metadata of every cell (``{}`` for markdown/raw), validated."""
    labels: list[dict[str, Any]] = []
    seen_exercise = False
    questions: set[str] = set()
    for index, cell in enumerate(nb.cells):
        where = f"{notebook}.ipynb, cell {index}"
        if cell.cell_type != "code":
            if _has_solution(cell.source):
                raise BuildError(f"{where}: a solution region outside a code cell")
            labels.append(_answer_label(cell, where, questions))
            continue
        meta = dict(cell.metadata.get("rlcourse", {}))
        role = meta.get("role") or _infer_role(cell.source, seen_exercise)
        if role not in ROLES:
            raise BuildError(f"{where}: unknown role {role!r}; use one of {', '.join(ROLES)}")
        label: dict[str, Any] = {"role": role}
        if role == "exercise":
            name = meta.get("exercise") or _exercise_name(cell.source, known, where)
            if name not in known:
                raise BuildError(
                    f"{where}: exercise {name!r} is not one of this notebook's exercises in "
                    f"rlcourse.checks.EXERCISES ({', '.join(known) or 'none'})"
                )
            if "number" in meta and str(meta["number"]) != known[name].number:
                raise BuildError(
                    f"{where}: {name} is exercise {known[name].number}, not {meta['number']}"
                )
            label.update(exercise=name, number=known[name].number)
            label["todo"] = str(meta.get("todo") or known[name].title)
            seen_exercise = True
        elif _has_solution(cell.source):
            raise BuildError(f"{where}: a solution region in a {role!r} cell")
        elif role == "check":
            called = _CHECK_RE.findall(cell.source)
            name = meta.get("exercise") or (called[0] if called else None)
            if name not in known or name not in called:
                raise BuildError(f"{where}: a check cell must call check_<exercise>(<exercise>)")
            label.update(exercise=name, number=known[name].number)
            if "partial" in meta:
                try:
                    label["partial"] = read_partial(meta["partial"], known[name].points, where)
                except ValueError as exc:
                    raise BuildError(str(exc)) from None
        labels.append(label)
    _validate_order(labels, notebook, known)
    return labels


def _answer_label(cell: Any, where: str, seen: set[str]) -> dict[str, Any]:
    """The label of a written-answer cell (``{}`` for any other markdown or raw cell)."""
    meta = cell.metadata.get("rlcourse", {})
    if not isinstance(meta, dict) or meta.get("role") != "answer":
        return {}
    question = str(meta.get("question", "")).strip()
    if not question:
        raise BuildError(f'{where}: an answer cell needs its question number, e.g. "3.1"')
    if question in seen:
        raise BuildError(f"{where}: a second answer cell for question {question}")
    seen.add(question)
    points = meta.get("points", 1)
    if isinstance(points, bool) or not isinstance(points, int | float) or not points >= 0:
        raise BuildError(f"{where}: question {question} has points {points!r}; give a number ≥ 0")
    placeholder = meta.get("placeholder", ANSWER_PLACEHOLDER)
    return {"role": "answer", "question": question, "points": points, "placeholder": placeholder}


def _validate_order(
    labels: list[dict[str, Any]], notebook: str, known: Mapping[str, _Exercise]
) -> None:
    code = [(i, lab) for i, lab in enumerate(labels) if lab and lab["role"] != "answer"]
    where = f"{notebook}.ipynb"
    if not code or code[0][1]["role"] != "setup":
        raise BuildError(f"{where}: the first code cell must be a setup cell (the imports)")
    exercise_cells: dict[str, int] = {}
    check_cells: dict[str, int] = {}
    for pos, (index, lab) in enumerate(code):
        name = lab.get("exercise")
        if lab["role"] == "exercise":
            if name in exercise_cells:
                raise BuildError(f"{where}, cell {index}: a second exercise cell for {name}")
            exercise_cells[name] = index
            after = code[pos + 1][1] if pos + 1 < len(code) else {}
            if after.get("role") != "check" or after.get("exercise") != name:
                raise BuildError(
                    f"{where}, cell {index}: the code cell after exercise {name} must be its "
                    f"check cell calling rlcourse.checks.check_{name}({name})"
                )
        elif lab["role"] == "check":
            if name in check_cells:
                raise BuildError(f"{where}, cell {index}: a second check cell for {name}")
            if name not in exercise_cells:
                raise BuildError(f"{where}, cell {index}: check_{name} before its exercise cell")
            check_cells[name] = index
    missing = [name for name in known if name not in exercise_cells]
    if missing:
        raise BuildError(f"{where}: no exercise cell for {', '.join(missing)}")
    summaries = [index for index, lab in code if lab["role"] == "summary"]
    if summaries != [code[-1][0]]:
        raise BuildError(
            f"{where}: the last code cell, and only it, must be the summary cell calling "
            f'rlcourse.checks.summary(globals(), notebook="{notebook}")'
        )


def _nbgrader(label: dict[str, Any], exercise: _Exercise | None) -> dict[str, Any] | None:
    if label.get("role") == "answer":  # nbgrader's "manually graded answer"
        return {
            "grade": True,
            # nbgrader's ids allow letters, digits, _ and - only: question "3.1" → answer_3_1
            "grade_id": "answer_" + re.sub(r"[^A-Za-z0-9_-]", "_", str(label["question"])),
            "locked": False,
            "points": label["points"],
            "schema_version": NBGRADER_SCHEMA,
            "solution": True,
            "task": False,
        }
    if label.get("role") == "exercise":
        return {
            "grade": False,
            "grade_id": f"exercise_{label['exercise']}",
            "locked": False,
            "schema_version": NBGRADER_SCHEMA,
            "solution": True,
            "task": False,
        }
    if label.get("role") == "check" and exercise is not None:
        return {
            "grade": True,
            "grade_id": f"check_{label['exercise']}",
            "locked": True,
            "points": exercise.points,
            "schema_version": NBGRADER_SCHEMA,
            "solution": False,
            "task": False,
        }
    return None


def build_notebook(
    nb: Any, notebook: str, exercises: Mapping[str, Any] | None = None
) -> nbformat.NotebookNode:
    """The student version of one solution notebook (``nb`` is not changed).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The solution notebook, as read by ``nbformat.read(..., as_version=4)``.
    notebook : str
        Its name without extension, e.g. ``"02_dqn"``.
    exercises : mapping, optional
        Name → info with ``notebook``, ``number``, ``title``, ``points``; default
        ``rlcourse.checks.EXERCISES``.
    """
    known = _exercises_of(notebook, _load_exercises(exercises))
    if not known:
        raise BuildError(f"{notebook}.ipynb: rlcourse.checks.EXERCISES has no exercises for it")
    labels = _classify(nb, notebook, known)
    summary_cell = next(
        c for c, lab in zip(nb.cells, labels, strict=True) if lab.get("role") == "summary"
    )
    if f'"{notebook}"' not in summary_cell.source and f"'{notebook}'" not in summary_cell.source:
        raise BuildError(f'{notebook}.ipynb: the summary cell must pass notebook="{notebook}"')

    cells = []
    used_ids: set[str] = set()
    for index, (cell, label) in enumerate(zip(nb.cells, labels, strict=True)):
        source = cell.source
        if label.get("role") == "exercise":
            where = f"{notebook}.ipynb, cell {index}"
            source = strip_solutions(source, label["number"], label["todo"], where=where)
        elif label.get("role") == "answer":  # the model answer stays in solutions/
            source = label["placeholder"]
        metadata = {k: cell.metadata[k] for k in KEPT_CELL_METADATA if k in cell.metadata}
        if label:
            metadata["rlcourse"] = {
                k: v for k, v in label.items() if k not in ("todo", "placeholder")
            }
            grading = _nbgrader(label, known.get(label.get("exercise", "")))
            if grading is not None:
                metadata["nbgrader"] = grading
            if label["role"] == "check":
                metadata["editable"] = False
                metadata["deletable"] = False
        if cell.cell_type == "code":
            new = nbformat.v4.new_code_cell(source=source, metadata=metadata)
        elif cell.cell_type == "markdown":
            new = nbformat.v4.new_markdown_cell(source=source, metadata=metadata)
            if "attachments" in cell:
                new["attachments"] = cell["attachments"]
        else:
            new = nbformat.v4.new_raw_cell(source=source, metadata=metadata)
        cell_id = str(cell.get("id") or "")
        if not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", cell_id) or cell_id in used_ids:
            cell_id = f"{notebook}-{index:03d}"  # deterministic, unlike nbformat's random ids
        used_ids.add(cell_id)
        new["id"] = cell_id
        cells.append(new)

    course = nbformat.v4.new_notebook(cells=cells)
    course.nbformat, course.nbformat_minor = 4, 5
    course.metadata = nbformat.from_dict(
        {
            "kernelspec": KERNELSPEC,
            # JupyterLab writes the kernel's language_info into the notebook when the kernel
            # connects: anything else (e.g. a bare {"name": "python"}) marks the notebook as
            # modified as soon as it opens. Keep what the course's kernel reported.
            "language_info": nb.metadata.get("language_info") or {"name": "python"},
            "rlcourse": {"course": "rlcourse", "notebook": notebook},
        }
    )
    nbformat.validate(course)
    return course


def solution_in_step(
    nb: Any, notebook: str, exercises: Mapping[str, Any] | None = None
) -> nbformat.NotebookNode:
    """A copy of the solution notebook whose cells carry the nbgrader metadata of course/.

    So ``nbgrader generate_assignment`` works from ``solutions/`` (its solution regions sit in
    cells nbgrader knows as solution cells) and nbgrader's points are the course's.
    """
    known = _exercises_of(notebook, _load_exercises(exercises))
    labels = _classify(nb, notebook, known)
    out = nbformat.from_dict(json.loads(json.dumps(nb)))
    for cell, label in zip(out.cells, labels, strict=True):
        grading = _nbgrader(label, known.get(label.get("exercise", ""))) if label else None
        if grading is None:
            cell.metadata.pop("nbgrader", None)
        else:
            cell.metadata["nbgrader"] = grading
    return out


def solutions_out_of_step(
    solutions_dir: str | Path = "solutions", exercises: Mapping[str, Any] | None = None
) -> dict[Path, str]:
    """Solution file → its text with the nbgrader metadata in step, for the files that lag."""
    exercises = _load_exercises(exercises)
    lagging = {}
    for path in _solution_paths(Path(solutions_dir)):
        raw = path.read_text(encoding="utf-8")
        text = _dumps(solution_in_step(nbformat.reads(raw, as_version=4), path.stem, exercises))
        if text != raw:
            lagging[path] = text
    return lagging


def _dumps(nb: nbformat.NotebookNode) -> str:
    return nbformat.writes(nb, version=4).rstrip("\n") + "\n"


def _solution_paths(solutions_dir: Path) -> list[Path]:
    paths = sorted(solutions_dir.glob(NOTEBOOK_GLOB))
    if not paths:
        raise BuildError(f"no notebooks named NN_name.ipynb in {solutions_dir}")
    return paths


def render_course(
    solutions_dir: str | Path, exercises: Mapping[str, Any] | None = None
) -> dict[str, str]:
    """File name → text of every student notebook built from ``solutions_dir``."""
    exercises = _load_exercises(exercises)
    rendered: dict[str, str] = {}
    for path in _solution_paths(Path(solutions_dir)):
        try:
            nb = nbformat.read(path, as_version=4)
        except Exception as exc:  # nbformat raises several kinds of error for a broken file
            raise BuildError(f"{path}: not a readable notebook ({exc})") from exc
        rendered[path.name] = _dumps(build_notebook(nb, path.stem, exercises))
    return rendered


def build_course(
    solutions_dir: str | Path = "solutions",
    course_dir: str | Path = "course",
    *,
    exercises: Mapping[str, Any] | None = None,
) -> list[Path]:
    """Write ``course_dir/NN_name.ipynb`` for every ``solutions_dir/NN_name.ipynb``.

    Student notebooks whose solution no longer exists are removed. Everything is built and
    validated before anything is written, so a failing build leaves ``course_dir`` as it was.
    The solution notebooks get the course's nbgrader cell metadata (:func:`solution_in_step`).

    Returns
    -------
    list of Path
        The files written, in name order.
    """
    rendered = render_course(solutions_dir, exercises)
    for path, text in solutions_out_of_step(solutions_dir, exercises).items():
        path.write_bytes(text.encode("utf-8"))  # nbgrader metadata only; nothing else changes
    course_dir = Path(course_dir)
    course_dir.mkdir(parents=True, exist_ok=True)
    for stale in course_dir.glob(NOTEBOOK_GLOB):
        if stale.name not in rendered:
            stale.unlink()
    written = []
    for name, text in rendered.items():
        target = course_dir / name
        target.write_bytes(text.encode("utf-8"))
        written.append(target)
    return written


def outdated(
    solutions_dir: str | Path = "solutions",
    course_dir: str | Path = "course",
    *,
    exercises: Mapping[str, Any] | None = None,
) -> list[str]:
    """Names of the course files that differ from a fresh build (missing or extra included)."""
    rendered = render_course(solutions_dir, exercises)
    course_dir = Path(course_dir)
    names = sorted(set(rendered) | {p.name for p in course_dir.glob(NOTEBOOK_GLOB)})
    stale = []
    for name in names:
        target = course_dir / name
        if name not in rendered or not target.exists():
            stale.append(name)
        elif target.read_bytes() != rendered[name].encode("utf-8"):
            stale.append(name)
    return stale


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``python -m rlcourse build-course``."""
    parser.add_argument("--solutions", default="solutions", help="instructor notebooks (input)")
    parser.add_argument("--course", default="course", help="student notebooks (output)")
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 if course/ differs from a fresh build",
    )


def run(args: argparse.Namespace) -> int:
    """Build (or with ``--check`` verify) the student notebooks; 0 on success."""
    try:
        if args.check:
            stale = [Path(args.course) / name for name in outdated(args.solutions, args.course)]
            stale += list(solutions_out_of_step(args.solutions))  # nbgrader metadata lags
            for path in stale:
                print(f"out of date: {path}")
            if stale:
                print("run `python -m rlcourse build-course` to rebuild", file=sys.stderr)
                return 1
            print(f"{args.course}/ is up to date with {args.solutions}/")
            return 0
        for path in build_course(args.solutions, args.course):
            print(f"wrote {path}")
    except BuildError as exc:
        print(f"build-course: {exc}", file=sys.stderr)
        return 2
    return 0
