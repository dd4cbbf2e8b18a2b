"""The simulated hospital as Python sees it: a GridMap in, a rapier2d world out.

`World` and `BatchWorld` wrap the Rust engine (`nav_core._core`); everything per-step runs
there. The static part of a map (colliders, planning costs) is derived once per map and
configuration and shared by every world built on it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from nav_core import _core
from nav_core.errors import ConfigError
from nav_core.gatherings import resolve_gatherings
from nav_core.maps import GridMap

if TYPE_CHECKING:
    from nav_core._core import _Setting

__all__ = [
    "BatchWorld",
    "World",
    "default_config",
    "default_task_config",
    "parse_overrides",
    "plan",
    "settings_schema",
    "static_map",
]

# Fields that change the derived static map (the rest only affect dynamics and sensing).
_STATIC_KEYS = ("crowd.radius", "crowd.planning_resolution")


def default_config() -> dict[str, float]:
    """Every engine setting and its default, as ``{"group.field": value}``.

    Unit, meaning and valid range of each: :func:`settings_schema`.
    """
    return dict(_core.default_config())


def default_task_config() -> dict[str, float | str]:
    """Every task setting and its default, as the env's ``task`` overrides spell them.

    ``reward``, ``distance_reference``, ``backoff.mode`` and ``local_planner`` (the expert's
    planner by name, ``"dwa"``) are strings; the rest numbers (``task.*`` episode and reward,
    ``dwa.*`` the expert's DWA, ``pure_pursuit.*``, ``safety.*``, ``backoff.*`` and
    ``escalation.*`` the safe layer). The DWA and pure-pursuit limits follow the default robot, as
    in an env. Unit, meaning and valid range of each number: :func:`settings_schema`.
    """
    return dict(_core.default_task_config())


def settings_schema() -> dict[str, _Setting]:
    """Every numeric world and task setting as the engine declares it, by dotted name.

    Each entry: ``default``, ``unit`` (SI, ``""`` for a count), ``description`` (one line,
    naming any rule that ties it to another setting), ``min``/``max`` (None: unbounded) with
    ``min_inclusive``/``max_inclusive`` (the range ``validate`` accepts), ``integer`` and
    ``scope`` (``"world"``: a :func:`default_config` key, ``"task"``: a
    :func:`default_task_config` key) and ``perturbation`` (a real-robot perturbation an env may
    change per episode, docs/robustness.md). Declared once per field, beside its get/set entry
    (rust/engine/src/world/config.rs, task.rs); the robot node's parameters read it.
    """
    return dict(_core.settings_schema())


def parse_overrides(items: Sequence[str]) -> dict[str, float | str]:
    """``["crowd.model=ttc", "crowd.n_pedestrians=24"]`` as engine overrides (command lines).

    A value that reads as a number is a number, anything else a string (``crowd.model``); the
    engine checks names and ranges when a world is built.
    """
    out: dict[str, float | str] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key, text = key.strip(), text.strip()
        if not sep or not key or not text:
            raise ConfigError(
                f"a setting override must read KEY=VALUE (crowd.model=ttc), got {item!r}"
            )
        if key in out:
            raise ConfigError(f"setting {key!r} given twice")
        try:
            out[key] = float(text)
        except ValueError:
            out[key] = text
    return out


def _check_config(config: Mapping[str, float] | None) -> dict[str, float]:
    if config is None:
        return {}
    if not isinstance(config, Mapping):
        raise ConfigError(
            f"config must be a mapping of 'group.field' -> number, got {type(config).__name__}"
        )
    return dict(config)


_STATIC_CACHE: dict[tuple[str, tuple[tuple[str, float], ...]], Any] = {}
_STATIC_BY_OBJECT: dict[tuple[int, tuple[tuple[str, float], ...]], tuple[GridMap, Any]] = {}


def map_fingerprint(grid_map: GridMap) -> str:
    """A digest of what the engine derives from a map (obstacles, resolution, origin, places):
    equal maps share one static map and one route list per process, whichever object holds
    them (``hospital_map()`` returns a fresh copy per call)."""
    h = hashlib.blake2b(digest_size=16)
    mask = np.ascontiguousarray(grid_map.obstacle_mask())
    h.update(repr((mask.shape, float(grid_map.resolution), tuple(grid_map.origin))).encode())
    h.update(mask.tobytes())
    h.update(repr(sorted((k, tuple(v)) for k, v in grid_map.places.items())).encode())
    return h.hexdigest()


def static_map(grid_map: GridMap, config: Mapping[str, float] | None = None) -> Any:
    """The engine's static map for `grid_map` (cached per map content and planning settings)."""
    if not isinstance(grid_map, GridMap):
        raise ConfigError(f"grid_map must be a nav_core.GridMap, got {type(grid_map).__name__}")
    cfg = _check_config(config)
    static_cfg = {k: v for k, v in cfg.items() if k.startswith("planner.") or k in _STATIC_KEYS}
    cfg_key = tuple(sorted(static_cfg.items()))
    # the same map object again (nav_core.plan in a loop): skip hashing it (about 0.5 ms)
    same = _STATIC_BY_OBJECT.get((id(grid_map), cfg_key))
    if same is not None and same[0] is grid_map:
        return same[1]
    key = (map_fingerprint(grid_map), cfg_key)
    hit = _STATIC_CACHE.get(key)
    if hit is not None:
        _remember_object(grid_map, cfg_key, hit)
        return hit
    ox, oy, _ = grid_map.origin
    places = [(float(x), float(y)) for x, y in grid_map.places.values()]
    sm = _core.StaticMap(
        np.ascontiguousarray(grid_map.obstacle_mask()),
        float(grid_map.resolution),
        (ox, oy),
        places,
        cfg,
    )
    if len(_STATIC_CACHE) > 32:
        _STATIC_CACHE.clear()
    _STATIC_CACHE[key] = sm
    _remember_object(grid_map, cfg_key, sm)
    return sm


