"""Grade one submission: run it in a fresh kernel, decide each exercise in the grader.

The student's notebook (with the official check cells restored, :mod:`.restore`) runs cell
by cell in its own kernel (:mod:`.kernel`). When the kernel reaches an exercise's check cell,
the grader first calls the official ``rlcourse.checks.check_<name>`` *in the grader process*
with a :class:`RemoteFunction` standing for the student's function: every call the check makes
goes to the kernel, runs there on the student's definition, and comes back as plain data.
The check compares in the grader, so nothing the student's code does in the kernel (patching
the checks, numpy or builtins, printing success lines, exiting, looping) can make it pass.
Then the official check cell runs in the kernel too, so the rest of the notebook behaves as it
does for the student.
"""

from __future__ import annotations

import contextlib
import io
import pickle
import secrets
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from rlcourse.grading import plaindata
from rlcourse.grading.kernel import KernelSession, Outcome
from rlcourse.grading.restore import OfficialNotebook, PlanCell, plan
from rlcourse.grading.submissions import load_submission

__all__ = [
    "ExerciseGrade",
    "RemoteFunction",
    "Settings",
    "SubmissionGrade",
    "grade_submission",
]

STATUSES = ("pass", "fail", "timeout", "error", "missing")


@dataclass
class Settings:
    """Limits of one grading run (seconds, MiB, characters)."""

    cell_timeout: float = 300.0
    notebook_timeout: float = 1800.0
    memory_mb: int = 4096
    output_limit: int = 20_000
    call_margin: float = 15.0  # kernel round trip on top of the checks' own per-call limits


@dataclass
class ExerciseGrade:
    """The grade of one exercise of one submission."""

    name: str
    number: str
    max_points: float
    status: str = "error"
    reason: str = ""
    message: str = ""

    @property
    def points(self) -> float:
        return self.max_points if self.status == "pass" else 0.0


@dataclass
class SubmissionGrade:
    """One row of the gradebook: a student's notebook (or a stray file)."""

    student: str
    notebook: str
    file: str
    status: str = "graded"  # graded | invalid | stray
    error: str = ""
    exercises: list[ExerciseGrade] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    cells: list[dict[str, Any]] = field(default_factory=list)  # cells that failed to run
    seconds: float = 0.0
    timing: dict[str, float] = field(default_factory=dict)  # where the seconds went

    @property
    def points(self) -> float:
        return sum(ex.points for ex in self.exercises)

    @property
    def max_points(self) -> float:
        return sum(ex.max_points for ex in self.exercises)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SubmissionGrade:
        data = dict(data)
        data["exercises"] = [ExerciseGrade(**ex) for ex in data.get("exercises", [])]
        return cls(**data)


def _first_line(text: str, limit: int = 160) -> str:
    line = next((x.strip() for x in str(text).splitlines() if x.strip()), "")
    return line if len(line) <= limit else line[: limit - 1] + "…"


class RemoteFunction:
    """Stands for the student's function in the grader; its calls run in the student's kernel.

    ``rlcourse.checks.sandbox`` sees ``__rlcourse_remote_call__`` and hands it the whole batch
    of calls; the records come back as plain data. Afterwards :attr:`failure` says whether the
    kernel timed out, died or could not answer, which decides the exercise whatever the check
    concluded from the placeholder records.
    """

    def __init__(self, session: KernelSession, name: str, workdir: Path, margin: float):
        self.__name__ = self.__qualname__ = name
        self._session, self._dir, self._margin = session, workdir, margin
        self.calls = 0
        self.failure: tuple[str, str] | None = None
        self.undefined = False
        self.reference = False
        self.timed_out = False

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError("the student's function runs only through rlcourse.checks.sandbox")

    def __repr__(self) -> str:
        return f"<student function {self.__name__} (in the student's kernel)>"

    def _fail(self, kind: str, reason: str, n: int) -> list[dict[str, Any]]:
        self.failure = self.failure or (kind, reason)
        return [
            {
                "timed_out": kind == "timeout",
                "error": None
                if kind == "timeout"
                else {"type": "GradingError", "message": reason, "traceback": ""},
            }
            for _ in range(n)
        ]

    def __rlcourse_remote_call__(self, calls: list[Any], timeout: float) -> list[dict[str, Any]]:
        from rlcourse.checks.sandbox import BATCH_BUDGET

        n = len(calls)
        self.calls += n
        if self.failure is not None or not self._session.alive:
            return self._fail("error", "the kernel was not running", n)
        token = secrets.token_hex(8)
        calls_path = self._dir / f"calls-{token}.pkl"
        result_path = self._dir / f"result-{token}.npz"
        calls_path.write_bytes(pickle.dumps(list(calls)))  # grader -> kernel only
        code = (
            "import rlcourse.grading.child as _rlcourse_child\n"
            f"_rlcourse_child.serve(globals(), {self.__name__!r}, {str(calls_path)!r}, "
            f"{str(result_path)!r}, {float(timeout)!r})\n"
            "del _rlcourse_child"
        )
        limit = min(n * float(timeout), BATCH_BUDGET) + self._margin
        outcome = self._session.run(code, limit)
        if outcome.status == "timeout":
            return self._fail("timeout", f"the function did not return within {limit:.0f} s", n)
        if outcome.status == "died":
            return self._fail("error", "the kernel died while running the function", n)
        if outcome.status == "error":
            return self._fail("error", f"calling the function failed: {outcome.describe()}", n)
        try:
            envelope = plaindata.load(result_path)
            result_path.unlink()
        except (OSError, plaindata.PlainDataError) as exc:
            return self._fail("error", f"no valid result came back from the kernel ({exc})", n)
        if not isinstance(envelope, dict):
            return self._fail("error", "the kernel sent back something other than a result", n)
        self.undefined = self.undefined or envelope.get("defined") is False
        self.reference = self.reference or envelope.get("reference") is True
        if envelope.get("error"):
            return self._fail("error", f"calling the function failed: {envelope['error']}", n)
        records = envelope.get("records")
        if isinstance(records, list):
            self.timed_out = self.timed_out or any(
                isinstance(r, dict) and r.get("timed_out") is True for r in records
            )
        return records


