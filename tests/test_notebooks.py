"""The notebooks run as nbval and a student would run them, in quick mode.

- every solution notebook passes ``pytest --nbval`` against its committed outputs (run in a
  subprocess, one notebook per test, so pytest-xdist can spread them over the cores);
- every student notebook in ``course/`` runs with exactly its exercise check cells failing
  (AssertionError) and nothing else raising;
- the committed solution outputs come from a complete run: every code cell executed, no error
  and nothing on stderr.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "solutions"
COURSE = ROOT / "course"
NOTEBOOKS = ("01_concepts", "02_dqn", "03_ddpg", "04_pendulum", "05_acc")
HARD_LIMIT_S = 180.0  # each notebook must run in under 3 minutes in quick mode
KERNEL_TIMEOUT_S = 240  # per cell; the hard limit above is what the test asserts
NOT_DONE = ("not implemented", "notimplementederror")  # how a check reports a blank exercise


def _quick_env() -> dict[str, str]:
    env = dict(os.environ)
    env["RLCOURSE_QUICK"] = "1"
    env.setdefault("RLCOURSE_TORCH_THREADS", "1")
    env.pop("MPLBACKEND", None)  # the notebooks choose the inline backend themselves
    env.pop("RLCOURSE_GRADING_SEED", None)  # the committed outputs are the fixed-seed cases
    return env


def _notebook(folder: Path, name: str) -> Path:
    path = folder / f"{name}.ipynb"
    if not (SOLUTIONS / f"{name}.ipynb").exists():
        pytest.fail(f"solutions/{name}.ipynb is missing: all five notebooks are part of the course")
    if not path.exists():
        pytest.fail(f"{path.relative_to(ROOT)} is missing: run `python -m rlcourse build-course`")
    return path


def _assertion_names() -> set[str]:
    """AssertionError and its subclasses in rlcourse.checks (e.g. CheckFailure)."""
    import inspect

    import rlcourse.checks.feedback as feedback

    names = {"AssertionError"}
    for name, obj in inspect.getmembers(feedback, inspect.isclass):
        if issubclass(obj, AssertionError):
            names.add(name)
    return names


def _role(cell) -> str | None:
    return cell.metadata.get("rlcourse", {}).get("role")


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_solution_notebook_passes_nbval(name):
    path = _notebook(SOLUTIONS, name)
    command = [
        sys.executable,
        "-m",
        "pytest",
        "--nbval",
        "--nbval-current-env",
        f"--nbval-cell-timeout={KERNEL_TIMEOUT_S}",
        "-p",
        "no:cacheprovider",
        "-p",
        "no:xdist",
        "-q",
        str(path),
    ]
    start = time.perf_counter()
    result = subprocess.run(
        command,
        cwd=ROOT,
        env=_quick_env(),
        capture_output=True,
        text=True,
        timeout=2 * HARD_LIMIT_S,
        check=False,
    )
    elapsed = time.perf_counter() - start
    report = (result.stdout + result.stderr)[-6000:]
    assert result.returncode == 0, f"pytest --nbval {path.name} failed:\n{report}"
    assert elapsed < HARD_LIMIT_S, f"{path.name} took {elapsed:.0f} s in quick mode"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_course_notebook_fails_only_at_its_check_cells(name, monkeypatch):
    from nbclient import NotebookClient

    path = _notebook(COURSE, name)
    nb = nbformat.read(path, as_version=4)
    for key, value in _quick_env().items():
        monkeypatch.setenv(key, value)
    monkeypatch.delenv("MPLBACKEND", raising=False)
    client = NotebookClient(
        nb,
        timeout=KERNEL_TIMEOUT_S,
        kernel_name="python3",
        allow_errors=True,
        resources={"metadata": {"path": str(COURSE)}},
    )
    start = time.perf_counter()
    client.execute()
    elapsed = time.perf_counter() - start

    problems, failed_checks = [], 0
    assertion_names = _assertion_names()
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        errors = [o for o in cell.outputs if o.output_type == "error"]
        where = f"cell {index} ({_role(cell)}): {cell.source.splitlines()[0][:60]!r}"
        if _role(cell) == "check":
            if not errors:
                problems.append(f"{where} passed although its exercise is not done")
            elif errors[0].ename not in assertion_names:
                problems.append(f"{where} raised {errors[0].ename}, expected AssertionError")
            elif not any(k in errors[0].evalue.lower() for k in NOT_DONE):
                problems.append(f"{where} failed for another reason: {errors[0].evalue[:300]}")
            else:
                failed_checks += 1
        elif errors:
            problems.append(f"{where} raised {errors[0].ename}: {errors[0].evalue[:300]}")
    assert not problems, "\n".join(problems)
    assert failed_checks > 0
    assert elapsed < HARD_LIMIT_S, f"{path.name} took {elapsed:.0f} s in quick mode"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_committed_solution_outputs_are_complete_and_clean(name):
    nb = nbformat.read(_notebook(SOLUTIONS, name), as_version=4)
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        where = f"{name} cell {index}"
        assert cell.execution_count is not None, f"{where} was not executed: re-run the notebook"
        for output in cell.outputs:
            assert output.output_type != "error", f"{where} holds an error output"
            if output.output_type == "stream":
                assert output.name == "stdout", f"{where} wrote to stderr: {output.text[:300]!r}"
        if _role(cell) == "check":
            text = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")
            assert text.strip(), f"{where}: a check cell should print its success line"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_solution_notebook_follows_the_notebook_conventions(name):
    nb = nbformat.read(_notebook(SOLUTIONS, name), as_version=4)
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    code = [c for c in nb.cells if c.cell_type == "code"]
    setup = [c for c in code if _role(c) == "setup"]
    assert setup and code[0] is setup[0], "the first code cell must be the setup cell"
    assert any("use_single_thread()" in c.source for c in setup), "setup: keep torch on 1 thread"
    assert _role(code[-1]) == "summary" and f'notebook="{name}"' in code[-1].source
    sources = "\n".join(c.source for c in code)
    if "train(" in sources:
        assert "budget(" in sources, "training budgets must go through rlcourse.config.budget"
    assert "rlcourse.checks.solution_or_reference(" in sources, (
        "cells that use an exercise must go through solution_or_reference"
    )
