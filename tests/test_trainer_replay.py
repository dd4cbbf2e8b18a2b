"""Replay buffer: next observations, flags, memory, checkpoints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from nav_core_trainer.learning.replay import ReplayBuffer


def _obs(ids: np.ndarray, size: int = 8) -> dict[str, np.ndarray]:
    """Observations that carry a unique id in waypoint[0] and in the image."""
    n = ids.size
    return {
        "costmap": (np.abs(ids)[:, None, None] % 251 * np.ones((n, size, size))).astype(np.uint8),
        "velocity": np.stack([ids, ids], axis=1).astype(np.float32),
        "waypoint": np.stack([ids, -ids], axis=1).astype(np.float32),
    }


def _drive(buf: ReplayBuffer, steps: int, seed: int) -> dict[int, tuple[int, bool, bool]]:
    """Feed a synthetic SAME_STEP stream; return id -> (true next id, terminated, truncated)."""
    rng = np.random.default_rng(seed)
    n = buf.num_envs
    counter = 1
    ids = np.arange(counter, counter + n)
    counter += n
    truth: dict[int, tuple[int, bool, bool]] = {}
    for _ in range(steps):
        nxt = np.arange(counter, counter + n)
        counter += n
        term = rng.random(n) < 0.1
        trunc = (rng.random(n) < 0.1) & ~term
        final_ids = nxt.copy()
        done = term | trunc
        # ended envs: the returned obs is a reset obs; the true last obs goes to final_obs
        final_ids[done] = -np.arange(counter, counter + int(done.sum()))
        counter += int(done.sum())
        buf.add(
            _obs(ids, buf.image_size),
            np.zeros((n, 2)),
            np.stack([ids, ids], axis=1),
            ids.astype(np.float32),
            term,
            trunc,
            _obs(final_ids, buf.image_size),
        )
        for i in range(n):
            truth[int(ids[i])] = (int(final_ids[i]), bool(term[i]), bool(trunc[i]))
        ids = nxt
    return truth


@pytest.mark.parametrize("capacity", [4000, 120])  # no wrap / wraps many times
def test_sampled_next_obs_is_the_true_successor(capacity: int) -> None:
    buf = ReplayBuffer(capacity, num_envs=3, image_size=8, seed=1)
    truth = _drive(buf, steps=300, seed=2)
    seen = set()
    for _ in range(20):
        b = buf.sample(64)
        ids = b.obs["waypoint"][:, 0].numpy().astype(int)
        nxt = b.next_obs["waypoint"][:, 0].numpy().astype(int)
        for k in range(ids.size):
            want_next, term, trunc = truth[ids[k]]
            assert nxt[k] == want_next
            assert bool(b.terminated[k, 0]) == term
            assert bool(b.truncated[k, 0]) == trunc
            assert float(b.reward[k, 0]) == ids[k]
            assert float(b.expert_action[k, 0]) == ids[k]
            assert int(b.next_obs["costmap"][k, 0, 0]) == abs(want_next) % 251
            seen.add(ids[k])
    assert len(seen) > min(100, capacity // 2)
    assert b.obs["costmap"].dtype == torch.uint8
    assert b.reward.shape == (64, 1)


def _n_step_truth(
    truth: dict[int, tuple[int, bool, bool]], first: int, n: int, gamma: float
) -> tuple[float, int, int, bool]:
    """(discounted reward sum, steps, next id, terminated) of the n-step window from ``first``,
    walked on the true stream (the reward of transition ``id`` is ``id``)."""
    total, at = 0.0, first
    for j in range(n):
        total += gamma**j * at
        nxt, term, trunc = truth[at]
        written = nxt in truth and (truth[nxt][0] < 0 or truth[nxt][0] in truth)
        if term or trunc or j == n - 1 or not written:
            return total, j + 1, nxt, term
        at = nxt
    raise AssertionError("unreachable")


@pytest.mark.parametrize("capacity", [4000, 120])  # no wrap / wraps many times
def test_n_step_samples_sum_the_rewards_up_to_the_episode_end(capacity: int) -> None:
    buf = ReplayBuffer(capacity, num_envs=3, image_size=8, seed=1)
    truth = _drive(buf, steps=300, seed=2)
    gamma, steps_seen = 0.9, set()
    for _ in range(20):
        b = buf.sample(64, n_step=3, gamma=gamma)
        ids = b.obs["waypoint"][:, 0].numpy().astype(int)
        nxt = b.next_obs["waypoint"][:, 0].numpy().astype(int)
        for k in range(ids.size):
            total, steps, want_next, term = _n_step_truth(truth, int(ids[k]), 3, gamma)
            assert nxt[k] == want_next
            assert float(b.reward[k, 0]) == pytest.approx(total, rel=1e-6)
            assert float(b.discount[k, 0]) == pytest.approx(gamma**steps, rel=1e-6)
            assert bool(b.terminated[k, 0]) == term
            assert float(b.action[k, 0]) == 0.0
            assert float(b.expert_action[k, 0]) == ids[k]
            steps_seen.add(steps)
    assert steps_seen == {1, 2, 3}  # windows cut by episode ends, and whole ones


def test_one_step_samples_carry_no_discount_of_their_own() -> None:
    buf = ReplayBuffer(400, num_envs=2, image_size=8, seed=1)
    _drive(buf, steps=50, seed=3)
    assert buf.sample(8).discount is None
    assert buf.sample(8, n_step=1).discount is None


def test_newest_rows_are_not_sampled_before_their_successor() -> None:
    buf = ReplayBuffer(100, num_envs=2, image_size=4)
    buf.add(_obs(np.array([1, 2]), 4), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2),
            np.zeros(2, bool), np.zeros(2, bool))  # fmt: skip
    assert buf.num_samplable() == 0
    with pytest.raises(ValueError, match="no complete transition"):
        buf.sample(4)
    buf.add(_obs(np.array([3, 4]), 4), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2),
            np.zeros(2, bool), np.zeros(2, bool))  # fmt: skip
    assert buf.num_samplable() == 2
    b = buf.sample(50)
    assert set(b.obs["waypoint"][:, 0].numpy().astype(int)) == {1, 2}


def test_episode_end_without_final_obs_is_an_error() -> None:
    buf = ReplayBuffer(100, num_envs=2, image_size=4)
    with pytest.raises(ValueError, match="final_obs is required"):
        buf.add(_obs(np.array([1, 2]), 4), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2),
                np.array([True, False]), np.zeros(2, bool))  # fmt: skip


def test_close_episodes_truncates_open_transitions_and_stores_successor() -> None:
    buf = ReplayBuffer(100, num_envs=2, image_size=4)
    z = np.zeros((2, 2))
    buf.add(_obs(np.array([1, 2]), 4), z, z, np.zeros(2), np.array([True, False]),
            np.zeros(2, bool), _obs(np.array([-10, -20]), 4))  # fmt: skip
    closed = buf.close_episodes(_obs(np.array([5, 6]), 4))
    assert closed.tolist() == [1]  # env 0 already ended at this step
    b = buf.sample(64)
    ids = b.obs["waypoint"][:, 0].numpy().astype(int)
    nxt = b.next_obs["waypoint"][:, 0].numpy().astype(int)
    for k in range(ids.size):
        if ids[k] == 1:
            assert (nxt[k], b.terminated[k, 0].item(), b.truncated[k, 0].item()) == (-10, 1, 0)
        else:
            assert (nxt[k], b.terminated[k, 0].item(), b.truncated[k, 0].item()) == (6, 0, 1)


def test_memory_of_2e5_transitions_is_under_2_gb() -> None:
    buf = ReplayBuffer(200_000, num_envs=8, image_size=60)
    assert buf.bytes_per_row() == 3600 + 4 * (2 + 2 + 2 + 2 + 1) + 3
    assert buf.nbytes() < 2 * 1024**3
    assert buf.costmap.dtype == np.uint8


def test_save_load_restores_contents_and_sampling_stream(tmp_path: Path) -> None:
    buf = ReplayBuffer(300, num_envs=3, image_size=8, seed=5)
    _drive(buf, steps=40, seed=3)
    path = str(tmp_path / "buf.npz")
    buf.save(path)
    other = ReplayBuffer(300, num_envs=3, image_size=8, seed=99)
    other.load(path)
    a, b = buf.sample(32), other.sample(32)
    for key in ("costmap", "velocity", "waypoint"):
        assert torch.equal(a.obs[key], b.obs[key])
        assert torch.equal(a.next_obs[key], b.next_obs[key])
    assert torch.equal(a.truncated, b.truncated)
    wrong = ReplayBuffer(300, num_envs=2, image_size=8)
    with pytest.raises(ValueError, match="shape mismatch"):
        wrong.load(path)
