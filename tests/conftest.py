"""Test-wide settings: quick training budgets, one torch thread, a non-interactive backend."""

import os

os.environ.setdefault("RLCOURSE_QUICK", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import rlcourse.config  # noqa: E402

rlcourse.config.use_single_thread()
