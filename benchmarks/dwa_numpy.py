"""Vectorised numpy DWA with the same sampling and cost as ``nav_core_planners`` (Rust).

A fair reference for the Rust planner: the same dynamic window, the same velocity samples
(window ends, zero, the current velocity), the same point spacing (``sim_dt``,
``sim_granularity`` at the window's fastest ``|v|``, ``angular_sim_granularity``), the same
ROS-scaled cost
``0.5 * path_distance_bias * d_path + 0.5 * goal_distance_bias * d_goal
+ resolution * occdist_scale * max_cost`` and the same legality rule (a point on a cell >= 253
is illegal; points off the map are ignored). Every trajectory is simulated at once with
broadcasting (the natural numpy way); the Rust planner instead simulates only the samples whose
end-point cost can still win, and its ``plan_exhaustive`` simulates all of them.

The scene is the Rust benchmark's (``rust/planners/tests/support/mod.rs``): a 2 m corridor that
bends left by 30 degrees, two people, a curved path, 60 x 60 cells at 0.1 m.

Usage (one core, as the Rust benchmark)::

    taskset -c 0 python benchmarks/dwa_numpy.py                 # reads criterion's estimates
    taskset -c 0 python benchmarks/dwa_numpy.py --rust-us 17.0  # or give the Rust time [us]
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


def dwa_numpy(
    costmap: np.ndarray,
    res: float,
    path: np.ndarray,
    goal: np.ndarray,
    velocity: tuple[float, float],
    cfg: DwaConfig,
) -> tuple[float, float, bool, float]:
    """One DWA decision: ``(v [m/s], w [rad/s], legal, best_cost)``."""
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

    # End-point terms: distance to the local path polyline and to the local goal.
    ex, ey = arc(t_end, v, w)
    seg_a = pts[:-1] if len(pts) > 1 else pts
    seg_d = (pts[1:] - pts[:-1]) if len(pts) > 1 else np.zeros_like(pts)
    l2 = np.sum(seg_d**2, axis=1)
    inv_l2 = np.where(l2 > 0, 1.0 / np.where(l2 > 0, l2, 1.0), 0.0).astype(F)
    qx = ex[:, None] - seg_a[None, :, 0]
    qy = ey[:, None] - seg_a[None, :, 1]
    u = np.clip((qx * seg_d[None, :, 0] + qy * seg_d[None, :, 1]) * inv_l2[None, :], 0.0, 1.0)
    rx = qx - u * seg_d[None, :, 0]
    ry = qy - u * seg_d[None, :, 1]
    d_path = np.sqrt((rx * rx + ry * ry).min(axis=1))
    d_goal = np.hypot(ex - local_goal[0], ey - local_goal[1])
    total = (
        F(0.5 * cfg.path_distance_bias) * d_path
        + F(0.5 * cfg.goal_distance_bias) * d_goal
        + F(res * cfg.occdist_scale) * max_cost
    )
    total = np.where(legal, total, np.inf)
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


# --- the benchmark scene (as rust/planners/tests/support/mod.rs) -----------------------------


def corridor_scene(size: int = 60, res: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """``(costmap uint8 (S, S), path (N, 2) float32)`` of the bending corridor with two people."""
    lethal = np.zeros((size, size), dtype=bool)
    half = 0.5 * size

    def hit(x: float, y: float) -> None:
        r, c = np.floor(half - x / res), np.floor(half - y / res)
        if 0 <= r < size and 0 <= c < size:
            lethal[int(r), int(c)] = True

    def wall(a: tuple[float, float], b: tuple[float, float]) -> None:
        n = int(np.ceil(np.hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * res))) + 1
        for i in range(n + 1):
            s = i / n
            hit(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]))

    def ring(cx: float, cy: float, radius: float) -> None:
        n = int(np.ceil(2 * np.pi * radius / (0.5 * res))) + 4
        for i in range(n):
            a = i / n * 2 * np.pi
            hit(cx + radius * np.cos(a), cy + radius * np.sin(a))

    bend = np.deg2rad(30.0)
    c, s = np.cos(bend), np.sin(bend)
    wall((-3.0, 1.0), (1.5, 1.0))
    wall((1.5, 1.0), (1.5 + 3 * c, 1.0 + 3 * s))
    wall((-3.0, -1.0), (1.5, -1.0))
    wall((1.5, -1.0), (1.5 + 3 * c, -1.0 + 3 * s))
    ring(1.2, -0.45, 0.2)
    ring(2.4, 0.9, 0.2)

    rr, cc = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    centres = np.stack([(half - rr - 0.5) * res, (half - cc - 0.5) * res], axis=-1).reshape(-1, 2)
    hits = centres[lethal.reshape(-1)]
    d = np.sqrt(((centres[:, None, :] - hits[None, :, :]) ** 2).sum(-1)).min(axis=1)
    cost = np.where(d <= 0.5, 252.0 * np.exp(-10.0 * (d - 0.25)), 0.0).astype(np.uint8)
    cost[d <= 0.25] = 253
    cost[lethal.reshape(-1)] = 254

    dist = np.arange(61) * 0.1
    path = np.where(
        (dist <= 1.5)[:, None],
        np.stack([dist, 0.25 * np.sin(np.pi * dist / 1.5)], axis=1),
        np.stack([1.5 + (dist - 1.5) * c, (dist - 1.5) * s], axis=1),
    )
    return cost.reshape(size, size), path.astype(F)


def criterion_us(target_dir: Path, name: str) -> float | None:
    """Mean time [us] of criterion benchmark ``name``, or None if it has not been run."""
    est = target_dir / "criterion" / name / "new" / "estimates.json"
    if not est.exists():
        return None
    return json.loads(est.read_text())["mean"]["point_estimate"] / 1e3


def main() -> None:
    """Times the numpy DWA on the benchmark scene and prints the ratio to the Rust time."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rust-us", type=float, default=None, help="Rust time per decision [us]")
    ap.add_argument(
        "--target-dir",
        type=Path,
        default=Path(os.environ.get("CARGO_TARGET_DIR", "target")),
        help="cargo target dir holding criterion/ (default $CARGO_TARGET_DIR or ./target)",
    )
    ap.add_argument("--repeats", type=int, default=200, help="decisions timed per velocity")
    ap.add_argument(
        "--costmap",
        type=Path,
        default=None,
        help="raw 60x60 uint8 costmap to use instead of this script's scene (e.g. one dumped by "
        "the Rust side, for a bit-exact cross-check of the decisions)",
    )
    args = ap.parse_args()

    costmap, path = corridor_scene()
    if args.costmap is not None:
        costmap = np.fromfile(args.costmap, dtype=np.uint8).reshape(60, 60)
    goal = path[20]
    cfg = DwaConfig()
    print(f"numpy {np.__version__}, scene 60x60 @ 0.1 m, {cfg.v_samples}x{cfg.w_samples} samples")
    for name, vel in [("corridor_cruise", (0.8, 0.1)), ("corridor_start", (0.0, 0.0))]:
        result = dwa_numpy(costmap, 0.1, path, goal, vel, cfg)
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            dwa_numpy(costmap, 0.1, path, goal, vel, cfg)
            times.append(time.perf_counter() - t0)
        ms = 1e3 * float(np.median(times))
        print(
            f"{name} v0={vel}: (v, w, legal, cost) = "
            f"({result[0]:.4f}, {result[1]:.4f}, {result[2]}, {result[3]:.4f}); "
            f"numpy median {ms:.3f} ms/decision (min {1e3 * min(times):.3f})"
        )
        for kind in ("decision", "exhaustive"):
            rust = args.rust_us
            source = "--rust-us"
            if rust is None:
                rust = criterion_us(args.target_dir, f"dwa_{kind}_{name}")
                source = f"criterion dwa_{kind}_{name}"
            if rust is not None:
                ratio = ms * 1e3 / rust
                print(f"    Rust {rust:.2f} us ({source}): numpy / Rust = {ratio:.0f}x")
            if args.rust_us is not None:
                break


if __name__ == "__main__":
    main()
