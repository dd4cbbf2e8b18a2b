"""The navigator and sim_bridge nodes as separate processes over loopback (real rclpy).

The navigator runs on sim time, driven by /clock from the test: each test step publishes the
scan and odometry of time t, then /clock = t, and waits for the navigator's answer of that
tick. Ages, timeouts and control periods are therefore counted in sim time and do not depend
on how busy the machine is; every wait has a wall-clock bound.
"""

from __future__ import annotations

import json
import math
import re
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="ROS 2 Jazzy wheels (ros-jazzy-*) are not installed")

from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String

from nav_core_robot import convert
from nav_core_robot.testing import NodeProcess, Peer, next_domain_id

pytestmark = pytest.mark.ros

N_BEAMS = 720
ANGLE_MIN = -math.pi
ANGLE_INC = 2 * math.pi / N_BEAMS
PERIOD = 0.1  # [s] control period of the navigator under test
WAIT = 10.0  # [s wall] longest wait for one answer


def corridor_scan(half_width: float = 1.5, range_max: float = 10.0) -> np.ndarray:
    """Ranges [m] from the middle of a straight corridor along x (walls at y = ±half_width)."""
    a = ANGLE_MIN + ANGLE_INC * np.arange(N_BEAMS)
    with np.errstate(divide="ignore"):
        r = half_width / np.abs(np.sin(a))
    r[r > range_max] = np.inf
    return r.astype(np.float32)


class NavigatorHarness:
    """The test's side of the navigator's topics, stepping sim time by hand."""

    def __init__(self, peer: Peer) -> None:
        node = peer.node
        self.peer = peer
        self.scan_pub = node.create_publisher(LaserScan, "/scan", 10)
        self.odom_pub = node.create_publisher(Odometry, "/odom", 10)
        self.clock_pub = node.create_publisher(Clock, "/clock", 10)
        self.plan_pub = node.create_publisher(PathMsg, "/plan", 1)
        self.cmds: list[tuple[float, float]] = []
        self.statuses: list[dict[str, Any]] = []
        node.create_subscription(
            Twist, "/cmd_vel", lambda m: self.cmds.append(convert.twist_to_action(m)), 50
        )
        node.create_subscription(
            String, "/nav_status", lambda m: self.statuses.append(json.loads(m.data)), 50
        )
        self.t = 1.0

    def wait_for_navigator(self, nav: NodeProcess) -> None:
        pubs = (self.scan_pub, self.odom_pub, self.clock_pub, self.plan_pub)
        ok = self.peer.spin_until(
            lambda: all(p.get_subscription_count() > 0 for p in pubs) or not nav.alive(),
            timeout=30.0,
        )
        assert ok, f"navigator did not subscribe within 30 s:\n{nav.log()}"
        assert nav.alive(), f"navigator exited:\n{nav.log()}"

    def send_path(self, points: np.ndarray) -> None:
        self.plan_pub.publish(convert.path_from_numpy(points, frame_id="map"))

    def tick(
        self,
        scan: np.ndarray | None,
        pose: tuple[float, float, float] | None = (0.0, 0.0, 0.0),
        velocity: tuple[float, float] = (0.0, 0.0),
        scan_fields: dict[str, float] | None = None,
    ) -> tuple[tuple[float, float] | None, dict[str, Any] | None]:
        """Publish scan/odom at the next time, then the clock; return (cmd, status) of it.
        ``scan_fields`` overrides LaserScan fields (angle_increment, range_max, ...)."""
        self.t = round(self.t + PERIOD, 6)
        stamp = convert.seconds_to_stamp(self.t)
        if scan is not None:
            msg = convert.scan_from_numpy(scan, ANGLE_MIN, ANGLE_INC, 10.0, stamp=stamp)
            for name, value in (scan_fields or {}).items():
                setattr(msg, name, value)
            self.scan_pub.publish(msg)
        if pose is not None:
            self.odom_pub.publish(convert.odometry_from_state(pose, velocity, stamp=stamp))
        n_cmd, n_status = len(self.cmds), len(self.statuses)
        self.clock_pub.publish(Clock(clock=stamp))
        if not self.peer.spin_until(lambda: len(self.statuses) > n_status, timeout=WAIT):
            return None, None
        status = self.statuses[-1]
        if status["state"] == "idle":
            return None, status
        self.peer.spin_until(lambda: len(self.cmds) > n_cmd, timeout=WAIT)
        return (self.cmds[-1] if len(self.cmds) > n_cmd else None), status

    def warm_up(self, scan: np.ndarray, path: np.ndarray, nav: NodeProcess) -> None:
        """Tick until the navigator answers and follows ``path`` (bounded)."""
        for _ in range(100):
            self.send_path(path)
            _, status = self.tick(scan)
            if status is not None and status["state"] != "idle":
                return
        pytest.fail(f"navigator never took the path; last status {self.statuses[-1:]}\n{nav.log()}")


