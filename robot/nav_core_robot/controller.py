"""One control step of the navigation chain, free of ROS (the navigator node wires it up).

The chain is the paper's (docs/design.md, "One control step, end to end"): costmap from the scan,
waypoint ``waypoint_lookahead`` metres ahead on the global path, the policy's action, the safe
policy (pure pursuit), the back-off action, and the fuzzy supervisor's choice. All the maths
is nav_core's; this module only moves arrays between frames and calls it.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from nav_core import settings_schema
from nav_core.clearance import sector_clearance
from nav_core.errors import ConfigError
from nav_core.supervisor import supervise

from .convert import ScanData, scan_geometry_fault

__all__ = [
    "ENGINE_SETTINGS",
    "ROBOT_SETTINGS",
    "ControlResult",
    "ControllerConfig",
    "ControllerError",
    "NavigationController",
    "expert_task",
    "load_policy",
    "load_supervisor",
    "path_fault",
    "world_to_robot",
]

PolicyFn = Callable[[Mapping[str, np.ndarray]], Any]

#: ControllerConfig field (= navigator parameter) -> the engine setting it mirrors. The defaults
#: are the engine's (nav_core.settings_schema()): a policy deployed here sees the robot, costmap
#: and waypoints it was trained with unless the parameters say otherwise.
ENGINE_SETTINGS = {
    "robot_radius": "robot.radius",
    "costmap_size": "costmap.size_m",
    "costmap_resolution": "costmap.resolution",
    "inflation_radius": "costmap.inflation_radius",
    "waypoint_lookahead": "task.waypoint_lookahead",
    "safe_lookahead": "pure_pursuit.lookahead",
    "safe_speed": "pure_pursuit.speed",
    "goal_tolerance": "task.waypoint_tolerance",
    "v_min": "robot.v_min",
    "v_max": "robot.v_max",
    "w_max": "robot.w_max",
}
ROBOT_SETTINGS = ("actuation_delay_steps",)
"""ControllerConfig fields that describe the robot itself, mirroring no engine setting."""
_SCHEMA = settings_schema()


def _engine_default(field: str) -> float:
    return float(_SCHEMA[ENGINE_SETTINGS[field]]["default"])


class ControllerError(RuntimeError):
    """A nav_core function or the policy failed inside one control step."""


@dataclass(frozen=True)
class ControllerConfig:
    """Parameters of the control chain; every default is the engine's (``ENGINE_SETTINGS``)
    but the robot's own ``ROBOT_SETTINGS``."""

    robot_radius: float = _engine_default("robot_radius")  # [m] footprint circle
    costmap_size: float = _engine_default("costmap_size")  # [m] side of the robot-centred costmap
    costmap_resolution: float = _engine_default("costmap_resolution")  # [m/px]
    inflation_radius: float = _engine_default("inflation_radius")  # [m]
    waypoint_lookahead: float = _engine_default("waypoint_lookahead")  # [m] ahead on the path
    safe_lookahead: float = _engine_default("safe_lookahead")  # [m] safe policy's lookahead
    safe_speed: float = _engine_default("safe_speed")  # [m/s] speed of the safe policy
    goal_tolerance: float = _engine_default("goal_tolerance")  # [m] final goal reached within
    v_min: float = _engine_default("v_min")  # [m/s]
    v_max: float = _engine_default("v_max")  # [m/s]
    w_max: float = _engine_default("w_max")  # [rad/s]
    actuation_delay_steps: int = 0
    """[control periods] the robot's actuation delay; > 0: the control step compensates it
    (``task.delay_compensation``), deciding for the state predicted after the last this many
    commands sent (docs/robustness.md, "Delay compensation")."""

    def __post_init__(self) -> None:
        positive = (
            "robot_radius",
            "costmap_size",
            "costmap_resolution",
            "waypoint_lookahead",
            "safe_lookahead",
            "goal_tolerance",
            "w_max",
        )
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be a finite number > 0, got {value!r}")
        if not self.v_min <= 0.0 < self.v_max:
            raise ConfigError(
                f"velocity limits need v_min <= 0 < v_max, got [{self.v_min}, {self.v_max}] m/s"
            )
        k = self.actuation_delay_steps
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= 100:
            raise ConfigError(f"actuation_delay_steps must be an integer in [0, 100], got {k!r}")
        if self.inflation_radius < self.robot_radius:
            raise ConfigError(
                f"inflation_radius ({self.inflation_radius} m) must be >= robot_radius "
                f"({self.robot_radius} m)"
            )


