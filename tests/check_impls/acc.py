"""Correct and wrong implementations of the 05_acc exercises."""

from __future__ import annotations

import control
import numpy as np

# --------------------------------------------------------------------------- car model


def tf_ok():
    return control.tf([1.0], [0.5, 1.0, 0.0])


def tf_ok_symbolic():
    s = control.tf("s")
    return 1 / (s * (0.5 * s + 1))


def tf_ok_series():
    return control.series(control.tf([1], [0.5, 1]), control.tf([1], [1, 0]))


def tf_ok_monic():
    return control.tf([2.0], [1.0, 2.0, 0.0])


def tf_ok_ss():
    return control.ss(control.tf([1.0], [0.5, 1.0, 0.0]))  # a StateSpace of the same G(s)


def tf_no_integrator():
    return control.tf([1.0], [0.5, 1.0])


def tf_pole_wrong():
    return control.tf([1.0], [1.0, 0.5, 0.0])


def tf_gain():
    return control.tf([2.0], [0.5, 1.0, 0.0])


def tf_discrete():
    return control.sample_system(control.tf([1.0], [0.5, 1.0, 0.0]), 0.1)


def tf_missing_s():
    return control.tf([1.0], [0.5, 0.0, 1.0])


def tf_list():
    return ([1.0], [0.5, 1.0, 0.0])


def tf_inverse():
    return control.tf([0.5, 1.0, 0.0], [1.0])


def tf_double_integrator():
    return control.tf([1.0], [1.0, 0.0, 0.0])


# --------------------------------------------------------------------------- safe distance


def sd_ok(v_ego, t_gap=1.4, d_default=10.0):
    return t_gap * v_ego + d_default


def sd_ok_numpy(v_ego, t_gap=1.4, d_default=10.0):
    return np.add(np.multiply(t_gap, v_ego), d_default)


def sd_ok_kw(v_ego, t_gap=1.4, d_default=10.0):
    distance = d_default
    distance += v_ego * t_gap
    return distance


def sd_no_default(v_ego, t_gap=1.4, d_default=10.0):
    return t_gap * v_ego


def sd_swapped(v_ego, t_gap=1.4, d_default=10.0):
    return d_default * v_ego + t_gap


def sd_divides(v_ego, t_gap=1.4, d_default=10.0):
    return v_ego / t_gap + d_default


def sd_hard_coded(v_ego, t_gap=1.4, d_default=10.0):
    return 1.4 * v_ego + 10.0


def sd_squared(v_ego, t_gap=1.4, d_default=10.0):
    return t_gap * v_ego**2 + d_default


def sd_adds(v_ego, t_gap=1.4, d_default=10.0):
    return t_gap + v_ego + d_default


# --------------------------------------------------------------------------- reference velocity


def rv_ok(d_rel, d_safe, v_lead, v_set):
    if d_rel < d_safe:
        return min(v_lead, v_set)
    return v_set


def rv_ok_numpy(d_rel, d_safe, v_lead, v_set):
    return float(np.where(d_rel < d_safe, np.minimum(v_lead, v_set), v_set))


def rv_ok_ge(d_rel, d_safe, v_lead, v_set):
    return v_set if d_rel >= d_safe else (v_lead if v_lead < v_set else v_set)


def rv_le(d_rel, d_safe, v_lead, v_set):
    return min(v_lead, v_set) if d_rel <= d_safe else v_set


def rv_lead(d_rel, d_safe, v_lead, v_set):
    return v_lead if d_rel < d_safe else v_set


def rv_max(d_rel, d_safe, v_lead, v_set):
    return max(v_lead, v_set) if d_rel < d_safe else v_set


def rv_reversed(d_rel, d_safe, v_lead, v_set):
    return min(v_lead, v_set) if d_rel > d_safe else v_set


def rv_always_set(d_rel, d_safe, v_lead, v_set):
    return v_set


def rv_always_min(d_rel, d_safe, v_lead, v_set):
    return min(v_lead, v_set)


# --------------------------------------------------------------------------- reward


def ar_ok(e, u_prev):
    bonus = 1.0 if e**2 <= 0.25 else 0.0
    return -(0.1 * e**2 + u_prev**2) + bonus


def ar_ok_abs(e, u_prev):
    return -(0.1 * e * e + u_prev * u_prev) + float(abs(e) <= 0.5)


def ar_ok_numpy(e, u_prev):
    e, u = np.float64(e), np.float64(u_prev)
    return -(0.1 * np.square(e) + np.square(u)) + np.where(np.square(e) <= 0.25, 1.0, 0.0)


