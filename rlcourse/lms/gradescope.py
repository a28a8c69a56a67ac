"""``python -m rlcourse gradescope --out autograder.zip``: an autograder for Gradescope.

The zip holds what Gradescope's autograder specification asks for, at its top level:

- ``setup.sh``: run once when the image is built (as root, in ``/autograder/source``):
  installs Python, bubblewrap (the OS sandbox, where the image allows it), the pinned
  environment (``requirements.txt``, torch from PyTorch's CPU index) into
  ``/autograder/venv``, and this course's package from ``package/``;
- ``run_autograder``: run for every submission; starts :mod:`rlcourse.lms.autograder`, which
  grades ``/autograder/submission/`` exactly as ``rlcourse grade`` does and writes
  ``/autograder/results/results.json``;
- ``course/``: the official notebooks; ``rlcourse-autograder.json``: the assignment's
  notebooks, the tests' visibility and the grading limits.

Choose the Ubuntu 24.04 base image (Python ≥ 3.11). Gradescope's own manual grading takes
the questions marked by hand.
"""

from __future__ import annotations

import argparse
import json
import sys
import zipfile
from pathlib import Path

from rlcourse.lms.collect import course_notebooks

__all__ = ["build_autograder"]

REPO = Path(__file__).resolve().parents[2]
VISIBILITIES = ("visible", "hidden", "after_due_date", "after_published")
PACKAGE_SUFFIXES = {".py", ".json", ".pt", ".npz", ".png"}
# editing, linting, the browser test and grading with nbgrader: the autograder needs none
NOT_IN_IMAGE = ("jupyterlab", "ruff", "playwright", "nbgrader")

SETUP_SH = """#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image.
set -euo pipefail
cd /autograder/source
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends python3 python3-venv python3-pip bubblewrap
python3 -c 'import sys; sys.exit(sys.version_info < (3, 11))' || {
  echo "rlcourse needs Python >= 3.11: choose Gradescope's Ubuntu 24.04 base image" >&2
  exit 1
}
python3 -m venv /autograder/venv
/autograder/venv/bin/pip install --upgrade pip
/autograder/venv/bin/pip install torch=={torch} --index-url https://download.pytorch.org/whl/cpu
/autograder/venv/bin/pip install -r requirements.txt
/autograder/venv/bin/pip install --no-deps ./package
/autograder/venv/bin/python -c "import rlcourse.checks, rlcourse.grading.grade"
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Gradescope runs this for every submission; results go to $ROOT/results/results.json.
ROOT="${RLCOURSE_AUTOGRADER_ROOT:-/autograder}"
PYTHON="${RLCOURSE_AUTOGRADER_PYTHON:-/autograder/venv/bin/python}"
export RLCOURSE_AUTOGRADER_ROOT="$ROOT"
cd "$ROOT/source"
exec "$PYTHON" -m rlcourse.lms.autograder
"""


def _requirements(environment: Path) -> tuple[str, str]:
    """``environment.txt`` without the editable install, torch and the editing tools; torch's
    version."""
    keep, torch = [], ""
    for line in environment.read_text(encoding="utf-8").splitlines():
        spec = line.split("#", 1)[0].strip()
        if not spec or spec.startswith("-e"):
            continue
        if spec.split("==", 1)[0] in NOT_IN_IMAGE:
            continue
        if spec.startswith("torch=="):
            torch = spec.split("==", 1)[1]
            continue
        keep.append(spec)
    if not torch:
        raise ValueError(f"{environment} pins no torch==VERSION")
    return "\n".join(keep) + "\n", torch


def _add(zf: zipfile.ZipFile, name: str, text: str, executable: bool = False) -> None:
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (0o100755 if executable else 0o100644) << 16
    zf.writestr(info, text)


def build_autograder(
    out: str | Path,
    course_dir: str | Path = "course",
    *,
    notebooks: list[str] | None = None,
    visibility: str = "visible",
    cell_timeout: float | None = None,
    notebook_timeout: float | None = None,
) -> list[str]:
    """Write the autograder zip; returns the names of its files."""
    course_dir = Path(course_dir)
    known = course_notebooks(course_dir)
    chosen = notebooks or known
    unknown = [n for n in chosen if n not in known]
    if unknown:
        raise ValueError(f"unknown notebook(s) {', '.join(unknown)}; the course has {known}")
    if visibility not in VISIBILITIES:
        raise ValueError(f"visibility {visibility!r}: use one of {', '.join(VISIBILITIES)}")
    requirements, torch = _requirements(REPO / "environment.txt")
    settings = {}
    if cell_timeout is not None:
        settings["cell_timeout"] = cell_timeout
    if notebook_timeout is not None:
        settings["notebook_timeout"] = notebook_timeout
    config = {"notebooks": chosen, "visibility": visibility, "settings": settings}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w") as zf:
        _add(zf, "setup.sh", SETUP_SH.replace("{torch}", torch), executable=True)
        _add(zf, "run_autograder", RUN_AUTOGRADER, executable=True)
        _add(zf, "requirements.txt", requirements)
        _add(zf, "rlcourse-autograder.json", json.dumps(config, indent=1) + "\n")
        for name in known:
            _add(zf, f"course/{name}.ipynb", (course_dir / f"{name}.ipynb").read_text("utf-8"))
        for name in ("pyproject.toml", "README.md"):
            _add(zf, f"package/{name}", (REPO / name).read_text(encoding="utf-8"))
        package = REPO / "rlcourse"
        for path in sorted(package.rglob("*")):
            if (
                path.is_file()
                and path.suffix in PACKAGE_SUFFIXES
                and "__pycache__" not in path.parts
            ):
                info = zipfile.ZipInfo(
                    f"package/{path.relative_to(REPO).as_posix()}", date_time=(2020, 1, 1, 0, 0, 0)
                )
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o100644 << 16
                zf.writestr(info, path.read_bytes())
        return zf.namelist()


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``python -m rlcourse gradescope``."""
    parser.add_argument("--out", type=Path, default=Path("autograder.zip"), help="zip to write")
    parser.add_argument("--course", type=Path, default=Path("course"), help="official notebooks")
    parser.add_argument(
        "--notebook",
        action="append",
        default=None,
        help="a notebook of this assignment (repeat; default: all)",
    )
    parser.add_argument(
        "--visibility", default="visible", choices=VISIBILITIES, help="when students see tests"
    )
    parser.add_argument("--cell-timeout", type=float, default=None, help="seconds per cell")
    parser.add_argument("--notebook-timeout", type=float, default=None, help="seconds per notebook")


def run(args: argparse.Namespace) -> int:
    """Entry point of ``python -m rlcourse gradescope``."""
    try:
        names = build_autograder(
            args.out,
            args.course,
            notebooks=args.notebook,
            visibility=args.visibility,
            cell_timeout=args.cell_timeout,
            notebook_timeout=args.notebook_timeout,
        )
    except (FileNotFoundError, ValueError) as exc:
        print(f"gradescope: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} ({len(names)} files): upload it as the assignment's autograder")
    return 0
