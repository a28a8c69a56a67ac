"""The circular experience buffer: copies, wrap-around, uniform sampling, typed batches."""

import numpy as np
import pytest
import torch

from rlcourse.buffers import ReplayBatch, ReplayBuffer


def _fill(buffer: ReplayBuffer, n: int) -> None:
    for i in range(n):
        buffer.add(np.full(3, i), i % 3, float(i), np.full(3, i + 1), i % 2 == 0)


def test_add_copies_the_observation():
    buffer = ReplayBuffer(4, (3,), (), np.int64)
    obs = np.zeros(3, dtype=np.float32)
    buffer.add(obs, 1, 0.0, obs, False)
    obs[:] = 7.0  # mutating the caller's array must not change the stored transition
    assert np.all(buffer.obs[0] == 0.0)


def test_ring_buffer_overwrites_the_oldest_and_sets_full():
    buffer = ReplayBuffer(4, (3,), (), np.int64)
    _fill(buffer, 3)
    assert len(buffer) == 3 and buffer.pos == 3 and not buffer.full
    _fill(buffer, 6)  # 9 transitions in total into 4 slots
    assert buffer.full and len(buffer) == 4
    assert buffer.pos == 9 % 4
    assert sorted(buffer.rewards.tolist()) == [2.0, 3.0, 4.0, 5.0]


def test_sample_returns_typed_float32_batch():
    buffer = ReplayBuffer(10, (3,), (), np.int64)
    _fill(buffer, 10)
    batch = buffer.sample(5, np.random.default_rng(0))
    assert isinstance(batch, ReplayBatch)
    assert batch.obs.shape == (5, 3) and batch.obs.dtype == torch.float32
    assert batch.next_obs.shape == (5, 3)
    assert batch.actions.shape == (5,) and batch.actions.dtype == torch.int64
    assert batch.rewards.shape == (5,) and batch.rewards.dtype == torch.float32
    assert batch.terminated.dtype == torch.float32
    # rows stay consistent: next_obs = obs + 1, reward = obs, terminated for even rewards
    assert torch.equal(batch.next_obs, batch.obs + 1)
    assert torch.equal(batch.rewards, batch.obs[:, 0])
    assert torch.equal(batch.terminated, (batch.rewards % 2 == 0).float())


def test_continuous_actions_keep_their_shape():
    buffer = ReplayBuffer(5, (3,), (1,))
    buffer.add(np.zeros(3), np.array([1.5]), 0.0, np.zeros(3), False)
    batch = buffer.sample(2, np.random.default_rng(0))
    assert batch.actions.shape == (2, 1) and batch.actions.dtype == torch.float32


def test_sampling_is_uniform_with_replacement_and_reproducible():
    buffer = ReplayBuffer(4, (3,), (), np.int64)
    _fill(buffer, 4)
    a = buffer.sample(4000, np.random.default_rng(1)).rewards.numpy()
    b = buffer.sample(4000, np.random.default_rng(1)).rewards.numpy()
    assert np.array_equal(a, b)
    counts = np.bincount(a.astype(int), minlength=4)
    assert counts.min() > 900 and counts.max() < 1100  # each ~1000
    small = buffer.sample(50, np.random.default_rng(2)).rewards.numpy()
    assert len(np.unique(small)) < 50  # with replacement: repeats in 50 draws from 4


def test_sample_only_from_filled_slots():
    buffer = ReplayBuffer(100, (3,), (), np.int64)
    _fill(buffer, 3)
    rewards = buffer.sample(500, np.random.default_rng(0)).rewards
    assert set(rewards.tolist()) <= {0.0, 1.0, 2.0}


def test_empty_buffer_and_bad_capacity_raise():
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(4, (3,)).sample(1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, (3,))


def test_state_dict_round_trip():
    buffer = ReplayBuffer(4, (3,), (), np.int64)
    _fill(buffer, 6)
    other = ReplayBuffer(4, (3,), (), np.int64)
    other.load_state_dict(buffer.state_dict())
    assert other.pos == buffer.pos and other.full == buffer.full
    for name in ("obs", "actions", "rewards", "next_obs", "terminated"):
        assert np.array_equal(getattr(other, name), getattr(buffer, name))
