"""The pendulum of lecture 4.6: dynamics (eq. 4.11), reward (eq. 4.12), discrete torques.

θ = 0 is upright and θ = π hangs down. These pure functions are the exercises of notebook 04
and the ones the environment uses.
"""

from __future__ import annotations

import math

__all__ = ["angle_wrap", "pendulum_acceleration", "pendulum_reward", "torque_from_index"]

DISCRETE_TORQUES: tuple[float, ...] = (-2.0, 0.0, 2.0)


def angle_wrap(theta: float) -> float:
    """Wrap an angle to [−π, π): ((θ + π) mod 2π) − π."""
    return (theta + math.pi) % (2.0 * math.pi) - math.pi


def pendulum_acceleration(
    theta: float,
    theta_dot: float,
    torque: float,
    m: float = 1.0,
    l: float = 1.0,
    c: float = 0.0,
    inertia: float = 0.0,
    g: float = 9.81,
) -> float:
    """Eq. 4.11, (I + m·l²)·θ̈ + c·θ̇ − m·g·l·sin θ = τ, solved for θ̈.

    The lecture prints the inertia I as "l"; the MATLAB model has I = 0 (a point mass).
    Units: rad, rad/s, N·m, kg, m, N·m·s/rad, kg·m², m/s². Returns θ̈ in rad/s².
    """
    return (torque - c * theta_dot + m * g * l * math.sin(theta)) / (inertia + m * l**2)


def pendulum_reward(theta: float, theta_dot: float, u_prev: float) -> float:
    """Eq. 4.12: r_t = −(θ_t² + 0.1·θ̇_t² + 0.001·u_{t−1}²), with θ_t wrapped to [−π, π] first.

    ``u_prev`` is the (saturated) torque held during the step that just ended.
    """
    # without wrapping, 2π (upright again) would look like the worst angle
    theta = angle_wrap(theta)
    return -(theta**2 + 0.1 * theta_dot**2 + 0.001 * u_prev**2)


def torque_from_index(index: int, torques: tuple[float, ...] = DISCRETE_TORQUES) -> float:
    """The torque (N·m) of discrete action ``index``: 0 → −2, 1 → 0, 2 → +2 by default."""
    if not 0 <= int(index) < len(torques):
        raise ValueError(f"action index {index} is out of range: expected 0..{len(torques) - 1}")
    return float(torques[int(index)])
