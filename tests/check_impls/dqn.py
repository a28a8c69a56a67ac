"""Correct and wrong implementations of the 02_dqn exercises."""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

# --------------------------------------------------------------------------- decay_epsilon


def de_ok(epsilon, decay_rate, epsilon_min):
    return max(epsilon * (1 - decay_rate), epsilon_min)


def de_ok_numpy(epsilon, decay_rate, epsilon_min):
    return np.maximum(epsilon - epsilon * decay_rate, epsilon_min)


def de_ok_branch(epsilon, decay_rate, epsilon_min):
    new = epsilon * (1.0 - decay_rate)
    if new < epsilon_min:
        new = epsilon_min
    return float(new)


def de_ok_array(epsilon, decay_rate, epsilon_min):
    return np.array([max(epsilon * (1 - decay_rate), epsilon_min)])  # 1-element array


def de_times_r(epsilon, decay_rate, epsilon_min):
    return max(epsilon * decay_rate, epsilon_min)


def de_no_floor(epsilon, decay_rate, epsilon_min):
    return epsilon * (1 - decay_rate)


def de_min(epsilon, decay_rate, epsilon_min):
    return min(epsilon * (1 - decay_rate), epsilon_min)


def de_subtract(epsilon, decay_rate, epsilon_min):
    return max(epsilon - decay_rate, epsilon_min)


def de_exp(epsilon, decay_rate, epsilon_min):
    return max(epsilon * math.exp(-decay_rate), epsilon_min)


def de_floor_first(epsilon, decay_rate, epsilon_min):
    return max(epsilon, epsilon_min) * (1 - decay_rate)


def de_guarded(epsilon, decay_rate, epsilon_min):
    return epsilon * (1 - decay_rate) if epsilon > epsilon_min else epsilon_min


# --------------------------------------------------------------------------- dqn_targets


