"""Pure conversions between ROS 2 messages and the numpy arrays nav_core works with.

Nothing here needs a running ROS graph (no ``rclpy.init``): every function takes or builds a
message object. Frames and layouts follow ``docs/conventions.md``: metres, seconds, radians,
angles counter-clockwise, occupancy rows starting at the map origin.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose, PoseStamped, Quaternion, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from sensor_msgs.msg import LaserScan
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from nav_core.errors import MapError

__all__ = [
    "ScanData",
    "action_to_twist",
    "action_to_twist_stamped",
    "gridmap_to_occupancy_grid",
    "numpy_to_occupancy_grid",
    "occupancy_grid_to_gridmap",
    "occupancy_grid_to_numpy",
    "odometry_from_state",
    "odometry_to_pose",
    "odometry_to_velocity",
    "path_from_numpy",
    "path_to_numpy",
    "pedestrians_to_markers",
    "pose_stamped_from_xy",
    "pose_stamped_to_pose",
    "quaternion_from_yaw",
    "scan_from_numpy",
    "scan_geometry_fault",
    "scan_to_numpy",
    "seconds_to_stamp",
    "stamp_to_seconds",
    "twist_to_action",
    "yaw_from_quaternion",
]


# --------------------------------------------------------------------------------------------
# Time and rotations
# --------------------------------------------------------------------------------------------


def stamp_to_seconds(stamp: Time) -> float:
    """``builtin_interfaces/Time`` -> seconds [s] as float."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


_STAMP_SEC_LIMIT = 2**31
"""``builtin_interfaces/Time.sec`` is an int32."""


def steps_to_stamp(steps: int, period_ns: int) -> Time:
    """The time of ``steps`` whole control periods of ``period_ns`` [ns], exact (no float)."""
    if steps < 0 or period_ns <= 0:
        raise ValueError(f"need steps >= 0 and period_ns > 0, got {steps} and {period_ns}")
    ns = steps * period_ns
    if ns // 1_000_000_000 >= _STAMP_SEC_LIMIT:
        raise ValueError(f"a ROS time stamp needs seconds < 2**31, got {ns} ns")
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds_to_stamp(seconds: float) -> Time:
    """Seconds [s] (>= 0 and < 2**31: ``Time.sec`` is an int32) -> ``builtin_interfaces/Time``."""
    if not math.isfinite(seconds) or seconds < 0.0:
        raise ValueError(f"a ROS time stamp needs finite seconds >= 0, got {seconds!r}")
    sec = math.floor(seconds)
    nanosec = round((seconds - sec) * 1e9)
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    if sec >= _STAMP_SEC_LIMIT:
        raise ValueError(
            f"a ROS time stamp needs seconds < 2**31 (Time.sec is an int32), got {seconds!r}"
        )
    return Time(sec=sec, nanosec=nanosec)


def yaw_from_quaternion(q: Quaternion) -> float:
    """Heading [rad] in (-pi, pi] of a quaternion (rotation about z of a planar robot).

    Uses the general ZYX formula, so a slightly tilted IMU-fused orientation still gives its
    yaw; the quaternion need not be normalised.
    """
    siny_cosp = 2.0 * (q.w * q.z + q.x * q.y)
    cosy_cosp = q.w * q.w + q.x * q.x - q.y * q.y - q.z * q.z  # = 1 - 2(y² + z²) if |q| = 1
    return math.atan2(siny_cosp, cosy_cosp)


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """Quaternion of a rotation by ``yaw`` [rad] about z (ValueError for NaN or inf)."""
    if not math.isfinite(yaw):
        raise ValueError(f"yaw must be a finite angle [rad], got {yaw!r}")
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


# --------------------------------------------------------------------------------------------
# LaserScan
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ScanData:
    """A laser scan as nav_core expects it: ``inf`` where a beam has no usable return."""

    ranges: npt.NDArray[np.float32]
    """(n,) ranges [m]; ``inf`` for no return or an invalid reading."""
    angle_min: float
    """Angle of beam 0 [rad] in the sensor frame (x forward, counter-clockwise)."""
    angle_increment: float
    """Angle between beams [rad] (may be negative for a sensor mounted upside down)."""
    range_max: float
    """Largest valid range [m]."""
    n_invalid: int
    """Beams that were NaN (an erroneous reading, REP 117) or otherwise unusable."""
    stamp: float
    """Header stamp [s]."""
    fault: str | None = None
    """Why the message's geometry makes the scan unusable (:func:`scan_geometry_fault` of its
    angles and range limits), or None."""

    @property
    def n_beams(self) -> int:
        """Number of beams ``n``."""
        return int(self.ranges.shape[0])

    @property
    def valid_fraction(self) -> float:
        """Share of beams that held a reading (a return or a clear "nothing in range")."""
        return 0.0 if self.n_beams == 0 else 1.0 - self.n_invalid / self.n_beams

    def min_range(self) -> float:
        """Smallest range [m] (``inf`` if no beam returned)."""
        return float(np.min(self.ranges)) if self.n_beams else math.inf


