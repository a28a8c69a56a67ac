"""Checks for notebook 05_acc: car model, safe distance, reference velocity, reward, termination,
and two checked questions (the mode at one point of the mode map, the return of tailgating)."""

from __future__ import annotations

from typing import Any

import numpy as np

from rlcourse.checks.feedback import Check, Hint, Variant, describe_type, scalar_cases
from rlcourse.checks.questions import expect_choice, expect_number
from rlcourse.checks.registry import exercise
from rlcourse.checks.values import StateSpaceValue, TensorValue, TransferFunctionValue
from rlcourse.envs.acc_model import (
    MATLAB_CAR,
    acc_is_done,
    acc_reward,
    car_transfer_function,
    reference_velocity,
    safe_distance,
    safe_distance_reward,
)

__all__ = [
    "check_car_transfer_function",
    "check_safe_distance",
    "check_reference_velocity",
    "check_acc_reward",
    "check_acc_is_done",
    "check_safe_distance_reward",
    "check_predict_acc_mode",
    "check_predict_tailgating_return",
    "MODE_QUESTION",
    "TAILGATING",
]

# --------------------------------------------------------------------------- 5.1 car model

_OMEGAS = np.array([0.05, 0.3, 1.0, 2.0, 5.0, 20.0])  # rad/s where responses are compared


def _tf_response(num: np.ndarray, den: np.ndarray, s: np.ndarray) -> np.ndarray:
    return np.polyval(num, s) / np.polyval(den, s)


def _ss_response(v: StateSpaceValue, s: np.ndarray) -> np.ndarray:
    n = v.A.shape[0]
    out = []
    for si in s:
        out.append((v.C @ np.linalg.solve(si * np.eye(n) - v.A, v.B) + v.D)[0, 0])
    return np.asarray(out)


def _response(value: Any) -> tuple[np.ndarray | None, str | None]:
    s = 1j * _OMEGAS
    if isinstance(value, TransferFunctionValue):
        if len(value.num) != 1 or len(value.num[0]) != 1:
            return None, "returned a MIMO transfer function, expected one input and one output"
        return _tf_response(value.num[0][0], value.den[0][0], s), None
    if isinstance(value, StateSpaceValue):
        if value.B.shape[1:] != (1,) or value.C.shape[:1] != (1,):
            return None, "returned a MIMO system, expected one input and one output"
        return _ss_response(value, s), None
    return None, f"returned {describe_type(value)}, expected a control.TransferFunction"


