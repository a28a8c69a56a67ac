"""The ACC learner experiments (``benchmarks/experiment_acc_learners.py``) change what they say
they change, and the held-out comparison (``benchmarks/acc_heldout.py``) reproduces from the
stored feedback laws; the RESULTS.md paragraph on them quotes the files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rlcourse import references, tasks
from rlcourse.envs.acc_model import acc_reward

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"


def _agent(**overrides):
    import dataclasses

    task = tasks.get("acc-ddpg")
    config = dataclasses.replace(task.config(), **overrides)
    return task.make_agent(seed=0, config=config)


def test_annealed_bonus_narrows_to_matlabs_reward():
    from benchmarks.experiment_acc_learners import AnnealedBonus

    reward = AnnealedBonus(0.3, 100)
    widths = []
    for _ in range(100):
        widths.append(reward.width())
        reward(0.4, 0.1)
    assert widths[0] == 0.3 and all(a > b for a, b in zip(widths, widths[1:], strict=False))
    assert reward.width() == 0.0
    for e in (0.0, 0.49, 0.51, 3.0):  # after the schedule: exactly MATLAB's step bonus
        assert reward(e, 0.5) == acc_reward(e, 0.5)
    wide = AnnealedBonus(0.3, 100)
    assert 0.0 < wide(0.6, 0.0) - acc_reward(0.6, 0.0) < 1.0  # outside the step, some bonus


def test_n_step_returns_store_discounted_sums_and_bootstrap_factors():
    from benchmarks.experiment_acc_learners import n_step_returns

    agent = _agent(learning_starts=10_000)  # no learning: only what is stored
    gamma, n = agent.config.gamma, 3
    n_step_returns(agent, n)
    assert agent.config.gamma == pytest.approx(gamma**n)
    obs = [np.full(3, float(i), dtype=np.float32) for i in range(8)]
    rewards = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    agent.begin_episode()
    for t, r in enumerate(rewards):
        last = t == len(rewards) - 1
        agent.observe(obs[t], np.zeros(1, np.float32), r, obs[t + 1], False, last)
    stored = agent.buffer
    assert len(stored) == len(rewards)  # one transition per step, the tail flushed at the end
    for t in range(len(rewards)):
        k = min(n, len(rewards) - t)
        expected = sum(gamma**i * rewards[t + i] for i in range(k))
        assert stored.rewards[t] == pytest.approx(expected, rel=1e-6)
        assert stored.obs[t][0] == t
        assert stored.next_obs[t][0] == t + k
        # eq. 4.6 multiplies Q_t(S') by γ^n·(1 − terminated): that must be γ^k
        factor = gamma**n * (1.0 - stored.terminated[t])
        assert factor == pytest.approx(gamma**k, rel=1e-6)


def test_n_step_returns_do_not_bootstrap_a_terminated_episode():
    from benchmarks.experiment_acc_learners import n_step_returns

    agent = _agent(learning_starts=10_000)
    n_step_returns(agent, 5)
    agent.begin_episode()
    o = np.zeros(3, np.float32)
    for t in range(3):
        agent.observe(o, np.zeros(1, np.float32), 1.0, o, t == 2, False)
    assert list(agent.buffer.terminated[:3]) == [1.0, 1.0, 1.0]


HELDOUT = json.loads((RESULTS / "acc-heldout.json").read_text())


@pytest.mark.parametrize("observation", ["matlab", "radar"])
def test_heldout_comparison_reproduces_from_the_stored_laws(observation):
    from benchmarks import acc_heldout

    means = HELDOUT["means"][observation]
    # on the judged starts the stored law is the reference the issue targets
    assert round(means["law"]["judged"], 1) == references.ACC_BEST_FEEDBACK_LAW[observation]
    starts = acc_heldout.START_SETS["validation"]
    runs = acc_heldout.episodes(acc_heldout.law(observation), observation, starts)
    again = np.mean([runs[x].total_reward for x in starts])
    assert again == pytest.approx(means["law"]["validation"], abs=0.5)
    assert HELDOUT["starts"]["validation"] == list(tasks.ACC_VALIDATION_STARTS)
    assert HELDOUT["starts"]["all"] == [float(x) for x in range(41, 101)]


def test_reward_parts_add_up_to_the_return():
    from benchmarks import acc_heldout

    (run,) = acc_heldout.episodes(acc_heldout.law("matlab"), "matlab", (80.0,)).values()
    parts = acc_heldout.reward_parts(run)
    assert len(run) == 600 and not run.terminated
    total = parts["bonus_steps"] - parts["error_cost"] - parts["effort_cost"]
    assert total == pytest.approx(run.total_reward, abs=1e-6)
    assert 0 < parts["bonus_steps"] <= 600


def _section() -> str:
    text = (ROOT / "benchmarks" / "RESULTS.md").read_text().replace("\u2212", "-")
    start = text.index("- **ACC agents: why not within 10 of the feedback laws?**")
    end = text.index("<!-- BEGIN GENERATED -->", start)
    return " ".join(text[start:end].split())  # one line: the wrapping may fall anywhere


def _window_medians(label: str) -> list[tuple[float, float]]:
    """Per seed of notebook 05's observation experiment: the median validation return of the
    evaluations in episodes 51–100 and in 101–150."""
    histories = json.loads(
        (ROOT / "rlcourse" / "experiments" / "acc-observations.json").read_text()
    )
    medians = []
    for run in histories["histories"][label]:
        evaluations = run["evaluations"]
        medians.append(
            tuple(
                float(np.median([v for e, v in evaluations if a <= e <= b]))
                for a, b in ((51, 100), (101, 150))
            )
        )
    return medians


def _learners() -> dict[tuple[str, str, int], float]:
    runs = json.loads((RESULTS / "acc-learners.json").read_text())["runs"]
    return {(r["observation"], r["variant"], r["seed"]): r["mean"] for r in runs}


def _gaps() -> dict[str, float]:
    return {
        f"{o} {name}": m["law"][name] - m["agent"][name]
        for o, m in HELDOUT["means"].items()
        for name in HELDOUT["starts"]
    }


def test_results_paragraph_quotes_the_files():
    section = _section()
    gaps = _gaps()
    for key in ("matlab judged", "matlab all", "radar judged", "radar all"):
        assert f"{gaps[key]:.1f}" in section, key
    for o in ("matlab", "radar"):
        means = HELDOUT["means"][o]
        assert f"{means['law']['all']:+.1f}" in section, o
        assert f"{means['agent']['judged']:+.1f}" in section, o  # the shipped agent
        for who in ("law", "agent"):
            assert f"{means[who]['parts']['bonus_steps']:.1f}" in section, (o, who)
    for who in ("law", "agent"):
        assert f"{HELDOUT['means']['matlab'][who]['parts']['effort_cost']:.1f}" in section, who
    learners = _learners()
    for (o, variant, seed), mean in learners.items():
        assert f"{mean:+.1f}" in section, (o, variant, seed)
    for label in ("MATLAB's observation", "radar observation"):
        for middle, last in _window_medians(label):
            assert f"{middle:+.1f} → {last:+.1f}" in section, label
    for observation in ("matlab", "radar"):  # what the issue asks: within 10 of the law
        assert f"{references.ACC_BEST_FEEDBACK_LAW[observation] - 10:+.1f}" in section
    for observation in ("matlab", "radar"):  # what the issue asks: within 10 of the law
        assert f"{references.ACC_BEST_FEEDBACK_LAW[observation] - 10:+.1f}" in section
    runs = json.loads((RESULTS / "acc-learners.json").read_text())["runs"]
    for r in runs:
        if r["variant"] == "preset" and r["seed"] == 0:
            assert f"{r['cpu_seconds']:.0f} CPU s" in section, r["observation"]
