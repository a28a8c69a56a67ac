"""Correct and wrong implementations of the 01_concepts exercises."""

from __future__ import annotations

import math
import random

import numpy as np
import torch

# --------------------------------------------------------------------------- vacuum_policy


def vac_ok_basic(rng, p_forward, max_turn):
    if rng.random() < p_forward:
        return ("forward", 0.0)
    return ("rotate", float(rng.uniform(-max_turn, max_turn)))


def vac_ok_choice(rng, p_forward, max_turn):
    action = rng.choice(["forward", "rotate"], p=[p_forward, 1 - p_forward])
    if action == "forward":
        return ("forward", 0.0)
    return ("rotate", rng.uniform(-max_turn, max_turn))  # numpy float is fine


def vac_ok_scaled(rng, p_forward, max_turn):
    u = rng.random()
    if u >= p_forward:
        return ["rotate", max_turn * (2.0 * rng.random() - 1.0)]  # a list is a pair too
    return ("forward", 0)


def vac_ok_array_angle(rng, p_forward, max_turn):
    if rng.uniform() < p_forward:
        return "forward", np.float64(0.0)
    return "rotate", np.array(rng.uniform(-max_turn, max_turn))  # 0-d array


def vac_reversed(rng, p_forward, max_turn):
    if rng.random() > p_forward:
        return ("forward", 0.0)
    return ("rotate", float(rng.uniform(-max_turn, max_turn)))


def vac_half_range(rng, p_forward, max_turn):
    if rng.random() < p_forward:
        return ("forward", 0.0)
    return ("rotate", float(rng.uniform(0, max_turn)))


def vac_ignores_max_turn(rng, p_forward, max_turn):
    if rng.random() < p_forward:
        return ("forward", 0.0)
    return ("rotate", float(rng.uniform(-1.0, 1.0)))


def vac_global_random(rng, p_forward, max_turn):
    if np.random.random() < p_forward:  # noqa: NPY002 - the mistake under test
        return ("forward", 0.0)
    return ("rotate", float(np.random.uniform(-max_turn, max_turn)))  # noqa: NPY002 - the mistake under test


def vac_python_random(rng, p_forward, max_turn):
    if random.random() < p_forward:
        return ("forward", 0.0)
    return ("rotate", random.uniform(-max_turn, max_turn))


def vac_normal(rng, p_forward, max_turn):
    if rng.random() < p_forward:
        return ("forward", 0.0)
    return ("rotate", float(np.clip(rng.normal(0, max_turn / 2), -max_turn, max_turn)))


def vac_forward_angle(rng, p_forward, max_turn):
    angle = float(rng.uniform(-max_turn, max_turn))
    if rng.random() < p_forward:
        return ("forward", angle)
    return ("rotate", angle)


def vac_capitalised(rng, p_forward, max_turn):
    if rng.random() < p_forward:
        return ("Forward", 0.0)
    return ("Rotate", float(rng.uniform(-max_turn, max_turn)))


def vac_degrees(rng, p_forward, max_turn):
    if rng.random() < p_forward:
        return ("forward", 0.0)
    return ("rotate", math.degrees(rng.uniform(-max_turn, max_turn)))


def vac_string_only(rng, p_forward, max_turn):
    return "forward" if rng.random() < p_forward else "rotate"


# --------------------------------------------------------------------------- rewards


def qr_ok(error, action, q, r):
    return -(q * error**2 + r * action**2)


def qr_ok_numpy(error, action, q, r):
    return -np.dot([q, r], np.square([error, action]))


def qr_ok_mult(error, action, q, r):
    return -q * error * error - r * action * action


def qr_ok_torch(error, action, q, r):
    return torch.tensor(-(q * error**2 + r * action**2), dtype=torch.float64)


def qr_linear_u(error, action, q, r):
    return -(q * error**2 + r * action)


def qr_positive(error, action, q, r):
    return q * error**2 + r * action**2


def qr_swapped(error, action, q, r):
    return -(r * error**2 + q * action**2)


def qr_linear_e(error, action, q, r):
    return -(q * error + r * action**2)


def qr_abs(error, action, q, r):
    return -(q * abs(error) + r * abs(action))


def qr_square_sum(error, action, q, r):
    return -((q * error + r * action) ** 2)


