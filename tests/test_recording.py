"""Tests of the episode recording format (nav_core.recording)."""

from __future__ import annotations

import json
import zipfile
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


# -- damaged files and out-of-range values: RecordingError naming the file and the field ----------


def _arrays(tmp_path: Path) -> dict[str, np.ndarray]:
    path = _record().save(tmp_path / "good.npz", terminated=True, success=True)
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def _write(tmp_path: Path, arrays: dict[str, np.ndarray], name: str = "bad.npz") -> Path:
    path = tmp_path / name
    np.savez_compressed(path, **arrays)
    return path


def _refused(path: Path, *names: str) -> str:
    """load_episode's RecordingError for `path`, checked to name the file and `names`."""
    with pytest.raises(RecordingError) as info:
        load_episode(path)
    message = str(info.value)
    assert str(path) in message
    for name in names:
        assert name in message, message
    return message


def test_truncated_or_bit_flipped_archives_are_recording_errors(tmp_path: Path) -> None:
    good = _record().save(tmp_path / "ep.npz").read_bytes()
    bad = tmp_path / "bad.npz"
    for cut in (0, 1, 4, 30, len(good) // 3, len(good) // 2, len(good) - 22, len(good) - 1):
        bad.write_bytes(good[:cut])
        _refused(bad)
    # A flipped bit in any array's compressed data fails its CRC-32 (or inflating it); the
    # message names the array. (Not in its last bytes: the end-of-block code and padding there
    # are not needed to inflate the data, which stays intact.)
    with zipfile.ZipFile(tmp_path / "ep.npz") as archive:
        members = [(i.filename, i.header_offset, i.compress_size) for i in archive.infolist()]
    for name, offset, size in members:
        # The local header: 30 bytes, the name and an extra field, then the compressed data.
        extra = int.from_bytes(good[offset + 28 : offset + 30], "little")
        start = offset + 30 + len(name) + extra
        for at in (start + 1, start + size // 2, start + 3 * size // 4):
            flipped = bytearray(good)
            flipped[at] ^= 0x04
            bad.write_bytes(bytes(flipped))
            _refused(bad, repr(name.removesuffix(".npy")))


def test_npy_pickles_and_other_files_named_npz_are_recording_errors(tmp_path: Path) -> None:
    npy = tmp_path / "array.npy"
    np.save(npy, np.arange(5.0))
    renamed = tmp_path / "array.npz"
    npy.rename(renamed)
    _refused(renamed, ".npy")
    arrays = _arrays(tmp_path)
    arrays["pose"] = np.array([object()] * 5, dtype=object)
    _refused(_write(tmp_path, arrays), "'pose'", "objects")
    (tmp_path / "empty.npz").write_bytes(b"")
    _refused(tmp_path / "empty.npz", "readable")
    (tmp_path / "folder.npz").mkdir()
    _refused(tmp_path / "folder.npz", "readable")


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("success", "yes"),
        ("success", 1),
        ("terminated", None),
        ("truncated", "false"),
        ("dt", -1.0),
        ("dt", float("nan")),
        ("dt", 0),
        ("dt", "0.1"),
        ("dt", True),
        ("dt", 10**400),
        ("robot_radius", float("inf")),
        ("robot_radius", 0.0),
        ("seed", -1),
        ("seed", 1.5),
        ("seed", True),
        ("seed", 2**64),
        ("map_name", 3),
        ("policy_name", None),
        ("source", "real"),
        ("extra", []),
        ("format_version", True),
        ("format_version", 1.0),
    ],
)
def test_meta_values_of_the_wrong_type_or_range_are_named(
    tmp_path: Path, field: str, value: object
) -> None:
    arrays = _arrays(tmp_path)
    meta = json.loads(str(arrays["meta"]))
    meta[field] = value
    arrays["meta"] = np.array(json.dumps(meta))
    _refused(_write(tmp_path, arrays), field)


@pytest.mark.parametrize("field", ["success", "dt", "seed", "source", "extra"])
def test_missing_meta_fields_are_named_not_defaulted(tmp_path: Path, field: str) -> None:
    arrays = _arrays(tmp_path)
    meta = json.loads(str(arrays["meta"]))
    del meta[field]
    arrays["meta"] = np.array(json.dumps(meta))
    _refused(_write(tmp_path, arrays), "lacks", field)


@pytest.mark.parametrize(
    ("key", "index", "value"),
    [
        ("pose", (2, 0), np.nan),
        ("pose", (4, 2), np.inf),
        ("t", 0, np.nan),
        ("velocity", (1, 1), -np.inf),
        ("action", (0, 0), np.nan),
        ("goal", 1, np.nan),
        ("expert_action", (0, 1), np.inf),
        ("reward", 3, -np.inf),
        ("r_collision", 0, np.inf),
        ("pedestrians", (0, 0, 0), np.inf),
        ("mode", 1, 256),  # an int8 cast would make it 0, a valid mode
        ("mode", 1, -1),
    ],
)
def test_non_finite_or_invalid_values_are_named(
    tmp_path: Path, key: str, index: object, value: float
) -> None:
    arrays = _arrays(tmp_path)
    arr = arrays[key].astype(np.int64) if key == "mode" else arrays[key].copy()
    arr[index] = value
    arrays[key] = arr
    _refused(_write(tmp_path, arrays), repr(key))


def test_nan_where_unknown_still_loads(tmp_path: Path) -> None:
    arrays = _arrays(tmp_path)
    for key in ("expert_action", "reward", "r_collision", "min_obstacle_distance"):
        arrays[key] = np.full_like(arrays[key], np.nan)
    ep = load_episode(_write(tmp_path, arrays, "unknowns.npz"))
    assert np.isnan(ep.reward).all()
    assert ep.meta.success is True
    assert ep.meta.dt == 0.1


def test_recorder_refuses_what_load_would() -> None:
    rec = EpisodeRecorder(goal=(1.0, 2.0), source="robot")
    step = {"t": 0.0, "pose": (0, 0, 0), "velocity": (0, 0), "action": (0, 0)}
    for change, name in [
        ({"pose": (0.0, float("nan"), 0.0)}, "pose"),
        ({"t": float("inf")}, "'t'"),
        ({"velocity": (float("inf"), 0.0)}, "velocity"),
        ({"reward": float("-inf")}, "reward"),
        ({"expert_action": (float("inf"), 0.0)}, "expert_action"),
    ]:
        with pytest.raises(RecordingError, match=name):
            rec.append(**{**step, **change})
    assert len(rec) == 0
    rec.append(**step)
    with pytest.raises(RecordingError, match="non-decreasing"):
        rec.append(**{**step, "t": -0.1})
    assert len(rec) == 1
    for kwargs, name in [
        ({"dt": -1.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"robot_radius": 0.0}, "robot_radius"),
        ({"seed": -3}, "seed"),
        ({"goal": (float("nan"), 0.0)}, "goal"),
    ]:
        with pytest.raises(RecordingError, match=name):
            EpisodeRecorder(**{"goal": (0.0, 0.0), "source": "sim", **kwargs})
