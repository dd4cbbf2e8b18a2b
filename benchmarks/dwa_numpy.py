"""Vectorised numpy DWA with the same sampling and scoring as ``nav_core_planners`` (Rust).

A fair reference for the Rust planner: the same dynamic window, the same velocity samples
(window ends, zero, the current velocity), the same point spacing (``sim_dt``,
``sim_granularity`` at the window's fastest ``|v|``, ``angular_sim_granularity``), the same
ROS-scaled cost ``0.5 * path_distance_bias * d_path + 0.5 * goal_distance_bias * d_goal
+ resolution * occdist_scale * max_cost`` scored at each trajectory's end and at its forward
point, with ``d_path`` and ``d_goal`` grid distances that go around obstacles (8-connected,
steps 5 and 7 per cell, no corner cutting: ROS MapGrid's wavefront), and the same legality rule
(a point on a cell >= 253 is illegal; points off the map are ignored). Every trajectory is
simulated at once with broadcasting and the grid distances come from a vectorised relaxation
repeated until nothing changes (the natural numpy ways); the Rust planner simulates only the
samples whose end-point cost can still win and stops its waves once every queried cell is final.

The scenes are the 100 decisions recorded inside the hospital env
(``benchmarks/data/dwa_scenes.bin``, written by ``benchmarks/record_dwa_scenes.py``), the
same ones criterion's ``dwa_decision_hospital_scenes_x100`` times.

Usage (one core, as the Rust benchmark)::

    taskset -c 0 python benchmarks/dwa_numpy.py                 # reads criterion's estimates
    taskset -c 0 python benchmarks/dwa_numpy.py --rust-us 60.0  # or give the Rust time [us]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # (after the thread settings above)

F = np.float32
INSCRIBED = 253


@dataclass(frozen=True)
class DwaConfig:
    """The Rust ``DwaConfig`` defaults (units as there)."""

    v_min: float = 0.0  # [m/s]
    v_max: float = 1.5  # [m/s]
    w_max: float = 1.5  # [rad/s]
    acc_v: float = 2.5  # [m/s^2]
    acc_w: float = 3.2  # [rad/s^2]
    sim_time: float = 1.7  # [s]
    sim_dt: float = 0.1  # [s]
    sim_granularity: float = 0.05  # [m]
    angular_sim_granularity: float = 0.1  # [rad]
    control_period: float = 0.1  # [s]
    v_samples: int = 20
    w_samples: int = 40
    path_distance_bias: float = 32.0
    goal_distance_bias: float = 24.0
    occdist_scale: float = 0.01
    forward_point_distance: float = 0.325  # [m]


def window(x: float, dx: float, lo: float, hi: float) -> tuple[float, float]:
    """``[x - dx, x + dx]`` clipped to ``[lo, hi]``, collapsed onto the nearest limit if empty."""
    a, b = max(x - dx, lo), min(x + dx, hi)
    if a <= b:
        return a, b
    c = min(max(x, lo), hi)
    return c, c


def samples(lo: float, hi: float, n: int, current: float) -> list[float]:
    """``n`` evenly spaced values with both ends, plus zero and ``current`` when inside."""
    if hi - lo <= 1e-6:
        return [lo]
    step = F(hi - lo) / F(n - 1)
    out = [float(F(lo) + step * F(i)) for i in range(n - 1)] + [hi]
    if lo < 0.0 < hi:
        out.append(0.0)
    if lo < current < hi:
        out.append(current)
    return out


def dedup(values: list[float]) -> list[float]:
    """Drops values within 1e-6 of the previous kept one (input sorted)."""
    out: list[float] = []
    for x in values:
        if not out or abs(x - out[-1]) > 1e-6:
            out.append(x)
    return out


def local_path(costmap: np.ndarray, res: float, path: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The on-map prefix of ``path``, decimated to points >= one cell apart (as Rust)."""
    size = costmap.shape[0]
    if len(path) == 0:
        return goal[None, :].astype(F)
    half = 0.5 * size
    r = half - path[:, 0] / res
    c = half - path[:, 1] / res
    inside = (r >= 0) & (r < size) & (c >= 0) & (c < size)
    k = len(path) if inside.all() else int(np.argmin(inside))
    local = path[:k] if k > 0 else path
    kept = [local[0]]
    for i in range(1, len(local)):
        p = local[i]
        if i + 1 == len(local) or float(np.sum((p - kept[-1]) ** 2)) >= res * res:
            kept.append(p)
    return np.asarray(kept, dtype=F)


