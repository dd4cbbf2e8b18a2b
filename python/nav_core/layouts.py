"""Seeded hospital-like layouts, and the small drawing kit the built-in hospital is drawn with.

One fixed map lets a policy memorise it (the original code trained and evaluated on the same
five routes), so evaluation needs held-out maps: :func:`generate_layout` draws a new
corridor-and-rooms floor for every seed. :func:`empty_room` is the trivial map for learning tests.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nav_core.errors import ConfigError
from nav_core.maps import FREE, OCCUPIED, UNKNOWN, GridMap

__all__ = [
    "CLEARANCE",
    "WALL",
    "Canvas",
    "Door",
    "Rect",
    "empty_room",
    "furnish_patient_room",
    "generate_layout",
]

WALL = 0.2
"""Wall thickness [m]: > 0.15 m, so a 0.25 m robot moving 0.15 m per 0.1 s step cannot pass one."""
CLEARANCE = 0.35
"""Free radius kept around every place and along door-to-place paths [m]: robot 0.25 + 0.1."""
MIN_ROOM_WIDTH = 3.0
"""Narrowest generated room [m]."""


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle ``[x0, x1] x [y0, y1]`` in metres."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def width(self) -> float:
        """Extent along x [m]."""
        return self.x1 - self.x0

    @property
    def height(self) -> float:
        """Extent along y [m]."""
        return self.y1 - self.y0

    @property
    def centre(self) -> tuple[float, float]:
        """Centre point ``(x, y)`` [m]."""
        return (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1))

    def overlaps(self, other: Rect) -> bool:
        """True when the interiors intersect (touching edges do not count)."""
        return (
            self.x0 < other.x1 and other.x0 < self.x1 and self.y0 < other.y1 and other.y0 < self.y1
        )


@dataclass(frozen=True)
class Door:
    """An opening in one wall of a room.

    ``wall`` is the room side it is on (``"N"``, ``"S"``, ``"E"``, ``"W"``); ``start < end``
    are world coordinates along that wall [m] (x for N/S walls, y for E/W walls).
    """

    wall: str
    start: float
    end: float

    @property
    def width(self) -> float:
        """Clear width of the opening [m]."""
        return self.end - self.start

    def opening(self, room: Rect, wall: float = WALL) -> Rect:
        """The rectangle cut through the wall (``wall`` thick) to make this door."""
        if self.wall == "N":
            return Rect(self.start, room.y1, self.end, room.y1 + wall)
        if self.wall == "S":
            return Rect(self.start, room.y0 - wall, self.end, room.y0)
        if self.wall == "E":
            return Rect(room.x1, self.start, room.x1 + wall, self.end)
        if self.wall == "W":
            return Rect(room.x0 - wall, self.start, room.x0, self.end)
        raise ConfigError(f"door wall must be one of N, S, E, W, got {self.wall!r}")


class Canvas:
    """An occupancy grid drawn with rectangles in metres; starts solid, spaces are carved out.

    Coordinates are rounded to the nearest cell edge, so shapes given on the resolution grid
    are drawn exactly (a 1.0 m door at 0.05 m/cell is 20 cells).
    """

    def __init__(self, width_m: float, height_m: float, resolution: float = 0.05) -> None:
        self.resolution = float(resolution)
        cols = round(width_m / self.resolution)
        rows = round(height_m / self.resolution)
        if cols < 1 or rows < 1:
            raise ConfigError(f"canvas must be at least one cell, got {width_m} x {height_m} m")
        self.grid = np.full((rows, cols), OCCUPIED, dtype=np.int8)

    def _slices(self, rect: Rect) -> tuple[slice, slice]:
        res = self.resolution
        rows, cols = self.grid.shape
        c0 = min(max(round(rect.x0 / res), 0), cols)
        c1 = min(max(round(rect.x1 / res), 0), cols)
        r0 = min(max(round(rect.y0 / res), 0), rows)
        r1 = min(max(round(rect.y1 / res), 0), rows)
        return slice(r0, r1), slice(c0, c1)

    def carve(self, rect: Rect) -> None:
        """Make ``rect`` free space."""
        self.grid[self._slices(rect)] = FREE

    def fill(self, rect: Rect) -> None:
        """Make ``rect`` an obstacle (walls, furniture)."""
        self.grid[self._slices(rect)] = OCCUPIED

    def fill_disc(self, cx: float, cy: float, radius: float) -> None:
        """Make every cell whose centre lies within ``radius`` [m] of ``(cx, cy)`` an obstacle."""
        res = self.resolution
        rows, cols = self.grid.shape
        ys = (np.arange(rows) + 0.5) * res
        xs = (np.arange(cols) + 0.5) * res
        inside = (xs[None, :] - cx) ** 2 + (ys[:, None] - cy) ** 2 <= radius**2
        self.grid[inside] = OCCUPIED

    def mark_outside_unknown(self, wall: float = WALL) -> None:
        """Turn solid cells farther than ``wall`` [m] from free space into unknown (-1),
        as a SLAM map shows the space beyond the outer walls."""
        k = math.ceil(wall / self.resolution - 1e-9)
        near = _dilate_square(self.grid == FREE, k)
        self.grid[(self.grid == OCCUPIED) & ~near] = UNKNOWN

    def to_map(self, places: dict[str, tuple[float, float]]) -> GridMap:
        """The drawing as a :class:`GridMap` with origin (0, 0, 0); each place is moved to the
        centre of the cell it lies in (rounded to 1 mm), so it cannot sit on a cell edge."""
        res = self.resolution
        centred = {
            name: (
                round((math.floor(x / res + 1e-9) + 0.5) * res, 3),
                round((math.floor(y / res + 1e-9) + 0.5) * res, 3),
            )
            for name, (x, y) in places.items()
        }
        return GridMap(
            occupancy=self.grid.copy(),
            resolution=res,
            origin=(0.0, 0.0, 0.0),
            places=centred,
        )


def _dilate_square(mask: np.ndarray, k: int) -> np.ndarray:
    """Binary dilation of ``mask`` by a (2k+1) x (2k+1) square (Chebyshev distance <= k)."""
    out = mask.copy()
    for axis in (0, 1):
        src = out.copy()
        n = src.shape[axis]
        for d in range(1, min(k, n - 1) + 1):
            lo = [slice(None)] * 2
            hi = [slice(None)] * 2
            lo[axis], hi[axis] = slice(0, n - d), slice(d, n)
            out[tuple(lo)] |= src[tuple(hi)]
            out[tuple(hi)] |= src[tuple(lo)]
    return out


# -- furnishing ------------------------------------------------------------------------------


def _local_to_world(room: Rect, wall: str, u0: float, v0: float, u1: float, v1: float) -> Rect:
    """Room-local box (u along the door wall from its low end, v inward from it) to world."""
    if wall == "N":
        return Rect(room.x0 + u0, room.y1 - v1, room.x0 + u1, room.y1 - v0)
    if wall == "S":
        return Rect(room.x0 + u0, room.y0 + v0, room.x0 + u1, room.y0 + v1)
    if wall == "E":
        return Rect(room.x1 - v1, room.y0 + u0, room.x1 - v0, room.y0 + u1)
    return Rect(room.x0 + v0, room.y0 + u0, room.x0 + v1, room.y0 + u1)


def furnish_patient_room(
    canvas: Canvas | None,
    room: Rect,
    door: Door,
    rng: np.random.Generator | None = None,
) -> tuple[tuple[float, float], list[Rect]]:
    """Put a bed, bedside table, chair and wardrobe in ``room``; return (place, furniture).

    The place is a free point near the room centre. Nothing is put in a keep-out zone: the
    strip from the door to the place (door width + 0.9 m wide) and a 1.6 m band around the
    place, so a robot of radius 0.25 m with 0.1 m margin can always walk in. ``rng`` jitters
    and drops items (None gives the fixed arrangement the built-in hospital uses). When
    ``canvas`` is given the furniture is drawn on it.
    """
    along_n_s = door.wall in ("N", "S")
    width = room.width if along_n_s else room.height
    depth = room.height if along_n_s else room.width
    low = room.x0 if along_n_s else room.y0
    ud = 0.5 * (door.start + door.end) - low
    dw = door.width
    res = canvas.resolution if canvas is not None else 0.05

    def snap(v: float) -> float:
        return round(v / res) * res

    up, vp = snap(0.5 * width), snap(0.5 * depth)
    keep_out = [
        (ud - dw / 2 - 0.45, 0.0, ud + dw / 2 + 0.45, vp + 0.45),
        (min(ud, up) - 0.8, vp - 0.8, max(ud, up) + 0.8, vp + 0.8),
    ]
    bed_high = ud < 0.5 * width  # bed on the side away from the door
    jitter = (lambda s: 0.0) if rng is None else (lambda s: float(rng.uniform(-s, s)))
    keep = (lambda: True) if rng is None else (lambda: bool(rng.random() > 0.2))

    def side(u0: float, u1: float) -> tuple[float, float]:
        """Interval measured from the bed-side wall, in room-local u."""
        return (width - u1, width - u0) if bed_high else (u0, u1)

    def other(u0: float, u1: float) -> tuple[float, float]:
        """Interval measured from the wall opposite the bed."""
        return (u0, u1) if bed_high else (width - u1, width - u0)

    bed_off = 0.3 + jitter(0.15)
    chair_u, chair_v = 0.25 + jitter(0.1), 0.3 + jitter(0.1)
    ward_u = 0.2 + jitter(0.1)
    table_v = depth - 2.9 + jitter(0.3)
    candidates: list[tuple[tuple[float, float], float, float]] = []  # (u0, u1), v0, v1
    if depth >= 3.2:
        candidates.append((side(bed_off, bed_off + 0.9), depth - 2.0, depth))  # bed
        candidates.append((side(bed_off + 1.0, bed_off + 1.45), depth - 0.45, depth))  # table
    candidates.append((other(chair_u, chair_u + 0.45), depth - chair_v - 0.45, depth - chair_v))
    candidates.append((side(ward_u, ward_u + 1.0), 0.0, 0.6))  # wardrobe by the door wall
    candidates.append((side(0.0, 0.6), table_v, table_v + 0.6))  # side table

    placed: list[Rect] = []
    for (u0, u1), v0, v1 in candidates:
        u0, u1 = max(0.0, snap(u0)), min(width, snap(u1))
        v0, v1 = max(0.0, snap(v0)), min(depth, snap(v1))
        if u1 - u0 < 0.2 or v1 - v0 < 0.2:
            continue
        if any(u0 < k[2] and k[0] < u1 and v0 < k[3] and k[1] < v1 for k in keep_out):
            continue
        if not keep():
            continue
        placed.append(_local_to_world(room, door.wall, u0, v0, u1, v1))
    if canvas is not None:
        for r in placed:
            canvas.fill(r)
    place_rect = _local_to_world(room, door.wall, up, vp, up, vp)
    return (place_rect.x0, place_rect.y0), placed


# -- generator --------------------------------------------------------------------------------


def _check_number(name: str, value: object, lo: float, hi: float, unit: str) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not math.isfinite(value)
    ):
        raise ConfigError(f"{name} must be a finite number in [{lo}, {hi}] {unit}, got {value!r}")
    if not lo <= value <= hi:
        raise ConfigError(f"{name} must be in [{lo}, {hi}] {unit}, got {value!r}")
    return float(value)


def _check_int(name: str, value: object, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise ConfigError(f"{name} must be in [{lo}, {hi}], got {value!r}")
    return int(value)


@dataclass
class _Span:
    """A straight strip along a corridor wall that rooms are cut into."""

    region: Rect  # rooms' interiors fill this strip (depth across, length along)
    wall: str  # door wall of every room in the span


def _capacity(length: float) -> int:
    return max(0, math.floor((length + WALL + 1e-9) / (MIN_ROOM_WIDTH + WALL)))


def _allocate(n: int, caps: list[int]) -> list[int]:
    """Split ``n`` rooms over spans in proportion to their capacities (largest remainder)."""
    total = sum(caps)
    if total == 0:
        return [0] * len(caps)
    exact = [n * c / total for c in caps]
    counts = [min(c, math.floor(e)) for c, e in zip(caps, exact, strict=True)]
    order = sorted(range(len(caps)), key=lambda i: (-(exact[i] - math.floor(exact[i])), i))
    while sum(counts) < n:
        progressed = False
        for i in order:
            if sum(counts) < n and counts[i] < caps[i]:
                counts[i] += 1
                progressed = True
        if not progressed:
            break
    return counts


def _split_span(
    span: _Span, n: int, rng: np.random.Generator, snap: Callable[[float], float]
) -> list[Rect]:
    """Cut ``n`` rooms (each >= MIN_ROOM_WIDTH, at most ~6.5 m) along the span."""
    along_x = span.wall in ("N", "S")
    lo = span.region.x0 if along_x else span.region.y0
    hi = span.region.x1 if along_x else span.region.y1
    interior = (hi - lo) - (n - 1) * WALL
    if interior / n > 6.5:  # long span, few rooms: rooms of 4-6.5 m, the rest stays solid
        widths = rng.uniform(4.0, 6.5, size=n)
    else:
        spare = interior - n * MIN_ROOM_WIDTH
        widths = MIN_ROOM_WIDTH + spare * rng.dirichlet(np.full(n, 4.0))
    rooms = []
    pos = lo
    for w in widths:
        end = min(snap(pos + w), snap(hi))
        if along_x:
            rooms.append(Rect(pos, span.region.y0, end, span.region.y1))
        else:
            rooms.append(Rect(span.region.x0, pos, span.region.x1, end))
        pos = snap(end + WALL)
    return rooms


def generate_layout(
    seed: int,
    *,
    corridor_length: float = 30.0,
    n_rooms: int = 10,
    room_depth: float = 5.0,
    door_width: float = 1.2,
    corridor_width: float = 2.6,
    furniture: bool = True,
    resolution: float = 0.05,
) -> GridMap:
    """A hospital-like floor drawn from ``seed``: same seed, identical map.

    A main corridor ``corridor_length`` x ``corridor_width`` [m] along x; the seed picks a
    straight (I), L or T plan, the last two with a second corridor along y. ``n_rooms``
    rooms (each >= 3 m wide, ``room_depth`` [m] deep) line both sides with one
    ``door_width`` [m] door at a random position in the corridor wall; with ``furniture``
    they get beds, tables, chairs and wardrobes, and the corridor a few benches. Walls are
    0.2 m; space outside the building is unknown. Places: ``room_01``.. (inside each room),
    ``corridor_west``, ``corridor_centre``, ``corridor_east`` and, for L/T plans,
    ``corridor_north`` and ``junction``. Raises ConfigError for out-of-range arguments.
    """
    seed = _check_int("seed", seed, 0, 2**63 - 1)
    res = _check_number("resolution", resolution, 0.01, 0.1, "m/cell")
    length = _check_number("corridor_length", corridor_length, 8.0, 200.0, "m")
    depth = _check_number("room_depth", room_depth, 3.0, 12.0, "m")
    cw = _check_number("corridor_width", corridor_width, 1.8, 5.0, "m")
    dw = _check_number("door_width", door_width, 0.8, MIN_ROOM_WIDTH - 1.0, "m")
    if not isinstance(furniture, bool):
        raise ConfigError(f"furniture must be True or False, got {furniture!r}")
    max_rooms = 2 * _capacity(length)
    n_rooms = _check_int("n_rooms", n_rooms, 1, 10_000)
    if n_rooms > max_rooms:
        raise ConfigError(
            f"n_rooms={n_rooms} does not fit along a {length} m corridor: it holds at most "
            f"{max_rooms} rooms of >= {MIN_ROOM_WIDTH} m (raise corridor_length to "
            f"{math.ceil(n_rooms / 2) * (MIN_ROOM_WIDTH + WALL):.1f} m or lower n_rooms)"
        )
    rng = np.random.default_rng(seed)

    def snap(v: float) -> float:
        return round(v / res) * res

    length, depth, cw = snap(length), snap(depth), snap(cw)
    t = WALL
    plan = str(rng.choice(["I", "L", "T"]))
    x0 = snap(t)
    ys0 = snap(t)
    ys1 = snap(ys0 + depth)
    yc0 = snap(ys1 + t)
    yc1 = snap(yc0 + cw)
    yn0 = snap(yc1 + t)
    yn1 = snap(yn0 + depth)
    corridors = [Rect(x0, yc0, snap(x0 + length), yc1)]
    spans: list[_Span] = []
    cy = 0.5 * (yc0 + yc1)
    places: dict[str, tuple[float, float]] = {
        "corridor_west": (snap(x0 + 1.0), snap(cy)),
        "corridor_centre": (snap(x0 + 0.5 * length), snap(cy)),
    }
    if plan == "I":
        spans.append(_Span(Rect(x0, ys0, snap(x0 + length), ys1), "N"))
        spans.append(_Span(Rect(x0, yn0, snap(x0 + length), yn1), "S"))
        places["corridor_east"] = (snap(x0 + length - 1.0), snap(cy))
    else:
        if plan == "T":
            # The cross corridor leaves the main one >= 1 m before its end, and far enough
            # from the start for a row of rooms west of it when the corridor is long enough.
            hi = x0 + length - cw - 1.0
            lo = min(x0 + depth + t + 1.0, hi)
            xb0 = snap(float(rng.uniform(lo, hi)))
        else:
            xb0 = snap(x0 + length)
        xb1 = snap(xb0 + cw)
        # Rooms along the second corridor start past the north row; size it to hold the rest.
        side_start = snap(yn1 + t)
        north = [Rect(x0, yn0, snap(xb0 - t), yn1)]
        if plan == "T":
            north.append(Rect(snap(xb1 + t), yn0, snap(x0 + length), yn1))
        south_end = snap(x0 + length) if plan == "T" else xb1
        base_caps = _capacity(south_end - x0) + sum(_capacity(r.width) for r in north)
        side_len = snap(float(rng.uniform(0.25, 0.5)) * length)
        east_start = side_start if plan == "T" else yc0
        while base_caps + _capacity(side_len) + _capacity(side_len + side_start - east_start) < (
            n_rooms
        ):
            side_len = snap(side_len + MIN_ROOM_WIDTH + t)
        top = snap(side_start + max(side_len, MIN_ROOM_WIDTH))
        corridors.append(Rect(xb0, yc0 if plan == "L" else yc1, xb1, top))
        spans.append(_Span(Rect(x0, ys0, south_end, ys1), "N"))
        spans.extend(_Span(r, "S") for r in north)
        west_x0 = max(x0, snap(xb0 - t - depth))  # a short L has less room west of it
        if xb0 - t - west_x0 >= MIN_ROOM_WIDTH:
            spans.append(_Span(Rect(west_x0, side_start, snap(xb0 - t), top), "E"))
        spans.append(_Span(Rect(snap(xb1 + t), east_start, snap(xb1 + t + depth), top), "W"))
        bx = snap(0.5 * (xb0 + xb1))
        places["junction"] = (bx, snap(cy))
        places["corridor_north"] = (bx, snap(top - 1.0))
        if plan == "T":
            places["corridor_east"] = (snap(x0 + length - 1.0), snap(cy))

    caps = [_capacity(s.region.width if s.wall in "NS" else s.region.height) for s in spans]
    counts = _allocate(n_rooms, caps)
    rooms: list[tuple[Rect, Door]] = []
    for span, count in zip(spans, counts, strict=True):
        if count == 0:
            continue
        for room in _split_span(span, count, rng, snap):
            along = (room.x0, room.x1) if span.wall in "NS" else (room.y0, room.y1)
            lo_d = along[0] + 0.3
            hi_d = along[1] - 0.3 - dw
            start = snap(float(rng.uniform(lo_d, max(lo_d, hi_d))))
            rooms.append((room, Door(span.wall, start, snap(start + dw))))

    everything = [*corridors, *(r for r, _ in rooms)]
    width_m = snap(max(r.x1 for r in everything) + t)
    height_m = snap(max(r.y1 for r in everything) + t)
    canvas = Canvas(width_m, height_m, res)
    for rect in everything:
        canvas.carve(rect)
    for room, door in rooms:
        canvas.carve(door.opening(room, t))
    canvas.mark_outside_unknown(t)  # before furniture, whose insides are solid, not unknown
    for i, (room, door) in enumerate(rooms, start=1):
        if furniture:
            place, _ = furnish_patient_room(canvas, room, door, rng)
        else:
            place = (snap(room.centre[0]), snap(room.centre[1]))
        places[f"room_{i:02d}"] = place
    if furniture:
        _add_benches(canvas, corridors[0], [d.opening(r, t) for r, d in rooms], places, rng, snap)
    return canvas.to_map(places)


def _add_benches(
    canvas: Canvas,
    corridor: Rect,
    doors: list[Rect],
    places: dict[str, tuple[float, float]],
    rng: np.random.Generator,
    snap: Callable[[float], float],
) -> None:
    """A few 1.2 x 0.45 m benches against the main corridor's walls, clear of doors and places."""
    if corridor.height - 0.45 < 2.0:
        return
    for _ in range(int(rng.integers(0, 4))):
        x = snap(float(rng.uniform(corridor.x0 + 1.5, corridor.x1 - 2.7)))
        south = bool(rng.random() < 0.5)
        y0 = corridor.y0 if south else snap(corridor.y1 - 0.45)
        bench = Rect(x, y0, snap(x + 1.2), snap(y0 + 0.45))
        clear = Rect(bench.x0 - 0.8, bench.y0 - 0.8, bench.x1 + 0.8, bench.y1 + 0.8)
        if any(clear.overlaps(d) for d in doors):
            continue
        if any(
            clear.x0 - 0.6 < px < clear.x1 + 0.6 and clear.y0 < py < clear.y1 + 0.6
            for px, py in places.values()
        ):
            continue
        canvas.fill(bench)


