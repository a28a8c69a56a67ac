"""DDPGAgent: asymmetric action bounds, student functions in the update, soft targets,
checkpoints, reproducibility and learning."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch

import rlcourse.tasks
from rlcourse import checkpoint
from rlcourse.agents.ddpg import (
    DDPG_PRESETS,
    DDPGAgent,
    DDPGConfig,
    actor_loss,
    critic_loss,
    ddpg_learn_step,
    ddpg_targets,
)
from rlcourse.agents.networks import soft_update
from rlcourse.baselines import AccPIController
from rlcourse.exploration import ou_noise_step
from rlcourse.training import evaluate

ACC_OBS = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
ACC_ACT = gym.spaces.Box(-3.0, 2.0, (1,), np.float32)
TINY = DDPGConfig(
    actor_hidden=(16,), critic_hidden=(16,), batch_size=8, learning_starts=10, gradient_steps=1
)


class PointMass(gym.Env):
    """x' = x + 0.1·a with a in [-3, 2], reward −x²: a task DDPG learns in seconds."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float32)
    action_space = ACC_ACT

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.t = float(self.np_random.uniform(-2, 2)), 0
        if options and "x" in options:
            self.x = float(options["x"])
        return np.array([self.x], np.float32), {}

    def step(self, action):
        self.x += 0.1 * float(np.clip(action[0], -3.0, 2.0))
        self.t += 1
        return np.array([self.x], np.float32), -(self.x**2), False, self.t >= 40, {}


def fill(agent, n=40, seed=0):
    """Feed n random transitions (no learning call inspection needed)."""
    rng = np.random.default_rng(seed)
    logs = {}
    for _ in range(n):
        obs = rng.normal(size=3).astype(np.float32)
        action = rng.uniform(-3, 2, size=1).astype(np.float32)
        logs = agent.observe(obs, action, float(rng.normal()), obs + 0.1, False, False)
    return logs


def params(module):
    return [p.detach().clone() for p in module.parameters()]


def test_actions_respect_asymmetric_bounds_and_shape():
    agent = DDPGAgent(ACC_OBS, ACC_ACT, dataclasses.replace(TINY, learning_starts=0), seed=0)
    with torch.no_grad():  # saturate the tanh both ways: the bounds are exactly -3 and 2
        agent.actor[-3].bias.fill_(50.0)
        assert agent.act(np.zeros(3), explore=False)[0] == pytest.approx(2.0)
        agent.actor[-3].bias.fill_(-50.0)
        assert agent.act(np.zeros(3), explore=False)[0] == pytest.approx(-3.0)
        agent.actor[-3].bias.fill_(0.0)
    for explore in (True, False):
        for obs in np.random.default_rng(0).normal(scale=100.0, size=(200, 3)):
            a = agent.act(obs, explore=explore)
            assert a.shape == (1,) and a.dtype == np.float32
            assert -3.0 <= a[0] <= 2.0


def test_tanh_zero_maps_to_the_middle_of_the_range():
    agent = DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=0)
    scaling = agent.actor[-1]
    assert scaling(torch.zeros(1)).item() == pytest.approx(-0.5)  # (2 + (-3)) / 2
    assert scaling(torch.ones(1)).item() == pytest.approx(2.0)


def test_critic_returns_batch_by_one_and_warm_up_is_uniform():
    agent = DDPGAgent(ACC_OBS, ACC_ACT, dataclasses.replace(TINY, learning_starts=1000), seed=0)
    assert agent.critic(torch.zeros(5, 3), torch.zeros(5, 1)).shape == (5, 1)
    warm = np.array([agent.act(np.zeros(3))[0] for _ in range(2000)])
    assert warm.min() >= -3.0 and warm.max() <= 2.0 and warm.mean() == pytest.approx(-0.5, abs=0.1)


