"""The ROS-free control chain of the navigator (nav_core_robot.controller)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="ROS 2 Jazzy wheels (ros-jazzy-*) are not installed")

from nav_core.supervisor import Mode, Supervisor
from nav_core_robot import convert
from nav_core_robot.controller import ControllerConfig, NavigationController

N = 720
ANGLE_MIN = -math.pi
ANGLE_INC = 2 * math.pi / N


def _scan(ranges: np.ndarray) -> convert.ScanData:
    return convert.scan_to_numpy(convert.scan_from_numpy(ranges, ANGLE_MIN, ANGLE_INC, 10.0))


def _open_scan() -> convert.ScanData:
    return _scan(np.full(N, np.inf, np.float32))


def _wall_ahead(distance: float) -> convert.ScanData:
    """A wall perpendicular to the heading, ``distance`` [m] ahead of the lidar."""
    a = ANGLE_MIN + ANGLE_INC * np.arange(N)
    with np.errstate(divide="ignore"):
        r = np.where(np.cos(a) > 1e-3, distance / np.cos(a), np.inf)
    r[r > 10.0] = np.inf
    return _scan(r.astype(np.float32))


PATH = np.stack([np.linspace(0.0, 6.0, 61), np.zeros(61)], axis=1)


def _controller() -> NavigationController:
    return NavigationController(ControllerConfig(), None, Supervisor())


def test_goal_reached_gives_zero() -> None:
    ctrl = _controller()
    ctrl.set_path(PATH)
    res = ctrl.step(_open_scan(), (5.8, 0.1, 0.0), (0.4, 0.0))
    assert res.goal_reached
    assert res.action == (0.0, 0.0)
    assert res.distance_to_goal == pytest.approx(math.hypot(0.2, 0.1))


def test_path_is_validated_and_required() -> None:
    ctrl = _controller()
    with pytest.raises(RuntimeError, match="no path"):
        ctrl.step(_open_scan(), (0.0, 0.0, 0.0), (0.0, 0.0))
    with pytest.raises(ValueError, match="at least one point"):
        ctrl.set_path(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="finite"):
        ctrl.set_path([[0.0, 0.0], [np.nan, 1.0]])
    ctrl.set_path(PATH)
    assert ctrl.goal == (6.0, 0.0)
    ctrl.clear_path()
    assert ctrl.goal is None


def test_progress_along_the_path_never_goes_back() -> None:
    ctrl = _controller()
    ctrl.set_path(PATH)
    res = ctrl.step(_open_scan(), (2.0, 0.0, 0.0), (0.0, 0.0))
    assert res.waypoint_robot[0] == pytest.approx(2.0, abs=0.11)  # the waypoint at x = 4 m
    res = ctrl.step(_open_scan(), (0.5, 0.0, 0.0), (0.0, 0.0))  # the robot was pushed back
    assert res.waypoint_robot[0] == pytest.approx(3.5, abs=0.11)  # still the one at x = 4 m


# --- the full chain: nav_core.ControlStep (the env's control step) and the supervisor


def test_open_space_runs_the_policy_within_limits() -> None:
    ctrl = _controller()
    ctrl.set_path(PATH)
    res = ctrl.step(_open_scan(), (0.0, 0.0, 0.0), (0.0, 0.0))
    assert not res.goal_reached
    assert res.mode == Mode.POLICY
    assert res.mode_name == "POLICY"
    assert res.min_distance == math.inf
    assert res.waypoint_robot[0] == pytest.approx(2.0, abs=0.11)  # 2 m ahead on the path
    assert res.waypoint_robot[1] == pytest.approx(0.0, abs=1e-6)
    assert res.action == res.policy_action
    v, w = res.action
    assert -0.5 <= v <= 1.5
    assert -1.5 <= w <= 1.5
    assert v > 0.0  # the way ahead is open


def test_obstacle_inside_the_critical_distance_backs_off() -> None:
    ctrl = _controller()
    ctrl.set_path(PATH)
    res = ctrl.step(_wall_ahead(0.3), (0.0, 0.0, 0.0), (0.3, 0.0))
    assert res.min_distance == pytest.approx(0.05, abs=1e-3)  # 0.3 m minus the 0.25 m radius
    assert res.min_distance < ctrl.supervisor.params.critical_distance
    assert res.mode == Mode.BACKOFF
    assert res.action == res.backoff_action
    assert res.action[0] <= 0.0  # never towards the wall


def test_obstacle_inside_the_radius_uses_the_safe_policy() -> None:
    ctrl = _controller()
    ctrl.set_path(PATH)
    sup = ctrl.supervisor
    # between the back-off distance and the fuzzy radius at 1.5 m/s
    r = sup.radius(1.5)
    d = 0.5 * (sup.params.critical_distance + r)
    res = ctrl.step(_wall_ahead(d + 0.25), (0.0, 0.0, 0.0), (1.5, 0.0))
    assert res.radius == pytest.approx(r)
    assert res.mode == Mode.SAFE
    assert res.action == res.safe_action
    assert res.safe_action[0] == pytest.approx(0.5)  # pure pursuit at 0.5 m/s


def test_the_action_aware_supervisor_judges_the_policys_command_on_the_real_scan() -> None:
    from nav_core.supervisor import SupervisorParams

    sup = Supervisor(SupervisorParams(command_horizon=0.3))
    d = 0.25  # inside the radius, outside the back-off band
    wall = _wall_ahead(d + 0.25)
    # A policy that drives along the wall (turning in place here) keeps control ...
    along = NavigationController(ControllerConfig(), lambda obs: np.array([0.0, 1.0]), sup)
    along.set_path(PATH)
    res = along.step(wall, (0.0, 0.0, 0.0), (0.0, 0.0))
    assert res.mode == Mode.POLICY
    assert res.action == pytest.approx((0.0, 1.0))
    # ... one that drives at it hands over to the safe layer.
    sup.reset()
    at_it = NavigationController(ControllerConfig(), lambda obs: np.array([1.0, 0.0]), sup)
    at_it.set_path(PATH)
    assert at_it.step(wall, (0.0, 0.0, 0.0), (0.0, 0.0)).mode == Mode.SAFE


def test_policy_gets_the_documented_observation_and_drives() -> None:
    seen: list[dict[str, np.ndarray]] = []

    def policy(obs: dict[str, np.ndarray]) -> np.ndarray:
        seen.append(obs)
        return np.array([0.3, 0.1], np.float32)

    ctrl = NavigationController(ControllerConfig(), policy, Supervisor())
    ctrl.set_path(PATH)
    res = ctrl.step(_open_scan(), (0.0, 0.0, 0.0), (0.2, -0.1))
    obs = seen[-1]
    assert obs["costmap"].dtype == np.uint8
    assert obs["costmap"].shape == (60, 60)
    assert obs["velocity"].dtype == np.float32
    np.testing.assert_allclose(obs["velocity"], [0.2, -0.1], rtol=1e-6)
    assert obs["waypoint"].dtype == np.float32
    assert obs["waypoint"].shape == (2,)
    assert res.mode == Mode.POLICY
    assert res.action == pytest.approx((0.3, 0.1))


def test_a_people_reading_policy_gets_the_tracked_people_as_the_env_builds_them() -> None:
    import nav_core
    from nav_core import tracking

    seen: list[dict[str, np.ndarray]] = []

    class PeoplePolicy:
        people_k = 3

        def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
            seen.append(obs)
            return np.array([0.3, 0.0], np.float32)

    ctrl = NavigationController(ControllerConfig(), PeoplePolicy(), Supervisor())
    ctrl.set_path(PATH)
    pose = (1.0, 0.5, 0.3)
    # tracked people, rows (id, x, y, vx, vy) in the map frame: one near, one far beyond range
    people = np.array([[7, 2.0, 1.0, -0.5, 0.0], [8, 40.0, 0.0, 0.0, 0.0]])
    ctrl.step(_open_scan(), pose, (0.2, 0.0), people)
    rows = seen[-1]["people"]
    assert rows.shape == (3, 5)
    max_range = tracking.tracker_settings(nav_core.default_task_config())["tracking.max_range"]
    want = tracking.people_list(people[:, 1:5], pose, 3, max_range)
    np.testing.assert_allclose(rows, want)
    assert rows[0, 0] == 1.0
    assert rows[1:, 0].sum() == 0.0  # the far one is out of range: one row present
    ctrl.step(_open_scan(), pose, (0.2, 0.0), None)  # nothing tracked yet: no rows
    assert seen[-1]["people"].shape == (3, 5)
    assert seen[-1]["people"][:, 0].sum() == 0.0
    # a policy that reads no people gets no people key
    plain: list[dict[str, np.ndarray]] = []
    ctrl2 = NavigationController(
        ControllerConfig(), lambda obs: plain.append(obs) or np.zeros(2), Supervisor()
    )
    ctrl2.set_path(PATH)
    ctrl2.step(_open_scan(), pose, (0.2, 0.0), people)
    assert "people" not in plain[-1]


def _person_scan(centre: tuple[float, float], radius: float = 0.25) -> convert.ScanData:
    """Open space but for one person: a circle of ``radius`` at ``centre`` (robot frame)."""
    a = ANGLE_MIN + ANGLE_INC * np.arange(N)
    dx, dy = np.cos(a), np.sin(a)
    along = dx * centre[0] + dy * centre[1]
    miss2 = centre[0] ** 2 + centre[1] ** 2 - along**2
    with np.errstate(invalid="ignore"):
        r = along - np.sqrt(radius**2 - miss2)
    r = np.where((miss2 <= radius**2) & (r > 0.0), r, np.inf)
    return _scan(r.astype(np.float32))


def test_orca_on_the_robot_plans_round_the_tracked_person() -> None:
    """``policy: orca`` on the robot: the person the scan tracker follows (as the navigator
    runs it) reaches ORCA, and the command differs from ORCA's with nobody tracked."""
    from nav_core_robot.controller import expert_task, load_policy, load_supervisor
    from nav_core_robot.people import ScanPeople

    assert load_policy("orca") is None  # the control step's expert drives
    ctrl = NavigationController(
        ControllerConfig(), None, load_supervisor("", "orca"), expert_task("orca")
    )
    assert ctrl.planner_reads_people
    assert ctrl.reads_people
    ctrl.set_path(PATH)
    tracker = ScanPeople(default_dt=0.1)
    pose = (0.0, 0.0, 0.0)
    # a person walking at the robot down its path, 0.2 m to the left of it
    for k in range(8):
        scan = _person_scan((4.0 - 0.1 * k, 0.2))
        people = tracker.update(scan, pose)
    assert people.shape == (1, 5), people
    assert people[0, 3] < -0.5  # tracked walking toward the robot
    blind = NavigationController(
        ControllerConfig(), None, load_supervisor("", "orca"), expert_task("orca")
    )
    blind.set_path(PATH)
    seeing = ctrl.step(scan, pose, (0.5, 0.0), people)
    unseen = blind.step(scan, pose, (0.5, 0.0), None)
    assert seeing.mode == unseen.mode == Mode.POLICY
    assert seeing.policy_action != unseen.policy_action
    # ORCA gives way to the oncoming person: slower, or turned off the line, or both
    assert seeing.policy_action[0] < unseen.policy_action[0] or abs(seeing.policy_action[1]) > abs(
        unseen.policy_action[1]
    )


