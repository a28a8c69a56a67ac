"""Small trained agents shipped with the course (MATLAB's ``doTraining = false`` path).

Each ``<name>.pt`` was written by ``python -m rlcourse train``; ``<name>.json`` beside it is
the manifest: the exact command, seed, steps, episodes, wall time and the evaluation return
measured right after training.

    agent = rlcourse.pretrained.load("pendulum-dqn")
    rlcourse.pretrained.manifest("pendulum-dqn")["evaluation"]["return"]
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = ["NAMES", "load", "path", "manifest"]

NAMES: tuple[str, ...] = ("pendulum-dqn", "pendulum-ddpg", "acc-ddpg", "acc-ddpg-radar")
"""The shipped agents; each name is also the task it was trained on."""

_HERE = Path(__file__).resolve().parent


def _check(name: str) -> None:
    if name not in NAMES:
        raise ValueError(f"unknown pretrained agent {name!r}: choose one of {', '.join(NAMES)}")


def _missing(file: Path, name: str) -> FileNotFoundError:
    return FileNotFoundError(
        f"the pretrained file {file} is missing; produce it with\n"
        f"  python -m rlcourse train {name} --seed 0 --out rlcourse/pretrained/{name}.pt"
    )


def path(name: str) -> Path:
    """The checkpoint file of pretrained agent ``name`` (it may not exist yet)."""
    _check(name)
    return _HERE / f"{name}.pt"


def manifest(name: str) -> dict[str, Any]:
    """The training manifest of ``name``: command, seed, steps, wall time, evaluation."""
    file = path(name).with_suffix(".json")
    if not file.is_file():
        raise _missing(file, name)
    return json.loads(file.read_text())


def load(name: str, **agent_kwargs: Any) -> Any:
    """The pretrained agent ``name``, ready to act (``agent_kwargs`` go to its constructor)."""
    from rlcourse import checkpoint

    file = path(name)
    if not file.is_file():
        raise _missing(file, name)
    return checkpoint.load(file, **agent_kwargs)