def test_warm_up_gains_give_a_noisy_linear_controller():
    config = dataclasses.replace(TINY, learning_starts=1000, warmup_gains=(0.5, 0.0, 0.0))
    agent = DDPGAgent(ACC_OBS, ACC_ACT, config, seed=0)
    obs = np.array([1.0, 7.0, 20.0])
    warm = np.array([agent.act(obs)[0] for _ in range(2000)])
    assert warm.mean() == pytest.approx(0.5, abs=0.05)  # A = K·S + N, N zero-mean
    assert 0.1 < warm.std() < 0.6  # noise σ = 0.3, not a uniform draw on [-3, 2]
    assert agent.act(np.array([100.0, 0.0, 0.0]))[0] == pytest.approx(2.0)  # clipped
    with pytest.raises(ValueError, match="warmup_gains"):
        DDPGAgent(ACC_OBS, ACC_ACT, dataclasses.replace(TINY, warmup_gains=(1.0,)), seed=0)


def test_same_seed_same_actions_and_updates():
    runs = []
    for _ in range(2):
        agent = DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=3)
        fill(agent)
        runs.append(([agent.act(np.ones(3)) for _ in range(5)], params(agent.actor)))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    for a, b in zip(runs[0][1], runs[1][1], strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0)
    other = DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=4)
    assert not torch.equal(params(other.actor)[0], runs[0][1][0])


def test_every_student_function_is_used():
    calls = {"td": 0, "critic": 0, "actor": 0, "soft": 0, "noise": 0}

    def counting(name, fn):
        def wrapped(*args, **kwargs):
            calls[name] += 1
            return fn(*args, **kwargs)

        return wrapped

    config = dataclasses.replace(TINY, noise="ou")
    agent = DDPGAgent(
        ACC_OBS,
        ACC_ACT,
        config,
        seed=0,
        td_target_fn=counting("td", ddpg_targets),
        critic_loss_fn=counting("critic", critic_loss),
        actor_loss_fn=counting("actor", actor_loss),
        soft_update_fn=counting("soft", soft_update),
        noise_step_fn=counting("noise", ou_noise_step),
    )
    fill(agent)
    agent.act(np.zeros(3))
    updates = 40 - TINY.learning_starts + 1
    assert calls == {
        "td": updates,
        "critic": updates,
        "actor": updates,
        "soft": 2 * updates,
        "noise": 1,
    }


def state_of(agent):
    return [p.detach().clone() for net in agent.networks().values() for p in net.parameters()]


def test_the_reference_learn_step_as_hook_is_the_agents_own_step_bit_for_bit():
    config = dataclasses.replace(TINY, reward_scale=0.5, gradient_steps=2)
    own = DDPGAgent(ACC_OBS, ACC_ACT, config, seed=2)
    calls = []

    def counted(*args):
        calls.append(args)
        return ddpg_learn_step(*args)

    hooked = DDPGAgent(ACC_OBS, ACC_ACT, config, seed=2, learn_step_fn=counted)
    logs = [fill(agent) for agent in (own, hooked)]
    assert logs[0] == logs[1] and set(logs[0]) == {"loss", "actor_loss"}
    for a, b in zip(state_of(own), state_of(hooked), strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0)
    assert len(calls) == 2 * (40 - TINY.learning_starts + 1)
    args = calls[0]
    assert args[:6] == (
        hooked.actor,
        hooked.critic,
        hooked.actor_target,
        hooked.critic_target,
        hooked.actor_optimizer,
        hooked.critic_optimizer,
    )
    assert [tuple(t.shape) for t in args[6]] == [(8, 3), (8, 1), (8,), (8, 3), (8,)]
    assert args[7:] == (config.gamma, config.tau)
    assert hooked.learn_steps == own.learn_steps == len(calls)


def test_a_learn_step_hook_is_what_the_agent_learns_with():
    def critic_only(actor, critic, actor_target, critic_target, actor_opt, critic_opt, b, g, t):
        return 0.0, 0.0  # a step that learns nothing

    agent = DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=0, learn_step_fn=critic_only)
    before = state_of(agent)
    assert fill(agent) == {"loss": 0.0, "actor_loss": 0.0}
    assert all(torch.equal(a, b) for a, b in zip(before, state_of(agent), strict=True))


def test_a_learn_step_hook_refuses_what_it_would_ignore():
    with pytest.raises(ValueError, match="critic_loss_fn would be ignored"):
        DDPGAgent(ACC_OBS, ACC_ACT, TINY, learn_step_fn=ddpg_learn_step, critic_loss_fn=abs)
    clipped = dataclasses.replace(TINY, max_grad_norm=1.0)
    with pytest.raises(ValueError, match="does not clip gradients"):
        DDPGAgent(ACC_OBS, ACC_ACT, clipped, learn_step_fn=ddpg_learn_step)


