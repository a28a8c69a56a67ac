"""One lead start of ACC as a planning problem: the affine ego response and the exact return.

For a known lead start the plant is deterministic, so the best action sequence bounds every
policy. The ego car is linear (the env's own ZOH matrices), so its velocity and position after
step k are affine in the whole sequence: v = v_free + M_v·u, x = x_free + M_x·u (lower-triangular
600 × 600). ``optimum_acc`` and ``acc_structure`` optimise over it; ``exact_return`` scores a
sequence exactly as the env does (true mode and bonus, termination included).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import rlcourse  # noqa: F401  (registers the environments)
from rlcourse.envs.acc import discrete_car

HORIZON = 600
_ENV = gym.make("rlcourse/AdaptiveCruiseControl-v0").unwrapped
TS, A_MIN, A_MAX = _ENV.ts, _ENV.min_accel, _ENV.max_accel
T_GAP, D_DEFAULT, V_SET = _ENV.t_gap, _ENV.d_default, _ENV.v_set
BONUS_E2 = 0.25  # M = 1 when e² ≤ 0.25
# smoothing widths of the bonus (τ_b, (m/s)²) and the mode switch (τ_d, m), wide to sharp:
# the annealing schedule of optimum_acc (sequences) and policy_gradient_acc (networks)
SCHEDULE: tuple[tuple[float, float], ...] = (
    (0.3, 2.0),
    (0.1, 1.0),
    (0.03, 0.3),
    (0.01, 0.1),
    (0.003, 0.03),
    (0.001, 0.01),
)


def car_matrices() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The env's ZOH car (A_d, B_d) and the ego car's initial state [x, v, v_c]."""
    car = discrete_car(TS, _ENV.car)
    ego = np.array([_ENV.x0_ego, _ENV.v0_ego, _ENV.v0_ego])
    return np.asarray(car.A), np.asarray(car.B).reshape(3), ego


@dataclass
class AccProblem:
    """The affine ego response and the (fixed) lead trajectory for one lead start."""

    x0_lead: float
    v_free: np.ndarray  # (T,) ego velocity after each step with u = 0
    x_free: np.ndarray  # (T,) ego position after each step with u = 0
    m_v: np.ndarray  # (T, T) ∂v_k/∂u_j
    m_x: np.ndarray  # (T, T) ∂x_k/∂u_j
    v_lead: np.ndarray  # (T,)
    x_lead: np.ndarray  # (T,)

    @classmethod
    def build(cls, x0_lead: float, horizon: int = HORIZON) -> AccProblem:
        ad, bd, ego = car_matrices()
        # impulse responses h_m = A_d^m·B_d, and the free responses A_d^k·s0
        h = np.zeros((horizon, 3))
        h[0] = bd
        for m in range(1, horizon):
            h[m] = ad @ h[m - 1]
        lead = np.array([x0_lead, _ENV.v0_lead, _ENV.v0_lead])
        free, lead_states = np.zeros((horizon, 3)), np.zeros((horizon, 3))
        for k in range(horizon):
            a_lead = _ENV.lead_amplitude * math.sin(_ENV.lead_frequency * k * TS)  # held
            ego, lead = ad @ ego, ad @ lead + bd * a_lead
            free[k], lead_states[k] = ego, lead
        lag = np.arange(horizon)[:, None] - np.arange(horizon)[None, :]  # k − j
        mask = lag >= 0
        m_v = np.where(mask, h[np.clip(lag, 0, None), 1], 0.0)  # v_k = Σ_{j≤k} h_{k−j}·u_j
        m_x = np.where(mask, h[np.clip(lag, 0, None), 0], 0.0)
        return cls(x0_lead, free[:, 1], free[:, 0], m_v, m_x, lead_states[:, 1], lead_states[:, 0])

    @property
    def horizon(self) -> int:
        return len(self.v_lead)

    def states(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.v_free + self.m_v @ u, self.x_free + self.m_x @ u

    def errors(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Spacing-control mask (d_rel < d_safe) and e = v_ref − v_ego after each step."""
        return self._errors(*self.states(u))

    def _errors(self, v: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        spacing = self.x_lead - x < T_GAP * v + D_DEFAULT
        return spacing, np.where(spacing, np.minimum(self.v_lead, V_SET), V_SET) - v

    def masks(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Spacing-control and bonus (|e| ≤ 0.5) masks of sequence ``u``."""
        spacing, e = self.errors(u)
        return spacing, e**2 <= BONUS_E2

    def exact_return(self, u: np.ndarray) -> float:
        """The env's return for sequence ``u`` (clipped), with its termination rule."""
        u = np.clip(u, A_MIN, A_MAX)
        v, x = self.states(u)
        _, e = self._errors(v, x)
        r = -(0.1 * e**2 + u**2) + (e**2 <= BONUS_E2)
        done = np.nonzero((v < 0) | (self.x_lead - x < 0))[0]
        end = done[0] + 1 if len(done) else len(u)
        return float(np.sum(r[:end]))

    def smooth_return(self, u: np.ndarray, tau_b: float, tau_d: float) -> tuple[float, np.ndarray]:
        """Return with sigmoid bonus (width ``tau_b`` in e²) and mode switch (``tau_d`` in m),
        a penalty on collisions and reversing, and its gradient with respect to u."""
        v, x = self.states(u)
        d_rel, d_safe = self.x_lead - x, T_GAP * v + D_DEFAULT
        spacing_ref = np.minimum(self.v_lead, V_SET)
        s = _sigmoid((d_safe - d_rel) / tau_d)  # ≈ 1 in spacing mode
        e = s * spacing_ref + (1.0 - s) * V_SET - v
        bonus = _sigmoid((BONUS_E2 - e**2) / tau_b)
        crash, back = np.minimum(d_rel, 0.0), np.minimum(v, 0.0)
        value = np.sum(-(0.1 * e**2 + u**2) + bonus) - 100.0 * np.sum(crash**2 + back**2)
        dj_de = -0.2 * e + bonus * (1.0 - bonus) * (-2.0 * e) / tau_b
        ds = s * (1.0 - s) / tau_d * (spacing_ref - V_SET)  # ∂v_ref/∂(d_safe − d_rel)
        dj_dv = dj_de * (ds * T_GAP - 1.0) - 200.0 * back
        dj_dx = dj_de * ds + 200.0 * crash  # ∂(d_safe − d_rel)/∂x_ego = +1, ∂d_rel/∂x = −1
        grad = -2.0 * u + self.m_v.T @ dj_dv + self.m_x.T @ dj_dx
        return float(value), grad


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))