UNREACHED = np.iinfo(np.int32).max // 2


def cells(size: int, res: float, pts: np.ndarray) -> np.ndarray:
    """Flat indices of the map cells holding the on-map points of ``pts``."""
    r = np.floor(F(0.5 * size) - pts[:, 0] / F(res))
    c = np.floor(F(0.5 * size) - pts[:, 1] / F(res))
    on = (r >= 0) & (r < size) & (c >= 0) & (c < size)
    return (r[on] * size + c[on]).astype(np.intp)


def wave(costmap: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Grid distances (5 per straight step, 7 per diagonal step) from ``seeds`` over cells below
    253, 8-connected without corner cutting; ``UNREACHED`` where no path leads. Relaxes every
    cell from its 8 neighbours at once, until nothing changes (Bellman-Ford on the grid)."""
    size = costmap.shape[0]
    free = np.zeros((size + 2, size + 2), dtype=bool)
    free[1:-1, 1:-1] = costmap < INSCRIBED
    d = np.full((size + 2, size + 2), UNREACHED, dtype=np.int32)
    d[1 + seeds // size, 1 + seeds % size] = 0
    inner = free[1:-1, 1:-1]

    def at(a: np.ndarray, dr: int, dc: int) -> np.ndarray:
        """``a`` at (r + dr, c + dc) for every inner cell (r, c)."""
        return a[1 + dr : size + 1 + dr, 1 + dc : size + 1 + dc]

    moves = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
    # A diagonal step from the neighbour needs both cells beside it free (no corner cutting).
    allowed = {
        (dr, dc): inner if 0 in (dr, dc) else inner & at(free, dr, 0) & at(free, 0, dc)
        for dr, dc in moves
    }
    while True:
        best = d[1:-1, 1:-1].copy()
        for dr, dc in moves:
            step = 5 if 0 in (dr, dc) else 7
            cand = np.where(allowed[(dr, dc)], at(d, dr, dc) + step, UNREACHED)
            np.minimum(best, cand, out=best)
        if np.array_equal(best, d[1:-1, 1:-1]):
            return best
        d[1:-1, 1:-1] = best


def dwa_numpy(
    costmap: np.ndarray,
    res: float,
    path: np.ndarray,
    goal: np.ndarray,
    velocity: tuple[float, float],
    cfg: DwaConfig,
    scores: list[np.ndarray] | None = None,
) -> tuple[float, float, bool, float]:
    """One DWA decision: ``(v [m/s], w [rad/s], legal, best_cost)``. With ``scores`` (a list)
    it also receives ``[v, w, total]`` of every sample (``inf`` when illegal)."""
    size = costmap.shape[0]
    pts = local_path(costmap, res, path, goal)
    local_goal = pts[-1]
    v_lo, v_hi = window(velocity[0], cfg.acc_v * cfg.control_period, cfg.v_min, cfg.v_max)
    w_lo, w_hi = window(velocity[1], cfg.acc_w * cfg.control_period, -cfg.w_max, cfg.w_max)
    vs = dedup(sorted(samples(v_lo, v_hi, cfg.v_samples, velocity[0]), reverse=True))
    ws = dedup(sorted(samples(w_lo, w_hi, cfg.w_samples, velocity[1]), key=lambda w: (abs(w), w)))
    v = np.repeat(np.asarray(vs, dtype=F), len(ws))  # tie-breaking order: v-major
    w = np.tile(np.asarray(ws, dtype=F), len(vs))
    t_end = F(cfg.sim_time)

    # Points k = 1..n on the exact unicycle arc; all v of one w share the time grid (spacing set
    # by the window's fastest |v|), padded to the longest.
    v_abs_max = F(max(abs(v_lo), abs(v_hi)))
    n = np.maximum.reduce(
        [
            np.full(v.shape, np.ceil(F(cfg.sim_time) / F(cfg.sim_dt)), dtype=F),
            np.full(v.shape, np.ceil(v_abs_max * t_end / F(cfg.sim_granularity)), dtype=F),
            np.ceil(np.abs(w) * t_end / F(cfg.angular_sim_granularity)),
            np.ones(v.shape, dtype=F),
        ]
    )
    k = np.arange(1, int(n.max()) + 1, dtype=F)[None, :]
    t = k / n[:, None] * t_end
    valid = k <= n[:, None]

    def arc(tt: np.ndarray, vv: np.ndarray, ww: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        half = 0.5 * ww * tt
        r = vv * tt * np.sinc(half / np.pi)  # np.sinc(x) = sin(pi x) / (pi x)
        return r * np.cos(half), r * np.sin(half)

    px, py = arc(t, v[:, None], w[:, None])
    rows = np.floor(0.5 * size - px / F(res))
    cols = np.floor(0.5 * size - py / F(res))
    on_map = valid & (rows >= 0) & (rows < size) & (cols >= 0) & (cols < size)
    idx = np.where(on_map, rows * size + cols, 0).astype(np.intp)
    cost = np.where(on_map, costmap.reshape(-1)[idx], 0)
    legal = ~(cost >= INSCRIBED).any(axis=1)
    max_cost = cost.max(axis=1).astype(F)

    # End-point terms at the end pose and at its forward point, from grid distances.
    half_end = F(0.5) * w * t_end
    sa, ca = np.sin(half_end), np.cos(half_end)
    small = np.abs(half_end) < F(1e-3)
    sinc = np.where(small, F(1) - half_end * half_end / F(6), sa / np.where(small, F(1), half_end))
    r_end = v * t_end * sinc
    ex, ey = r_end * ca, r_end * sa
    fwd = F(cfg.forward_point_distance)
    fx, fy = ex + fwd * (ca * ca - sa * sa), ey + fwd * (F(2) * ca * sa)
    d_path = wave(costmap, cells(size, res, pts))
    d_goal = wave(costmap, cells(size, res, local_goal[None, :]))
    kp, kg = F(0.5 * cfg.path_distance_bias * res), F(0.5 * cfg.goal_distance_bias * res)

    def end_cost(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        rr = np.floor(F(0.5 * size) - x / F(res))
        cc = np.floor(F(0.5 * size) - y / F(res))
        on = (rr >= 0) & (rr < size) & (cc >= 0) & (cc < size)
        i = np.where(on, rr * size + cc, 0).astype(np.intp)
        dp, dg = d_path.reshape(-1)[i], d_goal.reshape(-1)[i]
        grid = np.where(
            (dp < UNREACHED) & (dg < UNREACHED),
            kp * (dp / F(5)) + kg * (dg / F(5)),
            np.inf,
        )
        straight = kg / F(res) * np.hypot(x - local_goal[0], y - local_goal[1])
        return np.where(on, grid, straight).astype(F)

    total = end_cost(ex, ey) + end_cost(fx, fy) + F(res * cfg.occdist_scale) * max_cost
    total = np.where(legal, total, np.inf)
    if scores is not None:
        scores[:] = [v, w, total]
    best = int(np.argmin(total))  # first minimum: the tie-breaking order
    if np.isfinite(total[best]):
        return float(v[best]), float(w[best]), True, float(total[best])

    # Escape: rotate in place toward the path if the robot's cell is legal, else stop.
    own = costmap[min(size // 2, size - 1), min(size // 2, size - 1)]
    far = [p for p in pts if float(p @ p) >= 0.25]
    target = far[0] if far else local_goal
    bearing = float(np.arctan2(target[1], target[0]))
    w_cmd = 0.0
    if own < INSCRIBED and abs(bearing) > 1e-3:
        w_cmd = min(max(np.sign(bearing) * cfg.w_max, w_lo), w_hi)
    return 0.0, float(w_cmd), False, float("inf")


# --- the recorded scenes ------------------------------------------------------------------

SCENES = Path(__file__).with_name("data") / "dwa_scenes.bin"


@dataclass(frozen=True)
class Scene:
    """One DWA decision recorded in the hospital env."""

    costmap: np.ndarray  # (S, S) uint8
    path: np.ndarray  # (N, 2) float32, robot frame [m]
    goal: np.ndarray  # (2,) float32, robot frame [m]
    velocity: tuple[float, float]  # (v, w)


def load_scenes(path: Path = SCENES) -> tuple[list[Scene], float]:
    """The scenes of ``path`` (layout in ``record_dwa_scenes.py``) and their resolution [m]."""
    raw = path.read_bytes()
    if raw[:8] != b"DWASCN01":
        raise ValueError(f"{path}: not a DWA scene file (bad magic {raw[:8]!r})")
    n, size = np.frombuffer(raw, "<u4", 2, 8)
    res = float(np.frombuffer(raw, "<f4", 1, 16)[0])
    at, scenes = 20, []
    for _ in range(int(n)):
        k = int(np.frombuffer(raw, "<u4", 1, at)[0])
        head = np.frombuffer(raw, "<f4", 4, at + 4)
        pts = np.frombuffer(raw, "<f4", 2 * k, at + 20).reshape(k, 2)
        at += 20 + 8 * k
        costmap = np.frombuffer(raw, np.uint8, int(size) * int(size), at).reshape(size, size)
        at += int(size) * int(size)
        scenes.append(Scene(costmap, pts, head[2:4].copy(), (float(head[0]), float(head[1]))))
    return scenes, res


def compare_with_rust(scenes: list[Scene], res: float, cfg: DwaConfig) -> list[str]:
    """Per scene, how the numpy decision compares with the Rust planner's (``nav_core``):
    ``"same"`` (v, w), an equal-cost ``"tie"`` broken the other way (numpy scores Rust's choice
    the same up to f32 rounding of sums of quantised grid distances), or ``"differs"``."""
    from nav_core import _core  # the Rust planner

    verdicts = []
    for sc in scenes:
        scores: list[np.ndarray] = []
        v, w, legal, cost = dwa_numpy(sc.costmap, res, sc.path, sc.goal, sc.velocity, cfg, scores)
        rv, rw, rlegal = _core.dwa_plan(
            sc.costmap, sc.path, tuple(sc.goal), sc.velocity, resolution=res
        )
        if legal != rlegal:
            verdicts.append("differs")
        elif abs(v - rv) < 1e-5 and abs(w - rw) < 1e-5:
            verdicts.append("same")
        else:
            vs, ws, total = scores
            j = int(np.argmin(np.abs(vs - rv) + np.abs(ws - rw)))
            tie = np.isclose(total[j], cost, rtol=1e-5, atol=1e-5)
            verdicts.append("tie" if tie else "differs")
    return verdicts


def criterion_us(target_dir: Path, name: str) -> float | None:
    """Mean time [us] of criterion benchmark ``name``, or None if it has not been run."""
    est = target_dir / "criterion" / name / "new" / "estimates.json"
    if not est.exists():
        return None
    return json.loads(est.read_text())["mean"]["point_estimate"] / 1e3


def main() -> None:
    """Times the numpy DWA on the recorded scenes and prints the ratio to the Rust time."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rust-us", type=float, default=None, help="Rust time per decision [us]")
    ap.add_argument(
        "--target-dir",
        type=Path,
        default=Path(os.environ.get("CARGO_TARGET_DIR", "target")),
        help="cargo target dir holding criterion/ (default $CARGO_TARGET_DIR or ./target)",
    )
    ap.add_argument("--repeats", type=int, default=3, help="passes over the scenes")
    args = ap.parse_args()

    scenes, res = load_scenes()
    cfg = DwaConfig()
    verdicts = compare_with_rust(scenes, res, cfg)
    same, ties = verdicts.count("same"), verdicts.count("tie")
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for sc in scenes:
            dwa_numpy(sc.costmap, res, sc.path, sc.goal, sc.velocity, cfg)
        times.append((time.perf_counter() - t0) / len(scenes))
    ms = 1e3 * min(times)
    print(
        f"numpy {np.__version__}, {len(scenes)} recorded hospital scenes, "
        f"{cfg.v_samples}x{cfg.w_samples} samples: same (v, w) as Rust in {same}/{len(scenes)}, "
        f"an equal-cost tie in {ties}; "
        f"numpy {ms:.2f} ms/decision (best of {args.repeats} passes)"
    )
    for kind in ("decision", "exhaustive"):
        rust_us = args.rust_us
        source = "--rust-us"
        if rust_us is None:
            est = criterion_us(args.target_dir, f"dwa_{kind}_hospital_scenes_x100")
            rust_us = None if est is None else est / 100.0
            source = f"criterion dwa_{kind}_hospital_scenes_x100 / 100"
        if rust_us is not None:
            print(f"    Rust {rust_us:.1f} us ({source}): numpy / Rust = {ms * 1e3 / rust_us:.0f}x")
        if args.rust_us is not None:
            break


if __name__ == "__main__":
    main()