def test_a_wrong_student_target_changes_the_update():
    def no_bootstrap(rewards, next_obs, terminated, gamma, actor_target, critic_target):
        return rewards  # forgets γ·Q_t(S', π_t(S'))

    good, bad = (
        DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=0, **kw)
        for kw in ({}, {"td_target_fn": no_bootstrap})
    )
    fill(good)
    fill(bad)
    assert not torch.equal(params(good.critic)[0], params(bad.critic)[0])


def test_target_networks_move_by_tau():
    config = dataclasses.replace(TINY, tau=0.25, learning_starts=0)
    agent = DDPGAgent(ACC_OBS, ACC_ACT, config, seed=0)
    fill(agent, n=TINY.batch_size - 1)  # fills the buffer; no update yet
    assert agent.learn_steps == 0
    for online, target in ((agent.actor, agent.actor_target), (agent.critic, agent.critic_target)):
        for p, q in zip(online.parameters(), target.parameters(), strict=True):
            assert torch.equal(p, q)  # θ_t = θ, φ_t = φ at the start
    old_actor, old_critic = params(agent.actor_target), params(agent.critic_target)
    fill(agent, n=1, seed=1)
    assert agent.learn_steps == 1
    for online, target, old in (
        (agent.actor, agent.actor_target, old_actor),
        (agent.critic, agent.critic_target, old_critic),
    ):
        for p, q, o in zip(online.parameters(), target.parameters(), old, strict=True):
            torch.testing.assert_close(q, 0.25 * p.detach() + 0.75 * o)  # eq. 4.9, 4.10


def test_only_termination_stops_the_bootstrap():
    agent = DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=0)
    obs = np.zeros(3, np.float32)
    agent.observe(obs, np.zeros(1, np.float32), 1.0, obs, terminated=False, truncated=True)
    agent.observe(obs, np.zeros(1, np.float32), 1.0, obs, terminated=True, truncated=False)
    assert agent.buffer.terminated[:2].tolist() == [0.0, 1.0]


def test_checkpoint_round_trip_acts_and_resumes_identically(tmp_path):
    agent = DDPGAgent(ACC_OBS, ACC_ACT, dataclasses.replace(TINY, noise="ou"), seed=0)
    fill(agent)
    checkpoint.save(agent, tmp_path / "a.pt", include_buffer=True)
    loaded = checkpoint.load(tmp_path / "a.pt")
    assert loaded.config == agent.config
    obs = np.random.default_rng(1).normal(size=(20, 3))
    np.testing.assert_array_equal(
        [agent.act(o, False) for o in obs], [loaded.act(o, False) for o in obs]
    )
    np.testing.assert_array_equal([agent.act(o) for o in obs], [loaded.act(o) for o in obs])
    fill(agent, seed=5)
    fill(loaded, seed=5)
    for a, b in zip(params(agent.critic_target), params(loaded.critic_target), strict=True):
        assert torch.equal(a, b)
    assert agent.q0(obs[0]) == loaded.q0(obs[0])


def test_small_checkpoint_without_buffer_still_acts_identically(tmp_path):
    agent = DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=0)
    fill(agent)
    checkpoint.save(agent, tmp_path / "a.pt")
    loaded = checkpoint.load(tmp_path / "a.pt")
    assert len(loaded.buffer) == 0
    assert np.array_equal(agent.act(np.ones(3), False), loaded.act(np.ones(3), False))


def test_mismatched_config_is_a_clear_error():
    agent = DDPGAgent(ACC_OBS, ACC_ACT, TINY, seed=0)
    other = DDPGAgent(ACC_OBS, ACC_ACT, dataclasses.replace(TINY, actor_hidden=(8,)), seed=0)
    with pytest.raises(RuntimeError, match="size mismatch"):
        other.load_state_dict(agent.state_dict())


@pytest.mark.parametrize("bad", [{"noise": "uniform"}, {"tau": 0.0}, {"batch_size": 0}])
def test_bad_config_raises(bad):
    with pytest.raises(ValueError):
        DDPGConfig(**bad)


