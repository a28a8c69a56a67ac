"""Correct and wrong implementations of the 03_ddpg exercises."""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

# --------------------------------------------------------------------------- discounted_returns


def dr_ok(rewards, gamma):
    out = np.zeros(len(rewards))
    g = 0.0
    for t in reversed(range(len(rewards))):
        g = rewards[t] + gamma * g
        out[t] = g
    return out


def dr_ok_matrix(rewards, gamma):
    r = np.asarray(rewards, dtype=np.float64)
    t = np.arange(len(r))
    powers = np.triu(gamma ** (t[None, :] - t[:, None]).clip(min=0))
    return powers @ r


def dr_ok_list(rewards, gamma):
    out, g = [], 0.0
    for r in rewards[::-1]:
        g = float(r) + gamma * g
        out.append(g)
    return out[::-1]  # a list of floats is accepted


def dr_ok_torch(rewards, gamma):
    r = torch.as_tensor(np.asarray(rewards, dtype=np.float64))
    g = torch.zeros_like(r)
    acc = torch.tensor(0.0, dtype=torch.float64)
    for t in range(len(r) - 1, -1, -1):
        acc = r[t] + gamma * acc
        g[t] = acc
    return g


def dr_forward(rewards, gamma):
    out, g = np.zeros(len(rewards)), 0.0
    for t in range(len(rewards)):
        g = rewards[t] + gamma * g
        out[t] = g
    return out


def dr_from_start(rewards, gamma):
    t_max = len(rewards)
    return np.array([sum(gamma**k * rewards[k] for k in range(t, t_max)) for t in range(t_max)])


def dr_no_discount(rewards, gamma):
    return np.cumsum(rewards[::-1])[::-1].astype(float)


def dr_reversed(rewards, gamma):
    return dr_ok(rewards, gamma)[::-1]


def dr_normalised(rewards, gamma):
    g = dr_ok(rewards, gamma)
    return (g - g.mean()) / (g.std() + 1e-8)


def dr_scalar(rewards, gamma):
    return float(sum(gamma**t * r for t, r in enumerate(rewards)))


def dr_in_place(rewards, gamma):
    for t in range(len(rewards) - 2, -1, -1):
        rewards[t] += gamma * rewards[t + 1]
    return rewards


def dr_excludes_now(rewards, gamma):
    return dr_ok(rewards, gamma) - rewards


def dr_zeros_like(rewards, gamma):
    out = np.zeros_like(rewards, dtype=int)
    g = 0.0
    for t in reversed(range(len(rewards))):
        g = rewards[t] + gamma * g
        out[t] = g
    return out


# --------------------------------------------------------------------------- ddpg_targets


def pt_ok(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs)).squeeze(-1)
        return rewards + gamma * (1 - terminated.float()) * q


def pt_ok_detach(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    q = critic_target(next_obs, actor_target(next_obs)).view(-1)
    return (rewards + gamma * torch.logical_not(terminated).float() * q).detach()


def pt_ok_where(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs))[:, 0]
    return torch.where(terminated.bool(), rewards, rewards + gamma * q)


def pt_ok_inference(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.inference_mode():
        a = actor_target(next_obs)
        q = critic_target(next_obs, a).flatten()
        return rewards + gamma * q * (~terminated.bool())


def pt_terminal(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs)).squeeze(-1)
        return rewards + gamma * q


def pt_no_squeeze(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs))
        return rewards + gamma * (1 - terminated.float()) * q.squeeze(-1).unsqueeze(1)


def pt_grad(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    q = critic_target(next_obs, actor_target(next_obs)).squeeze(-1)
    return rewards + gamma * (1 - terminated.float()) * q


def pt_swapped(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(actor_target(next_obs), next_obs).squeeze(-1)
        return rewards + gamma * (1 - terminated.float()) * q


def pt_no_gamma(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs)).squeeze(-1)
        return rewards + (1 - terminated.float()) * q


def pt_zero_terminal(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs)).squeeze(-1)
        return (rewards + gamma * q) * (1 - terminated.float())