def _drive_with_people(env, obs, info, supervisor: Supervisor) -> tuple[list[int], list[int]]:
    """DWA supervised by ``supervisor`` on the robot-side chain, handed the env's people each
    step (``env.people_seen()`` as tracker rows), and in the env: the same mode and action every
    step. Returns the modes and, per step, the mode the same supervisor without people picks."""
    from nav_core.supervisor import supervise

    ctrl = NavigationController(ControllerConfig(), None, supervisor)
    ctrl.set_path(env.global_path)
    ctrl.set_map(env.grid_map)
    blind = Supervisor(dataclasses.replace(supervisor.params, people_ttc=0.0))
    modes, blind_modes = [], []
    for _ in range(200):
        seen = env.people_seen()
        rows = np.column_stack([np.arange(len(seen)), seen[:, :4]])  # (id, x, y, vx, vy)
        velocity = (float(obs["velocity"][0]), float(obs["velocity"][1]))
        res = ctrl.step(_scan(env.scan()), env.robot_pose, velocity, rows)
        if res.goal_reached:
            break
        expected, mode = supervise(supervisor, info["expert_action"], obs["velocity"], info)
        _, blind_mode = supervise(blind, info["expert_action"], obs["velocity"], info)
        assert res.mode == mode
        np.testing.assert_array_equal(np.float32(res.action), np.float32(expected))
        modes.append(int(mode))
        blind_modes.append(int(blind_mode))
        obs, _, terminated, truncated, info = env.step(np.asarray(res.action, np.float32))
        if terminated or truncated:
            break
    return modes, blind_modes


