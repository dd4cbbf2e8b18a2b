"""The on-disk route cache: a fresh process reads the routes a first one planned, the env
behaves exactly as without the cache, and damaged or unwritable caches are survived."""

from __future__ import annotations

import logging
import os
import struct
from pathlib import Path

import numpy as np
import pytest

import nav_core
import nav_core.env as env_module
import nav_core.world as world_module
from nav_core import cache

LAYOUT = 7100  # a small generated floor: many places, planned in well under a second


@pytest.fixture
def fresh_process(monkeypatch: pytest.MonkeyPatch):
    """Forget the in-process static maps and routes, as a new process would."""

    def forget() -> None:
        monkeypatch.setattr(world_module, "_STATIC_CACHE", {})
        monkeypatch.setattr(world_module, "_STATIC_BY_OBJECT", {})
        monkeypatch.setattr(env_module, "_ROUTE_CACHE", {})

    forget()
    return forget


def _episode(seed: int) -> list[np.ndarray]:
    env = nav_core.HospitalNavEnv(map=LAYOUT, n_pedestrians=2)
    obs, info = env.reset(seed=seed)
    out = [obs["costmap"].copy(), np.asarray(info["expert_action"])]
    for _ in range(20):
        obs, *_rest, info = env.step(np.asarray(info["expert_action"], np.float32))
        out += [obs["costmap"].copy(), obs["waypoint"].copy()]
    env.close()
    return out


def _routes() -> list[tuple[str, str]]:
    return env_module.route_split(nav_core.generate_layout(LAYOUT), "all")


def test_second_process_reads_the_routes_and_behaves_the_same(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fresh_process
) -> None:
    monkeypatch.setenv("NAV_CORE_CACHE_DIR", "off")
    want_routes, want_episode = _routes(), _episode(3)

    fresh_process()
    monkeypatch.setenv("NAV_CORE_CACHE_DIR", str(tmp_path))
    assert _routes() == want_routes
    files = list(tmp_path.glob("routes-*.bin"))
    assert len(files) == 1
    assert files[0].stat().st_size > 0

    fresh_process()
    calls = []
    real = world_module._core.StaticMap.load_routes

    def spy(self, path):
        calls.append(real(self, path))
        return calls[-1]

    monkeypatch.setattr(world_module._core.StaticMap, "load_routes", spy, raising=False)
    assert _routes() == want_routes
    assert calls, "the second process did not read the cache"
    assert calls[0] > 0
    for got, want in zip(_episode(3), want_episode, strict=True):
        np.testing.assert_array_equal(got, want)