def dt_ok(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * (1 - terminated.float()) * next_q_target.max(dim=1).values


def dt_ok_where(rewards, next_q_target, terminated, gamma):
    best = torch.max(next_q_target, 1)[0]
    return torch.where(terminated.bool(), rewards, rewards + gamma * best)


def dt_ok_bool_only(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * next_q_target.amax(dim=-1) * ~terminated  # fails for float


def dt_ok_float_only(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * (1 - terminated) * next_q_target.max(1)[0]  # fails for bool


def dt_ok_loop(rewards, next_q_target, terminated, gamma):
    y = torch.empty_like(rewards)
    for i in range(len(rewards)):
        y[i] = rewards[i]
        if not terminated[i]:
            y[i] += gamma * next_q_target[i].max()
    return y


def dt_ok_float64(rewards, next_q_target, terminated, gamma):
    r = rewards.double()
    return r + gamma * (1.0 - terminated.double()) * next_q_target.double().max(dim=1).values


def dt_terminal(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * next_q_target.max(dim=1).values


def dt_keepdim(rewards, next_q_target, terminated, gamma):
    not_done = 1 - terminated.float()
    return rewards + gamma * not_done * next_q_target.max(dim=1, keepdim=True).values


def dt_mean(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * (1 - terminated.float()) * next_q_target.mean(dim=1)


def dt_dim0(rewards, next_q_target, terminated, gamma):
    return rewards.mean() + gamma * next_q_target.max(dim=0).values


def dt_inverted(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * terminated.float() * next_q_target.max(dim=1).values


def dt_mutates(rewards, next_q_target, terminated, gamma):
    rewards += gamma * (1 - terminated.float()) * next_q_target.max(dim=1).values
    return rewards


def dt_zero_terminal(rewards, next_q_target, terminated, gamma):
    return (rewards + gamma * next_q_target.max(dim=1).values) * (1 - terminated.float())


def dt_argmax(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * (1 - terminated.float()) * next_q_target.argmax(dim=1)


def dt_numpy(rewards, next_q_target, terminated, gamma):
    r, q, d = rewards.numpy(), next_q_target.numpy(), terminated.numpy().astype(float)
    return r + gamma * (1 - d) * q.max(axis=1)


def dt_min(rewards, next_q_target, terminated, gamma):
    return rewards + gamma * (1 - terminated.float()) * next_q_target.min(dim=1).values


# --------------------------------------------------------------------------- dqn_loss


def dl_ok(q_values, actions, targets):
    q = q_values.gather(1, actions.unsqueeze(1)).squeeze(1)
    return ((targets - q) ** 2).mean()


def dl_ok_mse(q_values, actions, targets):
    return F.mse_loss(q_values[torch.arange(len(actions)), actions], targets)


def dl_ok_onehot(q_values, actions, targets):
    mask = F.one_hot(actions, q_values.shape[1]).to(q_values.dtype)
    q = (q_values * mask).sum(dim=1)
    return torch.sum((q - targets) ** 2) / len(targets)


def dl_ok_loop(q_values, actions, targets):
    total = 0.0
    for i in range(len(actions)):
        total = total + (targets[i] - q_values[i, actions[i]]) ** 2
    return total / len(actions)


def dl_sum(q_values, actions, targets):
    q = q_values.gather(1, actions.unsqueeze(1)).squeeze(1)
    return ((targets - q) ** 2).sum()


def dl_max(q_values, actions, targets):
    return ((targets - q_values.max(dim=1).values) ** 2).mean()


def dl_no_squeeze(q_values, actions, targets):
    q = q_values.gather(1, actions.unsqueeze(1))
    return ((targets - q) ** 2).mean()


def dl_item(q_values, actions, targets):
    q = q_values.gather(1, actions.unsqueeze(1)).squeeze(1)
    return ((targets - q) ** 2).mean().item()


def dl_detached(q_values, actions, targets):
    q = q_values.detach().gather(1, actions.unsqueeze(1)).squeeze(1)
    return ((targets - q) ** 2).mean()


def dl_huber(q_values, actions, targets):
    q = q_values.gather(1, actions.unsqueeze(1)).squeeze(1)
    return F.smooth_l1_loss(q, targets)


def dl_per_sample(q_values, actions, targets):
    q = q_values.gather(1, actions.unsqueeze(1)).squeeze(1)
    return (targets - q) ** 2


def dl_index_matrix(q_values, actions, targets):
    return ((targets - q_values[:, actions]) ** 2).mean()


def dl_rebuilt(q_values, actions, targets):
    q = q_values.detach().numpy()[np.arange(len(actions)), actions.numpy()]
    value = float(((targets.numpy() - q) ** 2).mean())
    return torch.tensor(value, requires_grad=True)


def dl_half(q_values, actions, targets):
    q = q_values.gather(1, actions.unsqueeze(1)).squeeze(1)
    return 0.5 * ((targets - q) ** 2).mean()


# --------------------------------------------------------------------------- soft_update


def su_ok(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p_t.copy_(tau * p + (1 - tau) * p_t)


def su_ok_data(target, online, tau):
    for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
        p_t.data = tau * p.data + (1.0 - tau) * p_t.data


def su_ok_state_dict(target, online, tau):
    t_state, o_state = target.state_dict(), online.state_dict()
    target.load_state_dict({k: tau * o_state[k] + (1 - tau) * t_state[k] for k in t_state})


def su_ok_lerp(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p_t.lerp_(p, tau)


def su_ok_foreach(target, online, tau):
    with torch.no_grad():
        t_params = list(target.parameters())
        torch._foreach_mul_(t_params, 1 - tau)
        torch._foreach_add_(t_params, list(online.parameters()), alpha=tau)
    return target


def su_swapped_tau(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p_t.copy_((1 - tau) * p + tau * p_t)


def su_online(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p.copy_(tau * p_t + (1 - tau) * p)


def su_rebind(target, online, tau):
    for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
        p_t = tau * p + (1 - tau) * p_t  # noqa: F841 - the classic no-op


def su_hard_copy(target, online, tau):
    target.load_state_dict(online.state_dict())


def su_no_grad_missing(target, online, tau):
    for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
        p_t.copy_(tau * p + (1 - tau) * p_t)  # in-place on a leaf that requires grad: raises


def su_weights_only(target, online, tau):
    with torch.no_grad():
        for (name, p_t), p in zip(target.named_parameters(), online.parameters(), strict=True):
            if name.endswith("weight"):
                p_t.copy_(tau * p + (1 - tau) * p_t)


def su_returns_copy(target, online, tau):
    import copy

    new = copy.deepcopy(target)
    with torch.no_grad():
        for p_t, p in zip(new.parameters(), online.parameters(), strict=True):
            p_t.copy_(tau * p + (1 - tau) * p_t)
    return new


def su_adds(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p_t.add_(tau * p)


# --------------------------------------------------------------------------- dqn_learn_step
# Each uses the library's pieces for steps 5 and 7, so a failure can only be the assembly.

from rlcourse.agents.dqn import dqn_loss as _loss  # noqa: E402
from rlcourse.agents.dqn import dqn_targets as _targets  # noqa: E402
from rlcourse.agents.networks import soft_update as _soft  # noqa: E402


def ls_ok(q_network, target_network, optimizer, batch, gamma, tau):
    with torch.no_grad():
        y = _targets(batch.rewards, target_network(batch.next_obs), batch.terminated, gamma)
    loss = _loss(q_network(batch.obs), batch.actions, y)
    optimizer.zero_grad()
    loss.backward()
    optimizer.step()
    _soft(target_network, q_network, tau)
    return loss.item()


def ls_ok_detach(q_network, target_network, optimizer, batch, gamma, tau):
    y = _targets(batch.rewards, target_network(batch.next_obs).detach(), batch.terminated, gamma)
    loss = F.mse_loss(q_network(batch.obs).gather(1, batch.actions[:, None]).squeeze(1), y)
    q_network.zero_grad()
    loss.backward()
    optimizer.step()
    _soft(target_network, q_network, tau)
    return float(loss)


def ls_ok_zero_first(q_network, target_network, optimizer, batch, gamma, tau):
    optimizer.zero_grad(set_to_none=False)
    q_values = q_network(batch.obs)
    with torch.no_grad():
        next_q = target_network(batch.next_obs)
    loss = _loss(q_values, batch.actions, _targets(batch.rewards, next_q, batch.terminated, gamma))
    loss.backward()
    optimizer.step()
    with torch.no_grad():
        for p_t, p in zip(target_network.parameters(), q_network.parameters(), strict=True):
            p_t.lerp_(p, tau)
    return np.float32(loss.item())


def _ls(mistake):
    def step(q_network, target_network, optimizer, batch, gamma, tau):
        if mistake == "soft_first":
            _soft(target_network, q_network, tau)
        source = q_network if mistake.startswith("online") else target_network
        with torch.set_grad_enabled(mistake in ("grad_targets", "online_grad")):
            y = _targets(batch.rewards, source(batch.next_obs), batch.terminated, gamma)
        loss = _loss(q_network(batch.obs), batch.actions, y)
        if mistake != "no_zero_grad":
            optimizer.zero_grad()
        loss.backward()
        if mistake == "zero_grad_late":
            optimizer.zero_grad()
        if mistake not in ("no_step", "new_optimizer"):
            optimizer.step()
        if mistake == "two_steps":
            optimizer.step()
        if mistake == "new_optimizer":
            torch.optim.Adam(q_network.parameters(), lr=0.02).step()
        if mistake not in ("soft_first", "no_soft"):
            _soft(
                *(
                    (q_network, target_network)
                    if mistake == "swapped"
                    else (target_network, q_network)
                ),
                1.0 if mistake == "hard" else tau,
            )
        if mistake == "tensor":
            return loss
        if mistake == "none":
            return None
        if mistake == "loss_after":
            with torch.no_grad():
                return _loss(q_network(batch.obs), batch.actions, y).item()
        if mistake == "half_loss":
            return 0.5 * loss.item()
        return loss.item()

    step.__name__ = f"ls_{mistake}"
    return step


def ls_wrong_gamma(q_network, target_network, optimizer, batch, gamma, tau):
    with torch.no_grad():
        y = _targets(batch.rewards, target_network(batch.next_obs), batch.terminated, tau)
    loss = _loss(q_network(batch.obs), batch.actions, y)
    optimizer.zero_grad()
    loss.backward()
    optimizer.step()
    _soft(target_network, q_network, tau)
    return loss.item()


# --------------------------------------------------------------------------- predict_epsilon_floor


def pf_ok():
    return math.ceil(math.log(0.02) / math.log(0.999))


def pf_ok_loop():
    eps, n = 1.0, 0
    while eps > 0.02:
        eps, n = max(eps * 0.999, 0.02), n + 1
    return n


def pf_ok_numpy():
    return np.int64(np.ceil(np.log(0.02) / np.log1p(-0.001)))


def pf_subtraction():
    return (1.0 - 0.02) / 0.001  # treats eq. 4.5 as ε − r


def pf_matlab():
    return 919  # MATLAB's pendulum settings, not the preset's


def pf_env_steps():
    return pf_ok() + 1000  # counts the steps before learning starts too


def pf_no_floor():
    return math.log(0.02) / math.log(0.999) / 10


def pf_text():
    return "about four thousand"


CORRECT = {
    "decay_epsilon": [de_ok, de_ok_numpy, de_ok_branch, de_ok_array],
    "dqn_targets": [
        dt_ok,
        dt_ok_where,
        dt_ok_bool_only,
        dt_ok_float_only,
        dt_ok_loop,
        dt_ok_float64,
    ],
    "dqn_loss": [dl_ok, dl_ok_mse, dl_ok_onehot, dl_ok_loop],
    "soft_update": [su_ok, su_ok_data, su_ok_state_dict, su_ok_lerp, su_ok_foreach],
    "dqn_learn_step": [ls_ok, ls_ok_detach, ls_ok_zero_first],
    "predict_epsilon_floor": [pf_ok, pf_ok_loop, pf_ok_numpy],
}

WRONG = {
    "decay_epsilon": [
        (de_times_r, "multiplies by r instead of (1 − r)"),
        (de_no_floor, "goes below ε_min"),
        (de_min, "uses min where max belongs"),
        (de_subtract, "subtracts r"),
        (de_exp, "ε·exp(−r)"),
        (de_floor_first, "goes below ε_min"),
        (de_guarded, "goes below ε_min"),
    ],
    "dqn_targets": [
        (dt_terminal, "bootstraps from a terminal state"),
        (dt_keepdim, "[B,1] + [B] broadcast"),
        (dt_mean, "mean over the next actions"),
        (dt_dim0, "over the batch (dim 0)"),
        (dt_inverted, "inverted"),
        (dt_mutates, "changed its input rewards in place"),
        (dt_zero_terminal, "drops the reward on terminal rows"),
        (dt_argmax, "argmax"),
        (dt_numpy, "expected a torch tensor"),
        (dt_min, "uses min over the next actions"),
    ],
    "dqn_loss": [
        (dl_sum, "sums over the batch instead of averaging"),
        (dl_max, "uses max_a Q(S, a) where the taken action's value Q(S, A) belongs"),
        (dl_no_squeeze, "[B,1] − [B] broadcast"),
        (dl_item, "returned a plain number"),
        (dl_detached, "the loss carries no gradient"),
        (dl_huber, "Huber"),
        (dl_per_sample, "returns one loss per sample"),
        (dl_index_matrix, "B×B matrix"),
        (dl_rebuilt, "no gradient reaches q_values"),
        (dl_half, "halves the mean squared error"),
    ],
    "soft_update": [
        (su_swapped_tau, "τ is on the wrong side"),
        (su_online, "updated the online network instead of the target"),
        (su_rebind, "did not change the target network in place"),
        (su_hard_copy, "copies the online parameters, ignoring τ"),
        (su_no_grad_missing, "raised RuntimeError"),
        (su_weights_only, "updated only some parameters"),
        (su_returns_copy, "(it returned an updated copy instead)"),
        (su_adds, "without the (1 − τ) factor"),
    ],
    "dqn_learn_step": [
        (_ls("no_zero_grad"), "never calls optimizer.zero_grad()"),
        (_ls("zero_grad_late"), "between loss.backward() and optimizer.step()"),
        (_ls("no_step"), "never calls optimizer.step()"),
        (_ls("two_steps"), "calls optimizer.step() twice"),
        (_ls("soft_first"), "soft update before the gradient step"),
        (_ls("no_soft"), "never updates the target critic"),
        (_ls("swapped"), "arguments are swapped"),
        (_ls("hard"), "ignoring τ"),
        (_ls("online"), "instead of the target critic"),
        (_ls("online_grad"), "and with autograd on"),
        (_ls("grad_targets"), "a gradient reached the target critic"),
        (_ls("new_optimizer"), "took 0 step(s)"),
        (_ls("tensor"), "returns a tensor, not a float"),
        (_ls("none"), "returns None"),
        (_ls("loss_after"), "loss recomputed after the step"),
        (_ls("half_loss"), "1/2 × the expected loss"),
        (ls_wrong_gamma, "critic's parameters after the step are not the expected ones"),
    ],
    "predict_epsilon_floor": [
        (pf_subtraction, "is not the value"),
        (pf_matlab, "is not the value"),
        (pf_env_steps, "is not the value"),
        (pf_no_floor, "is not the value"),
        (pf_text, "expected a number"),
    ],
}
