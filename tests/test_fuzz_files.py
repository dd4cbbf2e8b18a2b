"""The fuzz harness for nav_core's own files: episode recordings and route cache files.

Contracts, for *any* damage (a truncation, bit flips, overwritten bytes, anywhere):

* an episode file (``nav_core.recording.load_episode``) gives a
  :class:`~nav_core.recording.RecordingError` naming the file, or the very episode that was
  saved (a flip that changes no data: a flag bit, the deflate stream's end-of-block padding);
  never another exception. A truncated file is always refused. Meta fields and arrays of any
  value give a ``RecordingError`` or an episode whose fields hold their documented types;
* a route cache file (``StaticMap.load_routes``) is refused with an ``OSError`` naming the
  file, leaving the route cache as it was, or it is loaded and the routes are the ones a
  fresh plan gives; either way the paths served next are a fresh plan's, and
  ``nav_core.cache.load_routes`` never raises. After a refusal, saving again writes the
  undamaged file byte for byte.

Profiles as for ``tests/test_fuzz.py`` (``tests/conftest.py``): ``ci`` by default,
``NAV_CORE_FUZZ=long`` for a randomised search of 2000 examples per test.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from fuzzing import attempt
from nav_core import _core, cache
from nav_core.maps import FREE, OCCUPIED, GridMap
from nav_core.recording import (
    Episode,
    EpisodeMeta,
    EpisodeRecorder,
    Mode,
    RecordingError,
    load_episode,
)


@functools.lru_cache(maxsize=1)
def scratch() -> Path:
    """One folder for the session's damaged files (hypothesis and tmp_path do not mix)."""
    return Path(tempfile.mkdtemp(prefix="nav_core_fuzz_files_"))


def write(name: str, data: bytes) -> Path:
    path = scratch() / name
    path.write_bytes(data)
    return path


@st.composite
def damaged(draw: st.DrawFn, good: bytes) -> bytes:
    """`good` with bit flips, overwritten bytes and/or a truncation (at least one change)."""
    data = bytearray(good)
    n = len(data)
    kind = draw(st.sampled_from(["flips", "bytes", "truncate", "flips+truncate"]))
    if kind in ("flips", "flips+truncate"):
        for at, bit in draw(
            st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, 7)), min_size=1, max_size=8)
        ):
            data[at] ^= 1 << bit
    if kind == "bytes":
        at = draw(st.integers(0, n - 1))
        chunk = draw(st.binary(min_size=1, max_size=16))
        data[at : at + len(chunk)] = chunk
    if kind in ("truncate", "flips+truncate"):
        del data[draw(st.integers(0, n - 1)) :]
    assume(data != good)  # two flips of one bit, a chunk equal to what it covers
    return bytes(data)


# =============================================================================================
# Episode recordings
# =============================================================================================


@functools.lru_cache(maxsize=2)
def episode_file(kind: str) -> tuple[bytes, Episode]:
    """A saved episode's bytes and the episode: "full" (pedestrians, NaN where unknown) or
    "empty" (no steps)."""
    rec = EpisodeRecorder(
        goal=(3.0, 4.0),
        source="sim",
        map_name="hospital",
        policy_name="dwa",
        seed=7,
        extra={"route": ["a", "b"]},
    )
    for i in range(6 if kind == "full" else 0):
        rec.append(
            t=0.1 * i,
            pose=(0.5 * i, -0.2 * i, 0.1 * i),
            velocity=(0.5, 0.1 * i),
            action=(0.6, -0.1),
            expert_action=None if i % 2 else (0.55, 0.05),
            mode=Mode(i % 3),
            min_obstacle_distance=1.0 - 0.1 * i,
            reward=-0.5,
            r_collision=0.0,
            contact_wall=i == 3,
            contact_person=i == 4,
            pedestrians=np.full((i % 3, 4), float(i)),
        )
    path = rec.save(scratch() / f"{kind}.npz", terminated=True, success=True)
    return path.read_bytes(), load_episode(path)