@exercise("car_transfer_function", "05_acc", "5.1", "Car model", car_transfer_function)
def check_car_transfer_function(fn: Any) -> None:
    """Check ``car_transfer_function() -> control.TransferFunction``: G(s) = 1/(s(T·s + 1)),
    T the car's lag (MATLAB's 0.5 s)."""
    c = Check("car_transfer_function", fn)
    res = c.call(())
    c.n_cases = 1
    value = res.value
    lag = MATLAB_CAR.lag
    T = f"{lag:g}"
    g = f"1/(s({T}s + 1))"  # G(s) = 1/(s(T·s + 1))
    want = np.array([1.0]), np.array([lag, 1.0, 0.0])
    shown = f"1 / (s·({T}·s + 1)) = 1 / ({T}·s² + s): num [1], den [{T}, 1, 0]"
    hint = (
        f"G(s) = {g}: the lag 1/({T}s + 1) turns the acceleration command into the car's "
        "actual acceleration, the integrator 1/s turns that into velocity. Multiply the "
        "denominator out and give control.tf its coefficients in descending powers of s."
    )
    got, problem = _response(value)
    if problem:
        c.fail(problem, expected=shown, got=value, hint=hint)
    if value.dt not in (0, 0.0, None):
        c.fail(
            f"returned a discrete-time system (dt = {value.dt}), expected continuous time",
            expected=shown,
            got=value,
            hint=Hint(
                "G(s) is a continuous-time transfer function (dt = 0): do not sample it.",
                fix="control.tf(num, den)  # no third argument dt",
            ),
        )
    if not np.all(np.isfinite(got)):
        c.fail("the transfer function is not finite on the imaginary axis", got=value)
    expected = _tf_response(*want, 1j * _OMEGAS)
    if np.allclose(got, expected, rtol=1e-6, atol=1e-9):
        c.passed(f"G(s) = {g}")
        return
    variants = [
        (
            "is missing the integrator 1/s: the lag alone maps the command to the actual "
            "acceleration, not to the velocity",
            ([1.0], [lag, 1.0]),
        ),
        (
            f"writes the lag as (s + {T}) instead of ({T}s + 1): the time constant is {T} s, "
            f"so the pole is at s = −{1 / lag:g}",
            ([1.0], [1.0, lag, 0.0]),
        ),
        (f"has the gain 2× too large: {g} has DC slope 1", ([2.0], [lag, 1.0, 0.0])),
        (f"has a double integrator 1/s² where the lag 1/({T}s + 1) belongs", ([1.0], [1.0, 0, 0])),
        (f"is missing the s·1 term: {T}s² + 1 instead of {T}s² + s", ([1.0], [lag, 0.0, 1.0])),
        (f"has an extra integrator: 1/(s²({T}s + 1))", ([1.0], [lag, 1.0, 0.0, 0.0])),
        (f"is upside down: s({T}s + 1) instead of {g}", ([lag, 1.0, 0.0], [1.0])),
    ]
    for symptom, (num, den) in variants:
        if np.allclose(got, _tf_response(np.array(num), np.array(den), 1j * _OMEGAS), rtol=1e-6):
            c.fail(symptom, expected=shown, got=value, hint=hint)
    c.fail(
        f"is not G(s) = {g}",
        expected=shown,
        got=value,
        hint=hint,
        note=f"|G(jω)| at ω = 1 rad/s: expected {abs(expected[2]):.4g}, got {abs(got[2]):.4g}",
    )


# --------------------------------------------------------------------------- 5.2 safe distance


def _safe_variants(v: float, t_gap: float = 1.4, d_default: float = 10.0) -> list[Variant]:
    hint = "d_safe = t_gap·v_ego + d_default."
    return [
        Variant("forgets the standstill distance d_default", t_gap * v, hint),
        Variant("swaps t_gap and d_default", d_default * v + t_gap, hint),
        Variant("divides by t_gap instead of multiplying", v / t_gap + d_default, hint),
        Variant("adds t_gap instead of multiplying it by v_ego", t_gap + v + d_default, hint),
        Variant(
            "ignores the t_gap and d_default arguments (uses 1.4 and 10)",
            1.4 * v + 10.0,
            "use the parameters you are given.",
        ),
        Variant("uses v_ego² instead of v_ego", t_gap * v**2 + d_default, hint),
        Variant("subtracts d_default", t_gap * v - d_default, hint),
    ]


@exercise("safe_distance", "05_acc", "5.2", "Safe distance", safe_distance)
def check_safe_distance(fn: Any) -> None:
    """Check ``safe_distance(v_ego, t_gap=1.4, d_default=10.0) -> float``."""
    c = Check("safe_distance", fn)
    rng = c.rng

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 2)

    cases = [
        ((u(15.0, 30.0),), {}),
        ((0.0,), {}),
        ((u(5.0, 15.0), u(1.8, 2.5), u(3.0, 8.0)), {}),
        ((u(20.0, 30.0),), {"t_gap": u(0.8, 1.2), "d_default": u(12.0, 20.0)}),
        ((np.float64(u(10.0, 25.0)),), {}),
    ]
    scalar_cases(
        c,
        ("v_ego", "t_gap", "d_default"),
        safe_distance,
        cases,
        _safe_variants,
        "d_safe = t_gap·v_ego + d_default (m).",
    )
    c.passed()


# --------------------------------------------------------------------------- 5.3 reference velocity


