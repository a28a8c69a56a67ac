"""Notebook 05's warm-up measurements: what the 2000 warm-up steps put in the buffer (printed by
the notebook, as its prose says), and the shipped experiment over seeds, when it is shipped."""

import re
from pathlib import Path

import nbformat
import pytest

from benchmarks import experiment_acc_warmup as script
from rlcourse import experiments

ROOT = Path(__file__).resolve().parents[1]
LINE = re.compile(
    r"^(.+?) +reward per sample +(\S+), bonus earned in +(\S+)% of samples, "
    r"median \|e\| +(\S+) m/s, crashes or reversals: (\d+)$",
    re.MULTILINE,
)


def _warmup_lines() -> dict[str, tuple[float, float, float, int]]:
    nb = nbformat.read(ROOT / "solutions" / "05_acc.ipynb", as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code" and "def warmup_samples" in cell.source:
            assert "NBVAL_IGNORE_OUTPUT" not in cell.source  # nbval compares what is parsed here
            text = "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")
            return {
                m[1]: (float(m[2].replace("\u2212", "-")), float(m[3]), float(m[4]), int(m[5]))
                for m in LINE.finditer(text)
            }
    raise AssertionError("05_acc: no warm-up measurement cell")


def test_the_prose_on_the_warmup_buffer_matches_what_is_printed():
    lines = _warmup_lines()
    p = lines["P controller + noise (shipped)"]
    uniform, actor = lines["uniformly random"], lines["untrained actor + noise (MATLAB)"]
    # "only the P controller's buffer holds samples that earned the bonus"
    assert p[1] > 0 and uniform[1] == 0 and actor[1] == 0
    # "the random accelerations crash or reverse; the untrained actor drifts with a large error"
    assert uniform[3] > 0 and actor[2] > 5 * p[2]
    assert p[0] > actor[0] and p[0] > uniform[0]


shipped = pytest.mark.skipif(
    script.NAME not in experiments.names(), reason="the ACC warm-up experiment is not shipped"
)


@shipped
def test_the_experiment_was_run_with_the_scripts_settings():
    exp = experiments.load(script.NAME)
    assert exp.command == script.COMMAND
    assert exp.seeds == [0, 1, 2]
    assert exp.variants == list(script.VARIANTS)
    assert exp.settings["episodes"] == script.EPISODES
    assert exp.settings["changed"] == script.CHANGED
    for label in exp.variants:
        runs = exp.histories[label]
        assert [h.episodes for h in runs] == [script.EPISODES] * len(exp.seeds), label
        assert all(sum(h.steps) == h.total_steps for h in runs), label
        assert len(exp.final(label)) == len(exp.seeds)


@shipped
def test_the_prose_on_the_experiment_matches_its_medians():
    # 05: "the P-controller warm-up gives the best median of the three and the uniformly random
    # warm-up the worst, with MATLAB's start (no warm-up) in between"
    exp = experiments.load(script.NAME)
    p, uniform, none = (exp.median(label) for label in script.VARIANTS)
    assert p > none > uniform
