# ruff: noqa: E501 (the expected error messages are written out whole)
"""Conversations and queues at given spots (nav_core.gatherings, World/env set_gatherings, a
scenario's ``gatherings:``): an F-formation stays put facing its centre while others walk past,
a queue keeps its order, the robot goes around a conversation in a corridor, bad sections are
refused naming the file and the key, and nothing changes without them."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

import nav_core
from nav_core.env import EpisodeSpec, make_vector_env
from nav_core.errors import ConfigError
from nav_core.scenarios import Scenario, ScenarioError, load_scenario, load_suite

TALK = "reception_queue_and_corridor_talk"


def _room(crowd: int, config: dict | None = None, seed: int = 1) -> nav_core.World:
    grid = nav_core.empty_room(20, 10)
    return nav_core.World(grid, n_pedestrians=crowd, seed=seed, config=config)


def test_an_f_formation_stays_put_facing_its_centre_while_others_walk_past() -> None:
    w = _room(6)
    centre = (10.0, 5.0)
    w.set_gatherings({"conversations": [{"centre": centre, "size": 4, "radius": 0.7}]})
    w.reset(robot_pose=(1.0, 1.0, 0.0), goal=(1.0, 1.0), seed=4)
    ((c, members),) = w.conversations()
    assert members == [6, 7, 8, 9]
    assert np.allclose(c, centre)
    spots = w.pedestrians()[members, :2].copy()
    assert np.allclose(np.hypot(*(spots - centre).T), 0.7, atol=1e-4)
    # one of the crowd is sent straight through the o-space, there and back
    w.set_pedestrian(0, (3.0, 5.05), (0.0, 0.0), goal=(17.0, 5.0), desired_speed=1.3)
    moved, facing, closest, reached = 0.0, 0.0, math.inf, 0.0
    for step in range(300):
        if step == 150:
            w.set_pedestrian(0, w.pedestrians()[0, :2], (0.0, 0.0), goal=(3.0, 4.95))
        w.step(0.0, 0.0)
        p, h = w.pedestrians(), w.pedestrian_headings()
        moved = max(moved, float(np.hypot(*(p[members, :2] - spots).T).max()))
        if step >= 10:
            want = np.arctan2(centre[1] - p[members, 1], centre[0] - p[members, 0])
            off = np.abs((h[members] - want + np.pi) % (2 * np.pi) - np.pi)
            facing = max(facing, float(off.max()))
        closest = min(closest, math.dist(p[0, :2], centre))
        reached = max(reached, float(p[0, 0]))
    print(f"members moved {moved:.3f} m, faced {facing:.3f} rad off, passer-by {closest:.2f} m")
    assert reached > 16.0, "the passer-by never got past the conversation"
    assert moved < 0.2
    assert facing < 0.2
    assert closest > 0.7 + 0.3


def test_members_standing_by_a_wall_stay_on_their_circle() -> None:
    """The corridor conversation of the hospital suite stands 0.25 m from the north wall: its
    members are not pushed off their spots into the o-space (standing people feel no wall
    force), whatever the circle's turn."""
    w = nav_core.World(nav_core.hospital_map(), n_pedestrians=0, seed=0)
    centre = (15.5, 13.1)
    w.set_gatherings({"conversations": [{"centre": centre, "size": 3, "radius": 0.55}]})
    for seed in range(3):
        w.reset(robot_pose=(24.0, 12.5, 0.0), goal=(30.0, 12.5), seed=seed)
        spots = w.pedestrians()[:, :2].copy()
        for _ in range(100):
            w.step(0.0, 0.0)
        moved = np.hypot(*(w.pedestrians()[:, :2] - spots).T)
        assert moved.max() < 0.01, (seed, moved)
        assert np.allclose(np.hypot(*(spots - centre).T), 0.55, atol=1e-4)


def test_a_queue_keeps_its_order() -> None:
    w = _room(8, {"crowd.queues.join_rate": 0.5})
    w.set_gatherings(
        {
            "queues": [
                {
                    "head": (10.0, 9.0),
                    "direction": -90,
                    "length": 4,
                    "spacing": 0.9,
                    "service_time": 4.0,
                }
            ]
        }
    )
    placed = w.gatherings()["queues"][0]
    assert np.allclose(placed["direction"], (0.0, -1.0), atol=1e-6)
    w.reset(robot_pose=(1.0, 1.0, 0.0), goal=(1.0, 1.0), seed=3)
    line = w.queues()[0]
    assert line == [8, 9, 10, 11]
    assert np.allclose(w.pedestrians()[line, 1], [9.0, 8.1, 7.2, 6.3], atol=1e-4)
    served = 0
    for _ in range(1200):
        before = w.queues()[0]
        w.step(0.0, 0.0)
        after = w.queues()[0]
        # people leave at the head only and join at the tail only: the others keep their order
        k = len(before) - len(set(before) & set(after))
        assert after[: len(before) - k] == before[k:], (before, after)
        served += k
    events = w.queue_events()
    joined = [person for _, _, person, done in events if not done]
    left = [person for _, _, person, done in events if done]
    print(f"served {served}: joined {joined}, served {left}")
    assert served >= 8
    assert left == joined[: len(left)]