def _vref_variants(d_rel: float, d_safe: float, v_lead: float, v_set: float) -> list[Variant]:
    spacing = d_rel < d_safe
    hint = (
        "spacing control when d_rel < d_safe: track min(v_lead, v_set); otherwise speed "
        "control: track v_set."
    )
    return [
        Variant(
            "switches to spacing control at d_rel == d_safe: the lecture's rule is "
            "d_rel ≥ d_safe → speed control",
            min(v_lead, v_set) if d_rel <= d_safe else v_set,
            "use `d_rel < d_safe` (strict) for spacing control.",
        ),
        Variant(
            "tracks v_lead even when it is above the set speed: spacing control tracks "
            "min(v_lead, v_set)",
            v_lead if spacing else v_set,
            hint,
        ),
        Variant(
            "uses max(v_lead, v_set) where min belongs",
            max(v_lead, v_set) if spacing else v_set,
            hint,
        ),
        Variant(
            "has the modes reversed: spacing control when the lead car is FAR",
            v_set if spacing else min(v_lead, v_set),
            hint,
        ),
        Variant("always tracks v_set (no spacing control)", v_set, hint),
        Variant("always tracks min(v_lead, v_set) (no speed control)", min(v_lead, v_set), hint),
        Variant(
            "returns v_lead in speed control too", min(v_lead, v_set) if spacing else v_lead, hint
        ),
    ]


@exercise("reference_velocity", "05_acc", "5.3", "Reference velocity", reference_velocity)
def check_reference_velocity(fn: Any) -> None:
    """Check ``reference_velocity(d_rel, d_safe, v_lead, v_set) -> float``."""
    c = Check("reference_velocity", fn)
    rng = c.rng

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 1)

    v_set = 30.0
    cases = [
        ((u(20.0, 35.0), u(40.0, 55.0), u(18.0, 26.0), v_set), {}),  # close, slow lead
        ((u(20.0, 35.0), u(40.0, 55.0), u(32.0, 38.0), v_set), {}),  # close, fast lead
        ((u(60.0, 90.0), u(40.0, 55.0), u(18.0, 26.0), v_set), {}),  # far, slow lead
        ((u(60.0, 90.0), u(40.0, 55.0), u(32.0, 38.0), v_set), {}),  # far, fast lead
        ((45.5, 45.5, u(18.0, 26.0), v_set), {}),  # exactly at the safe distance
        ((u(20.0, 30.0), u(35.0, 45.0), u(10.0, 15.0), u(20.0, 25.0)), {}),
    ]
    scalar_cases(
        c,
        ("d_rel", "d_safe", "v_lead", "v_set"),
        reference_velocity,
        cases,
        _vref_variants,
        "spacing control (d_rel < d_safe): min(v_lead, v_set); speed control: v_set.",
    )
    c.passed()


# --------------------------------------------------------------------------- 5.4 reward


def _acc_reward_variants(e: float, u: float) -> list[Variant]:
    def r(bonus: bool, ee: float = e**2, uu: float = u**2) -> float:
        return -(0.1 * ee + uu) + (1.0 if bonus else 0.0)

    small = e**2 <= 0.25
    hint = "r = −(0.1·e² + u²) + M with M = 1 when e² ≤ 0.25 (|e| ≤ 0.5 m/s), else 0."
    return [
        Variant(
            "gives the bonus M for a LARGE error (e² ≥ 0.25 — the lecture's typo)",
            r(e**2 >= 0.25),
            "the bonus rewards tracking well: M = 1 when e² ≤ 0.25 (the lecture prints ≥ by "
            "mistake; the MATLAB model uses ≤).",
        ),
        Variant("misses the bonus at e² = 0.25 exactly: use ≤, not <", r(e**2 < 0.25), hint),
        Variant(
            "compares |e| with 0.25: the condition is e² ≤ 0.25, i.e. |e| ≤ 0.5",
            r(abs(e) <= 0.25),
            hint,
        ),
        Variant(
            "compares e (not e²) with 0.25, so every negative error gets the bonus",
            r(e <= 0.25),
            hint,
        ),
        Variant("uses u instead of u² (the effort term)", r(small, uu=u), hint),
        Variant("uses e instead of e² in 0.1·e²", r(small, ee=e), hint),
        Variant("forgets the weight 0.1 on e²", -(e**2 + u**2) + small, hint),
        Variant("puts the weight 0.1 on u² instead of e²", -(e**2 + 0.1 * u**2) + small, hint),
        Variant("subtracts the bonus M instead of adding it", -(0.1 * e**2 + u**2) - small, hint),
        Variant("never gives the bonus M", r(False), hint),
        Variant("always gives the bonus M", r(True), hint),
        Variant("has the wrong sign on the cost terms", 0.1 * e**2 + u**2 + small, hint),
    ]