def pt_mutates(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs)).squeeze(-1)
        rewards.add_(gamma * (1 - terminated.float()) * q)
        return rewards


def pt_keepdim_rewards(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs))
        return rewards.unsqueeze(1) + gamma * (1 - terminated.float()).unsqueeze(1) * q


# --------------------------------------------------------------------------- critic_loss


def cl_ok(critic, obs, actions, targets):
    q = critic(obs, actions).squeeze(-1)
    return ((targets - q) ** 2).mean()


def cl_ok_mse(critic, obs, actions, targets):
    return F.mse_loss(critic(obs, actions), targets.unsqueeze(-1))


def cl_ok_view(critic, obs, actions, targets):
    q = critic(obs, actions).view(-1)
    return torch.sum((q - targets) ** 2) / q.numel()


def cl_no_squeeze(critic, obs, actions, targets):
    return ((targets - critic(obs, actions)) ** 2).mean()


def cl_sum(critic, obs, actions, targets):
    return ((targets - critic(obs, actions).squeeze(-1)) ** 2).sum()


def cl_detached(critic, obs, actions, targets):
    q = critic(obs, actions).detach().squeeze(-1)
    return ((targets - q) ** 2).mean()


def cl_swapped(critic, obs, actions, targets):
    return ((targets - critic(actions, obs).squeeze(-1)) ** 2).mean()


def cl_rmse(critic, obs, actions, targets):
    return torch.sqrt(F.mse_loss(critic(obs, actions).squeeze(-1), targets))


def cl_l1(critic, obs, actions, targets):
    return (targets - critic(obs, actions).squeeze(-1)).abs().mean()


def cl_item(critic, obs, actions, targets):
    return float(((targets - critic(obs, actions).squeeze(-1)) ** 2).mean())


def cl_mse_broadcast(critic, obs, actions, targets):
    return F.mse_loss(critic(obs, actions), targets)  # warns, broadcasts (B,1) vs (B,)


# --------------------------------------------------------------------------- actor_loss


def al_ok(actor, critic, obs):
    return -critic(obs, actor(obs)).mean()


def al_ok_sum(actor, critic, obs):
    q = critic(obs, actor(obs)).squeeze(-1)
    return -q.sum() / obs.shape[0]


def al_ok_neg_mean(actor, critic, obs):
    return torch.mean(-critic(obs, actor(obs)))


def al_ok_view(actor, critic, obs):
    return (-1.0 * critic(obs, actor(obs)).view(-1)).mean()


def al_sign(actor, critic, obs):
    return critic(obs, actor(obs)).mean()


def al_sum(actor, critic, obs):
    return -critic(obs, actor(obs)).sum()


def al_detached(actor, critic, obs):
    return -critic(obs, actor(obs).detach()).mean()


def al_no_grad(actor, critic, obs):
    with torch.no_grad():
        return -critic(obs, actor(obs)).mean()


def al_per_sample(actor, critic, obs):
    return -critic(obs, actor(obs))


def al_squared(actor, critic, obs):
    return -(critic(obs, actor(obs)) ** 2).mean()


def al_swapped(actor, critic, obs):
    return -critic(actor(obs), obs).mean()


# --------------------------------------------------------------------------- OU noise


def ou_ok(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) * dt + sigma * np.sqrt(dt) * rng.standard_normal(x.shape)


def ou_ok_normal(x, mu, theta, sigma, dt, rng):
    x = np.asarray(x, dtype=np.float64)
    return x + theta * (mu - x) * dt + rng.normal(0.0, sigma * np.sqrt(dt), size=x.shape)


def ou_ok_float32(x, mu, theta, sigma, dt, rng):
    noise = rng.normal(size=np.shape(x)).astype(np.float32)
    x32 = np.asarray(x, dtype=np.float32)
    return (
        x32 + np.float32(theta * dt) * (np.float32(mu) - x32) + np.float32(sigma * dt**0.5) * noise
    )


def ou_ok_copy(x, mu, theta, sigma, dt, rng):
    new = x.copy()
    new += theta * (mu - x) * dt
    new += sigma * np.sqrt(dt) * rng.standard_normal(len(x))
    return new