def ar_ge(e, u_prev):
    return -(0.1 * e**2 + u_prev**2) + (1.0 if e**2 >= 0.25 else 0.0)


def ar_strict(e, u_prev):
    return -(0.1 * e**2 + u_prev**2) + (1.0 if e**2 < 0.25 else 0.0)


def ar_linear_u(e, u_prev):
    return -(0.1 * e**2 + u_prev) + (1.0 if e**2 <= 0.25 else 0.0)


def ar_abs_threshold(e, u_prev):
    return -(0.1 * e**2 + u_prev**2) + (1.0 if abs(e) <= 0.25 else 0.0)


def ar_no_weight(e, u_prev):
    return -(e**2 + u_prev**2) + (1.0 if e**2 <= 0.25 else 0.0)


def ar_minus_bonus(e, u_prev):
    return -(0.1 * e**2 + u_prev**2) - (1.0 if e**2 <= 0.25 else 0.0)


def ar_no_bonus(e, u_prev):
    return -(0.1 * e**2 + u_prev**2)


def ar_signed_e(e, u_prev):
    return -(0.1 * e**2 + u_prev**2) + (1.0 if e <= 0.25 else 0.0)


# --------------------------------------------------------------------------- termination


def done_ok(v_ego, d_rel):
    return v_ego < 0 or d_rel < 0


def done_ok_numpy(v_ego, d_rel):
    return np.logical_or(np.less(v_ego, 0), np.less(d_rel, 0))


def done_ok_any(v_ego, d_rel):
    return any(x < 0.0 for x in (v_ego, d_rel))


def done_le(v_ego, d_rel):
    return v_ego <= 0 or d_rel <= 0


def done_and(v_ego, d_rel):
    return v_ego < 0 and d_rel < 0


def done_reversed(v_ego, d_rel):
    return v_ego > 0 or d_rel > 0


def done_only_v(v_ego, d_rel):
    return v_ego < 0


def done_only_d(v_ego, d_rel):
    return d_rel < 0


def done_int(v_ego, d_rel):
    return int(v_ego < 0 or d_rel < 0)


def done_not(v_ego, d_rel):
    return not (v_ego < 0 or d_rel < 0)


# --------------------------------------------------------------------------- safe-distance reward


def _matlab(e, u_prev):
    return -(0.1 * e**2 + u_prev**2) + (1.0 if e**2 <= 0.25 else 0.0)


def sdr_ok(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) - 0.1 * max(0.0, d_safe - d_rel) ** 2


def sdr_ok_linear(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) - 0.5 * max(0.0, d_safe - d_rel)


def sdr_ok_numpy(e, u_prev, d_rel, d_safe):
    return float(_matlab(e, u_prev) - 0.2 * np.square(np.maximum(d_safe - d_rel, 0.0)))


def sdr_ok_branch(e, u_prev, d_rel, d_safe):
    r = _matlab(e, u_prev)
    if d_rel < d_safe:
        r -= 0.5 + 0.1 * (d_safe - d_rel) ** 2  # a step for entering, and more the deeper
    return r


def sdr_sign(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) + 0.1 * max(0.0, d_safe - d_rel) ** 2


def sdr_no_clamp(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) - 0.1 * (d_safe - d_rel) ** 2


def sdr_wrong_side(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) - 0.1 * max(0.0, d_rel - d_safe) ** 2


def sdr_only_cost(e, u_prev, d_rel, d_safe):
    return -0.1 * max(0.0, d_safe - d_rel) ** 2


def sdr_constant(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) - (2.0 if d_rel < d_safe else 0.0)


def sdr_weak(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) - 0.01 * max(0.0, d_safe - d_rel) ** 2


def sdr_boundary(e, u_prev, d_rel, d_safe):
    return (
        _matlab(e, u_prev) - (0.5 if d_rel <= d_safe else 0.0) - 0.1 * max(0, d_safe - d_rel) ** 2
    )


def sdr_dead_zone(e, u_prev, d_rel, d_safe):
    return _matlab(e, u_prev) - 0.2 * max(0.0, d_safe - d_rel - 1.0) ** 2


CORRECT = {
    "car_transfer_function": [tf_ok, tf_ok_symbolic, tf_ok_series, tf_ok_monic, tf_ok_ss],
    "safe_distance": [sd_ok, sd_ok_numpy, sd_ok_kw],
    "reference_velocity": [rv_ok, rv_ok_numpy, rv_ok_ge],
    "acc_reward": [ar_ok, ar_ok_abs, ar_ok_numpy],
    "acc_is_done": [done_ok, done_ok_numpy, done_ok_any],
    "safe_distance_reward": [sdr_ok, sdr_ok_linear, sdr_ok_numpy, sdr_ok_branch],
}

