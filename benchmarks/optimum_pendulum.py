"""The best swing-up return, by optimising the whole 400-step action sequence.

The plant is deterministic from the hanging start, so the best action sequence bounds the
return of every policy. The sequence is optimised with L-BFGS-B (box bounds |u| ≤ 2) on the
exact discrete plant of ``PendulumSwingUpEnv`` (θ̈ = 9.81·sin θ + u, the torque held for
0.05 s, classic RK4 substeps: the env's own integrator, operation for operation) with
gradients from a hand-written adjoint (backpropagation through the RK4 steps).

Why a feedback term: upright is unstable (eigenvalue √9.81 ≈ 3.1 /s), so a pure open-loop
sequence that balances for 14 s amplifies any rounding difference by e^(3.1·14) ≈ 10^19.
The optimised quantity is therefore

    u_t = clip(v_t − g(θ_t)·K·[θ_t, θ̇_t], −2, 2),   g(θ) = σ((0.2 − |θ|)/0.05),

an open-loop sequence v plus the LQR feedback near upright (the gate angle θ_g = 0.2 rad is
varied in a continuation stage). Along the optimised trajectory this *is* one action
sequence (the plant is deterministic); the feedback only keeps the optimisation well
conditioned. The result is re-simulated with ``rlcourse/PendulumSwingUp-v0`` and that return
is reported; replaying the recorded torques open loop in the env gives the same return.

Initial guesses: the energy-shaping + LQR controller with several energy gains (slow pumping,
k_E ≈ 0.2, leads to the best basin). Run: ``python -m benchmarks.optimum_pendulum``.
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
from benchmarks.common import OPTIMUM_FILE, SequencePolicy, update_optimum_file
from rlcourse.baselines import EnergyLQRController, pendulum_lqr_gain
from rlcourse.training import simulate

# The plant exactly as the env integrates it (read from the env, so the two stay in step).
_ENV = gym.make("rlcourse/PendulumSwingUp-v0").unwrapped
G = _ENV.params.g  # θ̈ = G·sin θ + u: eq. 4.11 with m = l = 1, c = I = 0 (MATLAB's plant)
if (_ENV.params.m, _ENV.params.l, _ENV.params.c, _ENV.params.inertia) != (1.0, 1.0, 0.0, 0.0):
    raise RuntimeError(f"the adjoint below assumes m = l = 1, c = I = 0, not {_ENV.params}")
DT, SUBSTEPS, HORIZON = _ENV.dt, _ENV.substeps, 400
U_MAX = _ENV.max_torque
# Where the LQR feedback fades in (rad). Wider gates saturate the torque during the catch and
# leave the optimiser no freedom there; 0.2 rad scored best of 0.05, 0.1, 0.2, 0.3, 0.5.
GATE_ANGLE, GATE_WIDTH = 0.2, 0.05
K = pendulum_lqr_gain()  # ≈ [42.9, 13.6]


def _wrap(theta: float) -> float:
    return (theta + math.pi) % (2.0 * math.pi) - math.pi


def _gate(theta_w: float, angle: float = GATE_ANGLE) -> tuple[float, float]:
    """g(θ) = σ((θ_g − |θ|)/w) and dg/dθ (θ already wrapped): 1 near upright, 0 away."""
    z = (angle - abs(theta_w)) / GATE_WIDTH
    g = 1.0 / (1.0 + math.exp(-z)) if z > -50 else 0.0
    return g, -g * (1.0 - g) / GATE_WIDTH * math.copysign(1.0, theta_w)


def _control(
    v: float, theta: float, omega: float, angle: float = GATE_ANGLE
) -> tuple[float, float, float, float]:
    """u = clip(v − g·K·x) and its partial derivatives ∂u/∂v, ∂u/∂θ, ∂u/∂θ̇."""
    theta_w = _wrap(theta)
    g, dg = _gate(theta_w, angle)
    feedback = -(K[0] * theta_w + K[1] * omega)  # LQR: −K·x
    u = v + g * feedback
    if abs(u) > U_MAX:
        return math.copysign(U_MAX, u), 0.0, 0.0, 0.0  # saturated: no gradient through u
    return u, 1.0, dg * feedback - g * K[0], -g * K[1]


def _step(theta: float, omega: float, u: float) -> tuple[float, float, np.ndarray]:
    """One env step (4 RK4 substeps, torque held) and its Jacobian ∂(θ', θ̇')/∂(θ, θ̇, u)."""
    h = DT / SUBSTEPS
    # tangents: columns are the derivatives with respect to (θ0, θ̇0, u)
    dth = np.array([1.0, 0.0, 0.0])
    dw = np.array([0.0, 1.0, 0.0])
    du = np.array([0.0, 0.0, 1.0])
    for _ in range(SUBSTEPS):
        # the env's RK4 stages, k_i = (θ̇_i, θ̈_i), θ̈ = G·sin θ + u
        a1 = G * math.sin(theta) + u
        da1 = G * math.cos(theta) * dth + du
        w2 = omega + 0.5 * h * a1
        dw2 = dw + 0.5 * h * da1
        th2 = theta + 0.5 * h * omega
        a2 = G * math.sin(th2) + u
        da2 = G * math.cos(th2) * (dth + 0.5 * h * dw) + du
        w3 = omega + 0.5 * h * a2
        dw3 = dw + 0.5 * h * da2
        th3 = theta + 0.5 * h * w2
        a3 = G * math.sin(th3) + u
        da3 = G * math.cos(th3) * (dth + 0.5 * h * dw2) + du
        w4 = omega + h * a3
        dw4 = dw + h * da3
        th4 = theta + h * w3
        a4 = G * math.sin(th4) + u
        da4 = G * math.cos(th4) * (dth + h * dw3) + du
        theta += h / 6.0 * (omega + 2.0 * w2 + 2.0 * w3 + w4)
        dth = dth + h / 6.0 * (dw + 2.0 * dw2 + 2.0 * dw3 + dw4)
        omega += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        dw = dw + h / 6.0 * (da1 + 2.0 * da2 + 2.0 * da3 + da4)
    return theta, omega, np.stack([dth, dw])


def episode_return(
    v: np.ndarray, with_gradient: bool = True, angle: float = GATE_ANGLE, gamma: float = 1.0
) -> tuple[float, np.ndarray]:
    """Return Σ_t γ^t·r_t of the sequence ``v`` (shape (400,)) from hanging, and its gradient
    d/dv. γ = 1 (the default) is the episode return every agent is judged by; γ < 1 is what a
    learner with that discount factor maximises."""
    theta, omega = math.pi, 0.0
    total = 0.0
    saved = []
    for t in range(len(v)):
        u, du_dv, du_dth, du_dw = _control(float(v[t]), theta, omega, angle)
        theta, omega, jac = _step(theta, omega, u)
        theta_w = _wrap(theta)
        total -= gamma**t * (theta_w**2 + 0.1 * omega**2 + 0.001 * u**2)  # eq. 4.12, new state
        if with_gradient:
            saved.append((u, du_dv, du_dth, du_dw, theta_w, omega, jac))
    grad = np.zeros(len(v))
    if not with_gradient:
        return total, grad
    mu = np.zeros(2)  # d(rewards from step t on)/d(state at step t+1 start)
    for t in range(len(v) - 1, -1, -1):
        u, du_dv, du_dth, du_dw, theta_w, omega, jac = saved[t]
        weight = gamma**t
        c = mu + weight * np.array([-2.0 * theta_w, -0.2 * omega])  # ∂r_t/∂s_{t+1} + future
        d_u = float(c @ jac[:, 2]) - weight * 0.002 * u  # total derivative with respect to u_t
        grad[t] = d_u * du_dv
        mu = c @ jac[:, :2] + d_u * np.array([du_dth, du_dw])
    return total, grad


class GatedSequencePolicy:
    """The optimised sequence as a policy: u_t = clip(v_t − g(θ)·K·x), t counted by ``act``."""

    def __init__(self, v: np.ndarray, angle: float = GATE_ANGLE) -> None:
        self.v = np.asarray(v, dtype=np.float64)
        self.angle = angle
        self.t = 0

    def begin_episode(self) -> None:
        self.t = 0

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        theta = math.atan2(float(obs[0]), float(obs[1]))
        t = min(self.t, len(self.v) - 1)
        u, *_ = _control(float(self.v[t]), theta, float(obs[2]), self.angle)
        self.t += 1
        return np.array([u], dtype=np.float32)


def controller_guess(energy_gain: float) -> np.ndarray:
    """v that reproduces the energy + LQR controller's trajectory (feedback removed)."""
    env = gym.make("rlcourse/PendulumSwingUp-v0")
    controller = EnergyLQRController(energy_gain=energy_gain)
    obs, _ = env.reset(seed=0)
    v = np.zeros(HORIZON)
    for t in range(HORIZON):
        u = float(controller.act(obs)[0])
        theta = math.atan2(float(obs[0]), float(obs[1]))
        g, _ = _gate(_wrap(theta))
        v[t] = np.clip(u + g * (K[0] * _wrap(theta) + K[1] * float(obs[2])), -U_MAX, U_MAX)
        obs, *_ = env.step(np.array([u], dtype=np.float32))
    return v


