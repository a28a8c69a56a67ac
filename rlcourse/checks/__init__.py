"""The autograder: one check per exercise, with feedback that points at the mistake.

``check_<name>(fn)`` prints one line when ``fn`` is right and raises an ``AssertionError``
naming the symptom, the input, expected and got values and a hint when it is wrong.
"""

from __future__ import annotations

from rlcourse.checks.registry import EXERCISES, NOTEBOOKS, ExerciseInfo
from rlcourse.checks.concepts import *  # noqa: F403