def test_the_people_aware_supervisor_switches_on_the_robot_as_in_the_env() -> None:
    """``people_ttc > 0`` on the robot: handed the people the env's supervisor reads, the
    navigator's chain yields exactly when the env's does (and it does yield: the modes differ
    from the supervisor's without the people test)."""
    from nav_core.env import HospitalNavEnv
    from nav_core.supervisor import SupervisorParams
    from nav_core_robot.controller import load_supervisor

    assert load_supervisor("", "e2td3_yielding").params.people_aware  # refused before
    env = HospitalNavEnv(split="train", n_pedestrians=12)
    obs, info = env.reset(seed=1)
    sup = Supervisor(SupervisorParams(people_ttc=2.0))
    modes, blind_modes = _drive_with_people(env, obs, info, sup)
    assert len(modes) >= 50
    yields = sum(m != b for m, b in zip(modes, blind_modes, strict=True))
    assert yields > 0, "the people-aware test never fired"


def test_a_people_aware_supervisor_without_people_yields_to_nobody() -> None:
    from nav_core.supervisor import SupervisorParams

    ctrl = NavigationController(
        ControllerConfig(), None, Supervisor(SupervisorParams(people_ttc=2.0))
    )
    assert ctrl.supervisor_reads_people
    assert not ctrl.planner_reads_people
    ctrl.set_path(PATH)
    res = ctrl.step(_open_scan(), (0.0, 0.0, 0.0), (0.5, 0.0), None)  # nothing tracked yet
    assert res.mode == Mode.POLICY
    # one person straight ahead walking at the robot: it yields
    person = np.array([[3, 1.5, 0.0, -1.0, 0.0]])
    res = ctrl.step(_person_scan((1.5, 0.0)), (0.0, 0.0, 0.0), (0.5, 0.0), person)
    assert res.mode == Mode.SAFE