def assert_same_episode(got: Episode, want: Episode) -> None:
    for f in dataclasses.fields(Episode):
        a, b = getattr(got, f.name), getattr(want, f.name)
        if f.name == "meta":
            assert a == b
        else:
            assert a.dtype == b.dtype, f.name
            np.testing.assert_array_equal(a, b, err_msg=f.name)  # NaN equals NaN here


def assert_episode_is_sane(ep: Episode) -> None:
    """What load_episode promises of any episode it returns."""
    n = ep.n_steps
    assert ep.pose.shape == (n, 3)
    for key in ("t", "pose", "velocity", "action", "goal"):
        assert np.isfinite(getattr(ep, key)).all(), key
    for key in ("expert_action", "reward", "r_collision", "pedestrians"):
        assert not np.isinf(getattr(ep, key)).any(), key
    assert set(np.unique(ep.mode).tolist()) <= {int(m) for m in Mode}
    assert n < 2 or np.all(np.diff(ep.t) >= 0)
    m = ep.meta
    assert m.source in ("sim", "robot")
    for flag in (m.terminated, m.truncated, m.success):
        assert type(flag) is bool
    for value in (m.dt, m.robot_radius):
        assert type(value) is float
        assert math.isfinite(value)
        assert value > 0
    assert m.seed is None or (type(m.seed) is int and 0 <= m.seed < 2**64)
    assert isinstance(m.map_name, str)
    assert isinstance(m.policy_name, str)
    assert isinstance(m.extra, dict)


@given(data=st.data(), kind=st.sampled_from(["full", "empty"]))
def test_damaged_episode_files_are_recording_errors_or_the_same_episode(
    data: st.DataObject, kind: str
) -> None:
    good, want = episode_file(kind)
    bad = data.draw(damaged(good))
    path = write("damaged.npz", bad)
    got, err = attempt(lambda: load_episode(path), RecordingError)
    if err is not None:
        assert str(path) in str(err)
        return
    assert got is not None
    assert len(bad) >= len(good), "a truncated file was loaded"
    assert_same_episode(got, want)


META_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.sampled_from([10**400, -(10**400)]),  # beyond float range
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.sampled_from(["sim", "robot", 1, 0.1, 0.25, -1.0, 0.0]),
    st.lists(st.integers(0, 3), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(0, 3), max_size=2),
)
META_FIELDS = [f.name for f in dataclasses.fields(EpisodeMeta)]


@given(
    changes=st.dictionaries(
        st.sampled_from([*META_FIELDS, "unknown_key"]),
        st.one_of(META_VALUES, st.just(...)),  # ...: delete the field
        min_size=1,
        max_size=4,
    )
)
def test_episode_meta_of_any_value_loads_checked_or_is_a_recording_error(
    changes: dict[str, Any],
) -> None:
    good, _ = episode_file("full")
    path = write("meta.npz", good)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(str(arrays["meta"]))
    for key, value in changes.items():
        if value is ...:
            meta.pop(key, None)
        else:
            meta[key] = value
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez_compressed(path, **arrays)
    ep, err = attempt(lambda: load_episode(path), RecordingError)
    if err is not None:
        assert str(path) in str(err)
        return
    assert ep is not None
    assert_episode_is_sane(ep)


ARRAY_KEYS = [f.name for f in dataclasses.fields(Episode) if f.name != "meta"]
ANY_ARRAYS = hnp.arrays(
    st.sampled_from([np.float64, np.float32, np.int64, np.int8, np.uint8, np.bool_, "<U3"]),
    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=6),
)


