"""Global A* on the built-in hospital: nav_core beside pyastar2d, and both against the optimum.

The query is the worst one the hospital offers: the pair of rooms (places named ``room_*``)
whose nav_core path is the most expensive. Both planners run on the same grid
(0.05 m cells) between the same two cells (nav_core's start and goal cells after snapping):

* nav_core: ``static_map(m).plan(start, goal)`` (Rust; 8-connected, octile move lengths, no
  corner cutting, a move into cell j costs ``length * res * (1 + penalty_j)``);
* pyastar2d 1.1.4 (C++): ``astar_path(weights, start, goal, allow_diagonal=True)`` with
  ``weights = 1 + penalty`` and ``inf`` where impassable.

The exact optimum under nav_core's cost model is computed with scipy's Dijkstra on the same
graph (float64). pyastar2d's path is priced under that model too: it charges a diagonal move
like a straight one and lets diagonals cut corners, so its path is not octile-optimal in
general; the table says by how much.

Timing: wall time per plan, median over ``--runs`` calls after one warm-up, the two planners
taking turns (CPU time per plan is recorded too, for a machine shared with others), one core::

    taskset -c 0 python benchmarks/bench_astar.py

Writes ``benchmarks/results/astar.json``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyastar2d
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import nav_core
from bench_world import RESULTS, machine_info
from nav_core.world import static_map


def time_alternating(fns: list[Callable[[], object]], runs: int) -> list[dict[str, float]]:
    """Per function: median, min, max wall time and median CPU time of one call [ms].

    The functions take turns (a, b, a, b, ...) after one warm-up call each, so that load from
    others on a shared machine falls on both alike.
    """
    for fn in fns:
        fn()
    wall: list[list[float]] = [[] for _ in fns]
    cpu: list[list[float]] = [[] for _ in fns]
    for _ in range(runs):
        for i, fn in enumerate(fns):
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            wall[i].append((time.perf_counter() - t0) * 1e3)
            cpu[i].append((time.process_time() - c0) * 1e3)
    return [
        {
            "ms_median": statistics.median(w),
            "ms_min": min(w),
            "ms_max": max(w),
            "cpu_ms_median": statistics.median(c),
        }
        for w, c in zip(wall, cpu, strict=True)
    ]


def cell_of(p: np.ndarray, res: float, origin: tuple[float, float]) -> tuple[int, int]:
    """(row, col) of the cell holding world point ``p`` [m]."""
    return math.floor((p[1] - origin[1]) / res), math.floor((p[0] - origin[0]) / res)


def octile_graph(penalty: np.ndarray, res: float) -> coo_matrix:
    """nav_core's planning graph: 8-connected, no corner cutting, cost ``len*res*(1+p_to)``."""
    h, w = penalty.shape
    free = np.isfinite(penalty)
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dr, dc in itertools.product((-1, 0, 1), repeat=2):
        if dr == 0 and dc == 0:
            continue
        # source cells (r, c) whose neighbour (r+dr, c+dc) is inside the grid
        r0, r1 = max(0, -dr), h - max(0, dr)
        c0, c1 = max(0, -dc), w - max(0, dc)
        src_free = free[r0:r1, c0:c1]
        dst_free = free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        ok = src_free & dst_free
        length = 1.0
        if dr != 0 and dc != 0:
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
            length = math.sqrt(2.0)
        src = idx[r0:r1, c0:c1][ok]
        dst = idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][ok]
        rows.append(src)
        cols.append(dst)
        vals.append(length * res * (1.0 + penalty.ravel()[dst].astype(np.float64)))
    return coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w)
    )