def _nav_params(**overrides: Any) -> dict[str, Any]:
    params: dict[str, Any] = {
        "use_sim_time": True,
        "policy": "dwa",
        "supervisor_params": "",
        "control_rate": 1.0 / PERIOD,
        "trigger": "timer",
        "scan_timeout": 0.15,  # 1.5 control periods
        "odom_timeout": 0.15,
        "log_throttle": 0.0,
    }
    params.update(overrides)
    return params


STRAIGHT_PATH = np.stack([np.linspace(0.0, 5.0, 51), np.zeros(51)], axis=1).astype(np.float32)


def _assert_driving(status: dict[str, Any] | None, nav: NodeProcess) -> None:
    assert status is not None, f"no answer from the navigator:\n{nav.log()}"
    assert status["state"] == "driving", (
        f"navigator is not driving: state {status['state']!r}, reason {status.get('reason')!r} "
        "(a controller error here usually means a nav_core function it calls is missing)"
    )


def test_stale_scan_gives_zero_within_two_periods(tmp_path: Path) -> None:
    domain = next_domain_id()
    scan = corridor_scan()
    with (
        Peer(domain) as peer,
        NodeProcess("navigator", _nav_params(), domain_id=domain, workdir=tmp_path) as nav,
    ):
        h = NavigatorHarness(peer)
        h.wait_for_navigator(nav)
        h.warm_up(scan, STRAIGHT_PATH, nav)
        moving = []
        for _ in range(5):
            cmd, status = h.tick(scan)
            _assert_driving(status, nav)
            moving.append(cmd)
        assert any(c is not None and c[0] > 0.0 for c in moving), f"never drove: {moving}"
        # the scan stops; odometry and time go on
        after = [h.tick(None) for _ in range(5)]
        cmds = [c for c, _ in after]
        assert all(c is not None for c in cmds), f"missing answers after the scan stopped: {cmds}"
        # zero from the second control period after the last scan on, and it stays zero
        assert all(c == (0.0, 0.0) for c in cmds[1:]), cmds
        assert after[1][1] is not None
        assert after[1][1]["state"] == "stopped"
        assert "stale" in after[1][1]["reason"]
        assert nav.alive()
        # the scan comes back: the navigator drives again
        _, status = h.tick(scan)
        _, status = h.tick(scan)
        _assert_driving(status, nav)


def _person_in_corridor(x: float, y: float, radius: float = 0.25) -> np.ndarray:
    """:func:`corridor_scan` with a person (a circle of ``radius``) at ``(x, y)``."""
    r = corridor_scan()
    a = ANGLE_MIN + ANGLE_INC * np.arange(N_BEAMS)
    along = np.cos(a) * x + np.sin(a) * y
    miss2 = x * x + y * y - along**2
    with np.errstate(invalid="ignore"):
        hit = along - np.sqrt(radius**2 - miss2)
    body = (miss2 <= radius**2) & (hit > 0.0)
    r[body] = np.minimum(r[body], hit[body])
    return r.astype(np.float32)


