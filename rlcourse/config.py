"""Run-time settings shared by the whole package.

``RLCOURSE_QUICK=1`` (the tests set it) shrinks every training budget so that notebooks and
tests run in seconds; the full budgets are what a student runs on a laptop.
"""

from __future__ import annotations

import os

import torch

__all__ = ["quick_mode", "budget", "use_single_thread"]


def quick_mode() -> bool:
    """True when ``RLCOURSE_QUICK`` is set to a true value (1, true, yes)."""
    return os.environ.get("RLCOURSE_QUICK", "").strip().lower() in {"1", "true", "yes", "on"}


def budget(full: int, quick: int) -> int:
    """The training budget to use: ``quick`` in quick mode, else ``full``."""
    return quick if quick_mode() else full


def use_single_thread() -> None:
    """Run torch on one thread.

    On a 2-core machine two threads are only ~1.4x faster when the machine is quiet but
    several times slower when another process holds a core, so tests, CI and the grader run
    single-threaded. ``RLCOURSE_TORCH_THREADS`` overrides the count.
    """
    torch.set_num_threads(int(os.environ.get("RLCOURSE_TORCH_THREADS", "1")))
