"""Type stub of the Rust extension `nav_core._core` (rust/bindings/src/lib.rs).

Use the Python API (`nav_core.World`, `nav_core.HospitalNavEnv`, ...) rather than these
classes directly; they take the engine's flat ``{"group.field": number}`` overrides.
"""

import os
from collections.abc import Mapping, Sequence
from typing import Any, Literal, NotRequired, TypedDict, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "COMMAND_HORIZON_RANGE",
    "BatchNavTask",
    "BatchWorld",
    "ControlStep",
    "PeopleTracker",
    "SafetyController",
    "StaticMap",
    "World",
    "backoff",
    "check_gatherings",
    "command_clearance",
    "costmap_from_scan",
    "crowd_models",
    "default_config",
    "default_task_config",
    "dwa_plan",
    "local_planners",
    "pure_pursuit",
    "resolve_config",
    "settings_schema",
    "waypoint_ahead",
]

_F32 = npt.NDArray[np.float32]
_U8 = npt.NDArray[np.uint8]
_B = npt.NDArray[np.bool_]

class _StepResult(TypedDict):
    """What one batched step produced, one entry per world."""

    reward: _F32
    r_collision: _F32
    r_social: _F32
    """The social reward term (<= 0; 0 while the ``social.*`` weights are 0)."""
    progress: _F32
    min_obstacle_distance: _F32
    terminated: _B
    truncated: _B
    waypoint_reached: _B
    critical: _B
    contact_wall: _B
    contact_person: _B

class _Observation(TypedDict):
    costmap: _U8
    velocity: _F32
    waypoint: _F32

class _References(TypedDict):
    """The reference actions and distances of the current states, one entry per world."""

    expert_action: _F32
    safe_action: _F32
    backoff_action: _F32
    min_obstacle_distance: _F32
    min_person_distance: _F32
    min_obstacle_distance_centre: _F32
    scan_clearance: _F32
    """Footprint distance to the nearest lidar return [m]: what the supervisor decides on."""
    safe_escalated: _B
    expert_legal: _B
    people: _F32
    """(N, 8, 4) the nearest people the lidar sees, rows (x, y, vx, vy) in the robot frame
    [m, m/s], nearest first, inf rows beyond them (the simulator's ground truth: privileged)."""
    robot_pose: _F32

class _ControlOutput(TypedDict):
    """One robot-side control step (``ControlStep.step``)."""

    costmap: _U8
    waypoint: tuple[float, float]
    waypoint_robot: tuple[float, float]
    waypoint_reached: bool
    expert_action: tuple[float, float]
    expert_legal: bool
    safe_action: tuple[float, float]
    backoff_action: tuple[float, float]
    safe_escalated: bool
    scan_clearance: float
    people: NotRequired[_F32]
    """Only with ``step(people=...)``: (8, 4) rows (x, y, vx, vy), robot frame, nearest first,
    inf rows for nobody (the env's ``info["people"]``)."""
    control_scan: NotRequired[_F32]

def default_config() -> dict[str, float]: ...
def default_task_config() -> dict[str, float | str]: ...
def resolve_config(overrides: Mapping[str, float | str] | None = None) -> dict[str, float]:
    """The world settings the overrides resolve to (defaults, derived, overrides), checked as a
    world checks them; ``crowd.model`` is checked, not listed."""

class _Setting(TypedDict):
    """One numeric engine setting as the engine declares it (``settings_schema()``)."""

    default: float
    unit: str
    """SI unit (``"m/s"``); ``""`` for a count or a plain number."""
    description: str
    min: float | None
    """Lowest valid value; None: unbounded (a float must still be finite)."""
    max: float | None
    min_inclusive: bool
    max_inclusive: bool
    integer: bool
    """A whole number (then ``default``, ``min`` and ``max`` are ints)."""
    scope: Literal["world", "task"]
    """``default_config()`` key or ``default_task_config()`` key."""
    perturbation: bool
    """A real-robot perturbation (docs/robustness.md), which an env may change per episode."""

def settings_schema() -> dict[str, _Setting]: ...
def local_planners() -> list[str]:
    """The engine's local planners by name (the task key ``local_planner``'s choices)."""

def check_gatherings(gatherings: Mapping[str, Any]) -> None: ...
def crowd_models() -> list[str]:
    """The pedestrian models by name (the world key ``crowd.model``'s choices; the first,
    ``"social_force"``, is the default)."""

COMMAND_HORIZON_RANGE: tuple[float, float]
"""[s] the horizons ``command_clearance`` accepts (the supervisor's ``command_horizon``)."""