def test_the_hand_over_near_people_runs_on_the_robot() -> None:
    """``policy: e2td3_social_dwa_near_people`` on the robot (its supervisor, here with a
    policy that drives at a person standing 0.4 m ahead): the control step's expert runs the
    people cost, the supervisor reads the tracked people, and SAFE executes the expert's
    action, not pure pursuit's, which would drive on at the person."""
    import dataclasses

    from nav_core_robot.controller import expert_task, load_supervisor

    name = "e2td3_social_dwa_near_people"
    near = load_supervisor("", name)
    plain = Supervisor(
        dataclasses.replace(near.params, expert_safe_speed=0.0, expert_safe_people_within=0.0)
    )
    person = np.array([[3, 0.9, 0.0, 0.0, 0.0]])
    results = {}
    for label, sup in (("near", near), ("plain", plain)):
        ctrl = NavigationController(
            ControllerConfig(), lambda o: np.array([1.0, 0.0], np.float32), sup, expert_task(name)
        )
        assert ctrl.planner_reads_people
        assert ctrl.supervisor_reads_people == (label == "near")
        ctrl.set_path(PATH)
        results[label] = ctrl.step(_person_scan((0.9, 0.0)), (0.0, 0.0, 0.0), (1.0, 0.0), person)
    assert results["plain"].mode == results["near"].mode == Mode.SAFE
    assert results["plain"].action == pytest.approx(results["plain"].safe_action)  # on at 0.5
    assert results["near"].action[0] < results["plain"].safe_action[0]


