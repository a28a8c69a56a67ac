"""Checks for notebook 04_pendulum: dynamics (eq. 4.11), reward (eq. 4.12), discrete torques, and
two checked questions (the weight γ^k of a reward six seconds ahead; what separates the
learned controllers from the classical one)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from rlcourse.checks.feedback import Check, Hint, Variant, scalar_cases
from rlcourse.checks.questions import expect_choice, expect_number
from rlcourse.checks.registry import exercise
from rlcourse.envs.pendulum_model import (
    MATLAB_PENDULUM,
    pendulum_acceleration,
    pendulum_reward,
    torque_from_index,
)

__all__ = [
    "check_pendulum_acceleration",
    "check_pendulum_reward",
    "check_torque_from_index",
    "check_discount_weight_ratio",
    "check_torque_jumps_cause",
]

_ACC_NAMES = ("theta", "theta_dot", "torque", "m", "l", "c", "inertia", "g")
_DEFAULTS = dataclasses.asdict(MATLAB_PENDULUM)  # the defaults of pendulum_acceleration


def _full(args: tuple, kwargs: dict) -> dict:
    p = dict(_DEFAULTS)
    p.update(dict(zip(_ACC_NAMES, args, strict=False)))
    p.update(kwargs)
    return p


def _accel_variants(*args: Any, **kwargs: Any) -> list[Variant]:
    p = _full(args, kwargs)
    th, w, tau = p["theta"], p["theta_dot"], p["torque"]
    m, l, c, inertia, g = p["m"], p["l"], p["c"], p["inertia"], p["g"]
    den = inertia + m * l**2
    hint = "eq. 4.11 solved for θ̈: θ̈ = (τ − c·θ̇ + m·g·l·sin θ) / (I + m·l²)."
    return [
        Variant(
            "gravity has the wrong sign: with θ = 0 upright, +m·g·l·sin θ tips it further",
            (tau - c * w - m * g * l * math.sin(th)) / den,
            "eq. 4.11 has −m·g·l·sin θ on the left; moved to the right it is +m·g·l·sin θ "
            "(θ = 0 is upright, an unstable equilibrium).",
        ),
        Variant(
            "damping has the wrong sign: friction must slow the pendulum (−c·θ̇)",
            (tau + c * w + m * g * l * math.sin(th)) / den,
            hint,
        ),
        Variant(
            "ignores the inertia I in the denominator (I + m·l²)",
            (tau - c * w + m * g * l * math.sin(th)) / (m * l**2),
            hint,
        ),
        Variant(
            "uses l + m·l² in the denominator: the lecture's 'l' there is the inertia I",
            (tau - c * w + m * g * l * math.sin(th)) / (l + m * l**2),
            hint,
        ),
        Variant(
            "uses m·l instead of m·l² in the denominator",
            (tau - c * w + m * g * l * math.sin(th)) / (inertia + m * l),
            hint,
        ),
        Variant(
            "uses cos θ where sin θ belongs", (tau - c * w + m * g * l * math.cos(th)) / den, hint
        ),
        Variant(
            "treats θ as degrees: the angle is in radians",
            (tau - c * w + m * g * l * math.sin(math.radians(th))) / den,
            hint,
        ),
        Variant("forgets to divide by (I + m·l²)", tau - c * w + m * g * l * math.sin(th), hint),
        Variant("forgets the torque τ", (-c * w + m * g * l * math.sin(th)) / den, hint),
        Variant(
            "divides only the gravity term by (I + m·l²): brackets are missing around the "
            "numerator",
            tau - c * w + m * g * l * math.sin(th) / den,
            "θ̈ = (τ − c·θ̇ + m·g·l·sin θ) / (I + m·l²): the whole numerator is divided.",
        ),
        Variant(
            "uses g/l·sin θ + τ/(m·l²): right only for I = 0 and c = 0",
            g / l * math.sin(th) + tau / (m * l**2),
            hint,
        ),
        Variant(
            "ignores the arguments m, l, c, inertia, g (uses the defaults)",
            pendulum_acceleration(th, w, tau),
            "use the parameters you are given.",
        ),
    ]


@exercise("pendulum_acceleration", "04_pendulum", "4.1", "Pendulum dynamics", pendulum_acceleration)
def check_pendulum_acceleration(fn: Any) -> None:
    """Check ``pendulum_acceleration(theta, theta_dot, torque, m, l, c, inertia, g) -> float``."""
    c = Check("pendulum_acceleration", fn)
    rng = c.rng

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 2)

    cases = [
        ((u(0.2, 1.2), u(-2.0, -0.5), u(0.5, 2.0)), {}),
        ((u(1.8, 2.9), u(0.3, 1.5), u(-2.0, -0.5)), {}),
        ((math.pi, 0.0, 2.0), {}),
        (
            (u(-1.4, -0.3), u(0.5, 2.5), u(-1.0, 1.0)),
            {
                "m": u(0.5, 0.9),
                "l": u(1.2, 1.6),
                "c": u(0.1, 0.4),
                "inertia": u(0.1, 0.3),
                "g": MATLAB_PENDULUM.g,
            },
        ),
        (
            (
                u(3.5, 4.5),
                u(-1.0, -0.2),
                u(0.5, 1.5),
                u(1.1, 1.5),
                u(0.5, 0.8),
                u(0.05, 0.2),
                u(0.2, 0.4),
                10.0,
            ),
            {},
        ),
    ]
    hint = "eq. 4.11 solved for θ̈: θ̈ = (τ − c·θ̇ + m·g·l·sin θ) / (I + m·l²)."
    scalar_cases(c, _ACC_NAMES, pendulum_acceleration, cases, _accel_variants, hint)
    c.passed()


def _reward_variants(theta: float, theta_dot: float, u_prev: float) -> list[Variant]:
    wrapped = (theta + math.pi) % (2 * math.pi) - math.pi
    once = (
        theta - 2 * math.pi
        if theta > math.pi
        else theta + 2 * math.pi
        if theta < -math.pi
        else theta
    )
    mod = theta % (2 * math.pi)

    def r(th: float, w: float = theta_dot, u: float = u_prev) -> float:
        return -(th**2 + 0.1 * w**2 + 0.001 * u**2)

    hint = "eq. 4.12: r = −(θ² + 0.1·θ̇² + 0.001·u²), θ wrapped to [−π, π] first."
    return [
        Variant(
            "does not wrap θ to [−π, π]: a pendulum that turned once looks far from upright",
            r(theta),
            Hint(
                "eq. 4.12 measures θ from upright, and a pendulum that turned a full circle is "
                "upright again: wrap θ to [−π, π] (remove whole turns of 2π) before squaring.",
                fix="theta = (theta + math.pi) % (2 * math.pi) - math.pi",
            ),
        ),
        Variant(
            "wraps θ to [0, 2π) instead of [−π, π]: a small negative angle looks like ~2π",
            r(mod),
            Hint(
                "the wrap must centre on upright, [−π, π], so a small negative angle stays small.",
                fix="theta = (theta + math.pi) % (2 * math.pi) - math.pi",
            ),
        ),
        Variant(
            "wraps θ only once: angles beyond ±3π need more than one 2π shift",
            r(once),
            Hint(
                "θ can be many turns away: the wrap has to remove all whole turns, not one.",
                fix="theta = (theta + math.pi) % (2 * math.pi) - math.pi",
            ),
        ),
        Variant(
            "uses u instead of u² (the effort term)",
            -(wrapped**2 + 0.1 * theta_dot**2 + 0.001 * u_prev),
            hint,
        ),
        Variant("uses θ̇ instead of θ̇²", -(wrapped**2 + 0.1 * theta_dot + 0.001 * u_prev**2), hint),
        Variant(
            "uses |θ| instead of θ²", -(abs(wrapped) + 0.1 * theta_dot**2 + 0.001 * u_prev**2), hint
        ),
        Variant(
            "swaps the weights 0.1 (on θ̇²) and 0.001 (on u²)",
            -(wrapped**2 + 0.001 * theta_dot**2 + 0.1 * u_prev**2),
            hint,
        ),
        Variant("has the wrong sign: the reward is a negated cost, ≤ 0", -r(wrapped), hint),
        Variant("forgets the effort term 0.001·u²", -(wrapped**2 + 0.1 * theta_dot**2), hint),
        Variant(
            "clips θ to [−π, π] instead of wrapping it: 2π − 0.2 rad is 0.2 rad from upright",
            r(min(max(theta, -math.pi), math.pi)),
            Hint(
                "wrapping adds or subtracts whole turns of 2π; clipping changes the angle.",
                fix="theta = (theta + math.pi) % (2 * math.pi) - math.pi",
            ),
        ),
        Variant(
            "converts θ to degrees: eq. 4.12 uses radians",
            r(math.degrees(wrapped)),
            hint,
        ),
    ]


@exercise("pendulum_reward", "04_pendulum", "4.2", "Pendulum reward", pendulum_reward)
def check_pendulum_reward(fn: Any) -> None:
    """Check ``pendulum_reward(theta, theta_dot, u_prev) -> float`` (eq. 4.12 with wrapping)."""
    c = Check("pendulum_reward", fn)
    rng = c.rng

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 2)

    cases = [
        ((u(0.2, 1.0), u(-2.0, -0.5), u(-2.0, -0.5)), {}),
        ((u(-2.9, -1.5), u(0.5, 3.0), u(0.5, 2.0)), {}),
        ((round(2 * math.pi - u(0.1, 0.5), 3), u(-1.0, 1.0), u(-2.0, -0.5)), {}),
        ((u(3.3, 4.0), u(-1.0, 1.0), u(0.5, 2.0)), {}),
        ((u(-5.0, -3.5), u(-1.0, 1.0), u(-2.0, 2.0)), {}),
        ((u(10.0, 11.5), u(-1.0, 1.0), u(-2.0, -0.5)), {}),
        ((u(-12.0, -10.0), u(-1.0, 1.0), u(0.5, 2.0)), {}),
        ((np.float64(u(0.5, 2.0)), np.float64(u(-1.0, 1.0)), np.float64(-2.0)), {}),
    ]
    hint = "eq. 4.12: r = −(θ² + 0.1·θ̇² + 0.001·u²), θ wrapped to [−π, π] first."
    names = ("theta", "theta_dot", "u_prev")
    scalar_cases(c, names, pendulum_reward, cases, _reward_variants, hint)
    c.passed()


def _torque_variants(index: Any, torques: tuple[float, ...] = (-2.0, 0.0, 2.0)) -> list[Variant]:
    i = int(index)
    default = (-2.0, 0.0, 2.0)
    n = len(torques)
    return [
        Variant(
            "is off by one (treats the index as 1-based)",
            torques[(i - 1) % n],
            "index 0 is the first torque: torques[index].",
        ),
        Variant(
            "is off by one the other way",
            torques[(i + 1) % n],
            "index 0 is the first torque: torques[index].",
        ),
        Variant(
            "ignores the torques argument (uses -2, 0, 2 whatever is passed)",
            default[i] if i < 3 else None,
            "return torques[index] of the tuple you get.",
        ),
        Variant(
            "ignores the torques argument: computes 2·index − 2",
            2.0 * i - 2.0,
            "return torques[index] of the tuple you get.",
        ),
        Variant(
            "reads the torques in reverse order",
            torques[n - 1 - i],
            "index 0 is the first torque: torques[index].",
        ),
        Variant(
            "returns index − 1 instead of a torque",
            float(i - 1),
            "look the torque up: torques[index].",
        ),
        Variant("returns the index itself", float(i), "look the torque up: torques[index]."),
        Variant(
            "rounds the torque to an int", float(int(torques[i])), "return float(torques[index])."
        ),
    ]


@exercise("torque_from_index", "04_pendulum", "4.3", "Discrete torques", torque_from_index)
def check_torque_from_index(fn: Any) -> None:
    """Check ``torque_from_index(index, torques=(-2.0, 0.0, 2.0)) -> float``."""
    c = Check("torque_from_index", fn)
    custom = tuple(sorted(round(float(x), 1) for x in c.rng.uniform(-3.0, 3.0, size=5)))
    while len(set(custom)) < 5 or any(float(x).is_integer() for x in custom):
        custom = tuple(sorted(round(float(x), 1) + 0.05 for x in c.rng.uniform(-3, 3, size=5)))
    cases = [
        ((0,), {}),
        ((1,), {}),
        ((2,), {}),
        ((np.int64(2),), {}),
        ((0,), {"torques": custom}),
        ((3, custom), {}),
        ((1, (-1.5, 1.5)), {}),
    ]
    hint = Hint(
        "the action index selects one of the available torques, in their order (N·m).",
        fix="return float(torques[index])",
    )
    scalar_cases(c, ("index", "torques"), torque_from_index, cases, _torque_variants, hint)
    c.passed()


# --------------------------------------------------------------------------------- questions

SAMPLE_TIME = 0.05
"""Seconds per sample of the pendulum environment."""
SWING_UP_SECONDS = 6.0
"""How far ahead the reward of question 4.4 lies: about the time the agents need to swing up."""


def discount_weight_ratio() -> float:
    """Reference of question 4.4: γ^k for γ = 0.99 over γ = 0.9, k = 6 s / 0.05 s = 120."""
    k = round(SWING_UP_SECONDS / SAMPLE_TIME)
    return 0.99**k / 0.9**k


@exercise(
    "discount_weight_ratio", "04_pendulum", "4.4", "γ = 0.99 against 0.9", discount_weight_ratio
)
def check_discount_weight_ratio(fn: Any) -> None:
    """Check ``discount_weight_ratio() -> float``: a number, within 1 % (analytic: no run)."""
    c = Check("discount_weight_ratio", fn)
    expect_number(
        c,
        discount_weight_ratio(),
        rtol=0.01,
        hint=(
            "a reward k samples ahead is weighted by γ^k in the return. Count k in samples, "
            "not seconds (one sample is 0.05 s), compute the weight for γ = 0.99 and for "
            "γ = 0.9 and divide the first by the second: γ = 0.99 weighs the far reward more, "
            "so the ratio is larger than 1. Two γ that differ by 0.09 look alike; their "
            "powers do not."
        ),
    )


TORQUE_JUMP_CHOICES = {
    "a": "the DQN agent was trained too briefly: more training would make its torque smooth",
    "b": "the DQN agent still explores: its ε-greedy policy picks random torques",
    "c": "the DQN agent has only −2, 0 and +2 N·m, so holding it up means switching among them",
    "d": "the DQN agent's reward does not penalise torque, so it has no reason to be gentle",
}
"""Question 4.5: why the DQN agent's torque jumps after 8 s while DDPG's and the LQR's do not."""


def torque_jumps_cause() -> str:
    """Reference of question 4.5."""
    return "c"


@exercise("torque_jumps_cause", "04_pendulum", "4.5", "Why DQN's torque jumps", torque_jumps_cause)
def check_torque_jumps_cause(fn: Any) -> None:
    """Check ``torque_jumps_cause() -> str``: one of the keys of ``TORQUE_JUMP_CHOICES``."""
    c = Check("torque_jumps_cause", fn)
    expect_choice(
        c,
        TORQUE_JUMP_CHOICES,
        "c",
        why_not={
            "a": "the shipped agent met its stop rule and does swing up (column 'upright'). "
            "Compare the mean |τ| after 8 s of DDPG and of the LQR with the torques the DQN "
            "run used (section 4 printed them): could the DQN agent apply torques like "
            "theirs, however long it trained?",
            "b": "the table comes from simulate(), which acts greedily (explore=False): no "
            "random action is taken. What torques can the greedy DQN agent choose from?",
            "d": "both agents learn from the same reward, eq. 4.12, and its 0.001·u² term "
            "penalises every torque. Look at which torques each agent is able to apply.",
        },
    )
