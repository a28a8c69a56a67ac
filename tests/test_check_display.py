"""Check cells in a notebook: displayed in JupyterLab (Run All goes on), raised in strict mode.

Both are run in a real kernel: a notebook with a wrong exercise, a blank one and a cell
after them.
"""

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from rlcourse import pytest_plugin
from rlcourse.checks import display

WRONG = """
import rlcourse.checks

def dqn_targets(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * next_q_target.max(dim=1).values

def dqn_loss(q_values, actions, targets):
    raise NotImplementedError("Exercise 2.4: compute the loss L of eq. 4.3")
"""
CELLS = [
    WRONG,
    "rlcourse.checks.check_dqn_targets(dqn_targets)",
    "rlcourse.checks.check_dqn_loss(dqn_loss)",
    "after = rlcourse.checks.solution_or_reference('dqn_targets', dqn_targets)",
    "status = rlcourse.checks.summary(globals(), notebook='02_dqn')",
]
CHECKER_FILES = ("registry.py", "feedback.py", "sandbox.py", "display.py")


def _run(allow_errors: bool) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in CELLS])
    NotebookClient(nb, timeout=120, kernel_name="python3", allow_errors=allow_errors).execute()
    return nb


def test_the_plugin_and_the_checks_name_the_same_switch():
    assert pytest_plugin.STRICT_ENV == display.STRICT_ENV
    import os

    assert os.environ.get(display.STRICT_ENV) == "1"  # this very run is strict


def test_in_jupyter_a_failing_check_shows_its_message_and_run_all_goes_on(monkeypatch):
    monkeypatch.delenv(display.STRICT_ENV, raising=False)  # as in a student's JupyterLab
    nb = _run(allow_errors=False)  # would raise CellExecutionError if any cell raised
    assert all(cell.execution_count for cell in nb.cells)
    wrong, blank = nb.cells[1].outputs, nb.cells[2].outputs
    assert [o.output_type for o in wrong] == ["display_data"]
    html = wrong[0].data["text/html"]
    assert "Exercise 2.3 dqn_targets: bootstraps from a terminal state" in html
    assert "expected" in html and "got" in html and "hint" in html
    assert wrong[0].data["text/plain"].startswith("✗ Exercise 2.3 dqn_targets")
    assert blank[0].data["text/plain"].startswith("· Exercise 2.4 dqn_loss: not implemented yet")
    # the status table and solution_or_reference still see the failures (they use verdict)
    assert "does not pass its check yet" in nb.cells[3].outputs[0].text
    table = nb.cells[4].outputs[0].text
    assert "dqn_targets" in table and "✗ fail" in table and "· not started" in table
    for cell in nb.cells:
        text = str(cell.outputs)
        assert not any(name in text for name in CHECKER_FILES), text


def test_in_strict_mode_the_check_raises_and_shows_only_its_message():
    with pytest.raises(CellExecutionError):
        _run(allow_errors=False)
    nb = _run(allow_errors=True)
    (error,) = nb.cells[1].outputs
    assert error.output_type == "error" and error.ename == "CheckFailure"
    shown = "\n".join(error.traceback)
    assert "bootstraps from a terminal state" in shown and "hint" in shown
    assert "Traceback" not in shown
    assert not any(name in shown for name in CHECKER_FILES), shown
    assert nb.cells[2].outputs[0].ename == "CheckFailure"


def test_outside_a_kernel_checks_raise_as_before(monkeypatch):
    import rlcourse.checks

    monkeypatch.delenv(display.STRICT_ENV, raising=False)
    assert display.strict()  # plain Python: no Jupyter kernel
    with pytest.raises(AssertionError, match="not implemented yet"):
        rlcourse.checks.check_dqn_loss(lambda q, a, y: (_ for _ in ()).throw(NotImplementedError))
