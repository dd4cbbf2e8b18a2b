"""Message <-> numpy conversions of nav_core_robot, without a ROS graph (no rclpy.init)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="ROS 2 Jazzy wheels (ros-jazzy-*) are not installed")

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker

from nav_core.errors import MapError
from nav_core_robot import convert
from nav_core_robot.controller import ControllerConfig, world_to_robot


def _scan(ranges: list[float], range_min: float = 0.1, range_max: float = 10.0) -> LaserScan:
    msg = LaserScan()
    msg.angle_min = -math.pi
    msg.angle_increment = 2 * math.pi / len(ranges) if ranges else 0.0
    msg.range_min = range_min
    msg.range_max = range_max
    msg.ranges = [float(r) for r in ranges]
    msg.header.stamp.sec = 12
    msg.header.stamp.nanosec = 500_000_000
    return msg


def test_scan_special_values_follow_rep117() -> None:
    msg = _scan([1.0, math.nan, math.inf, -math.inf, 0.05, 12.0, 3.5, 0.0])
    scan = convert.scan_to_numpy(msg)
    assert scan.ranges.dtype == np.float32
    expected = [1.0, math.inf, math.inf, 0.1, math.inf, math.inf, 3.5, math.inf]
    np.testing.assert_allclose(scan.ranges, np.float32(expected))
    # NaN, below range_min (0.05 and the driver's 0.0) and beyond range_max: invalid
    assert scan.n_invalid == 4
    assert scan.valid_fraction == pytest.approx(0.5)
    assert scan.min_range() == pytest.approx(0.1)  # -inf = closer than range_min: obstacle
    assert scan.stamp == pytest.approx(12.5)
    assert scan.angle_min == pytest.approx(-math.pi)
    assert scan.angle_increment == pytest.approx(2 * math.pi / 8)


def test_empty_and_all_nan_scans() -> None:
    empty = convert.scan_to_numpy(_scan([]))
    assert empty.n_beams == 0
    assert empty.valid_fraction == 0.0
    assert empty.min_range() == math.inf
    nan = convert.scan_to_numpy(_scan([math.nan] * 720))
    assert nan.valid_fraction == 0.0
    assert np.isinf(nan.ranges).all()


def test_scan_round_trip() -> None:
    ranges = np.linspace(0.5, 9.5, 720).astype(np.float32)
    ranges[::7] = np.inf
    msg = convert.scan_from_numpy(
        ranges, -math.pi, 2 * math.pi / 720, 10.0, stamp=convert.seconds_to_stamp(3.25)
    )
    assert msg.angle_max == pytest.approx(-math.pi + 719 * 2 * math.pi / 720)
    back = convert.scan_to_numpy(msg)
    np.testing.assert_array_equal(back.ranges, ranges)
    assert back.n_invalid == 0
    assert back.stamp == pytest.approx(3.25)


@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.0, math.pi - 1e-6, -math.pi / 2])
def test_odometry_pose_and_velocity(yaw: float) -> None:
    msg = convert.odometry_from_state((1.5, -2.0, yaw), (0.7, -0.2), frame_id="odom")
    assert isinstance(msg, Odometry)
    x, y, th = convert.odometry_to_pose(msg)
    assert (x, y) == (1.5, -2.0)
    assert math.isclose(math.remainder(th - yaw, 2 * math.pi), 0.0, abs_tol=1e-9)
    assert convert.odometry_to_velocity(msg) == pytest.approx((0.7, -0.2))
    assert msg.header.frame_id == "odom"
    assert msg.child_frame_id == "base_link"


def test_yaw_from_unnormalised_quaternion() -> None:
    q = convert.quaternion_from_yaw(1.0)
    q.x, q.y, q.z, q.w = 0.0, 0.0, 3 * q.z, 3 * q.w
    assert convert.yaw_from_quaternion(q) == pytest.approx(1.0)


def test_path_round_trip_and_headings() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]], np.float32)
    msg = convert.path_from_numpy(pts, frame_id="map")
    assert len(msg.poses) == 3
    np.testing.assert_allclose(convert.path_to_numpy(msg), pts)
    yaws = [convert.yaw_from_quaternion(p.pose.orientation) for p in msg.poses]
    np.testing.assert_allclose(yaws, [0.0, math.pi / 2, math.pi / 2], atol=1e-9)
    empty = convert.path_to_numpy(convert.path_from_numpy(np.zeros((0, 2))))
    assert empty.shape == (0, 2)


def test_occupancy_grid_round_trip_keeps_row_order() -> None:
    occ = np.zeros((3, 4), np.int8)
    occ[0, 0] = 100  # the cell at the origin
    occ[2, 3] = -1
    msg = convert.numpy_to_occupancy_grid(occ, 0.05, (-1.0, 2.0, 0.0))
    assert (msg.info.width, msg.info.height) == (4, 3)
    assert msg.data[0] == 100  # OccupancyGrid.data starts at the origin cell
    assert msg.data[11] == -1
    back, res, origin = convert.occupancy_grid_to_numpy(msg)
    np.testing.assert_array_equal(back, occ)
    assert res == pytest.approx(0.05)
    assert origin == pytest.approx((-1.0, 2.0, 0.0))


def test_occupancy_grid_errors() -> None:
    msg = convert.numpy_to_occupancy_grid(np.zeros((2, 2), np.int8), 0.1, (0.0, 0.0, 0.0))
    msg.info.width = 3
    with pytest.raises(MapError, match="4 cells"):
        convert.occupancy_grid_to_numpy(msg)
    rotated = convert.numpy_to_occupancy_grid(np.zeros((2, 2), np.int8), 0.1, (0.0, 0.0, 0.5))
    with pytest.raises(MapError, match="rotated"):
        convert.occupancy_grid_to_numpy(rotated)
    bad = OccupancyGrid()
    with pytest.raises(MapError, match="resolution"):
        convert.occupancy_grid_to_numpy(bad)


def test_occupancy_grid_and_gridmap_round_trip() -> None:
    import nav_core

    occ = np.zeros((4, 6), np.int8)
    occ[0, :] = 100
    occ[3, 5] = -1
    grid = nav_core.GridMap(occ, 0.1, (2.0, -1.0, 0.0))
    msg = convert.gridmap_to_occupancy_grid(grid, frame_id="map")
    assert msg.header.frame_id == "map"
    assert (msg.info.width, msg.info.height) == (6, 4)
    back = convert.occupancy_grid_to_gridmap(msg)
    np.testing.assert_array_equal(back.occupancy, occ)
    assert back.resolution == pytest.approx(0.1)
    assert tuple(back.origin) == pytest.approx((2.0, -1.0, 0.0))


def test_twists() -> None:
    t = convert.action_to_twist(0.4, -1.2)
    assert isinstance(t, Twist)
    assert (t.linear.x, t.angular.z, t.linear.y) == (0.4, -1.2, 0.0)
    ts = convert.action_to_twist_stamped(0.4, -1.2, frame_id="base")
    assert isinstance(ts, TwistStamped)
    assert ts.header.frame_id == "base"
    assert convert.twist_to_action(ts) == (0.4, -1.2)
    assert convert.twist_to_action(t) == (0.4, -1.2)


def test_pedestrian_markers_skip_padding() -> None:
    peds = np.array([[1.0, 2.0, 0.5, 0.0], [np.nan] * 4, [-3.0, 0.5, 0.0, -1.0]])
    arr = convert.pedestrians_to_markers(peds, frame_id="map")
    assert arr.markers[0].action == Marker.DELETEALL
    bodies = [m for m in arr.markers[1:] if m.type == Marker.CYLINDER]
    arrows = [m for m in arr.markers[1:] if m.type == Marker.ARROW]
    assert [(m.pose.position.x, m.pose.position.y) for m in bodies] == [(1.0, 2.0), (-3.0, 0.5)]
    assert len({m.id for m in arr.markers[1:]}) == 4
    assert convert.yaw_from_quaternion(arrows[1].pose.orientation) == pytest.approx(-math.pi / 2)
    assert arrows[0].scale.x == pytest.approx(0.5)
    assert len(convert.pedestrians_to_markers(np.zeros((0, 4))).markers) == 1


def test_stamps() -> None:
    st = convert.seconds_to_stamp(1.9999999999)
    assert (st.sec, st.nanosec) == (2, 0)
    assert convert.stamp_to_seconds(convert.seconds_to_stamp(7.125)) == pytest.approx(7.125)
    with pytest.raises(ValueError, match="finite"):
        convert.seconds_to_stamp(math.nan)


def test_world_to_robot_frame() -> None:
    # robot at (1, 1) heading +y: a point 2 m further along +y is straight ahead,
    # a point at +x from the robot is on its right (negative y in the robot frame).
    pts = world_to_robot([[1.0, 3.0], [2.0, 1.0]], (1.0, 1.0, math.pi / 2))
    np.testing.assert_allclose(pts, [[2.0, 0.0], [0.0, -1.0]], atol=1e-6)


def test_controller_config_is_checked() -> None:
    from nav_core.errors import ConfigError

    with pytest.raises(ConfigError, match="v_min"):
        ControllerConfig(v_min=0.5)
    with pytest.raises(ConfigError, match="inflation_radius"):
        ControllerConfig(inflation_radius=0.1)
    with pytest.raises(ConfigError, match="robot_radius"):
        ControllerConfig(robot_radius=-1.0)


def test_step_stamps_are_exact_multiples_of_the_period() -> None:
    period_ns = 100_000_000
    stamps = [convert.steps_to_stamp(k, period_ns) for k in range(100_000)]
    assert all(s.sec * 1_000_000_000 + s.nanosec == k * period_ns for k, s in enumerate(stamps))
    assert (stamps[23].sec, stamps[23].nanosec) == (2, 300_000_000)  # a float clock gave 2.29999995
    with pytest.raises(ValueError, match="steps >= 0"):
        convert.steps_to_stamp(-1, period_ns)
    with pytest.raises(ValueError, match="2\\*\\*31"):
        convert.steps_to_stamp(2**31 * 10, period_ns)