def test_the_navigator_runs_orca_on_the_people_it_tracks(tmp_path: Path) -> None:
    """``policy: orca`` starts the tracker (no ``people_topic`` asked for) and drives; a person
    walking at the robot is tracked and reaches ORCA."""
    domain = next_domain_id()
    with (
        Peer(domain) as peer,
        NodeProcess(
            "navigator", _nav_params(policy="orca"), domain_id=domain, workdir=tmp_path
        ) as nav,
    ):
        h = NavigatorHarness(peer)
        h.wait_for_navigator(nav)
        h.warm_up(corridor_scan(), STRAIGHT_PATH, nav)
        statuses, cmds = [], []
        for k in range(12):  # the robot is held still; the person walks from 4 m at 1 m/s
            cmd, status = h.tick(_person_in_corridor(4.0 - 0.1 * k, 0.2))
            _assert_driving(status, nav)
            statuses.append(status)
            cmds.append(cmd)
        assert statuses[0]["tracked_people"] == 0  # the tracker runs; the person not yet confirmed
        assert statuses[-1]["tracked_people"] == 1, statuses[-1]
        assert any(c is not None and c[0] > 0.0 for c in cmds), cmds
        assert nav.alive(), nav.log()


def test_nan_and_empty_scans_and_nan_odometry_do_not_crash(tmp_path: Path) -> None:
    domain = next_domain_id()
    good = corridor_scan()
    some_nan = good.copy()
    some_nan[::10] = np.nan  # 10 % erroneous beams: still usable
    all_nan = np.full(N_BEAMS, np.nan, np.float32)
    empty = np.zeros(0, np.float32)
    with (
        Peer(domain) as peer,
        NodeProcess("navigator", _nav_params(), domain_id=domain, workdir=tmp_path) as nav,
    ):
        h = NavigatorHarness(peer)
        h.wait_for_navigator(nav)
        h.warm_up(good, STRAIGHT_PATH, nav)
        _assert_driving(h.tick(good)[1], nav)

        for bad, reason in ((all_nan, "unusable"), (empty, "empty scan")):
            for _ in range(3):
                cmd, status = h.tick(bad)
                assert cmd == (0.0, 0.0), (cmd, status)
                assert status is not None
                assert status["state"] == "stopped"
                assert reason in status["reason"]
            assert nav.alive(), nav.log()

        _assert_driving(h.tick(some_nan)[1], nav)
        _assert_driving(h.tick(some_nan)[1], nav)

        cmd, status = h.tick(good, pose=(math.nan, 0.0, 0.0))
        assert cmd == (0.0, 0.0)
        assert status is not None
        assert "not finite" in status["reason"]
        _assert_driving(h.tick(good)[1], nav)
        assert nav.alive()

        # SIGTERM: one last zero command, then a clean exit
        h.tick(good)
        n = len(h.cmds)
        nav.proc.send_signal(signal.SIGTERM)
        peer.spin_until(lambda: len(h.cmds) > n and not nav.alive(), timeout=WAIT)
        assert len(h.cmds) > n, f"no command after SIGTERM:\n{nav.log()}"
        assert h.cmds[-1] == (0.0, 0.0)
        assert nav.stop() == 0, nav.log()


def _refusal(node: str, params: dict[str, Any], tmp_path: Path) -> tuple[int, str]:
    """Start ``node`` with ``params`` and wait for it to exit on its own: its code and log."""
    proc = NodeProcess(node, params, domain_id=next_domain_id(), workdir=tmp_path)
    try:
        proc.proc.wait(timeout=60.0)
    finally:
        rc = proc.stop()
    return rc, proc.log()


def test_invalid_parameter_exits_with_a_clear_message(tmp_path: Path) -> None:
    rc, log = _refusal("navigator", _nav_params(trigger="sometimes"), tmp_path)
    assert rc == 2
    assert "trigger must be 'timer' or 'scan'" in log


def test_sim_bridge_runs_with_no_parameters(tmp_path: Path) -> None:
    """The bare command starts in the built-in hospital (lobby -> corridor) and steps."""
    domain = next_domain_id()
    states: list[dict[str, Any]] = []
    with (
        Peer(domain) as peer,
        NodeProcess("sim_bridge", {}, domain_id=domain, workdir=tmp_path) as bridge,
    ):
        peer.node.create_subscription(
            String, "/sim_state", lambda m: states.append(json.loads(m.data)), 50
        )
        assert peer.spin_until(lambda: len(states) >= 3, 60.0), bridge.log()
        assert bridge.alive(), bridge.log()
    assert "outside the map" not in bridge.log()