MAX_ABS_ANGLE_MIN = 4.0 * math.pi
"""[rad] Largest ``|angle_min|``: beam 0 within two turns of forward (a lidar's own start plus a
mount offset); beyond, float32 beam angles lose the increment (at 1e30 every beam is one)."""
MIN_ABS_ANGLE_INCREMENT = 1e-6
"""[rad] Smallest ``|angle_increment|``: no lidar spaces beams a millionth of a radian apart; a
smaller value is a driver's 0, which puts every beam in one direction."""
SPAN_TOLERANCE = 1e-3
"""[rad] Rounding allowed when the beams cover exactly a full turn (first and last coincide)."""


def _f32(value: float) -> float:
    """``value`` as the float32 the control step receives (inf beyond float32's range)."""
    with np.errstate(over="ignore"):
        return float(np.float32(value))


def scan_geometry_fault(
    n_beams: int,
    angle_min: float,
    angle_increment: float,
    range_min: float = 0.0,
    range_max: float = math.inf,
) -> str | None:
    """Why a scan's geometry is degenerate (the reason, for the log and the status), or None.

    Degenerate: ``angle_min`` not finite or more than :data:`MAX_ABS_ANGLE_MIN` from forward;
    ``angle_increment`` not finite or smaller in size than :data:`MIN_ABS_ANGLE_INCREMENT`
    (a 0 increment puts every beam straight along ``angle_min``) or larger than a full turn;
    the beams spanning more than a full turn (``(n - 1) |angle_increment| > 2 pi``, up to
    :data:`SPAN_TOLERANCE`);
    ``range_max`` NaN or not above ``range_min`` (negative or non-finite ``range_min`` counts
    as 0, as in :func:`scan_to_numpy`). The angles are judged as the float32 values the
    control step gets; ``nav_core.ControlStep.step`` and ``nav_core.command_clearance`` refuse
    the same angles.
    """
    a0, inc = _f32(angle_min), _f32(angle_increment)
    if not math.isfinite(a0):
        return f"angle_min is {a0} (not finite)"
    if abs(a0) > MAX_ABS_ANGLE_MIN:
        return f"angle_min {a0:g} rad is more than two turns (4 pi) from forward"
    if not math.isfinite(inc):
        return f"angle_increment is {inc} (not finite)"
    if abs(inc) < MIN_ABS_ANGLE_INCREMENT:
        return (
            f"angle_increment {inc:g} rad is (nearly) 0: every beam would point along "
            f"angle_min (need |angle_increment| >= {MIN_ABS_ANGLE_INCREMENT:g} rad)"
        )
    if abs(inc) > _f32(2.0 * math.pi):  # (any beam count: the planners refuse it too)
        return f"angle_increment {inc:g} rad is more than a full turn (2 pi)"
    span = max(n_beams - 1, 0) * abs(inc)
    if span > 2.0 * math.pi + SPAN_TOLERANCE:
        return (
            f"{n_beams} beams {inc:g} rad apart span {span:.3f} rad, more than a full turn "
            "(2 pi): beams would overlap"
        )
    r_min = max(float(range_min), 0.0) if math.isfinite(range_min) else 0.0
    r_max = float(range_max)
    if math.isnan(r_max):
        return "range_max is NaN"
    if not r_max > r_min:
        return f"range_max {r_max:g} m is not above range_min {r_min:g} m: no range is valid"
    return None


