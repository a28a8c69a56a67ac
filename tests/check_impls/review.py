"""Cases found by an independent review of the checks: each failed (a correct solution rejected,
a wrong one accepted or misnamed, a check that hung) before the fix that made it pass.

``CORRECT`` and ``WRONG`` have the notebook modules' format; ``SEEDED`` holds cases that only
showed with one ``RLCOURSE_GRADING_SEED``: ``(seed, name, fn, expected first-line substring or
None for "must pass")``.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import torch
import torch.nn.functional as F

# --------------------------------------------------------------------------- correct


def vp_choice_labels(rng, p_forward, max_turn):
    """rng.choice over the labels returns a numpy str_, not a str."""
    label = rng.choice(["forward", "rotate"], p=[p_forward, 1 - p_forward])
    if label == "forward":
        return label, 0.0
    return label, rng.random() * 2 * max_turn - max_turn


Move = namedtuple("Move", "action angle")


def vp_namedtuple(rng, p_forward, max_turn):
    if rng.random() < p_forward:
        return Move("forward", 0.0)
    return Move("rotate", rng.uniform(-max_turn, max_turn))


def ql_plain(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * np.max(Q[s_next]) * (1 - terminated) - Q[s, a])


def sa_plain(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * Q[s_next, a_next] * (1 - terminated) - Q[s, a])


def al_freeze_and_restore(actor, critic, obs):
    for p in critic.parameters():
        p.requires_grad_(False)
    loss = -critic(obs, actor(obs)).mean()
    for p in critic.parameters():
        p.requires_grad_(True)
    return loss


CORRECT = {
    "vacuum_policy": [vp_choice_labels, vp_namedtuple],
    "actor_loss": [al_freeze_and_restore],
}

# --------------------------------------------------------------------------- wrong


def eg_never_explores(q_values, epsilon, rng):
    return int(np.argmax(q_values))


def eg_reversed(q_values, epsilon, rng):
    if rng.random() < 1 - epsilon:
        return int(rng.integers(len(q_values)))
    return int(np.argmax(q_values))


def eg_seeded_inside(q_values, epsilon, rng):
    g = np.random.default_rng(0)
    if g.random() < epsilon:
        return int(g.integers(len(q_values)))
    return int(np.argmax(q_values))


def ql_argmax(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * np.argmax(Q[s_next]) * (1 - terminated) - Q[s, a])


def ql_tilde_on_bool(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * Q[s_next].max() * (~terminated) - Q[s, a])


def sa_tilde_on_bool(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * Q[s_next, a_next] * (~terminated) - Q[s, a])


def qr_weights_squared(error, action, q, r):
    return -((q * error) ** 2 + (r * action) ** 2)


def su_tau_squared(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p_t.copy_(tau**2 * p + (1 - tau**2) * p_t)


def su_freezes_online(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p_t.copy_(tau * p + (1 - tau) * p_t)
    online.requires_grad_(False)


def su_scales_online(target, online, tau):
    with torch.no_grad():
        for p_t, p in zip(target.parameters(), online.parameters(), strict=True):
            p_t.copy_(tau * p + (1 - tau) * p_t)
            p.mul_(0.5)


def dl_backward_inside(q_values, actions, targets):
    loss = F.mse_loss(q_values.gather(1, actions.unsqueeze(1)).squeeze(1), targets)
    loss.backward()
    return loss


def dl_no_square(q_values, actions, targets):
    return (targets - q_values.gather(1, actions.unsqueeze(1)).squeeze(1)).mean()


def cl_backward_inside(critic, obs, actions, targets):
    loss = F.mse_loss(critic(obs, actions).squeeze(-1), targets)
    loss.backward()
    return loss


def cl_backward_retained(critic, obs, actions, targets):
    loss = F.mse_loss(critic(obs, actions).squeeze(-1), targets)
    loss.backward(retain_graph=True)
    return loss


def cl_abs(critic, obs, actions, targets):
    return (critic(obs, actions).squeeze(-1) - targets).abs().mean()


def al_freezes_critic(actor, critic, obs):
    critic.requires_grad_(False)
    return -critic(obs, actor(obs)).mean()


def _returns(rewards, gamma):
    out, g = np.zeros(len(rewards)), 0.0
    for t in reversed(range(len(rewards))):
        g = rewards[t] + gamma * g
        out[t] = g
    return out


def dr_shifted(rewards, gamma):
    out, g = np.zeros(len(rewards)), 0.0
    for t in reversed(range(len(rewards))):
        out[t] = g
        g = rewards[t] + gamma * g
    return out


def dr_skips_last(rewards, gamma):
    out, g = np.zeros(len(rewards)), 0.0
    for t in range(len(rewards) - 2, -1, -1):
        g = rewards[t] + gamma * g
        out[t] = g
    return out


def dr_gamma_squared(rewards, gamma):
    return _returns(rewards, gamma * gamma)


def ddt_batch_mean(rewards, next_obs, terminated, gamma, actor_target, critic_target):
    with torch.no_grad():
        q = critic_target(next_obs, actor_target(next_obs)).mean()
        return rewards + gamma * (1 - terminated.float()) * q


def pr_clips(theta, theta_dot, u_prev):
    th = float(np.clip(theta, -math.pi, math.pi))
    return -(th**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pr_degrees(theta, theta_dot, u_prev):
    th = math.degrees((theta + math.pi) % (2 * math.pi) - math.pi)
    return -(th**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pa_brackets(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):  # noqa: E741
    return torque - c * theta_dot + m * g * l * math.sin(theta) / (inertia + m * l**2)


def returns_huge_array(*args, **kwargs):
    return np.zeros(3_000_000)


WRONG = {
    "epsilon_greedy": [
        (eg_never_explores, "always picks the greedy action: it does not explore"),
        (eg_reversed, "does it explore when it should not"),
        (eg_seeded_inside, "does not draw from the rng argument"),
    ],
    "q_learning_update": [
        (ql_argmax, "uses argmax (an action index) where max (a value) belongs"),
        (ql_tilde_on_bool, "uses ~terminated on a Python bool"),
    ],
    "sarsa_update": [(sa_tilde_on_bool, "uses ~terminated on a Python bool")],
    "quadratic_reward": [
        (qr_weights_squared, "squares the weights too"),
        (returns_huge_array, "numpy.ndarray of shape (3000000,)"),
    ],
    "soft_update": [
        (su_tau_squared, "target parameter"),  # not "updated only some parameters"
        (su_freezes_online, "switched off the gradients of online"),
        (su_scales_online, "changed its input online in place"),
    ],
    "dqn_loss": [
        (dl_backward_inside, "calls .backward() itself"),
        (dl_no_square, "forgets to square the error"),
    ],
    "critic_loss": [
        (cl_backward_inside, "calls .backward() itself"),
        (cl_backward_retained, "doubled"),
    ],
    "actor_loss": [(al_freezes_critic, "switched off the gradients of critic")],
    "discounted_returns": [
        (dr_shifted, "is shifted by one step"),
        (dr_skips_last, "skips the last step"),
        (dr_gamma_squared, "discounts twice"),
    ],
    "ddpg_targets": [(ddt_batch_mean, "averages the critic's values over the batch")],
    "pendulum_reward": [(pr_clips, "clips θ"), (pr_degrees, "degrees")],
    "pendulum_acceleration": [(pa_brackets, "brackets are missing")],
}

# --------------------------------------------------------------------------- seed-specific

SEEDED = [
    # seed 3 drew r == Q[s, a] on a terminal row: a correct update changed nothing
    (3, "sarsa_update", sa_plain, None),
    (3, "q_learning_update", ql_plain, None),
    # seed 116: every error had one sign, so |y − Q| == (Q − y) — name the absolute error
    (116, "critic_loss", cl_abs, "uses the absolute error"),
]


# --------------------------------------------------------------------------- bad code


def swallows_forever(*args, **kwargs):
    """Catches every timeout, forever: the sandbox must still stop it."""
    while True:
        try:
            while True:
                pass
        except BaseException:  # noqa: BLE001, S110
            pass
