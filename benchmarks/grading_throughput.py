"""Grading throughput: a class of correct submissions graded with ``--jobs 2`` and ``--jobs 1``.

    python benchmarks/grading_throughput.py --students 40 --log grading_bench.log

Builds a class of STUDENTS copies of every course notebook (``course/``) with the exercise
cells filled in from ``solutions/``, grades it with ``python -m rlcourse grade`` once per
``--jobs`` value, checks every exercise passed, and prints the wall times, their ratio, the
time per submission and where the time went (kernel start-up including the library import,
the notebook's own cells — mostly quick-mode training —, the official check cells in the
kernel, and the grader's decisions), summed over the notebooks of the run. Heavy: run it on a
quiet machine, in the background with a log.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
_REGION = re.compile(r"^[ \t]*### (BEGIN|END) SOLUTION[ \t]*\n?", re.MULTILINE)


def filled(course: nbformat.NotebookNode, solution: nbformat.NotebookNode):
    """The course notebook with each exercise cell replaced by the solution's code."""
    answers = {
        c.metadata["rlcourse"]["exercise"]: _REGION.sub("", c.source)
        for c in solution.cells
        if c.cell_type == "code" and c.metadata.get("rlcourse", {}).get("role") == "exercise"
    }
    nb = nbformat.from_dict(json.loads(json.dumps(course)))
    for cell in nb.cells:
        rl = cell.metadata.get("rlcourse", {})
        if rl.get("role") == "exercise":
            cell.source = answers[rl["exercise"]]
    return nb


def build_class(root: Path, students: int, course: Path, solutions: Path) -> int:
    count = 0
    for path in sorted(course.glob("[0-9][0-9]_*.ipynb")):
        nb = filled(nbformat.read(path, as_version=4), nbformat.read(solutions / path.name, 4))
        for k in range(students):
            folder = root / f"student{k:02d}"
            folder.mkdir(parents=True, exist_ok=True)
            nbformat.write(nb, folder / path.name)
            count += 1
    return count


def grade(root: Path, course: Path, jobs: int, out: Path) -> tuple[float, dict]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("RLCOURSE_GRADING")}
    cmd = [
        sys.executable,
        "-m",
        "rlcourse",
        "grade",
        str(root),
        "--course",
        str(course),
        "--out",
        str(out),
        "--jobs",
        str(jobs),
        "--seed",
        "1",
        "--no-progress",
    ]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    return wall, json.loads(out.with_name(out.stem + "_details.json").read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--students", type=int, default=40)
    parser.add_argument("--jobs", type=int, nargs="+", default=[2, 1])
    parser.add_argument("--course", type=Path, default=ROOT / "course")
    parser.add_argument("--solutions", type=Path, default=ROOT / "solutions")
    parser.add_argument("--log", type=Path, default=None, help="also append the report here")
    args = parser.parse_args()
    lines: list[str] = []

    def say(text: str) -> None:
        print(text, flush=True)
        lines.append(text)

    with tempfile.TemporaryDirectory(prefix="rlcourse-bench-") as tmp:
        root = Path(tmp) / "class"
        n = build_class(root, args.students, args.course, args.solutions)
        say(f"class: {args.students} students x {n // args.students} notebooks = {n} submissions")
        walls: dict[int, float] = {}
        for jobs in args.jobs:
            wall, details = grade(root, args.course, jobs, Path(tmp) / f"grades{jobs}.csv")
            walls[jobs] = wall
            rows = [r for r in details["rows"] if r["status"] == "graded"]
            statuses = [e["status"] for r in rows for e in r["exercises"]]
            totals: dict[str, float] = {}
            for r in rows:
                for key, value in r.get("timing", {}).items():
                    totals[key] = totals.get(key, 0.0) + value
            busy = sum(r["seconds"] for r in rows)
            reasons = {e["reason"] for r in rows for e in r["exercises"] if e["status"] != "pass"}
            for reason in sorted(reasons)[:5]:
                say(f"  NOT PASSED: {reason}")
            say(
                f"--jobs {jobs}: wall {wall:.1f} s, {wall / n:.2f} s per submission, "
                f"{statuses.count('pass')}/{len(statuses)} exercises passed"
            )
            parts = ", ".join(f"{k} {v:.0f} s ({100 * v / busy:.0f}%)" for k, v in totals.items())
            say(f"  summed over notebooks ({busy:.0f} s): {parts}")
        if 1 in walls and 2 in walls:
            say(f"speed-up --jobs 2 vs --jobs 1: {walls[1] / walls[2]:.2f}x")
    if args.log:
        with open(args.log, "a", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