def test_the_env_places_gatherings_at_named_places_and_checks_them() -> None:
    env = nav_core.HospitalNavEnv(n_pedestrians=3)
    env.set_gatherings(
        {
            "conversations": [{"centre": "junction", "size": 3}],
            "queues": [{"head": "nurse_desk", "length": 2}],
        }
    )
    placed = env.gatherings()
    assert np.allclose(placed["conversations"][0]["centre"], env.grid_map.places["junction"])
    assert "direction" in placed["queues"][0]
    assert placed["queues"][0]["spacing"] == pytest.approx(0.8)
    env.reset(seed=2)
    assert env.scene()["pedestrians"].shape[0] == 3 + 3 + 2
    for gatherings, message in [
        (
            {"conversations": [{"centre": "cafeteria", "size": 3}]},
            "conversations[0].centre: unknown place 'cafeteria'; the map's places: corridor_centre, ",
        ),
        (
            {"conversations": [{"centre": (80.0, 5.0), "size": 3}]},
            "conversations[0].centre: the circle of 3 people (0.46 m) at (80, 5) is outside the map",
        ),
        (
            {"conversations": [{"centre": (0.1, 0.1), "size": 2}]},
            "conversations[0].centre: the circle of 2 people (0.40 m) at (0.1, 0.1) is inside an obstacle",
        ),
        (
            {"conversations": [{"centre": (24.3, 12.5), "size": 6}]},
            "conversations[0].size: got 6, expected 2..=5",
        ),
        (
            {
                "queues": [
                    {"head": "reception", "length": 4, "direction": (0.0, 1.0), "spacing": 1.5}
                ]
            },
            "queues[0]: place ",
        ),
        (
            {"queues": [{"head": "reception", "length": 0}]},
            "queues[0].length: got 0, expected 1..=50",
        ),
        ({"queues": [{"head": "reception"}]}, "queues[0].length: missing; expected 1 to 50 people"),
        (
            {"queues": [{"head": "reception", "length": 2, "line": 3}]},
            "queues[0].line: unknown key; expected one of head, direction, length, spacing, service_time",
        ),
        ({"tables": []}, "tables: unknown key; expected conversations, queues"),
    ]:
        with pytest.raises(ConfigError) as err:
            env.set_gatherings(gatherings)
        assert str(err.value).startswith(message), str(err.value)
    # a refused call leaves the world's gatherings as they were
    assert env.gatherings() == placed
    env.set_gatherings(None)
    assert env.gatherings() == {"conversations": [], "queues": []}


def test_without_gatherings_episodes_are_unchanged() -> None:
    s = next(x for x in load_suite("hospital") if x.name == "corridor_visitors")
    assert s.gatherings == {}
    assert s.sample(np.random.default_rng(0)).gatherings is None

    def run(empty: bool) -> np.ndarray:
        def source(world: int, rng: np.random.Generator) -> EpisodeSpec:
            spec = s.sample(rng)
            if empty:  # an explicit "none" takes the same path as no section
                spec = EpisodeSpec(
                    **{**spec.__dict__, "gatherings": {"conversations": [], "queues": []}}
                )
            return spec

        env = make_vector_env(2, **{**s.env_settings(), "episodes": source})
        _, info = env.reset(seed=7)
        for _ in range(40):
            _, _, _, _, info = env.step(info["expert_action"])
        return np.stack([env.pedestrians(i) for i in range(2)])

    assert np.array_equal(run(False), run(True))


