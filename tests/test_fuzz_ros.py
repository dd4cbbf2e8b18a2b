"""The fuzz harness, robot side: ROS messages with degenerate geometry, at every layer.

Contracts, for *any* input:

* scan geometry (angle_min, angle_increment, beam count, range_min/range_max): the robot's
  ``convert.scan_geometry_fault`` and the binding (``nav_core.ControlStep.step``,
  ``nav_core.command_clearance``) agree on which angles are degenerate; the binding refuses
  them with a ``ConfigError`` naming the field and accepts the rest;
* the controller gives a zero command and a reason for a degenerate scan, else a finite
  command within the limits;
* ``path_fault`` accepts only finite, sane paths inside the map and clear of its walls;
* the navigator node's callbacks (in this process, messages handed in directly) never raise,
  whatever arrives in whatever order; every command it publishes is finite and within the
  limits; every status is strict JSON; a degenerate scan stops it with its reason.

Profiles as in ``tests/test_fuzz.py`` (``ci`` by default, ``NAV_CORE_FUZZ=long`` for a long
search; registered in ``tests/conftest.py``). Skipped without the ROS 2 message packages.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import nav_core
from nav_core.errors import ConfigError

pytest.importorskip("rclpy", reason="ROS 2 Jazzy wheels (ros-jazzy-*) are not installed")

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from sensor_msgs.msg import LaserScan

from nav_core_robot import convert
from nav_core_robot.controller import (
    PATH_COORD_LIMIT,
    ControllerConfig,
    NavigationController,
    path_fault,
)


def scaled(fraction: float, *, minimum: int = 5) -> settings:
    """The loaded profile's example budget times ``fraction`` (for the costlier tests)."""
    n = max(minimum, int(settings().max_examples * fraction))  # settings(): the loaded profile
    return settings(max_examples=n, suppress_health_check=[HealthCheck.too_slow])


# -- strategies: the geometry of a LaserScan, degenerate and not --------------------------------

F32 = st.floats(width=32, allow_nan=True, allow_infinity=True)
"""Any float32 value, as a LaserScan's float32 fields can hold."""
INCREMENTS = st.one_of(
    st.sampled_from([0.0, -0.0, 1e-45, 1e-9, 9e-7, 1.1e-6, math.nan, math.inf, -math.inf,
                     2 * math.pi, 7.0, 1e30, 2 * math.pi / 720, -2 * math.pi / 360,
                     2 * math.pi / 719, math.radians(0.25)]),
    st.floats(-0.05, 0.05),  # real lidars, and ones too fine or too coarse
    F32,
)  # fmt: skip
ANGLE_MINS = st.one_of(
    st.sampled_from([-math.pi, 0.0, -2.356, math.nan, math.inf, -math.inf, 1e30, -1e30,
                     4 * math.pi, 12.6, -13.0]),
    st.floats(-8.0, 8.0, width=32),
    F32,
)  # fmt: skip
RANGE_LIMITS = st.one_of(
    st.sampled_from([0.0, -0.0, -1.0, 0.05, 0.12, 10.0, 30.0, math.inf, -math.inf, math.nan]),
    st.floats(-1.0, 40.0, width=32),
)
N_BEAMS = st.one_of(st.sampled_from([0, 1, 2, 360, 719, 720, 721, 1081]), st.integers(0, 1500))


def ranges_for(n: int, seed: int) -> np.ndarray:
    """``n`` raw ranges [m]: returns, no-returns (inf), NaN, too-close (-inf) and driver zeros."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.0, 12.0, n).astype(np.float32)
    kind = rng.integers(0, 20, n)
    r[kind == 0] = np.nan
    r[kind == 1] = np.inf
    r[kind == 2] = -np.inf
    r[kind == 3] = 0.0
    return r


def laser_scan(
    n: int, seed: int, angle_min: float, angle_increment: float, range_min: float,
    range_max: float,
) -> LaserScan:  # fmt: skip
    msg = LaserScan()
    msg.ranges = ranges_for(n, seed)
    msg.angle_min, msg.angle_increment = angle_min, angle_increment
    msg.range_min, msg.range_max = range_min, range_max
    return msg


def f32(value: float) -> float:
    with np.errstate(over="ignore"):
        return float(np.float32(value))


def clean_geometry(n: int, angle_min: float, angle_increment: float) -> bool:
    """Clearly sane angles (far from every bound): a real lidar's."""
    a0, inc = f32(angle_min), f32(angle_increment)
    return (
        math.isfinite(a0)
        and abs(a0) <= 2 * math.pi
        and math.isfinite(inc)
        and 1e-4 <= abs(inc) <= 6.28
        and max(n - 1, 0) * abs(inc) <= 2 * math.pi
    )