def costmap_from_scan(
    ranges: _F32,
    angle_min: float,
    angle_increment: float,
    *,
    size_m: float = 6.0,
    resolution: float = 0.1,
    robot_radius: float = 0.25,
    footprint_padding: float = 0.05,
    inflation_radius: float = 0.6,
    cost_scaling: float = 10.0,
) -> _U8: ...
def waypoint_ahead(
    path: _F32, position: tuple[float, float], lookahead: float = 2.0, from_index: int = 0
) -> tuple[int, tuple[float, float]]: ...
def dwa_plan(
    costmap: _U8,
    path_robot: _F32,
    goal_robot: tuple[float, float],
    velocity: tuple[float, float],
    *,
    resolution: float = 0.1,
    v_max: float | None = None,
    w_max: float | None = None,
    acc_v: float | None = None,
    acc_w: float | None = None,
    sim_time: float = 1.7,
    v_samples: int = 20,
    w_samples: int = 40,
) -> tuple[float, float, bool]: ...
def pure_pursuit(
    path_robot: _F32, lookahead: float = 0.3, speed: float = 0.5, w_max: float | None = None
) -> tuple[float, float]: ...
def backoff(
    ranges: _F32,
    angle_min: float,
    angle_increment: float,
    robot_radius: float = 0.25,
    speed: float = 0.15,
    rear_clearance: float = 0.3,
) -> tuple[float, float]: ...
def command_clearance(
    ranges: _F32,
    angle_min: float,
    angle_increment: float,
    command: tuple[float, float],
    robot_radius: float = 0.25,
    horizon: float = 0.3,
) -> float: ...

@final
class ControlStep:
    def __new__(
        cls,
        config: Mapping[str, float | str] | None = None,
        task: Mapping[str, Any] | None = None,
    ) -> ControlStep: ...
    def set_path(self, path: _F32, position: tuple[float, float]) -> None: ...
    def set_map(self, static_map: StaticMap | None) -> None: ...
    def path(self) -> _F32: ...
    @property
    def reads_people(self) -> bool:
        """Whether the expert reads people (ORCA, the social-force robot, the people cost)."""
    def step(
        self,
        ranges: _F32,
        angle_min: float,
        angle_increment: float,
        pose: tuple[float, float, float],
        velocity: tuple[float, float],
        people: npt.ArrayLike | None = None,
        in_flight: Sequence[tuple[float, float]] | None = None,
    ) -> _ControlOutput:
        """One control period; ``people`` rows (x, y, vx, vy[, radius]) in the path's frame
        go to the expert's planner and social layers as the env's ground truth does, and
        come back as ``people`` (8, 4), the env's ``info["people"]``; ``in_flight`` the
        commands not applied yet (the actuation delay), which ``task.delay_compensation``
        decides ahead of."""

@final
class PeopleTracker:
    """People from a 2D scan: clusters, walls dropped, Kalman tracks (docs/tracking.md)."""

    def __new__(
        cls, static_map: StaticMap | None = None, config: Mapping[str, float] | None = None
    ) -> PeopleTracker: ...
    def update(
        self,
        ranges: _F32,
        angle_min: float,
        angle_increment: float,
        pose: tuple[float, float, float] | None = None,
        dt: float = 0.1,
    ) -> npt.NDArray[np.float64]: ...
    def people(self) -> npt.NDArray[np.float64]: ...
    def detections(self) -> _F32: ...
    def reset(self) -> None: ...
    def config(self) -> dict[str, float]: ...

@final
class SafetyController:
    def __new__(
        cls, overrides: Mapping[str, float] | None = None, *, w_max: float | None = None
    ) -> SafetyController: ...
    def reset(self) -> None: ...
    @property
    def escalated(self) -> bool: ...
    def update(
        self,
        position: tuple[float, float],
        path_robot: _F32,
        costmap: npt.NDArray[np.uint8],
        ranges: _F32,
        angle_min: float,
        angle_increment: float,
        *,
        resolution: float = 0.1,
        robot_radius: float = 0.25,
    ) -> tuple[tuple[float, float], tuple[float, float], bool]: ...

@final
class StaticMap:
    def __new__(
        cls,
        obstacle: npt.NDArray[np.bool_],
        resolution: float,
        origin: tuple[float, float],
        places: list[tuple[float, float]],
        config: Mapping[str, float | str] | None = None,
    ) -> StaticMap: ...
    @property
    def n_colliders(self) -> int: ...
    def rectangles(self) -> _F32: ...
    def plan(
        self, start: tuple[float, float], goal: tuple[float, float]
    ) -> tuple[_F32, float, int]: ...
    def plan_routes(self, starts: _F32, goals: _F32) -> list[_F32 | None]: ...
    def save_routes(self, path: str | os.PathLike[str]) -> int: ...
    def load_routes(self, path: str | os.PathLike[str]) -> int: ...
    def obstacle_distance(self, x: float, y: float) -> float: ...
    def robot_costs(self) -> _F32: ...

