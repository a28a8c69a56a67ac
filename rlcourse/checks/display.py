"""How a check cell shows its result, so that Run All goes through a whole notebook.

In a Jupyter kernel a failing ``check_<name>(fn)`` *displays* its message where it stands
(red, the message only) and returns, so Run All goes on to the next cell; later cells use the
reference implementation through ``solution_or_reference``. Everywhere else it raises the
``CheckFailure`` as before: in plain Python, inside ``verdict`` (which the grader, the status
table and ``solution_or_reference`` use: see :func:`raising`), and in strict mode,
which ``RLCOURSE_STRICT_CHECKS=1`` switches on. The rlcourse pytest plugin sets it in every
pytest run, so kernels that nbval or nbclient start under pytest inherit it and a wrong
exercise is still a failed cell there. A raised ``CheckFailure`` is shown by IPython as its
message alone (``_render_traceback_``), without the checker's frames.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
from collections.abc import Iterator
from html import escape

__all__ = ["STRICT_ENV", "strict", "raising", "show"]

STRICT_ENV = "RLCOURSE_STRICT_CHECKS"
"""Set to 1 to make failing check cells raise even in a notebook (nbval, CI)."""


_RAISING = contextvars.ContextVar("rlcourse_checks_raising", default=False)


@contextlib.contextmanager
def raising() -> Iterator[None]:
    """Checks called inside raise their failures (``verdict`` needs the exception)."""
    token = _RAISING.set(True)
    try:
        yield
    finally:
        _RAISING.reset(token)


def strict() -> bool:
    """True when a failing check must raise: inside :func:`raising`, in strict mode, or not
    inside a Jupyter kernel."""
    if _RAISING.get():
        return True
    if os.environ.get(STRICT_ENV, "").strip().lower() in {"1", "true", "yes", "on"}:
        return True
    try:
        from IPython import get_ipython
    except ImportError:
        return True
    shell = get_ipython()
    return shell is None or type(shell).__name__ != "ZMQInteractiveShell"


class Result:
    """A check's failure as a notebook output: HTML in JupyterLab, text elsewhere."""

    def __init__(self, message: str, started: bool) -> None:
        self.message, self.started = message, started

    def __repr__(self) -> str:
        return ("✗ " if self.started else "· ") + self.message

    def _repr_html_(self) -> str:
        from rlcourse.checks.feedback import split_message

        colour, background = ("#c62828", "#fdecea") if self.started else ("#757575", "#f5f5f5")
        head, rest = split_message(self.message)
        return (
            f'<div class="rlcourse-check-failure" style="border-left:5px solid {colour};'
            f'background:{background};padding:6px 10px;margin:2px 0">'
            f'<pre style="margin:0;white-space:pre;overflow-x:auto;color:#212121">'
            f'<b style="color:{colour}">{"✗" if self.started else "·"} '
            f"{escape(chr(10).join(head))}</b>\n"
            f"{escape(chr(10).join(rest))}</pre></div>"
        )


def show(failure: AssertionError) -> bool:
    """Display ``failure`` as the cell's result and return True, or return False when it
    must be raised instead (see :func:`strict`)."""
    if strict():
        return False
    from IPython.display import display

    message = str(failure).strip() or "the check failed"
    from rlcourse.checks.feedback import headline

    display(Result(message, started="not implemented yet" not in headline(message)))
    return True