def test_policy_failures_are_reported_not_hidden() -> None:
    from nav_core_robot.controller import ControllerError

    def broken(obs: dict[str, np.ndarray]) -> np.ndarray:
        raise RuntimeError("CUDA out of memory")

    ctrl = NavigationController(ControllerConfig(), broken, Supervisor())
    ctrl.set_path(PATH)
    with pytest.raises(ControllerError, match="policy failed: RuntimeError: CUDA out of memory"):
        ctrl.step(_open_scan(), (0.0, 0.0, 0.0), (0.0, 0.0))
    ctrl.policy = lambda obs: np.array([np.nan, 0.0])
    with pytest.raises(ValueError, match="policy action must be two finite numbers"):
        ctrl.step(_open_scan(), (0.0, 0.0, 0.0), (0.0, 0.0))


def test_policy_actions_are_clipped_to_the_limits() -> None:
    cfg = ControllerConfig(v_max=1.0, w_max=0.5)
    ctrl = NavigationController(cfg, lambda obs: np.array([3.0, -2.0]), Supervisor())
    ctrl.set_path(PATH)
    res = ctrl.step(_open_scan(), (0.0, 0.0, 0.0), (0.0, 0.0))
    assert res.action == (1.0, -0.5)


def test_load_policy_spec() -> None:
    from nav_core.errors import ConfigError
    from nav_core_robot.controller import load_policy

    assert load_policy("dwa") is None
    assert load_policy(" DWA ") is None
    with pytest.raises(ConfigError, match="dwa"):
        load_policy("")


def _drive_both(env, obs, info, delay_steps: int = 0) -> tuple[set[int], int, bool]:
    """Supervised DWA on the robot-side chain (through LaserScan messages) and in the env, step
    by step: the same mode and action every step. Returns (modes, re-plans, goal reached).
    ``delay_steps``: the robot's ``actuation_delay_steps`` (the env's delay, compensated)."""
    angle_min, angle_increment, range_max = env.scan_angles
    config = ControllerConfig(actuation_delay_steps=delay_steps)
    ctrl = NavigationController(config, None, Supervisor())
    ctrl.set_path(env.global_path)
    ctrl.set_map(env.grid_map)  # the navigator re-plans on /map, the env on its static map
    sup = Supervisor()
    path = env.global_path.copy()
    modes: set[int] = set()
    replans = 0
    for _ in range(400):
        msg = convert.scan_from_numpy(env.scan(), angle_min, angle_increment, range_max)
        velocity = (float(obs["velocity"][0]), float(obs["velocity"][1]))
        res = ctrl.step(convert.scan_to_numpy(msg), env.robot_pose, velocity)
        if res.goal_reached:
            return modes, replans, True
        expected, mode = sup.decide(
            np.asarray(info["expert_action"]),
            np.asarray(info["safe_action"]),
            np.asarray(info["backoff_action"]),
            float(info["scan_clearance"]),
            velocity[0],
        )
        assert res.min_distance == float(info["scan_clearance"])
        assert res.mode == mode
        np.testing.assert_array_equal(np.float32(res.action), np.float32(expected))
        modes.add(int(mode))
        obs, _, terminated, truncated, info = env.step(np.asarray(res.action, np.float32))
        if not np.array_equal(env.global_path, path):
            replans += 1
            path = env.global_path.copy()
        if terminated or truncated:
            return modes, replans, bool(terminated)
    return modes, replans, False


