"""Global planning: A* against an exact Dijkstra reference, its error cases, waypoint_ahead.

The reference works on the planner's own cost grid (``static_map(m).robot_costs()``: penalty
per cell, inf = impassable) with the documented cost model: a move into cell ``t`` over
``L`` cells (1 or sqrt 2) costs ``L * resolution * (1 + penalty[t])``, 8-connected, and a
diagonal move needs both orthogonal neighbours passable (no corner cutting).
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nav_core
from nav_core.errors import PlanningError
from nav_core.maps import FREE, OCCUPIED
from nav_core.world import static_map

LETHAL_RADIUS = 0.3
"""Default ``planner.lethal_radius`` [m]: cell centres closer than this to a wall are impassable."""

MOVES = [(0, 1, 1.0), (0, -1, 1.0), (1, 0, 1.0), (-1, 0, 1.0)] + [
    (dr, dc, math.sqrt(2.0)) for dr in (1, -1) for dc in (1, -1)
]


# -- reference --------------------------------------------------------------------------------


def legal_move(penalty: np.ndarray, r: int, c: int, dr: int, dc: int) -> bool:
    """8-connected move from (r, c) by (dr, dc) onto passable cells, without cutting corners."""
    h, w = penalty.shape

    def ok(rr: int, cc: int) -> bool:
        return 0 <= rr < h and 0 <= cc < w and bool(np.isfinite(penalty[rr, cc]))

    if not ok(r + dr, c + dc):
        return False
    return dr == 0 or dc == 0 or (ok(r + dr, c) and ok(r, c + dc))


def dijkstra(penalty: np.ndarray, res: float, start: tuple[int, int]) -> np.ndarray:
    """Exact cost [m-equivalent] from `start` to every cell (inf where unreachable), float64."""
    pen = penalty.astype(np.float64)
    dist = np.full(pen.shape, np.inf)
    dist[start] = 0.0
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for dr, dc, length in MOVES:
            if not legal_move(penalty, r, c, dr, dc):
                continue
            nd = d + length * res * (1.0 + pen[r + dr, c + dc])
            if nd < dist[r + dr, c + dc]:
                dist[r + dr, c + dc] = nd
                heapq.heappush(heap, (nd, (r + dr, c + dc)))
    return dist


def cell_of(m: nav_core.GridMap, p: np.ndarray) -> tuple[int, int]:
    """(row, col) of the cell containing world point p [m]."""
    return (
        math.floor((float(p[1]) - m.origin[1]) / m.resolution),
        math.floor((float(p[0]) - m.origin[0]) / m.resolution),
    )


def path_cells_and_cost(
    m: nav_core.GridMap, penalty: np.ndarray, path: np.ndarray
) -> tuple[list[tuple[int, int]], float]:
    """Cells of the path's interior points (cell centres) and their octile + penalty cost.

    Asserts on the way that every interior point is a cell centre and every move is legal.
    """
    res = m.resolution
    cells = [cell_of(m, p) for p in path[1:-1]]
    cost = 0.0
    for (r, c), p in zip(cells, path[1:-1], strict=True):
        cx, cy = m.cell_to_world(r, c)
        assert max(abs(p[0] - cx), abs(p[1] - cy)) < 1e-4, f"{p} is not a cell centre"
    for (r0, c0), (r1, c1) in itertools.pairwise(cells):
        dr, dc = r1 - r0, c1 - c0
        assert max(abs(dr), abs(dc)) == 1, f"jump from {(r0, c0)} to {(r1, c1)}"
        assert legal_move(penalty, r0, c0, dr, dc), f"illegal move {(r0, c0)} -> {(r1, c1)}"
        cost += math.hypot(dr, dc) * res * (1.0 + float(penalty[r1, c1]))
    return cells, cost


# -- random grids -----------------------------------------------------------------------------


def random_map(seed: int, res: float, w: int, h: int, n_rects: int) -> nav_core.GridMap:
    """A w x h grid with `n_rects` random obstacle rectangles (up to a third of each side)."""
    rng = np.random.default_rng(seed)
    occ = np.full((h, w), FREE, dtype=np.int8)
    for _ in range(n_rects):
        rh, rw = int(rng.integers(1, max(2, h // 3))), int(rng.integers(1, max(2, w // 3)))
        r0, c0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        occ[r0 : r0 + rh, c0 : c0 + rw] = OCCUPIED
    return nav_core.GridMap(occupancy=occ, resolution=res)


@settings(max_examples=40, deadline=None, database=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    res=st.sampled_from([0.1, 0.2, 0.25]),
    w=st.integers(12, 45),
    h=st.integers(10, 35),
    n_rects=st.integers(0, 14),
)
def test_astar_path_is_legal_and_optimal(
    seed: int, res: float, w: int, h: int, n_rects: int
) -> None:
    m = random_map(seed, res, w, h, n_rects)
    sm = static_map(m)
    penalty = sm.robot_costs()
    assert penalty.shape == (h, w)
    free = np.argwhere(np.isfinite(penalty))
    if len(free) < 2:
        return
    rng = np.random.default_rng(seed + 1)
    (sr, sc), (gr, gc) = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2))
    # Ends anywhere inside their cells, not only at centres.
    start = tuple(
        float(v) for v in np.add(m.cell_to_world(sr, sc), rng.uniform(-0.4, 0.4, 2) * res)
    )
    goal = tuple(float(v) for v in np.add(m.cell_to_world(gr, gc), rng.uniform(-0.4, 0.4, 2) * res))
    exact = dijkstra(penalty, res, (sr, sc))[gr, gc]
    if not np.isfinite(exact):
        with pytest.raises(PlanningError):
            nav_core.plan(m, start, goal)
        return
    path = nav_core.plan(m, start, goal)
    assert path.ndim == 2
    assert path.shape[1] == 2
    assert len(path) >= 3
    np.testing.assert_allclose(path[0], start, atol=1e-5)
    np.testing.assert_allclose(path[-1], goal, atol=1e-5)
    cells, cost = path_cells_and_cost(m, penalty, path)
    assert cells[0] == (sr, sc)
    assert cells[-1] == (gr, gc)
    # Collision-free on the inflated map: every cell passable, its centre clear of walls.
    for r, c in cells:
        assert np.isfinite(penalty[r, c])
        assert sm.obstacle_distance(*m.cell_to_world(r, c)) >= LETHAL_RADIUS - 1e-5
    assert cost == pytest.approx(exact, rel=1e-3, abs=1e-6)
    # The engine's own reported cost agrees too.
    _, engine_cost, _ = sm.plan(start, goal)
    assert engine_cost == pytest.approx(exact, rel=1e-3, abs=1e-6)


def test_astar_prefers_the_cheaper_detour(room_6x4: nav_core.GridMap) -> None:
    """Along a wall the penalty makes A* keep away from it (cost model, not only geometry)."""
    path = nav_core.plan(room_6x4, (1.0, 0.55), (5.4, 0.55))
    # 0.55 m from the south wall face (y = 0.2) is inside the 1 m cost radius: the path bows up.
    assert path[1:-1, 1].max() > 0.8
    penalty = static_map(room_6x4).robot_costs()
    _, cost = path_cells_and_cost(room_6x4, penalty, path)
    exact = dijkstra(penalty, room_6x4.resolution, cell_of(room_6x4, path[0]))[
        cell_of(room_6x4, path[-1])
    ]
    assert cost == pytest.approx(exact, rel=1e-3)


# -- errors -----------------------------------------------------------------------------------


def sealed_box_map() -> nav_core.GridMap:
    """8 x 6 m room (0.1 m cells) holding a closed 2.4 m square box: inside is unreachable."""
    occ = np.full((60, 80), FREE, dtype=np.int8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = OCCUPIED
    occ[20:44, 40:64] = OCCUPIED  # box x in [4.0, 6.4], y in [2.0, 4.4]
    occ[22:42, 42:62] = FREE  # hollow: interior x in [4.2, 6.2], y in [2.2, 4.2]
    occ[5:25, 5:25] = OCCUPIED  # a 2 m solid block: x, y in [0.5, 2.5]
    return nav_core.GridMap(occupancy=occ, resolution=0.1)


def test_walled_off_goal_raises_planning_error() -> None:
    m = sealed_box_map()
    inside = (5.2, 3.2)
    assert np.isfinite(static_map(m).robot_costs()[32, 52])  # the inside itself is passable
    with pytest.raises(PlanningError, match="no collision-free path"):
        nav_core.plan(m, (3.0, 1.0), inside)
    with pytest.raises(PlanningError):
        nav_core.plan(m, inside, (3.0, 1.0))


@pytest.mark.parametrize("goal", [(-1.0, 1.0), (1.0, -0.01), (8.5, 3.0), (3.0, 6.2), (1e6, 1e6)])
def test_goal_outside_the_map_raises_planning_error(goal: tuple[float, float]) -> None:
    with pytest.raises(PlanningError, match="outside the map"):
        nav_core.plan(sealed_box_map(), (3.0, 1.0), goal)


def test_start_outside_the_map_raises_planning_error() -> None:
    with pytest.raises(PlanningError, match="outside the map"):
        nav_core.plan(sealed_box_map(), (-0.5, 1.0), (3.0, 1.0))


def test_goal_deep_inside_a_wall_raises_planning_error() -> None:
    # Centre of the 2 m solid block: 1 m from its faces, beyond any snapping.
    with pytest.raises(PlanningError, match="inside an obstacle"):
        nav_core.plan(sealed_box_map(), (3.0, 1.0), (1.5, 1.5))


def test_goal_inside_a_thin_wall_raises_planning_error(room_6x4: nav_core.GridMap) -> None:
    assert not room_6x4.is_free(6.3, 2.0)  # east wall, x in [6.2, 6.4]
    with pytest.raises(PlanningError):
        nav_core.plan(room_6x4, (3.0, 2.0), (6.3, 2.0))


# -- waypoint_ahead ---------------------------------------------------------------------------


def test_waypoint_ahead_on_a_straight_path() -> None:
    path = np.array([[0.5 * k, 0.0] for k in range(9)], dtype=np.float32)  # 0 .. 4 m
    assert nav_core.waypoint_ahead(path, (0.1, 0.2)) == (4, (2.0, 0.0))
    k, p = nav_core.waypoint_ahead(path, (1.4, -0.1))  # nearest point 1.5 m (index 3)
    assert (k, p) == (7, (3.5, 0.0))
    # Less than 2 m left: the last point.
    assert nav_core.waypoint_ahead(path, (3.2, 0.0)) == (8, (4.0, 0.0))
    # Shorter lookahead.
    assert nav_core.waypoint_ahead(path, (0.0, 0.0), lookahead=0.9)[0] == 2
    # from_index: progress never goes back, even when an earlier point is nearer.
    assert nav_core.waypoint_ahead(path, (0.0, 0.0), from_index=5)[0] == 8


def test_waypoint_ahead_is_the_first_point_2m_along_a_planned_path(
    room_6x4: nav_core.GridMap,
) -> None:
    path = nav_core.plan(room_6x4, (0.8, 0.8), (5.6, 3.6)).astype(np.float64)
    seg = np.hypot(*np.diff(path, axis=0).T)
    rng = np.random.default_rng(7)
    for _ in range(30):
        i = int(rng.integers(0, len(path)))
        pos = path[i] + rng.uniform(-0.02, 0.02, 2)
        k, p = nav_core.waypoint_ahead(path.astype(np.float32), tuple(pos))
        nearest = int(np.argmin(np.hypot(*(path - pos).T)))
        along = np.concatenate([[0.0], np.cumsum(seg[nearest:])])  # along[j] = to path[nearest+j]
        assert k >= nearest
        np.testing.assert_allclose(p, path[k], atol=1e-5)
        if along[-1] < 2.0 - 1e-4:
            assert k == len(path) - 1
        else:
            assert along[k - nearest] >= 2.0 - 1e-4
            assert k == nearest or along[k - 1 - nearest] < 2.0 + 1e-4
