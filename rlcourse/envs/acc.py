"""Adaptive cruise control (lecture 4.7): MATLAB's ``rlACCMdl`` as a Gymnasium env."""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Any

import control
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rlcourse.envs._validation import scalar_action
from rlcourse.envs.acc_model import (
    D_DEFAULT,
    MATLAB_CAR,
    T_GAP,
    V_SET,
    CarParams,
    acc_is_done,
    acc_reward,
    reference_velocity,
    safe_distance,
)

__all__ = [
    "AdaptiveCruiseControlEnv",
    "car_state_space",
    "discrete_car",
    "CAR_STATES",
    "OBSERVATIONS",
    "SafeDistanceReward",
]

CAR_STATES = ("position", "velocity", "v_command")

OBSERVATIONS: dict[str, int] = {"matlab": 3, "radar": 5}
"""The env's ``observation=`` choices and their sizes: MATLAB's [e, ∫e, v_ego], and the same
with the radar's [d_rel − d_safe, v_lead − v_ego] appended."""


def car_state_space(car: CarParams = MATLAB_CAR) -> control.StateSpace:
    """One car in physical states: position x (m), velocity v (m/s), commanded velocity (m/s).

    MATLAB's car is a → ∫ → 1/(lag·s + 1) → v → ∫ → x. Written with the integrator's output,
    the commanded velocity v_c = v₀ + ∫a, as a state (so the initial conditions are just
    x₀, v₀, v₀):

        ẋ = v,   v̇ = (v_c − v)/lag,   v̇_c = a

    Acceleration command → velocity is G(s) = 1/(s·(lag·s + 1)), ``car_transfer_function``;
    → position is one more 1/s. Outputs are the three states, named as the states.
    """
    lag = car.lag
    a_matrix = [[0.0, 1.0, 0.0], [0.0, -1.0 / lag, 1.0 / lag], [0.0, 0.0, 0.0]]
    b_matrix = [[0.0], [0.0], [1.0]]
    return control.ss(
        a_matrix,
        b_matrix,
        np.eye(3),
        np.zeros((3, 1)),
        states=list(CAR_STATES),
        inputs=["acceleration"],
        outputs=list(CAR_STATES),
        name="car",
    )


@lru_cache(maxsize=8)
def discrete_car(ts: float = 0.1, car: CarParams = MATLAB_CAR) -> control.StateSpace:
    """``car_state_space(car)`` discretised once with a zero-order hold at sample time ``ts``.

    The hold is exact for an input that is constant over each sample (how the agent acts), so
    x_{k+1} = A_d·x_k + B_d·a_k reproduces the continuous car at the sample instants.
    Cached: every env with the same ``ts`` and ``car`` shares one model.
    """
    return car_state_space(car).sample(ts, method="zoh")


