"""``python -m rlcourse train`` / ``evaluate``: files written, returns printed, clear errors."""

import json
import subprocess
import sys

import pytest

from rlcourse.__main__ import main


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "cliff.pt"
    code = main(["train", "cliffwalking-qlearning", "--seed", "1", "--out", str(out), "--quick"])
    assert code == 0
    return out


def test_train_writes_checkpoint_curve_and_manifest(trained):
    assert trained.is_file()
    assert trained.with_suffix(".png").stat().st_size > 10_000
    manifest = json.loads(trained.with_suffix(".json").read_text())
    assert manifest["command"] == (
        f"python -m rlcourse train cliffwalking-qlearning --seed 1 --out {trained} --quick"
    )
    assert manifest["seed"] == 1 and manifest["task"] == "cliffwalking-qlearning"
    assert manifest["episodes"] == 300 and manifest["steps"] > 300
    assert manifest["wall_time_s"] > 0
    assert manifest["evaluation"]["return"] == -13.0


def test_episodes_flag_limits_training(tmp_path):
    out = tmp_path / "short.pt"
    args = ["train", "cliffwalking-sarsa", "--episodes", "7", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    assert json.loads(out.with_suffix(".json").read_text())["episodes"] == 7


def test_evaluate_prints_the_return(trained, capsys):
    assert main(["evaluate", str(trained)]) == 0
    assert "mean return: -13.00" in capsys.readouterr().out


def test_unknown_task_is_a_clear_error(tmp_path, capsys):
    assert main(["train", "pendulum-ppo", "--out", str(tmp_path / "x.pt")]) == 2
    err = capsys.readouterr().err
    assert "unknown task 'pendulum-ppo'" in err and "pendulum-dqn" in err


def test_unknown_preset_is_a_clear_error(tmp_path, capsys):
    args = ["train", "pendulum-dqn", "--preset", "fast", "--out", str(tmp_path / "x.pt")]
    assert main(args) == 2
    assert "unknown preset 'fast'" in capsys.readouterr().err


def test_evaluate_missing_and_bad_files(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "missing.pt")]) == 1
    assert "no checkpoint file" in capsys.readouterr().err
    bad = tmp_path / "bad.pt"
    bad.write_text("not a checkpoint")
    assert main(["evaluate", str(bad)]) == 1
    assert "not a readable checkpoint" in capsys.readouterr().err


def test_module_entry_point_runs(trained):
    out = subprocess.run(
        [sys.executable, "-m", "rlcourse", "evaluate", str(trained), "--episodes", "2"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.count("-13.00") == 3  # two episodes and the mean


def test_every_task_builds_its_env_agent_and_options():
    from rlcourse import tasks

    for name in tasks.names():
        task = tasks.get(name)
        agent = task.make_agent(seed=0)
        env = task.make_env()
        assert agent.action_space == env.action_space, name
        assert task.options(quick=True).max_episodes <= 300
        assert task.options(quick=False).max_episodes >= task.options(quick=True).max_episodes


def test_acc_evaluation_uses_the_seven_lead_starts():
    from rlcourse import tasks

    task = tasks.get("acc-ddpg")
    starts = [o["x0_lead"] for o in task.evaluation_reset_options]
    assert starts == [41.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0]


def test_stop_and_eval_flags_replace_the_stop_rule(tmp_path):
    out = tmp_path / "stop.pt"
    args = ["train", "cliffwalking-qlearning", "--out", str(out), "--no-progress"]
    args += ["--stop", "EpisodeCount=4", "--stop", "EvaluationStatistic=-1000", "--eval-every", "2"]
    assert main(args) == 0
    manifest = json.loads(out.with_suffix(".json").read_text())
    assert manifest["episodes"] == 4
    assert manifest["stop_reason"].startswith("EpisodeCount 4 >= 4 and EvaluationStatistic")
    assert (
        "--stop EpisodeCount=4 --stop EvaluationStatistic=-1000 --eval-every 2"
        in (manifest["command"])
    )


def test_bad_stop_flag_is_a_clear_error(tmp_path, capsys):
    args = ["train", "cliffwalking-sarsa", "--out", str(tmp_path / "x.pt"), "--stop", "Reward"]
    assert main(args) == 2
    assert "CRITERIA=VALUE" in capsys.readouterr().err
    args[-1] = "BestReward=3"
    assert main(args) == 2
    assert "unknown stop_criteria 'BestReward'" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("name", "observation"), [("acc-ddpg", "matlab"), ("acc-ddpg-radar", "radar")]
)
def test_evaluate_sets_an_acc_agent_beside_its_yardsticks(name, observation, capsys):
    import re

    from rlcourse import pretrained, references, tasks
    from rlcourse.baselines import AccPIController
    from rlcourse.training import evaluate

    assert main(["evaluate", str(pretrained.path(name))]) == 0
    out = capsys.readouterr().out
    result = tasks.get(name).evaluate(pretrained.load(name))
    starts = [{"x0_lead": x} for x in tasks.ACC_LEAD_STARTS]
    pi = evaluate(
        AccPIController(), tasks.get("acc-ddpg").make_env(), episodes=7, reset_options=starts
    )
    beaten = sum(a > p for a, p in zip(result["returns"], pi, strict=True))
    assert f"mean {sum(pi) / 7:.2f}; the agent beats it from {beaten} of 7 starts" in out
    law = references.ACC_BEST_FEEDBACK_LAW[observation]
    gap = re.search(r"best feedback law found for .*: mean (\S+) \(the agent: (\S+)\)", out)
    assert float(gap[1]) == law and float(gap[2]) == pytest.approx(result["return"] - law, abs=0.05)
