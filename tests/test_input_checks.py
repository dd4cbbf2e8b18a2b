"""Bad inputs at the edges of the API give ConfigErrors that say what was wrong (regressions
of inputs that once gave bare OverflowErrors, NaN states or misleading messages)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import nav_core
from nav_core import BatchWorld, ConfigError, World


@pytest.fixture(scope="module")
def room() -> nav_core.GridMap:
    return nav_core.empty_room(8.0, 6.0)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, True, "3"])
def test_world_seeds_must_be_integers_in_range(room: nav_core.GridMap, seed: object) -> None:
    with pytest.raises(ConfigError, match=r"seed must be an integer in \[0, 2\*\*64\)"):
        World(room, n_pedestrians=0, seed=seed)  # type: ignore[arg-type]


def test_batch_world_names_the_bad_seed(room: nav_core.GridMap) -> None:
    with pytest.raises(ConfigError, match=r"seeds\[1\] must be an integer"):
        BatchWorld(room, [0, -1], n_pedestrians=0)
    batch = BatchWorld(room, [0, 1], n_pedestrians=0)
    with pytest.raises(ConfigError, match=r"index must be in \[0, 2\), got 2"):
        batch.reset(2, (2.0, 2.0, 0.0), (6.0, 4.0))
    with pytest.raises(ConfigError, match="seed must be an integer"):
        batch.reset(0, (2.0, 2.0, 0.0), (6.0, 4.0), seed=-3)


def test_pedestrian_counts_are_integers_not_booleans(room: nav_core.GridMap) -> None:
    with pytest.raises(ConfigError, match="n_pedestrians must be an integer >= 0, got True"):
        World(room, n_pedestrians=True)
    with pytest.raises(ConfigError, match="n_pedestrians must be an integer >= 0"):
        BatchWorld(room, [0], n_pedestrians=-2)
    with pytest.raises(ConfigError, match="n_pedestrians must be an integer >= 0, got True"):
        nav_core.HospitalNavEnv(map="empty_room", n_pedestrians=True)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="n_pedestrians must be an integer >= 0, got False"):
        nav_core.HospitalNavVectorEnv(2, map="empty_room", n_pedestrians=False)  # type: ignore[arg-type]


def test_set_pedestrian_checks_index_speed_and_position(room: nav_core.GridMap) -> None:
    w = World(room, n_pedestrians=2, seed=0)
    w.reset((2.0, 2.0, 0.0), (6.0, 4.0))
    with pytest.raises(ConfigError, match=r"pedestrian index must be in \[0, 2\), got -1"):
        w.set_pedestrian(-1, (4.0, 3.0), (0.0, 0.0))
    with pytest.raises(ConfigError, match="desired_speed must be finite and >= 0 m/s, got nan"):
        w.set_pedestrian(0, (4.0, 3.0), (0.0, 0.0), desired_speed=math.nan)
    with pytest.raises(ConfigError, match=r"position .* is outside the map"):
        w.set_pedestrian(0, (40.0, 3.0), (0.0, 0.0))
    with pytest.raises(ConfigError, match=r"goal .* is outside the map"):
        w.set_pedestrian(0, (4.0, 3.0), (0.0, 0.0), goal=(4.0, -9.0))
    w.set_pedestrian(0, (4.0, 3.0), (0.0, 0.0), goal=(6.0, 3.0), desired_speed=1.0)
    for _ in range(10):
        w.step(0.0, 0.0)
    assert np.all(np.isfinite(w.pedestrians()))


@pytest.mark.parametrize("action", ["fast", np.array([1 + 1j, 0]), [None, 0.0]])
def test_non_real_actions_are_refused(action: object) -> None:
    env = nav_core.HospitalNavEnv(map="empty_room", n_pedestrians=0)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="action must be real numbers"):
        env.step(action)
    env.close()


@pytest.mark.parametrize("value", [-5, 2.5])
def test_integer_task_fields_report_the_value_given(value: float) -> None:
    with pytest.raises(ConfigError, match=f"task.max_steps.*expected an integer >= 0, got {value}"):
        nav_core.HospitalNavVectorEnv(1, map="empty_room", n_pedestrians=0,
                                      task={"task.max_steps": value})  # fmt: skip