@given(changes=st.dictionaries(st.sampled_from(ARRAY_KEYS), ANY_ARRAYS, min_size=1, max_size=3))
def test_episode_arrays_of_any_shape_and_value_load_checked_or_are_recording_errors(
    changes: dict[str, np.ndarray],
) -> None:
    good, _ = episode_file("full")
    path = write("arrays.npz", good)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays.update(changes)
    np.savez_compressed(path, **arrays)
    ep, err = attempt(lambda: load_episode(path), RecordingError)
    if err is not None:
        assert str(path) in str(err)
        return
    assert ep is not None
    assert_episode_is_sane(ep)


# =============================================================================================
# Route cache files
# =============================================================================================

PLACES = {
    "west": (1.0, 1.0),
    "east": (5.0, 3.0),
    "north_west": (1.0, 3.0),
    "south_east": (5.0, 1.0),
}


@functools.lru_cache(maxsize=1)
def room() -> GridMap:
    """A 6 x 4 m room with a wall across the middle and a 1 m gap in it, four places."""
    occ = np.full((80, 120), FREE, dtype=np.int8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = OCCUPIED
    occ[:30, 60] = occ[50:, 60] = OCCUPIED
    return GridMap(occupancy=occ, resolution=0.05, places=dict(PLACES))


def fresh_static_map() -> Any:
    """A new engine static map of `room()`, its route cache empty (not nav_core's shared one)."""
    m = room()
    return _core.StaticMap(
        np.ascontiguousarray(m.obstacle_mask()),
        float(m.resolution),
        (m.origin[0], m.origin[1]),
        list(m.places.values()),
    )


ENDS = [(a, b) for a in PLACES.values() for b in PLACES.values() if a != b]
STARTS = np.asarray([s for s, _ in ENDS], np.float32)
GOALS = np.asarray([g for _, g in ENDS], np.float32)


@functools.lru_cache(maxsize=1)
def route_file() -> tuple[bytes, list[np.ndarray]]:
    """A route file of every route between the room's places, and the fresh plan's paths."""
    sm = fresh_static_map()
    paths = sm.plan_routes(STARTS, GOALS)
    assert all(p is not None for p in paths)
    path = scratch() / "routes.bin"
    assert sm.save_routes(str(path)) == len(ENDS)
    return path.read_bytes(), paths


def assert_fresh_plans(sm: Any) -> None:
    for got, want in zip(sm.plan_routes(STARTS, GOALS), route_file()[1], strict=True):
        np.testing.assert_array_equal(got, want)


@given(data=st.data())
def test_damaged_route_files_are_refused_or_serve_a_fresh_plans_routes(
    data: st.DataObject,
) -> None:
    good, _ = route_file()
    bad = data.draw(damaged(good))
    path = write("routes-damaged.bin", bad)
    sm = fresh_static_map()
    held, err = attempt(lambda: sm.load_routes(str(path)), OSError)
    if err is not None:
        assert str(path) in str(err)
        # Refused: nothing was added (a route from the file would be served without A*).
        assert sm.load_routes(str(write("routes-good.bin", good))) == len(ENDS)
    else:
        # FNV-1a misses no change of one byte; several could collide, once in 2**64.
        assert bad == good, "a damaged route file was loaded"
        assert held == len(ENDS)
    assert_fresh_plans(sm)


@given(data=st.data())
def test_the_cache_layer_replans_and_rewrites_a_damaged_route_file(data: st.DataObject) -> None:
    good, _ = route_file()
    path = write("routes-layer.bin", data.draw(damaged(good)))
    sm = fresh_static_map()
    assert cache.load_routes(sm, path) is False  # logged, never raised
    assert_fresh_plans(sm)  # planned again
    cache.save_routes(sm, path)
    assert path.read_bytes() == good  # and the file replaced
    again = fresh_static_map()
    assert cache.load_routes(again, path) is True
    assert_fresh_plans(again)


def test_regression_a_route_file_loads_back_whole() -> None:
    """The harness's own baseline: the undamaged file loads and serves the same paths."""
    good, _ = route_file()
    sm = fresh_static_map()
    assert sm.load_routes(str(write("routes-baseline.bin", good))) == len(ENDS)
    assert_fresh_plans(sm)