@exercise("acc_reward", "05_acc", "5.5", "ACC reward", acc_reward)
def check_acc_reward(fn: Any) -> None:
    """Check ``acc_reward(e, u_prev) -> float`` (bonus for e² ≤ 0.25, boundary included)."""
    c = Check("acc_reward", fn)
    rng = c.rng

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 2)

    cases = [
        ((0.5, u(-2.0, -0.5)), {}),  # e² = 0.25 exactly: bonus
        ((-0.5, u(0.5, 1.5)), {}),
        ((0.49, u(-1.0, -0.2)), {}),
        ((0.51, u(0.2, 1.0)), {}),
        ((-0.51, u(-1.5, -0.2)), {}),
        ((u(0.3, 0.45), u(-2.0, -0.5)), {}),
        ((u(-2.5, -1.0), u(0.5, 2.0)), {}),
        ((u(1.5, 3.0), 0.0), {}),
        ((0.0, 0.0), {}),
        ((np.float64(u(-0.4, -0.1)), np.float64(u(-1.0, -0.2))), {}),
    ]
    scalar_cases(
        c,
        ("e", "u_prev"),
        acc_reward,
        cases,
        _acc_reward_variants,
        "r = −(0.1·e² + u²) + M, M = 1 when e² ≤ 0.25.",
    )
    c.passed()


# --------------------------------------------------------------------------- 5.6 termination


def _as_bool(c: Check, value: Any, inputs: dict, expected: bool) -> bool:
    if isinstance(value, bool | np.bool_):
        return bool(value)
    arr = value.array if isinstance(value, TensorValue) else value
    if isinstance(arr, np.ndarray) and arr.size == 1 and arr.dtype.kind == "b":
        return bool(arr.reshape(-1)[0])
    c.fail(
        f"returned {describe_type(value)}, expected True or False",
        inputs=inputs,
        expected=expected,
        got=value,
        hint="return a bool: `return v_ego < 0 or d_rel < 0`.",
    )


@exercise("acc_is_done", "05_acc", "5.6", "ACC termination", acc_is_done)
def check_acc_is_done(fn: Any) -> None:
    """Check ``acc_is_done(v_ego, d_rel) -> bool``: True when v_ego < 0 or d_rel < 0."""
    c = Check("acc_is_done", fn)
    rng = c.rng

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 2)

    cases = [
        (u(5.0, 30.0), u(5.0, 80.0)),
        (-u(0.01, 2.0), u(5.0, 80.0)),
        (u(5.0, 30.0), -u(0.01, 2.0)),
        (-u(0.01, 2.0), -u(0.01, 2.0)),
        (0.0, u(5.0, 80.0)),
        (u(5.0, 30.0), 0.0),
        (0.0, 0.0),
        (np.float64(u(5.0, 30.0)), np.float64(-u(0.01, 2.0))),
    ]
    results = c.call_many(
        [(case, {}) for case in cases], lambda i: {"v_ego": cases[i][0], "d_rel": cases[i][1]}
    )
    expected = [acc_is_done(v, d) for v, d in cases]
    got = [
        _as_bool(c, res.value, {"v_ego": v, "d_rel": d}, want)
        for (v, d), res, want in zip(cases, results, expected, strict=True)
    ]
    c.n_cases = len(cases)
    if got == expected:
        c.passed()
        return
    variants = [
        (
            "ends the episode at exactly 0: the conditions are strict (< 0, not ≤ 0)",
            lambda v, d: v <= 0 or d <= 0,
        ),
        (
            "needs both conditions (and) where either one (or) ends the episode",
            lambda v, d: v < 0 and d < 0,
        ),
        ("has the comparisons reversed (> 0 instead of < 0)", lambda v, d: v > 0 or d > 0),
        ("ignores d_rel < 0: a collision must end the episode", lambda v, d: v < 0),
        ("ignores v_ego < 0: driving backwards must end the episode", lambda v, d: d < 0),
        (
            "returns the opposite (True while the episode should go on)",
            lambda v, d: not (v < 0 or d < 0),
        ),
    ]
    first = next(i for i in range(len(cases)) if got[i] != expected[i])
    scores = [
        (sum(bool(f(*case)) == g for case, g in zip(cases, got, strict=True)), -k, symptom)
        for k, (symptom, f) in enumerate(variants)
        if bool(f(*cases[first])) == got[first]
    ]
    symptom = max(scores)[2] if scores else "returns the wrong answer"
    v, d = cases[first]
    c.fail(
        symptom,
        inputs={"v_ego": v, "d_rel": d},
        expected=expected[first],
        got=results[first].value,
        hint="the episode ends when the ego car reverses (v_ego < 0) OR crashes (d_rel < 0).",
    )


