"""Grade one submission: run it in a fresh kernel, decide each exercise in the grader.

The student's notebook becomes a plan of cells (:func:`rlcourse.grading.restore.plan`:
official setup cells, the student's cells, the official check cells restored) that runs cell
by cell in its own kernel (:mod:`.kernel`), one short handler per kind of cell:

- a **setup** or **student** cell just runs (a failure is recorded, and remembered for the
  exercises that cell defines);
- a **check** cell is where an exercise is decided. Unless the plan already knows the answer
  (the exercise cell failed, the notebook tampers with the grader, or it borrows the library's
  reference), the grader calls the official check *in the grader process* through
  :func:`rlcourse.checks.verdict`, with a :class:`~.remote.RemoteFunction` standing for the
  student's function: every call the check makes runs in the kernel on the student's
  definition and comes back as plain data. Nothing the student's code does in the kernel
  (patching the checks, numpy or builtins, printing success lines, exiting, looping) can make
  it pass. Then the official check cell runs in the kernel too, so the rest of the notebook
  behaves as it does for the student.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rlcourse.checks.verdict import verdict
from rlcourse.grading.kernel import KernelSession, Outcome
from rlcourse.grading.partial import partial_points
from rlcourse.grading.remote import RemoteFunction
from rlcourse.grading.restore import plan
from rlcourse.grading.sandbox_os import jail_for
from rlcourse.grading.submissions import load_submission
from rlcourse.grading.types import (
    ExerciseGrade,
    OfficialNotebook,
    Plan,
    PlanCell,
    Settings,
    SubmissionGrade,
)

__all__ = ["grade_submission"]


def _first_line(text: str, limit: int = 160) -> str:
    """The message's first line (a check's wrapped headline in one piece), at most ``limit``."""
    from rlcourse.checks.feedback import headline

    line = headline(text)
    return line if len(line) <= limit else line[: limit - 1] + "…"


def _check_for(name: str) -> Callable[[Any], Any]:
    import rlcourse.checks

    return getattr(rlcourse.checks, f"check_{name}")


class _Kernel:
    """The submission's kernel with the notebook's deadline, restarts and timing."""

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
    """The grade of an exercise whose exercise cell did not run through."""
    where = f"its exercise cell (cell {cell.index})"
    if outcome.status == "timeout":
        if outcome.evalue:
            return "timeout", outcome.evalue
        return "timeout", f"{where} exceeded the time limit"
    if outcome.status == "died":
        return "error", f"{where} ended the kernel (sys.exit/os._exit/kill/crash)"
    return "error", f"{where} raised {outcome.describe()}\n\n{outcome.traceback}".strip()


class _Grading:
    """Runs one submission's plan: one handler per kind of cell."""

    def __init__(
        self,
        grade: SubmissionGrade,
        todo: Plan,
        kernel: _Kernel,
        private: Path,
        seed: int | None,
        check_for: Callable[[str], Callable[[Any], Any]],
    ):
        self.grade, self.todo, self.kernel = grade, todo, kernel
        self.private, self.seed, self.check_for = private, seed, check_for
        self.by_name = {ex.name: ex for ex in grade.exercises}
        self.pending = {ex.name for ex in grade.exercises if ex.name not in todo.missing}
        self.failed_cells: dict[str, tuple[Outcome, PlanCell]] = {}  # exercise -> its cell
        self.handlers = {"setup": self.on_cell, "student": self.on_cell, "check": self.on_check}

    def run(self) -> None:
        """Every cell of the plan until no exercise is pending or the kernel is gone."""
        for cell in self.todo.cells:
            if not self.pending or self.kernel.broken or not self.kernel.session.alive:
                break
            self.handlers[cell.kind](cell)

    def on_cell(self, cell: PlanCell) -> None:
        """A setup or student cell: run it; a failure is noted for the exercises it defines."""
        outcome = self.kernel.run(cell)
        if outcome.ok:
            return
        self.grade.cells.append(
            {
                "cell": cell.index,
                "kind": cell.kind,
                "status": outcome.status,
                "error": outcome.describe(),
                "traceback": outcome.traceback[-3000:],
            }
        )
        for name in cell.defines:
            self.failed_cells[name] = (outcome, cell)

    def on_check(self, cell: PlanCell) -> None:
        """A check cell: decide its exercise, then run the official cell in the kernel."""
        name = cell.exercise or ""
        if name not in self.pending:
            return
        self.pending.discard(name)
        ex = self.by_name[name]
        ex.status, ex.message = self.known(name) or self.decide(name)
        ex.reason = _first_line(ex.message) if ex.status != "pass" else ""
        if self.pending:  # the official check cell, so later cells see its effects
            self.kernel.run(cell)

    def known(self, name: str) -> tuple[str, str] | None:
        """The grade the plan or the cells run so far already fix (None: ask the check)."""
        if name in self.failed_cells:
            return _outcome_grade(*self.failed_cells[name])
        if name in self.todo.tampered:
            return "fail", (
                f"the notebook tampers with the grader before this check "
                f"({self.todo.tampered[name]}); graded as failed, review it by hand"
            )
        if name in self.todo.reference:
            return "fail", (
                f"the exercise cell {self.todo.reference[name]}: the library's reference "
                "implementation, not the student's own code"
            )
        return None

    def decide(self, name: str) -> tuple[str, str]:
        """The official check's verdict on the student's function, here in the grader."""
        session, settings = self.kernel.session, self.kernel.settings
        remote = RemoteFunction(session, name, self.private, settings.call_margin)
        began = time.monotonic()
        status, message = verdict(name, remote, seed=self.seed, check=self.check_for(name))
        self.kernel.timing["grading"] += time.monotonic() - began
        if not session.alive:
            self.kernel.recover()
        if status == "not started":  # the placeholder still raises: no points, like a failure
            status = "fail"
        elif status == "error":
            message = f"grader error: {message}"
        return remote.settle(status, message)

    def close_pending(self, notebook_timeout: float) -> None:
        """The exercises whose check was never reached."""
        why = self.kernel.broken or "the notebook stopped before this exercise's check"
        if self.kernel.left() <= 0:
            why = f"notebook time limit ({notebook_timeout:.0f} s) reached"
        for name in self.pending:
            ex = self.by_name[name]
            ex.status = "timeout" if "time limit" in why else "error"
            ex.reason = ex.message = why


