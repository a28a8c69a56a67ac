"""The best ACC returns found, by optimising the whole 600-step acceleration sequence.

For a known lead start the plant is deterministic, so the best sequence bounds every policy.
The ego car is linear (the env's own ZOH matrices), so its velocity and position after step k
are affine in the whole sequence: v = v_free + M_v·u, x = x_free + M_x·u (lower-triangular
600 × 600). The reward r = −(0.1·e² + u²) + M, e = v_ref − v_ego, is not smooth: the bonus
M = 1[e² ≤ 0.25] is a step, and v_ref switches between v_set (speed control) and
min(v_lead, v_set) (spacing control, when d_rel < d_safe). Both steps are replaced by
sigmoids of width τ, annealed from wide to sharp with L-BFGS-B (bounds −3 ≤ u ≤ 2) at each
width, from several starts (the PI controller with several gains, and hops around the best).
Each candidate is scored exactly (true steps, termination included) and the best is
re-simulated with ``rlcourse/AdaptiveCruiseControl-v0``; that return is reported.

Run: ``python -m benchmarks.optimum_acc``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from scipy.optimize import minimize

import rlcourse  # noqa: F401  (registers the environments)
from benchmarks.common import ACC_STARTS, OPTIMUM_FILE, update_optimum_file
from rlcourse.baselines import AccPIController
from rlcourse.envs.acc import discrete_car
from rlcourse.training import simulate

HORIZON = 600
_ENV = gym.make("rlcourse/AdaptiveCruiseControl-v0").unwrapped
TS, A_MIN, A_MAX = _ENV.ts, _ENV.min_accel, _ENV.max_accel
T_GAP, D_DEFAULT, V_SET = _ENV.t_gap, _ENV.d_default, _ENV.v_set
BONUS_E2 = 0.25  # M = 1 when e² ≤ 0.25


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
        car = discrete_car(TS, _ENV.lag)
        ad, bd = np.asarray(car.A), np.asarray(car.B).reshape(3)
        # impulse responses h_m = A_d^m·B_d, and the free responses A_d^k·s0
        h = np.zeros((horizon, 3))
        h[0] = bd
        for m in range(1, horizon):
            h[m] = ad @ h[m - 1]
        ego = np.array([_ENV.x0_ego, _ENV.v0_ego, _ENV.v0_ego])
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

    def states(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.v_free + self.m_v @ u, self.x_free + self.m_x @ u

    def exact_return(self, u: np.ndarray) -> float:
        """The env's return for sequence ``u`` (clipped), with its termination rule."""
        u = np.clip(u, A_MIN, A_MAX)
        v, x = self.states(u)
        d_rel, d_safe = self.x_lead - x, T_GAP * v + D_DEFAULT
        v_ref = np.where(d_rel < d_safe, np.minimum(self.v_lead, V_SET), V_SET)
        e = v_ref - v
        r = -(0.1 * e**2 + u**2) + (e**2 <= BONUS_E2)
        done = np.nonzero((v < 0) | (d_rel < 0))[0]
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


# widths (τ_b in (m/s)², τ_d in m), from wide to sharp
SCHEDULE: tuple[tuple[float, float], ...] = (
    (0.3, 2.0),
    (0.1, 1.0),
    (0.03, 0.3),
    (0.01, 0.1),
    (0.003, 0.03),
    (0.001, 0.01),
)


def anneal(
    problem: AccProblem,
    u0: np.ndarray,
    maxiter: int = 150,
    schedule: tuple[tuple[float, float], ...] = SCHEDULE,
) -> tuple[np.ndarray, float]:
    """Follow the smoothing ``schedule`` from ``u0``; return the best exact sequence met."""
    u = np.clip(u0, A_MIN, A_MAX)
    best_u, best = u, problem.exact_return(u)
    for tau_b, tau_d in schedule:
        result = minimize(
            lambda z, tb=tau_b, td=tau_d: tuple(-q for q in problem.smooth_return(z, tb, td)),
            u,
            jac=True,
            method="L-BFGS-B",
            bounds=[(A_MIN, A_MAX)] * len(u),
            options={"maxiter": maxiter},
        )
        u = result.x
        value = problem.exact_return(u)
        if value > best:
            best_u, best = u, value
    return best_u, best