def test_sim_bridge_places_the_gatherings_of_a_scenario_file(tmp_path: Path) -> None:
    """Parameter ``gatherings`` reads a scenario file's section: the conversation's three members
    stand on its circle round the centre given, the queue's four in a line from the place named
    (the reception desk), and a file without gatherings is refused by name."""
    from visualization_msgs.msg import Marker, MarkerArray

    import nav_core

    scenario = tmp_path / "talk.yaml"
    scenario.write_text(
        "name: talk\nmap: hospital\ngatherings:\n"
        "  conversations:\n    - {centre: [15.5, 12.9], size: 3, radius: 0.6}\n"
        "  queues:\n    - {head: reception, direction: [1, 0], length: 4, spacing: 0.8, "
        "service_time: 1000}\n"
    )
    domain = next_domain_id()
    bodies: list[list[tuple[float, float]]] = []

    def on_markers(m: MarkerArray) -> None:
        bodies.append(
            [(k.pose.position.x, k.pose.position.y) for k in m.markers if k.type == Marker.CYLINDER]
        )

    # a step per 0.5 s of wall time (lockstep, no commands), the robot away from the queue,
    # nobody served for long: people stand where they were placed
    params = {"n_pedestrians": 0, "gatherings": str(scenario), "lockstep": True,
              "lockstep_timeout": 0.5, "step_rate": 0.0, "start_pose": [24.0, 12.5, 0.0],
              "goal": [30.0, 12.5]}  # fmt: skip
    with (
        Peer(domain) as peer,
        NodeProcess("sim_bridge", params, domain_id=domain, workdir=tmp_path) as bridge,
    ):
        peer.node.create_subscription(MarkerArray, "/pedestrians", on_markers, 50)
        assert peer.spin_until(lambda: len(bodies) >= 2, 60.0), bridge.log()
        assert bridge.alive(), bridge.log()
    people = np.asarray(bodies[-1])
    assert people.shape == (7, 2), people
    from_centre = np.hypot(people[:, 0] - 15.5, people[:, 1] - 12.9)
    talking = from_centre < 1.0
    assert talking.sum() == 3, people
    np.testing.assert_allclose(from_centre[talking], 0.6, atol=0.1)
    desk = np.asarray(nav_core.hospital_map().places["reception"][:2])
    queue = people[~talking]
    along = np.sort(queue[:, 0] - desk[0])
    assert np.all(np.abs(queue[:, 1] - desk[1]) < 0.3), queue  # a line along +x
    np.testing.assert_allclose(np.diff(along), 0.8, atol=0.15)

    empty = tmp_path / "none.yaml"
    empty.write_text("name: none\nmap: hospital\n")
    rc, log = _refusal("sim_bridge", {"gatherings": str(empty)}, tmp_path)
    assert rc == 2, log
    assert "parameter 'gatherings'" in log


def _short_route(grid_map: Any) -> tuple[str, str]:
    """Two places in one straight stretch of corridor, ~6.5 m apart (west -> centre)."""
    places = grid_map.places
    start, goal = "corridor_west", "corridor_centre"
    assert start in places, f"{start} not in {sorted(places)}"
    assert goal in places, f"{goal} not in {sorted(places)}"
    return start, goal