def empty_room(width_m: float, height_m: float, resolution: float = 0.05) -> GridMap:
    """One walled room with free interior ``width_m`` x ``height_m`` [m] and 0.2 m walls.

    Places: ``centre`` and the four corners ``south_west`` .. ``north_east``, inset
    ``min(0.6, side / 4)`` m from the walls. The interior starts at (0.2, 0.2).
    """
    res = _check_number("resolution", resolution, 0.01, 0.5, "m/cell")
    w = _check_number("width_m", width_m, 1.0, 200.0, "m")
    h = _check_number("height_m", height_m, 1.0, 200.0, "m")
    t = math.ceil(WALL / res - 1e-9) * res
    cols_in, rows_in = round(w / res), round(h / res)
    w, h = cols_in * res, rows_in * res
    canvas = Canvas(w + 2 * t, h + 2 * t, res)
    canvas.carve(Rect(t, t, t + w, t + h))

    def cell_centre(x: float, y: float) -> tuple[float, float]:
        return ((math.floor(x / res) + 0.5) * res, (math.floor(y / res) + 0.5) * res)

    ix, iy = min(0.6, w / 4), min(0.6, h / 4)
    places = {
        "centre": cell_centre(t + w / 2, t + h / 2),
        "south_west": cell_centre(t + ix, t + iy),
        "south_east": cell_centre(t + w - ix, t + iy),
        "north_west": cell_centre(t + ix, t + h - iy),
        "north_east": cell_centre(t + w - ix, t + h - iy),
    }
    return canvas.to_map(places)