def polish(problem: AccProblem, u: np.ndarray, widen: float = 0.0) -> tuple[np.ndarray, float]:
    """Fix the mode of every step and the steps that earn the bonus (plus those within
    ``widen`` m/s of earning it), and solve the remaining convex quadratic programme exactly
    (SLSQP): maximise Σ −(0.1·e² + u²) subject to |e_k| ≤ 0.5 on the bonus steps, the same mode
    at every step (a linear inequality in u), and −3 ≤ u ≤ 2. Returns the better of the input
    and the result, scored exactly."""
    u = np.clip(u, A_MIN, A_MAX)
    before = problem.exact_return(u)
    v, x = problem.states(u)
    d_rel, d_safe = problem.x_lead - x, T_GAP * v + D_DEFAULT
    spacing = d_rel < d_safe
    ref = np.where(spacing, np.minimum(problem.v_lead, V_SET), V_SET)  # v_ref, mode fixed
    e = ref - v
    bonus = np.nonzero(np.abs(e) <= 0.5 + widen)[0]
    margin_e, margin_d = 1e-4, 1e-6
    # e = ref − v_free − M_v·u; the gap d_safe − d_rel = T_GAP·v − x_lead + x + D_DEFAULT
    gap_a = T_GAP * problem.m_v + problem.m_x
    gap_b = T_GAP * problem.v_free + problem.x_free - problem.x_lead + D_DEFAULT
    sign = np.where(spacing, 1.0, -1.0)  # spacing: gap > 0; speed: gap ≤ 0
    mv_s, e0_s = problem.m_v[bonus], (ref - problem.v_free)[bonus]
    constraints = [
        {
            "type": "ineq",
            "fun": lambda z: sign * (gap_a @ z + gap_b) - margin_d,
            "jac": lambda z: sign[:, None] * gap_a,
        },
        {
            "type": "ineq",
            "fun": lambda z: 0.5 - margin_e - (e0_s - mv_s @ z),
            "jac": lambda z: mv_s,
        },
        {
            "type": "ineq",
            "fun": lambda z: 0.5 - margin_e + (e0_s - mv_s @ z),
            "jac": lambda z: -mv_s,
        },
    ]
    e0 = ref - problem.v_free

    def cost(z: np.ndarray) -> tuple[float, np.ndarray]:
        err = e0 - problem.m_v @ z
        return float(np.sum(0.1 * err**2 + z**2)), 2.0 * z - 0.2 * problem.m_v.T @ err

    result = minimize(
        cost,
        u,
        jac=True,
        method="SLSQP",
        bounds=[(A_MIN, A_MAX)] * len(u),
        constraints=constraints,
        options={"maxiter": 200, "ftol": 1e-10},
    )
    after = problem.exact_return(result.x)
    return (result.x, after) if after > before else (u, before)


def pi_sequence(x0_lead: float, kp: float) -> np.ndarray:
    """The action sequence of the PI controller with gain ``kp`` from this start."""
    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")
    trajectory = simulate(AccPIController(kp=kp), env, options={"x0_lead": x0_lead})
    u = np.zeros(HORIZON)
    u[: len(trajectory.actions)] = np.ravel(trajectory.actions)
    return u


class SequencePolicy:
    """A fixed action sequence as a policy (the step is counted by ``act``)."""

    def __init__(self, u: np.ndarray) -> None:
        self.u, self.t = np.asarray(u, dtype=np.float64), 0

    def reset(self) -> None:
        self.t = 0

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        a = self.u[min(self.t, len(self.u) - 1)]
        self.t += 1
        return np.array([a], dtype=np.float32)


def _improve(problem: AccProblem, u0: np.ndarray, schedule: tuple) -> tuple[np.ndarray, float]:
    """Anneal from ``u0`` through ``schedule``, then polish the mode/bonus QP three times."""
    u, value = anneal(problem, u0, schedule=schedule)
    for widen in (0.0, 0.2, 0.0):
        u, value = polish(problem, u, widen)
    return u, value