def test_damaged_cache_is_replaced(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fresh_process, caplog
) -> None:
    monkeypatch.setenv("NAV_CORE_CACHE_DIR", str(tmp_path))
    want = _routes()
    (file,) = tmp_path.glob("routes-*.bin")
    good = file.read_bytes()
    file.write_bytes(good[: len(good) // 3])
    fresh_process()
    with caplog.at_level(logging.WARNING, logger="nav_core.cache"):
        assert _routes() == want
    assert "ignoring the route cache" in caplog.text
    assert file.read_bytes() == good  # rewritten whole


def test_cache_off_or_unwritable_still_works(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fresh_process
) -> None:
    monkeypatch.setenv("NAV_CORE_CACHE_DIR", "off")
    assert cache.cache_dir() is None
    want = _routes()
    fresh_process()
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("NAV_CORE_CACHE_DIR", str(blocker / "cache"))
    assert _routes() == want
    assert not (blocker / "cache").exists()


def test_cache_folder_defaults(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("NAV_CORE_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache.cache_dir() == tmp_path / "nav_core"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache.cache_dir() == Path.home() / ".cache" / "nav_core"
    assert os.environ.get("NAV_CORE_CACHE_DIR") is None


# -- content damage: the file's checksum, and what a checksum cannot tell ------------------------
# The layout of a route file (rust/engine/src/world/static_map.rs, version 3): magic, version,
# costs digest, route count; per route a key (start x, start y, goal x, goal y, snap radius as
# f32 bits), cost, expansions, point count and points; then FNV-1a 64 of everything before.
_HEADER = struct.Struct("<8sIQI")
_ROUTE = struct.Struct("<5IfQI")


def _fnv1a(data: bytes) -> int:
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def _decode(data: bytes) -> tuple[tuple, list[list]]:
    header = _HEADER.unpack_from(data)
    at, routes = _HEADER.size, []
    for _ in range(header[3]):
        *key, cost, expansions, n = _ROUTE.unpack_from(data, at)
        at += _ROUTE.size
        points = np.frombuffer(data, "<f4", 2 * n, at).reshape(n, 2).copy()
        at += 8 * n
        routes.append([key, cost, expansions, points])
    assert at == len(data) - 8
    assert int.from_bytes(data[-8:], "little") == _fnv1a(data[:-8])
    return header, routes


def _encode(header: tuple, routes: list[list]) -> bytes:
    """A route file with a valid checksum: damage that only the content checks can catch."""
    out = bytearray(_HEADER.pack(*header[:3], len(routes)))
    for key, cost, expansions, points in routes:
        out += _ROUTE.pack(*key, cost, expansions, len(points))
        out += np.ascontiguousarray(points, "<f4").tobytes()
    return bytes(out) + _fnv1a(bytes(out)).to_bytes(8, "little")


def _move_points(routes: list[list]) -> None:
    for r in routes:
        r[3] = r[3] + np.float32(3.0)


def _swap_keys(routes: list[list]) -> None:
    routes[0][0], routes[1][0] = routes[1][0], routes[0][0]


def _nan_point(routes: list[list]) -> None:
    routes[len(routes) // 2][3][2, 1] = np.nan


def _paths() -> list[np.ndarray | None]:
    """Every route's path as the env's static map holds it (after `_routes()`)."""
    grid = nav_core.generate_layout(LAYOUT)
    _routes()
    names = sorted({a for a, _ in _routes()})
    ends = [(grid.places[a], grid.places[b]) for a in names for b in names if a != b]
    starts = np.asarray([s for s, _ in ends], np.float32)
    goals = np.asarray([g for _, g in ends], np.float32)
    return world_module.static_map(grid).plan_routes(starts, goals)


@pytest.mark.parametrize(
    ("damage", "says"),
    [
        (_move_points, "runs from"),
        (_swap_keys, "runs from"),
        (_nan_point, "not finite"),
        ("flip", "checksum"),
    ],
    ids=["points_moved", "keys_swapped", "nan_point", "flipped_byte"],
)
def test_content_damage_is_detected_replanned_and_replaced(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fresh_process, caplog, damage, says
) -> None:
    monkeypatch.setenv("NAV_CORE_CACHE_DIR", "off")
    want_routes, want_paths = _routes(), _paths()
    fresh_process()
    monkeypatch.setenv("NAV_CORE_CACHE_DIR", str(tmp_path))
    assert _routes() == want_routes
    (file,) = tmp_path.glob("routes-*.bin")
    good = file.read_bytes()
    header, routes = _decode(good)
    assert header[:2] == (b"NCROUTES", 3)
    if damage == "flip":
        bad = bytearray(good)
        bad[len(bad) // 2] ^= 0x10
        bad = bytes(bad)
    else:
        damage(routes)
        bad = _encode(header, routes)
    file.write_bytes(bad)

    fresh_process()
    with caplog.at_level(logging.WARNING, logger="nav_core.cache"):
        assert _routes() == want_routes
    assert "ignoring the route cache" in caplog.text
    assert file.name in caplog.text
    assert says in caplog.text, caplog.text
    assert file.read_bytes() == good  # replaced by a fresh plan's file
    for got, want in zip(_paths(), want_paths, strict=True):
        np.testing.assert_array_equal(got, want)
    if damage is _nan_point:  # every reset failed while the NaN route was served
        assert len(_episode(3)) == 42

    fresh_process()  # the next process reads the replaced file and serves the same paths
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="nav_core.cache"):
        assert _routes() == want_routes
    assert "ignoring" not in caplog.text
    for got, want in zip(_paths(), want_paths, strict=True):
        np.testing.assert_array_equal(got, want)