def scan_to_numpy(msg: LaserScan) -> ScanData:
    """Clean a ``sensor_msgs/LaserScan`` into :class:`ScanData`.

    REP 117 semantics: ``+inf`` = nothing within ``range_max`` (kept as ``inf``); ``-inf`` =
    something closer than ``range_min`` (kept as an obstacle at ``range_min``, the safe
    reading); NaN = an erroneous reading (becomes ``inf`` and counts in ``n_invalid``).
    Finite values below ``range_min`` or above ``range_max`` are outside the sensor's valid
    band and are treated like NaN (many drivers report 0 for "no echo"). A negative or
    non-finite ``range_min`` counts as 0 (no range is negative). A degenerate geometry
    (:func:`scan_geometry_fault`) is kept in ``fault``: the controller then commands zero.
    """
    ranges = np.asarray(msg.ranges, dtype=np.float32).copy()
    range_min = max(float(msg.range_min), 0.0) if math.isfinite(msg.range_min) else 0.0
    range_max = float(msg.range_max) if msg.range_max > 0 else math.inf
    nan = np.isnan(ranges)
    too_close = np.isneginf(ranges)
    finite = np.isfinite(ranges)
    out_of_band = finite & ((ranges < range_min) | (ranges > range_max))
    ranges[nan | out_of_band] = np.inf
    ranges[too_close] = np.float32(range_min)
    return ScanData(
        ranges=ranges,
        angle_min=float(msg.angle_min),
        angle_increment=float(msg.angle_increment),
        range_max=range_max,
        n_invalid=int(np.count_nonzero(nan | out_of_band)),
        stamp=stamp_to_seconds(msg.header.stamp),
        fault=scan_geometry_fault(
            int(ranges.shape[0]),
            float(msg.angle_min),
            float(msg.angle_increment),
            float(msg.range_min),
            float(msg.range_max),
        ),
    )


def scan_from_numpy(
    ranges: npt.ArrayLike,
    angle_min: float,
    angle_increment: float,
    range_max: float,
    *,
    range_min: float = 0.0,
    frame_id: str = "base_scan",
    stamp: Time | None = None,
    scan_time: float = 0.1,
) -> LaserScan:
    """Build a ``LaserScan`` from nav_core ranges [m] (``inf`` = no return)."""
    r = np.ascontiguousarray(ranges, dtype=np.float32)
    if r.ndim != 1:
        raise ValueError(f"ranges must be 1-D (n_beams,), got shape {r.shape}")
    n = r.shape[0]
    msg = LaserScan()
    msg.header = Header(frame_id=frame_id, stamp=stamp if stamp is not None else Time())
    msg.angle_min = float(angle_min)
    msg.angle_increment = float(angle_increment)
    msg.angle_max = float(angle_min + angle_increment * max(n - 1, 0))
    msg.time_increment = 0.0
    msg.scan_time = float(scan_time)
    msg.range_min = float(range_min)
    msg.range_max = float(range_max)
    msg.ranges = r
    return msg


# --------------------------------------------------------------------------------------------
# Odometry, poses, twists
# --------------------------------------------------------------------------------------------


def odometry_to_pose(msg: Odometry) -> tuple[float, float, float]:
    """``nav_msgs/Odometry`` -> pose ``(x [m], y [m], yaw [rad])`` in ``header.frame_id``."""
    p = msg.pose.pose
    return float(p.position.x), float(p.position.y), yaw_from_quaternion(p.orientation)


def odometry_to_velocity(msg: Odometry) -> tuple[float, float]:
    """``nav_msgs/Odometry`` -> ``(v [m/s], w [rad/s])`` in ``child_frame_id`` (the base)."""
    t = msg.twist.twist
    return float(t.linear.x), float(t.angular.z)


def odometry_from_state(
    pose: Sequence[float],
    velocity: Sequence[float],
    *,
    frame_id: str = "odom",
    child_frame_id: str = "base_link",
    stamp: Time | None = None,
) -> Odometry:
    """Build ``Odometry`` from pose ``(x, y, yaw)`` and body velocity ``(v, w)``."""
    x, y, yaw = (float(a) for a in pose)
    v, w = (float(a) for a in velocity)
    msg = Odometry()
    msg.header = Header(frame_id=frame_id, stamp=stamp if stamp is not None else Time())
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x = x
    msg.pose.pose.position.y = y
    msg.pose.pose.orientation = quaternion_from_yaw(yaw)
    msg.twist.twist.linear.x = v
    msg.twist.twist.angular.z = w
    return msg


def pose_stamped_to_pose(msg: PoseStamped) -> tuple[float, float, float]:
    """``PoseStamped`` -> ``(x [m], y [m], yaw [rad])``."""
    p = msg.pose
    return float(p.position.x), float(p.position.y), yaw_from_quaternion(p.orientation)


def pose_stamped_from_xy(
    x: float, y: float, yaw: float = 0.0, *, frame_id: str = "map", stamp: Time | None = None
) -> PoseStamped:
    """Build a ``PoseStamped`` at ``(x, y)`` [m] heading ``yaw`` [rad]."""
    msg = PoseStamped()
    msg.header = Header(frame_id=frame_id, stamp=stamp if stamp is not None else Time())
    msg.pose = Pose()
    msg.pose.position.x = float(x)
    msg.pose.position.y = float(y)
    msg.pose.orientation = quaternion_from_yaw(yaw)
    return msg


