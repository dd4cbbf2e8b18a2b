"""The gymnasium environments: ``nav_core/HospitalNav-v0`` and its batched twin.

Both are views of the same Rust code (`nav_core._core.BatchNavTask`): a single env is a batch
of one. Per step, Rust advances the world, computes the reward terms, and computes DWA's action
(the expert), pure pursuit's (the safe policy) and back-off's for the new state.

Observation (Dict):
    costmap  uint8 (60, 60)  egocentric 6 x 6 m costmap, heading up (docs/conventions.md)
    velocity float32 (2,)    measured (v [m/s], w [rad/s])
    waypoint float32 (2,)    next waypoint in the robot frame (x forward, y left) [m]
    people   float32 (k, 5)  only with ``people_source`` "tracker" or "ground_truth": the k
                             (``people_k``) nearest people, rows (present, x, y, vx, vy) in
                             the robot frame (``nav_core.tracking``, docs/tracking.md)
    clearance float32 (n,)   only with ``clearance_sectors`` n > 0: per sector around the
                             robot, the footprint distance to the nearest return of the scan
                             [m], clipped to 1 m (``nav_core.clearance``)
Action: Box((2,)) = (v, w) in physical units, v in [robot.v_min, robot.v_max] m/s and w in
[-robot.w_max, robot.w_max] rad/s of the env's own robot (``config`` overrides move it; the
default robot's box is ``ACTION_LOW`` / ``ACTION_HIGH``). Out-of-bounds actions are clipped to
the box; NaN, inf or a wrong shape raise `ConfigError`.

Episodes start in one place (a room, the lobby, ...) and end at another at most 28 m away
along the path (`MAX_ROUTE_LENGTH`), facing a random direction: terminated at the goal
(0.5 m), truncated after 400 steps (a time limit, not a terminal state). Routes are split into
"train" and "test" (about one in five pairs is held out), so evaluation uses routes never trained
on; generated layouts (`map=<int seed>`) give whole held-out floor plans.

info (every step and at reset): expert_action, safe_action, backoff_action (each (v, w)),
min_obstacle_distance [m] (from the footprint), min_person_distance [m], critical,
r_collision, r_social (the social reward term, 0 unless ``social.*`` weights are set;
docs/social.md), progress, contact_wall, contact_person, waypoint_reached, is_success,
expert_legal, people ((8, 4): the nearest people the lidar sees, rows (x, y, vx, vy) in the robot
frame, padded with inf rows; the simulator's ground truth, for the people-aware supervisor).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from nav_core import _core, cache, clearance, tracking
from nav_core.errors import ConfigError
from nav_core.gatherings import resolve_gatherings
from nav_core.map_spec import MapSpec, resolve_map
from nav_core.maps import GridMap
from nav_core.perturbations import (
    PERTURBATION_KEYS,
    Randomization,
    draw_perturbations,
    parse_randomization,
)
from nav_core.world import as_pose, map_fingerprint, static_map

__all__ = [
    "ACTION_HIGH",
    "ACTION_LOW",
    "EpisodeSource",
    "EpisodeSpec",
    "HospitalNavEnv",
    "HospitalNavVectorEnv",
    "Route",
    "make_vector_env",
    "resolve_map",
    "route_split",
]


def _action_box(settings: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) (v [m/s], w [rad/s]) of a robot's limits (``nav_core.default_config()`` keys)."""
    low = np.array([settings["robot.v_min"], -settings["robot.w_max"]], np.float32)
    high = np.array([settings["robot.v_max"], settings["robot.w_max"]], np.float32)
    return low, high


# The default robot's action box (nav_core.default_config()); an env's own box follows its
# robot (``env.action_space``).
ACTION_LOW, ACTION_HIGH = _action_box(_core.default_config())

# Places that make route end points: rooms and the big common areas (not corridor points).
_ENDPOINT_PREFIXES = ("room", "lobby", "waiting", "nurse_station", "centre", "corner")


Route = tuple[str, str]
RESET_OPTIONS = ("route", "start_pose")
"""The keys ``reset(options=...)`` accepts (any other key is a ConfigError)."""


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode an :data:`EpisodeSource` draws: where the robot starts and goes, and the
    scripted people (``nav_core.scenarios``)."""

    start_pose: tuple[float, float, float]
    """(x, y, theta) [m, m, rad] of the robot at the reset."""
    goal: tuple[float, float]
    """(x, y) [m]."""
    people: Sequence[Mapping[str, Any]] = ()
    """Scripted people, pedestrians ``0..len(people)`` (``BatchNavTask.set_scripts`` dicts);
    the env's ``n_pedestrians`` crowd comes after them."""
    route: Route = ("start", "goal")
    """Names the episode reports as its route (``episode_routes()``)."""
    gatherings: Mapping[str, Any] | None = None
    """Conversations and queues at given spots for this episode (``nav_core.gatherings``: map
    coordinates or place names), each with people of its own after the crowd; None keeps the
    world's (``set_gatherings``, none by default)."""


