"""The simulated world: pedestrian dynamics, walls, determinism, the robot's drive and
contacts, distances, and input validation.

Tolerances come from the physics: the control period is 0.1 s, the robot accelerates at most
2.5 m/s^2 and 3.2 rad/s^2, bodies are 0.25 m discs, and rapier resolves contacts with a small
allowed penetration (we allow 2 cm).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import nav_core
from nav_core.errors import ConfigError
from nav_core.world import static_map

DT = 0.1
"""Control period [s]."""
R_ROBOT = 0.25
"""Robot footprint radius [m]."""
R_PED = 0.25
"""Pedestrian radius [m]."""
ACC_V, ACC_W = 2.5, 3.2
"""Acceleration limits [m/s^2], [rad/s^2]."""
PENETRATION = 0.02
"""Largest overlap we accept between touching rigid bodies [m]."""
DT_SUB = 0.05
"""Physics substep (0.1 s control period / 2 substeps) [s]: without continuous collision
detection a body can move ``v * DT_SUB`` into a wall before the solver sees the contact."""


def room6x4_wall_distance(x: float, y: float) -> float:
    """Distance [m] from (x, y) to the nearest inside face of the 6 x 4 m room's walls."""
    return min(x - 0.2, 6.2 - x, y - 0.2, 4.2 - y)


# -- pedestrians ------------------------------------------------------------------------------


@pytest.mark.parametrize("tau", [0.5, 1.0])
def test_a_lone_pedestrian_relaxes_to_its_desired_speed(
    room_20x20: nav_core.GridMap, tau: float
) -> None:
    """v(t) = v0 (1 - exp(-t / tau)) from rest: fit tau from the speed curve."""
    config = {} if tau == 0.5 else {"crowd.tau": tau}
    w = nav_core.World(room_20x20, n_pedestrians=1, seed=0, config=config)
    w.reset((1.0, 1.0, 0.0), (2.0, 2.0))  # robot > 10 m away: no interaction
    v0 = 1.2
    # 5.8 m from the west wall (beyond the 4 m force cutoff), heading east.
    w.set_pedestrian(0, (6.0, 10.2), (0.0, 0.0), goal=(19.5, 10.2), desired_speed=v0)
    assert w.desired_speeds()[0] == pytest.approx(v0)
    t, speed = [], []
    for k in range(round(6 * tau / DT)):
        w.step(0.0, 0.0)
        _, _, vx, vy = w.pedestrians()[0]
        t.append((k + 1) * DT)
        speed.append(math.hypot(vx, vy))
        assert abs(vy) < 1e-3 * v0  # straight at the goal
        assert vx >= 0
    t_arr, s_arr = np.array(t), np.array(speed)
    assert np.all(np.diff(s_arr) > 0)  # monotone approach, no overshoot
    assert s_arr.max() <= v0 * (1 + 1e-4)
    assert s_arr[-1] == pytest.approx(v0 * (1 - math.exp(-6)), rel=0.01)
    # -ln(1 - v/v0) = t / tau: least squares through the origin, on the informative part.
    use = s_arr < 0.95 * v0
    y_lin = -np.log(1 - s_arr[use] / v0)
    tau_fit = float(np.sum(t_arr[use] ** 2) / np.sum(t_arr[use] * y_lin))
    assert tau_fit == pytest.approx(tau, rel=0.15)


def test_two_pedestrians_pass_head_on_without_overlapping(corridor: nav_core.GridMap) -> None:
    w = nav_core.World(corridor, n_pedestrians=2, seed=4)
    w.reset((19.5, 1.4, 0.0), (19.0, 1.4))  # robot parked > 4 m beyond where they walk
    # Head-on along a 2.4 m corridor, 10 cm apart laterally (a perfectly symmetric pair is a
    # genuine equilibrium of the model).
    w.set_pedestrian(0, (2.0, 1.45), (1.2, 0.0), goal=(13.0, 1.45), desired_speed=1.3)
    w.set_pedestrian(1, (12.0, 1.35), (-1.2, 0.0), goal=(1.0, 1.35), desired_speed=1.3)
    sm = static_map(corridor)
    min_gap = np.inf
    for _ in range(200):
        w.step(0.0, 0.0)
        (x0, y0, *_), (x1, y1, *_) = w.pedestrians()
        d = math.hypot(x1 - x0, y1 - y0)
        min_gap = min(min_gap, d)
        assert d >= 2 * R_PED - PENETRATION, f"overlap: centres {d:.3f} m apart"
        for x, y in ((x0, y0), (x1, y1)):
            assert sm.obstacle_distance(x, y) >= R_PED - 0.05
        if x0 > 11.5 and x1 < 2.5:
            break
    else:
        pytest.fail(f"they did not get past each other: x0 = {x0:.2f}, x1 = {x1:.2f}")
    assert min_gap < 1.5  # they really met (and passed in the 2.4 m corridor)


