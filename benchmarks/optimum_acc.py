"""The best ACC returns found, by optimising the whole 600-step acceleration sequence.

For a known lead start the plant is deterministic, so the best sequence bounds every policy
(the affine ego response and the exact return: ``acc_problem``). The reward
r = −(0.1·e² + u²) + M, e = v_ref − v_ego, is not smooth: the bonus M = 1[e² ≤ 0.25] is a
step, and v_ref switches between v_set (speed control) and min(v_lead, v_set) (spacing control,
when d_rel < d_safe). Two stages, per lead start:

1. Both steps replaced by sigmoids of width τ, annealed from wide to sharp with L-BFGS-B
   (bounds −3 ≤ u ≤ 2) from the PI controller with two gains and hops around the best; then,
   for the mode sequence and bonus steps found, the exact convex QP (``polish``, SLSQP).
2. A search over mode/bonus structures, one QP each (``acc_structure``), seeded with a grid
   of single switches and with stage 1's result.

The better sequence is polished again and re-simulated with
``rlcourse/AdaptiveCruiseControl-v0``; that return is reported and stored in
``results/optimum.json``, one start at a time (a stored sequence is only ever replaced by a
better one, so runs over different ``--starts`` can go side by side).

Run: ``python -m benchmarks.optimum_acc`` (2–15 CPU min per start here).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import gymnasium as gym
import numpy as np
from scipy.optimize import minimize

from benchmarks import acc_structure
from benchmarks.acc_problem import (
    A_MAX,
    A_MIN,
    D_DEFAULT,
    HORIZON,
    SCHEDULE,
    T_GAP,
    V_SET,
    AccProblem,
)
from benchmarks.common import ACC_STARTS, OPTIMUM_FILE, SequencePolicy, update_optimum_file
from rlcourse.baselines import AccPIController
from rlcourse.training import simulate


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


def polish(
    problem: AccProblem,
    u: np.ndarray,
    widen: float = 0.0,
    margin_e: float = 1e-4,
    float32: bool = False,
    margin_d: float = 1e-6,
) -> tuple[np.ndarray, float]:
    """Fix the mode of every step and the steps that earn the bonus (plus those within
    ``widen`` m/s of earning it), and solve the remaining convex quadratic programme exactly
    (SLSQP): maximise Σ −(0.1·e² + u²) subject to |e_k| ≤ 0.5 on the bonus steps, the same mode
    at every step (a linear inequality in u), and −3 ≤ u ≤ 2. Returns the better of the input
    and the result, scored exactly; with ``float32``, scored as the env will play them (float32
    actions; a step that ends within ~1e-5 m/s of the band's edge can fall out of it)."""
    u = np.clip(u, A_MIN, A_MAX)
    score = (lambda z: problem.exact_return(_as_float32(z))) if float32 else problem.exact_return
    before = score(u)
    spacing, e = problem.errors(u)
    ref = np.where(spacing, np.minimum(problem.v_lead, V_SET), V_SET)  # v_ref, mode fixed
    bonus = np.nonzero(np.abs(e) <= 0.5 + widen)[0]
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
    after = score(result.x)
    return (result.x, after) if after > before else (u, before)


def _as_float32(u: np.ndarray) -> np.ndarray:
    return np.asarray(u, dtype=np.float32).astype(np.float64)


def float32_safe(problem: AccProblem, u: np.ndarray) -> tuple[np.ndarray, float]:
    """The last polish: bonus steps kept 1e-3 m/s inside the band and the gap 1e-3 m off the
    mode boundary (float32 rounding of the actions moves the ego car by ~1e-5 m over an
    episode, enough to flip a step that sits on the boundary), scored with float32 actions."""
    for widen in (0.0, 0.2, 0.0):
        u, value = polish(problem, u, widen, margin_e=1e-3, float32=True, margin_d=1e-3)
    return u, value


def pi_sequence(x0_lead: float, kp: float) -> np.ndarray:
    """The action sequence of the PI controller with gain ``kp`` from this start."""
    env = gym.make("rlcourse/AdaptiveCruiseControl-v0")
    trajectory = simulate(AccPIController(kp=kp), env, options={"x0_lead": x0_lead})
    u = np.zeros(HORIZON)
    u[: len(trajectory.actions)] = np.ravel(trajectory.actions)
    return u


def _improve(problem: AccProblem, u0: np.ndarray, schedule: tuple) -> tuple[np.ndarray, float]:
    """Anneal from ``u0`` through ``schedule``, then polish the mode/bonus QP three times."""
    u, value = anneal(problem, u0, schedule=schedule)
    for widen in (0.0, 0.2, 0.0):
        u, value = polish(problem, u, widen)
    return u, value


def optimise_start(
    x0_lead: float,
    gains: tuple[float, ...] = (0.45, 1.0),
    hops: int = 2,
    seed: int = 0,
    structures: bool = True,
    k1_step: int = 20,
) -> dict:
    """Best sequence for one lead start, re-simulated with the env.

    Stage 1 anneals from the PI controller's sequence with each gain, then makes ``hops``
    restarts from the best plus smooth noise (2 s moving average, σ = 0.2 m/s²) annealed from a
    middle width. Stage 2 (``structures``) searches over mode/bonus structures with one QP each
    (``acc_structure.search``). The better of the two is polished once more.
    """
    rng = np.random.default_rng(seed)
    problem = AccProblem.build(x0_lead)
    best_u, best, structure = None, -math.inf, None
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
    if structures:
        u, value, found = acc_structure.search(problem, seeds=(best_u,), k1_step=k1_step)
        if value > best:
            best_u, best, structure = u, value, found
    for widen in (0.0, 0.2, 0.0, 0.5, 0.0):
        best_u, best = polish(problem, best_u, widen)
    best_u, best = float32_safe(problem, best_u)
    result = _resimulated(x0_lead, best_u, best)
    result["structure"] = None if structure is None else structure.to_json()
    return result


def refine_start(
    x0_lead: float,
    u: np.ndarray,
    structure: acc_structure.Structure | None = None,
    widths: tuple[float, ...] = (0.3, 0.0, 0.6, 0.0, 0.1, 0.0),
) -> dict:
    """More polishing rounds from a stored sequence (or from its structure's QP, if better),
    widening the bonus set in turn."""
    problem = AccProblem.build(x0_lead)
    u = np.clip(np.asarray(u, dtype=np.float64), A_MIN, A_MAX)
    value = problem.exact_return(u)
    if structure is not None:  # the structure it was planned with, before float32 rounding
        planned, planned_value = acc_structure.StructureQP(problem).solve(structure)
        if planned is not None and planned_value > value:
            u, value = planned, planned_value
    for widen in widths:
        u, value = polish(problem, u, widen)
    u, value = float32_safe(problem, u)
    return _resimulated(x0_lead, u, value)


def _resimulated(x0_lead: float, u: np.ndarray, value: float) -> dict:
    """Play sequence ``u`` in the env from this start; its return is the one reported."""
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
        "--no-structures", action="store_true", help="stage 1 only (no structure search)"
    )
    parser.add_argument(
        "--k1-step", type=int, default=20, help="grid step of the first spacing step (stage 2)"
    )
    parser.add_argument(
        "--refine",
        action="store_true",
        help="start from the sequences stored in results/optimum.json and polish them further",
    )
    args = parser.parse_args(argv)
    command = "python -m benchmarks.optimum_acc" + (" --refine" if args.refine else "")
    if args.k1_step != 20:
        command += f" --k1-step {args.k1_step}"
    for x0 in args.starts:
        clock = time.process_time()
        stored = _stored_starts().get(x0)
        if args.refine and stored is not None:
            planned = stored.get("structure")
            structure = None if planned is None else acc_structure.Structure.from_json(planned)
            result = refine_start(x0, np.array(stored["actions"]), structure)
            result["structure"] = planned
        else:
            result = optimise_start(
                x0, hops=args.hops, structures=not args.no_structures, k1_step=args.k1_step
            )
        cpu = time.process_time() - clock
        result["cpu_seconds"], result["command"] = cpu, command
        found = result["return"]
        if stored is not None and stored["return"] >= found:  # never replace a better one
            result = dict(stored)
        pi = simulate(
            AccPIController(),
            gym.make("rlcourse/AdaptiveCruiseControl-v0"),
            options={"x0_lead": x0},
        ).total_reward
        result["pi_return"] = pi
        mean = _store_start(result)
        print(
            f"  x0_lead {x0:5.0f} m: found {found:8.2f} in {cpu:.0f} CPU s; "
            f"best stored {result['return']:.2f}; PI {pi:.1f}; mean of the stored starts "
            f"{mean:.2f}",
            flush=True,
        )
    return 0


def _stored_starts() -> dict[float, dict]:
    if not OPTIMUM_FILE.exists():
        return {}
    acc = json.loads(OPTIMUM_FILE.read_text()).get("acc", {})
    return {r["x0_lead"]: r for r in acc.get("starts", [])}


def _store_start(result: dict) -> float:
    """Put one start's result into results/optimum.json (read again just before, so runs on
    different starts can go side by side); return the mean over the stored starts."""
    starts = _stored_starts()
    starts[result["x0_lead"]] = result
    ordered = [starts[x0] for x0 in sorted(starts)]
    mean = float(np.mean([r["return"] for r in ordered]))
    update_optimum_file("acc", {"mean": mean, "starts": ordered})
    return mean


if __name__ == "__main__":
    raise SystemExit(main())
