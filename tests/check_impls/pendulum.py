"""Correct and wrong implementations of the 04_pendulum exercises."""

from __future__ import annotations

import math

import numpy as np
import torch

# --------------------------------------------------------------------------- acceleration


def pa_ok(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return (torque - c * theta_dot + m * g * l * math.sin(theta)) / (inertia + m * l**2)


def pa_ok_numpy(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    total_inertia = inertia + m * l * l
    return np.float64((torque + m * g * l * np.sin(theta) - c * theta_dot) / total_inertia)


def pa_ok_torch(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    th = torch.tensor(float(theta), dtype=torch.float64)
    acc = (torque - c * theta_dot + m * g * l * torch.sin(th)) / (inertia + m * l**2)
    return acc.reshape(1)  # a 1-element tensor converts to the number


def pa_ok_terms(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    gravity = m * g * l * math.sin(theta)
    damping = c * theta_dot
    return (torque + gravity - damping) * (1.0 / (inertia + m * l**2))


def pa_gravity_sign(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return (torque - c * theta_dot - m * g * l * math.sin(theta)) / (inertia + m * l**2)


def pa_no_inertia(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return (torque - c * theta_dot + m * g * l * math.sin(theta)) / (m * l**2)


def pa_lecture_typo(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return (torque - c * theta_dot + m * g * l * math.sin(theta)) / (l + m * l**2)


def pa_cos(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return (torque - c * theta_dot + m * g * l * math.cos(theta)) / (inertia + m * l**2)


def pa_damping_sign(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return (torque + c * theta_dot + m * g * l * math.sin(theta)) / (inertia + m * l**2)


def pa_g_over_l(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return g / l * math.sin(theta) + torque / (m * l**2)


def pa_degrees(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return (torque - c * theta_dot + m * g * l * math.sin(math.radians(theta))) / (
        inertia + m * l**2
    )


def pa_no_division(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return torque - c * theta_dot + m * g * l * math.sin(theta)


def pa_defaults_only(theta, theta_dot, torque, m=1.0, l=1.0, c=0.0, inertia=0.0, g=9.81):
    return torque + 9.81 * math.sin(theta)


# --------------------------------------------------------------------------- reward


def pr_ok(theta, theta_dot, u_prev):
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pr_ok_atan2(theta, theta_dot, u_prev):
    wrapped = np.arctan2(np.sin(theta), np.cos(theta))
    return -(wrapped**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pr_ok_while(theta, theta_dot, u_prev):
    while theta > math.pi:
        theta -= 2 * math.pi
    while theta < -math.pi:
        theta += 2 * math.pi
    return -(theta * theta + 0.1 * theta_dot * theta_dot + 0.001 * u_prev * u_prev)


def pr_ok_remainder(theta, theta_dot, u_prev):
    return -(math.remainder(theta, 2 * math.pi) ** 2 + 0.1 * theta_dot**2 + 1e-3 * u_prev**2)


def pr_no_wrap(theta, theta_dot, u_prev):
    return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pr_mod_2pi(theta, theta_dot, u_prev):
    theta = theta % (2 * math.pi)
    return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pr_wrap_once(theta, theta_dot, u_prev):
    if theta > math.pi:
        theta -= 2 * math.pi
    elif theta < -math.pi:
        theta += 2 * math.pi
    return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pr_linear_u(theta, theta_dot, u_prev):
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev)


def pr_swapped_weights(theta, theta_dot, u_prev):
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    return -(theta**2 + 0.001 * theta_dot**2 + 0.1 * u_prev**2)


def pr_positive(theta, theta_dot, u_prev):
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    return theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2


def pr_abs_theta(theta, theta_dot, u_prev):
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    return -(abs(theta) + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def pr_no_effort(theta, theta_dot, u_prev):
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    return -(theta**2 + 0.1 * theta_dot**2)


# --------------------------------------------------------------------------- torque_from_index


def ti_ok(index, torques=(-2.0, 0.0, 2.0)):
    return float(torques[index])


def ti_ok_numpy(index, torques=(-2.0, 0.0, 2.0)):
    return np.asarray(torques, dtype=np.float64)[int(index)]


def ti_ok_dict(index, torques=(-2.0, 0.0, 2.0)):
    table = dict(enumerate(torques))
    return table[int(index)]


def ti_off_by_one(index, torques=(-2.0, 0.0, 2.0)):
    return float(torques[index - 1])


def ti_hard_coded(index, torques=(-2.0, 0.0, 2.0)):
    return [-2.0, 0.0, 2.0][index]


def ti_formula(index, torques=(-2.0, 0.0, 2.0)):
    return 2.0 * index - 2.0


def ti_reversed(index, torques=(-2.0, 0.0, 2.0)):
    return float(torques[::-1][index])


def ti_int(index, torques=(-2.0, 0.0, 2.0)):
    return int(torques[index])


def ti_index(index, torques=(-2.0, 0.0, 2.0)):
    return float(index)


def ti_slice(index, torques=(-2.0, 0.0, 2.0)):
    return torques[index : index + 2]


# --------------------------------------------------------------------------- questions


def dw_ok():
    return (0.99 / 0.9) ** 120


def dw_ok_powers():
    k = int(6.0 / 0.05 + 0.5)
    return 0.99**k / 0.9**k


def dw_ok_numpy():
    return np.float64(np.exp(120 * (np.log(0.99) - np.log(0.9))))


def dw_ok_rounded():
    return 92_700  # read off a calculator, within 1 %


def dw_seconds():
    return (0.99 / 0.9) ** 6  # k counted in seconds


def dw_inverted():
    return 0.9**120 / 0.99**120


def dw_one_gamma():
    return 0.99**120


def dw_difference():
    return 0.99**120 - 0.9**120


def dw_string():
    return "about ninety thousand"


def tj_ok():
    return "c"


def tj_ok_upper():
    return " C "


def tj_ok_newline():
    return "c\n"


def tj_training():
    return "a"


def tj_exploring():
    return "b"


def tj_reward():
    return "d"


def tj_unknown():
    return "e"


def tj_number():
    return 1


CORRECT = {
    "pendulum_acceleration": [pa_ok, pa_ok_numpy, pa_ok_torch, pa_ok_terms],
    "pendulum_reward": [pr_ok, pr_ok_atan2, pr_ok_while, pr_ok_remainder],
    "torque_from_index": [ti_ok, ti_ok_numpy, ti_ok_dict],
    "discount_weight_ratio": [dw_ok, dw_ok_powers, dw_ok_numpy, dw_ok_rounded],
    "torque_jumps_cause": [tj_ok, tj_ok_upper, tj_ok_newline],
}

WRONG = {
    "pendulum_acceleration": [
        (pa_gravity_sign, "gravity has the wrong sign"),
        (pa_no_inertia, "ignores the inertia I"),
        (pa_lecture_typo, "uses l + m·l²"),
        (pa_cos, "uses cos θ where sin θ belongs"),
        (pa_damping_sign, "damping has the wrong sign"),
        (pa_g_over_l, "g/l·sin θ"),
        (pa_degrees, "degrees"),
        (pa_no_division, "forgets to divide"),
        (pa_defaults_only, "ignores the arguments"),
    ],
    "pendulum_reward": [
        (pr_no_wrap, "does not wrap θ"),
        (pr_mod_2pi, "wraps θ to [0, 2π)"),
        (pr_wrap_once, "wraps θ only once"),
        (pr_linear_u, "uses u instead of u²"),
        (pr_swapped_weights, "swaps the weights"),
        (pr_positive, "wrong sign"),
        (pr_abs_theta, "uses |θ| instead of θ²"),
        (pr_no_effort, "forgets the effort term"),
    ],
    "torque_from_index": [
        (ti_off_by_one, "off by one"),
        (ti_hard_coded, "ignores the torques argument"),
        (ti_formula, "ignores the torques argument"),
        (ti_reversed, "reverse order"),
        (ti_int, "rounds the torque to an int"),
        (ti_index, "returns the index itself"),
        (ti_slice, "expected a number"),
    ],
    "discount_weight_ratio": [
        (dw_seconds, "is not the value"),
        (dw_inverted, "is not the value"),
        (dw_one_gamma, "is not the value"),
        (dw_difference, "is not the value"),
        (dw_string, "str"),
    ],
    "torque_jumps_cause": [
        (tj_training, '"a"'),
        (tj_exploring, '"b"'),
        (tj_reward, '"d"'),
        (tj_unknown, "is not one of the choices"),
        (tj_number, "as a string"),
    ],
}
