"""The Gradescope autograder: the zip's contents, and run_autograder in a simulated tree."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from lms_fixtures import student, write_course
from test_grading import GOOD_QR, NB, WRONG_EG

from rlcourse.grading.restore import load_course
from rlcourse.lms.autograder import results_document
from rlcourse.lms.gradescope import build_autograder

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def autograder(tmp_path: Path) -> Path:
    course = write_course(tmp_path / "course")
    out = tmp_path / "autograder.zip"
    result = subprocess.run(
        [sys.executable, "-m", "rlcourse", "gradescope", "--course", str(course), "--out", str(out)]
        + ["--cell-timeout", "20"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return out


def _check_results(document: dict, max_scores: dict[str, float]) -> None:
    """Gradescope's results.json: the fields and types its specification names."""
    assert isinstance(document["score"], float)
    assert isinstance(document["output"], str)
    assert document["visibility"] in {"visible", "hidden", "after_due_date", "after_published"}
    assert document["stdout_visibility"] in {"visible", "hidden"}
    assert isinstance(document["execution_time"], float)
    names = []
    for test in document["tests"]:
        assert set(test) == {
            "name",
            "number",
            "score",
            "max_score",
            "status",
            "output",
            "visibility",
        }
        assert isinstance(test["score"], float) and isinstance(test["max_score"], float)
        assert 0 <= test["score"] <= test["max_score"]
        assert test["status"] in {"passed", "failed"}
        assert (test["status"] == "passed") == (test["score"] == test["max_score"])
        assert isinstance(test["output"], str) and test["output"]
        names.append(test["name"])
    assert {t["name"]: t["max_score"] for t in document["tests"]} == max_scores
    assert document["score"] == sum(t["score"] for t in document["tests"])


def test_zip_holds_what_gradescope_runs(autograder: Path) -> None:
    with zipfile.ZipFile(autograder) as zf:
        names = set(zf.namelist())
        modes = {i.filename: i.external_attr >> 16 for i in zf.infolist()}
        requirements = zf.read("requirements.txt").decode()
        setup = zf.read("setup.sh").decode()
        config = json.loads(zf.read("rlcourse-autograder.json"))
    assert {"setup.sh", "run_autograder", f"course/{NB}.ipynb", "package/pyproject.toml"} <= names
    assert "package/rlcourse/lms/autograder.py" in names
    assert "package/rlcourse/checks/registry.py" in names
    assert not any("__pycache__" in n for n in names)
    assert modes["setup.sh"] & stat.S_IXUSR and modes["run_autograder"] & stat.S_IXUSR
    assert "-e ." not in requirements and "torch" not in requirements
    assert "nbclient==" in requirements and "pytest-xdist==" in requirements
    for tool in ("jupyterlab", "ruff", "playwright", "nbgrader"):
        assert tool not in requirements
    assert "torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu" in setup
    assert "bubblewrap" in setup
    assert config["notebooks"] == [NB] and config["settings"] == {"cell_timeout": 20.0}


def test_builder_refuses_unknown_notebooks(tmp_path: Path) -> None:
    course = write_course(tmp_path / "course")
    with pytest.raises(ValueError, match="unknown notebook"):
        build_autograder(tmp_path / "a.zip", course, notebooks=["09_nothing"])


def test_results_for_a_notebook_not_handed_in(tmp_path: Path) -> None:
    course_dir = write_course(tmp_path / "course")
    course = load_course(course_dir)
    document = results_document([], [NB], course, "after_published", 1.0)
    _check_results(document, {"1.2 quadratic_reward": 2.0, "1.4 epsilon_greedy": 3.0})
    assert document["score"] == 0.0
    assert all("was not in your submission" in t["output"] for t in document["tests"])
    assert all(t["visibility"] == "after_published" for t in document["tests"])


def test_run_autograder_in_a_simulated_tree(tmp_path: Path, autograder: Path) -> None:
    """One upload, renamed and in a subfolder: 1.2 right, 1.4 wrong; results.json checked."""
    root = tmp_path / "autograder"
    with zipfile.ZipFile(autograder) as zf:
        zf.extractall(root / "source")
    upload = root / "submission" / "my upload" / "final version.ipynb"
    upload.parent.mkdir(parents=True)
    upload.write_bytes(student(GOOD_QR, WRONG_EG))
    (root / "submission" / "notes.txt").write_text("hello")
    env = dict(os.environ)
    env.update(
        RLCOURSE_AUTOGRADER_ROOT=str(root),
        RLCOURSE_AUTOGRADER_PYTHON=sys.executable,
        PYTHONPATH=str(ROOT),
    )
    result = subprocess.run(
        ["bash", str(root / "source" / "run_autograder")],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    document = json.loads((root / "results" / "results.json").read_text(encoding="utf-8"))
    _check_results(document, {"1.2 quadratic_reward": 2.0, "1.4 epsilon_greedy": 3.0})
    tests = {t["name"]: t for t in document["tests"]}
    assert tests["1.2 quadratic_reward"]["status"] == "passed"
    failed = tests["1.4 epsilon_greedy"]
    assert failed["status"] == "failed" and failed["output"].startswith("fail: Exercise 1.4")
    assert document["score"] == 2.0
    assert "notes.txt" in document["output"]  # the stray upload is named, not dropped