def price_cells(cells: np.ndarray, penalty: np.ndarray, res: float) -> dict[str, float | int]:
    """Length [m], cost under nav_core's model, and illegal moves of a (row, col) cell path."""
    d = np.diff(cells, axis=0)
    if np.any(np.abs(d) > 1):
        raise ValueError("cell path has a jump of more than one cell")
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    length_cells = np.where(diag, math.sqrt(2.0), 1.0)
    to = cells[1:]
    p_to = penalty[to[:, 0], to[:, 1]].astype(np.float64)
    prev = cells[:-1]
    free = np.isfinite(penalty)
    corner_a = free[prev[:, 0] + d[:, 0], prev[:, 1]]
    corner_b = free[prev[:, 0], prev[:, 1] + d[:, 1]]
    cuts = int(np.sum(diag & ~(corner_a & corner_b)))
    return {
        "length_m": float(np.sum(length_cells) * res),
        "cost_octile": float(np.sum(length_cells * res * (1.0 + p_to))),
        "moves": len(d),
        "diagonal_moves": int(np.sum(diag)),
        "corner_cuts": cuts,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30, help="timed plans per planner (>= 20)")
    ap.add_argument("--out", type=Path, default=RESULTS / "astar.json")
    args = ap.parse_args()

    m = nav_core.hospital_map()
    sm = static_map(m)
    res = float(m.resolution)
    origin = (float(m.origin[0]), float(m.origin[1]))
    penalty = np.asarray(sm.robot_costs(), dtype=np.float32)

    rooms = sorted(k for k in m.places if k.startswith("room_"))
    best: tuple[float, str, str] | None = None
    for a, b in itertools.combinations(rooms, 2):
        _, cost, _ = sm.plan(m.places[a], m.places[b])
        if best is None or cost > best[0]:
            best = (float(cost), a, b)
    if best is None:
        raise SystemExit(f"the map has fewer than two rooms: {rooms}")
    _, ra, rb = best
    start, goal = m.places[ra], m.places[rb]
    euclid = math.dist(start, goal)

    path, cost, expansions = sm.plan(start, goal)
    path = np.asarray(path, dtype=np.float64)
    # path = [start, cell centres..., goal]; the cell centres are the search's cells
    ours_cells = np.array([cell_of(p, res, origin) for p in path[1:-1]])
    s_cell, g_cell = tuple(ours_cells[0]), tuple(ours_cells[-1])
    ours = price_cells(ours_cells, penalty, res)
    ours_full_len = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))

    weights = (1.0 + penalty).astype(np.float32)  # inf stays inf: impassable
    theirs_path = pyastar2d.astar_path(weights, s_cell, g_cell, allow_diagonal=True)
    if theirs_path is None:
        raise SystemExit(f"pyastar2d found no path between cells {s_cell} and {g_cell}")
    theirs = price_cells(np.asarray(theirs_path), penalty, res)
    # pyastar2d's own model: a move (straight or diagonal) costs the weight of the cell entered
    theirs_own_cost = float(np.sum(weights[theirs_path[1:, 0], theirs_path[1:, 1]]))
    ours_in_their_model = float(np.sum(weights[ours_cells[1:, 0], ours_cells[1:, 1]]))

    h, w = penalty.shape
    t0 = time.perf_counter()
    dist = dijkstra(
        octile_graph(penalty, res).tocsr(), directed=True, indices=s_cell[0] * w + s_cell[1]
    )
    dijkstra_s = time.perf_counter() - t0
    optimum = float(dist[g_cell[0] * w + g_cell[1]])

    t_ours, t_theirs = time_alternating(
        [
            lambda: sm.plan(start, goal),
            lambda: pyastar2d.astar_path(weights, s_cell, g_cell, allow_diagonal=True),
        ],
        args.runs,
    )
    ms_ours = (t_ours["ms_median"], t_ours["ms_min"], t_ours["ms_max"])
    ms_theirs = (t_theirs["ms_median"], t_theirs["ms_min"], t_theirs["ms_max"])

    result = {
        "benchmark": "astar",
        "machine": machine_info(),
        "map": {"name": "hospital_map()", "shape": [h, w], "resolution_m": res},
        "query": {
            "from": ra,
            "to": rb,
            "start_xy": list(start),
            "goal_xy": list(goal),
            "start_cell": list(map(int, s_cell)),
            "goal_cell": list(map(int, g_cell)),
            "euclidean_m": euclid,
            "chosen_as": "room pair with the highest nav_core path cost (all 171 pairs planned)",
        },
        "runs": args.runs,
        "optimum_octile_cost": optimum,
        "dijkstra_reference_s": dijkstra_s,
        "nav_core": {
            **t_ours,
            "expansions": int(expansions),
            "expansions_per_s": expansions / (ms_ours[0] / 1e3),
            "expansions_per_cpu_s": expansions / (t_ours["cpu_ms_median"] / 1e3),
            "reported_cost": float(cost),
            "path_length_m_cells": ours["length_m"],
            "path_length_m_with_endpoints": ours_full_len,
            "cost_octile_recomputed": ours["cost_octile"],
            "corner_cuts": ours["corner_cuts"],
            "path_cost_over_optimum": ours["cost_octile"] / optimum,
            "reported_cost_over_optimum": float(cost) / optimum,
        },
        "pyastar2d": {
            "version": "1.1.4",
            **t_theirs,
            "path_length_m_cells": theirs["length_m"],
            "own_cost_sum_of_weights": theirs_own_cost,
            "nav_core_path_in_pyastar2d_model": ours_in_their_model,
            "cost_octile": theirs["cost_octile"],
            "corner_cuts": theirs["corner_cuts"],
            "diagonal_moves": theirs["diagonal_moves"],
            "cost_over_optimum": theirs["cost_octile"] / optimum,
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    mi = result["machine"]
    print(
        f"A* {ra} -> {rb} ({euclid:.1f} m apart), grid {h}x{w} at {res} m, "
        f"{args.runs} runs, CPUs {mi['affinity']}, load {mi['loadavg_1_5_15'][0]:.2f}"
    )
    print()
    print(
        "| planner | ms/plan (median) | min-max ms | CPU ms/plan | path length [m] "
        "| path cost, octile model (f64) | / optimum | corner cuts |"
    )
    print("|---|---|---|---|---|---|---|---|")
    print(
        f"| nav_core (Rust) | {ms_ours[0]:.2f} | {ms_ours[1]:.2f}-{ms_ours[2]:.2f} "
        f"| {t_ours['cpu_ms_median']:.2f} "
        f"| {ours['length_m']:.2f} | {ours['cost_octile']:.4f} "
        f"| {ours['cost_octile'] / optimum:.6f} | {ours['corner_cuts']} |"
    )
    print(
        f"| pyastar2d 1.1.4 (C++) | {ms_theirs[0]:.2f} | {ms_theirs[1]:.2f}-{ms_theirs[2]:.2f} "
        f"| {t_theirs['cpu_ms_median']:.2f} "
        f"| {theirs['length_m']:.2f} | {theirs['cost_octile']:.4f} "
        f"| {theirs['cost_octile'] / optimum:.6f} | {theirs['corner_cuts']} |"
    )
    print()
    print(f"exact optimum (scipy Dijkstra on the same graph, float64): {optimum:.4f}")
    print(
        f"nav_core reports cost {float(cost):.4f} (f32 sum, {float(cost) / optimum - 1:+.1e} "
        f"relative), expanded {expansions} cells ({expansions / (ms_ours[0] / 1e3) / 1e6:.2f} "
        f"M/s wall, {expansions / (t_ours['cpu_ms_median'] / 1e3) / 1e6:.2f} M/s CPU); "
        f"pyastar2d's own cost (sum of weights entered) {theirs_own_cost:.1f} "
        f"(nav_core's path in that model: {ours_in_their_model:.1f}), "
        f"{theirs['diagonal_moves']} of {theirs['moves']} moves diagonal"
    )
    print(
        f"time ratio pyastar2d / nav_core = {ms_theirs[0] / ms_ours[0]:.2f} (wall), "
        f"{t_theirs['cpu_ms_median'] / t_ours['cpu_ms_median']:.2f} (CPU)"
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