def optimise_start(
    x0_lead: float, gains: tuple[float, ...] = (0.45, 1.0), hops: int = 2, seed: int = 0
) -> dict:
    """Best sequence for one lead start, re-simulated with the env.

    Starts from the PI controller's sequence with each gain; then ``hops`` restarts from the
    best plus smooth noise (2 s moving average, σ = 0.2 m/s²) annealed from a middle width.
    """
    rng = np.random.default_rng(seed)
    problem = AccProblem.build(x0_lead)
    best_u, best = None, -math.inf
    for kp in gains:
        u, value = _improve(problem, pi_sequence(x0_lead, kp), SCHEDULE)
        if value > best:
            best_u, best = u, value
    window = 20
    for _ in range(hops):
        noise = np.convolve(rng.standard_normal(HORIZON + window), np.ones(window) / window**0.5)
        u, value = _improve(problem, best_u + 0.2 * noise[window : window + HORIZON], SCHEDULE[2:])
        if value > best:
            best_u, best = u, value
    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")
    trajectory = simulate(SequencePolicy(best_u), env, options={"x0_lead": x0_lead})
    return {
        "x0_lead": x0_lead,
        "return": trajectory.total_reward,
        "return_model": best,
        "steps": len(trajectory),
        "actions": [float(a) for a in np.ravel(trajectory.actions)],
    }


def refine_start(
    x0_lead: float, u: np.ndarray, widths: tuple[float, ...] = (0.3, 0.0, 0.6, 0.0, 0.1, 0.0)
) -> dict:
    """More polishing rounds from a stored sequence, widening the bonus set in turn."""
    problem = AccProblem.build(x0_lead)
    u = np.clip(np.asarray(u, dtype=np.float64), A_MIN, A_MAX)
    value = problem.exact_return(u)
    for widen in widths:
        u, value = polish(problem, u, widen)
    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")
    trajectory = simulate(SequencePolicy(u), env, options={"x0_lead": x0_lead})
    return {
        "x0_lead": x0_lead,
        "return": trajectory.total_reward,
        "return_model": value,
        "steps": len(trajectory),
        "actions": [float(a) for a in np.ravel(trajectory.actions)],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="ACC optimum by trajectory optimisation")
    parser.add_argument("--hops", type=int, default=2, help="restarts around the best")
    parser.add_argument("--starts", type=float, nargs="+", default=list(ACC_STARTS))
    parser.add_argument(
        "--refine",
        action="store_true",
        help="start from the sequences stored in results/optimum.json and polish them further",
    )
    args = parser.parse_args(argv)
    start = time.perf_counter()
    results = []
    stored = {}
    if OPTIMUM_FILE.exists():  # a new run never replaces a better stored sequence
        acc = json.loads(OPTIMUM_FILE.read_text()).get("acc", {})
        stored = {r["x0_lead"]: r for r in acc.get("starts", [])}
    for x0 in args.starts:
        if args.refine and x0 in stored:
            result = refine_start(x0, np.array(stored[x0]["actions"]))
        else:
            result = optimise_start(x0, hops=args.hops)
        if x0 in stored and stored[x0]["return"] >= result["return"]:
            result = dict(stored[x0])
        pi = simulate(
            AccPIController(),
            gym.make("rlcourse/AdaptiveCruiseControl-v0"),
            options={"x0_lead": x0},
        ).total_reward
        result["pi_return"] = pi
        results.append(result)
        print(
            f"  x0_lead {x0:5.0f} m: {result['return']:8.2f} in the env "
            f"(model {result['return_model']:.2f}); PI {pi:.1f}",
            flush=True,
        )
    mean = float(np.mean([r["return"] for r in results]))
    update_optimum_file(
        "acc",
        {
            "mean": mean,
            "starts": results,
            "seconds": time.perf_counter() - start,
            "command": (
                "python -m benchmarks.optimum_acc && python -m benchmarks.optimum_acc --refine"
                if args.refine
                else "python -m benchmarks.optimum_acc"
            ),
        },
    )
    print(
        f"ACC best found: mean {mean:.2f} over {len(results)} starts "
        f"({time.perf_counter() - start:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
