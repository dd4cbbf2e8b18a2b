# ruff: noqa: E501 (the expected error messages are written out whole)
"""Scenarios: the YAML format round-trips, bad files name their field, episodes are
deterministic by seed, scripted people follow their scripts, every shipped scenario runs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from nav_core.env import EpisodeSpec, HospitalNavVectorEnv, make_vector_env
from nav_core.errors import ConfigError
from nav_core.scenarios import (
    DRAWN_MAPS,
    SUITES,
    Scenario,
    ScenarioError,
    draw_map,
    load_scenario,
    load_suite,
    save_scenario,
)

ALL = [s for suite in SUITES for s in load_suite(suite)]

BASE = {
    "name": "x",
    "map": {"draw": "corridor", "length": 12, "width": 2.4},
    "robot": {"start": [1.0, 1.2], "goal": [11.0, 1.2]},
    "people": [
        {"start": [10.0, 1.2], "waypoints": [[2.0, 1.2]], "speed": 1.0},
        {"start": [6.0, 0.6], "behaviour": "stand"},
    ],
}


def _with(path: str, value: object) -> dict:
    """BASE with the dotted ``path`` (list indices as numbers) set to ``value``."""
    data = yaml.safe_load(yaml.safe_dump(BASE))
    *head, last = path.split(".")
    node = data
    for k in head:
        node = node[int(k)] if isinstance(node, list) else node[k]
    node[int(last) if isinstance(node, list) else last] = value
    return data


def test_the_shipped_suites_hold_every_scenario_asked_for() -> None:
    names = {suite: [s.name for s in load_suite(suite)] for suite in SUITES}
    assert names["francis2023"] == [
        "frontal_approach", "pedestrian_obstruction", "pedestrian_overtaking",
        "robot_overtaking", "down_path", "intersection_no_gesture", "intersection_wait",
        "intersection_proceed", "blind_corner", "narrow_hallway", "narrow_doorway",
        "entering_room", "exiting_room", "entering_elevator", "exiting_elevator", "join_group",
        "leave_group", "follow_human", "lead_human", "accompany_human", "crowd_traffic",
    ]  # fmt: skip
    assert names["hospital"] == [
        "patient_with_walker", "bed_in_corridor", "nurse_station_queue",
        "doorway_people_exit", "visiting_hours_lobby", "corridor_visitors",
        "reception_queue_and_corridor_talk",
    ]  # fmt: skip
    for s in ALL:
        assert all((s.title, s.description, s.source)), s.name


@pytest.mark.parametrize("scenario", ALL, ids=lambda s: s.name)
def test_a_scenario_file_round_trips(scenario: Scenario, tmp_path) -> None:
    again = load_scenario(save_scenario(scenario, tmp_path / "s.yaml"))
    assert again == scenario
    assert again.to_dict() == scenario.to_dict()
    # and the YAML text itself is stable
    assert (
        save_scenario(again, tmp_path / "t.yaml").read_text() == (tmp_path / "s.yaml").read_text()
    )


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("people.1.speed", "fast", "scenario 'x': people[1].speed: expected a number in [0, 5], got 'fast'"),
        ("people.0.speed", -1, "scenario 'x': people[0].speed: expected a number in [0, 5], got -1"),
        ("people.0.waypoints", [[2.0]], "scenario 'x': people[0].waypoints[0]: expected (x, y) or (x, y, wait [s]), got [2.0]"),
        ("people.0.behaviour", "dance", "scenario 'x': people[0].behaviour: expected one of walk, stand, wander, ignore_robot, got 'dance'"),
        ("people.0.colour", "red", "scenario 'x': people[0].colour: unknown key; expected one of start, waypoints, speed, delay, behaviour, end, group, reaction, kind, jitter"),
        ("robot.goal", [11.0], "scenario 'x': robot.goal: expected (x, y) [m], got [11.0]"),
        ("robot.start", [30.0, 1.2], "scenario 'x': robot.start: (30, 1.2) is outside the map or within 0.15 m of an obstacle"),
        ("people.0.jitter", {"start": [3.0, 0.0]}, "scenario 'x': people[0].start: (10, 1.2) (at the jitter's corner (13, 1.2)) is outside the map or within 0.15 m of an obstacle"),
        ("map.draw", "castle", "scenario 'x': map.draw: expected one of " + ", ".join(DRAWN_MAPS) + ", got 'castle'"),
        ("map.width", 0, "scenario 'x': map.width: expected a number in [0.3, 200], got 0"),
        ("time_limit", "long", "scenario 'x': time_limit: expected a number in [1, 3600], got 'long'"),
        ("crowd", 2.5, "scenario 'x': crowd: expected an integer >= 0, got 2.5"),
        ("success", {"stay_near": {"person": 5}}, "scenario 'x': success.stay_near.person: expected a person index < 2, got 5"),
    ],
)  # fmt: skip
def test_a_bad_scenario_file_gives_one_clear_error_naming_the_field(
    path: str, value: object, message: str, tmp_path
) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(_with(path, value)))
    with pytest.raises(ScenarioError) as err:
        load_scenario(f)
    assert str(err.value) == message
    assert isinstance(err.value, ConfigError)


def test_missing_fields_and_broken_yaml_are_named(tmp_path) -> None:
    f = tmp_path / "bad.yaml"
    data = yaml.safe_load(yaml.safe_dump(BASE))
    del data["robot"]["goal"]
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=r"^scenario 'x': robot.goal: missing"):
        load_scenario(f)
    f.write_text("name: [unclosed")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(f)
    with pytest.raises(ScenarioError, match="unknown suite 'nope'"):
        load_suite("nope")


WORLD = {
    "crowd.groups.fraction": 1.0,
    "crowd.groups.size_max": 2,
    "crowd.reaction.scared": 0.5,
    "crowd.model": "ttc",
}


def _room_with_crowd(world: dict | None) -> Scenario:
    data = {
        "name": "crowded",
        "map": {"draw": "room", "length": 10, "width": 8},
        "robot": {"start": [1.0, 1.0], "goal": [9.0, 7.0]},
        "crowd": 8,
    }
    if world is not None:
        data["world"] = world
    return Scenario.from_dict(data)


def test_a_world_section_sets_the_engine_for_the_scenarios_worlds() -> None:
    import nav_core

    with_world, plain = _room_with_crowd(WORLD), _room_with_crowd(None)
    assert with_world.world == WORLD
    assert plain.world == {}
    assert with_world.to_dict()["world"] == WORLD
    assert Scenario.from_dict(with_world.to_dict()) == with_world

    def tracks(s: Scenario) -> tuple[dict, np.ndarray]:
        env = make_vector_env(1, **s.env_settings())
        _, info = env.reset(seed=5)
        for _ in range(30):
            _, _, _, _, info = env.step(info["expert_action"])
        return env.settings, env.pedestrians(0)

    settings, people = tracks(with_world)
    assert settings["crowd.groups.fraction"] == 1.0
    assert settings["crowd.reaction.scared"] == 0.5
    plain_settings, plain_people = tracks(plain)
    assert plain_settings["crowd.groups.fraction"] == 0.0
    assert not np.allclose(people, plain_people)
    # the engine draws the mix from those settings: half of the crowd scared
    world = nav_core.World(with_world.grid_map(), n_pedestrians=8, seed=2, config=WORLD)
    world.reset(robot_pose=(1.0, 1.0, 0.0), goal=(9.0, 7.0))
    reactions = world.pedestrian_reactions()
    assert set(reactions) == {"regular", "scared"}
    assert 2 <= reactions.count("scared") <= 6


@pytest.mark.parametrize(
    ("world", "message"),
    [
        ({"crowd.groups.fractoin": 0.5}, "world.crowd.groups.fractoin: unknown engine setting; expected crowd.model or a world key of nav_core.settings_schema() (crowd.groups.fraction, crowd.reaction.scared, ...)"),
        ({"dwa.sim_time": 2.0}, "world.dwa.sim_time: a task setting (the algorithm's); world: takes world settings"),
        ({"crowd.n_pedestrians": 3}, "world.crowd.n_pedestrians: the crowd's size is the scenario's crowd:"),
        ({"crowd.model": "boids"}, "world.crowd.model: expected one of social_force, ttc, orca, got 'boids'"),
        ({"crowd.groups.fraction": "half"}, "world.crowd.groups.fraction: expected a finite number, got 'half'"),
        ({"crowd.reaction.scared": 1.5}, "world.crowd.reaction.scared: "),
        ({"crowd.groups.size_max": 2.5}, "world.crowd.groups.size_max: expected an integer >= 0"),
        ({"crowd.reaction.scared": 0.7, "crowd.reaction.curious": 0.6}, "world.crowd.reaction"),
        ([1, 2], "world: expected a mapping of engine settings {KEY: VALUE}, got [1, 2]"),
    ],
)  # fmt: skip
def test_a_bad_world_setting_names_the_file_and_the_key(
    world: object, message: str, tmp_path
) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump({**_with("name", "x"), "world": world}))
    with pytest.raises(ScenarioError) as err:
        load_scenario(f)
    assert str(err.value).startswith(f"{f} (scenario 'x'): {message}"), str(err.value)


def test_episodes_are_deterministic_by_seed_and_groups_share_their_jitter() -> None:
    s = next(x for x in ALL if x.name == "bed_in_corridor")
    a = s.sample(np.random.default_rng(3))
    b = s.sample(np.random.default_rng(3))
    c = s.sample(np.random.default_rng(4))
    assert a == b
    assert a != c
    # the bed's four people keep their 2 x 2 block whatever the jitter
    starts = np.array([p["start"] for p in c.people])
    assert np.allclose(
        starts - starts[0], [[0, 0], [0, -0.55], [0.55, 0], [0.55, -0.55]], atol=1e-9
    )
    assert all(p["ignore_robot"] and p["group"] == 1 for p in c.people)


def test_every_drawn_map_kind_has_free_space_where_its_docstring_says() -> None:
    probes = {
        "corridor": [(0.3, 0.3), (13.7, 2.1)],
        "doorway": [(1.0, 1.0), (6.0, 2.0), (11.0, 3.0)],
        "t_intersection": [(-7.0, 0.0), (7.0, 0.0), (0.0, -7.0)],
        "x_intersection": [(0.0, 7.0), (0.0, -7.0)],
        "blind_corner": [(-6.5, 0.0), (0.0, 6.5)],
        "room_with_door": [(6.0, 1.2), (6.0, 2.5), (6.0, 5.0)],
        "elevator_lobby": [(4.0, 1.0), (4.0, 5.1), (4.0, 6.0)],
        "room": [(0.5, 0.5), (9.5, 7.5)],
    }
    for kind, points in probes.items():
        m = draw_map({"draw": kind})
        for x, y in points:
            assert m.is_free(x, y), (kind, x, y)
    # the doorway's wall is solid beside the door; the blind corner's inside too
    assert not draw_map({"draw": "doorway"}).is_free(6.0, 0.5)
    assert not draw_map({"draw": "blind_corner"}).is_free(-2.0, 3.0)
    m = draw_map({"draw": "room", "obstacles": [[2, 2, 3, 3]]})
    assert not m.is_free(2.5, 2.5)
    assert m.is_free(4.0, 4.0)


@pytest.mark.parametrize("scenario", ALL, ids=lambda s: s.name)
def test_every_shipped_scenario_runs(scenario: Scenario) -> None:
    env = make_vector_env(2, **scenario.env_settings())
    obs, info = env.reset(seed=11)
    placed = scenario.gatherings
    gathered = sum(c["size"] for c in placed.get("conversations", [])) + sum(
        q["length"] for q in placed.get("queues", [])
    )
    for i in range(2):
        people = env.pedestrians(i)
        assert people.shape == (len(scenario.people) + scenario.crowd + gathered, 4)
        scripts = env.scripts(i)
        assert len(scripts) == len(scenario.people)
        for row, script in zip(people, scripts, strict=False):
            assert np.allclose(row[:2], script["start"], atol=1e-4)
        x, y, _ = env.scene(i)["robot_pose"]
        assert (
            math.dist((x, y), scenario.robot.start)
            <= math.hypot(*scenario.robot.start_jitter) + 1e-4
        )
    for _ in range(5):
        obs, _, _, _, info = env.step(info["expert_action"])
    assert np.all(np.isfinite(obs["waypoint"]))
    assert env.task_settings["task.max_steps"] == scenario.max_steps


def test_scripted_people_follow_their_waypoints_and_wait_and_stand() -> None:
    s = Scenario.from_dict(
        {
            "name": "walk",
            "map": {"draw": "room", "length": 12, "width": 8},
            "robot": {"start": [1.0, 1.0], "goal": [2.0, 1.0]},
            "people": [
                {"start": [3.0, 4.0], "waypoints": [[8.0, 4.0, 2.0], [8.0, 7.0]], "speed": 1.0, "delay": 1.0},
                {"start": [10.0, 1.5], "behaviour": "stand"},
                {"start": [5.0, 6.5], "waypoints": [[7.0, 6.5], [5.0, 6.5]], "speed": 1.2, "end": "loop"},
            ],
            "time_limit": 60,
        }
    )  # fmt: skip
    env = make_vector_env(1, **s.env_settings())
    env.reset(seed=0)
    track = []
    for _ in range(200):
        env.step(np.zeros((1, 2), np.float32))  # the robot stays put, far from everyone
        track.append(env.pedestrians(0)[:, :2].copy())
    p = np.array(track)
    assert np.allclose(p[5, 0], [3.0, 4.0], atol=0.05), "stands during its start delay"
    at_first = int(np.argmax(np.hypot(*(p[:, 0] - [8.0, 4.0]).T) < 0.2))
    assert 40 < at_first < 80
    assert np.hypot(*(p[at_first + 12, 0] - [8.0, 4.0])) < 0.3, "waits there 2 s"
    assert np.hypot(*(p[-1, 0] - [8.0, 7.0])) < 0.3, "ends at its last waypoint"
    assert np.all(np.hypot(*(p[:, 1] - [10.0, 1.5]).T) < 0.05), "the standing person stands"
    # the loop goes back and forth between x = 5 and x = 7
    x = p[:, 2, 0]
    assert x.max() > 6.6
    assert (np.diff(np.sign(np.diff(x[x > 0]))) != 0).sum() >= 2


def test_an_episode_source_draws_the_same_episode_whatever_the_actions() -> None:
    def source(world: int, rng: np.random.Generator) -> EpisodeSpec:
        y = float(rng.uniform(0.8, 1.6))
        return EpisodeSpec((1.0, y, 0.0), (11.0, y), ({"start": (8.0, y), "speed": 1.0},))

    m = draw_map({"draw": "corridor", "length": 12})
    starts = []
    for scale in (0.0, 1.0):
        env = HospitalNavVectorEnv(2, map=m, n_pedestrians=1, episodes=source)
        env.reset(seed=5)
        for _ in range(3):
            env.step(np.full((2, 2), scale, np.float32))
        starts.append([env.scripts(i)[0]["start"] for i in range(2)])
    assert starts[0] == starts[1]
    with pytest.raises(ConfigError, match="'route' does not apply"):
        env.reset(options={"route": ("a", "b")})


def test_docs_show_every_shipped_scenario_with_its_picture() -> None:
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    doc = (root / "docs" / "benchmark.md").read_text()
    for suite in SUITES:
        for s in load_suite(suite):
            assert f"(`{s.name}`)" in doc, (
                f"docs/benchmark.md lacks {s.name}: run tools/benchmark_docs.py"
            )
            assert (root / "docs" / "benchmark" / suite / f"{s.name}.png").exists(), s.name