def clearly_degenerate(n: int, angle_min: float, angle_increment: float) -> bool:
    """Clearly degenerate angles (far from every bound)."""
    a0, inc = f32(angle_min), f32(angle_increment)
    return (
        not math.isfinite(a0)
        or abs(a0) > 5 * math.pi
        or not math.isfinite(inc)
        or inc == 0.0
        or abs(inc) < 1e-7
        or abs(inc) > 2 * math.pi + 0.01
        or max(n - 1, 0) * abs(inc) > 2 * math.pi + 0.01
    )


# -- scan geometry: the robot's check and the binding's agree -----------------------------------


@given(n=N_BEAMS, seed=st.integers(0, 2**32 - 1), angle_min=ANGLE_MINS, angle_increment=INCREMENTS)
def test_the_binding_refuses_exactly_the_degenerate_angles(
    n: int, seed: int, angle_min: float, angle_increment: float
) -> None:
    fault = convert.scan_geometry_fault(n, angle_min, angle_increment)
    if clean_geometry(n, angle_min, angle_increment):
        assert fault is None
    if clearly_degenerate(n, angle_min, angle_increment):
        assert fault is not None
    ranges = convert.scan_to_numpy(laser_scan(n, seed, 0.0, 0.01, 0.05, 10.0)).ranges
    step = nav_core.ControlStep()
    step.set_path(np.array([[0.0, 0.0], [5.0, 0.0]], np.float32), (0.0, 0.0))
    calls = {
        "ControlStep.step": lambda: step.step(
            ranges, angle_min, angle_increment, (0.0, 0.0, 0.0), (0.3, 0.0)
        )["scan_clearance"],
        "command_clearance": lambda: nav_core.command_clearance(
            ranges, angle_min, angle_increment, (0.5, 0.2)
        ),
    }
    for name, call in calls.items():
        if fault is None:
            clearance = call()
            assert not math.isnan(clearance), name
            assert clearance >= -0.25 - 1e-6, name  # at worst a return at the centre
        else:
            field = "angle_min" if fault.startswith("angle_min") else "angle_increment"
            with pytest.raises(ConfigError, match=f"^{field}: "):
                call()


@pytest.fixture(scope="module")
def controller() -> NavigationController:
    from nav_core.supervisor import Supervisor, SupervisorParams

    # the action-aware supervisor: it also calls command_clearance on the scan
    sup = Supervisor(SupervisorParams(command_horizon=0.3))
    return NavigationController(ControllerConfig(), lambda obs: np.array([1.0, 0.3]), sup)


@scaled(1.0)
@given(n=N_BEAMS, seed=st.integers(0, 2**32 - 1), angle_min=ANGLE_MINS,
       angle_increment=INCREMENTS, range_min=RANGE_LIMITS, range_max=RANGE_LIMITS,
       offset=st.sampled_from([0.0, 0.0, math.pi, -7.0]))  # fmt: skip
def test_any_laserscan_gives_a_zero_command_with_a_reason_or_a_sane_command(
    controller: NavigationController, n: int, seed: int, angle_min: float,
    angle_increment: float, range_min: float, range_max: float, offset: float,
) -> None:  # fmt: skip
    import dataclasses

    msg = laser_scan(n, seed, angle_min, angle_increment, range_min, range_max)
    scan = convert.scan_to_numpy(msg)
    if offset:  # the navigator's scan_angle_offset (mount yaw) shifts angle_min afterwards
        scan = dataclasses.replace(scan, angle_min=scan.angle_min + offset)
    r_min = max(range_min, 0.0) if math.isfinite(range_min) else 0.0
    if math.isnan(range_max) or range_max <= r_min:
        assert scan.fault is not None
        if clean_geometry(n, angle_min, angle_increment):  # (else the angles' fault is told)
            assert "range_max" in scan.fault
    if clearly_degenerate(n, angle_min, angle_increment):
        assert scan.fault is not None
    controller.set_path(np.array([[0.0, 0.0], [6.0, 0.0]]))
    res = controller.step(scan, (0.0, 0.0, 0.0), (0.4, 0.0))
    expected = controller.scan_fault(scan)
    if expected is not None:
        assert res.fault == f"degenerate scan geometry: {expected}"
        assert res.action == (0.0, 0.0)
        assert res.mode_name == "STOPPED"
        return
    assert res.fault is None
    v, w = res.action
    assert math.isfinite(v)
    assert math.isfinite(w)
    assert -0.5 <= v <= 1.5
    assert -1.5 <= w <= 1.5
    assert res.mode in (0, 1, 2)


