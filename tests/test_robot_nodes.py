"""The navigator and sim_bridge nodes as separate processes over loopback (real rclpy).

The navigator runs on sim time, driven by /clock from the test: each test step publishes the
scan and odometry of time t, then /clock = t, and waits for the navigator's answer of that
tick. Ages, timeouts and control periods are therefore counted in sim time and do not depend
on how busy the machine is; every wait has a wall-clock bound.
"""

from __future__ import annotations

import json
import math
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="ROS 2 Jazzy wheels (ros-jazzy-*) are not installed")

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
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
    ) -> tuple[tuple[float, float] | None, dict[str, Any] | None]:
        """Publish scan/odom at the next time, then the clock; return (cmd, status) of it."""
        self.t = round(self.t + PERIOD, 6)
        stamp = convert.seconds_to_stamp(self.t)
        if scan is not None:
            self.scan_pub.publish(
                convert.scan_from_numpy(scan, ANGLE_MIN, ANGLE_INC, 10.0, stamp=stamp)
            )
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


def test_invalid_parameter_exits_with_a_clear_message(tmp_path: Path) -> None:
    domain = next_domain_id()
    nav = NodeProcess(
        "navigator", _nav_params(trigger="sometimes"), domain_id=domain, workdir=tmp_path
    )
    try:
        nav.proc.wait(timeout=60.0)
    finally:
        rc = nav.stop()
    assert rc == 2
    assert "trigger must be 'timer' or 'scan'" in nav.log()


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
        status_sub = peer.node.create_subscription(
            String, "/nav_status", lambda m: statuses.append(json.loads(m.data)), 50
        )
        peer.node.create_subscription(
            String, "/sim_state", lambda m: states.append(json.loads(m.data)), 50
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