def ou_no_sqrt(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) * dt + sigma * rng.standard_normal(x.shape)


def ou_dt(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) * dt + sigma * dt * rng.standard_normal(x.shape)


def ou_sign(x, mu, theta, sigma, dt, rng):
    return x + theta * (x - mu) * dt + sigma * np.sqrt(dt) * rng.standard_normal(x.shape)


def ou_global(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) * dt + sigma * np.sqrt(dt) * np.random.standard_normal(x.shape)  # noqa: NPY002 - the mistake under test


def ou_in_place(x, mu, theta, sigma, dt, rng):
    x += theta * (mu - x) * dt + sigma * np.sqrt(dt) * rng.standard_normal(x.shape)
    return x


def ou_scalar_noise(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) * dt + sigma * np.sqrt(dt) * rng.standard_normal()


def ou_uniform(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) * dt + sigma * np.sqrt(dt) * rng.random(x.shape)


def ou_drift_no_dt(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) + sigma * np.sqrt(dt) * rng.standard_normal(x.shape)


def ou_variance(x, mu, theta, sigma, dt, rng):
    return x + theta * (mu - x) * dt + rng.normal(0.0, sigma**2 * dt, size=x.shape)


def ou_increment(x, mu, theta, sigma, dt, rng):
    return theta * (mu - x) * dt + sigma * np.sqrt(dt) * rng.standard_normal(x.shape)


# --------------------------------------------------------------------------- ddpg_learn_step
# Written as a student would, from the notebook's own pieces (here the library's).

from rlcourse.agents.ddpg import actor_loss as _actor_loss  # noqa: E402
from rlcourse.agents.ddpg import critic_loss as _critic_loss  # noqa: E402
from rlcourse.agents.ddpg import ddpg_targets as _targets  # noqa: E402
from rlcourse.agents.networks import soft_update as _soft  # noqa: E402


def ls_ok(actor, critic, actor_target, critic_target, actor_opt, critic_opt, batch, gamma, tau):
    obs, actions, rewards, next_obs, terminated = batch
    y = _targets(rewards, next_obs, terminated, gamma, actor_target, critic_target)
    loss_q = _critic_loss(critic, obs, actions, y)
    critic_opt.zero_grad()
    loss_q.backward()
    critic_opt.step()
    loss_pi = _actor_loss(actor, critic, obs)
    actor_opt.zero_grad()
    loss_pi.backward()  # fills the critic's .grad too: harmless, zeroed before its next use
    actor_opt.step()
    _soft(critic_target, critic, tau)
    _soft(actor_target, actor, tau)
    return loss_q.item(), loss_pi.item()


def ls_ok_tensors(actor, critic, actor_target, critic_target, actor_opt, critic_opt, b, g, tau):
    obs, actions, rewards, next_obs, terminated = b
    with torch.no_grad():
        y = rewards + g * (1 - terminated) * critic_target(next_obs, actor_target(next_obs))[:, 0]
    loss_q = F.mse_loss(critic(obs, actions).squeeze(1), y)
    critic_opt.zero_grad(set_to_none=False)
    loss_q.backward()
    critic_opt.step()
    loss_pi = -critic(obs, actor(obs)).mean()
    actor_opt.zero_grad()
    critic.requires_grad_(False)  # freeze the critic for the actor's backward
    loss_pi.backward()
    critic.requires_grad_(True)
    actor_opt.step()
    with torch.no_grad():
        for t, o in ((critic_target, critic), (actor_target, actor)):
            for p_t, p in zip(t.parameters(), o.parameters(), strict=True):
                p_t.lerp_(p, tau)
    return loss_q, loss_pi  # tensors are accepted


