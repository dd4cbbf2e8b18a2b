"""The on-disk route cache: a fresh process reads the routes a first one planned, the env
behaves exactly as without the cache, and damaged or unwritable caches are survived."""

from __future__ import annotations

import logging
import os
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