EpisodeSource = Callable[[int, np.random.Generator], EpisodeSpec]
"""``source(world, rng) -> EpisodeSpec``: world ``world``'s next episode, drawn only from
``rng`` (the world's own generator, seeded by ``reset(seed=...)``), so world ``i``'s ``k``-th
episode is the same whatever the actions were. An env given one draws every episode from it
instead of a route between two places."""


# Routes whose A* path is at most this long [m] fit the 400-step (40 s) budget at about
# 1 m/s, what DWA averages among people (at 32 m, 7 of 13 DWA failures in 100 episodes were
# timeouts still under way).
MAX_ROUTE_LENGTH = 28.0
_ROUTE_CACHE: dict[tuple[str, float], list[Route]] = {}


def _feasible_routes(grid_map: GridMap, names: list[str], max_length: float) -> list[Route]:
    """Ordered pairs of `names` whose planned path is 2 m to `max_length` long (cached per map
    content, so every env on an equal map in a process shares them).

    Both directions of every pair are planned, in parallel, into the engine's route cache, so
    the episodes on these routes start without waiting for A*."""
    key = (map_fingerprint(grid_map), max_length)
    hit = _ROUTE_CACHE.get(key)
    if hit is not None:
        return hit
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
    ends = [(grid_map.places[a], grid_map.places[b]) for a, b in pairs]
    ends += [(g, s) for s, g in ends]
    starts = np.asarray([s for s, _ in ends], np.float32).reshape(-1, 2)
    goals = np.asarray([g for _, g in ends], np.float32).reshape(-1, 2)
    # A* for every pair takes seconds on a big map: the paths are kept on disk, and a process
    # that finds them there only copies them (nav_core.cache).
    sm = static_map(grid_map)
    disk = cache.cache_file("routes", key[0], names)
    loaded = cache.load_routes(sm, disk)
    paths = sm.plan_routes(starts, goals)[: len(pairs)]
    if not loaded:
        cache.save_routes(sm, disk)
    routes: list[Route] = []
    for (a, b), path in zip(pairs, paths, strict=True):
        if path is None:
            continue
        length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
        if 2.0 <= length <= max_length:
            routes += [(a, b), (b, a)]
    if len(_ROUTE_CACHE) > 32:
        _ROUTE_CACHE.clear()
    _ROUTE_CACHE[key] = routes
    return routes


def _robot_fits(grid_map: GridMap, point: tuple[float, float], radius: float) -> bool:
    """Whether a robot of ``radius`` [m] centred at ``point`` lies inside the map with no
    obstacle cell (centre within the radius) under it."""
    x, y = point
    ox, oy, _ = grid_map.origin
    res = grid_map.resolution
    h, w = grid_map.occupancy.shape
    if x - radius < ox or y - radius < oy or x + radius > ox + w * res or y + radius > oy + h * res:
        return False
    c0, c1 = int((x - radius - ox) / res), min(int((x + radius - ox) / res), w - 1)
    r0, r1 = int((y - radius - oy) / res), min(int((y + radius - oy) / res), h - 1)
    cols = ox + (np.arange(c0, c1 + 1) + 0.5) * res
    rows = oy + (np.arange(r0, r1 + 1) + 0.5) * res
    under = np.hypot(cols[None, :] - x, rows[:, None] - y) <= radius
    return not bool(grid_map.obstacle_mask()[r0 : r1 + 1, c0 : c1 + 1][under].any())


def _drivable_pairs(
    grid_map: GridMap, names: list[str], robot_radius: float, goal_tolerance: float
) -> list[Route]:
    """Every ordered pair of ``names`` an episode can be driven on: both ends hold the robot,
    more than ``goal_tolerance`` apart (else the episode starts at its goal) and a path joins
    them. A ConfigError saying why when there is none (a map too small for the robot)."""
    places = grid_map.places
    fits = [n for n in names if _robot_fits(grid_map, places[n], robot_radius)]
    pairs = [
        (a, b)
        for a in fits
        for b in fits
        if a != b and math.dist(places[a], places[b]) > goal_tolerance
    ]
    if pairs:
        starts = np.asarray([places[a] for a, _ in pairs], np.float32)
        goals = np.asarray([places[b] for _, b in pairs], np.float32)
        paths = static_map(grid_map).plan_routes(starts, goals)
        pairs = [p for p, path in zip(pairs, paths, strict=True) if path is not None]
    if pairs:
        return pairs
    w, h = grid_map.size_m
    misfits = sorted(set(names) - set(fits))
    why = (
        f"the robot (radius {robot_radius:g} m) does not fit at {misfits}"
        if misfits
        else "no two places are connected and more than the goal tolerance apart"
    )
    raise ConfigError(
        f"the map ({w:g} x {h:g} m) has no route an episode can be driven on: a route needs "
        f"two places more than {goal_tolerance:g} m apart (else it starts at its goal), each "
        f"with room for the robot, and a path between them; {why}"
    )