def ls_ok_grads_zeroed_after(actor, critic, actor_target, critic_target, a_opt, c_opt, b, g, t):
    obs, actions, rewards, next_obs, terminated = b
    y = _targets(rewards, next_obs, terminated, g, actor_target, critic_target)
    loss_q = _critic_loss(critic, obs, actions, y)
    loss_q.backward()
    c_opt.step()
    c_opt.zero_grad()
    loss_pi = _actor_loss(actor, critic, obs)
    loss_pi.backward()
    a_opt.step()
    a_opt.zero_grad()
    c_opt.zero_grad()  # the actor's loss left gradients in the critic: cleared here
    _soft(critic_target, critic, t)
    _soft(actor_target, actor, t)
    return float(loss_q), float(loss_pi)


def _variant(**change):
    """A learning step like ls_ok with one thing done wrong."""
    w = {
        "actor_first": False, "joint": False, "zero_critic": True, "zero_actor": True,
        "targets": "target", "grad_targets": False, "soft": "both", "tau": None,
        "soft_first": False, "critic_steps": 1, "actor_steps": 1, "judge": "critic",
        "broadcast": False, "returns": "q,pi", "new_opt": False, "gamma": None,
        "swap_opts": False,
    }  # fmt: skip
    w.update(change)

    def step(actor, critic, actor_target, critic_target, actor_opt, critic_opt, batch, gamma, tau):
        obs, actions, rewards, next_obs, terminated = batch
        gamma = gamma if w["gamma"] is None else w["gamma"]
        tau_used = tau if w["tau"] is None else w["tau"](tau)
        if w["new_opt"]:
            critic_opt = torch.optim.Adam(critic.parameters(), lr=0.02)
        if w["swap_opts"]:
            actor_opt, critic_opt = critic_opt, actor_opt

        def soft():
            if w["soft"] in ("both", "critic"):
                _soft(critic_target, critic, tau_used)
            if w["soft"] in ("both", "actor"):
                _soft(actor_target, actor, tau_used)

        if w["soft_first"]:
            soft()
        src = (actor_target, critic_target) if w["targets"] == "target" else (actor, critic)
        if w["grad_targets"]:
            y = rewards + gamma * (1 - terminated) * src[1](next_obs, src[0](next_obs)).squeeze(-1)
        else:
            y = _targets(rewards, next_obs, terminated, gamma, *src)

        def lq():
            if w["broadcast"]:
                return ((y - critic(obs, actions)) ** 2).mean()
            return _critic_loss(critic, obs, actions, y)

        def lp():
            return _actor_loss(actor, critic_target if w["judge"] == "target" else critic, obs)

        def step_critic(loss):
            if w["zero_critic"]:
                critic_opt.zero_grad()
            loss.backward()
            for _ in range(w["critic_steps"]):
                critic_opt.step()

        def step_actor(loss):
            if w["zero_actor"]:
                actor_opt.zero_grad()
            loss.backward()
            for _ in range(w["actor_steps"]):
                actor_opt.step()

        if w["joint"]:
            loss_q, loss_pi = lq(), lp()
            critic_opt.zero_grad()
            actor_opt.zero_grad()
            loss_q.backward()
            loss_pi.backward()
            critic_opt.step()
            actor_opt.step()
        elif w["actor_first"]:
            loss_pi = lp()
            step_actor(loss_pi)
            loss_q = lq()
            step_critic(loss_q)
        else:
            loss_q = lq()
            step_critic(loss_q)
            loss_pi = lp()
            step_actor(loss_pi)
        if not w["soft_first"]:
            soft()
        out = {"q,pi": (loss_q.item(), loss_pi.item()), "pi,q": (loss_pi.item(), loss_q.item()),
               "none": None, "sum": loss_q.item() + loss_pi.item()}  # fmt: skip
        return out[w["returns"]]

    return step


def _named(name, **change):
    fn = _variant(**change)
    fn.__name__ = fn.__qualname__ = name
    return fn