# --------------------------------------------------------------------------- 5.4 mode (question)

MODE_QUESTION = {"v_ego": 30.0, "d_rel": 50.0, "v_lead": 28.0, "v_set": 30.0}
"""The situation of question 5.4: speeds in m/s, the distance to the lead car in m."""

_MODE_OPTIONS = {  # key → (mode, velocity error e in m/s)
    "a": ("speed", 0.0),
    "b": ("spacing", -2.0),
    "c": ("spacing", 2.0),
    "d": ("speed", -2.0),
}
_MODE_CHOICES = {
    key: f"{mode} control, e = {e:+.0f} m/s".replace("-", "−").replace("+0", "0")
    for key, (mode, e) in _MODE_OPTIONS.items()
}


def _mode_answer() -> str:
    """The right key, from the model's own functions (eq. 4.13, 4.14)."""
    q = MODE_QUESTION
    d_safe = safe_distance(q["v_ego"])
    mode = "spacing" if q["d_rel"] < d_safe else "speed"
    e = reference_velocity(q["d_rel"], d_safe, q["v_lead"], q["v_set"]) - q["v_ego"]
    return next(key for key, option in _MODE_OPTIONS.items() if option == (mode, e))


def predict_acc_mode() -> str:
    """Reference answer of question 5.4."""
    return _mode_answer()


@exercise("predict_acc_mode", "05_acc", "5.4", "Predict the mode", predict_acc_mode)
def check_predict_acc_mode(fn: Any) -> None:
    """Check ``predict_acc_mode() -> str``: one of "a" to "d"."""
    c = Check("predict_acc_mode", fn)
    c.n_cases = 1
    why_not = {
        "a": "50 m looks like plenty of room, but the safe distance of eq. 4.13 grows with the "
        "ego car's speed: work out d_safe at 30 m/s before you compare it with d_rel.",
        "c": "the mode is right; now the sign. e = v_ref − v_ego: which of the two is larger "
        "here, and should the car speed up or slow down?",
        "d": "in speed control the reference is v_set, whatever the lead car does: an error of "
        "−2 m/s cannot come from speed control at 30 m/s. Compare d_rel with d_safe again.",
    }
    expect_choice(c, _MODE_CHOICES, _mode_answer(), why_not)


# ------------------------------------------------------------------- 5.7 tailgating (question)

TAILGATING = {"d_rel": 5.0, "v_lead": 25.0, "v_set": 30.0, "samples": 600}
"""Question 5.7: the ego car drives at v_lead, d_rel behind it, with u = 0, for 600 samples."""