def action_to_twist(v: float, w: float) -> Twist:
    """``(v [m/s], w [rad/s])`` -> ``geometry_msgs/Twist`` (linear.x, angular.z)."""
    msg = Twist()
    msg.linear.x = float(v)
    msg.angular.z = float(w)
    return msg


def action_to_twist_stamped(
    v: float, w: float, *, frame_id: str = "base_link", stamp: Time | None = None
) -> TwistStamped:
    """``(v, w)`` -> ``geometry_msgs/TwistStamped`` (Jazzy's Nav2 default for /cmd_vel)."""
    msg = TwistStamped()
    msg.header = Header(frame_id=frame_id, stamp=stamp if stamp is not None else Time())
    msg.twist = action_to_twist(v, w)
    return msg


def twist_to_action(msg: Twist | TwistStamped) -> tuple[float, float]:
    """``Twist`` or ``TwistStamped`` -> ``(v [m/s], w [rad/s])``."""
    twist = msg.twist if isinstance(msg, TwistStamped) else msg
    return float(twist.linear.x), float(twist.angular.z)


# --------------------------------------------------------------------------------------------
# Paths
# --------------------------------------------------------------------------------------------


def path_to_numpy(msg: Path, dtype: npt.DTypeLike = np.float32) -> npt.NDArray[Any]:
    """``nav_msgs/Path`` -> ``(N, 2)`` positions [m] (N may be 0), float32 unless ``dtype``
    (float64 keeps values beyond float32's range, which become inf in float32)."""
    with np.errstate(over="ignore"):
        pts = np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses], dtype=dtype)
    return pts.reshape(-1, 2)


def path_from_numpy(
    path_xy: npt.ArrayLike, *, frame_id: str = "map", stamp: Time | None = None
) -> Path:
    """``(N, 2)`` positions [m] -> ``nav_msgs/Path``; each pose heads to the next point."""
    pts = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
    header = Header(frame_id=frame_id, stamp=stamp if stamp is not None else Time())
    msg = Path(header=header)
    n = len(pts)
    for i, (x, y) in enumerate(pts):
        if n < 2:
            yaw = 0.0
        else:
            a, b = (i, i + 1) if i < n - 1 else (i - 1, i)
            yaw = math.atan2(pts[b, 1] - pts[a, 1], pts[b, 0] - pts[a, 0])
        msg.poses.append(pose_stamped_from_xy(x, y, yaw, frame_id=frame_id, stamp=header.stamp))
    return msg


# --------------------------------------------------------------------------------------------
# Occupancy grids
# --------------------------------------------------------------------------------------------


def occupancy_grid_to_numpy(
    msg: OccupancyGrid,
) -> tuple[npt.NDArray[np.int8], float, tuple[float, float, float]]:
    """``OccupancyGrid`` -> ``(occupancy int8 (H, W), resolution [m/cell], origin (x, y, yaw))``.

    Row 0 is the row at the origin, as in ``OccupancyGrid.data``. Raises :class:`MapError`
    when the data length does not match ``width * height``, the resolution is not a finite
    number > 0, or the origin is not finite or rotated (nav_core maps need yaw 0).
    """
    w, h = int(msg.info.width), int(msg.info.height)
    res = float(msg.info.resolution)
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != w * h:
        raise MapError(
            f"OccupancyGrid data has {data.size} cells but info says {w} x {h} = {w * h}"
        )
    if not (math.isfinite(res) and res > 0.0):
        raise MapError(f"OccupancyGrid resolution must be finite and > 0 m/cell, got {res}")
    o = msg.info.origin
    if not (math.isfinite(o.position.x) and math.isfinite(o.position.y)):
        raise MapError(
            f"OccupancyGrid origin must be finite, got ({o.position.x}, {o.position.y}) m"
        )
    yaw = yaw_from_quaternion(o.orientation)
    if not math.isfinite(yaw):
        raise MapError("OccupancyGrid origin orientation is not a finite quaternion")
    if abs(yaw) > 1e-6:
        raise MapError(
            f"OccupancyGrid origin is rotated by {yaw:.4f} rad; nav_core maps need yaw 0 "
            "(re-export the map with an axis-aligned origin)"
        )
    return data.reshape(h, w).copy(), res, (float(o.position.x), float(o.position.y), 0.0)