def test_supervised_dwa_decides_on_the_robot_as_in_the_env() -> None:
    """Through the LaserScan conversion, the navigator's chain picks the env's mode and action.

    The supervisor on both sides decides on the lidar's clearance (``info["scan_clearance"]``),
    not on the simulator's ground truth, which a robot does not have.
    """
    from nav_core.env import HospitalNavEnv

    env = HospitalNavEnv(split="train", n_pedestrians=6)
    obs, info = env.reset(seed=3)
    modes, _, _ = _drive_both(env, obs, info)
    assert {Mode.POLICY, Mode.SAFE} <= modes


def test_pushed_off_the_path_the_robot_replans_as_the_env() -> None:
    """Held-out route room_08 -> room_17, no people: the supervised robot swings more than
    ``task.replan_distance`` off its path and both sides plan back onto it identically (the
    re-plan once lived in the env's task only, and the closed loop over ROS diverged there)."""
    from nav_core.env import HospitalNavEnv

    env = HospitalNavEnv(split="all", n_pedestrians=0)
    (sx, sy), (gx, gy) = env.grid_map.places["room_08"], env.grid_map.places["room_17"]
    start = (sx, sy, math.atan2(gy - sy, gx - sx))
    obs, info = env.reset(seed=0, options={"route": ("room_08", "room_17"), "start_pose": start})
    _, replans, reached = _drive_both(env, obs, info)
    assert replans >= 1
    assert reached


def test_with_an_actuation_delay_the_robot_compensates_it_as_the_env() -> None:
    """``actuation_delay_steps`` = 2 on the robot, the env with a 0.2 s delay and
    ``task.delay_compensation``: the navigator, fed the last two commands it sent as the ones in
    flight, decides for the predicted state exactly as the env's task does."""
    from nav_core.env import HospitalNavEnv

    env = HospitalNavEnv(
        split="train",
        n_pedestrians=6,
        config={"actuation.delay_steps": 2},
        task={"task.delay_compensation": 1},
    )
    obs, info = env.reset(seed=3)
    modes, _, _ = _drive_both(env, obs, info, delay_steps=2)
    assert {Mode.POLICY, Mode.SAFE} <= modes


def test_actuation_delay_steps_is_checked() -> None:
    for bad in (-1, 101, 1.5, True):
        with pytest.raises(Exception, match="actuation_delay_steps"):
            ControllerConfig(actuation_delay_steps=bad)


# --- degenerate scan geometry: zero and a reason, never a decision on a meaningless scan


def _wall_scan_msg(**fields: float) -> convert.LaserScan:
    """The LaserScan of a wall 0.6 m ahead, with ``fields`` (angle_increment, ...) overridden."""
    msg = convert.scan_from_numpy(_wall_ahead(0.6).ranges, ANGLE_MIN, ANGLE_INC, 10.0)
    msg.range_min = 0.05
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


DEGENERATE_SCANS = [
    ({"angle_increment": 0.0}, "angle_increment 0 rad is (nearly) 0"),
    ({"angle_increment": -0.0}, "is (nearly) 0"),
    ({"angle_increment": 1e-9}, "is (nearly) 0"),
    ({"angle_increment": math.nan}, "angle_increment is nan (not finite)"),
    ({"angle_increment": math.inf}, "angle_increment is inf (not finite)"),
    ({"angle_increment": 0.1}, "720 beams 0.1 rad apart span 71.900 rad, more than a full turn"),
    ({"angle_increment": -2 * ANGLE_INC}, "more than a full turn"),
    ({"angle_increment": 7.0}, "angle_increment 7 rad is more than a full turn (2 pi)"),
    ({"angle_min": math.nan}, "angle_min is nan (not finite)"),
    ({"angle_min": -math.inf}, "angle_min is -inf (not finite)"),
    ({"angle_min": 1e30}, "more than two turns (4 pi) from forward"),
    ({"range_max": 0.05}, "range_max 0.05 m is not above range_min 0.05 m"),
    ({"range_max": 0.0}, "range_max 0 m is not above range_min"),
    ({"range_max": -math.inf}, "not above range_min"),
    ({"range_max": math.nan}, "range_max is NaN"),
]


