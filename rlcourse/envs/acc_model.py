"""Adaptive cruise control (lecture 4.7): car model, safe distance, reference velocity, reward,
termination. Pure functions: the exercises of notebook 05 and the ones the environment uses."""

from __future__ import annotations

import dataclasses
import math

import control

__all__ = [
    "CarParams",
    "MATLAB_CAR",
    "car_transfer_function",
    "safe_distance",
    "reference_velocity",
    "acc_reward",
    "acc_is_done",
    "safe_distance_reward",
]

T_GAP = 1.4  # s, time gap
D_DEFAULT = 10.0  # m, standstill spacing
V_SET = 30.0  # m/s, driver-set speed
ERROR_BONUS_THRESHOLD = 0.25  # (m/s)², M_t = 1 when e² ≤ this
SAFE_DISTANCE_WEIGHT = 0.1  # per m² and sample: w in safe_distance_reward


@dataclasses.dataclass(frozen=True)
class CarParams:
    """A car of MATLAB's ``rlACCMdl``: a → 1/s → 1/(lag·s + 1) → velocity → 1/s → position."""

    lag: float = 0.5
    """Time constant T (s) of the first-order lag 1/(T·s + 1): throttle and inertia."""

    def __post_init__(self) -> None:
        if not (isinstance(self.lag, int | float) and math.isfinite(self.lag) and self.lag > 0):
            raise ValueError(f"CarParams.lag is {self.lag!r}: expected a positive time in s")
        object.__setattr__(self, "lag", float(self.lag))


MATLAB_CAR = CarParams()
"""MATLAB's car (both the ego and the lead car): lag 0.5 s."""


def car_transfer_function() -> control.TransferFunction:
    """G(s) = 1 / (s·(T·s + 1)), T = 0.5 s: acceleration command (m/s²) → velocity (m/s).

    The 1/s integrates the commanded acceleration; the lag 1/(T·s + 1) models throttle and
    inertia (T is ``MATLAB_CAR.lag``). Position is one more integrator, 1/s, after this. (The
    exercise catalog says "to position"; MATLAB's ``rlACCMdl`` wires a → 1/s → 1/(0.5s + 1) →
    velocity → 1/s → position, and the environment follows the model.)
    """
    return control.tf([1.0], [MATLAB_CAR.lag, 1.0, 0.0])  # 1 / (T·s² + s)


def safe_distance(v_ego: float, t_gap: float = T_GAP, d_default: float = D_DEFAULT) -> float:
    """d_safe = t_gap·v_ego + d_default (m), a spacing that grows linearly with speed."""
    return t_gap * v_ego + d_default


def reference_velocity(d_rel: float, d_safe: float, v_lead: float, v_set: float) -> float:
    """The velocity the ego car tracks (m/s).

    Spacing control when the lead car is too close (d_rel < d_safe): min(v_lead, v_set).
    Speed control otherwise: v_set.
    """
    if d_rel < d_safe:
        return min(v_lead, v_set)
    return v_set


def acc_reward(e: float, u_prev: float) -> float:
    """r_t = −(0.1·e_t² + u_{t−1}²) + M_t, with M_t = 1 when e_t² ≤ 0.25, else 0.

    The lecture prints "e_t² ≥ 0.25"; the MATLAB model gives the bonus for a *small* error,
    e_t² ≤ 0.25 (|e| ≤ 0.5 m/s). ``u_prev`` is the saturated acceleration just applied.
    """
    bonus = 1.0 if e**2 <= ERROR_BONUS_THRESHOLD else 0.0  # M_t
    return -(0.1 * e**2 + u_prev**2) + bonus


def acc_is_done(v_ego: float, d_rel: float) -> bool:
    """The episode ends when the ego car goes backwards (v_ego < 0) or hits the lead (d_rel < 0)."""
    return bool(v_ego < 0.0 or d_rel < 0.0)


def safe_distance_reward(e: float, u_prev: float, d_rel: float, d_safe: float) -> float:
    """MATLAB's reward plus a cost for driving inside the safe distance (not in the lecture).

    r = −(0.1·e² + u_{t−1}²) + M − w·max(0, d_safe − d_rel)², w = 0.1 per m²: unchanged while
    the car keeps its distance, lower inside it, and the lower the deeper (a 5 m intrusion
    costs 2.5 per sample, more than the bonus M = 1 that tracking can earn).
    """
    intrusion = max(0.0, d_safe - d_rel)  # m inside the safe distance, 0 outside
    return acc_reward(e, u_prev) - SAFE_DISTANCE_WEIGHT * intrusion**2