def test_sim_bridge_and_navigator_reach_a_goal(tmp_path: Path) -> None:
    import nav_core

    grid_map = nav_core.hospital_map()
    start, goal = _short_route(grid_map)
    gx, gy = grid_map.places[goal]
    sx, sy = grid_map.places[start]
    domain = next_domain_id()
    bridge_params = {
        "map": "hospital",
        "n_pedestrians": 0,
        "seed": 0,
        "start_place": start,
        "start_yaw": math.atan2(gy - sy, gx - sx),
        "goal_place": goal,
        "publish_goal": True,
        "lockstep": True,
        "step_rate": 0.0,
        "lockstep_timeout": 2.0,  # waits for every answer, however loaded the machine
        "max_steps": 600,  # 60 s of sim time
    }
    states: list[dict[str, Any]] = []
    statuses: list[dict[str, Any]] = []
    with (
        Peer(domain) as peer,
        NodeProcess(
            "navigator",
            _nav_params(scan_timeout=0.5, odom_timeout=0.5),
            domain_id=domain,
            workdir=tmp_path,
        ) as nav,
    ):
        # deep queues: a stalled test process must not drop messages (every step is checked)
        status_sub = peer.node.create_subscription(
            String, "/nav_status", lambda m: statuses.append(json.loads(m.data)), 1000
        )
        peer.node.create_subscription(
            String, "/sim_state", lambda m: states.append(json.loads(m.data)), 1000
        )
        # listen to the navigator before the world starts: the drive can take under a second
        assert peer.spin_until(lambda: status_sub.get_publisher_count() > 0, 30.0), nav.log()
        with NodeProcess("sim_bridge", bridge_params, domain_id=domain, workdir=tmp_path) as bridge:

            def first_reached() -> int | None:
                return next(
                    (i for i, st in enumerate(statuses) if st["state"] == "goal_reached"), None
                )

            def broken() -> bool:  # the controller keeps failing: no point waiting for the goal
                last = statuses[-20:]
                return len(last) == 20 and all(
                    "controller error" in (st.get("reason") or "") for st in last
                )

            def finished() -> bool:
                return (
                    first_reached() is not None
                    or broken()
                    or not (nav.alive() and bridge.alive())
                    or (bool(states) and states[-1]["step"] >= bridge_params["max_steps"])
                )

            peer.spin_until(finished, timeout=55.0)
            logs = f"--- navigator\n{nav.log()}\n--- sim_bridge\n{bridge.log()}"
            assert nav.alive(), logs
            assert bridge.alive(), logs
            i_reached = first_reached()
            assert i_reached is not None, (
                f"goal not reached; last status {statuses[-1:]}, last state {states[-1:]}\n{logs}"
            )
            t_reached = statuses[i_reached]["stamp"]
            # wait 3 s more (wall): the bridge republishes the goal once a wall second, and the
            # navigator must stay put instead of setting off again (idle, it sends no command,
            # so each lockstep step now waits out the timeout)
            peer.spin_for(3.0)
            assert bridge.alive(), bridge.log()
            assert states, f"no /sim_state received\n{bridge.log()}"
            assert states[-1]["time"] > t_reached, bridge.log()
    assert t_reached < 60.0
    # In lockstep the navigator answered every step: its sim-time timer saw every period of
    # the bridge's clock (a float clock once drifted off the multiples and a step was skipped).
    driving = [round(st["stamp"] / 0.1) for st in statuses[:i_reached] if st["state"] == "driving"]
    assert len(driving) > 10
    assert driving == list(range(driving[0], driving[0] + len(driving))), driving
    after = [st["state"] for st in statuses[i_reached + 1 :]]
    assert "driving" not in after, after
    x, y, _ = states[-1]["pose"]
    assert math.hypot(x - gx, y - gy) < 0.6  # goal tolerance 0.5 m plus coasting to a stop
    assert states[-1]["contact_wall_steps"] == 0  # counted by the bridge since the start


