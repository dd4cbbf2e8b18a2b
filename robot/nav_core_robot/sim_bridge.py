"""sim_bridge: a nav_core.World behind ROS topics, so the navigator can drive in simulation.

Publishes ``/scan`` (LaserScan), ``/odom`` (Odometry, ground-truth pose in ``map_frame``; no
tf), ``/clock`` (sim time), ``/map`` (OccupancyGrid, transient local), ``/pedestrians``
(MarkerArray) and ``/sim_state`` (String JSON: time, pose, contacts, contact-step counts, min
obstacle distance); subscribes ``/cmd_vel``. Steps the world by 0.1 s per step, either at
``step_rate`` steps per wall second or, with ``lockstep``, as soon as the navigator answered
the last observation. Optionally publishes a goal (``publish_goal``) for tests and demos.

The engine's real-robot perturbations (docs/robustness.md: actuation delay and lag, velocity
noise and slip, odometry drift and jumps, lidar dropout, period jitter) are parameters of the
same names with ``_`` for ``.`` (``actuation_delay_steps``), passed to the world as they are
and checked as the engine declares them; all off by default. With drift, ``/odom`` carries the
pose the robot believes it has, ``/sim_state`` the true one as well.

Conversations and queues at given spots (docs/crowd.md, "Gatherings at given spots") come from
a YAML file (parameter ``gatherings``): a scenario file, whose ``gatherings:`` section is read,
or a file holding only that section; spots as map coordinates or the map's place names.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

import nav_core
from nav_core.errors import ConfigError
from nav_core.perturbations import PERTURBATION_KEYS

from . import convert
from ._runtime import declare_parameters, run_node
from .parameters import Parameter, at_least, engine_parameter

__all__ = ["SimBridgeNode", "main"]

STEP_DT = float(nav_core.default_config()["timing.control_period"])  # [s] one World.step
# The clock counts whole steps in integer nanoseconds: a float world time drifts off the
# multiples of the period (2.3 s became 2.29999995 s), and a sim-time timer then skipped a step.
STEP_NS = round(STEP_DT * 1e9)

P = Parameter
#: parameter -> the engine perturbation it passes through (every one the engine declares).
PERTURBATIONS = {key.replace(".", "_"): key for key in PERTURBATION_KEYS}
_PERTURBATION_NOTES = {
    "actuation.delay_steps": "in lockstep, a command then acts this many steps after the one "
    "it answers",
    "odometry.drift": "/odom then carries the drifted pose, /sim_state the true one too",
}
MIX_REACTIONS = ("impassive", "surprised", "curious", "scared", "threatening")
MIX_KINDS = ("patient", "staff", "trolley")
#: name -> Parameter; every parameter the node reads, declared in ``__init__``.
PARAMETERS: dict[str, Parameter] = {
    "map": P(
        "hospital",
        "'hospital' (built-in), 'empty_room', 'layout:<seed>' or the path of a map yaml "
        "(nav_core.map_spec.resolve_map)",
    ),
    "n_pedestrians": engine_parameter("crowd.n_pedestrians"),
    "crowd_model": P(
        "social_force",
        "pedestrian model: 'social_force' (Helbing-Molnar, the default), 'ttc' "
        "(time-to-collision power law) or 'orca' (the engine's crowd.model; "
        "nav_core._core.crowd_models())",
    ),
    # The crowd's mix of reactions to the robot and of kinds of people (docs/crowd.md).
    **{f"reaction_{r}": engine_parameter(f"crowd.reaction.{r}") for r in MIX_REACTIONS},
    **{f"kind_{k}": engine_parameter(f"crowd.kind.{k}") for k in MIX_KINDS},
    "crowd_groups_fraction": engine_parameter("crowd.groups.fraction"),
    "crowd_conversations": engine_parameter("crowd.conversations.count"),
    "crowd_queues": engine_parameter("crowd.queues.count"),
    "crowd_headway_time": engine_parameter("crowd.headway.time"),
    "gatherings": P(
        "",
        "YAML file of conversations and queues at given spots: a scenario file (its "
        "gatherings: section) or that section alone (docs/crowd.md); '' = none",
    ),
    # What a real robot adds (docs/robustness.md): passed to the engine as declared there.
    **{
        name: engine_parameter(key, _PERTURBATION_NOTES.get(key, ""))
        for name, key in PERTURBATIONS.items()
    },
    "seed": P(0, "world seed", at_least(0)),
    "start_pose": P(
        [6.025, 13.025, 0.0],
        "[m, m, rad] robot start (x, y, yaw), unless start_place (default: the hospital lobby)",
    ),
    "start_place": P("", "name of a map place to start at ('' = use start_pose)"),
    "start_yaw": P(0.0, "[rad] heading at start_place"),
    "goal": P([18.025, 12.525], "[m] goal (x, y), unless goal_place (default: hospital corridor)"),
    "goal_place": P("", "name of a map place as goal ('' = use goal)"),
    "publish_goal": P(False, "publish the goal as PoseStamped on goal_topic once per second"),
    "step_rate": P(
        10.0, "[Hz wall] steps per wall second; 10 = real time, 0 = no wait", at_least(0.0)
    ),
    "lockstep": P(False, "after each observation wait for a cmd_vel (or lockstep_timeout)"),
    "lockstep_timeout": P(
        0.2, "[s wall] longest wait for the cmd_vel of a step in lockstep", at_least(0.0)
    ),
    "cmd_timeout": P(
        0.5, "[s sim] no cmd_vel for this long -> the base stops (like a real one)", at_least(0.0)
    ),
    "max_steps": P(0, "stop stepping after this many steps (0 = never)", at_least(0)),
    "scan_topic": P("/scan", "LaserScan output"),
    "odom_topic": P("/odom", "Odometry output"),
    "cmd_vel_topic": P("/cmd_vel", "velocity command input"),
    "use_twist_stamped": P(False, "cmd_vel input is TwistStamped instead of Twist"),
    "map_topic": P("/map", "OccupancyGrid output (transient local)"),
    "markers_topic": P("/pedestrians", "MarkerArray of the pedestrians"),
    "goal_topic": P("/goal_pose", "PoseStamped goal output when publish_goal"),
    "state_topic": P("/sim_state", "String JSON of the world state per step"),
    "map_frame": P("map", "world frame id"),
    "base_frame": P("base_link", "robot frame id (Odometry child frame)"),
    "scan_frame": P("base_scan", "lidar frame id (at the robot centre)"),
}


def _crowd_config(model: str) -> dict[str, Any]:
    """The world overrides for parameter crowd_model (none for the default: today's world)."""
    models = nav_core._core.crowd_models()
    if model not in models:
        raise ConfigError(f"parameter 'crowd_model' must be one of {models}, got {model!r}")
    return {} if model == models[0] else {"crowd.model": model}


def _mix_config(p: Any) -> dict[str, Any]:
    """The world overrides for the reaction and kind shares (only those set: today's world
    when all are 0)."""
    keys = [(f"reaction_{r}", f"crowd.reaction.{r}") for r in MIX_REACTIONS]
    keys += [(f"kind_{k}", f"crowd.kind.{k}") for k in MIX_KINDS]
    return {key: float(p[name]) for name, key in keys if float(p[name]) > 0.0}


#: parameter -> the engine setting it mirrors: walking groups, conversations, queues, the
#: headway rule (docs/crowd.md).
_TOGETHER = {
    "crowd_groups_fraction": "crowd.groups.fraction",
    "crowd_conversations": "crowd.conversations.count",
    "crowd_queues": "crowd.queues.count",
    "crowd_headway_time": "crowd.headway.time",
}


def _changed_settings(p: Any, table: dict[str, str]) -> dict[str, float]:
    """The world overrides for ``table``'s parameters (parameter -> engine setting): those not
    at their engine default, so the default world is today's."""
    default = nav_core.default_config()
    return {key: float(p[name]) for name, key in table.items() if p[name] != default[key]}


def _together_config(p: Any) -> dict[str, float]:
    """The world overrides for groups, conversations and queues."""
    return _changed_settings(p, _TOGETHER)


def _perturbation_config(p: Any) -> dict[str, float]:
    """The world overrides for the real-robot perturbations (the engine checks their ranges)."""
    return _changed_settings(p, PERTURBATIONS)


def _load_gatherings(path: Path) -> Any:
    """The gatherings of a YAML file: a scenario's ``gatherings:`` section, or the file itself
    when it has no such key (a mapping with ``conversations`` and/or ``queues``)."""
    import yaml

    try:
        data = yaml.safe_load(path.read_text("utf-8"))
    except (OSError, yaml.YAMLError) as e:
        raise ConfigError(f"parameter 'gatherings': cannot read {str(path)!r}: {e}") from e
    if isinstance(data, dict) and "gatherings" in data:
        data = data["gatherings"]
    if not isinstance(data, dict) or not set(data) & {"conversations", "queues"}:
        raise ConfigError(
            f"parameter 'gatherings': {str(path)!r} holds no conversations or queues "
            "(a scenario file with a gatherings: section, or that section alone)"
        )
    return data


class SimBridgeNode(Node):
    """Owns a ``nav_core.World`` and exchanges its state over ROS (module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("sim_bridge", **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.p = p
        from nav_core.map_spec import resolve_map

        map_spec = str(p["map"])
        self.grid_map = resolve_map(map_spec)
        self.map_name = "hospital" if map_spec == "hospital" else Path(map_spec).stem
        start = self._place_or(p["start_place"], p["start_pose"], 3, "start_pose")
        if p["start_place"]:
            start = (start[0], start[1], float(p["start_yaw"]))
        goal = self._place_or(p["goal_place"], p["goal"], 2, "goal")
        self.goal = (goal[0], goal[1])
        self.world = nav_core.World(
            self.grid_map,
            n_pedestrians=int(p["n_pedestrians"]),
            seed=int(p["seed"]),
            config={
                **_crowd_config(str(p["crowd_model"])),
                **_mix_config(p),
                **_together_config(p),
                **_perturbation_config(p),
            },
        )
        if p["gatherings"]:
            self.world.set_gatherings(_load_gatherings(Path(str(p["gatherings"]))))
        self.world.reset(robot_pose=tuple(start), goal=self.goal)
        self.angle_min, self.angle_increment, self.range_max = self.world.scan_angles()

        self._cmd = (0.0, 0.0)
        self._cmd_time = -math.inf  # sim time of the last cmd_vel
        self._cmd_count = 0
        self.steps = 0
        self.contact_wall_steps = 0  # steps with wall contact since the start
        self.contact_person_steps = 0

        latched = QoSProfile(
            depth=1,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
            reliability=ReliabilityPolicy.RELIABLE,
        )
        self._scan_pub = self.create_publisher(LaserScan, p["scan_topic"], 10)
        self._odom_pub = self.create_publisher(Odometry, p["odom_topic"], 10)
        self._clock_pub = self.create_publisher(Clock, "/clock", 10)
        self._map_pub = self.create_publisher(OccupancyGrid, p["map_topic"], latched)
        self._marker_pub = self.create_publisher(MarkerArray, p["markers_topic"], 10)
        self._state_pub = self.create_publisher(String, p["state_topic"], 10)
        self._goal_pub = self.create_publisher(PoseStamped, p["goal_topic"], 10)
        cmd_type = TwistStamped if p["use_twist_stamped"] else Twist
        self.create_subscription(cmd_type, p["cmd_vel_topic"], self._on_cmd, 10)
        self._map_pub.publish(
            convert.gridmap_to_occupancy_grid(
                self.grid_map, frame_id=p["map_frame"], stamp=self._stamp()
            )
        )
        self._last_goal_wall = -math.inf
        self.get_logger().info(
            f"sim_bridge ready: map={self.map_name}, start={tuple(round(a, 2) for a in start)}, "
            f"goal={self.goal}, {p['n_pedestrians']} pedestrians, "
            f"{'lockstep' if p['lockstep'] else str(p['step_rate']) + ' Hz'}"
        )

    def _place_or(self, place: str, value: Sequence[float], n: int, name: str) -> tuple[float, ...]:
        if place:
            places = dict(getattr(self.grid_map, "places", {}) or {})
            if place not in places:
                raise ConfigError(f"unknown place {place!r}; the map has {sorted(places)}")
            x, y = places[place][:2]
            return (float(x), float(y), 0.0)[:n]
        vals = [float(v) for v in value]
        if len(vals) != n or not all(math.isfinite(v) for v in vals):
            raise ConfigError(f"{name} must be {n} finite numbers, got {list(value)}")
        return tuple(vals)

    def _stamp(self) -> Any:
        return convert.steps_to_stamp(self.steps, STEP_NS)

    @property
    def sim_time(self) -> float:
        """[s] simulated time since the start: whole steps of the control period."""
        return self.steps * STEP_NS * 1e-9

    def _on_cmd(self, msg: Twist | TwistStamped) -> None:
        v, w = convert.twist_to_action(msg)
        if not (math.isfinite(v) and math.isfinite(w)):
            self.get_logger().warning(f"ignoring a non-finite cmd_vel ({v}, {w})")
            return
        self._cmd = (v, w)
        self._cmd_time = self.sim_time
        self._cmd_count += 1

    def publish_observation(self) -> None:
        """Publish scan, odometry, pedestrians, state and clock for the current world time."""
        p, world = self.p, self.world
        stamp = self._stamp()
        self._scan_pub.publish(
            convert.scan_from_numpy(
                world.scan(),
                self.angle_min,
                self.angle_increment,
                self.range_max,
                frame_id=p["scan_frame"],
                stamp=stamp,
                scan_time=STEP_DT,
            )
        )
        pose = tuple(float(a) for a in world.robot_pose())
        believed = tuple(float(a) for a in world.estimated_pose())  # pose under odometry.*
        self._odom_pub.publish(
            convert.odometry_from_state(
                believed,
                tuple(float(a) for a in world.robot_velocity()),
                frame_id=p["map_frame"],
                child_frame_id=p["base_frame"],
                stamp=stamp,
            )
        )
        peds = np.asarray(world.pedestrians(), dtype=np.float64).reshape(-1, 4)
        self._marker_pub.publish(
            convert.pedestrians_to_markers(peds, frame_id=p["map_frame"], stamp=stamp)
        )
        state = {
            "time": self.sim_time,
            "step": self.steps,
            "pose": list(pose),
            "estimated_pose": list(believed),
            "goal": list(self.goal),
            "min_obstacle_distance": float(world.min_obstacle_distance()),
            "contact_wall": bool(world.contact_wall),
            "contact_person": bool(world.contact_person),
            "contact_wall_steps": self.contact_wall_steps,
            "contact_person_steps": self.contact_person_steps,
            "command": list(self._cmd),
        }
        self._state_pub.publish(String(data=json.dumps(state)))
        if p["publish_goal"] and time.monotonic() - self._last_goal_wall >= 1.0:
            self._last_goal_wall = time.monotonic()
            self._goal_pub.publish(
                convert.pose_stamped_from_xy(*self.goal, frame_id=p["map_frame"], stamp=stamp)
            )
        self._clock_pub.publish(Clock(clock=stamp))

    def step_world(self) -> None:
        """Advance the world one step with the latest command (zero if it is too old)."""
        if self.sim_time - self._cmd_time > float(self.p["cmd_timeout"]):
            self._cmd = (0.0, 0.0)
        self.world.step(*self._cmd)
        self.steps += 1
        self.contact_wall_steps += bool(self.world.contact_wall)
        self.contact_person_steps += bool(self.world.contact_person)

    def run(self) -> None:
        """Publish, wait (wall rate or lockstep), step; until shutdown or ``max_steps``."""
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        rate = float(self.p["step_rate"])
        lockstep = bool(self.p["lockstep"])
        lock_timeout = float(self.p["lockstep_timeout"])
        max_steps = int(self.p["max_steps"])
        next_wall = time.monotonic()
        while rclpy.ok(context=self.context):
            if max_steps and self.steps >= max_steps:
                executor.spin_once(timeout_sec=0.1)
                continue
            count_before = self._cmd_count
            self.publish_observation()
            if lockstep:
                deadline = time.monotonic() + lock_timeout
                while self._cmd_count == count_before and time.monotonic() < deadline:
                    executor.spin_once(timeout_sec=max(deadline - time.monotonic(), 0.0))
            if rate > 0.0:
                next_wall += 1.0 / rate
                while time.monotonic() < next_wall:
                    executor.spin_once(timeout_sec=max(next_wall - time.monotonic(), 0.0))
                next_wall = max(next_wall, time.monotonic() - 1.0 / rate)  # no catch-up bursts
            else:
                executor.spin_once(timeout_sec=0.0)
            self.step_world()


def _run(node: Node) -> None:
    assert isinstance(node, SimBridgeNode)
    node.run()


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``sim_bridge`` (console script and ``python -m``)."""
    return run_node(SimBridgeNode, args if args is not None else sys.argv, spin=_run)


if __name__ == "__main__":
    sys.exit(main())