def _check_for(name: str) -> Callable[[Any], Any]:
    import rlcourse.checks

    return getattr(rlcourse.checks, f"check_{name}")


def decide(name: str, check: Callable[[Any], Any], remote: RemoteFunction) -> tuple[str, str]:
    """Run the official check on ``remote`` here, in the grader: (status, full message)."""
    captured = io.StringIO()
    try:
        with contextlib.redirect_stdout(captured):
            check(remote)
        status, message = "pass", captured.getvalue().strip()
    except AssertionError as exc:
        status, message = "fail", str(exc).strip() or "the check failed"
    except Exception as exc:  # noqa: BLE001 - a check that crashes must not crash the run
        status, message = "error", f"grader error: check_{name} raised {exc!r}"
    if remote.undefined:
        return "missing", f"{name} is not defined when its check runs (renamed or deleted?)"
    if remote.failure is not None:
        kind, reason = remote.failure
        return kind, reason + ("\n\n" + message if status != "pass" else "")
    if remote.timed_out and status != "pass":
        return "timeout", message
    if remote.reference:
        return "fail", (
            f"{name} is the library's reference implementation, not the student's own code"
        )
    if status == "pass" and remote.calls == 0:
        return "error", f"grader error: check_{name} never called the function"
    return status, message


class _Run:
    """The state of one submission's run through its kernel."""

    def __init__(self, session: KernelSession, settings: Settings, deadline: float):
        self.session, self.settings, self.deadline = session, settings, deadline
        self.replay: list[PlanCell] = []
        self.broken = ""
        self.timing = {"kernel_start": 0.0, "cells": 0.0, "kernel_checks": 0.0, "grading": 0.0}

    def start(self) -> None:
        began = time.monotonic()
        try:
            self.session.start()
        finally:
            self.timing["kernel_start"] += time.monotonic() - began

    def left(self) -> float:
        return self.deadline - time.monotonic()

    def run(self, cell: PlanCell) -> Outcome:
        limit = min(self.settings.cell_timeout, self.left())
        if limit <= 0:
            return Outcome("timeout", evalue="notebook time limit reached")
        began = time.monotonic()
        outcome = self.session.run(cell.source, limit)
        self.timing["kernel_checks" if cell.kind == "check" else "cells"] += (
            time.monotonic() - began
        )
        if outcome.status == "timeout" and self.left() <= 0:
            outcome.evalue = "notebook time limit reached"
        if outcome.ok and (cell.kind == "setup" or cell.helper):
            self.replay.append(cell)
        if outcome.status in {"timeout", "died"}:
            self.recover()
        return outcome

    def recover(self) -> None:
        """A fresh kernel with the definitions made so far (setup and exercise cells)."""
        if self.left() <= 0:
            self.broken = "notebook time limit reached"
            return
        try:
            self.start()
        except Exception as exc:  # noqa: BLE001
            self.broken = f"the kernel could not be restarted ({exc})"
            return
        for cell in list(self.replay):
            limit = min(self.settings.cell_timeout, self.left())
            outcome = self.session.run(cell.source, max(limit, 1))
            if outcome.status in {"timeout", "died"}:
                self.broken = "the kernel could not be restarted with the earlier cells"
                self.session.stop()
                return