@pytest.mark.parametrize("evasion", [1.0, 0.0])
def test_a_pedestrian_steps_round_a_parked_robot_on_its_right(
    room_20x20: nav_core.GridMap, evasion: float
) -> None:
    """Walking straight at the robot, a pedestrian sidesteps (to its right) and gets past;
    with radial repulsion alone (no evasion) it stands facing the robot instead."""
    w = nav_core.World(room_20x20, n_pedestrians=1, seed=0, config={"crowd.robot_evasion": evasion})
    w.reset((10.0, 10.2, 0.0), (11.0, 10.2))
    w.set_pedestrian(0, (5.0, 10.2), (0.0, 0.0), goal=(15.0, 10.2), desired_speed=1.2)
    passed = False
    for _ in range(150):  # 15 s
        w.step(0.0, 0.0)
        x, y, *_ = w.pedestrians()[0]
        passed = x > 11.0
        if passed:
            break
    if evasion > 0:
        assert passed, f"stuck at ({x:.2f}, {y:.2f})"
        assert y < 10.2  # walking east, its right is -y
    else:
        assert not passed


@pytest.mark.parametrize(
    ("n_pedestrians", "robot_drives"), [(12, False), (30, False), (30, True)],
    ids=["12-parked", "30-parked", "30-robot-pushing"],
)  # fmt: skip
def test_no_pedestrian_ever_crosses_a_wall(
    hospital: nav_core.GridMap, n_pedestrians: int, robot_drives: bool
) -> None:
    """1500 steps (150 s); with `robot_drives` the robot wanders at random, bumping people."""
    places = list(hospital.places.values())
    w = nav_core.World(hospital, n_pedestrians=n_pedestrians, seed=n_pedestrians)
    w.reset((*places[0], 0.0), places[1])
    sm = static_map(hospital)
    actions = random_actions(n_pedestrians, 1500) if robot_drives else np.zeros((1500, 2))
    travelled = np.zeros(n_pedestrians)
    prev = w.pedestrians()[:, :2].copy()
    for step, (v, om) in enumerate(actions):
        w.step(v, om)
        peds = w.pedestrians()
        for i, (x, y, _, _) in enumerate(peds):
            where = f"step {step}: pedestrian {i} at ({x:.2f}, {y:.2f})"
            assert hospital.is_free(float(x), float(y)), f"{where} is in a wall"
            clearance = sm.obstacle_distance(float(x), float(y))
            assert clearance >= R_PED - 0.05, f"{where} is {clearance:.3f} m from a wall"
        rx, ry, _ = w.robot_pose()
        assert hospital.is_free(rx, ry)
        assert sm.obstacle_distance(rx, ry) >= R_ROBOT - 1.5 * DT_SUB - 0.002
        travelled += np.hypot(*(peds[:, :2] - prev).T)
        prev = peds[:, :2].copy()
    # Not vacuous: the crowd walked (150 s at the mean 1.34 m/s would be 200 m each).
    assert np.median(travelled) > 0.4 * 1.34 * 150


# -- determinism ------------------------------------------------------------------------------


def snapshot(w: nav_core.World) -> tuple[np.ndarray, ...]:
    """Everything observable about a world, as arrays."""
    return (
        w.scan().copy(),
        w.costmap().copy(),
        np.array(w.robot_pose(), dtype=np.float32),
        np.array(w.robot_velocity(), dtype=np.float32),
        w.pedestrians().copy(),
        np.array([w.min_obstacle_distance(), w.contact_wall, w.contact_person, w.time]),
    )


