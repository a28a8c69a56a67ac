"""What the notebooks say about their shipped experiments is what the shipped files show.

Each test quotes the sentence it checks. The experiments are made by the scripts in
``benchmarks/`` (their commands are in each file); rerunning one on another CPU can change its
numbers, and then these tests say which sentence has to be rewritten.
"""

import numpy as np
import pytest

from benchmarks import experiment_departures as departures
from rlcourse import experiments, tasks


def _load(name):
    if name not in experiments.names():
        pytest.skip(f"the experiment {name} is not shipped")
    return experiments.load(name)


def _rule_episodes(exp, label, task):
    rule = tasks.get(task).first_meets_matlab_rule
    return [(rule(h) or {}).get("episodes") for h in exp.histories[label]]


def _overlap(a, b):
    return max(a) >= min(b) and max(b) >= min(a)


def test_departures_files_were_made_by_the_script_with_its_variants():
    for task, study in departures.STUDIES.items():
        exp = _load(f"{task}-departures")
        assert exp.seeds == [0, 1, 2] and exp.settings["max_episodes"] == study.max_episodes
        expected = departures.variants(tasks.get(task), study)
        assert exp.variants == list(expected)
        for label, changed in expected.items():
            stored = exp.settings["changed"][label]
            assert stored == {k: list(v) if isinstance(v, tuple) else v for k, v in changed.items()}
            assert all(h.episodes <= study.max_episodes for h in exp.histories[label])


def test_04_the_epsilon_floor_and_matlabs_dqn_settings():
    exp = _load("pendulum-dqn-departures")
    shipped, floor, matlab = exp.variants
    # "With MATLAB's floor the runs meet MATLAB's rule a little earlier"
    early = _rule_episodes(exp, floor, "pendulum-dqn")
    assert None not in early
    assert np.median(early) < np.median(_rule_episodes(exp, shipped, "pendulum-dqn"))
    # "the greedy returns of the two floors overlap over the seeds"
    assert _overlap(exp.final(shipped), exp.final(floor))
    # "with them no seed meets the stop rule within 40 episodes, and every seed ends below
    # every seed of the preset"
    assert all(h.episodes == 40 for h in exp.histories[matlab])
    assert _rule_episodes(exp, matlab, "pendulum-dqn") == [None] * 3
    assert max(exp.final(matlab)) < min(exp.final(shipped))


def test_05_the_acc_rerun_is_the_shipped_command_and_ended_elsewhere():
    from rlcourse import pretrained

    exp = _load("acc-ddpg-rerun")
    manifest = pretrained.manifest("acc-ddpg")
    (history,) = exp.histories[exp.variants[0]]
    # "the same preset, seed and budget of 150 episodes"
    assert exp.settings["preset"] == manifest["preset"] and exp.seeds == [manifest["seed"]]
    assert history.episodes == manifest["episodes"] == 150
    assert exp.command.startswith("python -m rlcourse train acc-ddpg --seed 0 ")
    # "its command rerun on another processor does not give the same agent" (if it did, the
    # history belongs with the shipped agent: tests/test_histories.py's WITH_HISTORY)
    assert exp.final(exp.variants[0])[0] != manifest["evaluation"]["return"]


def test_02_the_target_network_tau_and_the_critics_size():
    exp = _load("cartpole-target-network")
    notebook, no_target, matlab_tau, small = exp.variants

    def best(label):
        return [max(h.average_rewards) for h in exp.histories[label]]

    # 2.q1's model answer: "the run without a target network does no worse (on one seed it
    # even reaches the stop value)"
    assert np.median(exp.final(no_target)) >= np.median(exp.final(notebook))
    assert any(h.average_rewards[-1] >= 475 for h in exp.histories[no_target])
    # "every seed's best 5-episode average stays below every seed's with τ = 0.005"
    assert max(best(matlab_tau)) < min(best(notebook))
    # "its seeds' greedy returns overlap those of the 64 × 64 critic"
    assert _overlap(exp.final(small), exp.final(notebook))


def test_03_the_broadcast_bug_fails_to_learn_as_question_38_says():
    from rlcourse.checks import ddpg_questions

    exp = _load("ddpg-broadcast-bug")
    right, bug = exp.variants
    assert exp.seeds == [0, 1, 2] and exp.settings["episodes"] == 20
    hanging = -400 * np.pi**2  # the return of hanging still for the whole episode
    # "fails": the returns "stay near those of doing nothing" (within 10 % of hanging still),
    # while the right loss learns the swing-up
    assert all(abs(r - hanging) < 0.1 * abs(hanging) for r in exp.final(bug))
    assert max(exp.final(right)) > 0.5 * hanging and min(exp.final(right)) > max(exp.final(bug))
    assert ddpg_questions.predict_broadcast_bug() == "fails"  # the answer the check expects


def test_05_acc_noise_and_matlabs_learning_settings():
    import gymnasium as gym

    import rlcourse.envs  # noqa: F401 - registers the ACC env
    from rlcourse.tasks import ACC_LEAD_STARTS
    from rlcourse.training import evaluate

    exp = _load("acc-ddpg-departures")
    shipped, noise, matlab = exp.variants

    class FullThrottle:
        def act(self, obs, explore=False):
            return np.array([2.0], dtype=np.float32)

    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")
    starts = [{"x0_lead": x} for x in ACC_LEAD_STARTS]
    full = np.mean(evaluate(FullThrottle(), env, episodes=len(starts), reset_options=starts))
    # "the two noises' ranges over the seeds overlap"
    assert _overlap(exp.final(shipped), exp.final(noise))
    # "every seed's agent ends at the return of full throttle"
    assert all(abs(r - full) < 1.0 for r in exp.final(matlab))
    assert min(exp.final(shipped)) > full + 500