def test_bad_spaces_raise():
    with pytest.raises(TypeError, match="Box action"):
        DDPGAgent(ACC_OBS, gym.spaces.Discrete(3))
    with pytest.raises(ValueError, match="obs_scale"):
        DDPGAgent(ACC_OBS, ACC_ACT, DDPGConfig(obs_scale=(1.0, 2.0)))


def test_presets_build_agents_for_their_envs():
    for name, env_id in [
        ("pendulum", "rlcourse/PendulumSwingUp-v0"),
        ("pendulum-matlab", "rlcourse/PendulumSwingUp-v0"),
        ("acc", "rlcourse/AdaptiveCruiseControl-v0"),
        ("acc-matlab", "rlcourse/AdaptiveCruiseControl-v0"),
    ]:
        env = gym.make(env_id)
        agent = DDPGAgent(env.observation_space, env.action_space, DDPG_PRESETS[name])
        obs, _ = env.reset(seed=0)
        assert env.action_space.contains(agent.act(obs, explore=False))
        assert np.isfinite(agent.q0(obs))
    assert DDPG_PRESETS["acc-matlab"].tau == 1e-3 and DDPG_PRESETS["acc-matlab"].noise == "ou"


def _greedy_return(agent, env):
    total = 0.0
    for x in (-1.5, -0.5, 0.7, 1.8):
        obs, _ = env.reset(options={"x": x})
        for _ in range(40):
            obs, r, *_ = env.step(agent.act(obs, explore=False))
            total += r
    return total


def test_a_short_seeded_run_improves_the_return():
    env = PointMass()
    config = DDPGConfig(
        actor_hidden=(32,), critic_hidden=(32,), batch_size=64, learning_starts=200, noise_std=0.5
    )
    agent = DDPGAgent(env.observation_space, env.action_space, config, seed=0)
    before = _greedy_return(agent, env)
    obs, _ = env.reset(seed=0)
    for _ in range(1200):
        action = agent.act(obs)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.observe(obs, action, reward, next_obs, terminated, truncated)
        obs = next_obs if not (terminated or truncated) else env.reset()[0]
    after = _greedy_return(agent, env)
    assert after > 0.5 * before and after > -25.0, (before, after)


def test_exported_policy_matches_the_actor_with_its_scalings(tmp_path):
    from rlcourse.deploy import export_policy, load_policy

    config = dataclasses.replace(TINY, obs_offset=(0.0, 0.0, 25.0), obs_scale=(0.1, 0.02, 0.2))
    agent = DDPGAgent(ACC_OBS, ACC_ACT, config, seed=0)
    fill(agent)
    policy = load_policy(export_policy(agent, tmp_path))
    for obs in np.random.default_rng(0).normal(scale=20.0, size=(20, 3)):
        np.testing.assert_allclose(policy(obs), agent.act(obs, explore=False), atol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_full_swing_up_meets_matlabs_stop_rule(seed):
    # measured: 7 200, 8 400 and 9 600 steps (18-24 episodes), greedy -715 to -726
    task = rlcourse.tasks.get("pendulum-ddpg")
    agent = task.make_agent(seed=seed)
    options = dataclasses.replace(task.options(quick=False), max_episodes=60)
    history = task.train(agent, options, seed=seed, progress=False)
    assert history.average_rewards[-1] >= -740.0, history.stop_reason  # average of 5 episodes
    assert history.total_steps <= 12_000  # SB3 SAC needed 13 200-16 800 here, TD3 50 000
    assert task.evaluate(agent)["return"] >= -730.0


@pytest.mark.slow
def test_full_acc_run_learns_to_drive():
    # the task's tuned run (150 episodes, keeping the agent of the best validation evaluation)
    task = rlcourse.tasks.get("acc-ddpg")
    agent = task.make_agent(seed=0)
    history = task.train(agent, task.options(quick=False), seed=0, progress=False)
    assert history.best_evaluation is not None and history.episodes == 150
    result = task.evaluate(agent)
    assert result["return"] >= -60.0, result  # the earlier white-noise preset reached -75
    starts = task.evaluation_reset_options
    pi = evaluate(AccPIController(), task.make_env(), episodes=len(starts), reset_options=starts)
    assert all(a > b for a, b in zip(result["returns"], pi, strict=True)), (result, pi)
