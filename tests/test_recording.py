"""Tests of the episode recording format (nav_core.recording)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from nav_core.errors import NavCoreError
from nav_core.recording import (
    FORMAT_VERSION,
    EpisodeRecorder,
    Mode,
    RecordingError,
    load_episode,
    save_episode,
)


def _record(n_steps: int = 5, peds_per_step: tuple[int, ...] = (2, 1, 0, 2, 2)) -> EpisodeRecorder:
    rec = EpisodeRecorder(
        goal=(3.0, 4.0),
        source="sim",
        map_name="hospital",
        policy_name="dwa",
        seed=7,
        extra={"route": "ward_a->lobby"},
    )
    for i in range(n_steps):
        rec.append(
            t=0.1 * i,
            pose=(0.5 * i, 0.0, 0.1 * i),
            velocity=(0.5, 0.0),
            action=(0.6, -0.1),
            expert_action=None if i % 2 else (0.55, 0.05),
            mode=Mode(i % 3),
            min_obstacle_distance=1.0 - 0.1 * i,
            reward=-0.5,
            r_collision=0.0,
            contact_wall=i == 3,
            contact_person=False,
            pedestrians=np.full((peds_per_step[i], 4), float(i)),
        )
    return rec


def test_round_trip_preserves_arrays_and_meta(tmp_path: Path) -> None:
    rec = _record()
    path = rec.save(tmp_path / "ep.npz", terminated=True, success=True, extra={"n": 1})
    ep = load_episode(path)
    assert ep.n_steps == 5
    np.testing.assert_allclose(ep.t, [0.0, 0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(ep.pose[:, 0], [0.0, 0.5, 1.0, 1.5, 2.0])
    assert ep.mode.dtype == np.int8
    np.testing.assert_array_equal(ep.mode, [0, 1, 2, 0, 1])
    # expert known on even steps only
    assert np.isnan(ep.expert_action[1]).all()
    np.testing.assert_allclose(ep.expert_action[0], [0.55, 0.05])
    np.testing.assert_array_equal(ep.contact_wall, [False, False, False, True, False])
    assert ep.pedestrians.dtype == np.float32
    assert ep.pedestrians.shape == (5, 2, 4)
    # step 1 had one pedestrian: second row NaN-padded; step 2 had none
    np.testing.assert_allclose(ep.pedestrians[1, 0], 1.0)
    assert np.isnan(ep.pedestrians[1, 1]).all()
    assert np.isnan(ep.pedestrians[2]).all()
    np.testing.assert_allclose(ep.goal, [3.0, 4.0])
    assert ep.meta.format_version == FORMAT_VERSION
    assert ep.meta.source == "sim"
    assert ep.meta.seed == 7
    assert ep.meta.terminated
    assert ep.meta.success
    assert not ep.meta.truncated
    assert ep.meta.extra == {"route": "ward_a->lobby", "n": 1}
    assert ep.path_length() == pytest.approx(2.0)
    assert ep.duration == pytest.approx(0.4)


def test_zero_pedestrians_and_zero_steps(tmp_path: Path) -> None:
    rec = EpisodeRecorder(goal=(0.0, 0.0), source="robot")
    ep = load_episode(rec.save(tmp_path / "empty.npz", truncated=True))
    assert ep.n_steps == 0
    assert ep.pedestrians.shape == (0, 0, 4)
    rec.append(t=0.0, pose=(0, 0, 0), velocity=(0, 0), action=(0, 0))
    ep = load_episode(rec.save(tmp_path / "one.npz"))
    assert ep.pedestrians.shape == (1, 0, 4)
    assert np.isnan(ep.reward).all()


def test_save_is_atomic_and_leaves_no_temp_files(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "ep.npz"
    _record().save(target)
    first = target.read_bytes()

    rec = _record()
    ep = rec.to_episode()
    ep.meta.extra["bad"] = object()  # not JSON-serialisable: save must fail before rename
    with pytest.raises(RecordingError, match="JSON"):
        save_episode(ep, target)
    assert target.read_bytes() == first
    assert sorted(p.name for p in target.parent.iterdir()) == ["ep.npz"]


def test_missing_key_is_named(tmp_path: Path) -> None:
    path = _record().save(tmp_path / "ep.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files if k != "r_collision"}
    np.savez_compressed(tmp_path / "bad.npz", **arrays)
    with pytest.raises(RecordingError, match="r_collision"):
        load_episode(tmp_path / "bad.npz")


def test_wrong_shape_is_named(tmp_path: Path) -> None:
    path = _record().save(tmp_path / "ep.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["velocity"] = arrays["velocity"][:, :1]
    np.savez_compressed(tmp_path / "bad.npz", **arrays)
    with pytest.raises(RecordingError, match=r"'velocity' must have shape \(5, 2\)"):
        load_episode(tmp_path / "bad.npz")


def test_wrong_version_is_refused(tmp_path: Path) -> None:
    path = _record().save(tmp_path / "ep.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["meta"]))
    meta["format_version"] = FORMAT_VERSION + 1
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez_compressed(tmp_path / "bad.npz", **arrays)
    with pytest.raises(RecordingError, match="format_version"):
        load_episode(tmp_path / "bad.npz")


def test_invalid_mode_and_not_npz(tmp_path: Path) -> None:
    path = _record().save(tmp_path / "ep.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["mode"] = np.array([0, 1, 2, 3, 0], np.int8)
    np.savez_compressed(tmp_path / "bad.npz", **arrays)
    with pytest.raises(RecordingError, match="mode"):
        load_episode(tmp_path / "bad.npz")
    (tmp_path / "garbage.npz").write_bytes(b"not a zip")
    with pytest.raises(RecordingError, match="readable"):
        load_episode(tmp_path / "garbage.npz")
    with pytest.raises(FileNotFoundError):
        load_episode(tmp_path / "absent.npz")


def test_recorder_rejects_bad_steps() -> None:
    rec = EpisodeRecorder(goal=(1.0, 2.0), source="robot")
    with pytest.raises(RecordingError, match="pose"):
        rec.append(t=0.0, pose=(0, 0), velocity=(0, 0), action=(0, 0))
    with pytest.raises(RecordingError, match="pedestrians"):
        rec.append(t=0.0, pose=(0, 0, 0), velocity=(0, 0), action=(0, 0), pedestrians=np.ones(4))
    with pytest.raises(RecordingError, match="mode"):
        rec.append(t=0.0, pose=(0, 0, 0), velocity=(0, 0), action=(0, 0), mode=5)
    with pytest.raises(RecordingError, match="source"):
        EpisodeRecorder(goal=(0, 0), source="real")  # type: ignore[arg-type]
    with pytest.raises(RecordingError, match=r"\.npz"):
        rec.save("episode.npy")
    assert len(rec) == 0  # a rejected step stores nothing
    assert issubclass(RecordingError, NavCoreError)
