"""A shipped agent's training command rerun on this machine, kept as an experiment.

A shipped agent whose recorded command, rerun, does not give the identical checkpoint (it was
trained on another CPU, and PyTorch's kernels round differently) cannot ship "its" history.
What a notebook can show instead is the whole training curve of the same command rerun here,
labelled as such. ``python -m rlcourse train`` writes the run's history and manifest; this
script stores them as the experiment ``<task>-rerun`` (one variant, one seed)::

    OMP_NUM_THREADS=1 python -m rlcourse train acc-ddpg --seed 0 --out /tmp/acc-ddpg.pt
    python -m benchmarks.experiment_rerun /tmp/acc-ddpg.pt

writes ``rlcourse/experiments/acc-ddpg-rerun.json`` (``--out`` elsewhere).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rlcourse import experiments, histories

LABEL = "the shipped agent's command, rerun"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", help="the .pt that python -m rlcourse train wrote")
    parser.add_argument("--out", default=None, help="file to write (default: the shipped one)")
    args = parser.parse_args()
    checkpoint = Path(args.checkpoint)
    manifest = json.loads(checkpoint.with_suffix(".json").read_text())
    history = histories.load(histories.path_for(checkpoint))
    if history.total_steps != manifest["steps"]:
        raise SystemExit(f"{checkpoint}: its history and its manifest are of different runs")
    exp = experiments.Experiment(
        name=f"{manifest['task']}-rerun",
        description=f"{manifest['task']}: the shipped agent's training command, rerun here",
        command=manifest["command"].replace(str(checkpoint), "/tmp/" + checkpoint.name)
        + f" && python -m benchmarks.experiment_rerun /tmp/{checkpoint.name}",
        seeds=[int(manifest["seed"])],
        histories={LABEL: [history]},
        evaluations={LABEL: [float(manifest["evaluation"]["return"])]},
        settings={
            "task": manifest["task"],
            "preset": manifest["preset"],
            "evaluation": manifest["evaluation"],
            "kept_best_evaluation": manifest["kept_best_evaluation"],
            "versions": manifest.get("versions"),
        },
    )
    print(f"wrote {experiments.save(exp, args.out)}")


if __name__ == "__main__":
    main()
