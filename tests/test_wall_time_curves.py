"""tools/wall_time_curves.py: which snapshot first beats DWA, and the snapshots it reads."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from typing import Any

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "wall_time_curves", Path(__file__).resolve().parents[1] / "tools" / "wall_time_curves.py"
)
assert _SPEC is not None
assert _SPEC.loader is not None
curves: Any = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(curves)

DWA = {
    "success": {"mean": 95.0, "low": 85.0, "high": 98.0},
    "total_reward": {"mean": -220.0, "low": -260.0, "high": -180.0},
    "contact_wall_any": {"mean": 0.0, "low": 0.0, "high": 5.0},
}


def _row(seed: int, minutes: float, success: float, reward_low: float) -> dict[str, Any]:
    row = {"recipe": "r", "seed": seed, "index": int(minutes // 3), "minutes": minutes,
           "global_step": int(minutes * 1000), "success": success, "total_reward": -150.0,
           "total_reward_low": reward_low, "contact_wall_any": 0.0}  # fmt: skip
    row["beats_dwa"] = curves.beats(row, DWA)
    return row


def test_beating_dwa_needs_its_success_and_a_return_interval_above_its() -> None:
    assert curves.beats(_row(0, 3, 95.0, -170.0), DWA)
    assert not curves.beats(_row(0, 3, 94.9, -170.0), DWA)  # fewer goals
    assert not curves.beats(_row(0, 3, 100.0, -185.0), DWA)  # intervals overlap


def test_the_summary_gives_each_seeds_first_minute_and_the_count_within_target() -> None:
    rows = [_row(0, 3, 90.0, -170.0), _row(0, 6, 96.0, -170.0), _row(0, 9, 90.0, -170.0),
            _row(1, 3, 96.0, -190.0), _row(1, 33, 96.0, -150.0),
            _row(2, 3, 80.0, -300.0)]  # fmt: skip
    summary = curves.summarise(rows, DWA, target=30.0)["recipes"]["r"]
    seeds = summary["seeds"]
    assert seeds["0"]["first_minute_beating_dwa"] == 6
    assert seeds["1"]["first_minute_beating_dwa"] == 33
    assert seeds["2"]["first_minute_beating_dwa"] is None
    assert [s["within_target"] for s in seeds.values()] == [True, False, False]
    assert summary["beat_dwa_within_30_min"] == 1
    assert seeds["0"]["final"]["minutes"] == 9  # the last actor, whether or not it beats DWA


def test_the_bands_are_the_t_interval_over_seeds() -> None:
    assert curves.ci95([1.0]) == (1.0, 0.0)
    mean, half = curves.ci95([1.0, 2.0, 3.0])
    assert mean == 2.0
    assert half == pytest.approx(4.303 * 1.0 / 3**0.5, rel=1e-3)


def test_actors_are_the_snapshots_then_the_final_export(tmp_path: Path) -> None:
    for folder, minutes, step in (("snapshots/000002000", 3.0, 2000),
                                  ("snapshots/000001000", 1.5, 1000),
                                  ("export", 4.2, 2500)):  # fmt: skip
        (tmp_path / folder).mkdir(parents=True)
        meta = {"minutes": minutes, "global_step": step}
        (tmp_path / folder / "policy.json").write_text(json.dumps(meta))
    found = curves.actors(tmp_path)
    assert [(m, s, f.name) for m, s, f in found] == [
        (1.5, 1000, "000001000"), (3.0, 2000, "000002000"), (4.2, 2500, "export")
    ]  # fmt: skip
    # an export at a snapshot's step is that snapshot's actor: counted once
    (tmp_path / "export" / "policy.json").write_text(
        json.dumps({"minutes": 3.1, "global_step": 2000})
    )
    assert [f.name for _, _, f in curves.actors(tmp_path)] == ["000001000", "000002000"]