def _remember_object(grid_map: GridMap, cfg_key: tuple[tuple[str, float], ...], sm: Any) -> None:
    """Identity fast path of :func:`static_map` (bounded: it holds the map objects)."""
    if len(_STATIC_BY_OBJECT) > 32:
        _STATIC_BY_OBJECT.clear()
    _STATIC_BY_OBJECT[(id(grid_map), cfg_key)] = (grid_map, sm)


def plan(grid_map: GridMap, start_xy: Sequence[float], goal_xy: Sequence[float]) -> np.ndarray:
    """A* path from `start_xy` to `goal_xy` [m] on the inflated static map, shape (N, 2).

    8-connected, octile move costs, no corner cutting, extra cost near walls. Raises
    `PlanningError` when no path exists or an end lies outside the map or in an obstacle.
    """
    path, _cost, _expanded = static_map(grid_map).plan(
        _pair(start_xy, "start_xy"), _pair(goal_xy, "goal_xy")
    )
    return path


def as_pose(p: Sequence[float], name: str) -> tuple[float, float, float]:
    """``(x, y, theta)`` as three floats, or a ConfigError naming ``name`` (finiteness is the
    caller's to check: the engine checks it for worlds, the env for its start pose)."""
    try:
        x, y, th = (float(v) for v in p)
    except (TypeError, ValueError, OverflowError):  # OverflowError: 10**400
        raise ConfigError(
            f"{name} must be three numbers (x, y, theta) [m, m, rad], got {p!r}"
        ) from None
    return x, y, th


def _pair(p: Sequence[float], name: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in p)
    except (TypeError, ValueError, OverflowError):  # OverflowError: 10**400
        raise ConfigError(f"{name} must be two numbers (x, y) [m], got {p!r}") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise ConfigError(f"{name} must be finite, got {p!r}")
    return x, y


_SEED_LIMIT = 2**64


def _seed(value: Any, name: str = "seed") -> int:
    """A seed as the engine takes it: an integer in [0, 2**64)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name} must be an integer in [0, 2**64), got {value!r}")
    if not 0 <= int(value) < _SEED_LIMIT:
        raise ConfigError(f"{name} must be an integer in [0, 2**64), got {value}")
    return int(value)


def _count(value: Any, name: str) -> int:
    """A non-negative integer count (``True`` is not 1 pedestrian)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ConfigError(f"{name} must be an integer >= 0, got {value!r}")
    return int(value)


def _index(value: Any, size: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name} must be an integer, got {value!r}")
    if not 0 <= int(value) < size:
        raise ConfigError(f"{name} must be in [0, {size}), got {value}")
    return int(value)


def _inside(grid_map: GridMap, xy: tuple[float, float], name: str) -> tuple[float, float]:
    ox, oy, _ = grid_map.origin
    h, w = np.asarray(grid_map.obstacle_mask()).shape
    x1, y1 = ox + w * grid_map.resolution, oy + h * grid_map.resolution
    if not (ox <= xy[0] < x1 and oy <= xy[1] < y1):
        raise ConfigError(f"{name} {xy} is outside the map ([{ox:g}, {x1:g}) x [{oy:g}, {y1:g}) m)")
    return xy


