"""Exploration: epsilon-greedy (eq. 4.1) with its decay (eq. 4.5), and action noise for DDPG."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "epsilon_greedy",
    "decay_epsilon",
    "ou_noise_step",
    "OrnsteinUhlenbeckNoise",
    "GaussianNoise",
]


def epsilon_greedy(q_values: np.ndarray, epsilon: float, rng: np.random.Generator) -> int:
    """Eq. 4.1: a uniformly random action with probability ε, else a greedy one.

    Parameters
    ----------
    q_values : np.ndarray, shape (n_actions,)
        Q(S, a) for every action a in the current state.
    epsilon : float
        Probability of a random action, in [0, 1].
    rng : np.random.Generator
        The only source of randomness, so runs are reproducible.

    Returns
    -------
    int
        The chosen action. Ties between best actions are broken at random.
    """
    q_values = np.asarray(q_values)
    n = rng.random()  # n ~ U[0, 1)
    if n < epsilon:  # explore: A = random action
        return int(rng.integers(q_values.shape[0]))
    best = np.flatnonzero(q_values == q_values.max())  # exploit: A = argmax_A Q(S, A)
    return int(best[0] if best.size == 1 else rng.choice(best))


def decay_epsilon(epsilon: float, decay_rate: float, epsilon_min: float) -> float:
    """Eq. 4.5 (as the toolbox computes it): ε ← max(ε·(1 − r), ε_min).

    The lecture's printed formula lost its operator; MATLAB's agents multiply by (1 − r)
    after every learning step and never go below ``epsilon_min``.
    """
    return max(epsilon * (1.0 - decay_rate), epsilon_min)


def ou_noise_step(
    x: np.ndarray,
    mu: float,
    theta: float,
    sigma: float,
    dt: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """One Ornstein-Uhlenbeck step: x + θ(μ − x)dt + σ√dt·N(0, 1).

    ``theta`` is the mean-attraction constant, ``sigma`` the standard deviation (MATLAB calls it
    "Variance"), ``dt`` the sample time. Returns a new array; ``x`` is not changed.
    """
    x = np.asarray(x, dtype=np.float64)
    noise = rng.standard_normal(x.shape)
    return x + theta * (mu - x) * dt + sigma * np.sqrt(dt) * noise


class OrnsteinUhlenbeckNoise:
    """Temporally correlated action noise: the OU process of ``ou_noise_step``, with σ decay.

    Each call advances the process one sample time and returns it, then decays the standard
    deviation as MATLAB's toolbox does: σ ← max(σ·(1 − decay), σ_min).

    Parameters
    ----------
    size : int
        Number of action dimensions.
    sigma : float or np.ndarray
        Standard deviation σ in action units (MATLAB: ``StandardDeviation``, once "Variance").
    theta : float
        Mean-attraction constant (MATLAB: ``MeanAttractionConstant``, default 0.15).
    dt : float
        Sample time (the environment's step, e.g. 0.05 s).
    mu : float
        Mean the process is pulled towards.
    sigma_min : float
        Floor of σ after decay.
    sigma_decay : float
        Per-step decay rate of σ (MATLAB: ``StandardDeviationDecayRate``, 1e-5 in the examples).
    rng : np.random.Generator, optional
        The only source of randomness.
    step_fn : callable, optional
        Replaces ``ou_noise_step`` (a student's version) with the same signature.
    """

    def __init__(
        self,
        size: int,
        sigma: float | np.ndarray,
        theta: float = 0.15,
        dt: float = 1.0,
        mu: float = 0.0,
        sigma_min: float = 0.0,
        sigma_decay: float = 0.0,
        rng: np.random.Generator | None = None,
        step_fn: Callable[..., np.ndarray] | None = None,
    ) -> None:
        if dt <= 0 or theta < 0 or not 0.0 <= sigma_decay < 1.0:
            raise ValueError("need dt > 0, theta >= 0 and 0 <= sigma_decay < 1")
        self.size, self.theta, self.dt, self.mu = size, theta, dt, mu
        self.sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (size,)).copy()
        self.sigma_min, self.sigma_decay = sigma_min, sigma_decay
        self.rng = rng if rng is not None else np.random.default_rng()
        self.step_fn = step_fn if step_fn is not None else ou_noise_step
        self.x = np.full(size, mu, dtype=np.float64)

    def reset(self) -> None:
        """Put the process back at its mean (σ keeps its decayed value)."""
        self.x = np.full(self.size, self.mu, dtype=np.float64)

    def __call__(self) -> np.ndarray:
        """One step of the process: x ← x + θ(μ − x)dt + σ√dt·N(0, 1); then σ decays."""
        x = self.step_fn(self.x, self.mu, self.theta, self.sigma, self.dt, self.rng)
        self.x = np.asarray(x, dtype=np.float64).reshape(self.size)
        self.sigma = np.maximum(self.sigma * (1.0 - self.sigma_decay), self.sigma_min)
        return self.x.copy()

    def __repr__(self) -> str:
        return f"OrnsteinUhlenbeckNoise(sigma={self.sigma}, theta={self.theta}, dt={self.dt})"


class GaussianNoise:
    """Independent action noise N(μ, σ²) per step, with MATLAB's decay σ ← max(σ(1 − r), σ_min).

    Parameters are as for :class:`OrnsteinUhlenbeckNoise` (without θ and dt).
    """

    def __init__(
        self,
        size: int,
        sigma: float | np.ndarray,
        mu: float = 0.0,
        sigma_min: float = 0.0,
        sigma_decay: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> None:
        if not 0.0 <= sigma_decay < 1.0:
            raise ValueError(f"sigma_decay must be in [0, 1), got {sigma_decay}")
        self.size, self.mu = size, mu
        self.sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (size,)).copy()
        self.sigma_min, self.sigma_decay = sigma_min, sigma_decay
        self.rng = rng if rng is not None else np.random.default_rng()

    def reset(self) -> None:
        """Nothing to reset: samples are independent (σ keeps its decayed value)."""

    def __call__(self) -> np.ndarray:
        """One sample μ + σ·N(0, 1); then σ decays."""
        x = self.mu + self.sigma * self.rng.standard_normal(self.size)
        self.sigma = np.maximum(self.sigma * (1.0 - self.sigma_decay), self.sigma_min)
        return x

    def __repr__(self) -> str:
        return f"GaussianNoise(sigma={self.sigma})"
