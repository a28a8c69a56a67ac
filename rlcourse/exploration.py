"""Exploration: epsilon-greedy (eq. 4.1) with its decay (eq. 4.5), and action noise for DDPG."""

from __future__ import annotations

import numpy as np

__all__ = ["epsilon_greedy", "decay_epsilon", "ou_noise_step"]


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
