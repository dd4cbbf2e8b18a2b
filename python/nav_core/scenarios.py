"""Social-navigation scenarios: a map, the robot's start and goal, scripted people, a crowd.

A :class:`Scenario` is one situation of a benchmark (a person walking toward the robot down a
corridor, a bed pushed along one, people leaving a room...), written as a YAML file::

    name: frontal_approach
    title: Frontal approach
    description: A person walks toward the robot down the middle of a corridor.
    map: {draw: corridor, length: 14, width: 2.4}
    robot: {start: [1.0, 1.2], heading: 0, goal: [13.0, 1.2],
            jitter: {start: [0.3, 0.3], heading: 10, goal: [0.3, 0.3]}}
    people:
      - {start: [13.0, 1.2], waypoints: [[1.0, 1.2]], speed: 1.2,
         jitter: {start: [0.3, 0.3], speed: 0.15, delay: 0.5}}
    crowd: 0
    time_limit: 40
    success: {no_person_contact: false}

Fields (docs/benchmark.md has the full reference):

- ``map``: a built-in (``hospital``, ``empty_room``), ``layout:<seed>``, a map_server YAML path
  (relative to the scenario file), or a map drawn here: ``{draw: <kind>, ...}`` with kind
  ``corridor``, ``doorway``, ``t_intersection``, ``x_intersection``, ``blind_corner``,
  ``room_with_door``, ``elevator_lobby``, ``room`` or ``rects`` (see :data:`DRAWN_MAPS`); any
  drawn map takes ``obstacles: [[x0, y0, x1, y1], ...]`` (furniture, a counter).
- ``robot``: ``start`` (x, y) [m], ``heading`` [deg], ``goal`` (x, y) [m] and ``jitter``
  (uniform half-ranges: ``start``/``goal`` (dx, dy) [m], ``heading`` [deg]).
- ``people``: scripted people, each ``start``, ``waypoints`` ((x, y) or (x, y, wait [s])),
  ``speed`` [m/s], ``delay`` [s] before walking, ``behaviour`` (``walk``, ``stand``,
  ``wander``, ``ignore_robot``), ``end`` (``stop``, ``wander``, ``loop``), ``group`` (people
  of one group do not repel each other and share one jitter draw), ``reaction`` to the robot
  (:data:`REACTIONS`; ``behaviour: ignore_robot`` is ``impassive``), ``kind`` (:data:`KINDS`:
  the body's radius and mass; the speed stays ``speed``) and ``jitter`` (``start`` (dx, dy)
  [m], ``speed`` [m/s], ``delay`` [s]).
- ``crowd``: unscripted people walking between random free points (and the map's places).
- ``world``: engine settings of this scenario's worlds, ``{KEY: VALUE}`` over any world key
  of ``nav_core.settings_schema()`` and ``crowd.model`` (walking groups ``crowd.groups.*``,
  conversations ``crowd.conversations.*``, queues ``crowd.queues.*``, reactions
  ``crowd.reaction.*``, kinds ``crowd.kind.*``, the headway rule ``crowd.headway.*``, the
  perturbations ``actuation.*``, ``odometry.*``, ``lidar.*``, ``timing.*``...), checked by the
  engine when the file is read; every algorithm of a benchmark runs under them.
- ``gatherings``: conversations and queues at given spots, each with people of its own
  (after the crowd, placed at every reset): ``{conversations: [{centre, size, radius,
  duration}], queues: [{head, length, direction, spacing, service_time}]}``, ``centre`` and
  ``head`` as (x, y) [m] or a place of the map (:mod:`nav_core.gatherings`); checked when the
  file is read (keys and numbers by the engine, then every member's spot against the map and
  the robot's start and goal).
- ``time_limit`` [s]; ``success``: the goal reached within it, plus optionally
  ``no_person_contact``, ``no_wall_contact``, and ``stay_near: {person, distance, share}``
  (the robot within ``distance`` [m] of that person for at least ``share`` of the steps).
- ``approximation``: what the scenario stands in for with the engine's behaviours (said in
  the docs), ``source``: where the scenario comes from.

Episodes are deterministic given a seed: :meth:`Scenario.sample` draws every jitter from the
generator it is given, and :meth:`Scenario.episode_source` is what the env draws each world's
episodes with (:data:`nav_core.env.EpisodeSource`). Suites ship as YAML folders under
``nav_core/data/scenarios/`` (:func:`load_suite`).
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from nav_core import _core
from nav_core.env import EpisodeSource, EpisodeSpec
from nav_core.errors import ConfigError
from nav_core.gatherings import check_gatherings, resolve_gatherings
from nav_core.layouts import WALL, Canvas, Rect
from nav_core.map_spec import resolve_map
from nav_core.maps import GridMap
from nav_core.recording import Episode

__all__ = [
    "BEHAVIOURS",
    "CLEARANCE",
    "DRAWN_MAPS",
    "ENDS",
    "KINDS",
    "REACTIONS",
    "SUITES",
    "Person",
    "RobotTask",
    "Scenario",
    "ScenarioError",
    "Success",
    "draw_map",
    "load_scenario",
    "load_suite",
    "save_scenario",
    "suite_names",
]

BEHAVIOURS = ("walk", "stand", "wander", "ignore_robot")
"""What a scripted person does: walk its waypoints (reacting to the robot), stand at its start
(a person waiting; it steps back to its spot when pushed), wander like the crowd from its
start, or walk its waypoints without reacting to the robot (someone who does not see it)."""
REACTIONS = ("regular", "impassive", "surprised", "curious", "scared", "threatening")
"""How a scripted person reacts to the robot (the engine's reactions, docs/crowd.md "Reactions
to the robot"; their distances and times are the world's ``crowd.reaction.*`` settings)."""
KINDS = ("adult", "patient", "staff", "trolley")
"""What kind of person: its body radius and mass (``crowd.kind.*``; docs/crowd.md "Kinds of
people")."""
ENDS = ("stop", "wander", "loop")
"""What a walking person does after its last waypoint."""
SUITES = ("francis2023", "hospital")
"""The suites shipped in ``nav_core/data/scenarios/``."""
CLEARANCE = 0.15
"""[m] free space every start, goal and waypoint needs around it (the engine refuses a robot
or person closer than half its radius, 0.125 m, to an obstacle)."""


class ScenarioError(ConfigError):
    """A scenario file or value is malformed; the message names the scenario and the field."""


# ---------------------------------------------------------------------------- value checks
def _fail(where: str, path: str, expected: str, got: Any) -> ScenarioError:
    return ScenarioError(f"{where}: {path}: expected {expected}, got {got!r}")


def _number(where: str, path: str, v: Any, lo: float = -math.inf, hi: float = math.inf) -> float:
    ok = isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(float(v))
    if not ok or not lo <= float(v) <= hi:
        if lo > -math.inf and hi < math.inf:
            rng = f"a number in [{lo:g}, {hi:g}]"
        elif lo > -math.inf:
            rng = f"a number >= {lo:g}"
        else:
            rng = "a finite number"
        raise _fail(where, path, rng, v)
    return float(v)


def _int(where: str, path: str, v: Any, lo: int = 0) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or int(v) < lo:
        raise _fail(where, path, f"an integer >= {lo}", v)
    return int(v)


def _bool(where: str, path: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise _fail(where, path, "true or false", v)
    return v


def _str(where: str, path: str, v: Any) -> str:
    if not isinstance(v, str):
        raise _fail(where, path, "a string", v)
    return v


def _vec(where: str, path: str, v: Any, n: int = 2, lo: float = -math.inf) -> tuple[float, ...]:
    if isinstance(v, str | bytes) or not isinstance(v, Sequence) or len(v) != n:
        what = "(x, y) [m]" if n == 2 else f"a list of {n} numbers"
        raise _fail(where, path, what, v)
    return tuple(_number(where, f"{path}[{k}]", x, lo) for k, x in enumerate(v))


def _mapping(where: str, path: str, v: Any, keys: Sequence[str]) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise _fail(where, path, f"a mapping with keys {', '.join(keys)}", v)
    unknown = [k for k in v if k not in keys]
    if unknown:
        raise ScenarioError(
            f"{where}: {path}.{unknown[0]}: unknown key; expected one of {', '.join(keys)}"
        )
    return v


def _choice(where: str, path: str, v: Any, options: Sequence[str]) -> str:
    if v not in options:
        raise _fail(where, path, "one of " + ", ".join(options), v)
    return str(v)


# ---------------------------------------------------------------------------- drawn maps
DRAWN_MAPS: dict[str, dict[str, float]] = {
    "corridor": {"length": 14.0, "width": 2.4},
    "doorway": {"length": 12.0, "width": 4.0, "door": 0.9},
    "t_intersection": {"arm": 7.0, "width": 2.4},
    "x_intersection": {"arm": 7.0, "width": 2.4},
    "blind_corner": {"arm": 7.0, "width": 2.0},
    "room_with_door": {
        "length": 12.0,
        "width": 2.4,
        "room_width": 4.0,
        "room_depth": 4.0,
        "door": 1.0,
    },
    "elevator_lobby": {
        "length": 8.0,
        "depth": 5.0,
        "cab_width": 1.8,
        "cab_depth": 1.6,
        "door": 1.1,
    },
    "room": {"length": 10.0, "width": 8.0},
    "rects": {},
}
"""Map kinds a scenario can draw and their parameters' defaults [m]. Frames (free space):

- ``corridor``: x in [0, length], y in [0, width].
- ``doorway``: a room x in [0, length], y in [0, width] cut in two at x = length / 2 by a
  0.2 m wall with a ``door`` wide opening centred at y = width / 2.
- ``t_intersection``: a corridor along x (x in [-arm - width/2, arm + width/2], y in
  [-width/2, width/2]) and a stem down to y = -arm - width/2; ``x_intersection`` has a stem up
  to y = arm + width/2 too. The crossing is centred on (0, 0).
- ``blind_corner``: an L of two ``width`` corridors meeting at (0, 0): one from x = -arm, one up
  to y = arm; the inside corner is solid, so neither leg sees into the other.
- ``room_with_door``: a corridor (x in [0, length], y in [0, width]) and a room above it
  (``room_width`` x ``room_depth``, centred on x = length / 2, from y = width + 0.2) joined by a
  ``door`` in the wall between.
- ``elevator_lobby``: a lobby (x in [0, length], y in [0, depth]) with an elevator cab
  (``cab_width`` x ``cab_depth``) above its middle, joined by a ``door``.
- ``room``: an open room x in [0, length], y in [0, width] (a lobby).
- ``rects``: ``free: [[x0, y0, x1, y1], ...]`` carved out of solid.

Every kind takes ``obstacles: [[x0, y0, x1, y1], ...]`` filled after carving (furniture),
and ``resolution`` [m/cell] (0.05)."""


def _drawn_rects(kind: str, p: Mapping[str, float]) -> list[tuple[float, float, float, float]]:
    """The free rectangles of a drawn map kind (world frame, metres)."""
    t = WALL
    if kind == "corridor":
        return [(0.0, 0.0, p["length"], p["width"])]
    if kind == "room":
        return [(0.0, 0.0, p["length"], p["width"])]
    if kind == "doorway":
        length, width, door = p["length"], p["width"], p["door"]
        mid = length / 2
        return [
            (0.0, 0.0, mid - t / 2, width),
            (mid + t / 2, 0.0, length, width),
            (mid - t / 2, width / 2 - door / 2, mid + t / 2, width / 2 + door / 2),
        ]
    if kind in ("t_intersection", "x_intersection"):
        a, w = p["arm"], p["width"]
        h = w / 2
        rects = [(-a - h, -h, a + h, h), (-h, -a - h, h, h)]
        if kind == "x_intersection":
            rects.append((-h, -h, h, a + h))
        return rects
    if kind == "blind_corner":
        a, w = p["arm"], p["width"]
        h = w / 2
        return [(-a, -h, h, h), (-h, -h, h, a)]
    if kind == "room_with_door":
        length, width = p["length"], p["width"]
        rw, rd, door = p["room_width"], p["room_depth"], p["door"]
        c = length / 2
        return [
            (0.0, 0.0, length, width),
            (c - rw / 2, width + t, c + rw / 2, width + t + rd),
            (c - door / 2, width, c + door / 2, width + t),
        ]
    if kind == "elevator_lobby":
        length, depth = p["length"], p["depth"]
        cw, cd, door = p["cab_width"], p["cab_depth"], p["door"]
        c = length / 2
        return [
            (0.0, 0.0, length, depth),
            (c - cw / 2, depth + t, c + cw / 2, depth + t + cd),
            (c - door / 2, depth, c + door / 2, depth + t),
        ]
    raise AssertionError(kind)


def draw_map(spec: Mapping[str, Any], where: str = "map") -> GridMap:
    """The GridMap of a drawn-map spec ``{draw: kind, <parameters>, obstacles: [...]}``
    (:data:`DRAWN_MAPS`), walled all round 0.2 m thick; errors name ``where`` and the field."""
    kind = _choice(where, "map.draw", spec.get("draw"), list(DRAWN_MAPS))
    defaults = DRAWN_MAPS[kind]
    keys = ["draw", *defaults, "obstacles", "resolution", *(["free"] if kind == "rects" else [])]
    _mapping(where, "map", spec, keys)
    params = {
        k: _number(where, f"map.{k}", spec.get(k, d), 0.3, 200.0) for k, d in defaults.items()
    }
    res = _number(where, "map.resolution", spec.get("resolution", 0.05), 0.01, 0.5)

    def rect_list(key: str) -> list[tuple[float, float, float, float]]:
        raw = spec.get(key, [])
        if not isinstance(raw, Sequence) or isinstance(raw, str):
            raise _fail(where, f"map.{key}", "a list of [x0, y0, x1, y1]", raw)
        out = []
        for k, r in enumerate(raw):
            x0, y0, x1, y1 = _vec(where, f"map.{key}[{k}]", r, 4)
            if not (x1 > x0 and y1 > y0):
                raise _fail(where, f"map.{key}[{k}]", "[x0, y0, x1, y1] with x1 > x0, y1 > y0", r)
            out.append((x0, y0, x1, y1))
        return out

    free = rect_list("free") if kind == "rects" else _drawn_rects(kind, params)
    if not free:
        raise _fail(where, "map.free", "at least one rectangle", spec.get("free"))
    obstacles = rect_list("obstacles")
    # A canvas on the free space's bounding box plus the walls; the map's origin puts the
    # scenario's coordinates where they were drawn.
    t = math.ceil(WALL / res - 1e-9) * res
    x_lo = math.floor(min(r[0] for r in free) / res) * res - t
    y_lo = math.floor(min(r[1] for r in free) / res) * res - t
    x_hi = max(r[2] for r in free) + t
    y_hi = max(r[3] for r in free) + t
    canvas = Canvas(x_hi - x_lo, y_hi - y_lo, res)
    for x0, y0, x1, y1 in free:
        canvas.carve(Rect(x0 - x_lo, y0 - y_lo, x1 - x_lo, y1 - y_lo))
    for x0, y0, x1, y1 in obstacles:
        canvas.fill(Rect(x0 - x_lo, y0 - y_lo, x1 - x_lo, y1 - y_lo))
    grid = canvas.to_map({})
    return GridMap(
        occupancy=grid.occupancy,
        resolution=res,
        origin=(round(x_lo, 6), round(y_lo, 6), 0.0),
        places={},
    )


# ---------------------------------------------------------------------------- the dataclasses
@dataclass(frozen=True)
class RobotTask:
    """Where the robot starts and goes, with the jitter of each episode."""

    start: tuple[float, float]
    goal: tuple[float, float]
    heading: float = 0.0
    """Start heading [deg]."""
    start_jitter: tuple[float, float] = (0.0, 0.0)
    """Uniform half-ranges (dx, dy) [m] of the start."""
    heading_jitter: float = 0.0
    """Uniform half-range of the heading [deg]."""
    goal_jitter: tuple[float, float] = (0.0, 0.0)
    """Uniform half-ranges (dx, dy) [m] of the goal."""


@dataclass(frozen=True)
class Person:
    """One scripted person."""

    start: tuple[float, float]
    waypoints: tuple[tuple[float, float, float], ...] = ()
    """(x, y, wait [s]) in order."""
    speed: float = 1.2
    """Desired speed [m/s] (a standing person's shuffle back to its spot is a third of it)."""
    delay: float = 0.0
    """Seconds standing at ``start`` before walking [s]."""
    behaviour: str = "walk"
    end: str = "stop"
    group: int = 0
    """People with the same group > 0 do not repel each other and share one jitter draw."""
    reaction: str = "regular"
    """Reaction to the robot (:data:`REACTIONS`)."""
    kind: str = "adult"
    """Kind of person (:data:`KINDS`): radius and mass."""
    start_jitter: tuple[float, float] = (0.0, 0.0)
    """Uniform half-ranges (dx, dy) [m], applied to the start and every waypoint alike."""
    speed_jitter: float = 0.0
    delay_jitter: float = 0.0
    """Uniform half-range of the delay [s] (clipped at 0)."""


@dataclass(frozen=True)
class Success:
    """What counts as a successful episode besides reaching the goal within the time limit."""

    no_person_contact: bool = False
    no_wall_contact: bool = False
    stay_near_person: int | None = None
    """Index of the person the robot must keep near (follow, accompany), or None."""
    stay_near_distance: float = 3.0
    """[m] centre to centre."""
    stay_near_share: float = 0.8
    """Share of the steps (after the person's delay) within ``stay_near_distance``."""


@dataclass(frozen=True)
class Scenario:
    """One benchmark situation (see the module docstring for the YAML form)."""

    name: str
    map: str | Mapping[str, Any]
    """A map spec string (``hospital``, ``layout:<seed>``, a YAML path) or a drawn map."""
    robot: RobotTask
    people: tuple[Person, ...] = ()
    crowd: int = 0
    """Unscripted people walking between random places."""
    time_limit: float = 40.0
    """[s]; the episode is truncated after it."""
    success: Success = Success()
    title: str = ""
    description: str = ""
    approximation: str = ""
    """What the engine lacks for this scenario and what stands in for it."""
    source: str = ""
    episodes: int = 20
    """Episodes per algorithm unless the command says otherwise."""
    world: Mapping[str, float | str] = field(default_factory=dict, hash=False)
    """Engine settings of the scenario's worlds (``{dotted.key: value}``; the ``world:``
    section, checked by the engine): the env's ``config``."""
    gatherings: Mapping[str, Any] = field(default_factory=dict, hash=False)
    """Conversations and queues at given spots (the ``gatherings:`` section as written, place
    names kept; :mod:`nav_core.gatherings`); empty: none."""
    source_file: str = field(default="", compare=False)
    """Where the scenario was read from (named in the errors of :meth:`check_map`)."""
    base_dir: Path | None = field(default=None, compare=False)
    """Folder a relative map path is read from (the scenario file's)."""

    # ------------------------------------------------------------------ maps
    def grid_map(self) -> GridMap:
        """The scenario's map (drawn, built in, generated or read from its YAML file)."""
        if isinstance(self.map, Mapping):
            return draw_map(self.map, f"scenario {self.name!r}")
        spec: str | Path = self.map
        if self.map not in ("hospital", "empty_room") and not self.map.startswith("layout:"):
            p = Path(self.map)
            if not p.is_absolute() and self.base_dir is not None:
                p = self.base_dir / p
            spec = p
        return resolve_map(spec)

    @property
    def max_steps(self) -> int:
        """Steps of the time limit at the control period (0.1 s unless ``world:`` sets
        ``timing.control_period``)."""
        period = float(self.world.get("timing.control_period", 0.1))
        return max(1, math.ceil(self.time_limit / period - 1e-9))

    # ------------------------------------------------------------------ episodes
    def sample(self, rng: np.random.Generator) -> EpisodeSpec:
        """One episode: every jitter drawn from ``rng`` in a fixed order (robot start, heading,
        goal, then each person, a group's jitter once, at its first member)."""
        r = self.robot

        def jitter(half: Sequence[float]) -> np.ndarray:
            return np.array([rng.uniform(-h, h) if h > 0 else 0.0 for h in half])

        start = np.asarray(r.start) + jitter(r.start_jitter)
        heading = math.radians(r.heading) + (
            math.radians(rng.uniform(-r.heading_jitter, r.heading_jitter))
            if r.heading_jitter > 0
            else 0.0
        )
        goal = np.asarray(r.goal) + jitter(r.goal_jitter)
        group_shift: dict[int, np.ndarray] = {}
        people = []
        for p in self.people:
            if p.group > 0 and p.group in group_shift:
                shift = group_shift[p.group]
            else:
                shift = jitter(p.start_jitter)
                if p.group > 0:
                    group_shift[p.group] = shift
            speed = p.speed + (
                rng.uniform(-p.speed_jitter, p.speed_jitter) if p.speed_jitter else 0
            )
            delay = p.delay + (
                rng.uniform(-p.delay_jitter, p.delay_jitter) if p.delay_jitter else 0
            )
            people.append(_script(p, shift, max(0.0, speed), max(0.0, delay)))
        return EpisodeSpec(
            start_pose=(float(start[0]), float(start[1]), float(heading)),
            goal=(float(goal[0]), float(goal[1])),
            people=tuple(people),
            route=(self.name, "goal"),
            gatherings=self.placed_gatherings if self.gatherings else None,
        )

    @functools.cached_property
    def placed_gatherings(self) -> dict[str, list[dict[str, Any]]]:
        """The ``gatherings:`` section with place names turned into the map's coordinates
        (what each episode's :class:`EpisodeSpec` carries)."""
        names = any(
            isinstance(item.get(key), str)
            for group, key in (("conversations", "centre"), ("queues", "head"))
            for item in self.gatherings.get(group) or []
        )
        return resolve_gatherings(self.gatherings, self.grid_map() if names else None)

    def episode_source(self) -> EpisodeSource:
        """The env's episode source: each world's episodes drawn by :meth:`sample`."""

        def source(world: int, rng: np.random.Generator) -> EpisodeSpec:
            return self.sample(rng)

        return source

    def judge(self, episode: Episode) -> dict[str, Any]:
        """Whether a recorded episode of this scenario succeeded, and why not: ``success``,
        ``goal_reached`` (the env's: at the goal within the time limit), ``failures`` (the
        unmet conditions, in words) and ``stay_near_share`` (NaN without that condition).

        ``stay_near`` counts the steps from the person's start delay on (the episode's scripts
        in ``meta.extra["people"]``; 0 without them), robot centre to person centre."""
        s = self.success
        goal = bool(episode.meta.success)
        failures = [] if goal else ["goal not reached within the time limit"]
        if s.no_person_contact and bool(episode.contact_person.any()):
            failures.append("touched a person")
        if s.no_wall_contact and bool(episode.contact_wall.any()):
            failures.append("touched a wall")
        share = math.nan
        k = s.stay_near_person
        if k is not None:
            people = episode.meta.extra.get("people") or []
            delay = float(people[k]["delay"]) if k < len(people) else 0.0
            if episode.pedestrians.shape[1] > k:
                d = np.hypot(*(episode.pedestrians[:, k, :2] - episode.pose[:, :2]).T)
                valid = (episode.t >= delay - 1e-9) & np.isfinite(d)
                share = float(np.mean(d[valid] <= s.stay_near_distance)) if valid.any() else 0.0
            else:
                share = 0.0
            if share < s.stay_near_share:
                failures.append(
                    f"within {s.stay_near_distance:g} m of person {k} for {100 * share:.0f} % "
                    f"of the time (< {100 * s.stay_near_share:.0f} %)"
                )
        return {
            "success": not failures,
            "goal_reached": goal,
            "failures": failures,
            "stay_near_share": share,
        }

    def env_settings(self) -> dict[str, Any]:
        """``make_vector_env`` keyword arguments for this scenario: the map, the crowd, the
        engine settings (``world``), the time limit and the episode source."""
        return {
            "map": self.grid_map(),
            "n_pedestrians": self.crowd,
            "config": dict(self.world),
            "task": {"task.max_steps": self.max_steps},
            "episodes": self.episode_source(),
        }

    # ------------------------------------------------------------------ YAML
    def to_dict(self) -> dict[str, Any]:
        """The YAML form (defaults left out), what :meth:`from_dict` reads back."""
        r = self.robot
        robot: dict[str, Any] = {"start": list(r.start), "heading": r.heading, "goal": list(r.goal)}
        jit: dict[str, Any] = {}
        if any(r.start_jitter):
            jit["start"] = list(r.start_jitter)
        if r.heading_jitter:
            jit["heading"] = r.heading_jitter
        if any(r.goal_jitter):
            jit["goal"] = list(r.goal_jitter)
        if jit:
            robot["jitter"] = jit
        out: dict[str, Any] = {"name": self.name}
        for key in ("title", "description", "source", "approximation"):
            if getattr(self, key):
                out[key] = getattr(self, key)
        out["map"] = self.map if isinstance(self.map, str) else _plain(self.map)
        out["robot"] = robot
        if self.people:
            out["people"] = [_person_dict(p) for p in self.people]
        out["crowd"] = self.crowd
        if self.world:
            out["world"] = dict(self.world)
        if self.gatherings:
            out["gatherings"] = _plain(self.gatherings)
        out["time_limit"] = self.time_limit
        out["episodes"] = self.episodes
        s = self.success
        succ: dict[str, Any] = {}
        if s.no_person_contact:
            succ["no_person_contact"] = True
        if s.no_wall_contact:
            succ["no_wall_contact"] = True
        if s.stay_near_person is not None:
            succ["stay_near"] = {
                "person": s.stay_near_person,
                "distance": s.stay_near_distance,
                "share": s.stay_near_share,
            }
        if succ:
            out["success"] = succ
        return out

    @classmethod
    def from_dict(
        cls, data: Any, source: str = "scenario", base_dir: Path | None = None
    ) -> Scenario:
        """A checked scenario from its YAML form; a :class:`ScenarioError` naming the scenario
        and the field (``scenario 'x': people[1].speed: expected a number >= 0, got 'fast'``)."""
        if not isinstance(data, Mapping):
            raise ScenarioError(f"{source}: expected a mapping of scenario fields, got {data!r}")
        name = data.get("name")
        if not isinstance(name, str) or not name.strip():
            raise ScenarioError(f"{source}: name: expected a non-empty string, got {name!r}")
        where = f"scenario {name!r}"
        keys = [
            "name", "title", "description", "source", "approximation", "map", "robot",
            "people", "crowd", "world", "gatherings", "time_limit", "success", "episodes",
        ]  # fmt: skip
        _mapping(where, "scenario", data, keys)
        for key in ("title", "description", "source", "approximation"):
            if key in data:
                _str(where, key, data[key])
        if "map" not in data:
            raise ScenarioError(f"{where}: map: missing; expected a map spec or {{draw: kind}}")
        m = data["map"]
        if isinstance(m, Mapping):
            if "draw" not in m:
                raise _fail(where, "map.draw", "one of " + ", ".join(DRAWN_MAPS), None)
            map_spec: str | Mapping[str, Any] = _plain(m)
        elif isinstance(m, str) and m:
            map_spec = m
        else:
            raise _fail(where, "map", "a map spec string or {draw: kind, ...}", m)
        if "robot" not in data:
            raise ScenarioError(f"{where}: robot: missing; expected {{start, goal}}")
        robot = _robot(where, data["robot"])
        raw_people = data.get("people", []) or []
        if not isinstance(raw_people, Sequence) or isinstance(raw_people, str):
            raise _fail(where, "people", "a list of people", raw_people)
        people = tuple(_person(where, f"people[{k}]", p) for k, p in enumerate(raw_people))
        success = _success(where, data.get("success", {}) or {}, len(people))
        scenario = cls(
            name=name,
            map=map_spec,
            robot=robot,
            people=people,
            crowd=_int(where, "crowd", data.get("crowd", 0)),
            time_limit=_number(where, "time_limit", data.get("time_limit", 40.0), 1.0, 3600.0),
            success=success,
            title=str(data.get("title", "")),
            description=str(data.get("description", "")),
            approximation=str(data.get("approximation", "")),
            source=str(data.get("source", "")),
            episodes=_int(where, "episodes", data.get("episodes", 20), 1),
            world=_world(f"{source} (scenario {name!r})", data.get("world", {}) or {}),
            gatherings=_gatherings(f"{source} (scenario {name!r})", data.get("gatherings")),
            source_file=source,
            base_dir=base_dir,
        )
        return scenario

    def check_map(self, grid_map: GridMap | None = None) -> None:
        """That the robot's start and goal and every person's start and waypoints lie in free
        space of the map with :data:`CLEARANCE` around them, at the centre and at every corner
        of their jitter; a ScenarioError naming the field."""
        m = self.grid_map() if grid_map is None else grid_map
        mask = m.obstacle_mask()
        where = f"scenario {self.name!r}"
        r = self.robot
        points = [("robot.start", r.start, r.start_jitter), ("robot.goal", r.goal, r.goal_jitter)]
        for k, p in enumerate(self.people):
            # a group moves by its first member's jitter (Scenario.sample)
            head = next((q for q in self.people if p.group and q.group == p.group), p)
            half = head.start_jitter
            points.append((f"people[{k}].start", p.start, half))
            points += [
                (f"people[{k}].waypoints[{j}]", w[:2], half) for j, w in enumerate(p.waypoints)
            ]
        for path, (x, y), (hx, hy) in points:
            for dx, dy in ((0, 0), (-hx, -hy), (-hx, hy), (hx, -hy), (hx, hy)):
                if not _clear(m, mask, x + dx, y + dy, CLEARANCE):
                    at = f" (at the jitter's corner ({x + dx:g}, {y + dy:g}))" if dx or dy else ""
                    raise ScenarioError(
                        f"{where}: {path}: ({x:g}, {y:g}){at} is outside the map or within "
                        f"{CLEARANCE:g} m of an obstacle"
                    )
        if self.gatherings:
            self._check_gatherings(m)

    def completed_gatherings(self, grid_map: GridMap | None = None) -> dict[str, list[dict]]:
        """The gatherings as a world on the scenario's map places them: map coordinates, every
        radius, direction and spacing filled in (a ConfigError where the map refuses one)."""
        from nav_core.world import World

        m = self.grid_map() if grid_map is None else grid_map
        probe = World(m, n_pedestrians=0, config=dict(self.world))
        probe.set_gatherings(resolve_gatherings(self.gatherings, m))
        return probe.gatherings()

    def _check_gatherings(self, m: GridMap) -> None:
        """The gatherings against the map, as a world places them (place names, every member's
        spot inside the map and clear of walls), and the robot's start and goal (at every
        corner of their jitter) clear of every member's spot."""
        where = f"{self.source_file or 'scenario'} (scenario {self.name!r})"
        try:
            placed = self.completed_gatherings(m)
        except ConfigError as err:
            raise ScenarioError(f"{where}: gatherings.{err}") from None
        cfg = _core.resolve_config(dict(self.world))
        reach = float(cfg["robot.radius"]) + float(cfg["crowd.radius"])
        # (where a member may stand: centre, radius of the spots) per gathering
        spots: list[tuple[str, tuple[float, float], float]] = []
        for k, c in enumerate(placed["conversations"]):
            spots.append((f"conversations[{k}]", c["centre"], float(c["radius"])))
        for k, q in enumerate(placed["queues"]):
            (hx, hy), (dx, dy) = q["head"], q["direction"]
            n = math.hypot(dx, dy)
            for j in range(int(q["length"])):
                s = float(q["spacing"]) * j
                spots.append((f"queues[{k}]", (hx + dx / n * s, hy + dy / n * s), 0.0))
        r = self.robot
        for path, (x, y), (jx, jy) in (
            ("robot.start", r.start, r.start_jitter),
            ("robot.goal", r.goal, r.goal_jitter),
        ):
            for name, (cx, cy), radius in spots:
                # the nearest the robot may be: its jitter box's nearest point to the centre
                nx = min(max(cx, x - jx), x + jx)
                ny = min(max(cy, y - jy), y + jy)
                gap = max(0.0, math.hypot(nx - cx, ny - cy) - radius)
                if gap < reach:
                    raise ScenarioError(
                        f"{where}: gatherings.{name}: a member's spot comes within {gap:.2f} m "
                        f"of {path} ({x:g}, {y:g}) (robot and person need {reach:.2f} m)"
                    )


def _clear(m: GridMap, mask: np.ndarray, x: float, y: float, radius: float) -> bool:
    """No obstacle cell (nor the map's edge) within ``radius`` [m] of (x, y)."""
    if not m.contains(x - radius, y - radius) or not m.contains(x + radius, y + radius):
        return False
    ox, oy, _ = m.origin
    res = m.resolution
    c0, c1 = int((x - radius - ox) / res), int((x + radius - ox) / res)
    r0, r1 = int((y - radius - oy) / res), int((y + radius - oy) / res)
    cols = ox + (np.arange(c0, c1 + 1) + 0.5) * res
    rows = oy + (np.arange(r0, r1 + 1) + 0.5) * res
    near = np.hypot(cols[None, :] - x, rows[:, None] - y) <= radius
    window = mask[r0 : r1 + 1, c0 : c1 + 1]
    return not bool(window[near[: window.shape[0], : window.shape[1]]].any())


def _plain(v: Any) -> Any:
    """YAML-friendly copy (mappings to dicts, sequences to lists)."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, Sequence) and not isinstance(v, str):
        return [_plain(x) for x in v]
    return v


def _script(p: Person, shift: np.ndarray, speed: float, delay: float) -> dict[str, Any]:
    """The engine's script dict of one person, shifted by ``shift`` (its jitter)."""
    dx, dy = float(shift[0]), float(shift[1])
    end = p.end
    waypoints = [(x + dx, y + dy, w) for x, y, w in p.waypoints]
    if p.behaviour == "stand":
        waypoints, end = [], "stop"
    elif p.behaviour == "wander":
        end = "wander"
    out: dict[str, Any] = {
        "start": (p.start[0] + dx, p.start[1] + dy),
        "waypoints": waypoints,
        "speed": speed,
        "delay": delay,
        "end": end,
        "group": p.group,
        "ignore_robot": p.behaviour == "ignore_robot",
    }
    if p.reaction != "regular":
        out["reaction"] = p.reaction
    if p.kind != "adult":
        out["kind"] = p.kind
    return out


def _person_dict(p: Person) -> dict[str, Any]:
    out: dict[str, Any] = {"start": list(p.start)}
    if p.waypoints:
        out["waypoints"] = [[x, y, w] if w else [x, y] for x, y, w in p.waypoints]
    out["speed"] = p.speed
    if p.delay:
        out["delay"] = p.delay
    if p.behaviour != "walk":
        out["behaviour"] = p.behaviour
    if p.end != "stop":
        out["end"] = p.end
    if p.group:
        out["group"] = p.group
    if p.reaction != "regular":
        out["reaction"] = p.reaction
    if p.kind != "adult":
        out["kind"] = p.kind
    jit: dict[str, Any] = {}
    if any(p.start_jitter):
        jit["start"] = list(p.start_jitter)
    if p.speed_jitter:
        jit["speed"] = p.speed_jitter
    if p.delay_jitter:
        jit["delay"] = p.delay_jitter
    if jit:
        out["jitter"] = jit
    return out


def _robot(where: str, v: Any) -> RobotTask:
    m = _mapping(where, "robot", v, ["start", "goal", "heading", "jitter"])
    for key in ("start", "goal"):
        if key not in m:
            raise ScenarioError(f"{where}: robot.{key}: missing; expected (x, y) [m]")
    jit = _mapping(where, "robot.jitter", m.get("jitter", {}) or {}, ["start", "heading", "goal"])
    start = _vec(where, "robot.start", m["start"])
    goal = _vec(where, "robot.goal", m["goal"])
    return RobotTask(
        start=(start[0], start[1]),
        goal=(goal[0], goal[1]),
        heading=_number(where, "robot.heading", m.get("heading", 0.0), -360.0, 360.0),
        start_jitter=_pair(_vec(where, "robot.jitter.start", jit.get("start", [0, 0]), 2, 0.0)),
        heading_jitter=_number(where, "robot.jitter.heading", jit.get("heading", 0.0), 0.0, 180.0),
        goal_jitter=_pair(_vec(where, "robot.jitter.goal", jit.get("goal", [0, 0]), 2, 0.0)),
    )


def _pair(v: tuple[float, ...]) -> tuple[float, float]:
    return (v[0], v[1])


def _person(where: str, path: str, v: Any) -> Person:
    keys = ["start", "waypoints", "speed", "delay", "behaviour", "end", "group", "reaction", "kind"]
    keys.append("jitter")
    m = _mapping(where, path, v, keys)
    if "start" not in m:
        raise ScenarioError(f"{where}: {path}.start: missing; expected (x, y) [m]")
    start = _vec(where, f"{path}.start", m["start"])
    raw = m.get("waypoints", []) or []
    if not isinstance(raw, Sequence) or isinstance(raw, str):
        raise _fail(where, f"{path}.waypoints", "a list of (x, y) or (x, y, wait)", raw)
    points = []
    for k, w in enumerate(raw):
        n = len(w) if isinstance(w, Sequence) and not isinstance(w, str) else 0
        if n not in (2, 3):
            raise _fail(where, f"{path}.waypoints[{k}]", "(x, y) or (x, y, wait [s])", w)
        xy = _vec(where, f"{path}.waypoints[{k}]", w[:2])
        wait = _number(where, f"{path}.waypoints[{k}][2]", w[2], 0.0) if n == 3 else 0.0
        points.append((xy[0], xy[1], wait))
    behaviour = _choice(where, f"{path}.behaviour", m.get("behaviour", "walk"), BEHAVIOURS)
    if behaviour == "stand" and points:
        raise ScenarioError(
            f"{where}: {path}.waypoints: a standing person has none; give behaviour: walk "
            "with waits to stop on the way"
        )
    reaction = _choice(where, f"{path}.reaction", m.get("reaction", "regular"), REACTIONS)
    if behaviour == "ignore_robot" and reaction not in ("regular", "impassive"):
        raise ScenarioError(
            f"{where}: {path}.reaction: {reaction!r} with behaviour: ignore_robot (which is "
            "reaction: impassive); give one of them"
        )
    jit = _mapping(where, f"{path}.jitter", m.get("jitter", {}) or {}, ["start", "speed", "delay"])
    return Person(
        start=(start[0], start[1]),
        waypoints=tuple(points),
        speed=_number(where, f"{path}.speed", m.get("speed", 1.2), 0.0, 5.0),
        delay=_number(where, f"{path}.delay", m.get("delay", 0.0), 0.0),
        behaviour=behaviour,
        end=_choice(where, f"{path}.end", m.get("end", "stop"), ENDS),
        group=_int(where, f"{path}.group", m.get("group", 0)),
        reaction=reaction,
        kind=_choice(where, f"{path}.kind", m.get("kind", "adult"), KINDS),
        start_jitter=_pair(_vec(where, f"{path}.jitter.start", jit.get("start", [0, 0]), 2, 0.0)),
        speed_jitter=_number(where, f"{path}.jitter.speed", jit.get("speed", 0.0), 0.0, 5.0),
        delay_jitter=_number(where, f"{path}.jitter.delay", jit.get("delay", 0.0), 0.0),
    )


def _world(where: str, v: Any) -> dict[str, float | str]:
    """The ``world:`` section: world settings the engine declares, checked by the engine
    (its range and cross-field rules) before anything runs; errors name ``world.KEY``."""
    if not isinstance(v, Mapping):
        raise _fail(where, "world", "a mapping of engine settings {KEY: VALUE}", v)
    schema = _core.settings_schema()
    out: dict[str, float | str] = {}
    for key, value in v.items():
        path = f"world.{key}"
        if key == "crowd.model":
            out[key] = _choice(where, path, value, _core.crowd_models())
            continue
        spec = schema.get(key) if isinstance(key, str) else None
        if spec is None:
            raise ScenarioError(
                f"{where}: {path}: unknown engine setting; expected crowd.model or a world key "
                "of nav_core.settings_schema() (crowd.groups.fraction, crowd.reaction.scared, ...)"
            )
        if spec["scope"] != "world":
            raise ScenarioError(
                f"{where}: {path}: a task setting (the algorithm's); world: takes world settings"
            )
        if key == "crowd.n_pedestrians":
            raise ScenarioError(f"{where}: {path}: the crowd's size is the scenario's crowd:")
        x = _number(where, path, value)
        out[key] = int(x) if spec["integer"] and x.is_integer() else x
    try:
        _core.resolve_config(out)
    except ConfigError as err:
        raise ScenarioError(f"{where}: world.{err}") from None
    return out


def _gatherings(where: str, v: Any) -> dict[str, Any]:
    """The ``gatherings:`` section: keys, types and numbers checked by the engine (the map's
    part, place names included, by :meth:`Scenario.check_map`); errors name
    ``gatherings.KEY``."""
    if v is None:
        return {}
    if not isinstance(v, Mapping):
        raise _fail(where, "gatherings", "a mapping with keys conversations, queues", v)
    out = _plain(v)
    try:
        check_gatherings(out)
    except ConfigError as err:
        raise ScenarioError(f"{where}: gatherings.{err}") from None
    return out


def _success(where: str, v: Any, n_people: int) -> Success:
    m = _mapping(where, "success", v, ["no_person_contact", "no_wall_contact", "stay_near"])
    out = Success(
        no_person_contact=_bool(
            where, "success.no_person_contact", m.get("no_person_contact", False)
        ),
        no_wall_contact=_bool(where, "success.no_wall_contact", m.get("no_wall_contact", False)),
    )
    if "stay_near" in m:
        s = _mapping(where, "success.stay_near", m["stay_near"], ["person", "distance", "share"])
        k = _int(where, "success.stay_near.person", s.get("person"))
        if k >= n_people:
            raise _fail(where, "success.stay_near.person", f"a person index < {n_people}", k)
        out = replace(
            out,
            stay_near_person=k,
            stay_near_distance=_number(
                where, "success.stay_near.distance", s.get("distance", 3.0), 0.1, 100.0
            ),
            stay_near_share=_number(
                where, "success.stay_near.share", s.get("share", 0.8), 0.0, 1.0
            ),
        )
    return out


# ---------------------------------------------------------------------------- files and suites
def load_scenario(path: str | Path) -> Scenario:
    """A scenario from its YAML file, checked against its map (:meth:`Scenario.check_map`)."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {p}: {exc.strerror or exc}") from None
    return _from_text(text, str(p), p.parent)


def _from_text(text: str, source: str, base_dir: Path | None) -> Scenario:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: not valid YAML: {exc}") from None
    scenario = Scenario.from_dict(data, source, base_dir)
    scenario.check_map()
    return scenario


def save_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Writes ``scenario`` as YAML (what :func:`load_scenario` reads back equal)."""
    p = Path(path)
    p.write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False, width=100))
    return p


