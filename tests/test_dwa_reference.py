"""The Rust DWA against the independent numpy DWA of benchmarks/dwa_numpy.py, on the 100
decisions recorded inside the hospital env (benchmarks/data/dwa_scenes.bin)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def dwa_numpy():
    spec = importlib.util.spec_from_file_location("dwa_numpy", BENCHMARKS / "dwa_numpy.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["dwa_numpy"] = module  # dataclasses look their module up while being made
    spec.loader.exec_module(module)
    return module


def test_recorded_scenes_load(dwa_numpy) -> None:
    scenes, res = dwa_numpy.load_scenes()
    assert len(scenes) == 100
    assert res == pytest.approx(0.1)
    for sc in scenes:
        assert sc.costmap.shape == (60, 60)
        assert sc.costmap.dtype == np.uint8
        assert sc.path.ndim == 2
        assert sc.path.shape[1] == 2
        assert np.isfinite(sc.path).all()


def test_rust_and_numpy_dwa_choose_alike(dwa_numpy) -> None:
    """Same (v, w), or an equal-cost tie that f32 rounding broke the other way."""
    scenes, res = dwa_numpy.load_scenes()
    verdicts = dwa_numpy.compare_with_rust(scenes, res, dwa_numpy.DwaConfig())
    differ = [i for i, v in enumerate(verdicts) if v == "differs"]
    assert not differ, f"scenes {differ}"
    assert verdicts.count("same") >= 90


def test_bad_scene_file_is_a_clear_error(dwa_numpy, tmp_path: Path) -> None:
    bad = tmp_path / "scenes.bin"
    bad.write_bytes(b"NOTSCENE" + bytes(12))
    with pytest.raises(ValueError, match="not a DWA scene file"):
        dwa_numpy.load_scenes(bad)
