"""Training histories: the train command keeps one beside the checkpoint, it reads back exactly,
and the shipped agents' histories agree with their manifests."""

import json
import math

import pytest

from rlcourse import histories, pretrained
from rlcourse.__main__ import main
from rlcourse.training import TrainingHistory


def _history() -> TrainingHistory:
    return TrainingHistory(
        episode_rewards=[-300.0, -120.5, -80.25],
        average_rewards=[-300.0, -210.25, -166.9166],
        q0=[math.nan, -5.5, -3.0],  # e.g. no critic estimate in the first episode
        losses=[math.nan, 0.5, 0.25],
        steps=[100, 60, 40],
        elapsed=[0.1, 0.2, 0.3],
        logs={"epsilon": [0.9, 0.8, 0.7]},
        evaluations=[(2, -90.0)],
        best_evaluation=(2, -90.0),
        total_steps=200,
        wall_time=0.3,
        stop_reason="max_episodes (3) reached",
    )


def _same(a: TrainingHistory, b: TrainingHistory) -> bool:
    """Equal field by field, NaN equal to NaN."""
    da, db = a.to_dict(), b.to_dict()
    return json.dumps(histories._plain(da)) == json.dumps(histories._plain(db))


def test_history_round_trip_keeps_every_field_and_nan(tmp_path):
    history = _history()
    file = histories.save(history, tmp_path / "sub" / "x.history.json")
    loaded = histories.load(file)
    assert _same(history, loaded)
    assert math.isnan(loaded.q0[0]) and loaded.q0[1] == -5.5
    assert loaded.evaluations == [(2, -90.0)] and loaded.best_evaluation == (2, -90.0)
    assert loaded.episodes == 3 and loaded.logs["epsilon"] == [0.9, 0.8, 0.7]
    json.loads(file.read_text())  # strict JSON: no NaN literals


def test_path_for_sits_beside_the_checkpoint(tmp_path):
    assert histories.path_for(tmp_path / "runs" / "a.pt") == tmp_path / "runs" / "a.history.json"


def test_other_files_are_refused_clearly(tmp_path):
    with pytest.raises(FileNotFoundError, match="no training history"):
        histories.load(tmp_path / "missing.json")
    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps({"task": "pendulum-dqn"}))
    with pytest.raises(ValueError, match="not an rlcourse training history"):
        histories.load(manifest)
    with pytest.raises(TypeError, match="TrainingHistory"):
        histories.save({"episode_rewards": []}, tmp_path / "y.json")
    with pytest.raises(ValueError, match="unknown pretrained agent"):
        histories.pretrained("pendulum-sac")


def test_train_command_writes_the_history_it_trained_with(tmp_path):
    out = tmp_path / "cliff.pt"
    code = main(["train", "cliffwalking-sarsa", "--seed", "2", "--out", str(out), "--quick"])
    assert code == 0
    manifest = json.loads(out.with_suffix(".json").read_text())
    history = histories.load(histories.path_for(out))
    assert history.episodes == manifest["episodes"] == len(history.steps)
    assert sum(history.steps) == history.total_steps == manifest["steps"]
    assert history.average_rewards[-1] == manifest["final_average_reward"]
    assert history.stop_reason == manifest["stop_reason"]


# The shipped agents whose history is the shipped agent's own: their recorded command, re-run,
# gave the identical checkpoint, or (acc-ddpg-radar) the history was written by the same run.
WITH_HISTORY = ("pendulum-ddpg", "pendulum-dqn", "acc-ddpg-radar")


@pytest.mark.parametrize("name", WITH_HISTORY)
def test_shipped_histories_match_their_manifests(name):
    manifest = pretrained.manifest(name)
    history = histories.pretrained(name)
    assert history.episodes == manifest["episodes"]
    assert sum(history.steps) == history.total_steps == manifest["steps"]
    assert history.average_rewards[-1] == manifest["final_average_reward"]
    assert history.stop_reason == manifest["stop_reason"]
    kept = manifest["kept_best_evaluation"]
    if kept is not None:
        assert history.best_evaluation == (kept["after_episode"], kept["mean_evaluation_return"])