def suite_names() -> tuple[str, ...]:
    """The shipped suites."""
    return SUITES


def load_suite(spec: str | Path) -> list[Scenario]:
    """The scenarios of a suite: a shipped one (:data:`SUITES`), a folder of scenario YAML
    files (in file-name order), or one scenario file."""
    if isinstance(spec, str) and spec in SUITES:
        folder = resources.files("nav_core").joinpath("data", "scenarios", spec)
        shipped = sorted(
            (f for f in folder.iterdir() if f.name.endswith((".yaml", ".yml"))),
            key=lambda f: f.name,
        )
        return [_from_text(f.read_text(), f"{spec}/{f.name}", None) for f in shipped]
    p = Path(spec)
    if p.is_dir():
        files = sorted([*p.glob("*.yaml"), *p.glob("*.yml")])
        if not files:
            raise ScenarioError(f"no scenario files (*.yaml) in {p}")
        scenarios = [load_scenario(f) for f in files]
    elif p.exists():
        scenarios = [load_scenario(p)]
    else:
        raise ScenarioError(
            f"unknown suite {str(spec)!r}: expected {', '.join(SUITES)}, a scenario YAML file "
            "or a folder of them"
        )
    names = [s.name for s in scenarios]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ScenarioError(f"scenario names must be unique in a suite; repeated: {dup}")
    return scenarios