def numpy_to_occupancy_grid(
    occupancy: npt.ArrayLike,
    resolution: float,
    origin: Sequence[float],
    *,
    frame_id: str = "map",
    stamp: Time | None = None,
) -> OccupancyGrid:
    """``int8 (H, W)`` occupancy (0 free, 100 occupied, -1 unknown) -> ``OccupancyGrid``."""
    occ = np.ascontiguousarray(occupancy, dtype=np.int8)
    if occ.ndim != 2:
        raise MapError(f"occupancy must be 2-D (H, W), got shape {occ.shape}")
    msg = OccupancyGrid()
    msg.header = Header(frame_id=frame_id, stamp=stamp if stamp is not None else Time())
    msg.info.resolution = float(resolution)
    msg.info.height, msg.info.width = (int(s) for s in occ.shape)
    msg.info.origin.position.x = float(origin[0])
    msg.info.origin.position.y = float(origin[1])
    msg.info.origin.orientation = quaternion_from_yaw(float(origin[2]) if len(origin) > 2 else 0.0)
    msg.info.map_load_time = msg.header.stamp
    msg.data = occ.ravel()
    return msg


def occupancy_grid_to_gridmap(msg: OccupancyGrid) -> Any:
    """``OccupancyGrid`` -> ``nav_core.GridMap`` (needs the nav_core extension)."""
    import nav_core

    occ, res, origin = occupancy_grid_to_numpy(msg)
    return nav_core.GridMap(occ, res, origin)


def gridmap_to_occupancy_grid(
    grid_map: Any, *, frame_id: str = "map", stamp: Time | None = None
) -> OccupancyGrid:
    """``nav_core.GridMap`` -> ``OccupancyGrid`` (reads occupancy, resolution, origin)."""
    return numpy_to_occupancy_grid(
        grid_map.occupancy, grid_map.resolution, grid_map.origin, frame_id=frame_id, stamp=stamp
    )


# --------------------------------------------------------------------------------------------
# Pedestrian markers
# --------------------------------------------------------------------------------------------


def pedestrians_to_markers(
    pedestrians: npt.ArrayLike,
    *,
    frame_id: str = "map",
    stamp: Time | None = None,
    radius: float = 0.2,
    height: float = 1.7,
    namespace: str = "pedestrians",
    lifetime: float = 0.5,
) -> MarkerArray:
    """Pedestrians ``(P, 4)`` rows ``(x, y, vx, vy)`` -> a ``MarkerArray`` for RViz.

    The array starts with a DELETEALL marker (so people who left disappear), then per person a
    cylinder (id ``2 i``) of ``radius`` [m] and an arrow (id ``2 i + 1``) along the velocity,
    1 s long at the walking speed. Rows containing NaN (padding) are skipped.
    """
    peds = np.asarray(pedestrians, dtype=np.float64).reshape(-1, 4)
    st = stamp if stamp is not None else Time()
    header = Header(frame_id=frame_id, stamp=st)
    life = Duration(sec=int(lifetime), nanosec=round((lifetime % 1.0) * 1e9))
    out = MarkerArray()
    clear = Marker(header=header, ns=namespace, id=0, action=Marker.DELETEALL)
    out.markers.append(clear)
    body_colour = ColorRGBA(r=0.9, g=0.4, b=0.1, a=0.9)
    arrow_colour = ColorRGBA(r=0.1, g=0.3, b=0.9, a=0.9)
    for i, (x, y, vx, vy) in enumerate(peds):
        if not np.all(np.isfinite((x, y, vx, vy))):
            continue
        body = Marker(header=header, ns=namespace, id=2 * i, type=Marker.CYLINDER)
        body.action = Marker.ADD
        body.pose.position.x, body.pose.position.y = float(x), float(y)
        body.pose.position.z = 0.5 * height
        body.pose.orientation.w = 1.0
        body.scale.x = body.scale.y = 2.0 * radius
        body.scale.z = height
        body.color = body_colour
        body.lifetime = life
        arrow = Marker(header=header, ns=namespace, id=2 * i + 1, type=Marker.ARROW)
        arrow.action = Marker.ADD
        arrow.pose.position.x, arrow.pose.position.y = float(x), float(y)
        arrow.pose.position.z = height
        arrow.pose.orientation = quaternion_from_yaw(math.atan2(vy, vx))
        arrow.scale.x = max(float(math.hypot(vx, vy)), 1e-3)
        arrow.scale.y = arrow.scale.z = 0.08
        arrow.color = arrow_colour
        arrow.lifetime = life
        out.markers.extend((body, arrow))
    return out
