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


CORRECT = {
    "discounted_returns": [dr_ok, dr_ok_matrix, dr_ok_list, dr_ok_torch],
    "ddpg_targets": [pt_ok, pt_ok_detach, pt_ok_where, pt_ok_inference],
    "critic_loss": [cl_ok, cl_ok_mse, cl_ok_view],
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
}