def _bridge_response(
    tmp_path: Path, delay_steps: int, commands: list[tuple[float, float]]
) -> tuple[list[tuple[float, float]], dict[int, tuple[float, float, float, float]]]:
    """Drive a lockstep sim_bridge with ``commands`` (one per step from the first observation
    the test sees) and actuation_delay_steps: the command each step applied (from /sim_state)
    and, by step, the /odom (x, y, v, w) observed."""
    from nav_core_robot.sim_bridge import STEP_NS

    domain = next_domain_id()
    params = {
        "map": "hospital",
        "n_pedestrians": 0,
        "seed": 0,
        "start_pose": [6.025, 13.025, 0.0],  # the lobby, facing along its free length
        "lockstep": True,
        "step_rate": 0.0,
        "lockstep_timeout": 5.0,  # every answer is waited for, however loaded the machine
        "actuation_delay_steps": delay_steps,
    }
    states: dict[int, dict[str, Any]] = {}
    odom: dict[int, tuple[float, float, float, float]] = {}
    first: list[int] = []
    with Peer(domain) as peer:
        cmd_pub = peer.node.create_publisher(Twist, "/cmd_vel", 10)

        def on_odom(m: Odometry) -> None:
            step = round((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec) / STEP_NS)
            p, t = m.pose.pose.position, m.twist.twist
            odom[step] = (p.x, p.y, t.linear.x, t.angular.z)

        def on_state(m: String) -> None:  # answer each observation with its step's command
            st = json.loads(m.data)
            states[st["step"]] = st
            first[:] = first or [st["step"]]
            j = st["step"] - first[0]
            v, w = commands[j] if j < len(commands) else (0.0, 0.0)
            msg = Twist()
            msg.linear.x, msg.angular.z = v, w
            cmd_pub.publish(msg)

        peer.node.create_subscription(Odometry, "/odom", on_odom, 1000)
        peer.node.create_subscription(String, "/sim_state", on_state, 1000)
        with NodeProcess("sim_bridge", params, domain_id=domain, workdir=tmp_path) as bridge:
            end = peer.spin_until(lambda: bool(first) or not bridge.alive(), 60.0)
            assert end, bridge.log()
            last = first[0] + len(commands) + 1  # the last step whose observation is needed
            peer.spin_until(lambda: not bridge.alive() or (last in states and last in odom), 120.0)
            assert bridge.alive(), bridge.log()
            assert last in states, bridge.log()
            assert last in odom, bridge.log()
    # /sim_state of step n + 1 carries the command step n applied (zero before the test's)
    applied = [
        tuple(states[n + 1]["command"]) if n + 1 in states else (0.0, 0.0) for n in range(last)
    ]
    return applied, odom


def test_sim_bridge_delays_the_velocity_response_by_k_periods(tmp_path: Path) -> None:
    """actuation_delay_steps=k reaches the engine: the bridge's /odom velocity and position
    answer a command k periods later than the same world without delay, exactly."""
    import nav_core

    k = 2
    commands = [(0.0, 0.0)] * 3 + [(0.6, 0.0)] * 6 + [(0.4, 0.5)] * 6 + [(0.0, 0.0)] * 5
    applied, odom = _bridge_response(tmp_path, k, commands)
    assert sum(c != (0.0, 0.0) for c in applied) == 12, applied  # every answer was in time

    # the same commands in-process, without the delay: (x, y, v, w) after each step
    world = nav_core.World(nav_core.hospital_map(), n_pedestrians=0, seed=0)
    world.reset((6.025, 13.025, 0.0), (18.025, 12.525))
    undelayed = {0: (6.025, 13.025, 0.0, 0.0)}
    for n, (v, w) in enumerate(applied):
        world.step(v, w)
        undelayed[n + 1] = (*world.robot_pose()[:2], *world.robot_velocity())
    moving = [n for n in sorted(undelayed) if undelayed[n][2] != 0.0]
    assert moving, "the commands never moved the robot"
    for n in range(moving[0], len(applied) + 1 - k):  # from the first response on
        np.testing.assert_allclose(odom[n + k], undelayed[n], rtol=0, atol=1e-6, err_msg=str(n))
    for n in range(moving[0], moving[0] + k):  # still at rest while the command is in flight
        assert odom[n][2] == 0.0, (n, odom[n])


def test_sim_bridge_refuses_a_delay_the_engine_refuses(tmp_path: Path) -> None:
    rc, log = _refusal("sim_bridge", {"actuation_delay_steps": 101}, tmp_path)
    assert rc == 2, log
    assert "actuation_delay_steps" in log
    assert "actuation.delay_steps" in log


# --- bad robot inputs: the navigator stops, says why, and lives on

ROOM_POSE = (1.0, 1.7, 0.0)  # in the middle of the room's 3 m width, as corridor_scan() sees it
LATCHED = QoSProfile(
    depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
)


def _room_with_a_wall() -> Any:
    """Free interior [0.2, 10.2] x [0.2, 3.2] m, and a wall at x in [6.0, 6.05) m with a door
    below y = 1.0 m."""
    import nav_core

    occ = nav_core.empty_room(10.0, 3.0).occupancy.copy()
    occ[20:, 120] = 100
    return nav_core.GridMap(occ, 0.05)