ls_actor_first = _named("ls_actor_first", actor_first=True)
ls_joint = _named("ls_joint", joint=True)
ls_no_critic_zero = _named("ls_no_critic_zero", zero_critic=False)
ls_no_actor_zero = _named("ls_no_actor_zero", zero_actor=False)
ls_grad_targets = _named("ls_grad_targets", grad_targets=True)
ls_online_targets = _named("ls_online_targets", targets="online")
ls_soft_first = _named("ls_soft_first", soft_first=True)
ls_tau_swapped = _named("ls_tau_swapped", tau=lambda t: 1 - t)
ls_hard_copy = _named("ls_hard_copy", tau=lambda t: 1.0)
ls_tau_fixed = _named("ls_tau_fixed", tau=lambda t: 0.005)
ls_only_critic_target = _named("ls_only_critic_target", soft="critic")
ls_no_soft = _named("ls_no_soft", soft="none")
ls_critic_twice = _named("ls_critic_twice", critic_steps=2)
ls_no_actor_step = _named("ls_no_actor_step", actor_steps=0)
ls_target_judge = _named("ls_target_judge", judge="target")
ls_broadcast = _named("ls_broadcast", broadcast=True)
ls_losses_swapped = _named("ls_losses_swapped", returns="pi,q")
ls_no_return = _named("ls_no_return", returns="none")
ls_one_number = _named("ls_one_number", returns="sum")
ls_new_optimizer = _named("ls_new_optimizer", new_opt=True)
ls_fixed_gamma = _named("ls_fixed_gamma", gamma=0.99)
ls_swapped_optimizers = _named("ls_swapped_optimizers", swap_opts=True)


def ls_in_place_rewards(actor, critic, actor_target, critic_target, a_opt, c_opt, batch, g, t):
    batch[2].mul_(1.0)  # harmless value, but writes into the batch
    batch[2].add_(0.5)
    return ls_ok(actor, critic, actor_target, critic_target, a_opt, c_opt, batch, g, t)


# --------------------------------------------------------------------------- questions 3.6, 3.8


def _answer(value, name):
    def answer():
        return value

    answer.__name__ = answer.__qualname__ = name
    return answer


PREDICT_BROADCAST_OK = [
    _answer("fails", "bb_fails"),
    _answer(" Fails\n", "bb_fails_spaced"),
    _answer("FAILS", "bb_fails_upper"),
]
PREDICT_BROADCAST_WRONG = [
    (_answer("same", "bb_same"), '"same"'),
    (_answer("slower", "bb_slower"), '"slower"'),
    (_answer("error", "bb_error"), '"error"'),
    (_answer("it fails", "bb_sentence"), "is not one of the choices"),
    (_answer(None, "bb_none"), "expected one of the choices as a string"),
    (_answer(3, "bb_number"), "expected one of the choices as a string"),
]
PREDICT_OU_OK = [
    _answer(1 / 0.15, "ou_time_exact"),
    _answer(6.64, "ou_time_discrete"),
    _answer(np.float32(6.7), "ou_time_numpy"),
    _answer(torch.tensor(6.5), "ou_time_tensor"),
]
PREDICT_OU_WRONG = [
    (_answer(0.15, "ou_time_theta"), "is not the value"),
    (_answer(133, "ou_time_steps"), "is not the value"),
    (_answer(1.0, "ou_time_preset"), "is not the value"),
    (_answer(20.0, "ou_time_episode"), "is not the value"),
    (_answer(None, "ou_time_none"), "returned None"),
    (_answer("6.67", "ou_time_str"), "expected a number"),
]


CORRECT = {
    "discounted_returns": [dr_ok, dr_ok_matrix, dr_ok_list, dr_ok_torch],
    "ddpg_targets": [pt_ok, pt_ok_detach, pt_ok_where, pt_ok_inference],
    "critic_loss": [cl_ok, cl_ok_mse, cl_ok_view],
    "ddpg_learn_step": [ls_ok, ls_ok_tensors, ls_ok_grads_zeroed_after],
    "predict_broadcast_bug": PREDICT_BROADCAST_OK,
    "predict_ou_correlation_time": PREDICT_OU_OK,
    "actor_loss": [al_ok, al_ok_sum, al_ok_neg_mean, al_ok_view],
    "ou_noise_step": [ou_ok, ou_ok_normal, ou_ok_float32, ou_ok_copy],
}