@dataclass(frozen=True)
class ControlResult:
    """What one control step decided (everything the status topic and the logger need)."""

    action: tuple[float, float]
    """Executed (v [m/s], w [rad/s]), clipped to the limits."""
    mode: int
    """Supervisor mode: 0 policy, 1 safe, 2 back-off (``nav_core.supervisor.Mode``); -1 with
    a ``fault``."""
    mode_name: str
    min_distance: float
    """Footprint distance to the nearest scan return [m] (``inf`` if none)."""
    radius: float
    """Supervisor radius r(|v|) [m]."""
    distance_to_goal: float
    """Straight-line distance to the final goal [m]."""
    goal_reached: bool
    waypoint_robot: tuple[float, float]
    """Waypoint in the robot frame (x forward, y left) [m]."""
    policy_action: tuple[float, float]
    safe_action: tuple[float, float]
    backoff_action: tuple[float, float]
    fault: str | None = None
    """Why the step commanded zero without deciding (a degenerate scan geometry), else None.
    With a fault every action is (0, 0), ``mode`` is -1 (``"STOPPED"``), distances are NaN."""


def world_to_robot(
    points_xy: npt.ArrayLike, pose: tuple[float, float, float]
) -> npt.NDArray[np.float32]:
    """Points ``(N, 2)`` in the world frame -> the robot frame (x forward, y left) [m]."""
    pts = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = pts[:, 0] - x, pts[:, 1] - y
    out = np.empty_like(pts)
    out[:, 0] = c * dx + s * dy
    out[:, 1] = -s * dx + c * dy
    return out.astype(np.float32)


ROBOT_KINDS = ("expert", "learned")
"""Planner kinds the navigator runs (nav_core.controllers): DWA or a learned policy."""


def load_policy(spec: str) -> PolicyFn | None:
    """The policy a ``policy`` parameter names, read by nav_core's controller registry
    (``nav_core.controllers``): ``"dwa"`` -> None (the controller runs the control step's
    DWA); ``"e2td3"`` -> the E2TD3 actor shipped with nav_core; else the folder (or
    ``actor.pt2``) of an exported actor. A ``+supervisor`` suffix changes nothing (the
    navigator always supervises). Loading an actor needs torch.
    """
    from nav_core import controllers

    parsed = controllers.parse(spec, kinds=ROBOT_KINDS)
    if not parsed.learned:
        return None
    if parsed.needs_option:  # (evaluate's --rl-policy and the like: the node has no such one)
        raise ConfigError(
            f"policy {spec!r} names its actor by an evaluate option; set policy to the "
            "exported actor folder, 'e2td3' or 'dwa'"
        )
    try:
        fn: PolicyFn = controllers.load_learned(parsed)
    except ImportError as exc:
        raise ConfigError(
            f"policy {spec!r} is a learned actor, which needs nav_core.policy and torch "
            f"(pip install 'nav-core[train]'), but importing it failed: {exc}; "
            "or set policy: dwa"
        ) from exc
    return fn


def expert_task(spec: str) -> dict[str, Any]:
    """The control step's task settings a ``policy`` parameter needs: a planner name (``dwa``,
    ``dwa_social``, any engine planner) runs that planner, with its own settings (the people
    cost of ``dwa_social``), as the expert; a learned policy keeps the default. A planner that
    reads people (ORCA, the social-force robot, the people cost) gets the tracked people
    (:meth:`NavigationController.step`)."""
    from nav_core import controllers

    return controllers.env_task(controllers.parse(spec.strip() or "dwa", kinds=ROBOT_KINDS))


def load_supervisor(path: str, policy: str = "dwa", v_max: float | None = None) -> Any:
    """``nav_core.supervisor.Supervisor`` from a params file; ``""``: the one tuned for
    ``policy`` (a policy folder's ``supervisor.json``; the bundled ``e2td3`` carries one), else
    the default params. ``v_max`` [m/s]: the robot's top speed, the top of the fuzzy velocity
    universe (None: the engine's default robot's). Built by ``nav_core.controllers``. A
    people-aware one (``people_ttc > 0``) decides on the tracked people
    (:meth:`NavigationController.step`)."""
    from nav_core import controllers

    parsed = controllers.parse(policy.strip() or "dwa", kinds=ROBOT_KINDS)
    return controllers.build_supervisor(parsed, params_file=path or None, v_max=v_max)