# -- global paths ------------------------------------------------------------------------------

COORDS = st.one_of(
    st.floats(-1.0, 8.0),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e30, -1e30, 2 * PATH_COORD_LIMIT, 1e3]),
    st.floats(allow_nan=True, allow_infinity=True),
)


@st.composite
def small_maps(draw: st.DrawFn) -> Any:
    """A room up to 6 x 4 m with random wall cells and unknown patches, or None (no map)."""
    if draw(st.booleans()):
        return None
    w, h = draw(st.integers(1, 120)), draw(st.integers(1, 80))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    occ = rng.choice(np.array([0, 0, 0, 0, 0, 0, 100, -1], np.int8), size=(h, w))
    origin = draw(st.sampled_from([(0.0, 0.0, 0.0), (-1.0, 0.5, 0.0)]))
    return nav_core.GridMap(occ, 0.05, origin)


@given(points=st.lists(st.tuples(COORDS, COORDS), max_size=8), grid_map=small_maps())
def test_path_fault_accepts_only_sane_paths_inside_the_map_and_clear_of_walls(
    points: list[tuple[float, float]], grid_map: Any
) -> None:
    pts = np.asarray(points, np.float64).reshape(-1, 2)
    fault = path_fault(pts, grid_map)
    if fault is not None:
        assert fault.startswith(("point ", "segment ", "the path has no points")), fault
        return
    assert pts.shape[0] >= 1
    assert np.isfinite(pts).all()
    assert (np.abs(pts) <= PATH_COORD_LIMIT).all()
    if grid_map is None:
        return
    for x, y in pts:
        assert grid_map.contains(float(x), float(y))
        row, col = grid_map.world_to_cell(float(x), float(y))
        assert grid_map.occupancy[row, col] < 100  # no vertex in a wall (unknown is no wall)


# -- the navigator node: its callbacks, fed any message sequence --------------------------------

V_MIN, V_MAX, W_MAX = -0.5, 1.5, 1.5


@pytest.fixture(scope="module")
def ros_context() -> Iterator[Any]:
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from nav_core_robot.testing import next_domain_id

    context = Context()
    rclpy.init(
        context=context, domain_id=next_domain_id(), signal_handler_options=SignalHandlerOptions.NO
    )
    yield context
    rclpy.try_shutdown(context=context)


class Recorder:
    """Stands in for the node's publishers: keeps every command and status."""

    def __init__(self) -> None:
        self.commands: list[tuple[float, float]] = []
        self.statuses: list[dict[str, Any]] = []

    def command(self, v: float, w: float) -> None:
        self.commands.append((float(v), float(w)))

    def publish(self, msg: Any) -> None:  # the status publisher's publish
        def no_nan(name: str) -> None:
            raise AssertionError(f"status is not strict JSON ({name}): {msg.data}")

        self.statuses.append(json.loads(msg.data, parse_constant=no_nan))


def _navigator(context: Any, recorder: Recorder) -> Any:
    from rclpy.parameter import Parameter

    from nav_core_robot.navigator import NavigatorNode

    overrides = [
        Parameter("policy", value="dwa"),
        Parameter("scan_timeout", value=1e6),  # wall-clock time passes between the events
        Parameter("odom_timeout", value=1e6),
        Parameter("log_throttle", value=60.0),  # keep the test's output short
    ]
    node = NavigatorNode(context=context, parameter_overrides=overrides)
    node.publish_command = recorder.command  # type: ignore[method-assign]
    node._status_pub = recorder  # type: ignore[assignment]  # (statuses go to the recorder)
    return node