def sh_ok(error, action, violated, q, r, penalty):
    reward = -(q * error**2 + r * action**2)
    if violated:
        reward -= penalty
    return reward


def sh_ok_arith(error, action, violated, q, r, penalty):
    return -(q * error**2 + r * action**2) - penalty * float(violated)


def sh_ok_where(error, action, violated, q, r, penalty):
    return np.where(violated, -penalty, 0.0) - q * np.square(error) - r * np.square(action)


def sh_plus(error, action, violated, q, r, penalty):
    return -(q * error**2 + r * action**2) + (penalty if violated else 0.0)


def sh_inverted(error, action, violated, q, r, penalty):
    return -(q * error**2 + r * action**2) - (0.0 if violated else penalty)


def sh_always(error, action, violated, q, r, penalty):
    return -(q * error**2 + r * action**2) - penalty


def sh_never(error, action, violated, q, r, penalty):
    return -(q * error**2 + r * action**2)


def sh_linear_u(error, action, violated, q, r, penalty):
    return -(q * error**2 + r * action) - penalty * violated


def sh_multiplied(error, action, violated, q, r, penalty):
    base = -(q * error**2 + r * action**2)
    return base * penalty if violated else base


# --------------------------------------------------------------------------- epsilon_greedy


def eg_ok(q_values, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.integers(len(q_values)))
    return int(np.argmax(q_values))


def eg_ok_random_ties(q_values, epsilon, rng):
    q = np.asarray(q_values)
    if rng.uniform() <= epsilon:
        return rng.choice(q.size)
    return rng.choice(np.flatnonzero(q == q.max()))


def eg_ok_loop(q_values, epsilon, rng):
    explore = rng.binomial(1, epsilon) == 1
    if explore:
        return int(rng.integers(0, len(q_values)))
    best, best_i = -math.inf, 0
    for i, v in enumerate(q_values):
        if v > best:
            best, best_i = v, i
    return best_i


def eg_ok_tensor(q_values, epsilon, rng):
    q = torch.as_tensor(q_values)
    if rng.random() < epsilon:
        return torch.tensor(int(rng.integers(q.numel())))  # 0-d integer tensor
    return torch.argmax(q)


def eg_reversed(q_values, epsilon, rng):
    if rng.random() > epsilon:
        return int(rng.integers(len(q_values)))
    return int(np.argmax(q_values))


def eg_argmin(q_values, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.integers(len(q_values)))
    return int(np.argmin(q_values))


def eg_non_greedy(q_values, epsilon, rng):
    best = int(np.argmax(q_values))
    if rng.random() < epsilon:
        others = [a for a in range(len(q_values)) if a != best]
        return int(rng.choice(others))
    return best


def eg_global(q_values, epsilon, rng):
    if np.random.rand() < epsilon:  # noqa: NPY002 - the mistake under test
        return int(np.random.randint(len(q_values)))  # noqa: NPY002 - the mistake under test
    return int(np.argmax(q_values))


def eg_returns_value(q_values, epsilon, rng):
    if rng.random() < epsilon:
        return q_values[int(rng.integers(len(q_values)))]
    return q_values[int(np.argmax(q_values))]


def eg_off_by_one(q_values, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.integers(len(q_values) - 1))
    return int(np.argmax(q_values))


def eg_never_explores(q_values, epsilon, rng):
    rng.random()
    return int(np.argmax(q_values))


def eg_abs(q_values, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.integers(len(q_values)))
    return int(np.argmax(np.abs(q_values)))


def eg_new_rng(q_values, epsilon, rng):
    rng = np.random.default_rng()
    if rng.random() < epsilon:
        return int(rng.integers(len(q_values)))
    return int(np.argmax(q_values))


def eg_mutates(q_values, epsilon, rng):
    q_values.sort()
    if rng.random() < epsilon:
        return int(rng.integers(len(q_values)))
    return int(len(q_values) - 1)


# --------------------------------------------------------------------------- TD updates