class GoalHarness(NavigatorHarness):
    """The harness with /map (latched) and /goal_pose publishers too."""

    def __init__(self, peer: Peer) -> None:
        super().__init__(peer)
        self.map_pub = peer.node.create_publisher(OccupancyGrid, "/map", LATCHED)
        self.goal_pub = peer.node.create_publisher(PoseStamped, "/goal_pose", 10)

    def send_map(self, grid_map: Any, nav: NodeProcess) -> None:
        pubs = (self.map_pub, self.goal_pub)
        ok = self.peer.spin_until(
            lambda: all(p.get_subscription_count() > 0 for p in pubs), timeout=30.0
        )
        assert ok, f"navigator did not subscribe /map and /goal_pose:\n{nav.log()}"
        self.map_pub.publish(convert.gridmap_to_occupancy_grid(grid_map))

    def send_goal(self, x: float, y: float) -> None:
        self.goal_pub.publish(convert.pose_stamped_from_xy(x, y))

    def until(
        self, what: str, ok: Any, nav: NodeProcess, send: Any = None, **tick: Any
    ) -> dict[str, Any]:
        """Tick (calling ``send()`` before each) until ``ok(status)``; bounded."""
        for _ in range(100):
            if send is not None:
                send()
            _, status = self.tick(corridor_scan(), ROOM_POSE, **tick)
            if status is not None and ok(status):
                return status
            assert nav.alive(), f"navigator exited while waiting for {what}:\n{nav.log()}"
        pytest.fail(f"never {what}; last status {self.statuses[-1:]}\n{nav.log()}")

    def drive_to(self, goal: tuple[float, float], nav: NodeProcess) -> None:
        self.until("drove to the goal", lambda s: s["state"] == "driving", nav,
                   send=lambda: self.send_goal(*goal))  # fmt: skip

    def refused(self, what: str, nav: NodeProcess, send: Any) -> dict[str, Any]:
        status = self.until(
            f"refused {what}", lambda s: s["state"] == "idle" and s.get("refused"), nav, send=send
        )
        return status


def test_navigator_survives_a_warning_then_a_bad_goal_and_logs_both_reasons(
    tmp_path: Path,
) -> None:
    """The navigator logged every severity from one line, which rclpy refuses: a WARN (stale
    scan), then an ERROR (a goal outside the map) raised ValueError in the /goal_pose callback
    and the process exited 1; the other way round the stale-scan reason was lost to it."""
    domain = next_domain_id()
    with (
        Peer(domain) as peer,
        NodeProcess("navigator", _nav_params(), domain_id=domain, workdir=tmp_path) as nav,
    ):
        h = GoalHarness(peer)
        h.wait_for_navigator(nav)
        h.send_map(_room_with_a_wall(), nav)
        for _ in range(2):  # warning then error, and (second round) error then warning
            h.drive_to((5.0, 1.7), nav)
            for _ in range(3):  # the scan stops: WARN "commanding zero: scan is stale"
                cmd, status = h.tick(None, ROOM_POSE)
            assert cmd == (0.0, 0.0)
            assert status is not None
            assert "stale" in status["reason"]
            status = h.refused("a goal outside the map", nav, send=lambda: h.send_goal(50.0, 1.7))
            assert "cannot plan" in status["refused"]
            assert "outside the map" in status["refused"]
            assert nav.alive(), nav.log()
        h.drive_to((5.0, 1.7), nav)  # and it still drives
        assert nav.alive(), nav.log()
        log = nav.log()
    assert "Logger severity cannot be changed" not in log
    assert "navigator error" not in log
    lines = log.splitlines()
    stale = [i for i, line in enumerate(lines) if "commanding zero: scan is stale" in line]
    bad_goal = [i for i, line in enumerate(lines) if "cannot plan from" in line]
    assert len(bad_goal) >= 2, log
    assert any(i > bad_goal[0] for i in stale), f"no stale-scan reason after an error:\n{log}"
    assert all("[WARN]" in lines[i] for i in stale), log
    assert all("[ERROR]" in lines[i] for i in bad_goal), log