@pytest.mark.parametrize(("fields", "reason"), DEGENERATE_SCANS)
def test_degenerate_scan_geometry_gives_zero_and_a_reason(
    fields: dict[str, float], reason: str
) -> None:
    """A 0 increment once put all 720 beams along angle_min (straight behind): with a wall
    0.6 m ahead the bundled policy then commanded +1.07 m/s in POLICY mode."""
    ctrl = NavigationController(ControllerConfig(), lambda obs: np.array([1.07, 0.0]), Supervisor())
    ctrl.set_path(PATH)
    scan = convert.scan_to_numpy(_wall_scan_msg(**fields))
    assert scan.fault is not None
    assert reason in scan.fault
    res = ctrl.step(scan, (0.0, 0.0, 0.0), (0.5, 0.0))
    assert res.fault == f"degenerate scan geometry: {scan.fault}"
    assert res.action == (0.0, 0.0)
    assert res.policy_action == res.safe_action == res.backoff_action == (0.0, 0.0)
    assert res.mode == -1
    assert res.mode_name == "STOPPED"
    assert not res.goal_reached
    # the same scan with its geometry put right drives again (the fault is not sticky)
    good = convert.scan_to_numpy(_wall_scan_msg())
    assert good.fault is None
    assert ctrl.step(good, (0.0, 0.0, 0.0), (0.5, 0.0)).fault is None


@pytest.mark.parametrize(
    ("angle_min", "angle_increment", "reason"),
    [(ANGLE_MIN, 0.0, "(nearly) 0"), (50.0, ANGLE_INC, "two turns"), (ANGLE_MIN, 1.0, "full turn")],
)
def test_degenerate_angles_of_a_scan_built_in_code_are_caught_too(
    angle_min: float, angle_increment: float, reason: str
) -> None:
    """A ScanData built without a message (or shifted by the mount offset) is checked on its
    own angles at every step."""
    ranges = _wall_ahead(0.6).ranges
    scan = convert.ScanData(ranges, angle_min, angle_increment, 10.0, 0, 0.0)
    ctrl = _controller()
    ctrl.set_path(PATH)
    res = ctrl.step(scan, (0.0, 0.0, 0.0), (0.0, 0.0))
    assert res.action == (0.0, 0.0)
    assert res.fault is not None
    assert reason in res.fault


@pytest.mark.parametrize(
    ("n", "angle_increment"),
    [
        (720, 2 * math.pi / 720),  # a full turn, last beam one increment short of the first
        (721, 2 * math.pi / 720),  # a full turn with the first beam repeated (angle_max = pi)
        (1081, math.radians(0.25)),  # 270 degrees (Hokuyo UTM-30LX)
        (360, -2 * math.pi / 360),  # mounted upside down
        (0, ANGLE_INC),  # no beams: the navigator reports "empty scan" instead
    ],
)
def test_real_scan_geometries_are_not_faults(n: int, angle_increment: float) -> None:
    assert convert.scan_geometry_fault(n, -math.pi, angle_increment, 0.1, 30.0) is None
    assert convert.scan_geometry_fault(n, -math.pi, angle_increment, 0.1, math.inf) is None