def assert_same(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> None:
    """Bit-identical snapshots (inf compares equal to inf)."""
    for x, y in zip(a, b, strict=True):
        assert x.dtype == y.dtype
        assert x.tobytes() == y.tobytes()


def random_actions(seed: int, n: int) -> np.ndarray:
    """n actions (v, w) spanning the whole command range and a bit beyond."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.7, 1.7, n), rng.uniform(-1.7, 1.7, n)])


@pytest.mark.parametrize("noise", [0.0, 0.02])
def test_same_seed_same_actions_bit_identical(hospital: nav_core.GridMap, noise: float) -> None:
    """Also with lidar noise, which draws from the world's random stream every step."""
    places = list(hospital.places.values())
    config = {"lidar.noise_std": noise}
    a = nav_core.World(hospital, n_pedestrians=12, seed=11, config=config)
    b = nav_core.World(hospital, n_pedestrians=12, seed=11, config=config)
    for w in (a, b):
        w.reset((*places[2], 0.3), places[5])
    assert_same(snapshot(a), snapshot(b))
    for v, om in random_actions(0, 200):
        a.step(v, om)
        b.step(v, om)
        assert_same(snapshot(a), snapshot(b))
    assert a.time == pytest.approx(20.0, abs=1e-3)


def test_different_seeds_differ(hospital: nav_core.GridMap) -> None:
    places = list(hospital.places.values())
    a = nav_core.World(hospital, n_pedestrians=12, seed=1)
    b = nav_core.World(hospital, n_pedestrians=12, seed=2)
    for w in (a, b):
        w.reset((*places[2], 0.0), places[5])
    assert not np.array_equal(a.pedestrians(), b.pedestrians())
    assert not np.array_equal(a.desired_speeds(), b.desired_speeds())


def test_reset_with_a_seed_forgets_the_history(hospital: nav_core.GridMap) -> None:
    places = list(hospital.places.values())
    pose, goal = (*places[3], -1.0), places[7]
    fresh = nav_core.World(hospital, n_pedestrians=12, seed=0)
    fresh.reset(pose, goal, seed=5)
    used = nav_core.World(hospital, n_pedestrians=12, seed=99)
    used.reset((*places[1], 0.0), places[4])
    for v, om in random_actions(1, 120):
        used.step(v, om)
    used.reset(pose, goal, seed=5)
    assert used.time == 0.0
    assert_same(snapshot(fresh), snapshot(used))
    for v, om in random_actions(2, 60):
        fresh.step(v, om)
        used.step(v, om)
        assert_same(snapshot(fresh), snapshot(used))


def test_batch_world_equals_independent_worlds(hospital: nav_core.GridMap) -> None:
    places = list(hospital.places.values())
    seeds = [21, 8]
    batch = nav_core.BatchWorld(hospital, seeds, n_pedestrians=12)
    assert len(batch) == 2
    singles = [nav_core.World(hospital, n_pedestrians=12, seed=s) for s in seeds]
    poses = [(*places[0], 0.0), (*places[6], 2.0)]
    for i, (w, pose) in enumerate(zip(singles, poses, strict=True)):
        batch.reset(i, pose, places[4])
        w.reset(pose, places[4])
    acts = np.stack([random_actions(3, 150), random_actions(4, 150)], axis=1).astype(np.float32)
    for k in range(150):
        batch.step(acts[k])
        for i, w in enumerate(singles):
            w.step(float(acts[k, i, 0]), float(acts[k, i, 1]))
        assert np.array_equal(batch.scans(), np.stack([w.scan() for w in singles]))
        assert np.array_equal(batch.costmaps(), np.stack([w.costmap() for w in singles]))
        poses_single = np.array([w.robot_pose() for w in singles], dtype=np.float32)
        assert batch.robot_poses().tobytes() == poses_single.tobytes()
        dist_single = np.array([w.min_obstacle_distance() for w in singles], dtype=np.float32)
        assert batch.min_obstacle_distances().tobytes() == dist_single.tobytes()
    # The two worlds are not copies of each other.
    assert not np.array_equal(batch.scans()[0], batch.scans()[1])


# -- the robot's drive ------------------------------------------------------------------------


@pytest.fixture
def open_world(room_20x20: nav_core.GridMap) -> nav_core.World:
    """An empty 20 x 20 m room, no people, robot at rest in the middle heading 0.6 rad."""
    w = nav_core.World(room_20x20, n_pedestrians=0, seed=0)
    w.reset((8.0, 8.0, 0.6), (15.0, 15.0))
    return w


def test_linear_velocity_ramps_at_the_acceleration_limit(open_world: nav_core.World) -> None:
    w = open_world
    x0, y0, th0 = w.robot_pose()
    for k in range(1, 11):
        w.step(1.5, 0.0)
        v, om = w.robot_velocity()
        assert v == pytest.approx(min(ACC_V * DT * k, 1.5), abs=1e-4)
        assert om == 0.0
    x, y, th = w.robot_pose()
    assert th == pytest.approx(th0, abs=1e-6)
    # Straight along the heading.
    assert math.atan2(y - y0, x - x0) == pytest.approx(th0, abs=1e-4)
    # Distance: 0.6 s at 2.5 m/s^2 then 0.4 s at 1.5 m/s; a discrete ramp deviates by at most
    # a * dt * t_ramp / 2 from the continuous one.
    exact = 0.5 * ACC_V * 0.6**2 + 1.5 * 0.4
    assert math.hypot(x - x0, y - y0) == pytest.approx(exact, abs=ACC_V * DT * 0.6 / 2)
    # Braking is limited too.
    for k in range(1, 7):
        w.step(0.0, 0.0)
        assert w.robot_velocity()[0] == pytest.approx(max(1.5 - ACC_V * DT * k, 0.0), abs=1e-4)


def test_angular_velocity_ramps_at_the_acceleration_limit(open_world: nav_core.World) -> None:
    w = open_world
    th_prev = w.robot_pose()[2]
    for k in range(1, 9):
        w.step(0.0, -1.5)
        v, om = w.robot_velocity()
        assert om == pytest.approx(-min(ACC_W * DT * k, 1.5), abs=1e-4)
        assert v == pytest.approx(0.0, abs=1e-6)
        th = w.robot_pose()[2]
        # Per step the heading turns by between the start and end rates times dt.
        dth = (th - th_prev + math.pi) % (2 * math.pi) - math.pi
        lo, hi = sorted((-min(ACC_W * DT * (k - 1), 1.5) * DT, om * DT))
        assert lo - 1e-5 <= dth <= hi + 1e-5
        th_prev = th
    x, y, _ = w.robot_pose()
    assert math.hypot(x - 8.0, y - 8.0) < 1e-4  # turning on the spot


@pytest.mark.parametrize(
    ("command", "expected"),
    [((9.0, 0.0), (1.5, 0.0)), ((-9.0, 0.0), (-0.5, 0.0)), ((0.0, 9.0), (0.0, 1.5)),
     ((0.0, -9.0), (0.0, -1.5)), ((1.0, 0.0), (1.0, 0.0)), ((-0.3, 0.0), (-0.3, 0.0)),
     ((0.0, 0.7), (0.0, 0.7))],
)  # fmt: skip
def test_velocity_is_clipped_to_the_limits(
    open_world: nav_core.World, command: tuple[float, float], expected: tuple[float, float]
) -> None:
    for _ in range(12):  # 1.2 s: enough to reach any limit at these accelerations
        open_world.step(*command)
    v, om = open_world.robot_velocity()
    assert v == pytest.approx(expected[0], abs=1e-4)
    assert om == pytest.approx(expected[1], abs=1e-4)


def test_velocity_holds_the_command_while_turning(open_world: nav_core.World) -> None:
    for _ in range(12):
        open_world.step(9.0, 9.0)
    v, om = open_world.robot_velocity()
    assert om == pytest.approx(1.5, abs=1e-4)
    assert v == pytest.approx(1.5, abs=1e-4)


# -- contacts ---------------------------------------------------------------------------------


WALL_CASES = pytest.mark.parametrize(
    ("heading", "config", "v_max"),
    [(0.0, {}, 1.5), (0.35, {}, 1.5), (0.0, {"robot.v_max": 6.0, "robot.acc_v": 60.0}, 6.0)],
    ids=["head-on", "oblique", "fast"],
)
START_X = np.arange(4.5, 5.0, 0.01)
"""Start positions [m] 1.2 to 1.7 m from the east wall face (x = 6.2): every arrival phase
relative to the 5 cm substep at 1.5 m/s."""


@WALL_CASES
def test_driving_into_a_wall_contacts_it_and_never_passes(
    room_6x4: nav_core.GridMap, heading: float, config: dict[str, float], v_max: float
) -> None:
    w = nav_core.World(room_6x4, n_pedestrians=0, seed=0, config=config)
    sm = static_map(room_6x4)
    for x0 in START_X:
        w.reset((float(x0), 2.2, heading), (1.0, 1.0))
        touched = False
        for step in range(40):
            w.step(9.0, 0.0)
            x, y, _ = w.robot_pose()
            clearance = sm.obstacle_distance(x, y)
            where = f"start x {x0:.2f}, step {step}: robot at ({x:.3f}, {y:.3f})"
            assert room_6x4.is_free(x, y), f"{where} is in a wall"
            assert x <= 6.2, f"{where} went through the wall"
            # Discrete-time bound on the overlap (see DT_SUB), plus rapier's slop.
            assert clearance >= R_ROBOT - v_max * DT_SUB - 0.002, f"{where}: {clearance:.3f} m"
            expected = max(clearance - R_ROBOT, 0.0)
            assert w.min_obstacle_distance() == pytest.approx(expected, abs=1e-5)
            if w.min_obstacle_distance() > 0.05:
                assert not w.contact_wall, f"{where}: contact {clearance:.3f} m away"
            touched |= w.contact_wall
            assert not w.contact_person
        assert touched, f"start x {x0:.2f}: never touched the wall"
        assert w.contact_wall  # still pressing against it
        assert w.min_obstacle_distance() < PENETRATION
        assert sm.obstacle_distance(*w.robot_pose()[:2]) >= R_ROBOT - PENETRATION  # pushed out


@WALL_CASES
def test_an_overlap_with_a_wall_is_reported_in_the_same_step(
    room_6x4: nav_core.GridMap, heading: float, config: dict[str, float], v_max: float
) -> None:
    w = nav_core.World(room_6x4, n_pedestrians=0, seed=0, config=config)
    sm = static_map(room_6x4)
    for x0 in START_X:
        w.reset((float(x0), 2.2, heading), (1.0, 1.0))
        for step in range(40):
            w.step(9.0, 0.0)
            overlap = R_ROBOT - sm.obstacle_distance(*w.robot_pose()[:2])
            where = f"start x {x0:.2f}, step {step}: overlap {overlap:.4f} m"
            # rapier resolves a penetration over its substeps: at most one substep's travel.
            assert overlap <= v_max * 0.05 + 0.002, where
            if overlap > 0.005:
                assert w.contact_wall, where


def test_driving_into_a_pedestrian_contacts_them(room_20x20: nav_core.GridMap) -> None:
    w = nav_core.World(room_20x20, n_pedestrians=1, seed=0)
    w.reset((5.0, 10.2, 0.0), (15.0, 10.2))
    # A person who stands still (desired speed 0), 2.5 m ahead.
    w.set_pedestrian(0, (7.5, 10.2), (0.0, 0.0), goal=(19.0, 19.0), desired_speed=0.0)
    assert w.min_person_distance() == pytest.approx(2.5 - R_ROBOT - R_PED, abs=1e-5)
    touched_at = None
    for step in range(40):
        w.step(1.5, 0.0)
        d = w.min_person_distance()
        assert d == pytest.approx(w.min_obstacle_distance(), abs=1e-6)  # walls are far
        assert not w.contact_wall
        if d > 0.05:
            assert not w.contact_person, f"step {step}: contact while {d:.3f} m away"
        if w.contact_person:
            touched_at = step
            assert d < PENETRATION
            break
    assert touched_at is not None, "the robot never touched the person"


# -- distances --------------------------------------------------------------------------------


@pytest.mark.parametrize("pos", [(3.2, 2.2), (1.0, 2.0), (5.8, 0.7), (0.5, 3.9), (0.4, 2.0)])
def test_min_obstacle_distance_in_a_known_room(
    room_6x4: nav_core.GridMap, pos: tuple[float, float]
) -> None:
    w = nav_core.World(room_6x4, n_pedestrians=0, seed=0)
    w.reset((*pos, 0.0), (3.0, 2.0))
    expected = max(room6x4_wall_distance(*pos) - R_ROBOT, 0.0)  # 0 when overlapping
    assert w.min_obstacle_distance() == pytest.approx(expected, abs=1e-4)
    assert w.min_person_distance() == math.inf


def test_min_distances_count_people(room_6x4: nav_core.GridMap) -> None:
    w = nav_core.World(room_6x4, n_pedestrians=1, seed=0)
    w.reset((3.2, 2.2, 0.0), (3.0, 2.0))
    walls = room6x4_wall_distance(3.2, 2.2) - R_ROBOT  # 1.75 m
    for dx, dy in ((2.5, 0.0), (0.0, 1.2), (-0.6, 0.5), (0.3, 0.0)):
        w.set_pedestrian(0, (3.2 + dx, 2.2 + dy), (0.0, 0.0))
        person = max(math.hypot(dx, dy) - R_ROBOT - R_PED, 0.0)  # 0 when overlapping
        assert w.min_person_distance() == pytest.approx(person, abs=1e-5)
        assert w.min_obstacle_distance() == pytest.approx(min(walls, person), abs=1e-5)


# -- validation -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "action", [(math.nan, 0.0), (0.0, math.nan), (math.inf, 0.0), (0.0, -math.inf)]
)
def test_non_finite_actions_raise_config_error(
    open_world: nav_core.World, action: tuple[float, float]
) -> None:
    before = snapshot(open_world)
    with pytest.raises(ConfigError, match="action"):
        open_world.step(*action)
    assert_same(snapshot(open_world), before)  # nothing moved