def test_04_matlabs_tau_noise_and_ddpg_settings():
    exp = _load("pendulum-ddpg-departures")
    shipped = exp.final("as shipped")
    for label in (
        "τ = 0.001 (MATLAB)",
        "MATLAB's noise",
        "MATLAB's networks and learning settings",
    ):
        # "no seed meets MATLAB's rule within 25 episodes" (for each of the three groups)
        assert _rule_episodes(exp, label, "pendulum-ddpg") == [None] * 3, label
    # τ: "every seed's greedy swing-up ends below every seed of the preset"
    assert max(exp.final("τ = 0.001 (MATLAB)")) < min(shipped)
    # noise: "yet the greedy returns overlap those of the preset"
    assert _overlap(exp.final("MATLAB's noise"), shipped)
    # networks: "one seed learns a swing-up close to the preset's, the other two end far below"
    networks = sorted(exp.final("MATLAB's networks and learning settings"))
    assert networks[2] > min(shipped) - 50 and networks[1] < min(shipped) - 300


def test_03_the_tau_sweep():
    exp = _load("pendulum-ddpg-departures")
    # "With τ = 0.001 no seed learns the swing-up within 25 episodes" (below every seed of the
    # preset, as 04 says); "τ = 0.05 meets MATLAB's rule on every seed, and every seed's greedy
    # return is above every seed's of the preset"
    assert exp.settings["max_episodes"] == 25
    assert max(exp.final("τ = 0.001 (MATLAB)")) < -1000
    assert None not in _rule_episodes(exp, "τ = 0.05", "pendulum-ddpg")
    assert min(exp.final("τ = 0.05")) > max(exp.final("as shipped"))


def test_05_the_safe_distance_reward_keeps_the_distance_and_costs_return():
    from rlcourse import pretrained
    from rlcourse.baselines import AccPIController
    from rlcourse.training import evaluate

    exp = _load("acc-safe-distance")
    matlab, safe = exp.variants
    a, b = (exp.settings["per_start"][label] for label in (matlab, safe))
    manifest = pretrained.manifest("acc-ddpg-radar")
    # "The shipped radar agent ... same seed and budget": the agent without the cost is it
    assert exp.seeds == [manifest["seed"]] and exp.settings["task"] == manifest["task"]
    assert a["returns"] == pytest.approx(manifest["evaluation"]["returns"], abs=0.01)
    assert exp.histories[safe][0].episodes == manifest["episodes"]
    # "spends less time inside the safe distance from every start and never gets as deep"
    assert all(t_safe < t for t_safe, t in zip(b["time_inside_s"], a["time_inside_s"], strict=True))
    assert all(
        d_safe < d for d_safe, d in zip(b["max_intrusion_m"], a["max_intrusion_m"], strict=True)
    )
    # "from 41 m, where it starts 7 m inside, it gets no deeper than it starts"
    starts = exp.settings["lead_starts"]
    assert starts[0] == 41.0 and b["max_intrusion_m"][0] == pytest.approx(7.0, abs=1e-6)
    # "the return it gives up is large" (eq. 4.15's mean), "from some starts eq. 4.15 even
    # ranks it below the PI controller"
    assert np.mean(a["returns"]) - np.mean(b["returns"]) > 50.0
    env = tasks.get("acc-ddpg").make_env()
    pi = evaluate(
        AccPIController(), env, episodes=7, reset_options=[{"x0_lead": x} for x in starts]
    )
    assert any(r < p for r, p in zip(b["returns"], pi, strict=True))


def test_05_both_observations_over_three_seeds_and_their_feedback_laws():
    from rlcourse import pretrained
    from rlcourse.references import ACC_BEST_FEEDBACK_LAW

    exp = _load("acc-observations")
    matlab, radar = exp.variants
    assert exp.seeds == [0, 1, 2]
    assert exp.settings["tasks"] == {matlab: "acc-ddpg", radar: "acc-ddpg-radar"}
    assert all(h.episodes == 150 for label in exp.variants for h in exp.histories[label])
    # "the radar agents' median is higher, but the two ranges overlap"
    assert exp.median(radar) > exp.median(matlab)
    assert _overlap(exp.final(radar), exp.final(matlab))
    # "Every one of the six agents ends more than 10 below the best feedback law of its
    # observation ... and the radar's allows more"
    assert max(exp.final(matlab)) < ACC_BEST_FEEDBACK_LAW["matlab"] - 10
    assert max(exp.final(radar)) < ACC_BEST_FEEDBACK_LAW["radar"] - 10
    assert ACC_BEST_FEEDBACK_LAW["radar"] > ACC_BEST_FEEDBACK_LAW["matlab"]
    # "the shipped agent of MATLAB's observation ... scores above all three of its reruns here"
    assert pretrained.manifest("acc-ddpg")["evaluation"]["return"] > max(exp.final(matlab))
    # the radar rerun of seed 0 is the shipped radar agent (same machine, same command)
    shipped = pretrained.manifest("acc-ddpg-radar")["evaluation"]["returns"]
    assert exp.settings["per_start"][radar][0]["returns"] == pytest.approx(shipped, abs=0.01)
    # 5.8: "the table above shows both driving inside d_safe for tens of seconds"
    for name in ("acc-ddpg", "acc-ddpg-radar"):
        inside = tasks.get(name).evaluate(pretrained.load(name))["time_inside_s"]
        assert min(inside) > 10.0 and sum(inside) > 100.0
