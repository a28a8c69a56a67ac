"""Shipped experiments: run over seeds, save, load back, draw, and refuse what is not one."""

import json
import math

import matplotlib
import pytest

from rlcourse import experiments
from rlcourse.plotting.experiments import plot_over_seeds
from rlcourse.training import TrainingHistory

matplotlib.use("Agg")


def _fake_train(offset, seed):
    rewards = [offset + seed + k for k in range(3 + seed)]
    history = TrainingHistory(
        episode_rewards=rewards,
        average_rewards=rewards,
        q0=[math.nan] * len(rewards),
        losses=[0.5] * len(rewards),
        steps=[10] * len(rewards),
        elapsed=[0.1] * len(rewards),
    )
    return history, offset + 10 * seed


def _run(tmp_path):
    return experiments.run(
        "toy",
        {"low": 0.0, "high": 100.0},
        _fake_train,
        seeds=(0, 1, 2),
        description="a toy",
        command="pytest",
        out=tmp_path / "toy.json",
    )


def test_run_saves_what_load_reads_back(tmp_path):
    exp = _run(tmp_path)
    back = experiments.load(tmp_path / "toy.json")
    assert back.variants == ["low", "high"] and back.seeds == [0, 1, 2]
    assert back.final("high") == [100.0, 110.0, 120.0] == exp.final("high")
    assert back.median("low") == 10.0
    assert [h.episodes for h in back.histories["low"]] == [3, 4, 5]
    assert back.final("low", "average_rewards") == [2.0, 4.0, 6.0]
    assert math.isnan(back.histories["low"][0].q0[0])  # NaN survives JSON


def test_unknown_variant_and_foreign_files_are_refused(tmp_path):
    exp = _run(tmp_path)
    with pytest.raises(KeyError, match="known: low, high"):
        exp.final("medium")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"name": "x"}))
    with pytest.raises(ValueError, match="not an rlcourse experiment"):
        experiments.load(other)
    with pytest.raises(FileNotFoundError, match="shipped experiments"):
        experiments.load("no-such-experiment")
    with pytest.raises(ValueError):
        experiments.load("../escape")


def test_every_shipped_experiment_loads_and_names_its_command():
    for name in experiments.names():
        exp = experiments.load(name)
        assert exp.name == name and exp.command and exp.variants
        assert all(len(v) == len(exp.seeds) for v in exp.evaluations.values())


def test_plot_draws_one_median_per_variant(tmp_path):
    fig = plot_over_seeds(_run(tmp_path), reference=200.0)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[0].startswith("low (evaluation, median of 3: 10)")
    assert labels[1].startswith("high") and labels[2] == "best known 200"


def test_compare_says_whether_the_seeds_ranges_overlap(tmp_path):
    exp = _run(tmp_path)  # low: 0, 10, 20; high: 100, 110, 120; episodes 3, 4, 5
    text = experiments.compare(exp, rule=lambda h: {"episodes": 2} if h.episodes > 3 else None)
    assert "low (the baseline)\n    greedy return [0.0, 10.0, 20.0], median 10.0\n" in text
    assert (
        "median minus the baseline's: +100.0 (every seed above every seed of the baseline)" in text
    )
    assert "MATLAB's rule met at episode ['—', 2, 2]" in text
    text = experiments.compare(exp, baseline="high")
    assert "high (the baseline)" in text and "low (the baseline)" not in text
    assert "median minus the baseline's: -100.0 (every seed below every seed of" in text
    assert "MATLAB's rule" not in text
    assert experiments.compare(exp, variants=["high"]).startswith("high\n")
    exp.evaluations = {"low": [0.0, 30.0, 5.0], "high": [10.0, 20.0, 25.0]}
    assert "+15.0 (the seeds' ranges overlap)" in experiments.compare(exp)


def test_departure_halves_merge_in_the_studys_order_and_refuse_a_mismatch(tmp_path):
    from benchmarks import experiment_departures as departures

    def half(labels, cpu, **settings):
        exp = experiments.Experiment(
            "pendulum-ddpg-departures", "", "", [0, 1], {}, {}, {"task": "pendulum-ddpg"}
        )
        for label in labels:
            exp.histories[label] = [_fake_train(0.0, s)[0] for s in (0, 1)]
            exp.evaluations[label] = [1.0, 2.0]
        exp.settings.update(changed={k: {} for k in labels}, cpu_seconds=cpu, **settings)
        return experiments.save(exp, tmp_path / f"{labels[0][:5]}.json")

    b = half(["MATLAB's noise", "τ = 0.001 (MATLAB)"], 2.0)
    a = half(["as shipped"], 1.0)
    merged = departures.merge([str(b), str(a)])
    assert merged.variants == ["as shipped", "τ = 0.001 (MATLAB)", "MATLAB's noise"]
    assert list(merged.settings["changed"]) == merged.variants
    assert merged.settings["cpu_seconds"] == 3.0
    other = half(["MATLAB's networks and learning settings"], 1.0, max_episodes=9)
    with pytest.raises(SystemExit, match="other task, seeds or settings"):
        departures.merge([str(a), str(other)])
    with pytest.raises(SystemExit, match="overlap"):
        departures.merge([str(a), str(a)])