@final
class World:
    def __new__(
        cls, static_map: StaticMap, config: Mapping[str, float | str] | None = None, seed: int = 0
    ) -> World: ...
    def reset(
        self,
        robot_pose: tuple[float, float, float],
        goal: tuple[float, float],
        seed: int | None = None,
    ) -> None: ...
    def step(self, v: float, w: float) -> None: ...
    def scan(self) -> _F32: ...
    def costmap(self) -> _U8: ...
    def robot_pose(self) -> tuple[float, float, float]: ...
    def robot_velocity(self) -> tuple[float, float]: ...
    def estimated_pose(self) -> tuple[float, float, float]: ...
    def pedestrians(self) -> _F32: ...
    def pedestrian_radii(self) -> _F32: ...
    def pedestrian_kinds(self) -> list[str]: ...
    def pedestrian_reactions(self) -> list[str]: ...
    def min_obstacle_distance(self) -> float: ...
    def min_person_distance(self) -> float: ...
    @property
    def contact_wall(self) -> bool: ...
    @property
    def contact_person(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def goal(self) -> tuple[float, float]: ...
    def scan_angles(self) -> tuple[float, float, float]: ...
    def plan(self, start: tuple[float, float], goal: tuple[float, float]) -> _F32: ...
    def set_pedestrian(
        self,
        index: int,
        position: tuple[float, float],
        velocity: tuple[float, float],
        goal: tuple[float, float] | None = None,
        desired_speed: float | None = None,
    ) -> None: ...
    def desired_speeds(self) -> _F32: ...
    def set_scripts(self, people: Sequence[Mapping[str, Any]]) -> None: ...
    def scripts(self) -> list[dict[str, Any]]: ...
    def set_gatherings(self, gatherings: Mapping[str, Any] | None = None) -> None: ...
    def gatherings(self) -> dict[str, list[dict[str, Any]]]: ...
    def conversations(self) -> list[tuple[tuple[float, float], list[int]]]: ...
    def queues(self) -> list[list[int]]: ...
    def queue_events(self) -> list[tuple[float, int, int, bool]]: ...
    def pedestrian_headings(self) -> _F32: ...

@final
class BatchWorld:
    def __new__(
        cls,
        static_map: StaticMap,
        seeds: list[int],
        config: Mapping[str, float | str] | None = None,
    ) -> BatchWorld: ...
    def __len__(self) -> int: ...
    def reset(
        self,
        index: int,
        robot_pose: tuple[float, float, float],
        goal: tuple[float, float],
        seed: int | None = None,
    ) -> None: ...
    def step(self, actions: _F32) -> None: ...
    def scans(self) -> _F32: ...
    def costmaps(self) -> _U8: ...
    def robot_poses(self) -> _F32: ...
    def min_obstacle_distances(self) -> _F32: ...

@final
class BatchNavTask:
    def __new__(
        cls,
        static_map: StaticMap,
        seeds: list[int],
        config: Mapping[str, float | str] | None = None,
        task: dict[str, Any] | None = None,
    ) -> BatchNavTask: ...
    def __len__(self) -> int: ...
    def reset(
        self, indices: list[int], starts: _F32, goals: _F32, seeds: list[int] | None = None
    ) -> None: ...
    def step(self, actions: _F32) -> _StepResult: ...
    def observe(self) -> _Observation: ...
    def references(self) -> _References: ...
    def path(self, i: int) -> _F32: ...
    def waypoint(self, i: int) -> tuple[float, float]: ...
    def goal(self, i: int) -> tuple[float, float]: ...
    def scan(self, i: int) -> _F32: ...
    def pedestrians(self, i: int) -> _F32: ...
    def pedestrian_radii(self, i: int) -> _F32: ...
    def people_seen(self, i: int) -> _F32:
        """World ``i``'s people its expert's layers and ``references()["people"]`` are built
        from, rows (x, y, vx, vy, radius), world frame."""
    def robot_pose(self, i: int) -> tuple[float, float, float]: ...
    def estimated_pose(self, i: int) -> tuple[float, float, float]: ...
    def command_clearance(self, commands: _F32, horizon: float) -> _F32: ...
    def world_config(self) -> dict[str, float]: ...
    def task_config(self) -> dict[str, float | str]: ...
    def scan_angles(self) -> tuple[float, float, float]: ...
    def set_scripts(self, index: int, people: Sequence[Mapping[str, Any]]) -> None: ...
    def scripts(self, index: int) -> list[dict[str, Any]]: ...
    def set_gatherings(self, index: int, gatherings: Mapping[str, Any] | None = None) -> None: ...
    def gatherings(self, index: int) -> dict[str, list[dict[str, Any]]]: ...
    def set_perturbations(self, index: int, settings: Mapping[str, float]) -> None: ...