def route_split(
    grid_map: GridMap,
    split: str,
    max_length: float = MAX_ROUTE_LENGTH,
    *,
    robot_radius: float = 0.25,
    goal_tolerance: float = 0.5,
) -> list[Route]:
    """The ordered (start, goal) place pairs of a split ("train", "test" or "all").

    Ends are rooms or common areas whose A* path is 2 m to `max_length` long. A pair is held
    out for "test" when the CRC32 of its sorted names is divisible by 5, so both directions of
    a held-out pair are test routes, and the split is stable across runs. A map too small for
    such routes uses every pair that can be driven (``robot_radius`` [m] fits at both ends,
    more than ``goal_tolerance`` [m] apart, a path between them) for every split, and a map
    with none is a ConfigError.
    """
    if split not in ("train", "test", "all"):
        raise ConfigError(f"split must be 'train', 'test' or 'all', got {split!r}")
    names = sorted(n for n in grid_map.places if n.startswith(_ENDPOINT_PREFIXES))
    if len(names) < 2:
        names = sorted(grid_map.places)
    if len(names) < 2:
        raise ConfigError("the map needs at least two places to make routes (GridMap.places)")
    routes = [
        (a, b)
        for a, b in _feasible_routes(grid_map, names, max_length)
        if split == "all"
        or (split == "test") == (zlib.crc32("|".join(sorted((a, b))).encode()) % 5 == 0)
    ]
    if not routes:
        # Tiny maps (a single room): every drivable pair serves both splits.
        routes = _drivable_pairs(grid_map, names, robot_radius, goal_tolerance)
    return routes


def _observation_space(
    size: int,
    low: np.ndarray,
    high: np.ndarray,
    people_k: int | None = None,
    clearance_sectors: int = 0,
) -> spaces.Dict:
    keys: dict[str, spaces.Space[Any]] = {
        "costmap": spaces.Box(0, 255, (size, size), np.uint8),
        "velocity": spaces.Box(low, high, dtype=np.float32),
        "waypoint": spaces.Box(-np.inf, np.inf, (2,), np.float32),
    }
    if people_k is not None:
        keys["people"] = spaces.Box(-np.inf, np.inf, (people_k, 5), np.float32)
    if clearance_sectors:
        keys["clearance"] = spaces.Box(
            0.0, clearance.CLEARANCE_RANGE, (clearance_sectors,), np.float32
        )
    return spaces.Dict(keys)