def _pair(value: Any, what: str) -> tuple[float, float]:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be two finite numbers (v, w), got {value!r}")
    return float(arr[0]), float(arr[1])


PATH_COORD_LIMIT = 1e5
"""[m] Largest ``|x|``, ``|y|`` of a path point: paths are float32, whose spacing there is 8 mm
(beyond, a point is nonsense; one at 1e30 was once followed without a word)."""
_WALL_SAMPLES_MAX = 2_000_000
"""Most points the wall check samples along a path (a longer path is sampled more coarsely)."""


def path_fault(
    path_xy: npt.ArrayLike, grid_map: Any | None = None, *, limit: float = PATH_COORD_LIMIT
) -> str | None:
    """Why a global path ``(N, 2)`` [m] must not be followed, or None.

    Refused: no points; a point not finite or farther than ``limit`` from the origin on
    either axis; with ``grid_map`` (a ``nav_core.GridMap``) also a point outside the map, or a
    segment through an occupied cell (value 100; unknown cells are not walls). Segments are
    sampled every half cell, so a wall one cell thick is always seen; a path that only clips
    a cell's corner may pass.
    """
    pts = np.asarray(path_xy, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] == 0:
        return "the path has no points"
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        return f"point {k} ({pts[k, 0]}, {pts[k, 1]}) is not finite"
    far = (np.abs(pts) > limit).any(axis=1)
    if far.any():
        k = int(np.argmax(far))
        x, y = pts[k]
        return f"point {k} ({x:g}, {y:g}) m is more than {limit:g} m from the origin"
    if grid_map is None:
        return None
    from nav_core.maps import OCCUPIED

    res = float(grid_map.resolution)
    x0, y0 = float(grid_map.origin[0]), float(grid_map.origin[1])
    occ = np.asarray(grid_map.occupancy)
    h, w = occ.shape
    # GridMap.contains, vectorised: the cell test with its 1e-9-cell tolerance.
    u = (pts[:, 0] - x0) / res + 1e-9
    v = (pts[:, 1] - y0) / res + 1e-9
    outside = ~((u >= 0) & (u < w) & (v >= 0) & (v < h))
    if outside.any():
        k = int(np.argmax(outside))
        return (
            f"point {k} ({pts[k, 0]:.2f}, {pts[k, 1]:.2f}) m is outside the map "
            f"[{x0:.2f}, {x0 + w * res:.2f}] x [{y0:.2f}, {y0 + h * res:.2f}] m"
        )
    # Samples every half cell along each segment (its start included, the path's end too).
    seg = np.diff(pts, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    step = max(0.5 * res, float(lengths.sum()) / _WALL_SAMPLES_MAX)
    counts = np.maximum(np.ceil(lengths / step), 1).astype(np.int64)
    ids = np.repeat(np.arange(seg.shape[0]), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    t = (np.arange(ids.shape[0]) - first) / np.repeat(counts, counts)
    samples = np.concatenate([pts[ids] + t[:, None] * seg[ids], pts[-1:]])
    ids = np.concatenate([ids, [max(seg.shape[0] - 1, 0)]])
    cols = np.clip(np.floor((samples[:, 0] - x0) / res + 1e-9).astype(np.int64), 0, w - 1)
    rows = np.clip(np.floor((samples[:, 1] - y0) / res + 1e-9).astype(np.int64), 0, h - 1)
    wall = occ[rows, cols] >= OCCUPIED
    if not wall.any():
        return None
    j = int(np.argmax(wall))
    cx, cy = samples[j]
    if seg.shape[0] == 0:
        return f"point 0 ({cx:.2f}, {cy:.2f}) m is in an occupied cell of the map"
    i = int(ids[j])
    (ax, ay), (bx, by) = pts[i], pts[i + 1]
    return (
        f"segment {i} ({ax:.2f}, {ay:.2f}) -> ({bx:.2f}, {by:.2f}) m runs through an occupied "
        f"cell of the map at ({cx:.2f}, {cy:.2f}) m"
    )


class NavigationController:
    """Runs the control chain for one robot; keeps the path and the progress along it.

    ``policy`` is a callable from :func:`load_policy` or None for DWA; ``supervisor`` an object
    with ``decide(policy_action, safe_action, backoff_action, min_distance, speed)`` returning
    ``(action, mode)`` and a ``radius(speed)`` callable (``nav_core.supervisor.Supervisor``).
    """

    def __init__(
        self,
        config: ControllerConfig,
        policy: PolicyFn | None,
        supervisor: Any,
        expert: Mapping[str, str] | None = None,
    ) -> None:
        import nav_core

        self._nc = nav_core
        self.config = config
        self.policy = policy
        self.people_k = int(getattr(policy, "people_k", 0))
        """Rows of tracked people the policy reads (0: none)."""
        self.clearance_sectors = int(getattr(policy, "clearance_sectors", 0))
        """Sectors of the scan clearances the policy reads (0: none)."""
        self._people_range = math.inf
        if self.people_k:  # the env's range for the people rows (tracking.max_range)
            from nav_core import tracking

            settings = tracking.tracker_settings(nav_core.default_task_config())
            self._people_range = float(settings["tracking.max_range"])
        self.supervisor = supervisor
        self.path: npt.NDArray[np.float32] | None = None
        self._path_sent = False
        # The env's own control step (costmap, waypoint, DWA with its recovery, safe layer),
        # with the settings the robot's parameters give.
        self._control = self._call(
            "ControlStep",
            config={
                "robot.radius": config.robot_radius,
                "robot.v_min": config.v_min,
                "robot.v_max": config.v_max,
                "robot.w_max": config.w_max,
                "costmap.size_m": config.costmap_size,
                "costmap.resolution": config.costmap_resolution,
                "costmap.inflation_radius": config.inflation_radius,
            },
            task={
                "task.waypoint_lookahead": config.waypoint_lookahead,
                "pure_pursuit.lookahead": config.safe_lookahead,
                "pure_pursuit.speed": config.safe_speed,
                **(expert or {}),  # the engine planner a planner name runs (expert_task)
                # (only then: without a delay the control step is the env's default one)
                **({"task.delay_compensation": 1} if config.actuation_delay_steps else {}),
            },
        )
        self._in_flight: collections.deque[tuple[float, float]] = collections.deque(
            maxlen=config.actuation_delay_steps
        )
        self._in_flight.extend([(0.0, 0.0)] * config.actuation_delay_steps)

    @property
    def planner_reads_people(self) -> bool:
        """Whether the control step's expert reads people (ORCA, the social-force robot, the
        people cost of ``dwa_social``)."""
        return bool(self._control.reads_people)

    @property
    def supervisor_reads_people(self) -> bool:
        """Whether the supervisor reads ``info["people"]`` (``people_ttc > 0``, or a hand-over
        to the expert near people only: ``SupervisorParams.reads_people``)."""
        return bool(getattr(getattr(self.supervisor, "params", None), "reads_people", False))

    @property
    def reads_people(self) -> bool:
        """Whether anything in the chain reads the tracked people: the policy's observation
        (``people_k``), the expert's planner or the supervisor. The navigator runs the
        tracker then."""
        return bool(self.people_k) or self.planner_reads_people or self.supervisor_reads_people

    @property
    def goal(self) -> tuple[float, float] | None:
        """Final goal (x, y) [m] in the map frame, the path's last point; None without a path."""
        if self.path is None:
            return None
        return float(self.path[-1, 0]), float(self.path[-1, 1])

    def set_path(self, path_xy: npt.ArrayLike) -> None:
        """Follow a new global path ``(N >= 1, 2)`` [m], map frame; resets the supervisor."""
        path = np.asarray(path_xy, dtype=np.float32).reshape(-1, 2)
        if path.shape[0] == 0:
            raise ValueError("a path needs at least one point")
        if not np.all(np.isfinite(path)):
            raise ValueError("path points must be finite")
        self.path = path
        self._path_sent = False  # handed to the control step with the next pose
        # A new path starts as an env episode does: nothing but zeros in flight.
        self._in_flight.extend([(0.0, 0.0)] * self.config.actuation_delay_steps)
        reset = getattr(self.supervisor, "reset", None)
        if callable(reset):
            reset()

    def _people_rows(
        self, people: npt.ArrayLike | None, pose: tuple[float, float, float]
    ) -> npt.NDArray[np.float32]:
        """The policy's ``people`` rows (present, x, y, vx, vy), robot frame, from the tracked
        people, as the env builds them (``nav_core.tracking.people_list``)."""
        from nav_core import tracking

        rows = np.zeros((0, 5)) if people is None else np.asarray(people, np.float64)
        seen = rows.reshape(-1, 5)[:, 1:5]
        return tracking.people_list(seen, pose, self.people_k, self._people_range)

    @staticmethod
    def scan_fault(scan: ScanData) -> str | None:
        """Why ``scan``'s geometry is degenerate (its message's :attr:`ScanData.fault`, or
        its angles as they stand now, e.g. after a mount offset), or None."""
        return scan.fault or scan_geometry_fault(scan.n_beams, scan.angle_min, scan.angle_increment)

    def set_map(self, grid_map: Any | None) -> None:
        """The map (a ``nav_core.GridMap``) to re-plan on when the robot is pushed more than
        ``task.replan_distance`` off its path, as the env's task does; None keeps the path."""
        static = None if grid_map is None else self._call("world.static_map", grid_map)
        self._call("ControlStep.set_map", static)

    def clear_path(self) -> None:
        """Stop following any path."""
        self.path = None
        self._path_sent = False

    def _call(self, name: str, *args: Any, **kwargs: Any) -> Any:
        """Call ``nav_core.<name>`` (``ControlStep.<method>``: this controller's control step);
        any failure becomes a :class:`ControllerError` naming it."""
        head, _, rest = name.partition(".")
        if head == "ControlStep" and rest:
            fn = getattr(self._control, rest, None)
        else:  # "ControlStep" (the class), "plan", "world.static_map"
            fn = getattr(self._nc, head, None)
            if fn is not None and rest:
                fn = getattr(fn, rest, None)
        if fn is None:
            raise ControllerError(
                f"nav_core has no {name}(): this nav_core build is older than nav_core_robot "
                "(reinstall nav_core)"
            )
        try:
            return fn(*args, **kwargs)
        except Exception as exc:
            raise ControllerError(f"nav_core.{name} failed: {type(exc).__name__}: {exc}") from exc

    def step(
        self,
        scan: ScanData,
        pose: tuple[float, float, float],
        velocity: tuple[float, float],
        people: npt.ArrayLike | None = None,
    ) -> ControlResult:
        """Decide the command for one control period (:meth:`_decide`); with an actuation
        delay (``actuation_delay_steps``) the command joins the ones in flight."""
        result = self._decide(scan, pose, velocity, people)
        if self.config.actuation_delay_steps:
            self._in_flight.append((float(result.action[0]), float(result.action[1])))
        return result

    def _decide(
        self,
        scan: ScanData,
        pose: tuple[float, float, float],
        velocity: tuple[float, float],
        people: npt.ArrayLike | None = None,
    ) -> ControlResult:
        """Decide the command for one control period.

        ``scan`` ranges [m] in the robot frame (``inf`` = no return), ``pose`` (x, y, yaw) in
        the path's frame, ``velocity`` (v, w); ``people`` the tracked people, rows (id, x, y,
        vx, vy) in the path's frame (``ScanPeople.people``; None: none tracked yet), read by
        whatever in the chain reads people (:attr:`reads_people`), each as in the env with the
        simulator's people: a policy whose observation has people rows (as the env's
        ``people_source="tracker"`` builds them: the nearest within ``tracking.max_range``),
        an expert planner that reads people (``ControlStep.step(people=...)``, as the env's
        task gives its ground truth) and a people-aware supervisor (the control step's
        ``people``, the env's ``info["people"]``). A scan with a
        degenerate geometry (:meth:`scan_fault`) gives a zero command with ``fault`` set,
        deciding nothing.
        Raises :class:`ControllerError` (naming the nav_core function or the policy that
        failed) or ValueError for a non-finite action; the caller turns either into a zero
        command.
        """
        if self.path is None:
            raise RuntimeError("no path to follow; send a goal or a path first")
        cfg = self.config
        gx, gy = self.path[-1]
        dist_goal = math.hypot(float(gx) - pose[0], float(gy) - pose[1])
        speed = abs(velocity[0])
        radius = float(self.supervisor.radius(speed))
        fault = self.scan_fault(scan)
        if fault is not None:  # a 0 increment once read a wall ahead as open space: stop
            zero, nan = (0.0, 0.0), math.nan
            return ControlResult(
                zero, -1, "STOPPED", nan, radius, dist_goal, False, (nan, nan), zero, zero, zero,
                fault=f"degenerate scan geometry: {fault}",
            )  # fmt: skip
        if not self._path_sent:
            self._call("ControlStep.set_path", self.path, (pose[0], pose[1]))
            self._path_sent = True
        # The control step gets the people only when its expert or the supervisor reads them
        # (without, its call is the one before people existed here).
        step_people = {}
        if self.planner_reads_people or self.supervisor_reads_people:
            rows = np.zeros((0, 5)) if people is None else np.asarray(people, np.float64)
            step_people["people"] = np.ascontiguousarray(rows.reshape(-1, 5)[:, 1:5], np.float32)
        out = self._call(
            "ControlStep.step",
            scan.ranges,
            scan.angle_min,
            scan.angle_increment,
            (float(pose[0]), float(pose[1]), float(pose[2])),
            (float(velocity[0]), float(velocity[1])),
            # the commands given and not yet applied: the control step decides for the state
            # after them (task.delay_compensation; none without a delay)
            in_flight=list(self._in_flight) if self.config.actuation_delay_steps else None,
            **step_people,
        )
        # The supervisor's distance comes from the control step, as in the env.
        min_distance = float(out["scan_clearance"])
        if dist_goal < cfg.goal_tolerance:
            zero = (0.0, 0.0)
            return ControlResult(
                zero, 0, "POLICY", min_distance, radius, dist_goal, True, zero, zero, zero, zero
            )
        waypoint_robot = out["waypoint_robot"]
        if self.policy is None:
            # DWA, with the env's recovery: back off when no trajectory is legal or when stuck.
            policy_action = _pair(out["expert_action"], "DWA action")
        else:
            vel = np.asarray(velocity, dtype=np.float32)
            obs = {
                "costmap": out["costmap"],
                "velocity": vel,
                "waypoint": np.asarray(waypoint_robot, dtype=np.float32),
            }
            if self.people_k:
                obs["people"] = self._people_rows(people, pose)
            if self.clearance_sectors:  # from the scan received, as the env's
                obs["clearance"] = sector_clearance(
                    scan.ranges,
                    scan.angle_min,
                    scan.angle_increment,
                    self.config.robot_radius,
                    self.clearance_sectors,
                )
            try:
                raw = self.policy(obs)
            except Exception as exc:
                raise ControllerError(f"policy failed: {type(exc).__name__}: {exc}") from exc
            policy_action = _pair(raw, "policy action")
        safe_action = _pair(out["safe_action"], "safe action")
        backoff_action = _pair(out["backoff_action"], "backoff action")
        # The action-aware supervisor also judges the policy's command on the scan (as the env);
        # other supervisors get the plain call. A people-aware one reads out["people"].
        clearance = None
        if getattr(getattr(self.supervisor, "params", None), "action_aware", False):
            clearance = self._call(
                "command_clearance",
                out.get("control_scan", scan.ranges),  # (seen from the predicted pose)
                scan.angle_min,
                scan.angle_increment,
                policy_action,
                cfg.robot_radius,
                self.supervisor.params.command_horizon,
            )
        # the control step's dict carries the entries the env's info does
        chosen, mode = supervise(
            self.supervisor, policy_action, velocity, out, command_clearance=clearance
        )
        v, w = _pair(chosen, "supervisor action")
        action = (
            min(max(v, cfg.v_min), cfg.v_max),
            min(max(w, -cfg.w_max), cfg.w_max),
        )
        return ControlResult(
            action=action,
            mode=int(mode),
            mode_name=getattr(mode, "name", str(mode)),
            min_distance=min_distance,
            radius=radius,
            distance_to_goal=dist_goal,
            goal_reached=False,
            waypoint_robot=(float(waypoint_robot[0]), float(waypoint_robot[1])),
            policy_action=policy_action,
            safe_action=safe_action,
            backoff_action=backoff_action,
        )