def test_the_binding_refuses_degenerate_scan_geometry() -> None:
    """nav_core.ControlStep.step and nav_core.command_clearance checked only finiteness: a 0
    increment gave a costmap with the wall ahead missing. Any caller now gets a ConfigError."""
    import nav_core
    from nav_core.errors import ConfigError

    step = nav_core.ControlStep()
    step.set_path(PATH.astype(np.float32), (0.0, 0.0))
    ranges = _wall_ahead(0.6).ranges
    out = step.step(ranges, ANGLE_MIN, ANGLE_INC, (0.0, 0.0, 0.0), (0.0, 0.0))
    assert out["costmap"].max() > 0  # the wall is in the costmap with the right increment
    for bad in (0.0, 1e-9, math.nan, 0.1):
        with pytest.raises(ConfigError, match="angle_increment"):
            step.step(ranges, ANGLE_MIN, bad, (0.0, 0.0, 0.0), (0.0, 0.0))
        with pytest.raises(ConfigError, match="angle_increment"):
            nav_core.command_clearance(ranges, ANGLE_MIN, bad, (1.0, 0.0))
    with pytest.raises(ConfigError, match="angle_min: must be finite and within two turns"):
        step.step(ranges, 1e30, ANGLE_INC, (0.0, 0.0, 0.0), (0.0, 0.0))


# --- global paths: absurd ones are refused (nav_core_robot.controller.path_fault)


def test_path_fault_refuses_absurd_coordinates_with_or_without_a_map() -> None:
    import nav_core
    from nav_core_robot.controller import PATH_COORD_LIMIT, path_fault

    room = nav_core.empty_room(6.0, 4.0)  # free interior [0.2, 6.2] x [0.2, 4.2] m
    good = [[1.0, 1.0], [5.0, 3.0]]
    assert path_fault(good) is None
    assert path_fault(good, room) is None
    fault = path_fault([[1.0, 1.0], [5.0, 1e30]])
    assert fault == "point 1 (5, 1e+30) m is more than 100000 m from the origin"
    assert path_fault([[1.0, 1.0], [1.0, -2 * PATH_COORD_LIMIT]]) is not None
    assert "not finite" in (path_fault([[1.0, 1.0], [math.inf, 1.0]]) or "")
    assert path_fault(np.zeros((0, 2))) == "the path has no points"
    # 1 km is a sane coordinate, but not on a 6.4 m x 4.4 m map
    assert path_fault([[1.0, 1.0], [1000.0, 1.0]]) is None
    fault = path_fault([[1.0, 1.0], [1000.0, 1.0]], room)
    assert fault == "point 1 (1000.00, 1.00) m is outside the map [0.00, 6.40] x [0.00, 4.40] m"


def test_path_fault_refuses_paths_through_walls_on_the_known_map() -> None:
    import nav_core
    from nav_core.maps import OCCUPIED, UNKNOWN
    from nav_core_robot.controller import path_fault

    occ = nav_core.empty_room(6.0, 4.0).occupancy.copy()
    occ[:, 60] = OCCUPIED  # a wall one cell (5 cm) thick at x in [3.0, 3.05) m
    occ[10:30, 60] = 0  # with a door in y [0.5, 1.5) m
    occ[50:70, 100] = UNKNOWN  # and an unexplored patch near (5.0, 3.0) m
    room = nav_core.GridMap(occ, 0.05)
    through = path_fault([[1.0, 3.0], [5.0, 3.0]], room)
    assert through is not None
    assert through.startswith("segment 0 (1.00, 3.00) -> (5.00, 3.00) m runs through an occupied")
    assert "at (3.0" in through
    # slanted, through the one-cell wall between two samples' cells
    assert path_fault([[1.0, 2.0], [5.0, 3.9]], room) is not None
    # through the door, and through the unknown patch: fine
    assert path_fault([[1.0, 1.0], [5.0, 1.0]], room) is None
    assert path_fault([[4.5, 2.5], [5.2, 3.4]], room) is None
    # the wall check names the segment, not the first one
    fault = path_fault([[1.0, 1.0], [2.0, 1.0], [2.0, 3.0], [4.0, 3.0]], room)
    assert fault is not None
    assert fault.startswith("segment 2 ")
    # a single point in a wall
    fault = path_fault([[3.01, 3.0]], room)
    assert fault == "point 0 (3.01, 3.00) m is in an occupied cell of the map"