class World:
    """One hospital world: walls, a differential-drive robot, social-force pedestrians, a lidar.

    Args:
        grid_map: the static map (e.g. `nav_core.hospital_map()`).
        n_pedestrians: number of pedestrians (0 to 1000).
        seed: seed of the world's random stream (pedestrian spawns, speeds, goals, lidar noise).
        config: overrides of engine settings, ``{"robot.radius": 0.3, ...}``
            (see `default_config()`).
    """

    def __init__(
        self,
        grid_map: GridMap,
        n_pedestrians: int = 12,
        seed: int = 0,
        config: Mapping[str, float] | None = None,
    ) -> None:
        cfg = _check_config(config)
        n_pedestrians = _count(n_pedestrians, "n_pedestrians")
        seed = _seed(seed)
        if cfg.get("crowd.n_pedestrians", n_pedestrians) != n_pedestrians:
            raise ConfigError(
                f"n_pedestrians={n_pedestrians} contradicts config['crowd.n_pedestrians']="
                f"{cfg['crowd.n_pedestrians']}; give the count once"
            )
        cfg["crowd.n_pedestrians"] = int(n_pedestrians)
        self.grid_map = grid_map
        self.config = cfg
        self._static = static_map(grid_map, cfg)
        self._w = _core.World(self._static, cfg, int(seed))

    def reset(
        self, robot_pose: Sequence[float], goal: Sequence[float], seed: int | None = None
    ) -> None:
        """Places the robot at rest at `robot_pose` (x, y, theta) and respawns the pedestrians."""
        pose = as_pose(robot_pose, "robot_pose")
        self._w.reset(pose, _pair(goal, "goal"), None if seed is None else _seed(seed))

    def step(self, v: float, w: float) -> None:
        """Advances one control period (0.1 s) with linear `v` [m/s] and angular `w` [rad/s]."""
        try:
            v, w = float(v), float(w)
        except (TypeError, ValueError, OverflowError):  # OverflowError: 10**400
            raise ConfigError(
                f"action must be two numbers (v [m/s], w [rad/s]), got ({v!r}, {w!r})"
            ) from None
        self._w.step(v, w)

    def scan(self) -> np.ndarray:
        """Lidar ranges [m], float32, `inf` where no return (LaserScan semantics)."""
        return self._w.scan()

    def scan_angles(self) -> tuple[float, float, float]:
        """(angle_min, angle_increment, range_max) of the lidar [rad, rad, m]."""
        return self._w.scan_angles()

    def costmap(self) -> np.ndarray:
        """Egocentric costmap image, uint8 (S, S): row 0 ahead, column 0 to the left."""
        return self._w.costmap()

    def robot_pose(self) -> tuple[float, float, float]:
        """(x, y, theta) [m, m, rad]."""
        return self._w.robot_pose()

    def robot_velocity(self) -> tuple[float, float]:
        """(v, w) the drive tracks [m/s, rad/s]."""
        return self._w.robot_velocity()

    def estimated_pose(self) -> tuple[float, float, float]:
        """(x, y, theta) the robot believes it has: :meth:`robot_pose` plus the odometry drift
        and localisation jumps (``odometry.*``, docs/robustness.md); the true pose without."""
        return self._w.estimated_pose()

    def pedestrians(self) -> np.ndarray:
        """Rows (x, y, vx, vy) [m, m/s], float32 (P, 4)."""
        return self._w.pedestrians()

    def pedestrian_radii(self) -> np.ndarray:
        """Each person's body radius [m], float32 (P,): ``crowd.radius`` unless its kind
        (``crowd.kind.*``, a script's ``kind``) gives another."""
        return self._w.pedestrian_radii()

    def pedestrian_kinds(self) -> list[str]:
        """Each person's kind (``adult``, ``patient``, ``staff``, ``trolley``)."""
        return self._w.pedestrian_kinds()

    def pedestrian_reactions(self) -> list[str]:
        """Each person's reaction to the robot (``regular``, ``impassive``, ``surprised``,
        ``curious``, ``scared``, ``threatening``)."""
        return self._w.pedestrian_reactions()

    def min_obstacle_distance(self) -> float:
        """Distance from the robot's footprint to the nearest wall, furniture or person [m]."""
        return self._w.min_obstacle_distance()

    def min_person_distance(self) -> float:
        """Distance from the robot's footprint to the nearest person [m] (inf if none)."""
        return self._w.min_person_distance()

    @property
    def contact_wall(self) -> bool:
        """The robot touched a wall or furniture during the last step."""
        return self._w.contact_wall

    @property
    def contact_person(self) -> bool:
        """The robot touched a person during the last step."""
        return self._w.contact_person

    def contacts(self) -> dict[str, bool]:
        """Contacts of the last step: ``{"wall": ..., "person": ...}``."""
        return {"wall": self._w.contact_wall, "person": self._w.contact_person}

    @property
    def time(self) -> float:
        """Simulated time since the last reset [s]."""
        return self._w.time

    def plan(self, start_xy: Sequence[float], goal_xy: Sequence[float]) -> np.ndarray:
        """A* path (N, 2) on this world's static map; see `nav_core.plan`."""
        return self._w.plan(_pair(start_xy, "start_xy"), _pair(goal_xy, "goal_xy"))

    def set_pedestrian(
        self,
        index: int,
        position: Sequence[float],
        velocity: Sequence[float],
        goal: Sequence[float] | None = None,
        desired_speed: float | None = None,
    ) -> None:
        """Teleports pedestrian `index` (scripted scenes and tests)."""
        index = _index(index, int(self.config["crowd.n_pedestrians"]), "pedestrian index")
        pos = _inside(self.grid_map, _pair(position, "position"), "position")
        g = None if goal is None else _inside(self.grid_map, _pair(goal, "goal"), "goal")
        if desired_speed is not None:
            try:
                speed = float(desired_speed)
            except (TypeError, ValueError, OverflowError):  # OverflowError: 10**400
                raise ConfigError(
                    f"desired_speed must be a number [m/s], got {desired_speed!r}"
                ) from None
            if not (np.isfinite(speed) and speed >= 0.0):
                raise ConfigError(f"desired_speed must be finite and >= 0 m/s, got {speed}")
            desired_speed = speed
        self._w.set_pedestrian(index, pos, _pair(velocity, "velocity"), g, desired_speed)

    def desired_speeds(self) -> np.ndarray:
        """Each pedestrian's desired walking speed [m/s]."""
        return self._w.desired_speeds()

    def set_gatherings(self, gatherings: Mapping[str, Any] | None) -> None:
        """Conversations and queues at given spots (map coordinates or place names) from the
        next reset on, each with people of its own after the crowd (``nav_core.gatherings``);
        None removes them. A ConfigError naming the key (``queues[0].head: ... is inside an
        obstacle``)."""
        self._w.set_gatherings(resolve_gatherings(gatherings, self.grid_map))

    def gatherings(self) -> dict[str, list[dict[str, Any]]]:
        """The gatherings set, with what the world filled in (radius, direction, spacing)."""
        return self._w.gatherings()

    def conversations(self) -> list[tuple[tuple[float, float], list[int]]]:
        """Conversations standing now: (centre (x, y), member pedestrian indices)."""
        return self._w.conversations()

    def queues(self) -> list[list[int]]:
        """Each queue's pedestrian indices in line, the head first."""
        return self._w.queues()

    def queue_events(self) -> list[tuple[float, int, int, bool]]:
        """Every queue event since the reset: (time [s], queue, person, served)."""
        return self._w.queue_events()

    def pedestrian_headings(self) -> np.ndarray:
        """Which way each pedestrian faces [rad]: its walking direction, or the centre of its
        conversation, or the head of its queue while standing there."""
        return self._w.pedestrian_headings()