WRONG = {
    "car_transfer_function": [
        (tf_no_integrator, "missing the integrator"),
        (tf_pole_wrong, "(s + 0.5) instead of (0.5s + 1)"),
        (tf_gain, "gain 2× too large"),
        (tf_discrete, "discrete-time"),
        (tf_missing_s, "missing the s·1 term"),
        (tf_list, "expected a control.TransferFunction"),
        (tf_inverse, "upside down"),
        (tf_double_integrator, "double integrator"),
    ],
    "safe_distance": [
        (sd_no_default, "forgets the standstill distance"),
        (sd_swapped, "swaps t_gap and d_default"),
        (sd_divides, "divides by t_gap"),
        (sd_hard_coded, "ignores the t_gap and d_default arguments"),
        (sd_squared, "v_ego²"),
        (sd_adds, "adds t_gap"),
    ],
    "reference_velocity": [
        (rv_le, "at d_rel == d_safe"),
        (rv_lead, "tracks v_lead even when it is above the set speed"),
        (rv_max, "uses max(v_lead, v_set)"),
        (rv_reversed, "modes reversed"),
        (rv_always_set, "always tracks v_set"),
        (rv_always_min, "always tracks min"),
    ],
    "acc_reward": [
        (ar_ge, "LARGE error"),
        (ar_strict, "use ≤, not <"),
        (ar_linear_u, "uses u instead of u²"),
        (ar_abs_threshold, "compares |e| with 0.25"),
        (ar_no_weight, "forgets the weight 0.1"),
        (ar_minus_bonus, "subtracts the bonus"),
        (ar_no_bonus, "never gives the bonus"),
        (ar_signed_e, "compares e (not e²)"),
    ],
    "acc_is_done": [
        (done_le, "strict"),
        (done_and, "needs both conditions"),
        (done_reversed, "reversed"),
        (done_only_v, "ignores d_rel < 0"),
        (done_only_d, "ignores v_ego < 0"),
        (done_int, "expected True or False"),
        (done_not, "returns the opposite"),
    ],
    "safe_distance_reward": [
        (sdr_sign, "rewards the intrusion"),
        (sdr_no_clamp, "changes the reward where the distance is kept"),
        (sdr_wrong_side, "charges the wrong side"),
        (sdr_only_cost, "returns only the cost"),
        (sdr_constant, "costs the same at every depth"),
        (sdr_weak, "is too weak"),
        (sdr_boundary, "costs something at d_rel == d_safe"),
        (sdr_dead_zone, "costs nothing 0.5 m inside"),
    ],
}


# --------------------------------------------------------------------------- questions 5.4, 5.7


def mode_ok():
    return "b"


def mode_ok_upper():
    return " B "


def mode_ok_computed():
    from rlcourse.envs.acc_model import reference_velocity, safe_distance

    d_safe = safe_distance(30.0)
    e = reference_velocity(50.0, d_safe, 28.0, 30.0) - 30.0
    return {("spacing", -2.0): "b", ("speed", 0.0): "a"}[
        ("spacing" if 50.0 < d_safe else "speed", e)
    ]


def mode_far_enough():
    return "a"


def mode_sign():
    return "c"


def mode_speed_lead():
    return "d"


def mode_not_a_choice():
    return "spacing"


def mode_number():
    return 2


def tg_ok():
    return 600


def tg_ok_float():
    return 600.0


def tg_ok_numpy():
    return np.float64(600.0)


def tg_speed_control():
    return 600 * -(0.1 * 5.0**2)  # as if in speed control: e = 5 m/s every sample


def tg_distance_penalised():
    return -600.0


def tg_one_sample():
    return 1.0


def tg_no_bonus():
    return 0.0


def tg_text():
    return "600 points"


CORRECT["predict_acc_mode"] = [mode_ok, mode_ok_upper, mode_ok_computed]
CORRECT["predict_tailgating_return"] = [tg_ok, tg_ok_float, tg_ok_numpy]
WRONG["predict_acc_mode"] = [
    (mode_far_enough, "is not what happens"),
    (mode_sign, "is not what happens"),
    (mode_speed_lead, "is not what happens"),
    (mode_not_a_choice, "is not one of the choices"),
    (mode_number, "expected one of the choices"),
]
WRONG["predict_tailgating_return"] = [
    (tg_speed_control, "is not the value"),
    (tg_distance_penalised, "is not the value"),
    (tg_one_sample, "is not the value"),
    (tg_no_bonus, "is not the value"),
    (tg_text, "expected a number"),
]