def test_the_robot_goes_around_a_conversation_in_the_corridor() -> None:
    s = next(x for x in load_suite("hospital") if x.name == TALK)
    centre = tuple(s.gatherings["conversations"][0]["centre"])
    n = 3
    env = make_vector_env(n, **s.env_settings())
    _, info = env.reset(seed=21)
    first = len(s.people) + s.crowd  # the conversation's people, then the queue's
    radius = float(env.gatherings(0)["conversations"][0]["radius"])
    reach = env.robot_radius + float(env.settings["crowd.radius"])
    gap = np.full(n, np.inf)
    passed_south = np.zeros(n, bool)
    far = np.full(n, -np.inf)
    done = np.zeros(n, bool)
    for _ in range(s.max_steps):
        _, _, term, trunc, info = env.step(info["expert_action"])
        poses = env.robot_poses()
        for i in range(n):
            if done[i]:
                continue
            members = env.pedestrians(i)[first : first + 3, :2]
            x, y, _ = poses[i]
            far[i] = max(far[i], x)
            gap[i] = min(gap[i], float(np.hypot(*(members - (x, y)).T).min()) - reach)
            if abs(x - centre[0]) < 0.1:
                passed_south[i] = y < centre[1] - radius  # not through the o-space
        done |= term | trunc
        if done.all():
            break
    print(
        f"closest robot-member gap per episode {np.round(gap, 3)} m, reached x {np.round(far, 1)}"
    )
    # DWA may stall in front of the group (its local goal, on the global path, lies in the
    # members' inflated cells: no legal trajectory), so not every episode gets past; every one
    # that does went round it on its free side
    past = far > centre[0] + 2.0
    assert past.sum() >= 2, "the robot did not get past the conversation"
    assert passed_south[past].all(), "the robot did not pass the conversation on its free side"
    # no contact: the footprints never touched (the lane beside it is 1.3 m for a 0.5 m robot)
    assert (gap > 0.0).all(), f"the robot touched a member ({gap.min():.3f} m)"


GOOD = {
    "name": "x",
    "map": {"draw": "corridor", "length": 14, "width": 3.0},
    "robot": {"start": [1.0, 1.0], "goal": [13.0, 1.0]},
    "gatherings": {
        "conversations": [{"centre": [7.0, 2.1], "size": 2}],
        "queues": [{"head": [13.5, 2.5], "direction": [-1, 0], "length": 3}],
    },
}


def test_a_gatherings_section_round_trips_and_reaches_the_episodes(tmp_path) -> None:
    f = tmp_path / "g.yaml"
    f.write_text(yaml.safe_dump(GOOD))
    s = load_scenario(f)
    assert s.gatherings == GOOD["gatherings"]
    assert Scenario.from_dict(s.to_dict()) == s
    spec = s.sample(np.random.default_rng(0))
    assert spec.gatherings == s.placed_gatherings
    env = make_vector_env(1, **s.env_settings())
    env.reset(seed=0)
    assert env.pedestrians(0).shape[0] == 2 + 3


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("gatherings", [1], "gatherings: expected a mapping with keys conversations, queues, got [1]"),
        ("gatherings.conversations.0.size", 7, "gatherings.conversations[0].size: got 7, expected 2..=5"),
        ("gatherings.conversations.0.size", "two", "gatherings.conversations[0].size: expected an integer >= 0, got two"),
        ("gatherings.conversations.0.radius", 3.0, "gatherings.conversations[0].radius: got 3, expected 0.25 to 1.00 m for 2 people"),
        ("gatherings.conversations.0.centre", [7.0, 2.9], "gatherings.conversations[0].centre: the circle of 2 people (0.40 m) at (7, 2.9) is too near an obstacle"),
        ("gatherings.conversations.0.centre", [30.0, 1.0], "gatherings.conversations[0].centre: the circle of 2 people (0.40 m) at (30, 1) is outside the map"),
        ("gatherings.conversations.0.centre", "reception", "gatherings.conversations[0].centre: unknown place 'reception'; the map's places: none (give (x, y) [m])"),
        ("gatherings.conversations.0.centre", [1.3, 1.4], "gatherings.conversations[0]: a member's spot comes within 0.10 m of robot.start (1, 1)"),
        ("gatherings.conversations.0.talk", 1, "gatherings.conversations[0].talk: unknown key; expected one of centre, size, radius, duration"),
        ("gatherings.queues.0.length", 0, "gatherings.queues[0].length: got 0, expected 1..=50"),
        ("gatherings.queues.0.direction", [0, 0], "gatherings.queues[0].direction: got [0.0, 0.0], expected a non-zero (dx, dy)"),
        ("gatherings.queues.0.direction", [1, 0], "gatherings.queues[0]: place 1 in line at (14.3, 2.5) is outside the map"),
        ("gatherings.queues.0.spacing", 5, "gatherings.queues[0].spacing: got 5, expected 0.3 to 3 m"),
        ("gatherings.queues.0.head", [12.8, 1.0], "gatherings.queues[0]: a member's spot comes within"),
    ],
)  # fmt: skip
def test_a_bad_gatherings_section_names_the_file_and_the_key(
    path: str, value: object, message: str, tmp_path
) -> None:
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    *head, last = path.split(".")
    node = data
    for k in head:
        node = node[int(k)] if isinstance(node, list) else node[k]
    node[int(last) if isinstance(node, list) else last] = value
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError) as err:
        load_scenario(f)
    assert str(err.value).startswith(f"{f} (scenario 'x'): {message}"), str(err.value)