def _tailgating_return() -> float:
    """Return of the tailgating episode, summed with the model's own reward (eq. 4.15)."""
    q = TAILGATING
    v_ego = q["v_lead"]  # matched speed, so d_rel stays constant and u = 0
    v_ref = reference_velocity(q["d_rel"], safe_distance(v_ego), q["v_lead"], q["v_set"])
    return float(sum(acc_reward(v_ref - v_ego, 0.0) for _ in range(int(q["samples"]))))


def predict_tailgating_return() -> float:
    """Reference answer of question 5.7."""
    return _tailgating_return()


@exercise(
    "predict_tailgating_return", "05_acc", "5.7", "Predict the tailgating return",
    predict_tailgating_return,
)  # fmt: skip
def check_predict_tailgating_return(fn: Any) -> None:
    """Check ``predict_tailgating_return() -> float``: the return of the 60 s episode."""
    c = Check("predict_tailgating_return", fn)
    c.n_cases = 1
    expect_number(
        c,
        _tailgating_return(),
        atol=0.5,
        unit="",
        hint="follow the reward's own inputs, sample by sample: is d_rel below d_safe (which "
        "mode, so which v_ref)? Then e = v_ref − v_ego and u_{t−1}; eq. 4.15 sees only those "
        "two, not the distance itself. Sum over the 600 samples.",
    )


# ------------------------------------------------------------ 5.8 a reward for the safe distance

_OUTSIDE = (0.0, 0.5, 20.0)  # m, d_rel − d_safe ≥ 0: the distance is kept
_DEPTHS = (0.5, 2.0, 5.0, 10.0)  # m, d_safe − d_rel > 0: inside the safe distance
_WEAKEST_AT_5M = 1.0  # per sample: the bonus M that tracking can earn


@exercise(
    "safe_distance_reward",
    "05_acc",
    "5.8",
    "A reward that keeps the safe distance",
    safe_distance_reward,
)
def check_safe_distance_reward(fn: Any) -> None:
    """Check the design ``safe_distance_reward(e, u_prev, d_rel, d_safe) -> float`` by four
    properties, not one formula: it equals eq. 4.15 (``acc_reward``) wherever d_rel ≥ d_safe; it
    is lower inside the safe distance; the deeper the intrusion, the lower; and a 5 m intrusion
    costs at least the bonus of 1 per sample."""
    c = Check("safe_distance_reward", fn)
    rng = c.rng

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 2)

    situations = [(u(-2.0, 2.0), u(-1.5, 1.5), u(30.0, 55.0)) for _ in range(3)]
    situations.append((0.3, 0.0, 38.0))  # earns the bonus: M = 1
    calls, where = [], []
    for e, a, d_safe in situations:
        for gap in (*_OUTSIDE, *(-d for d in _DEPTHS)):
            calls.append(((e, a, round(d_safe + gap, 2), d_safe), {}))
            where.append({"e": e, "u_prev": a, "d_rel": round(d_safe + gap, 2), "d_safe": d_safe})
    results = c.call_many(calls, lambda i: where[i])
    got = [c.number(res.value, where[i]) for i, res in enumerate(results)]
    c.n_cases = len(calls)
    per = len(_OUTSIDE) + len(_DEPTHS)
    for k, (e, a, _) in enumerate(situations):
        base, first = acc_reward(e, a), k * per
        outside = got[first : first + len(_OUTSIDE)]
        inside = got[first + len(_OUTSIDE) : first + per]
        _check_outside(c, base, outside, inside, where[first : first + per])
        _check_inside(c, base, inside, where[first + len(_OUTSIDE) : first + per])
    c.passed(
        f"all {c.n_cases} cases pass; cost {_cost_at(situations, got, 2):.2f} per sample "
        f"at 5 m inside, {_cost_at(situations, got, 3):.2f} at 10 m"
    )


def _cost_at(situations: list, got: list[float], depth_index: int) -> float:
    """The mean cost (eq. 4.15's reward minus yours) at ``_DEPTHS[depth_index]`` m inside."""
    per = len(_OUTSIDE) + len(_DEPTHS)
    costs = [
        acc_reward(e, a) - got[k * per + len(_OUTSIDE) + depth_index]
        for k, (e, a, _) in enumerate(situations)
    ]
    return float(np.mean(costs))


