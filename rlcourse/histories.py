"""Training histories kept beside checkpoints: save, load, and the shipped agents' ones.

``python -m rlcourse train TASK --out runs/x.pt`` writes ``runs/x.history.json`` next to the
checkpoint: every episode's reward, running average, Q0, loss and steps, and the greedy
evaluations made during training. The shipped agents keep theirs in ``rlcourse/pretrained/``::

    history = rlcourse.histories.pretrained("pendulum-ddpg")
    history.episodes, history.average_rewards[-1]
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any

from rlcourse.training import TrainingHistory

__all__ = ["FORMAT", "path_for", "save", "load", "to_dict", "from_dict", "pretrained"]

FORMAT = "rlcourse-training-history"
"""Tag stored in every history file, so that another JSON file is refused clearly."""

_FIELDS = {field.name for field in dataclasses.fields(TrainingHistory)}


def path_for(checkpoint: str | os.PathLike) -> Path:
    """The history file that belongs to ``checkpoint``: ``x.pt`` → ``x.history.json``."""
    checkpoint = Path(checkpoint)
    return checkpoint.with_name(checkpoint.stem + ".history.json")


def _plain(value: Any) -> Any:
    """JSON-safe copy: NaN/±inf become None (JSON has no NaN), tuples become lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    return value


def _float(value: Any) -> float:
    return math.nan if value is None else float(value)


def save(history: TrainingHistory, path: str | os.PathLike) -> Path:
    """Write ``history`` to ``path`` as JSON (parent folders are created); returns the path."""
    if not isinstance(history, TrainingHistory):
        raise TypeError(f"save needs a TrainingHistory, got {type(history).__name__}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = to_dict(history)
    path.write_text(json.dumps(data, indent=1) + "\n")
    return path


def load(path: str | os.PathLike) -> TrainingHistory:
    """Read a history written by ``save``; NaN values (e.g. Q0 of a tabular agent) come back."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no training history at {path}")
    data = json.loads(path.read_text())
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(
            f"{path} is not an rlcourse training history (no 'format': {FORMAT!r}); "
            "write one with rlcourse.histories.save(history, path)"
        )
    return from_dict(data, where=str(path))


def to_dict(history: TrainingHistory) -> dict[str, Any]:
    """``history`` as JSON-safe plain data (NaN becomes None), tagged with ``FORMAT``."""
    return {"format": FORMAT, **_plain(history.to_dict())}


def from_dict(data: dict[str, Any], *, where: str = "history") -> TrainingHistory:
    """The ``TrainingHistory`` stored by :func:`to_dict` (NaN values come back)."""
    unknown = set(data) - _FIELDS - {"format"}
    if unknown:
        raise ValueError(f"{where}: unknown fields {sorted(unknown)} in the training history")
    evaluations = [(int(ep), _float(ret)) for ep, ret in data.get("evaluations", [])]
    best = data.get("best_evaluation")
    return TrainingHistory(
        episode_rewards=[_float(v) for v in data.get("episode_rewards", [])],
        average_rewards=[_float(v) for v in data.get("average_rewards", [])],
        q0=[_float(v) for v in data.get("q0", [])],
        losses=[_float(v) for v in data.get("losses", [])],
        steps=[int(v) for v in data.get("steps", [])],
        elapsed=[_float(v) for v in data.get("elapsed", [])],
        logs={k: [_float(v) for v in vs] for k, vs in data.get("logs", {}).items()},
        evaluations=evaluations,
        best_evaluation=None if best is None else (int(best[0]), _float(best[1])),
        total_steps=int(data.get("total_steps", 0)),
        wall_time=_float(data.get("wall_time", 0.0)),
        stop_reason=str(data.get("stop_reason", "")),
    )


def pretrained(name: str) -> TrainingHistory:
    """The training history of the shipped agent ``name`` (see ``rlcourse.pretrained.NAMES``)."""
    from rlcourse import pretrained as shipped

    file = path_for(shipped.path(name))  # path() refuses unknown names
    if not file.is_file():
        raise FileNotFoundError(
            f"the shipped agent {name!r} has no training history yet ({file}); produce it with\n"
            f"  python -m rlcourse train {name} --seed 0 --out /tmp/{name}.pt\n"
            f"and copy /tmp/{name}.history.json there if /tmp/{name}.pt is identical"
        )
    return load(file)