def ql_ok(Q, s, a, r, s_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * np.max(Q[s_next])
    Q[s, a] += alpha * (target - Q[s, a])


def ql_ok_blend(Q, s, a, r, s_next, terminated, alpha, gamma):
    target = r + gamma * (1 - int(terminated)) * Q[s_next].max()
    Q[s][a] = (1 - alpha) * Q[s][a] + alpha * target


def ql_ok_loop(Q, s, a, r, s_next, terminated, alpha, gamma):
    best = max(Q[s_next, j] for j in range(Q.shape[1]))
    td_error = r + (0.0 if terminated else gamma * best) - Q[s, a]
    Q[s, a] = Q[s, a] + alpha * td_error
    return Q  # returning the table too is harmless


def ql_terminal(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * np.max(Q[s_next]) - Q[s, a])


def ql_taken(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * Q[s_next, a] * (not terminated) - Q[s, a])


def ql_no_alpha(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] = r + (0 if terminated else gamma * Q[s_next].max())


def ql_sign(Q, s, a, r, s_next, terminated, alpha, gamma):
    target = r + (0 if terminated else gamma * Q[s_next].max())
    Q[s, a] += alpha * (Q[s, a] - target)


def ql_copy(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q = Q.copy()
    Q[s, a] += alpha * (r + (0 if terminated else gamma * Q[s_next].max()) - Q[s, a])
    return Q


def ql_table_max(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + (0 if terminated else gamma * Q.max()) - Q[s, a])


def ql_mean(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + (0 if terminated else gamma * Q[s_next].mean()) - Q[s, a])


def ql_whole_row(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s] += alpha * (r + (0 if terminated else gamma * Q[s_next].max()) - Q[s])


def ql_no_gamma(Q, s, a, r, s_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + (0 if terminated else Q[s_next].max()) - Q[s, a])


def sa_ok(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * Q[s_next, a_next]
    Q[s, a] += alpha * (target - Q[s, a])


def sa_ok_blend(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] = (1 - alpha) * Q[s, a] + alpha * (r + gamma * (not terminated) * Q[s_next, a_next])


def sa_ok_np(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    future = np.where(terminated, 0.0, Q[s_next][a_next])
    np.add.at(Q, (s, a), alpha * (r + gamma * future - Q[s, a]))


def sa_qlearning(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + (0 if terminated else gamma * Q[s_next].max()) - Q[s, a])


def sa_terminal(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + gamma * Q[s_next, a_next] - Q[s, a])


def sa_current_action(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + (0 if terminated else gamma * Q[s_next, a]) - Q[s, a])


def sa_no_alpha(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] = r + (0 if terminated else gamma * Q[s_next, a_next])


def sa_not_in_place(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    new = np.array(Q)
    new[s, a] += alpha * (r + (0 if terminated else gamma * Q[s_next, a_next]) - Q[s, a])
    return new


def sa_wrong_state(Q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    Q[s, a] += alpha * (r + (0 if terminated else gamma * Q[s, a_next]) - Q[s, a])


# --------------------------------------------------------------------------- predictions 1.7, 1.8


def gf_ok():
    return 0.85


def gf_ok_formula():
    epsilon, n_actions = 0.2, 4
    return 1 - epsilon + epsilon / n_actions


def gf_ok_numpy():
    return np.float64(0.8) + np.float64(0.05)


def gf_ok_measured():
    return 0.8497  # read off the 20 000 draws: within the sampling error


def gf_exploit_only():
    return 0.8  # 1 − ε: forgets that exploring can draw the greedy action


def gf_epsilon():
    return 0.2


def gf_share_of_other():
    return 0.05


def gf_percent():
    return 85


def gf_string():
    return "0.85"


def gf_tensor_pair():
    return torch.tensor([0.85, 0.05])


def cp_ok():
    return "b"


def cp_ok_upper():
    return " B "


def cp_ok_numpy_str():
    return np.str_("b")


def cp_both_edge():
    return "a"


def cp_reversed():
    return "c"


def cp_both_safe():
    return "d"


def cp_not_a_choice():
    return "e"


def cp_description():
    return "Q-learning on the edge"


def cp_index():
    return 1


CORRECT = {
    "vacuum_policy": [vac_ok_basic, vac_ok_choice, vac_ok_scaled, vac_ok_array_angle],
    "quadratic_reward": [qr_ok, qr_ok_numpy, qr_ok_mult, qr_ok_torch],
    "shaped_reward": [sh_ok, sh_ok_arith, sh_ok_where],
    "epsilon_greedy": [eg_ok, eg_ok_random_ties, eg_ok_loop, eg_ok_tensor],
    "q_learning_update": [ql_ok, ql_ok_blend, ql_ok_loop],
    "sarsa_update": [sa_ok, sa_ok_blend, sa_ok_np],
    "predict_greedy_frequency": [gf_ok, gf_ok_formula, gf_ok_numpy, gf_ok_measured],
    "predict_cliff_paths": [cp_ok, cp_ok_upper, cp_ok_numpy_str],
}

WRONG = {
    "vacuum_policy": [
        (vac_reversed, "chose 'rotate' although p_forward = 1.0"),
        (vac_half_range, "never negative"),
        (vac_ignores_max_turn, "outside [−max_turn, max_turn]"),
        (vac_global_random, "does not draw from the rng argument"),
        (vac_python_random, "does not draw from the rng argument"),
        (vac_normal, "not uniform"),
        (vac_forward_angle, "a forward move has angle"),
        (vac_capitalised, "expected 'forward' or 'rotate'"),
        (vac_degrees, "outside [−max_turn, max_turn]"),
        (vac_string_only, "expected a pair (action, angle)"),
    ],
    "quadratic_reward": [
        (qr_linear_u, "uses u instead of u²"),
        (qr_positive, "wrong sign"),
        (qr_swapped, "swaps the weights"),
        (qr_linear_e, "uses e instead of e²"),
        (qr_abs, "|e| and |u|"),
        (qr_square_sum, "squares the weighted sum"),
    ],
    "shaped_reward": [
        (sh_plus, "adds the penalty instead of subtracting"),
        (sh_inverted, "NOT violated"),
        (sh_always, "whether or not"),
        (sh_never, "never applies the penalty"),
        (sh_linear_u, "uses u instead of u²"),
        (sh_multiplied, "multiplies the QR reward by the penalty"),
    ],
    "epsilon_greedy": [
        (eg_reversed, "with ε = 0 did not choose the greedy action"),
        (eg_argmin, "argmin instead of argmax"),
        (eg_non_greedy, "never picks the greedy action"),
        (eg_global, "does not draw from the rng argument"),
        (eg_returns_value, "not its Q-value"),
        (eg_off_by_one, "never picks action 3"),
        (eg_never_explores, "always picks the greedy action"),
        (eg_abs, "largest |Q|"),
        (eg_new_rng, "does not draw from the rng argument"),
        (eg_mutates, "changed its input q_values in place"),
    ],
    "q_learning_update": [
        (ql_terminal, "bootstraps from a terminal state"),
        (ql_taken, "uses Q[s', a] (the taken action)"),
        (ql_no_alpha, "ignores the learning rate α"),
        (ql_sign, "sign reversed"),
        (ql_copy, "did not change Q in place (it returned an updated copy instead)"),
        (ql_table_max, "max over the whole table"),
        (ql_mean, "mean of Q[s']"),
        (ql_whole_row, "an entry other than Q[s, a]"),
        (ql_no_gamma, "forgets the discount γ"),
    ],
    "sarsa_update": [
        (sa_qlearning, "(Q-learning) where SARSA uses Q[s', a_next]"),
        (sa_terminal, "bootstraps from a terminal state"),
        (sa_current_action, "uses Q[s', a] (the current action)"),
        (sa_no_alpha, "ignores the learning rate α"),
        (sa_not_in_place, "did not change Q in place"),
        (sa_wrong_state, "uses Q[s, a_next]"),
    ],
    "predict_greedy_frequency": [
        (gf_exploit_only, "0.8 is not the value"),
        (gf_epsilon, "0.2 is not the value"),
        (gf_share_of_other, "0.05 is not the value"),
        (gf_percent, "85.0 is not the value"),
        (gf_string, "returned a str"),
        (gf_tensor_pair, "expected a single number"),
    ],
    "predict_cliff_paths": [
        (cp_both_edge, '"a" (both walk along the cliff edge'),
        (cp_reversed, '"c" (SARSA walks along the cliff edge'),
        (cp_both_safe, '"d" (both take the same longer path'),
        (cp_not_a_choice, "'e' is not one of the choices"),
        (cp_description, "is not one of the choices"),
        (cp_index, "expected one of the choices as a string"),
    ],
}
