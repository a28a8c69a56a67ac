"""The benchmarks' batched ACC simulator agrees with the env, and its smoothed return with it.

``benchmarks.acc_batch.rollout`` scores the feedback laws of ``policy_search_acc`` and
``policy_gradient_acc``; both report the env's return of their best network, but the search
itself trusts the batch: here it must give the env's return, start by start, for networks of
both observations, and its smoothed return must approach it as the widths shrink.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from benchmarks.acc_batch import TanhNetwork, resimulate, rollout
from benchmarks.common import ACC_STARTS


def _networks(observation: str, n: int = 3) -> tuple[TanhNetwork, torch.Tensor]:
    net = TanhNetwork(observation, hidden=8)
    rng = np.random.default_rng(7)
    return net, torch.from_numpy(0.5 * rng.standard_normal((n, net.size)))


@pytest.mark.parametrize("observation", ["matlab", "radar"])
def test_batch_returns_are_the_envs_start_by_start(observation):
    net, theta = _networks(observation)
    with torch.no_grad():
        batch = rollout(net, theta, torch.tensor(ACC_STARTS)).numpy()
    for row, weights in zip(batch, theta.numpy(), strict=True):
        env = resimulate(net, weights, ACC_STARTS)
        np.testing.assert_allclose(row, env["returns"], rtol=1e-6, atol=1e-3)
        assert len(env["time_inside_s"]) == len(env["max_intrusion_m"]) == len(ACC_STARTS)
    # the networks differ, and so do the starts: a batch that ignored either would pass above
    # only by accident
    assert len({round(float(v), 3) for v in batch.ravel()}) > len(ACC_STARTS)


def test_smoothed_return_approaches_the_exact_one_and_has_a_gradient():
    net, theta = _networks("radar", n=1)
    starts = torch.tensor(ACC_STARTS)
    with torch.no_grad():
        exact = rollout(net, theta, starts)
    wide, sharp = (0.3, 2.0), (1e-4, 1e-3)
    gaps = []
    for width in (wide, sharp):
        theta_g = theta.clone().requires_grad_(True)
        smooth = rollout(net, theta_g, starts, smooth=width)
        smooth.mean().backward()
        assert torch.isfinite(theta_g.grad).all() and theta_g.grad.abs().sum() > 0
        gaps.append(float((smooth.detach() - exact).abs().max()))
    assert gaps[1] < gaps[0]


def test_unknown_observation_is_refused_clearly():
    with pytest.raises(ValueError, match="use 'matlab' or 'radar'"):
        TanhNetwork("lidar", 8)


@pytest.mark.parametrize("observation", ["matlab", "radar"])
@pytest.mark.parametrize("start", ["search", "gradient"])
def test_stored_feedback_laws_replay_to_their_stored_returns(observation, start):
    # the references of benchmarks/results/optimum.json are networks, not just numbers: each
    # one, simulated in the env again, gives the returns stored beside it (to float32 rounding
    # of the actions across CPUs)
    from benchmarks.policy_gradient_acc import start_network

    net, theta, mean = start_network(observation, start)
    replay = resimulate(net, theta, ACC_STARTS)
    assert replay["mean"] == pytest.approx(mean, abs=0.05)