@dataclass
class PendulumOptimum:
    """The best sequence found and how it was found."""

    return_model: float
    """Return on the optimiser's model of the plant."""
    return_env: float
    """Return of the same policy re-simulated with ``rlcourse/PendulumSwingUp-v0``."""
    actions: list[float]
    upright_time: float
    """Time (s) after which |θ| stays below 0.1 rad."""
    max_speed: float
    gate_angle: float
    seconds: float
    log: list[dict]


def _lbfgs(
    v0: np.ndarray, maxiter: int, angle: float = GATE_ANGLE, gamma: float = 1.0
) -> tuple[np.ndarray, float, int]:
    """Maximise the (γ-discounted) return from ``v0`` with L-BFGS-B inside the torque bounds."""
    result = minimize(
        lambda v: tuple(-x for x in episode_return(v, True, angle, gamma)),
        v0,
        jac=True,
        method="L-BFGS-B",
        bounds=[(-U_MAX, U_MAX)] * len(v0),
        options={"maxiter": maxiter},
    )
    return result.x, -float(result.fun), int(result.nit)


def regate(v: np.ndarray, angle: float, new_angle: float) -> np.ndarray:
    """The v that gives the same torques as ``v`` when the gate opens at ``new_angle``."""
    theta, omega = math.pi, 0.0
    out = np.zeros(len(v))
    for t in range(len(v)):
        u, *_ = _control(float(v[t]), theta, omega, angle)
        g_new, _ = _gate(_wrap(theta), new_angle)
        out[t] = np.clip(u + g_new * (K[0] * _wrap(theta) + K[1] * omega), -U_MAX, U_MAX)
        theta, omega, _ = _step(theta, omega, u)
    return out