def _outcome_grade(outcome: Outcome, cell: PlanCell) -> tuple[str, str]:
    where = f"its exercise cell (cell {cell.index})"
    if outcome.status == "timeout":
        if outcome.evalue:
            return "timeout", outcome.evalue
        return "timeout", f"{where} exceeded the time limit"
    if outcome.status == "died":
        return "error", f"{where} ended the kernel (sys.exit/os._exit/kill/crash)"
    return "error", f"{where} raised {outcome.describe()}\n\n{outcome.traceback}".strip()


def grade_submission(
    path: str | Path,
    student: str,
    official: OfficialNotebook,
    settings: Settings | None = None,
    *,
    sha256: str | None = None,
    check_for: Callable[[str], Callable[[Any], Any]] = _check_for,
) -> SubmissionGrade:
    """Grade one student's notebook against the official notebook ``official``.

    ``sha256``: the file's hash when the class was discovered (a changed file is refused).
    """
    settings = settings or Settings()
    start = time.monotonic()
    grade = SubmissionGrade(student, official.name, str(path))
    grade.exercises = [ExerciseGrade(ex.name, ex.number, ex.points) for ex in official.exercises]
    by_name = {ex.name: ex for ex in grade.exercises}
    nb, error = load_submission(path, official, sha256)
    if nb is None:
        grade.status, grade.error = "invalid", error
        for ex in grade.exercises:
            ex.status, ex.reason = "error", "notebook could not be graded"
        grade.seconds = time.monotonic() - start
        return grade
    todo = plan(nb, official)
    grade.notes.extend(todo.notes)
    for name, reason in todo.missing.items():
        by_name[name].status, by_name[name].reason = "missing", reason
    pending = {ex.name for ex in grade.exercises if ex.name not in todo.missing}
    cell_outcomes: dict[str, tuple[Outcome, PlanCell]] = {}

    with tempfile.TemporaryDirectory(prefix="rlcourse-grade-") as tmp:
        workdir = Path(tmp) / "work"
        private = Path(tmp) / "grader"
        workdir.mkdir()
        private.mkdir(mode=0o700)
        session = KernelSession(
            workdir, memory_mb=settings.memory_mb, output_limit=settings.output_limit
        )
        run = _Run(session, settings, start + settings.notebook_timeout)
        try:
            run.start()
            for cell in todo.cells:
                if not pending:
                    break
                if run.broken or not session.alive:
                    break
                if cell.kind == "check":
                    name = cell.exercise or ""
                    if name not in pending:
                        continue
                    pending.discard(name)
                    ex = by_name[name]
                    if name in cell_outcomes:
                        ex.status, ex.message = _outcome_grade(*cell_outcomes[name])
                    elif name in todo.tampered:
                        ex.status = "fail"
                        ex.message = (
                            f"the notebook tampers with the grader before this check "
                            f"({todo.tampered[name]}); graded as failed, review it by hand"
                        )
                    elif name in todo.reference:
                        ex.status = "fail"
                        ex.message = (
                            f"the exercise cell {todo.reference[name]}: the library's reference "
                            "implementation, not the student's own code"
                        )
                    else:
                        remote = RemoteFunction(session, name, private, settings.call_margin)
                        began = time.monotonic()
                        ex.status, ex.message = decide(name, check_for(name), remote)
                        run.timing["grading"] += time.monotonic() - began
                        if not session.alive:
                            run.recover()
                    ex.reason = _first_line(ex.message) if ex.status != "pass" else ""
                    if pending:  # the official check cell, so later cells see its effects
                        run.run(cell)
                    continue
                outcome = run.run(cell)
                if not outcome.ok:
                    grade.cells.append(
                        {
                            "cell": cell.index,
                            "kind": cell.kind,
                            "status": outcome.status,
                            "error": outcome.describe(),
                            "traceback": outcome.traceback[-3000:],
                        }
                    )
                    for name in cell.defines:
                        cell_outcomes[name] = (outcome, cell)
        except Exception as exc:  # noqa: BLE001 - grading infrastructure failure for this row
            run.broken = f"grader error while running the notebook: {exc}"[:500]
            grade.notes.append(run.broken)
        finally:
            session.stop()
        grade.timing = {k: round(v, 3) for k, v in run.timing.items()}
        why = run.broken or "the notebook stopped before this exercise's check"
        if run.left() <= 0:
            why = f"notebook time limit ({settings.notebook_timeout:.0f} s) reached"
        for name in pending:
            ex = by_name[name]
            ex.status = "timeout" if "time limit" in why else "error"
            ex.reason = ex.message = why
    for ex in grade.exercises:
        if ex.status != "pass" and not ex.reason:
            ex.reason = _first_line(ex.message) or ex.status
    grade.seconds = time.monotonic() - start
    return grade
