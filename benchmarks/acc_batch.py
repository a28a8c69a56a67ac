"""ACC feedback laws simulated in batches with torch: many networks × many lead starts at once.

The env's dynamics, vectorised: both cars x_{k+1} = A_d·x_k + B_d·a_k (the env's own ZOH
matrices), v_ref = min(v_lead, v_set) when d_rel < d_safe else v_set, e = v_ref − v_ego,
∫e_{k+1} = ∫e_k + Ts·e_k, r = −(0.1·e² + a²) + 1[e² ≤ 0.25], and no reward after a termination
(v_ego < 0 or d_rel < 0; the terminal step's reward counts, as in the env).

``rollout(..., smooth=(τ_b, τ_d))`` replaces both steps by sigmoids (the bonus of width τ_b in
(m/s)², the mode switch of width τ_d in m) and adds a penalty on collisions and reversing, so
the return is differentiable in the network's weights (``policy_gradient_acc``); without it the
return is the env's, exactly up to float rounding (``policy_search_acc``). Both scripts
re-simulate their best network in the env and report that return.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import torch

from benchmarks.acc_problem import HORIZON, car_matrices
from rlcourse.acc_metrics import INTRUSION_KEYS, intrusion
from rlcourse.training import simulate

_ENV = gym.make("rlcourse/AdaptiveCruiseControl-v0").unwrapped
_A_D, _B_D, _ = (torch.as_tensor(m, dtype=torch.float64) for m in car_matrices())  # env's ZOH car
# the networks' own input scalings (every input about ±1); the stored weights depend on them
OBS_OFFSET = {"matlab": (0.0, 0.0, 25.0), "radar": (0.0, 0.0, 25.0, 0.0, 0.0)}
OBS_SCALE = {"matlab": (0.2, 0.02, 0.2), "radar": (0.2, 0.02, 0.2, 1 / 50, 1 / 5)}


class TanhNetwork:
    """A population of networks obs → hidden → hidden → 1 → 2.5·tanh − 0.5 (the actor's range
    [−3, 2]), one flat weight vector per row of ``theta`` (P, size)."""

    def __init__(self, observation: str, hidden: int) -> None:
        if observation not in OBS_SCALE:
            raise ValueError(f"unknown observation {observation!r}: use 'matlab' or 'radar'")
        self.observation = observation
        n = len(OBS_SCALE[observation])
        self.shapes = [(n, hidden), (hidden,), (hidden, hidden), (hidden,), (hidden, 1), (1,)]
        self.size = sum(math.prod(s) for s in self.shapes)
        self.offset = torch.tensor(OBS_OFFSET[observation], dtype=torch.float64)
        self.scale = torch.tensor(OBS_SCALE[observation], dtype=torch.float64)

    def __call__(self, theta: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """theta (P, size), obs (P, S, n) → acceleration (P, S)."""
        w1, b1, w2, b2, w3, b3 = self.unpack(theta)
        x = (obs - self.offset) * self.scale
        h = torch.tanh(torch.einsum("psi,pih->psh", x, w1) + b1[:, None])
        h = torch.tanh(torch.einsum("psi,pih->psh", h, w2) + b2[:, None])
        y = torch.einsum("psh,pho->pso", h, w3)[..., 0] + b3
        return 2.5 * torch.tanh(y) - 0.5

    def unpack(self, theta: torch.Tensor) -> list[torch.Tensor]:
        parts, i = [], 0
        for shape in self.shapes:
            n = math.prod(shape)
            parts.append(theta[:, i : i + n].reshape(len(theta), *shape))
            i += n
        return parts


def rollout(
    net: TanhNetwork,
    theta: torch.Tensor,
    starts: torch.Tensor,
    smooth: tuple[float, float] | None = None,
) -> torch.Tensor:
    """Returns (P, S) of every network of ``theta`` from every lead start ``starts`` (S,).

    With ``smooth = (τ_b, τ_d)`` the bonus and the mode switch are sigmoids and a collision or
    reversing costs 100·(depth)² per step: a differentiable stand-in for the return."""
    a_d, b_d = _A_D, _B_D
    shape = (len(theta), len(starts))
    ego = torch.zeros((*shape, 3), dtype=torch.float64)  # (position, velocity, commanded velocity)
    ego[..., 0], ego[..., 1:] = _ENV.x0_ego, _ENV.v0_ego
    lead = torch.zeros((*shape, 3), dtype=torch.float64)
    lead[..., 0], lead[..., 1:] = starts.to(torch.float64), _ENV.v0_lead
    v_set = _ENV.v_set

    def measure(ego: torch.Tensor, lead: torch.Tensor) -> tuple[torch.Tensor, ...]:
        d_rel = lead[..., 0] - ego[..., 0]
        d_safe = _ENV.t_gap * ego[..., 1] + _ENV.d_default  # d_safe = t_gap·v_ego + d_default
        spacing_ref = torch.clamp(lead[..., 1], max=v_set)
        if smooth is None:
            v_ref = torch.where(d_rel < d_safe, spacing_ref, torch.full_like(d_rel, v_set))
        else:
            s = torch.sigmoid((d_safe - d_rel) / smooth[1])  # ≈ 1 in spacing control
            v_ref = s * spacing_ref + (1.0 - s) * v_set
        return v_ref - ego[..., 1], d_rel, d_safe

    e, d_rel, d_safe = measure(ego, lead)
    e_integral = torch.zeros(shape, dtype=torch.float64)
    total = torch.zeros(shape, dtype=torch.float64)
    alive = torch.ones(shape, dtype=torch.bool)
    for k in range(HORIZON):
        parts = [e, e_integral, ego[..., 1]]
        if net.observation == "radar":
            parts += [d_rel - d_safe, lead[..., 1] - ego[..., 1]]
        obs = torch.stack(parts, -1)
        if smooth is None:  # as the env passes them: float32 observations and actions
            obs = obs.to(torch.float32).to(torch.float64)
        a = torch.clamp(net(theta, obs), _ENV.min_accel, _ENV.max_accel)
        if smooth is None:
            a = a.to(torch.float32).to(torch.float64)
        a_lead = _ENV.lead_amplitude * math.sin(_ENV.lead_frequency * k * _ENV.ts)  # held
        ego = ego @ a_d.T + a[..., None] * b_d
        lead = lead @ a_d.T + a_lead * b_d
        e_integral = e_integral + _ENV.ts * e  # forward Euler, with e of the previous sample
        e, d_rel, d_safe = measure(ego, lead)
        if smooth is None:
            bonus = (e**2 <= 0.25).to(torch.float64)  # M = 1[e² ≤ 0.25]
            penalty = 0.0
        else:
            bonus = torch.sigmoid((0.25 - e**2) / smooth[0])
            crash, back = torch.clamp(d_rel, max=0.0), torch.clamp(ego[..., 1], max=0.0)
            penalty = 100.0 * (crash**2 + back**2)
        reward = -(0.1 * e**2 + a**2) + bonus - penalty  # r = −(0.1·e² + a²) + M
        total = total + torch.where(alive, reward, torch.zeros_like(reward))
        alive = alive & (ego[..., 1] >= 0.0) & (d_rel >= 0.0)
    return total


class NetworkPolicy:
    """One network of a population as a course policy, for ``simulate`` in the env."""

    def __init__(self, net: TanhNetwork, theta: np.ndarray | torch.Tensor) -> None:
        self.net = net
        self.theta = torch.as_tensor(np.asarray(theta, dtype=np.float64))[None]

    def act(self, obs: np.ndarray, explore: bool = False) -> np.ndarray:
        x = torch.as_tensor(np.asarray(obs, dtype=np.float64))[None, None]
        with torch.no_grad():
            return self.net(self.theta, x)[0].numpy().astype(np.float32)


def resimulate(net: TanhNetwork, theta: np.ndarray, starts: tuple[float, ...]) -> dict:
    """The network's return and intrusion (``acc_metrics.intrusion``) from each start,
    simulated in the env itself."""
    env = gym.make("rlcourse/AdaptiveCruiseControl-v0", observation=net.observation)
    runs = [simulate(NetworkPolicy(net, theta), env, options={"x0_lead": x}) for x in starts]
    measured = [intrusion(run) for run in runs]
    returns = [run.total_reward for run in runs]
    return {
        "returns": returns,
        "mean": float(np.mean(returns)),
        **{key: [m[key] for m in measured] for key in INTRUSION_KEYS},
    }