def optimise(
    gains: tuple[float, ...] = (0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.7, 1.0, 2.0, 5.0),
    hops: int = 0,
    angles: tuple[float, ...] = (0.15, 0.25, 0.1, 0.3, 0.2),
    hop_size: float = 0.08,
    maxiter: int = 400,
    seed: int = 0,
    gamma: float = 1.0,
) -> PendulumOptimum:
    """Multi-start L-BFGS-B, then basin hopping from the best; re-simulate it with the env.

    Starts: the energy + LQR controller with each energy gain in ``gains``. Continuation: the
    best trajectory re-expressed for each feedback gate angle in ``angles`` and re-optimised
    (moving the gate moves the optimiser's freedom during the catch). Hops: the best
    sequence plus smooth noise (a 1 s moving average of N(0, 1), scaled by ``hop_size``),
    re-optimised and kept if it is better.
    """
    rng = np.random.default_rng(seed)
    start_time = time.perf_counter()
    log: list[dict] = []
    best_v, best_value = None, -math.inf
    for gain in gains:
        v0 = controller_guess(gain)
        v, value, nit = _lbfgs(v0, maxiter, GATE_ANGLE, gamma)
        log.append({"start": f"energy gain {gain}", "optimised": value, "iterations": nit})
        print(f"  start: energy gain {gain:4}: {value:.2f} ({nit} iterations)", flush=True)
        if value > best_value:
            best_v, best_value = v, value
    angle = GATE_ANGLE
    for new_angle in angles:  # continuation: the same trajectory, the feedback gate moved
        v, value, nit = _lbfgs(regate(best_v, angle, new_angle), maxiter, new_angle, gamma)
        log.append({"start": f"gate {new_angle}", "optimised": value, "iterations": nit})
        print(f"  gate {new_angle} rad: {value:.2f} (best {max(value, best_value):.2f})")
        if value > best_value:
            best_v, best_value, angle = v, value, new_angle
    window = int(round(1.0 / DT))
    for hop in range(hops):
        noise = np.convolve(rng.standard_normal(HORIZON + window), np.ones(window) / window**0.5)
        v0 = np.clip(best_v + hop_size * noise[window : window + HORIZON], -U_MAX, U_MAX)
        v, value, nit = _lbfgs(v0, maxiter, angle, gamma)
        log.append({"start": f"hop {hop}", "optimised": value, "iterations": nit})
        print(f"  hop {hop:2}: {value:.2f} (best {max(value, best_value):.2f})", flush=True)
        if value > best_value:
            best_v, best_value = v, value

    env = gym.make("rlcourse/PendulumSwingUp-v0")
    trajectory = simulate(GatedSequencePolicy(best_v, angle), env, seed=0)
    thetas = np.array([info["theta"] for info in trajectory.infos])
    speeds = np.array([info["theta_dot"] for info in trajectory.infos])
    away = np.nonzero(np.abs(thetas) >= 0.1)[0]
    return PendulumOptimum(
        return_model=best_value,
        return_env=trajectory.total_reward,
        actions=[float(a) for a in np.ravel(trajectory.actions)],
        upright_time=float(DT * away[-1]) if len(away) else 0.0,
        max_speed=float(np.max(np.abs(speeds))),
        gate_angle=angle,
        seconds=time.perf_counter() - start_time,
        log=log,
    )


