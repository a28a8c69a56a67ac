"""Check messages and the status table fit nbgrader's 90-column validator without a cut.

``nbgrader validate`` prints each line of a failing cell's error indented by 4 and cuts what
passes column 87 (``...``); IPython shows the first line after ``CheckFailure: ``. So every
line of a check message is at most ``feedback.WIDTH`` (83) columns and the first one leaves room
for that prefix. The catalogue test (``tests/test_checks_catalogue.py``) asserts this for every
held-out wrong implementation through ``check_impls.harness.assert_fits``; this file tests the
pieces: the wrapped headline read back whole, arrays and their dtype, the table's reasons.
"""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pytest
import torch
from check_impls import ddpg
from check_impls.harness import assert_fits, run

import rlcourse.checks
from rlcourse.checks import feedback
from rlcourse.checks.feedback import Check, fmt, headline, split_message

NBGRADER_WIDTH, NBGRADER_INDENT, NBGRADER_CUT = 90, 4, 3  # nbgrader's Validator defaults


def _nbgrader_shows(line: str) -> str:
    """What nbgrader's validator prints for one line of an error (its ``_indent``)."""
    shown = " " * NBGRADER_INDENT + line
    limit = NBGRADER_WIDTH - NBGRADER_CUT
    return shown if len(shown) <= limit else shown[:limit] + "..."


def _fail(**kwargs) -> str:
    with pytest.raises(AssertionError) as info:
        Check("dqn_targets", lambda *a: None).fail(**kwargs)
    return str(info.value)


def test_the_width_is_what_nbgrader_shows_uncut():
    assert NBGRADER_INDENT + feedback.WIDTH == NBGRADER_WIDTH - NBGRADER_CUT
    assert _nbgrader_shows("x" * feedback.WIDTH) == " " * 4 + "x" * feedback.WIDTH
    assert _nbgrader_shows("x" * (feedback.WIDTH + 1)).endswith("...")


def test_a_long_symptom_wraps_and_reads_back_whole():
    symptom = (
        "your function raised ValueError: critic(obs, action) expects obs (B, 3) then action "
        "(B, 1); got (5, 1) and (5, 3) — are the arguments swapped? (with terminated as float)"
    )
    message = _fail(symptom=symptom, expected=1.0, got=2.0, hint="look at eq. 4.2 " * 12)
    assert_fits(message)
    assert headline(message) == f"Exercise 2.3 dqn_targets: {symptom}"
    head, rest = split_message(message)
    assert len(head) > 1 and all(line.startswith("    ") for line in head[1:])
    assert rest[0].startswith("  expected  1.0") and rest[1].startswith("  got       2.0")
    # IPython's rendering (in nbgrader's output) keeps every line uncut
    shown = [
        line.replace("\x1b[1;31m", "").replace("\x1b[0m", "")
        for line in feedback.CheckFailure(message, symptom)._render_traceback_()
    ]
    assert shown[0].startswith("CheckFailure: Exercise 2.3")
    assert not any(_nbgrader_shows(line).endswith("...") for line in shown)


def test_a_short_message_is_unchanged_in_shape():
    message = _fail(symptom="bootstraps from a terminal state", expected=1.0, got=2.0)
    assert message.splitlines() == [
        "Exercise 2.3 dqn_targets: bootstraps from a terminal state",
        "  expected  1.0",
        "  got       2.0",
    ]


def test_arrays_keep_their_values_and_dtype_within_the_width():
    values = np.linspace(-2.5, 3.5, 40).reshape(4, 10)
    for value in (values, torch.tensor(values, dtype=torch.float32)):
        message = _fail(
            symptom="returns the wrong values",
            inputs={"next_q_target": value},
            expected=values,
            got=values + 1,
        )
        assert_fits(message)
        text = " ".join(message.split())
        assert "shape (4, 10)" in text and ("float32" in text or "float64" in text)
        assert "3.5" in text and "-2.5" in text  # nothing cut off
    shown = fmt(torch.arange(5, dtype=torch.float32), width=30)
    assert shown.splitlines()[-1].strip() == "float32 shape (5,)"  # the dtype goes below


def test_the_exact_fix_call_is_never_split():
    message = _fail(symptom="wrong", hint=feedback.Hint("see eq. 4.2", "y = r + γ·max Q"))
    assert 'rlcourse.checks.hint("dqn_targets", 2)' in message
    assert_fits(message)


def test_summary_shortens_a_long_reason_to_its_table_line(capsys):
    namespace = {"ddpg_targets": ddpg.pt_swapped, "discounted_returns": ddpg.dr_ok}
    message, _ = run("ddpg_targets", ddpg.pt_swapped)
    symptom = headline(message).split(": ", 1)[1]
    assert len(symptom) > 90  # the case this test is about
    capsys.readouterr()
    with contextlib.redirect_stdout(io.StringIO()) as out:
        statuses = rlcourse.checks.summary(namespace, notebook="03_ddpg")
    assert statuses["ddpg_targets"] == "fail" and statuses["discounted_returns"] == "pass"
    rows = [line for line in out.getvalue().splitlines() if line.startswith("  3.")]
    assert len(rows) == len(statuses)
    assert all(len(row) <= rlcourse.checks.TABLE_WIDTH for row in rows)
    (row,) = [r for r in rows if "ddpg_targets" in r]
    assert len(row) == rlcourse.checks.TABLE_WIDTH and row.endswith("…")
    reason = row.split("✗ fail", 1)[1].strip()
    assert symptom.startswith(reason[:-1])
    assert [r for r in rows if "discounted_returns" in r][0].endswith("✓ pass")