@st.composite
def messages(draw: st.DrawFn) -> tuple[str, Any]:
    """One event for the navigator: a message on one of its topics, or a control tick."""
    kind = draw(st.sampled_from(["scan", "scan", "odom", "goal", "plan", "map", "tick", "tick"]))
    if kind == "scan":
        n = draw(st.sampled_from([0, 1, 90, 360]))
        msg = laser_scan(n, draw(st.integers(0, 2**32 - 1)), draw(ANGLE_MINS), draw(INCREMENTS),
                         draw(RANGE_LIMITS), draw(RANGE_LIMITS))  # fmt: skip
        return kind, msg
    if kind == "odom":
        msg = Odometry()
        msg.pose.pose.position.x, msg.pose.pose.position.y = draw(COORDS), draw(COORDS)
        q = msg.pose.pose.orientation
        q.z, q.w = draw(st.one_of(st.just(0.0), F32)), draw(st.one_of(st.just(1.0), F32))
        msg.twist.twist.linear.x = draw(st.one_of(st.floats(-1, 2), F32))
        msg.twist.twist.angular.z = draw(st.one_of(st.floats(-2, 2), F32))
        return kind, msg
    if kind == "goal":
        msg = PoseStamped()
        msg.header.frame_id = draw(st.sampled_from(["map", "map", "", "odom"]))
        msg.pose.position.x, msg.pose.position.y = draw(COORDS), draw(COORDS)
        msg.pose.orientation.w = 1.0
        return kind, msg
    if kind == "plan":
        pts = draw(st.lists(st.tuples(COORDS, COORDS), max_size=6))
        msg = Path()
        msg.header.frame_id = draw(st.sampled_from(["map", "map", "odom"]))
        for x, y in pts:
            p = PoseStamped()
            p.pose.position.x, p.pose.position.y = x, y
            msg.poses.append(p)
        return kind, msg
    if kind == "map":
        grid_map = draw(small_maps())
        if grid_map is None:
            msg = OccupancyGrid()  # an empty grid: not a map
            msg.info.width = draw(st.integers(0, 3))
            msg.info.resolution = draw(st.one_of(st.just(0.05), F32))
            return kind, msg
        return kind, convert.gridmap_to_occupancy_grid(grid_map)
    return kind, None


@scaled(0.6)
@given(events=st.lists(messages(), min_size=1, max_size=12))
def test_navigator_callbacks_survive_any_messages_in_any_order(
    ros_context: Any, events: list[tuple[str, Any]]
) -> None:
    recorder = Recorder()
    node = _navigator(ros_context, recorder)
    try:
        callbacks = {sub.topic_name: sub.callback for sub in node.subscriptions}
        topic = {"scan": "/scan", "odom": "/odom", "goal": "/goal_pose", "plan": "/plan",
                 "map": "/map"}  # fmt: skip
        # A sane start: a pose, a map-free straight path, a good scan; then the events.
        start = [
            ("odom", convert.odometry_from_state((0.0, 0.0, 0.0), (0.0, 0.0))),
            ("plan", convert.path_from_numpy([[0.0, 0.0], [5.0, 0.0]])),
            ("scan", laser_scan(360, 0, -math.pi, 2 * math.pi / 360, 0.05, 10.0)),
        ]
        last_scan: convert.ScanData | None = None
        for kind, msg in [*start, *events, ("tick", None)]:
            n_cmd, n_status = len(recorder.commands), len(recorder.statuses)
            if kind == "tick":
                node._tick(act=True)  # never raises (its own guard)
            else:
                callbacks[topic[kind]](msg)  # the guarded callback, as rclpy calls it
                if kind == "scan":
                    last_scan = convert.scan_to_numpy(msg)
            for v, w in recorder.commands[n_cmd:]:
                assert math.isfinite(v)
                assert math.isfinite(w)
                assert V_MIN <= v <= V_MAX
                assert -W_MAX <= w <= W_MAX
            if kind != "tick" or last_scan is None:
                continue
            new = recorder.statuses[n_status:]
            assert len(new) == 1
            geometry = node.controller.scan_fault(last_scan)
            event(f"tick: {new[0]['state']}")
            if last_scan.n_beams > 0 and geometry is not None:  # (0 beams: "empty scan")
                event("tick after a degenerate scan")
                assert new[0].get("reason") == f"degenerate scan geometry: {geometry}", new[0]
                assert new[0]["state"] in ("idle", "stopped")
                assert all(c == (0.0, 0.0) for c in recorder.commands[n_cmd:])
    finally:
        node.destroy_node()


# -- regressions found by the fuzzing above ----------------------------------------------------


@pytest.mark.parametrize("n", [0, 1])
def test_regression_an_increment_over_a_turn_is_degenerate_for_any_beam_count(n: int) -> None:
    """With 0 or 1 beams an increment of 7 rad spans nothing, so the robot's check let it pass,
    but the planners (command_clearance) refuse it: both now call it degenerate."""
    fault = convert.scan_geometry_fault(n, -math.pi, 7.0)
    assert fault == "angle_increment 7 rad is more than a full turn (2 pi)"
    ranges = np.full(n, np.inf, np.float32)
    with pytest.raises(ConfigError, match=r"^angle_increment: must be at most a full turn"):
        nav_core.command_clearance(ranges, -math.pi, 7.0, (0.5, 0.0))
    with pytest.raises(ConfigError, match=r"^angle_increment: must be at most a full turn"):
        nav_core.ControlStep().step(ranges, -math.pi, 7.0, (0.0, 0.0, 0.0), (0.0, 0.0))