def _check_actions(actions: Any, n: int | None, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    try:
        raw = np.asarray(actions)
    except (ValueError, TypeError) as exc:  # ragged nestings such as ([1, 2], 0)
        raise ConfigError(
            f"action must be real numbers (v [m/s], w [rad/s]), got {actions!r:.60}: {exc}"
        ) from None
    if raw.dtype.kind not in "biuf":  # strings, objects, complex numbers: not velocities
        raise ConfigError(
            f"action must be real numbers (v [m/s], w [rad/s]), got dtype {raw.dtype} "
            f"({actions!r:.60})"
        )
    with np.errstate(over="ignore"):  # beyond float32: inf, refused below
        a = raw.astype(np.float32)
    want = (2,) if n is None else (n, 2)
    if a.shape != want:
        raise ConfigError(
            f"action must have shape {want} = (v [m/s], w [rad/s]), got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"action must be finite, got {a.tolist()}")
    return np.clip(a, low, high)


class _Core:
    """Shared machinery of the single and the batched env: the Rust batch, routes, seeding."""

    def __init__(
        self,
        num_envs: int,
        reward: str,
        split: str,
        map: MapSpec,
        n_pedestrians: int,
        config: Mapping[str, float] | None,
        task: Mapping[str, Any] | None,
        episodes: EpisodeSource | None = None,
        people_source: str = "none",
        people_k: int = 6,
        randomize: Randomization | None = None,
        clearance_sectors: int = 0,
    ) -> None:
        if reward not in ("dense", "sparse"):
            raise ConfigError(f"reward must be 'dense' or 'sparse', got {reward!r}")
        if (
            isinstance(n_pedestrians, bool)
            or not isinstance(n_pedestrians, (int, np.integer))
            or n_pedestrians < 0
        ):
            raise ConfigError(f"n_pedestrians must be an integer >= 0, got {n_pedestrians!r}")
        self.grid_map = resolve_map(map)
        cfg = dict(config or {})
        cfg["crowd.n_pedestrians"] = int(n_pedestrians)
        self.config = cfg
        self.static = static_map(self.grid_map, cfg)
        tcfg = {"reward": reward, **dict(task or {})}
        self.batch = _core.BatchNavTask(self.static, [0] * num_envs, cfg, tcfg)
        self.num_envs = num_envs
        self.rngs = [np.random.default_rng() for _ in range(num_envs)]
        self.episode_routes: list[Route] = [("", "")] * num_envs
        # Everything below is read back from the engine, resolved (defaults, derived values,
        # overrides): one source per setting, whatever was overridden.
        self.settings: dict[str, float] = self.batch.world_config()
        self.task_settings: dict[str, Any] = self.batch.task_config()
        self.robot_radius = float(self.settings["robot.radius"])
        if episodes is not None and not callable(episodes):
            raise ConfigError(
                f"episodes must be a callable (world, rng) -> EpisodeSpec, got {episodes!r}"
            )
        self.episodes = episodes
        # An episode source draws its own starts and goals: no routes between places.
        self.routes = (
            []
            if episodes is not None
            else route_split(
                self.grid_map,
                split,
                robot_radius=self.robot_radius,
                goal_tolerance=float(self.task_settings["task.waypoint_tolerance"]),
            )
        )
        self.max_steps = int(self.task_settings["task.max_steps"])
        self.control_period = float(self.settings["timing.control_period"])
        self.action_low, self.action_high = _action_box(self.settings)
        # Domain randomisation (docs/robustness.md): per-episode perturbations over the env's.
        self.randomize = parse_randomization(randomize) if randomize else None
        self._init_people(people_source, people_k)
        self.clearance_sectors = clearance.check_sectors(clearance_sectors)

    def _init_people(self, source: str, k: int) -> None:
        """The ``people`` observation's source: one tracker per world on its own scans, or the
        simulator's people; both within ``tracking.max_range`` of the robot."""
        self.people_source = tracking.check_people_source(source)
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 1 <= k <= 64:
            raise ConfigError(f"people_k must be an integer in [1, 64], got {k!r}")
        self.people_k = int(k)
        config = tracking.tracker_settings(self.task_settings)
        self.people_range = config["tracking.max_range"]
        self.trackers = (
            [tracking.PeopleTracker(self.static, config) for _ in range(self.num_envs)]
            if self.people_source == "tracker"
            else []
        )
        self.people = np.zeros((self.num_envs, self.people_k, 5), np.float32)

    def _observe_people(self, indices: Sequence[int], fresh: bool) -> None:
        """Updates world ``indices``' people lists after a step (``fresh``: after a reset,
        when the trackers start again)."""
        if self.people_source == "none":
            return
        b = self.batch
        angle_min, angle_increment, _ = b.scan_angles()
        for i in indices:
            pose = b.robot_pose(i)
            if self.people_source == "ground_truth":
                seen = b.pedestrians(i)
            else:
                tracker = self.trackers[i]
                if fresh:
                    tracker.reset()
                rows = tracker.update(
                    np.asarray(b.scan(i), np.float32),
                    angle_min,
                    angle_increment,
                    tuple(pose),
                    self.control_period,
                )
                seen = rows[:, 1:5]
            self.people[i] = tracking.people_list(seen, pose, self.people_k, self.people_range)

    def step(self, actions: np.ndarray) -> dict[str, np.ndarray]:
        """One step of every world (the engine's), then the people lists."""
        out = self.batch.step(actions)
        self._observe_people(range(self.num_envs), fresh=False)
        return out

    def seed(self, i: int, seed: int | None) -> None:
        self.rngs[i] = np.random.default_rng(seed)

    def reset_worlds(
        self, indices: Sequence[int], options: Mapping[str, Any] | None = None
    ) -> None:
        """New routes for `indices`, drawn from each world's own generator (so a batch equals
        N single envs with the same seeds)."""
        if self.episodes is not None and isinstance(options, Mapping) and "route" in options:
            raise ConfigError(
                "reset option 'route' does not apply to an env with an episode source: "
                "it draws every episode's start and goal itself"
            )
        route = self._route_option(options)
        starts, goals, seeds = [], [], []
        for i in indices:
            rng = self.rngs[i]
            if self.episodes is not None:
                spec = self.episodes(i, rng)
                self.batch.set_scripts(i, list(spec.people))
                if spec.gatherings is not None:
                    self.set_gatherings([i], spec.gatherings)
                self.episode_routes[i] = (str(spec.route[0]), str(spec.route[1]))
                sx, sy, heading = (float(v) for v in spec.start_pose)
                if options and "start_pose" in options:
                    sx, sy, heading = self._start_pose(options["start_pose"])
                starts.append((sx, sy, heading))
                goals.append((float(spec.goal[0]), float(spec.goal[1])))
                seeds.append(int(rng.integers(2**63)))
                self._randomize(i, seeds[-1])
                continue
            if route is not None:
                a, b = route
            else:
                a, b = self.routes[int(rng.integers(len(self.routes)))]
            self.episode_routes[i] = (a, b)
            (sx, sy), (gx, gy) = self.grid_map.places[a], self.grid_map.places[b]
            heading = float(rng.uniform(-np.pi, np.pi))
            if options and "start_pose" in options:
                sx, sy, heading = self._start_pose(options["start_pose"])
            starts.append((sx, sy, heading))
            goals.append((gx, gy))
            seeds.append(int(rng.integers(2**63)))
            self._randomize(i, seeds[-1])
        self.batch.reset(
            list(indices),
            np.asarray(starts, np.float32).reshape(-1, 3),
            np.asarray(goals, np.float32).reshape(-1, 2),
            seeds,
        )
        self._observe_people(list(indices), fresh=True)

    def set_gatherings(self, indices: Sequence[int], gatherings: Mapping[str, Any] | None) -> None:
        """Worlds ``indices``' gatherings from their next reset on (place names resolved on the
        env's map; the engine checks the rest)."""
        resolved = resolve_gatherings(gatherings, self.grid_map)
        for i in indices:
            self.batch.set_gatherings(int(i), resolved)

    def _randomize(self, i: int, episode_seed: int) -> None:
        """World ``i``'s perturbations for its next episode: the env's, with this episode's
        draws over them (nothing without a randomisation)."""
        if self.randomize is None:
            return
        values = {k: float(self.settings[k]) for k in PERTURBATION_KEYS}
        values.update(draw_perturbations(self.randomize, episode_seed))
        self.batch.set_perturbations(i, values)

    def _route_option(self, options: Mapping[str, Any] | None) -> Route | None:
        """The checked ``route`` option (None without one); unknown options are refused, so a
        misspelt key never goes unnoticed."""
        if options is None:
            return None
        accepted = "'route' (a pair of place names) and 'start_pose' ((x, y, theta) [m, m, rad])"
        if not isinstance(options, Mapping):
            raise ConfigError(
                f"reset options must be a dict; accepted keys are {accepted}, "
                f"got {type(options).__name__}"
            )
        unknown = sorted(repr(k) for k in options if k not in RESET_OPTIONS)
        if unknown:
            raise ConfigError(
                f"unknown reset option(s) {', '.join(unknown)}; accepted are {accepted}"
            )
        if "route" not in options:
            return None
        route = options["route"]
        places = self.grid_map.places
        if (
            isinstance(route, str | bytes)
            or not isinstance(route, Sequence | np.ndarray)
            or len(route) != 2
            or not all(isinstance(p, str) for p in route)
        ):
            raise ConfigError(
                f"reset option 'route' must be a pair of place names (start, goal) such as "
                f"{tuple(sorted(places)[:2])!r}, got {route!r}"
            )
        missing = [p for p in route if p not in places]
        if missing:
            raise ConfigError(
                f"reset option 'route' {tuple(route)!r}: {', '.join(map(repr, missing))} is not "
                f"a place of the map; its places are {sorted(places)}"
            )
        return (route[0], route[1])

    def _start_pose(self, pose: Any) -> tuple[float, float, float]:
        """A ``start_pose`` option, checked: (x, y, theta) [m, m, rad] inside the map."""
        x, y, theta = as_pose(pose, "start_pose")
        if not all(math.isfinite(v) for v in (x, y, theta)):
            raise ConfigError(f"start_pose must be finite, got {pose!r}")
        if not self.grid_map.is_free(x, y):
            raise ConfigError(
                f"start_pose ({x}, {y}) is outside the map or on an obstacle; give a free "
                "position of the map's frame [m]"
            )
        return x, y, theta

    def scene(self, i: int) -> dict[str, Any]:
        """World ``i`` as drawn or recorded: what the observation does not hold."""
        if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < self.num_envs:
            raise ConfigError(f"world index must be an integer in [0, {self.num_envs}), got {i!r}")
        b = self.batch
        return {
            "robot_pose": b.robot_pose(i),
            "pedestrians": b.pedestrians(i),
            "path": b.path(i),
            "goal": b.goal(i),
            "waypoint": b.waypoint(i),
            "scan": b.scan(i),
            "scan_angles": b.scan_angles(),
        }

    def observe(self) -> dict[str, np.ndarray]:
        obs = self.batch.observe()
        if self.people_source != "none":
            obs["people"] = self.people.copy()
        if self.clearance_sectors:
            b = self.batch
            angle_min, angle_increment, _ = b.scan_angles()
            scans = np.stack([np.asarray(b.scan(i)) for i in range(self.num_envs)])
            obs["clearance"] = clearance.sector_clearance(
                scans, angle_min, angle_increment, self.robot_radius, self.clearance_sectors
            )
        return obs

    @property
    def observed_people(self) -> int | None:
        """``people_k`` when the observation holds people, else None."""
        return None if self.people_source == "none" else self.people_k

    def references(self) -> dict[str, np.ndarray]:
        return self.batch.references()


def _step_info(
    step: Mapping[str, np.ndarray], refs: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    info = {k: v for k, v in refs.items() if k != "robot_pose"}
    for k in (
        "r_collision",
        "r_social",
        "progress",
        "critical",
        "contact_wall",
        "contact_person",
        "waypoint_reached",
    ):
        info[k] = step[k]
    info["min_obstacle_distance"] = step["min_obstacle_distance"]
    info["is_success"] = step["terminated"]
    return info


def _reset_info(refs: Mapping[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    info = {k: v for k, v in refs.items() if k != "robot_pose"}
    info["critical"] = refs["min_obstacle_distance"] < 0.3
    info["r_collision"] = np.zeros(n, np.float32)
    info["r_social"] = np.zeros(n, np.float32)
    info["progress"] = np.zeros(n, np.float32)
    for k in ("contact_wall", "contact_person", "waypoint_reached", "is_success"):
        info[k] = np.zeros(n, bool)
    return info


class _Settings:
    """What both envs read from their engine instance (``self._core``): one definition."""

    _core: _Core

    @property
    def engine_config(self) -> dict[str, float]:
        """The engine overrides this env was built with (``nav_core.default_config()`` keys)."""
        return dict(self._core.config)

    @property
    def robot_radius(self) -> float:
        """[m] the robot's footprint radius."""
        return self._core.robot_radius

    @property
    def settings(self) -> dict[str, float]:
        """Every engine setting this env runs with, resolved: the defaults, the values derived
        from the overrides (``costmap.inscribed_radius`` follows ``robot.radius``, ...) and the
        overrides (``nav_core.default_config()`` keys)."""
        return dict(self._core.settings)

    @property
    def task_settings(self) -> dict[str, Any]:
        """Every task setting this env runs with, resolved (DWA's limits follow the robot
        unless given; ``nav_core.default_task_config()`` keys)."""
        return dict(self._core.task_settings)

    @property
    def control_period(self) -> float:
        """[s] time between two steps (the engine's ``timing.control_period``)."""
        return self._core.control_period


class HospitalNavEnv(_Settings, gym.Env):
    """One robot navigating the hospital. See the module docstring for spaces and info.

    Args:
        reward: "sparse" (paper's reward 2, used in Table I) or "dense" (reward 1).
        split: "train" or "test" routes ("all" for both).
        map: None/"hospital", "empty_room", a layout seed, a map_server YAML path, or a GridMap.
        n_pedestrians: people walking room to room.
        render_mode: None or "rgb_array".
        config: engine overrides ``{"robot.radius": 0.3, ...}`` (see `nav_core.default_config()`).
        task: task overrides (``{"task.max_steps": 400, "dwa.sim_time": 1.7, ...}``;
            the people tracker's ``tracking.*``).
        episodes: an :data:`EpisodeSource` drawing every episode (start, goal, scripted
            people; ``nav_core.scenarios``) instead of routes between places.
        people_source: "none" (default: no ``people`` key), "tracker" (tracked from the
            scan) or "ground_truth" (the simulator's people, an ablation).
        people_k: rows of the ``people`` observation.
        clearance_sectors: 0 (default: no ``clearance`` key) or the sectors of the
            ``clearance`` observation (``nav_core.clearance``).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        reward: str = "sparse",
        split: str = "train",
        map: MapSpec = None,
        n_pedestrians: int = 12,
        render_mode: str | None = None,
        config: Mapping[str, float] | None = None,
        task: Mapping[str, Any] | None = None,
        episodes: EpisodeSource | None = None,
        people_source: str = "none",
        people_k: int = 6,
        clearance_sectors: int = 0,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._core = _Core(
            1,
            reward,
            split,
            map,
            n_pedestrians,
            config,
            task,
            episodes,
            people_source,
            people_k,
            clearance_sectors=clearance_sectors,
        )
        size = self._core.observe()["costmap"].shape[1]
        low, high = self._core.action_low, self._core.action_high
        self.observation_space = _observation_space(
            size, low, high, self._core.observed_people, self._core.clearance_sectors
        )
        self.action_space = spaces.Box(low, high, dtype=np.float32)
        self.render_mode = render_mode
        self.reward_kind = reward
        self._background = None
        self._last_mode: str | None = None

    @property
    def grid_map(self) -> GridMap:
        return self._core.grid_map

    @property
    def route(self) -> Route:
        """(start, goal) place names of the current episode."""
        return self._core.episode_routes[0]

    def set_gatherings(self, gatherings: Mapping[str, Any] | None) -> None:
        """Conversations and queues at given spots from the next reset on, each with people of
        its own after the crowd: ``{"conversations": [{"centre": (x, y) or a place name,
        "size": 3, ...}], "queues": [{"head": ..., "length": 4, ...}]}`` (``nav_core.gatherings``
        has every key); None removes them. An :data:`EpisodeSource` whose episodes carry
        ``gatherings`` replaces them each episode. ConfigError naming the key."""
        self._core.set_gatherings([0], gatherings)

    def gatherings(self) -> dict[str, list[dict[str, Any]]]:
        """The gatherings set, in map coordinates, with what the world filled in."""
        return self._core.batch.gatherings(0)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            # The same generator a batched env gives world i for seed s + i.
            self._core.seed(0, seed)
        self._core.reset_worlds([0], options)
        self._last_mode = None
        return self._obs(), self._scalar_info(_reset_info(self._core.references(), 1))

    def step(self, action: Any):
        a = _check_actions(action, None, self._core.action_low, self._core.action_high)
        step = self._core.step(a[None, :])
        info = self._scalar_info(_step_info(step, self._core.references()))
        return (
            self._obs(),
            float(step["reward"][0]),
            bool(step["terminated"][0]),
            bool(step["truncated"][0]),
            info,
        )

    def _obs(self) -> dict[str, np.ndarray]:
        return {k: v[0] for k, v in self._core.observe().items()}

    @staticmethod
    def _scalar_info(info: Mapping[str, np.ndarray]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in info.items():
            x = v[0]
            out[k] = x.copy() if isinstance(x, np.ndarray) else x.item()
        return out

    def scene(self) -> dict[str, Any]:
        """What the observation does not hold, for drawing and recording: ``robot_pose``
        (x, y, theta), ``pedestrians`` (P, 4) rows (x, y, vx, vy), ``path`` (N, 2), ``goal``,
        ``waypoint`` (world frame), ``scan`` and ``scan_angles``."""
        return self._core.scene(0)

    @property
    def global_path(self) -> np.ndarray:
        """The global path being followed, (N, 2) [m] in the map frame (re-planned when the
        robot is pushed off it)."""
        return self._core.batch.path(0)

    @property
    def robot_pose(self) -> tuple[float, float, float]:
        """(x, y, theta) [m, m, rad] of the robot now."""
        return self._core.batch.robot_pose(0)

    def scan(self) -> np.ndarray:
        """The lidar ranges of the current state [m] (``inf``: no return), with
        :attr:`scan_angles`."""
        return self._core.batch.scan(0)

    def people_seen(self) -> np.ndarray:
        """The people the expert's layers (a planner that reads people, the people cost) and
        ``info["people"]`` are built from now: the simulator's people the lidar sees, rows
        (x, y, vx, vy, radius) in the map frame [m, m/s, m]. ``ControlStep.step(people=...)``
        fed these decides as this env's task does."""
        return self._core.batch.people_seen(0)

    def command_clearance(self, action: npt.ArrayLike, horizon: float) -> float:
        """Footprint clearance [m] to the nearest return of the current scan while following
        ``action`` (v, w) for ``horizon`` s (``inf``: nothing seen); the action-aware
        supervisor's input (:class:`nav_core.supervisor.SupervisedPolicy`)."""
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (2,):
            raise ConfigError(f"action must have shape (2,) (v, w), got {a.shape}")
        return float(self._core.batch.command_clearance(a.reshape(1, 2), float(horizon))[0])

    @property
    def scan_angles(self) -> tuple[float, float, float]:
        """(angle_min, angle_increment, range_max) of the lidar [rad, rad, m]."""
        return self._core.batch.scan_angles()

    def set_mode(self, mode: str | None) -> None:
        """Tells the renderer which controller acted (policy / safe / backoff)."""
        self._last_mode = mode

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from nav_core.render import draw_scene, map_image

        if self._background is None:
            self._background = map_image(self._core.grid_map)
        b = self._core.batch
        return draw_scene(
            self._core.grid_map,
            robot_pose=b.robot_pose(0),
            robot_radius=self._core.robot_radius,
            pedestrians=b.pedestrians(0),
            path=b.path(0),
            goal=b.goal(0),
            waypoint=b.waypoint(0),
            scan=b.scan(0),
            scan_angles=b.scan_angles(),
            costmap=self._core.observe()["costmap"][0],
            mode=self._last_mode,
            background=self._background,
        )


def _world_index(i: Any, n: int) -> int:
    if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= int(i) < n:
        raise ConfigError(f"world index must be an integer in [0, {n}), got {i!r}")
    return int(i)


class HospitalNavVectorEnv(_Settings, VectorEnv):
    """N hospital worlds stepped together inside Rust (all cores, GIL released).

    Autoreset mode SAME_STEP: when an episode ends the returned observation is already the
    next episode's first one; ``info["final_obs"]`` (dict of arrays, valid where
    ``info["_final_obs"]``) and ``info["final_info"]`` hold the last step's. With seeds
    ``s, s+1, ...`` world i behaves exactly like a single env reset with seed ``s+i``.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "autoreset_mode": AutoresetMode.SAME_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        num_envs: int,
        reward: str = "sparse",
        split: str = "train",
        map: MapSpec = None,
        n_pedestrians: int = 12,
        config: Mapping[str, float] | None = None,
        task: Mapping[str, Any] | None = None,
        episodes: EpisodeSource | None = None,
        people_source: str = "none",
        people_k: int = 6,
        randomize: Mapping[str, Any] | None = None,
        clearance_sectors: int = 0,
    ) -> None:
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ConfigError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self._core = _Core(
            int(num_envs),
            reward,
            split,
            map,
            n_pedestrians,
            config,
            task,
            episodes,
            people_source,
            people_k,
            randomize,
            clearance_sectors,
        )
        self.num_envs = int(num_envs)
        size = self._core.observe()["costmap"].shape[1]
        low, high = self._core.action_low, self._core.action_high
        self.single_observation_space = _observation_space(
            size, low, high, self._core.observed_people, self._core.clearance_sectors
        )
        self.single_action_space = spaces.Box(low, high, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.reward_kind = reward
        self._needs_reset = True

    def scene(self, i: int) -> dict[str, Any]:
        """World ``i``'s state beyond the observation (see :meth:`HospitalNavEnv.scene`)."""
        return self._core.scene(i)

    def command_clearance(self, actions: npt.ArrayLike, horizon: float) -> np.ndarray:
        """(N,) footprint clearance [m] to the nearest return of each world's current scan while
        following its row of ``actions`` (N, 2) for ``horizon`` s (``inf``: nothing seen)."""
        a = np.ascontiguousarray(actions, dtype=np.float32)
        return np.asarray(self._core.batch.command_clearance(a, float(horizon)))

    def robot_poses(self) -> np.ndarray:
        """(N, 3) float32 (x, y, theta) of every robot [m, m, rad] (cheaper than scenes)."""
        return np.asarray(self._core.references()["robot_pose"])

    def pedestrians(self, i: int) -> np.ndarray:
        """World ``i``'s people, rows (x, y, vx, vy) [m, m/s] (cheaper than a scene)."""
        return self._core.batch.pedestrians(i)

    def pedestrian_radii(self, i: int) -> np.ndarray:
        """World ``i``'s people's body radii [m] (``crowd.radius`` unless a kind sets one)."""
        return self._core.batch.pedestrian_radii(i)

    def people_seen(self, i: int) -> np.ndarray:
        """World ``i``'s people its expert's layers and ``info["people"]`` are built from
        (:meth:`HospitalNavEnv.people_seen`), rows (x, y, vx, vy, radius), map frame."""
        return self._core.batch.people_seen(i)

    def goal(self, i: int) -> tuple[float, float]:
        """World ``i``'s goal (x, y) [m]."""
        return self._core.batch.goal(i)

    def scripts(self, i: int) -> list[dict[str, Any]]:
        """World ``i``'s scripted people (pedestrians ``0..len``) as its episode source set
        them (:class:`EpisodeSpec`), ``[]`` without one."""
        return self._core.batch.scripts(i)

    def set_gatherings(
        self, gatherings: Mapping[str, Any] | None, worlds: Sequence[int] | None = None
    ) -> None:
        """Conversations and queues at given spots in ``worlds`` (all by default) from their
        next reset on (see :meth:`HospitalNavEnv.set_gatherings`)."""
        indices = range(self.num_envs) if worlds is None else worlds
        self._core.set_gatherings([_world_index(i, self.num_envs) for i in indices], gatherings)

    def gatherings(self, i: int) -> dict[str, list[dict[str, Any]]]:
        """World ``i``'s gatherings, in map coordinates, with what the world filled in."""
        return self._core.batch.gatherings(i)

    @property
    def grid_map(self) -> GridMap:
        return self._core.grid_map

    def reset(
        self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None
    ):
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"got {len(seeds)} seeds for {self.num_envs} envs")
        for i, s in enumerate(seeds):
            if s is not None or self._needs_reset:
                self._core.seed(i, s)
        self._core.reset_worlds(range(self.num_envs), options)
        self._needs_reset = False
        return self._core.observe(), _reset_info(self._core.references(), self.num_envs)

    def step(self, actions: Any):
        if self._needs_reset:
            raise ConfigError("call reset() before step()")
        a = _check_actions(actions, self.num_envs, self._core.action_low, self._core.action_high)
        step = self._core.step(a)
        terminated, truncated = step["terminated"], step["truncated"]
        info = _step_info(step, self._core.references())
        done = np.flatnonzero(terminated | truncated)
        if done.size:
            info["final_obs"] = self._core.observe()
            info["final_info"] = {k: v.copy() for k, v in info.items()}
            info["_final_obs"] = terminated | truncated
            info["_final_info"] = terminated | truncated
            self._core.reset_worlds(done.tolist())
            fresh = _reset_info(self._core.references(), self.num_envs)
            for k in fresh:
                info[k] = np.where(
                    (terminated | truncated).reshape((-1,) + (1,) * (np.ndim(fresh[k]) - 1)),
                    fresh[k],
                    info[k],
                )
        return self._core.observe(), step["reward"], terminated, truncated, info

    def episode_routes(self) -> list[Route]:
        """(start, goal) place names of each world's current episode."""
        return list(self._core.episode_routes)


def make_vector_env(
    num_envs: int,
    *,
    reward: str = "sparse",
    split: str = "train",
    map: MapSpec = None,
    n_pedestrians: int = 12,
    seed: int | None = None,
    config: Mapping[str, float] | None = None,
    task: Mapping[str, Any] | None = None,
    episodes: EpisodeSource | None = None,
    people_source: str = "none",
    people_k: int = 6,
    randomize: Mapping[str, Any] | None = None,
    clearance_sectors: int = 0,
) -> HospitalNavVectorEnv:
    """The batched env, already reset with `seed` (when given); ``episodes``: an
    :data:`EpisodeSource` drawing every episode (``nav_core.scenarios``); ``people_source``
    and ``people_k``: the ``people`` observation (:class:`HospitalNavEnv`); ``randomize``:
    per-episode perturbation ranges (``nav_core.perturbations``, docs/robustness.md);
    ``clearance_sectors``: the ``clearance`` observation (``nav_core.clearance``)."""
    env = HospitalNavVectorEnv(
        num_envs,
        reward,
        split,
        map,
        n_pedestrians,
        config,
        task,
        episodes,
        people_source=people_source,
        people_k=people_k,
        randomize=randomize,
        clearance_sectors=clearance_sectors,
    )
    if seed is not None:
        env.reset(seed=seed)
    return env


def _make_vec(num_envs: int = 1, **kwargs: Any) -> HospitalNavVectorEnv:
    kwargs.pop("render_mode", None)
    return HospitalNavVectorEnv(num_envs, **kwargs)