def _discounted(rewards: np.ndarray, gamma: float) -> float:
    return float(np.sum(gamma ** np.arange(len(rewards)) * np.asarray(rewards)))


def discounted_comparison(gamma: float, result: PendulumOptimum) -> dict:
    """What a learner with discount γ sees: the best sequence found for Σγ^t·r_t beside the
    stored optimum (its torques replayed in the env), each scored discounted and undiscounted.
    How far apart the two are under γ says how precisely a critic must rank them."""
    env = gym.make("rlcourse/PendulumSwingUp-v0")
    stored = json.loads(OPTIMUM_FILE.read_text())["pendulum"]
    replay = simulate(SequencePolicy(stored["actions"]), env, seed=0)
    found = simulate(SequencePolicy(result.actions), env, seed=0)
    return {
        "gamma": gamma,
        "found_discounted": _discounted(found.rewards, gamma),
        "found_return": found.total_reward,
        "optimum_discounted": _discounted(replay.rewards, gamma),
        "optimum_return": replay.total_reward,
        "seconds": result.seconds,
        "command": f"python -m benchmarks.optimum_pendulum --gamma {gamma}",
        "actions": result.actions,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Swing-up optimum by trajectory optimisation")
    parser.add_argument("--hops", type=int, default=0, help="basin-hopping rounds")
    parser.add_argument(
        "--gains", type=float, nargs="+", default=None, help="energy gains of the starts"
    )
    parser.add_argument(
        "--gamma",
        type=float,
        default=1.0,
        help="optimise Σγ^t·r_t instead (a learner's objective) and compare it with the stored "
        "optimum under that γ; stored in pendulum_discounted under the value of γ",
    )
    args = parser.parse_args(argv)
    gains = {"gains": tuple(args.gains)} if args.gains else {}
    result = optimise(hops=args.hops, gamma=args.gamma, **gains)
    if args.gamma < 1.0:
        entry = discounted_comparison(args.gamma, result)
        stored = json.loads(OPTIMUM_FILE.read_text()).get("pendulum_discounted", {})
        update_optimum_file("pendulum_discounted", {**stored, str(args.gamma): entry})
        print(
            f"γ = {args.gamma}: best sequence found scores {entry['found_discounted']:.2f} "
            f"discounted, {entry['found_return']:.2f} undiscounted; the stored optimum scores "
            f"{entry['optimum_discounted']:.2f} discounted ({entry['optimum_return']:.2f})"
        )
        return 0
    classical = simulate(EnergyLQRController(), gym.make("rlcourse/PendulumSwingUp-v0"))
    entry = {
        "return": result.return_env,
        "return_model": result.return_model,
        "upright_time_s": result.upright_time,
        "max_speed": result.max_speed,
        "gate_angle": result.gate_angle,
        "classical_return": classical.total_reward,
        "seconds": result.seconds,
        "command": "python -m benchmarks.optimum_pendulum" + (" " + " ".join(argv or [])),
        "actions": result.actions,
        "log": result.log,
    }
    stored = json.loads(OPTIMUM_FILE.read_text()).get("pendulum") if OPTIMUM_FILE.exists() else None
    if stored is not None and stored["return"] >= result.return_env:
        print(f"kept the stored optimum {stored['return']:.2f} (this run: {result.return_env:.2f})")
    else:
        update_optimum_file("pendulum", entry)
    print(
        f"swing-up optimum: {result.return_env:.2f} in the env ({result.return_model:.2f} on the "
        f"model), upright within 0.1 rad after {result.upright_time:.2f} s, max |θ̇| "
        f"{result.max_speed:.2f} rad/s; energy + LQR: {classical.total_reward:.2f}; "
        f"{result.seconds:.0f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
