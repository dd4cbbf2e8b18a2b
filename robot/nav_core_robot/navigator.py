"""navigator: the paper's supervised controller as a ROS 2 node.

Subscribes the scan, odometry, a global path (``/plan``) or a goal (``/goal_pose``, planned on
``/map`` with ``nav_core.plan``), optionally an expert's Twist; every control period it runs
:class:`~nav_core_robot.controller.NavigationController` and publishes ``/cmd_vel`` (Twist or
TwistStamped) and a JSON status on ``/nav_status``; with ``people_topic`` set, also the people
tracked on each scan (:mod:`nav_core_robot.people`). Any stale/missing/invalid input or
controller error gives a zero command and a throttled log line, never a crash. Ctrl-C and
SIGTERM publish a final zero command before the process exits.

A managed (lifecycle) node like Nav2's: ``configure`` reads the parameters, loads the policy and
supervisor and opens the topics; ``activate`` starts driving; ``deactivate`` stops it (every
control period then publishes a zero command and the status ``inactive``); ``cleanup`` closes
the topics. With ``autostart`` (the default) it configures and activates itself at start, as a
plain node; ``autostart: false`` waits for a lifecycle manager (``ros2 lifecycle set``).
``speed_limit`` and ``supervisor_params`` may change at run time (``ros2 param set``), checked
first (a bad value is refused with the reason); the others are read at ``configure``.
``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``) reports the input checks every period.

Run: ``ros2 run nav_core_robot navigator --ros-args --params-file config/navigator.yaml`` or
``python -m nav_core_robot.navigator --ros-args ...``. Parameters: ``docs/robot.md``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String

from nav_core.errors import ConfigError, NavCoreError
from nav_core.world import static_map

from . import convert
from ._runtime import declare_parameters, read_parameters, run_node
from .controller import (
    ENGINE_SETTINGS,
    PATH_COORD_LIMIT,
    ControllerConfig,
    ControllerError,
    NavigationController,
    expert_task,
    load_policy,
    load_supervisor,
    path_fault,
)
from .parameters import Parameter, above, at_least, closed, engine_parameter
from .people import ScanPeople, people_markers

__all__ = ["NavigatorNode", "main"]


def _mirror(name: str, note: str = "") -> Parameter:
    """The parameter ``name`` of a ControllerConfig field: the engine setting it mirrors."""
    return engine_parameter(ENGINE_SETTINGS[name], note)


P = Parameter
#: name -> Parameter; every parameter the node reads, declared in ``__init__``. The controller's
#: (``ENGINE_SETTINGS``) take default, unit, description and range from the engine.
PARAMETERS: dict[str, Parameter] = {
    "scan_topic": P("/scan", "sensor_msgs/LaserScan input"),
    "odom_topic": P("/odom", "nav_msgs/Odometry input: velocity, and pose unless pose_topic"),
    "pose_topic": P("", "PoseWithCovarianceStamped pose in map_frame (e.g. /amcl_pose); '' = odom"),
    "plan_topic": P("/plan", "nav_msgs/Path global path input (map_frame)"),
    "goal_topic": P("/goal_pose", "geometry_msgs/PoseStamped goal, planned with nav_core.plan"),
    "map_topic": P("/map", "nav_msgs/OccupancyGrid (transient local) used to plan to a goal"),
    "expert_topic": P("", "expert Twist (e.g. Nav2 DWB remapped) reported in status; '' = off"),
    "cmd_vel_topic": P("/cmd_vel", "velocity command output"),
    "status_topic": P("/nav_status", "std_msgs/String JSON status output"),
    "people_topic": P(
        "",
        "visualization_msgs/MarkerArray output: the people tracked on each scan (map_frame, "
        "a cylinder and a velocity arrow each; docs/tracking.md); '' = not published (the "
        "tracker still runs when the policy, its planner or the supervisor reads people)",
    ),
    "map_frame": P("map", "frame of goals, paths and the pose [frame id]"),
    "base_frame": P("base_link", "frame of TwistStamped commands [frame id]"),
    "use_twist_stamped": P(False, "publish TwistStamped instead of Twist"),
    "policy": P(
        "e2td3",
        "'e2td3' (the bundled learned policy), 'dwa' or another engine planner ('mppi', "
        "'orca', 'social_force', 'dwa_social': those reading people get the tracked ones), "
        "or an exported actor",
    ),
    "supervisor_params": P(
        "",
        "SupervisorParams file (yaml/json); '' = the policy's own supervisor.json, else the "
        "bundled knee (action-aware rule)",
    ),
    "control_rate": P(10.0, "[Hz] control (and watchdog) timer rate", above(0.0)),
    "trigger": P("timer", "'timer': act at control_rate; 'scan': act on every new scan"),
    "scan_timeout": P(0.5, "[s] scan older than this -> zero command", above(0.0)),
    "odom_timeout": P(0.5, "[s] odometry/pose older than this -> zero command", above(0.0)),
    "min_valid_beam_fraction": P(
        0.5, "scan with a smaller share of usable beams -> zero", closed(0.0, 1.0)
    ),
    "scan_angle_offset": P(0.0, "[rad] yaw of the lidar in the base frame, added to angle_min"),
    "robot_radius": _mirror("robot_radius"),
    "inflation_radius": _mirror("inflation_radius"),
    "costmap_size": _mirror("costmap_size"),
    "costmap_resolution": _mirror("costmap_resolution", "the bundled policy expects 60 x 60 px"),
    "waypoint_lookahead": _mirror("waypoint_lookahead"),
    "safe_lookahead": _mirror("safe_lookahead"),
    "safe_speed": _mirror("safe_speed"),
    "goal_tolerance": _mirror("goal_tolerance"),
    "v_min": _mirror("v_min"),
    "v_max": _mirror("v_max"),
    "w_max": _mirror("w_max"),
    "actuation_delay_steps": P(
        0,
        "[control periods] the robot's actuation delay (a command acts this many periods "
        "later); > 0: the control step decides for the state predicted after the commands in "
        "flight (task.delay_compensation; docs/robustness.md)",
        closed(0, 100),
    ),
    "stop_duration": P(
        1.0, "[s] keep publishing zero this long after goal reached/cancelled", at_least(0.0)
    ),
    "log_throttle": P(
        2.0,
        "[s] shortest interval between two log lines of the same kind (the next one counts "
        "those held back)",
        at_least(0.0),
    ),
    "speed_limit": P(
        0.0,
        "[m/s] cap on the commanded |v|, changeable at run time; 0 = none (v_max only)",
        at_least(0.0),
    ),
    "autostart": P(
        True,
        "configure and activate at start; false: wait for lifecycle transitions (a manager)",
    ),
    "diagnostics_topic": P("/diagnostics", "diagnostic_msgs/DiagnosticArray input health output"),
}

#: Parameters a configured node takes at run time (checked first); the others are read at
#: ``configure`` and refused while configured.
RUNTIME_PARAMETERS = ("speed_limit", "supervisor_params")


class NavigatorNode(LifecycleNode):
    """The supervised navigation controller (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("navigator", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        self.controller: Any = None  # built at configure
        self.active = False
        self.ticks = 0
        self._cmd_pub: Any = None
        self._entities: list[Any] = []  # what configure opened and cleanup closes
        self._configure_error: Exception | None = None
        self._last_log: dict[str, float] = {}
        self._held_back: dict[str, int] = {}
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if self.p["autostart"]:
            self.trigger_configure()
            if self._configure_error is not None:
                raise self._configure_error  # a bad parameter or file: stop with its message
            self.trigger_activate()

    # ---- lifecycle -------------------------------------------------------------------------

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._configure_error = None
        try:
            self._configure()
        except Exception as exc:  # kept for the caller: lifecycle callbacks swallow errors
            self._configure_error = exc
            self._log("error", "configure", f"cannot configure: {exc}")
            self._close()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        self.get_logger().info("navigator active: driving")
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        self.publish_command(0.0, 0.0)
        self.get_logger().info("navigator inactive: commanding zero")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        if self._cmd_pub is not None:
            self.publish_command(0.0, 0.0)
        self._close()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        if self._cmd_pub is not None:
            self.publish_command(0.0, 0.0)
        return TransitionCallbackReturn.SUCCESS

    def _close(self) -> None:
        """Close what configure opened (timer, subscriptions, publishers)."""
        self.active = False
        for entity in reversed(self._entities):
            if hasattr(entity, "cancel"):  # a timer
                self.destroy_timer(entity)
            elif hasattr(entity, "publish"):
                self.destroy_publisher(entity)
            else:
                self.destroy_subscription(entity)
        self._entities = []
        self._cmd_pub = None
        self.controller = None

    def _on_set_parameters(self, params: list[Any]) -> SetParametersResult:
        """Unconfigured: any value (read at configure). Configured: only
        :data:`RUNTIME_PARAMETERS`, each checked before any is taken."""
        changes: dict[str, Any] = {}
        supervisor = None
        for param in params:
            name = param.name
            if name not in PARAMETERS:
                continue  # rclpy's own (use_sim_time, ...)
            if self.controller is None:
                continue
            if name not in RUNTIME_PARAMETERS:
                return SetParametersResult(
                    successful=False,
                    reason=f"{name} is read at configure: deactivate, cleanup, set it, configure "
                    f"(run-time parameters: {', '.join(RUNTIME_PARAMETERS)})",
                )
            value = param.value
            if name == "speed_limit":
                if isinstance(value, bool) or not isinstance(value, int | float):
                    return _refused(f"speed_limit must be a number [m/s], got {value!r}")
                if not (math.isfinite(value) and value >= 0.0):
                    return _refused(f"speed_limit must be finite and >= 0 [m/s], got {value!r}")
                changes[name] = float(value)
            else:
                if not isinstance(value, str):
                    return _refused(f"supervisor_params must be a file path, got {value!r}")
                try:
                    supervisor = load_supervisor(
                        value, str(self.p["policy"]), self.controller.config.v_max
                    )
                except (NavCoreError, ValueError, OSError) as exc:
                    return _refused(
                        f"supervisor_params {value!r} refused, the supervisor in use is kept: {exc}"
                    )
                changes[name] = value
        self.p.update(changes)
        if supervisor is not None:
            self.controller.supervisor = supervisor
            self._log("info", "supervisor", f"supervisor now from {changes['supervisor_params']!r}")
            if self.controller.reads_people:  # (a people-aware supervisor)
                self._start_tracker()
        return SetParametersResult(successful=True)

    def _configure(self) -> None:
        p = self.p = read_parameters(self, PARAMETERS)
        if p["trigger"] not in ("timer", "scan"):
            raise ConfigError(f"trigger must be 'timer' or 'scan', got {p['trigger']!r}")
        config = ControllerConfig(
            **{name: float(p[name]) for name in ENGINE_SETTINGS},
            actuation_delay_steps=int(p["actuation_delay_steps"]),
        )
        self.controller = NavigationController(
            config,
            load_policy(str(p["policy"])),
            load_supervisor(str(p["supervisor_params"]), str(p["policy"]), config.v_max),
            expert_task(str(p["policy"])),
        )
        self._period = 1.0 / float(p["control_rate"])

        # Latest inputs and the time (node clock, seconds) they arrived.
        self._scan: convert.ScanData | None = None
        self._scan_rx = -math.inf
        self._pose: tuple[float, float, float] | None = None
        self._pose_rx = -math.inf
        self._velocity: tuple[float, float] | None = None
        self._odom_rx = -math.inf
        self._expert: tuple[float, float] | None = None
        self._expert_rx = -math.inf
        self._grid_map: Any = None
        self._pending_goal: tuple[float, float] | None = None
        self._stop_until = -math.inf
        self._refused: str | None = None  # why the last path or goal was refused, until the next
        self._path_from_plan = False  # the path came on /plan (not planned here on /map)

        cmd_type = TwistStamped if p["use_twist_stamped"] else Twist
        self._cmd_pub = self.create_publisher(cmd_type, p["cmd_vel_topic"], 10)
        self._status_pub = self.create_publisher(String, p["status_topic"], 10)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, p["diagnostics_topic"], 10)
        self._entities += [self._cmd_pub, self._status_pub, self._diagnostics_pub]
        # The people tracker runs when its output is asked for or the chain reads people (the
        # policy, the expert's planner or the supervisor).
        self._people: ScanPeople | None = None
        self._people_pub: Any = None
        if p["people_topic"] or self.controller.reads_people:
            self._start_tracker()
        if p["people_topic"]:
            from visualization_msgs.msg import MarkerArray

            self._people_pub = self.create_publisher(MarkerArray, p["people_topic"], 10)
            self._entities.append(self._people_pub)
        sensor_qos = qos_profile_sensor_data
        latched = QoSProfile(
            depth=1,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
            reliability=ReliabilityPolicy.RELIABLE,
        )
        sub = self._subscribe
        sub(LaserScan, p["scan_topic"], self._on_scan, sensor_qos)
        sub(Odometry, p["odom_topic"], self._on_odom, sensor_qos)
        if p["pose_topic"]:
            sub(PoseWithCovarianceStamped, p["pose_topic"], self._on_pose, 10)
        sub(Path, p["plan_topic"], self._on_plan, 1)
        sub(PoseStamped, p["goal_topic"], self._on_goal, 10)
        sub(OccupancyGrid, p["map_topic"], self._on_map, latched)
        if p["expert_topic"]:
            sub(Twist, p["expert_topic"], self._on_expert, 10)
        self._timer = self.create_timer(self._period, self._on_timer)
        self._entities.append(self._timer)
        self.get_logger().info(
            f"navigator configured: policy={p['policy']}, trigger={p['trigger']}, "
            f"{p['control_rate']} Hz, cmd on {p['cmd_vel_topic']} "
            f"({'TwistStamped' if p['use_twist_stamped'] else 'Twist'})"
        )

    # ---- helpers ---------------------------------------------------------------------------

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _log(self, level: str, key: str, message: str) -> None:
        """Log ``message`` at most once per ``log_throttle`` seconds (wall) per ``key``; the
        next line that passes says how many were held back. Never raises."""
        wall = time.monotonic()
        if wall - self._last_log.get(key, -math.inf) < float(self.p["log_throttle"]):
            self._held_back[key] = self._held_back.get(key, 0) + 1
            return
        self._last_log[key] = wall
        held = self._held_back.pop(key, 0)
        if held:
            message += f" (and {held} more like it since the last such line)"
        logger = self.get_logger()
        try:
            # One call site per severity: rclpy refuses a second severity from one line
            # ("Logger severity cannot be changed between calls"), which once killed the node.
            if level == "error":
                logger.error(message)
            elif level == "warning":
                logger.warning(message)
            else:
                logger.info(message)
        except Exception as exc:  # a log line must never take the node down
            print(f"[navigator] {level}: {message} (logger failed: {exc!r})", file=sys.stderr)

    def _subscribe(
        self, msg_type: Any, topic: str, callback: Callable[[Any], None], qos: Any
    ) -> None:
        """Subscribe ``callback`` behind a guard: whatever it raises on a message, the node
        commands zero, logs why and lives on (an exception in a callback ends rclpy's spin)."""
        name = getattr(callback, "__name__", "callback")

        def guarded(msg: Any) -> None:
            try:
                callback(msg)
            except Exception as exc:
                self._log(
                    "error",
                    f"callback-{name}",
                    f"ignoring a {msg_type.__name__} on {topic} ({name} failed), "
                    f"commanding zero: {exc!r}",
                )
                try:
                    self.publish_command(0.0, 0.0)
                except Exception as again:  # e.g. while shutting down
                    self._log("error", "publish", f"cannot publish a zero command: {again!r}")

        self._entities.append(self.create_subscription(msg_type, topic, guarded, qos))

    def publish_command(self, v: float, w: float) -> None:
        """Publish ``(v [m/s], w [rad/s])`` as Twist or TwistStamped (|v| capped at
        ``speed_limit`` where one is set)."""
        limit = float(self.p["speed_limit"])
        if limit > 0.0:
            v = min(max(v, -limit), limit)
        if self.p["use_twist_stamped"]:
            msg: Twist | TwistStamped = convert.action_to_twist_stamped(
                v, w, frame_id=self.p["base_frame"], stamp=self.get_clock().now().to_msg()
            )
        else:
            msg = convert.action_to_twist(v, w)
        self._cmd_pub.publish(msg)

    def publish_zero_and_flush(self, timeout: float = 0.5) -> None:
        """Publish a zero command and wait (up to ``timeout`` s) until subscribers have it."""
        self.publish_command(0.0, 0.0)
        self._cmd_pub.wait_for_all_acked(Duration(seconds=timeout))

    def _publish_status(self, now: float, state: str, **fields: Any) -> None:
        goal = self.controller.goal
        status = {"stamp": now, "state": state, "goal": list(goal) if goal else None}
        expert_fresh = now - self._expert_rx <= float(self.p["scan_timeout"])
        status["expert_action"] = list(self._expert) if self._expert and expert_fresh else None
        status.update(fields)
        self._status_pub.publish(String(data=json.dumps(_finite_or_none(status))))

    # ---- callbacks -------------------------------------------------------------------------

    def _on_scan(self, msg: LaserScan) -> None:
        scan = convert.scan_to_numpy(msg)
        offset = float(self.p["scan_angle_offset"])
        if offset:
            scan = dataclasses.replace(scan, angle_min=scan.angle_min + offset)
        self._scan = scan
        self._scan_rx = self._now()
        if self._people is not None:
            self._track_people(scan, msg.header.stamp)
        if self.p["trigger"] == "scan":
            self._tick(act=True)

    def _start_tracker(self) -> None:
        """Runs the people tracker from the next scan on (on the known map, if any)."""
        if self._people is not None:
            return
        self._people = ScanPeople(default_dt=self._period)
        if self._grid_map is not None:
            self._people.set_map(static_map(self._grid_map))

    def _track_people(self, scan: convert.ScanData, stamp: Any) -> None:
        """Runs the tracker on ``scan`` in the map frame (skipped until a pose is known or
        while it is stale) and publishes its people."""
        assert self._people is not None
        pose_age = self._now() - self._pose_rx
        if self._pose is None or pose_age > float(self.p["odom_timeout"]):
            return
        people = self._people.update(scan, self._pose)
        if self._people_pub is not None:
            self._people_pub.publish(people_markers(people, self.p["map_frame"], stamp))

    def _on_odom(self, msg: Odometry) -> None:
        if not self.p["pose_topic"]:
            self._pose = convert.odometry_to_pose(msg)
            self._pose_rx = self._now()
        self._velocity = convert.odometry_to_velocity(msg)
        self._odom_rx = self._now()

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        p = msg.pose.pose
        self._pose = (
            float(p.position.x),
            float(p.position.y),
            convert.yaw_from_quaternion(p.orientation),
        )
        self._pose_rx = self._now()

    def _on_expert(self, msg: Twist) -> None:
        self._expert = convert.twist_to_action(msg)
        self._expert_rx = self._now()

    def _frame_ok(self, frame_id: str, what: str) -> bool:
        if frame_id and frame_id != self.p["map_frame"]:
            self._log(
                "error",
                f"frame-{what}",
                f"ignoring {what} in frame '{frame_id}': this node has no tf, so {what}s must "
                f"be in map_frame '{self.p['map_frame']}' (or set map_frame)",
            )
            return False
        return True

    def _on_plan(self, msg: Path) -> None:
        if not self._frame_ok(msg.header.frame_id, "path"):
            return
        points = convert.path_to_numpy(msg, dtype=np.float64)
        if points.shape[0] == 0:
            self._log("info", "path-empty", "empty path received: stopping")
            self._cancel()
            return
        # An absurd path (1e30, off the map, through a wall) stops the robot: it says that the
        # planner or its map is broken, so the old path is no safer to keep.
        fault = path_fault(points, self._grid_map)
        if fault is not None:
            self._refuse("path", f"refusing the path on {self.p['plan_topic']}, stopping: {fault}")
            return
        path = points.astype(np.float32)
        try:
            self.controller.set_path(path)
        except ValueError as exc:
            self._refuse("path", f"refusing the path on {self.p['plan_topic']}, stopping: {exc}")
            return
        self._pending_goal = None
        self._refused = None
        self._path_from_plan = True
        self._log("info", "path-ok", f"following a path of {path.shape[0]} points")

    def _on_goal(self, msg: PoseStamped) -> None:
        if not self._frame_ok(msg.header.frame_id, "goal"):
            return
        x, y, _ = convert.pose_stamped_to_pose(msg)
        # A new goal replaces the old one, so one that cannot be followed stops the robot.
        if not (math.isfinite(x) and math.isfinite(y)):
            self._refuse("goal", f"refusing a goal that is not finite, stopping: ({x}, {y})")
            return
        if max(abs(x), abs(y)) > PATH_COORD_LIMIT:
            self._refuse(
                "goal",
                f"refusing a goal more than {PATH_COORD_LIMIT:g} m from the origin, stopping: "
                f"({x:g}, {y:g})",
            )
            return
        current = self.controller.goal
        if current is not None and math.hypot(current[0] - x, current[1] - y) < 0.01:
            return  # the same goal again (e.g. republished): keep the current path
        if (
            current is None
            and self._pose is not None
            and math.hypot(self._pose[0] - x, self._pose[1] - y) < float(self.p["goal_tolerance"])
        ):
            return  # already there (e.g. a republished goal that was just reached)
        self._pending_goal = (x, y)
        self._try_plan()

    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            self._grid_map = convert.occupancy_grid_to_gridmap(msg)
        except (NavCoreError, AttributeError, TypeError, ValueError) as exc:
            self._log("error", "map", f"cannot use the map on {self.p['map_topic']}: {exc}")
            return
        if self._people is not None:  # returns on the map's walls are no people
            self._people.set_map(static_map(self._grid_map))
        try:
            self.controller.set_map(self._grid_map)  # re-planning when pushed off the path
        except ControllerError as exc:
            self._log("error", "map", f"cannot re-plan on the map: {exc}")
        if self.controller.path is not None and self._path_from_plan:  # taken before this map
            fault = path_fault(self.controller.path, self._grid_map)
            if fault is not None:
                self._refuse("path", f"the path does not fit the new map, stopping: {fault}")
        self._log(
            "info",
            "map-ok",
            f"map received: {msg.info.width} x {msg.info.height} cells at {msg.info.resolution} m",
        )
        self._try_plan()

    def _try_plan(self) -> None:
        """Plan to the pending goal once a map and a pose are known."""
        if self._pending_goal is None or self._grid_map is None or self._pose is None:
            return
        goal, self._pending_goal = self._pending_goal, None
        start = (self._pose[0], self._pose[1])
        try:
            import nav_core

            path = np.asarray(nav_core.plan(self._grid_map, start, goal), dtype=np.float32)
            self.controller.set_path(path)
        except (NavCoreError, AttributeError, TypeError, ValueError) as exc:
            self._refuse("planning", f"cannot plan from {start} to {goal}, stopping: {exc}")
            return
        self._refused = None
        self._path_from_plan = False
        self._log("info", "planned", f"planned {path.shape[0]} points from {start} to {goal}")

    def _refuse(self, key: str, reason: str) -> None:
        """Stop following any path and say why (the log, and ``refused`` in the status)."""
        self._log("error", key, reason)
        self._refused = reason
        self._cancel()

    def _cancel(self) -> None:
        self.controller.clear_path()
        self._stop_until = self._now() + float(self.p["stop_duration"])

    def _publish_diagnostics(self, now: float, fault: str | None) -> None:
        """The input checks as one DiagnosticStatus: OK, or WARN with the reason (ERROR where
        it stops a robot that has a path to follow)."""
        following = self.controller.path is not None
        level = DiagnosticStatus.OK if fault is None else (
            DiagnosticStatus.ERROR if following and self.active else DiagnosticStatus.WARN
        )  # fmt: skip
        scan = self._scan
        values = {
            "active": str(self.active).lower(),
            "following_path": str(following).lower(),
            "scan_age_s": f"{now - self._scan_rx:.3f}",
            "odom_age_s": f"{now - min(self._odom_rx, self._pose_rx):.3f}",
            "valid_beam_fraction": "n/a" if scan is None else f"{scan.valid_fraction:.3f}",
            "speed_limit": f"{float(self.p['speed_limit']):g}",
        }
        status = DiagnosticStatus(
            level=level,
            name="navigator: inputs",
            message="inputs ok" if fault is None else fault,
            hardware_id="nav_core",
            values=[KeyValue(key=k, value=v) for k, v in values.items()],
        )
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(msg)

    def _on_timer(self) -> None:
        self._tick(act=self.p["trigger"] == "timer")

    # ---- control ---------------------------------------------------------------------------

    def _fault(self, now: float) -> str | None:
        """Why the inputs cannot be trusted right now, or None if they can."""
        p = self.p
        scan = self._scan
        if scan is None:
            return "no scan received yet"
        age = now - self._scan_rx
        if age > float(p["scan_timeout"]):
            return f"scan is stale ({age:.2f} s old > scan_timeout {p['scan_timeout']} s)"
        if scan.n_beams == 0:
            return "empty scan (0 beams)"
        geometry = self.controller.scan_fault(scan)
        if geometry is not None:
            return f"degenerate scan geometry: {geometry}"
        if scan.valid_fraction < float(p["min_valid_beam_fraction"]):
            return (
                f"scan unusable: {scan.n_invalid} of {scan.n_beams} beams NaN or out of range "
                f"(need >= {p['min_valid_beam_fraction']:.0%} valid)"
            )
        if self._velocity is None or self._pose is None:
            return "no odometry received yet"
        age = now - min(self._odom_rx, self._pose_rx)
        if age > float(p["odom_timeout"]):
            return f"odometry is stale ({age:.2f} s old > odom_timeout {p['odom_timeout']} s)"
        if not all(math.isfinite(a) for a in (*self._pose, *self._velocity)):
            return f"odometry is not finite: pose {self._pose}, velocity {self._velocity}"
        return None

    def _tick(self, *, act: bool) -> None:
        """One control/watchdog step; never raises."""
        try:
            self._tick_unguarded(act=act)
        except Exception as exc:  # the last line of defence: stop, tell, keep running
            self.publish_command(0.0, 0.0)
            self._log("error", "tick", f"navigator error, commanding zero: {exc!r}")

    def _tick_unguarded(self, *, act: bool) -> None:
        now = self._now()
        self.ticks += 1
        if not self.active:  # configured but not active: hold the robot still
            self.publish_command(0.0, 0.0)
            self._publish_diagnostics(now, self._fault(now))
            if act:
                self._publish_status(now, "inactive")
            return
        if self._pending_goal is not None:
            self._try_plan()
        fault = self._fault(now)
        self._publish_diagnostics(now, fault)
        if self.controller.path is None:
            if now <= self._stop_until:
                self.publish_command(0.0, 0.0)
            if act:
                self._publish_status(now, "idle", reason=fault, refused=self._refused)
            return
        if fault is not None:
            self.publish_command(0.0, 0.0)
            self._publish_status(now, "stopped", reason=fault)
            self._log("warning", "fault", f"commanding zero: {fault}")
            return
        if not act:
            return
        assert self._scan is not None
        assert self._pose is not None
        assert self._velocity is not None
        try:
            people = None if self._people is None else self._people.people
            result = self.controller.step(self._scan, self._pose, self._velocity, people)
        except Exception as exc:
            self.publish_command(0.0, 0.0)
            reason = (
                f"controller error: {exc}"
                if isinstance(exc, ControllerError)
                else f"controller error: {type(exc).__name__}: {exc}"
            )
            self._publish_status(now, "stopped", reason=reason)
            self._log("error", "controller", f"commanding zero: {reason}")
            return
        if result.fault is not None:
            self.publish_command(0.0, 0.0)
            self._publish_status(now, "stopped", reason=result.fault)
            self._log("warning", "fault", f"commanding zero: {result.fault}")
            return
        fields = {
            "mode": result.mode_name,
            "mode_id": result.mode,
            "radius": result.radius,
            "min_distance": result.min_distance,
            "distance_to_goal": result.distance_to_goal,
            "action": list(result.action),
            "pose": list(self._pose),
            "velocity": list(self._velocity),
            # people the tracker follows now (None: the tracker is not running)
            "tracked_people": None if self._people is None else len(self._people.people),
        }
        if result.goal_reached:
            self.publish_command(0.0, 0.0)
            self._publish_status(now, "goal_reached", **fields)
            self.get_logger().info(
                f"goal reached ({result.distance_to_goal:.2f} m from {self.controller.goal})"
            )
            self._cancel()
            return
        self.publish_command(*result.action)
        fields.update(
            waypoint=list(result.waypoint_robot),
            policy_action=list(result.policy_action),
            safe_action=list(result.safe_action),
            backoff_action=list(result.backoff_action),
        )
        self._publish_status(now, "driving", **fields)


def _finite_or_none(value: Any) -> Any:
    """JSON-ready copy: numpy scalars to Python, NaN/inf to None (strict JSON has neither)."""
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _refused(reason: str) -> SetParametersResult:
    return SetParametersResult(successful=False, reason=reason)


def _shutdown(node: Node) -> None:
    assert isinstance(node, NavigatorNode)
    if node._cmd_pub is None:  # never configured, or cleaned up: nothing to stop
        return
    node.publish_zero_and_flush()
    node.get_logger().info("navigator stopped: zero command sent")


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``navigator`` (console script and ``python -m``)."""
    return run_node(NavigatorNode, args if args is not None else sys.argv, _shutdown)


if __name__ == "__main__":
    sys.exit(main())