def test_non_finite_batch_actions_raise_config_error(room_6x4: nav_core.GridMap) -> None:
    b = nav_core.BatchWorld(room_6x4, [0, 1], n_pedestrians=0)
    with pytest.raises(ConfigError):
        b.step(np.array([[0.5, 0.0], [math.nan, 0.0]], dtype=np.float32))
    with pytest.raises(ConfigError, match="actions"):
        b.step(np.zeros((3, 2), dtype=np.float32))


def test_non_finite_reset_raises_config_error(open_world: nav_core.World) -> None:
    with pytest.raises(ConfigError):
        open_world.reset((math.nan, 8.0, 0.0), (15.0, 15.0))
    with pytest.raises(ConfigError):
        open_world.reset((8.0, 8.0, 0.0), (math.inf, 15.0))


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("robot.radiuss", 0.3),  # unknown key
        ("lidar", 1.0),  # a group, not a field
        ("robot.radius", -1.0),
        ("robot.radius", math.nan),
        ("robot.v_min", 5.0),  # above v_max
        ("lidar.n_beams", 2.5),  # not a whole number
        ("lidar.n_beams", 0),
        ("lidar.range_max", math.inf),
        ("timing.substeps", 0),
        ("crowd.tau", 0.0),
        ("costmap.inflation_radius", 0.1),  # below the inscribed radius
        ("planner.lethal_radius", -0.1),
    ],
)
def test_bad_config_raises_config_error_naming_the_key(
    room_6x4: nav_core.GridMap, key: str, value: float
) -> None:
    with pytest.raises(ConfigError, match=re.escape(key)):
        nav_core.World(room_6x4, n_pedestrians=0, seed=0, config={key: value})