class BatchWorld:
    """N independent worlds on one map, stepped together in Rust (all cores, GIL released)."""

    def __init__(
        self,
        grid_map: GridMap,
        seeds: Sequence[int],
        n_pedestrians: int = 12,
        config: Mapping[str, float] | None = None,
    ) -> None:
        cfg = _check_config(config)
        cfg["crowd.n_pedestrians"] = _count(n_pedestrians, "n_pedestrians")
        seeds = [_seed(s, f"seeds[{i}]") for i, s in enumerate(seeds)]
        self._static = static_map(grid_map, cfg)
        self._b = _core.BatchWorld(self._static, seeds, cfg)

    def __len__(self) -> int:
        return len(self._b)

    def reset(
        self,
        index: int,
        robot_pose: Sequence[float],
        goal: Sequence[float],
        seed: int | None = None,
    ) -> None:
        """Resets world `index`."""
        pose = as_pose(robot_pose, "robot_pose")
        i = _index(index, len(self), "index")
        self._b.reset(i, pose, _pair(goal, "goal"), None if seed is None else _seed(seed))

    def step(self, actions: np.ndarray) -> None:
        """Steps all worlds; `actions` is (N, 2) of (v, w)."""
        self._b.step(np.ascontiguousarray(actions, dtype=np.float32))

    def scans(self) -> np.ndarray:
        """(N, n_beams) float32 ranges."""
        return self._b.scans()

    def costmaps(self) -> np.ndarray:
        """(N, S, S) uint8 costmaps."""
        return self._b.costmaps()

    def robot_poses(self) -> np.ndarray:
        """(N, 3) float32 poses."""
        return self._b.robot_poses()

    def min_obstacle_distances(self) -> np.ndarray:
        """(N,) float32 footprint distances [m]."""
        return self._b.min_obstacle_distances()
