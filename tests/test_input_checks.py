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


# -- reset options, maps too small to drive on, supervisor files with missing fields ------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"route": "bogus"}, r"'route' must be a pair of place names .* got 'bogus'"),
        ({"route": 5}, r"'route' must be a pair of place names .* got 5"),
        ({"route": ("centre", "nowhere")}, r"'nowhere' is not a place of the map; its places"),
        ({"rout": ("centre", "north_east")}, r"unknown reset option\(s\) 'rout'; accepted are"),
        ([("route", 1)], "reset options must be a dict"),
    ],
)
def test_bad_reset_options_name_the_option_and_the_accepted_ones(
    options: object, message: str
) -> None:
    """A route "bogus" raised a bare ValueError (unpacking), 5 a TypeError; unknown keys were
    ignored without a word."""
    env = nav_core.HospitalNavEnv(map="empty_room", n_pedestrians=0)
    with pytest.raises(ConfigError, match=message):
        env.reset(seed=0, options=options)  # type: ignore[arg-type]
    vec = nav_core.HospitalNavVectorEnv(2, map="empty_room", n_pedestrians=0)
    with pytest.raises(ConfigError, match=message):
        vec.reset(seed=0, options=options)  # type: ignore[arg-type]
    env.reset(seed=0, options={"route": ["centre", "north_east"]})  # a list pair is fine
    assert env.route == ("centre", "north_east")


@pytest.mark.parametrize(
    ("resolution", "places"),
    [
        (0.05, {"a": (0.01, 0.01), "b": (0.04, 0.04)}),  # one 5 cm cell: both ends in it
        (1.0, {"a": (0.2, 0.2), "b": (0.8, 0.8)}),  # 1 x 1 m: the robot's footprint sticks out
    ],
)
def test_a_map_too_small_for_the_robot_is_refused(
    resolution: float, places: dict[str, tuple[float, float]]
) -> None:
    """A 1 x 1 cell map reported 100 % success in one step (the episode began at its goal)."""
    tiny = nav_core.GridMap(np.zeros((1, 1), np.int8), resolution, places=places)
    with pytest.raises(ConfigError, match=r"no route an episode can be driven on.* does not fit"):
        nav_core.HospitalNavEnv(map=tiny, n_pedestrians=0)
    with pytest.raises(ConfigError, match="no route an episode can be driven on"):
        nav_core.HospitalNavVectorEnv(2, map=tiny, n_pedestrians=0)


def test_a_map_whose_places_are_within_the_goal_tolerance_is_refused() -> None:
    room = nav_core.empty_room(4.0, 4.0)
    near = nav_core.GridMap(room.occupancy, room.resolution, places={"a": (2.0, 2.0),
                                                                     "b": (2.3, 2.0)})  # fmt: skip
    with pytest.raises(ConfigError, match=r"more than 0.5 m apart .* no two places are connected"):
        nav_core.HospitalNavEnv(map=near, n_pedestrians=0)
    apart = nav_core.GridMap(room.occupancy, room.resolution, places={"a": (1.5, 2.0),
                                                                      "b": (2.5, 2.0)})  # fmt: skip
    env = nav_core.HospitalNavEnv(map=apart, n_pedestrians=0)
    env.reset(seed=0)
    _, _, terminated, _, _ = env.step(np.zeros(2, np.float32))
    assert not terminated  # a real episode: standing still does not reach the goal


def test_a_supervisor_file_with_missing_fields_names_the_defaults_taken(tmp_path) -> None:
    """A file lacking keys used the defaults without a word."""
    from nav_core.supervisor import MissingParametersWarning, SupervisorParams

    path = tmp_path / "sup.json"
    path.write_text('{"sigma_v_low": 0.7, "sigma_v_high": 0.6, "sigma_r_small": 0.3}')
    with pytest.warns(MissingParametersWarning, match=r"lacks \[.sigma_r_big.*command_horizon"):
        params = SupervisorParams.load(path)
    assert params.sigma_v_low == 0.7
    assert params.sigma_r_big == SupervisorParams().sigma_r_big
    SupervisorParams().save(path)  # a complete file: no warning (warnings are errors here)
    assert SupervisorParams.load(path) == SupervisorParams()