class AdaptiveCruiseControlEnv(gym.Env[np.ndarray, np.ndarray]):
    """Follow a lead car: track the set speed, or the lead's speed when the gap is too small.

    ## Description

    Two identical cars on a straight road (MATLAB's ``rlACCMdl``). Each responds to its
    acceleration command through a first-order lag: commanded acceleration → velocity is
    G(s) = 1/(s·(0.5·s + 1)), and position integrates velocity. (The exercise text calls
    G(s) the transfer function "to position"; we follow the MATLAB model, where it ends in
    velocity and a further integrator gives position.) The lead car accelerates with
    a_lead = 0.6·sin(0.2·t) m/s². The agent chooses the ego car's acceleration.

    With d_rel = x_lead − x_ego, d_safe = t_gap·v_ego + D_default (1.4 s, 10 m) and
    v_set = 30 m/s, the reference speed is v_ref = min(v_lead, v_set) when d_rel < d_safe
    (spacing control) and v_set otherwise (speed control); e = v_ref − v_ego.

    ## Action Space

    ``Box(-3, 2, (1,), float32)``: the ego car's acceleration command (m/s²), held for the
    step. Out-of-range values are clipped to [−3, 2]; NaN, inf or a wrongly shaped action
    raises ``ValueError``. A plain float is accepted too.

    | Num | Action                    | Min  | Max |
    |-----|---------------------------|------|-----|
    | 0   | ego acceleration a (m/s²) | -3.0 | 2.0 |

    ## Observation Space

    Chosen with ``observation=``. ``"matlab"`` (the default) is ``Box(-inf, inf, (3,),
    float32)``, in the order of the MATLAB example's text (the Simulink model's Mux feeds
    ``[∫e, e, v_ego]``); ``"radar"`` is ``Box(-inf, inf, (5,), float32)``, the same three
    entries followed by the two an ACC radar measures:

    | Num | Observation                                   | Min  | Max | In    |
    |-----|-----------------------------------------------|------|-----|-------|
    | 0   | velocity error e = v_ref − v_ego (m/s)        | -inf | inf | both  |
    | 1   | its integral ∫e (m)                           | -inf | inf | both  |
    | 2   | ego velocity v_ego (m/s)                      | -inf | inf | both  |
    | 3   | gap over the safe distance d_rel − d_safe (m) | -inf | inf | radar |
    | 4   | closing speed v_lead − v_ego (m/s)            | -inf | inf | radar |

    ∫e is a forward-Euler discrete integrator (initial value 0): ∫e_{k+1} = ∫e_k + Ts·e_k.
    d_rel − d_safe < 0 exactly when the reference is in spacing control; v_lead − v_ego < 0
    when the ego car closes in on the lead.

    Why "radar": in speed control e = v_set − v_ego does not depend on the gap, so MATLAB's
    observation cannot tell a lead car 38 m ahead (x0_lead = 48 m) from one 90 m ahead
    (x0_lead = 100 m) until the mode switches; a policy cannot plan when to stop accelerating.
    The radar entries say how far the gap is above the safe distance (m) and how fast the gap
    changes (m/s): d(d_rel)/dt = v_lead − v_ego.

    ## Rewards

    From the state after the step and the clipped acceleration just applied (MATLAB's
    u_{t−1}): r = −(0.1·e'² + a²) + M, with M = 1 when e'² ≤ 0.25, else 0 (``acc_reward``;
    the lecture's "≥" is a typo). At most +1 per step.

    ## Starting State

    Ego at x = 10 m, v = 20 m/s; lead at v = 25 m/s and x0_lead = 40 + U{1, …, 60} m, drawn
    from ``self.np_random`` (MATLAB's ``localResetFcn``), so 31–90 m ahead.
    ``reset(options={"x0_lead": 80.0})`` fixes it (80 m is MATLAB's demonstration). Both
    cars start in steady motion (commanded velocity = velocity), ∫e = 0, t = 0.

    ## Episode End

    Terminated when the ego car goes backwards (v_ego < 0) or reaches the lead (d_rel < 0),
    ``acc_is_done``. Truncated after 600 steps (60 s) by the ``TimeLimit`` set at registration.

    ## Transition Dynamics

    Each car is ``car_state_space()`` in states (position, velocity, commanded velocity),
    discretised once with a zero-order hold at Ts = 0.1 s (``discrete_car``) and stepped as
    x_{k+1} = A_d·x_k + B_d·a_k with the cached matrices. The lead's acceleration is sampled
    at the start of the step and held (zero-order hold), like the ego's command.
    ``env.unwrapped.model`` is the discretised car (a ``control.StateSpace``, dt = Ts).

    ## Arguments

    - ``ts`` (s, 0.1): sample time; ``car``: the cars' ``CarParams`` (``MATLAB_CAR``: lag 0.5 s).
    - ``v_set`` (m/s, 30), ``t_gap`` (s, 1.4), ``d_default`` (m, 10).
    - ``x0_ego`` (m, 10), ``v0_ego`` (m/s, 20), ``v0_lead`` (m/s, 25).
    - ``lead_amplitude`` (m/s², 0.6), ``lead_frequency`` (rad/s, 0.2).
    - ``min_accel``, ``max_accel`` (m/s², −3 and 2): the action bounds.
    - ``reward_fn``: replace ``acc_reward(e, u_prev)`` with your own function.
    - ``observation`` (``"matlab"``): ``"matlab"`` or ``"radar"``, see Observation Space.

    ## Version History

    - v0: first version, after MATLAB's ``rlACCMdl``; ``observation="radar"`` added later
      (the default observation is unchanged).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        ts: float = 0.1,
        car: CarParams = MATLAB_CAR,
        v_set: float = V_SET,
        t_gap: float = T_GAP,
        d_default: float = D_DEFAULT,
        x0_ego: float = 10.0,
        v0_ego: float = 20.0,
        v0_lead: float = 25.0,
        lead_amplitude: float = 0.6,
        lead_frequency: float = 0.2,
        min_accel: float = -3.0,
        max_accel: float = 2.0,
        reward_fn: Callable[[float, float], float] = acc_reward,
        observation: str = "matlab",
        render_mode: str | None = None,
    ) -> None:
        if not ts > 0:
            raise ValueError(f"ts={ts} must be positive")
        if not isinstance(car, CarParams):
            raise TypeError(
                f"car is a {type(car).__name__}: pass a CarParams, e.g. CarParams(lag=0.5)"
            )
        if not min_accel < max_accel:
            raise ValueError(f"min_accel={min_accel} must be below max_accel={max_accel}")
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported: use None")
        if observation not in OBSERVATIONS:
            raise ValueError(
                f"unknown observation {observation!r}: use one of "
                + ", ".join(repr(name) for name in OBSERVATIONS)
            )
        self.ts, self.car = float(ts), car
        self.v_set, self.t_gap, self.d_default = float(v_set), float(t_gap), float(d_default)
        self.x0_ego, self.v0_ego, self.v0_lead = float(x0_ego), float(v0_ego), float(v0_lead)
        self.lead_amplitude, self.lead_frequency = float(lead_amplitude), float(lead_frequency)
        self.min_accel, self.max_accel = float(min_accel), float(max_accel)
        self.reward_fn = reward_fn
        self.observation = observation
        self.render_mode = render_mode

        self.model = discrete_car(self.ts, self.car)
        # Plain floats: a 3×3 product unrolled in Python beats numpy's per-call overhead.
        self._ad = tuple(tuple(float(v) for v in row) for row in np.asarray(self.model.A))
        self._bd = tuple(float(v) for v in np.asarray(self.model.B)[:, 0])

        self.action_space = spaces.Box(self.min_accel, self.max_accel, (1,), dtype=np.float32)
        n_obs = OBSERVATIONS[observation]
        self.observation_space = spaces.Box(-np.inf, np.inf, (n_obs,), dtype=np.float32)
        self.ego = (self.x0_ego, self.v0_ego, self.v0_ego)
        self.lead = (50.0, self.v0_lead, self.v0_lead)
        self.time, self.steps, self.e, self.e_integral = 0.0, 0, 0.0, 0.0

    # -- Gymnasium API --------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - {"x0_lead"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}: expected 'x0_lead'")
        if "x0_lead" in options:
            x0_lead = float(options["x0_lead"])
            if not math.isfinite(x0_lead):
                raise ValueError(f"reset option x0_lead={options['x0_lead']!r} must be finite")
        else:
            # MATLAB: x0_lead = 40 + randi(60), uniform over {41, ..., 100} m
            x0_lead = 40.0 + float(self.np_random.integers(1, 61))
        self.ego = (self.x0_ego, self.v0_ego, self.v0_ego)
        self.lead = (x0_lead, self.v0_lead, self.v0_lead)
        self.time, self.steps, self.e_integral = 0.0, 0, 0.0
        info = self._measure()
        return self._obs(info), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a_ego = scalar_action(action, self.min_accel, self.max_accel)
        # lead acceleration 0.6·sin(0.2·t), sampled at the step's start and held
        a_lead = self.lead_amplitude * math.sin(self.lead_frequency * self.time)
        self.ego, self.lead = self._advance_cars(a_ego, a_lead)
        self.steps += 1
        self.time = self.steps * self.ts  # not a running sum: no drift over 600 steps
        self.e_integral += self.ts * self.e  # forward Euler: uses e of the previous sample
        info = self._measure()
        info["a_ego"], info["a_lead"] = a_ego, a_lead
        # r_t = −(0.1·e_t² + u_{t−1}²) + M_t on the new error and the acceleration just applied
        reward = float(self.reward_fn(self.e, a_ego))
        terminated = bool(acc_is_done(info["v_ego"], info["d_rel"]))
        return self._obs(info), reward, terminated, False, info

    # -- helpers --------------------------------------------------------------------------

    def _advance_cars(
        self, a_ego: float, a_lead: float
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Both cars one sample on: the ego with its command, the lead with its acceleration."""
        return self._car_step(self.ego, a_ego), self._car_step(self.lead, a_lead)

    def _car_step(self, x: tuple[float, float, float], a: float) -> tuple[float, float, float]:
        """x_{k+1} = A_d·x_k + B_d·a_k for one car (the ZOH-discretised model)."""
        (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = self._ad
        b0, b1, b2 = self._bd
        p, v, vc = x
        return (
            a00 * p + a01 * v + a02 * vc + b0 * a,
            a10 * p + a11 * v + a12 * vc + b1 * a,
            a20 * p + a21 * v + a22 * vc + b2 * a,
        )

    def _measure(self) -> dict[str, Any]:
        """Distances, reference speed and error at the current state; sets ``self.e``."""
        x_ego, v_ego, _ = self.ego
        x_lead, v_lead, _ = self.lead
        d_rel = x_lead - x_ego
        d_safe = safe_distance(v_ego, self.t_gap, self.d_default)
        v_ref = reference_velocity(d_rel, d_safe, v_lead, self.v_set)
        self.e = v_ref - v_ego
        return {
            "d_rel": d_rel,
            "d_safe": d_safe,
            "v_ego": v_ego,
            "v_lead": v_lead,
            "v_ref": v_ref,
            "x_ego": x_ego,
            "x_lead": x_lead,
            "time": self.time,
        }

    def _obs(self, info: dict[str, Any]) -> np.ndarray:
        """The observation at the state ``info`` (from ``_measure``) describes."""
        matlab = [self.e, self.e_integral, info["v_ego"]]  # m/s, m, m/s
        if self.observation == "matlab":
            return np.array(matlab, dtype=np.float32)
        # d_safe = safe_distance(v_ego) = t_gap·v_ego + D_default, from _measure
        gap = info["d_rel"] - info["d_safe"]  # m, d_rel − d_safe: < 0 in spacing control
        closing = info["v_lead"] - info["v_ego"]  # m/s, v_lead − v_ego: < 0 when closing in
        return np.array([*matlab, gap, closing], dtype=np.float32)


class SafeDistanceReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The ACC env with the reward ``reward_fn(e, u_prev, d_rel, d_safe)`` in place of its own.

    ``AdaptiveCruiseControlEnv(reward_fn=...)`` takes a reward of (e, u_prev) only, as MATLAB's
    does; a reward that asks for the safe distance needs the gap too. This wrapper computes it
    from the step's info (e = v_ref − v_ego, the applied acceleration ``a_ego``, ``d_rel``,
    ``d_safe``, all of the state after the step) and keeps the env's own reward in
    ``info["matlab_reward"]``::

        env = SafeDistanceReward(gym.make(ACC_ID, observation="radar"), safe_distance_reward)
    """

    def __init__(
        self, env: gym.Env, reward_fn: Callable[[float, float, float, float], float]
    ) -> None:
        if not callable(reward_fn):
            raise TypeError(
                f"reward_fn is a {type(reward_fn).__name__}: pass a function "
                "reward_fn(e, u_prev, d_rel, d_safe) -> float"
            )
        gym.utils.RecordConstructorArgs.__init__(self, reward_fn=reward_fn)  # env.spec remakes it
        gym.Wrapper.__init__(self, env)
        self.reward_fn = reward_fn

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["matlab_reward"] = reward
        e = info["v_ref"] - info["v_ego"]  # the error the env's reward used
        shaped = float(self.reward_fn(e, info["a_ego"], info["d_rel"], info["d_safe"]))
        return obs, shaped, terminated, truncated, info