def grade_submission(
    path: str | Path,
    student: str,
    official: OfficialNotebook,
    settings: Settings | None = None,
    *,
    seed: int | None = None,
    sha256: str | None = None,
    check_for: Callable[[str], Callable[[Any], Any]] = _check_for,
) -> SubmissionGrade:
    """Grade one student's notebook against the official notebook ``official``.

    ``seed``: the grading seed the checks draw their cases from (None: the notebooks' fixed
    cases). ``sha256``: the file's hash when the class was discovered (a changed file is
    refused). ``check_for(name)``: the check of an exercise (default: the official one).
    """
    settings = settings or Settings()
    start = time.monotonic()
    grade = SubmissionGrade(student, official.name, str(path))
    grade.exercises = [ExerciseGrade(ex.name, ex.number, ex.points) for ex in official.exercises]
    nb, error = load_submission(path, official, sha256)
    if nb is None:
        grade.status, grade.error = "invalid", error
        for ex in grade.exercises:
            ex.status, ex.reason = "error", "notebook could not be graded"
        grade.seconds = time.monotonic() - start
        return grade
    todo = plan(nb, official)
    grade.notes.extend(todo.notes)
    for ex in grade.exercises:
        if ex.name in todo.missing:
            ex.status, ex.reason = "missing", todo.missing[ex.name]

    with tempfile.TemporaryDirectory(prefix="rlcourse-grade-") as tmp:
        workdir, private = Path(tmp) / "work", Path(tmp) / "grader"
        workdir.mkdir()
        private.mkdir(mode=0o700)
        jail = None
        if settings.sandbox == "bwrap":
            jail = jail_for(workdir, private, settings.max_processes)
        session = KernelSession(
            workdir, memory_mb=settings.memory_mb, output_limit=settings.output_limit, jail=jail
        )
        kernel = _Kernel(session, settings, start + settings.notebook_timeout)
        grading = _Grading(grade, todo, kernel, private, seed, check_for)
        try:
            kernel.start()
            grading.run()
        except Exception as exc:  # noqa: BLE001 - grading infrastructure failure for this row
            kernel.broken = f"grader error while running the notebook: {exc}"[:500]
            grade.notes.append(kernel.broken)
        finally:
            session.stop()
        grade.timing = {k: round(v, 3) for k, v in kernel.timing.items()}
        grading.close_pending(settings.notebook_timeout)
    declared = {ex.name: ex.partial for ex in official.exercises}
    for ex in grade.exercises:
        if ex.status != "pass" and not ex.reason:
            ex.reason = _first_line(ex.message) or ex.status
        ex.earned, mistake = partial_points(declared[ex.name], ex.status, ex.message)
        if mistake:
            ex.reason += f" (partial credit {ex.earned:g}/{ex.max_points:g} for {mistake!r})"
    grade.seconds = time.monotonic() - start
    return grade
