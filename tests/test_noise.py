"""Exploration noise for DDPG: Ornstein-Uhlenbeck and Gaussian, with MATLAB's σ decay."""

import numpy as np
import pytest

from rlcourse.exploration import GaussianNoise, OrnsteinUhlenbeckNoise, ou_noise_step


def test_ou_noise_follows_ou_noise_step_with_the_same_rng():
    noise = OrnsteinUhlenbeckNoise(2, sigma=0.6, theta=0.15, dt=0.05, rng=np.random.default_rng(3))
    rng, x = np.random.default_rng(3), np.zeros(2)
    for _ in range(20):
        x = ou_noise_step(x, 0.0, 0.15, 0.6, 0.05, rng)
        np.testing.assert_allclose(noise(), x)


def test_ou_noise_stationary_statistics():
    # stationary discrete OU: mean μ, std σ·sqrt(dt / (1 − a²)), lag-1 correlation a = 1 − θ dt
    sigma, theta, dt, mu = 0.5, 0.15, 0.1, 0.2
    noise = OrnsteinUhlenbeckNoise(
        50, sigma=sigma, theta=theta, dt=dt, mu=mu, rng=np.random.default_rng(0)
    )  # 50 independent processes side by side
    xs = np.array([noise() for _ in range(20_000)])[2_000:]
    a = 1.0 - theta * dt
    expected_std = sigma * np.sqrt(dt / (1.0 - a**2))
    assert abs(xs.mean() - mu) < 0.05 * expected_std
    assert xs.std() == pytest.approx(expected_std, rel=0.03)
    lag1 = np.corrcoef(xs[:-1].ravel(), xs[1:].ravel())[0, 1]
    assert lag1 == pytest.approx(a, abs=0.005)  # temporally correlated, unlike Gaussian noise


def test_gaussian_noise_statistics_are_independent_samples():
    noise = GaussianNoise(1, sigma=0.3, mu=0.1, rng=np.random.default_rng(0))
    xs = np.array([noise()[0] for _ in range(50_000)])
    assert xs.mean() == pytest.approx(0.1, abs=0.01)
    assert xs.std() == pytest.approx(0.3, rel=0.02)
    assert abs(np.corrcoef(xs[:-1], xs[1:])[0, 1]) < 0.02


@pytest.mark.parametrize("cls", [OrnsteinUhlenbeckNoise, GaussianNoise])
def test_sigma_decays_per_step_to_its_floor(cls):
    noise = cls(1, sigma=0.6, sigma_decay=0.1, sigma_min=0.3, rng=np.random.default_rng(0))
    noise()
    assert noise.sigma[0] == pytest.approx(0.6 * 0.9)  # σ ← max(σ(1 − decay), σ_min)
    for _ in range(50):
        noise()
    assert noise.sigma[0] == pytest.approx(0.3)


@pytest.mark.parametrize("cls", [OrnsteinUhlenbeckNoise, GaussianNoise])
def test_same_seed_same_noise(cls):
    a = cls(3, sigma=0.2, rng=np.random.default_rng(7))
    b = cls(3, sigma=0.2, rng=np.random.default_rng(7))
    np.testing.assert_array_equal([a() for _ in range(10)], [b() for _ in range(10)])


def test_ou_reset_returns_to_mean_and_keeps_decayed_sigma():
    noise = OrnsteinUhlenbeckNoise(
        1, sigma=1.0, sigma_decay=0.5, mu=0.5, rng=np.random.default_rng(0)
    )
    for _ in range(3):
        noise()
    noise.reset()
    assert noise.x[0] == 0.5
    assert noise.sigma[0] == pytest.approx(0.125)


def test_ou_uses_a_students_step_function():
    calls = []

    def my_step(x, mu, theta, sigma, dt, rng):
        calls.append(dt)
        return x + 1.0

    noise = OrnsteinUhlenbeckNoise(1, sigma=0.1, dt=0.05, step_fn=my_step)
    assert noise()[0] == 1.0 and noise()[0] == 2.0
    assert calls == [0.05, 0.05]


def test_bad_noise_settings_raise_clear_errors():
    with pytest.raises(ValueError, match="dt"):
        OrnsteinUhlenbeckNoise(1, sigma=0.1, dt=0.0)
    with pytest.raises(ValueError, match="sigma_decay"):
        GaussianNoise(1, sigma=0.1, sigma_decay=1.5)