def _check_outside(
    c: Check, base: float, outside: list[float], inside: list[float], inputs: list[dict]
) -> None:
    """Where d_rel ≥ d_safe the reward must be eq. 4.15's, exactly."""
    wrong = [i for i, g in enumerate(outside) if not np.isclose(g, base, rtol=1e-9, atol=1e-9)]
    if not wrong:
        return
    i = wrong[0]
    hint = Hint(
        "keep eq. 4.15's reward (the notebook's reward_fn) and subtract a cost that is zero "
        "while the car keeps its distance: the intrusion is max(0, d_safe − d_rel).",
        fix="return reward_fn(e, u_prev) - w * max(0.0, d_safe - d_rel) ** 2  # w > 0",
    )
    if all(abs(g) < 1e-12 for g in outside) and abs(base) > 1e-9:
        symptom = "returns only the cost: add it to eq. 4.15's reward, acc_reward(e, u_prev)"
    elif wrong == [0]:  # only at d_rel == d_safe
        symptom = "costs something at d_rel == d_safe: the car is inside only when d_rel < d_safe"
    elif all(np.isclose(g, base) for g in inside):
        symptom = (
            "charges the wrong side: the cost belongs inside the safe distance "
            "(d_rel < d_safe), not where the car keeps it"
        )
    else:
        symptom = (
            "changes the reward where the distance is kept: with d_rel ≥ d_safe it must "
            "be eq. 4.15's, acc_reward(e, u_prev)"
        )
    c.fail(symptom, inputs=inputs[i], expected=base, got=outside[i], hint=hint)


def _check_inside(c: Check, base: float, inside: list[float], inputs: list[dict]) -> None:
    """Inside: lower than eq. 4.15, lower the deeper, and at 5 m at least 1 lower."""
    if all(g > base for g in inside):
        c.fail(
            "rewards the intrusion: inside the safe distance the reward must be lower "
            "than eq. 4.15's, not higher (check the sign of your cost)",
            inputs=inputs[0],
            expected=f"less than {base:.4g}",
            got=inside[0],
            hint="subtract the cost: acc_reward(e, u_prev) − (something > 0 inside).",
        )
    for i, g in enumerate(inside):
        if not g < base:
            c.fail(
                f"costs nothing {_DEPTHS[i]:g} m inside the safe distance: every intrusion "
                "(d_rel < d_safe) must lower the reward",
                inputs=inputs[i],
                expected=f"less than {base:.4g}",
                got=g,
                hint="make the cost positive whenever d_safe − d_rel > 0, e.g. "
                "w·max(0, d_safe − d_rel)² with w > 0.",
            )
    for i in range(1, len(inside)):
        if not inside[i] < inside[i - 1]:
            same = np.isclose(inside[i], inside[i - 1])
            c.fail(
                (
                    "costs the same at every depth: a deeper intrusion must cost more"
                    if same
                    else "costs less for a deeper intrusion"
                ),
                inputs=inputs[i],
                expected=f"less than {inside[i - 1]:.4g} (your value {_DEPTHS[i - 1]:g} m inside)",
                got=inside[i],
                hint="let the cost grow with the depth d_safe − d_rel (linearly or "
                "quadratically), not be a fixed amount for being inside.",
            )
    cost_5m = base - inside[_DEPTHS.index(5.0)]
    if cost_5m < _WEAKEST_AT_5M - 1e-9:
        c.fail(
            f"is too weak: a 5 m intrusion costs only {cost_5m:.3g} per sample, less than "
            "the bonus of 1 that tracking earns, so tailgating still pays",
            inputs=inputs[_DEPTHS.index(5.0)],
            expected=f"at most {base - _WEAKEST_AT_5M:.4g}",
            got=inside[_DEPTHS.index(5.0)],
            hint="raise the weight: with w·depth², w ≥ 0.04 per m² makes 5 m cost ≥ 1.",
        )
