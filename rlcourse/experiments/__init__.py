"""Shipped experiments: variants of one setting, each trained over several seeds.

An experiment that is too long for a notebook's quick mode (DQN with and without a target
network over three seeds, a sweep of τ) is run once by a script in ``benchmarks/`` and its
histories are shipped here as ``<name>.json``; the notebook loads and draws them::

    exp = rlcourse.experiments.load("cartpole-target-network")
    rlcourse.plotting.experiments.plot_over_seeds(exp)
    exp.final("without target network")   # one number per seed

A script produces a file with :func:`run`::

    run("cartpole-target-network",
        {"with target network": make_with, "without target network": make_without},
        seeds=(0, 1, 2), command="python -m benchmarks.experiment_target_network",
        train=lambda make, seed: ...)  # returns (TrainingHistory, evaluation return)

The same seeds on the same machine give the same file (the histories' wall times aside).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rlcourse import histories
from rlcourse.progress import progress_bar
from rlcourse.training import TrainingHistory

__all__ = ["FORMAT", "Experiment", "compare", "folder", "names", "load", "save", "run"]

FORMAT = "rlcourse-experiment"
"""Tag stored in every experiment file, so that another JSON file is refused clearly."""


def folder() -> Path:
    """Where the shipped experiments live (``rlcourse/experiments/``)."""
    return Path(__file__).resolve().parent


def names() -> list[str]:
    """The shipped experiments, by name."""
    return sorted(p.stem for p in folder().glob("*.json"))


@dataclasses.dataclass
class Experiment:
    """Histories of each variant over the same seeds, and how they were produced."""

    name: str
    description: str
    command: str
    seeds: list[int]
    histories: dict[str, list[TrainingHistory]]
    """variant label → one history per seed, in the order of ``seeds``."""
    evaluations: dict[str, list[float]]
    """variant label → the greedy evaluation return of the trained agent, per seed."""
    settings: dict[str, Any] = dataclasses.field(default_factory=dict)
    """What was held fixed (task, preset, episodes ...), for the record."""

    @property
    def variants(self) -> list[str]:
        return list(self.histories)

    def final(self, variant: str, metric: str = "evaluation") -> list[float]:
        """One number per seed: the evaluation return, or the last value of a history field
        (``"average_rewards"``, ``"episode_rewards"``...)."""
        if variant not in self.histories:
            raise KeyError(f"unknown variant {variant!r}; known: {', '.join(self.variants)}")
        if metric == "evaluation":
            return list(self.evaluations[variant])
        return [float(getattr(h, metric)[-1]) for h in self.histories[variant]]

    def median(self, variant: str, metric: str = "evaluation") -> float:
        return float(np.median(self.final(variant, metric)))


def _path(name: str) -> Path:
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"an experiment's name is a plain file stem, got {name!r}")
    return folder() / f"{name}.json"


def save(exp: Experiment, path: str | Path | None = None) -> Path:
    """Write ``exp`` as JSON (default: the shipped folder, ``<name>.json``)."""
    path = Path(path) if path is not None else _path(exp.name)
    data = {
        "format": FORMAT,
        "name": exp.name,
        "description": exp.description,
        "command": exp.command,
        "seeds": list(exp.seeds),
        "settings": exp.settings,
        "evaluations": {k: [float(x) for x in v] for k, v in exp.evaluations.items()},
        "histories": {k: [histories.to_dict(h) for h in v] for k, v in exp.histories.items()},
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1) + "\n")
    return path


def load(name_or_path: str | Path) -> Experiment:
    """A shipped experiment by name (see :func:`names`), or an experiment file by path."""
    text = str(name_or_path)
    path = Path(text) if text.endswith(".json") else _path(text)
    if not path.is_file():
        known = ", ".join(names()) or "none yet"
        raise FileNotFoundError(f"no experiment at {path} (shipped experiments: {known})")
    data = json.loads(path.read_text())
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path} is not an rlcourse experiment (no 'format': {FORMAT!r})")
    return Experiment(
        name=data["name"],
        description=data.get("description", ""),
        command=data.get("command", ""),
        seeds=[int(s) for s in data["seeds"]],
        histories={
            k: [histories.from_dict(h, where=f"{path} {k}") for h in v]
            for k, v in data["histories"].items()
        },
        evaluations={k: [float(x) for x in v] for k, v in data["evaluations"].items()},
        settings=data.get("settings", {}),
    )


def run(
    name: str,
    variants: Mapping[str, Any],
    train: Callable[[Any, int], tuple[TrainingHistory, float]],
    *,
    seeds: Iterable[int] = (0, 1, 2),
    description: str = "",
    command: str = "",
    settings: Mapping[str, Any] | None = None,
    out: str | Path | None = None,
) -> Experiment:
    """Train every variant on every seed with ``train(variant_value, seed)`` → (history,
    evaluation return); save the experiment (to ``out``, default the shipped folder)."""
    seeds = [int(s) for s in seeds]
    found: dict[str, list[TrainingHistory]] = {k: [] for k in variants}
    evals: dict[str, list[float]] = {k: [] for k in variants}
    jobs = [(label, seed) for label in variants for seed in seeds]
    bar = progress_bar(len(jobs), desc=name, unit="run")
    for label, seed in jobs:
        history, evaluation = train(variants[label], seed)
        found[label].append(history)
        evals[label].append(float(evaluation))
        bar.update(1)
    bar.close()
    exp = Experiment(name, description, command, seeds, found, evals, dict(settings or {}))
    save(exp, out)
    return exp


from rlcourse.experiments.compare import compare  # noqa: E402 - uses Experiment's API only
