"""The shipped ACC warm-up experiment: produced by its script's settings, and what notebook 05
says about it holds for the file."""

import pytest

from benchmarks import experiment_acc_warmup as script
from rlcourse import experiments

pytestmark = pytest.mark.skipif(
    script.NAME not in experiments.names(), reason="the ACC warm-up experiment is not shipped"
)


@pytest.fixture(scope="module")
def exp():
    return experiments.load(script.NAME)


def test_it_was_run_with_the_scripts_settings(exp):
    assert exp.command == script.COMMAND
    assert exp.seeds == [0, 1, 2]
    assert exp.variants == list(script.VARIANTS)
    assert exp.settings["episodes"] == script.EPISODES
    assert exp.settings["changed"] == {k: v for k, v in script.CHANGED.items()}
    for label in exp.variants:
        runs = exp.histories[label]
        assert [h.episodes for h in runs] == [script.EPISODES] * len(exp.seeds), label
        assert all(sum(h.steps) == h.total_steps for h in runs), label
        assert len(exp.final(label)) == len(exp.seeds)