def test_non_numeric_config_value_names_the_key(room_6x4: nav_core.GridMap) -> None:
    with pytest.raises(ConfigError, match=re.escape("robot.mass")):
        nav_core.World(room_6x4, 0, 0, config={"robot.mass": "heavy"})  # type: ignore[dict-item]
    with pytest.raises(ConfigError):
        nav_core.World(room_6x4, 0, 0, config=[("robot.mass", 1.0)])  # type: ignore[arg-type]


@pytest.mark.parametrize("n", [-1, 2.5, "3", 1001])
def test_bad_pedestrian_count_raises_config_error(room_6x4: nav_core.GridMap, n: object) -> None:
    with pytest.raises(ConfigError, match="n_pedestrians"):
        nav_core.World(room_6x4, n_pedestrians=n, seed=0)  # type: ignore[arg-type]


def test_default_config_round_trips(room_6x4: nav_core.GridMap) -> None:
    """Every default is accepted back as an override, and overrides take effect."""
    cfg = nav_core.default_config()
    assert cfg["robot.radius"] == pytest.approx(R_ROBOT)
    assert cfg["crowd.tau"] == pytest.approx(0.5)
    cfg.pop("crowd.n_pedestrians")  # given by the argument; both at once must agree
    nav_core.World(room_6x4, n_pedestrians=0, seed=0, config=cfg)
    with pytest.raises(ConfigError, match="n_pedestrians"):
        nav_core.World(room_6x4, n_pedestrians=0, seed=0, config={"crowd.n_pedestrians": 3})
    w = nav_core.World(room_6x4, 0, 0, config={"lidar.n_beams": 360})
    assert w.scan().shape == (360,)
    assert w.scan_angles()[1] == pytest.approx(2 * math.pi / 360)