DEGENERATE_SCAN_FIELDS = [
    ({"angle_increment": 0.0}, "angle_increment 0 rad is (nearly) 0"),
    ({"angle_increment": math.nan}, "angle_increment is nan"),
    ({"angle_increment": 0.1}, "more than a full turn"),
    ({"angle_min": 1e30}, "more than two turns"),
    ({"range_max": 0.0}, "range_max 0 m is not above range_min 0 m"),
]


def test_degenerate_scans_and_absurd_paths_stop_the_navigator_with_a_reason(
    tmp_path: Path,
) -> None:
    """A 0 increment drove at a wall at up to 1.14 m/s in POLICY mode without a fault; a /plan
    through walls or at 1e30 was followed without a word; a burst of goals logged one INFO
    line each."""
    domain = next_domain_id()
    params = _nav_params(log_throttle=2.0)
    good_path = np.array([[1.0, 1.7], [5.5, 1.7]], np.float32)
    with (
        Peer(domain) as peer,
        NodeProcess("navigator", params, domain_id=domain, workdir=tmp_path) as nav,
    ):
        h = GoalHarness(peer)
        h.wait_for_navigator(nav)
        h.send_map(_room_with_a_wall(), nav)

        def follow_good_path() -> None:
            h.until("took the path", lambda s: s["state"] == "driving", nav,
                    send=lambda: h.send_path(good_path))  # fmt: skip

        follow_good_path()
        for fields, reason in DEGENERATE_SCAN_FIELDS:
            for _ in range(2):
                cmd, status = h.tick(corridor_scan(), ROOM_POSE, scan_fields=fields)
                assert cmd == (0.0, 0.0), (fields, cmd, status)
                assert status is not None
                assert status["state"] == "stopped"
                assert status["reason"].startswith("degenerate scan geometry: "), status
                assert reason in status["reason"], status
            _assert_driving(h.tick(corridor_scan(), ROOM_POSE)[1], nav)

        absurd = {
            "more than 100000 m from the origin": [[1.0, 1.7], [5.0, 1e30]],
            "outside the map": [[1.0, 1.7], [20.0, 1.7]],
            "runs through an occupied cell": [[1.0, 1.7], [9.0, 1.7]],
        }
        for reason, points in absurd.items():
            follow_good_path()
            pts = np.asarray(points, np.float64)
            status = h.refused(reason, nav, send=lambda p=pts: h.send_path(p))
            assert reason in status["refused"], status
            assert status["refused"].startswith("refusing the path on /plan, stopping: ")
            cmd, status = h.tick(corridor_scan(), ROOM_POSE)  # it stays stopped
            assert status is not None
            assert status["state"] == "idle"
        follow_good_path()  # a good path is taken again, and the refusal forgotten
        assert h.statuses[-1].get("refused") is None
        # a new map with a wall across the path being followed stops the robot too
        walled = _room_with_a_wall()
        walled.occupancy[:, 60] = 100  # x in [3.0, 3.05) m
        h.map_pub.publish(convert.gridmap_to_occupancy_grid(walled))
        status = h.refused("the path on the new map", nav, send=None)
        assert status["refused"].startswith("the path does not fit the new map, stopping: ")
        assert "runs through an occupied cell" in status["refused"]
        h.map_pub.publish(convert.gridmap_to_occupancy_grid(_room_with_a_wall()))

        # A burst of goals: one "planned" INFO line per log_throttle (2 s), then a count.
        start = time.monotonic()
        for i in range(300):
            h.send_goal(3.0 + 0.5 * (i % 2), 1.7)
            peer.spin_for(0.002)
        peer.spin_for(2.5)
        h.until("took the last goal", lambda s: s["state"] == "driving", nav,
                send=lambda: h.send_goal(4.5, 1.7))  # fmt: skip
        windows = 1 + math.ceil((time.monotonic() - start) / 2.0)
        log = nav.log()
        assert nav.alive(), log
    planned = [line for line in log.splitlines() if "]: planned " in line]
    assert 2 <= len(planned) <= windows, "\n".join(planned)
    held = [int(m) for m in re.findall(r"\(and (\d+) more like it since the last", log)]
    assert held, log
    assert max(held) >= 20, planned  # many goals arrived, and their lines were held back