WRONG = {
    "discounted_returns": [
        (dr_forward, "accumulates forwards"),
        (dr_from_start, "discount exponent from the episode start"),
        (dr_no_discount, "ignores the discount γ"),
        (dr_reversed, "reverse order"),
        (dr_normalised, "normalises the returns"),
        (dr_scalar, "expected an array of shape"),
        (dr_in_place, "changed its input rewards in place"),
        (dr_excludes_now, "leaves out r_t"),
        (dr_zeros_like, "dtype int"),
    ],
    "ddpg_targets": [
        (pt_terminal, "bootstraps from a terminal state"),
        (pt_no_squeeze, "[B,1] + [B] broadcast"),
        (pt_grad, "carry a gradient"),
        (pt_swapped, "are the arguments swapped?"),
        (pt_no_gamma, "forgets the discount γ"),
        (pt_zero_terminal, "drops the reward on terminal rows"),
        (pt_mutates, "changed its input rewards in place"),
        (pt_keepdim_rewards, "output was not squeezed"),
    ],
    "critic_loss": [
        (cl_no_squeeze, "[B,1] − [B] broadcast"),
        (cl_sum, "sums over the batch"),
        (cl_detached, "the loss carries no gradient"),
        (cl_swapped, "are the arguments swapped?"),
        (cl_rmse, "RMSE"),
        (cl_l1, "absolute error"),
        (cl_item, "returned a plain number"),
        (cl_mse_broadcast, "[B,1] − [B] broadcast"),
    ],
    "actor_loss": [
        (al_sign, "wrong sign"),
        (al_sum, "sums over the batch"),
        (al_detached, "no gradient reaches the actor"),
        (al_no_grad, "the loss carries no gradient"),
        (al_per_sample, "returns one loss per sample"),
        (al_squared, "squares Q"),
        (al_swapped, "are the arguments swapped?"),
    ],
    "ou_noise_step": [
        (ou_no_sqrt, "missing √dt"),
        (ou_dt, "uses dt where √dt belongs"),
        (ou_sign, "drift has the wrong sign"),
        (ou_global, "does not draw from the rng argument"),
        (ou_in_place, "changed its input x in place"),
        (ou_scalar_noise, "same noise draw"),
        (ou_uniform, "uniform on [0, 1)"),
        (ou_drift_no_dt, "drift is missing dt"),
        (ou_variance, "σ²·dt"),
        (ou_increment, "returns only the increment"),
    ],
    "ddpg_learn_step": [
        (ls_actor_first, "the actor stepped before the critic"),
        (ls_joint, "the actor's loss moved the critic"),
        (ls_no_critic_zero, "the actor's loss moved the critic: the critic's gradients were not"),
        (ls_no_actor_zero, "the actor's gradients were not zeroed"),
        (ls_grad_targets, "the targets carried a gradient"),
        (ls_online_targets, "instead of the target networks"),
        (ls_soft_first, "updated before the gradient steps"),
        (ls_tau_swapped, "τ is on the wrong side"),
        (ls_hard_copy, "copied from the networks, ignoring τ"),
        (ls_tau_fixed, "its soft update used τ = 0.005, not the tau argument"),
        (ls_only_critic_target, "only the target critic was updated"),
        (ls_no_soft, "the target networks did not move"),
        (ls_critic_twice, "the critic's optimiser stepped 2 times"),
        (ls_no_actor_step, "the actor's optimiser you were given never stepped"),
        (ls_target_judge, "the actor's loss used the target critic"),
        (ls_broadcast, "broadcasts (B, 1) − (B,)"),
        (ls_losses_swapped, "losses in the wrong order"),
        (ls_no_return, "returned None"),
        (ls_one_number, "expected the two losses"),
        (ls_new_optimizer, "the critic's optimiser you were given never stepped"),
        (ls_fixed_gamma, "γ = 0.99 instead of the gamma argument"),
        (ls_swapped_optimizers, "the actor's optimiser you were given never stepped"),
        (ls_in_place_rewards, "changed its input batch in place"),
    ],
    "predict_broadcast_bug": PREDICT_BROADCAST_WRONG,
    "predict_ou_correlation_time": PREDICT_OU_WRONG,
}
