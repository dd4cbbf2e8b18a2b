"""The pedestrian models (``crowd.model``: social_force, ttc, orca) in a corridor.

(a) Contacts per 100 people passing a stopped robot: a 24 m x 2.4 m corridor, the robot
    standing in its middle, ``--flow`` people at a time walking through it (half each way);
    each who reaches the far end counts as one passage and starts again at its own end. A
    passage with a contact is one during which the person's disc touched the robot's
    (centre distance < radii sum + 1 cm).
(b) Speed-density: a 20 m x 3 m corridor made periodic (a person past x = 18.5 m reappears
    1.5 m from the start, same y and velocity), N people walking +x; after a warm-up, the
    mean x velocity and the density in the middle 10 m, beside Weidmann (1993):
    v(rho) = 1.34 (1 - exp(-1.913 (1/rho - 1/5.4))).

Writes docs/crowd/speed_density.png and prints the tables (docs/crowd.md holds a run).
``--compare KEY=VALUE ...`` runs both parts again with those settings on top (the headway
rule: ``--compare crowd.headway.time=0.9 crowd.headway.min_gap=0.1``), drawn beside the
first curves, with each curve's largest distance from Weidmann's.
Usage: python benchmarks/bench_crowd_models.py [--passes 100] [--quick] [--compare K=V ...]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

import nav_core
from nav_core._core import crowd_models

ROBOT_R = 0.25
PED_R = 0.25
EXTRA: dict[str, float] = {}  # --set overrides for every world
COMPARE: dict[str, float] = {}  # --compare overrides, on for the second set of runs


def world_config(model: str) -> dict[str, Any]:
    """The engine overrides of every world here: ``crowd.model`` (a string), ``--set`` and,
    in a second run, ``--compare``."""
    return {"crowd.model": model, **EXTRA, **COMPARE}


def parse_settings(items: list[str]) -> dict[str, float]:
    out = {}
    for kv in items:
        k, v = kv.split("=", 1)
        out[k] = float(v)
    return out


def weidmann(rho: np.ndarray) -> np.ndarray:
    """Weidmann's (1993) speed [m/s] at density rho [1/m^2]."""
    v0, gamma, rho_max = 1.34, 1.913, 5.4
    return np.maximum(v0 * (1.0 - np.exp(-gamma * (1.0 / rho - 1.0 / rho_max))), 0.0)


def passing(model: str, passes: int, flow: int, seed: int) -> dict[str, float]:
    """Contacts per 100 people passing a stopped robot in a corridor (see the module doc)."""
    length, width = 24.0, 2.4
    grid = nav_core.empty_room(length, width, resolution=0.05)
    x0, y0 = 0.2, 0.2  # interior origin (empty_room's walls)
    robot = (x0 + length / 2, y0 + width / 2)
    w = nav_core.World(grid, n_pedestrians=flow, seed=seed, config=world_config(model))
    w.reset(robot_pose=(robot[0], robot[1], 0.0), goal=(robot[0] + 1.0, robot[1]))
    rng = np.random.default_rng(seed)
    speeds = w.desired_speeds()
    start_x = (x0 + 0.6, x0 + length - 0.6)
    exit_x = (x0 + length - 1.5, x0 + 1.5)

    def spawn(i: int, positions: np.ndarray) -> None:
        d = i % 2  # 0: walks +x, 1: walks -x
        for k in range(200):
            x = start_x[d] + (1 if d == 0 else -1) * rng.uniform(0.0, 0.5 + 0.05 * k)
            y = rng.uniform(y0 + 0.45, y0 + width - 0.45)
            others = np.delete(positions, i, axis=0)
            if len(others) == 0 or np.min(np.hypot(others[:, 0] - x, others[:, 1] - y)) > 0.8:
                break
        v = speeds[i] * (1 if d == 0 else -1)
        goal = (start_x[1 - d], y)
        w.set_pedestrian(i, (x, y), (v, 0.0), goal=goal)
        positions[i] = (x, y)
        touched[i] = False
        started[i] = w.time

    touched = np.zeros(flow, bool)
    started = np.zeros(flow)
    pos = np.full((flow, 2), -100.0)
    for i in range(flow):
        spawn(i, pos)
    done = with_contact = timeouts = 0
    steps = 0
    while done < passes:
        w.step(0.0, 0.0)
        steps += 1
        p = w.pedestrians()
        pos = p[:, :2].copy()
        near = np.hypot(p[:, 0] - robot[0], p[:, 1] - robot[1]) < ROBOT_R + PED_R + 0.01
        touched |= near
        for i in range(flow):
            d = i % 2
            out = p[i, 0] > exit_x[0] if d == 0 else p[i, 0] < exit_x[1]
            if out or w.time - started[i] > 60.0:
                if out:
                    done += 1
                    with_contact += int(touched[i])
                else:
                    timeouts += 1
                spawn(i, pos)
    return {
        "passes": done,
        "with_contact": with_contact,
        "per_100": 100.0 * with_contact / done,
        "timeouts": timeouts,
        "sim_s": w.time,
    }


def speed_density(
    model: str, rho: float, seed: int, warmup: float, measure: float
) -> tuple[float, float]:
    """(measured density [1/m^2], mean x speed [m/s]) in a periodic corridor (module doc)."""
    length, width = 20.0, 3.0
    x0, y0 = 0.2, 0.2
    lo, hi = x0 + 1.5, x0 + length - 1.5  # the periodic span
    n = max(1, round(rho * (hi - lo) * (width - 0.2)))
    # The corridor, and above it (a wall between, open only past the far end of the periodic
    # span, where nobody walks) a hall where the world first spawns its people (1 m apart)
    # and where the robot is parked.
    res = 0.05
    room = nav_core.empty_room(length, width + 0.2 + 22.0, resolution=res)
    occ = room.occupancy.copy()
    r0, r1 = round((y0 + width) / res), round((y0 + width + 0.2) / res)
    occ[r0:r1, : round((x0 + length - 1.0) / res)] = 100
    grid = nav_core.GridMap(occupancy=occ, resolution=res, origin=room.origin, places=room.places)
    w = nav_core.World(grid, n_pedestrians=n, seed=seed, config=world_config(model))
    hall = (x0 + length / 2, y0 + width + 12.0)
    w.reset(robot_pose=(hall[0], hall[1], 0.0), goal=(hall[0] + 1.0, hall[1]))
    rng = np.random.default_rng(seed)
    # A jittered lattice over the span at the wanted density.
    span_w = width - 0.6
    cols = max(1, round(math.sqrt(n * (hi - lo) / span_w)))
    rows = math.ceil(n / cols)
    dx, dy = (hi - lo) / cols, span_w / max(rows, 1)
    goal_x = x0 + length - 0.3
    for i in range(n):
        r, c = divmod(i, cols)
        x = lo + (c + 0.5) * dx + rng.uniform(-0.05, 0.05) * dx
        y = y0 + 0.3 + (r + 0.5) * dy + rng.uniform(-0.05, 0.05) * dy
        w.set_pedestrian(i, (x, y), (0.0, 0.0), goal=(goal_x, y))
    dt = float(nav_core.default_config()["timing.control_period"])
    speeds, counts = [], []
    m_lo, m_hi = x0 + 5.0, x0 + 15.0
    area = (m_hi - m_lo) * (width - 0.2)
    for k in range(round((warmup + measure) / dt)):
        w.step(0.0, 0.0)
        p = w.pedestrians()
        for i in map(int, np.flatnonzero(p[:, 0] > hi)):
            x = p[i, 0] - (hi - lo)
            w.set_pedestrian(
                int(i),
                (float(x), float(p[i, 1])),
                (float(p[i, 2]), float(p[i, 3])),
                goal=(goal_x, float(p[i, 1])),
            )
        if k % 40 == 0:  # keep everyone heading +x (no re-planning to a random place)
            for i in range(n):
                if p[i, 0] <= hi:
                    w.set_pedestrian(
                        i,
                        (float(p[i, 0]), float(p[i, 1])),
                        (float(p[i, 2]), float(p[i, 3])),
                        goal=(goal_x, float(p[i, 1])),
                    )
        if k * dt >= warmup:
            inside = (p[:, 0] >= m_lo) & (p[:, 0] <= m_hi)
            counts.append(inside.sum())
            if inside.any():
                speeds.append(float(np.mean(p[inside, 2])))
    return float(np.mean(counts)) / area, float(np.mean(speeds))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--passes", type=int, default=100)
    ap.add_argument("--flow", type=int, default=8, help="people in the corridor at a time")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=5, help="passing runs (seeds seed..seed+n-1)")
    ap.add_argument("--no-density", action="store_true", help="only (a)")
    ap.add_argument("--quick", action="store_true", help="fewer densities, shorter runs")
    ap.add_argument("--out", type=Path, default=Path("docs/crowd/speed_density.png"))
    ap.add_argument("--models", nargs="*", default=crowd_models())
    ap.add_argument("--rhos", nargs="*", type=float, help="densities of (b) [1/m^2]")
    ap.add_argument("--no-passing", action="store_true", help="only (b)")
    ap.add_argument(
        "--compare",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="settings of a second run of both parts, drawn beside the first",
    )
    ap.add_argument(
        "--set",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="engine overrides for every world (e.g. crowd.ttc.margin=0.2)",
    )
    args = ap.parse_args()
    EXTRA.update(parse_settings(args.set))
    compare = parse_settings(args.compare)
    runs = [("", {})] + ([(" " + " ".join(args.compare), compare)] if compare else [])
    if not args.no_passing:
        for label, settings in runs:
            COMPARE.clear()
            COMPARE.update(settings)
            contacts_table(args, label)
    if args.no_density:
        return
    curves = {}
    for label, settings in runs:
        COMPARE.clear()
        COMPARE.update(settings)
        curves.update(density_curves(args, label))
    plot(args, curves)


def contacts_table(args: argparse.Namespace, label: str) -> None:
    seeds = range(args.seed, args.seed + args.seeds)
    print(
        "(a) contacts per 100 people passing a stopped robot (corridor 24 m x 2.4 m, "
        f"{args.flow} people at a time, {args.passes} passages per seed, seeds {list(seeds)})"
    )
    print("| model | passages | with contact | per 100 | per 100, each seed | timeouts (60 s) |")
    print("|---|---|---|---|---|---|")
    for m in args.models:
        runs = [passing(m, args.passes, args.flow, s) for s in seeds]
        done = sum(r["passes"] for r in runs)
        hit = sum(r["with_contact"] for r in runs)
        each = ", ".join(f"{r['per_100']:.0f}" for r in runs)
        timeouts = sum(r["timeouts"] for r in runs)
        print(
            f"| {m}{label} | {done} | {hit} | {100.0 * hit / done:.2f} | {each} | {timeouts} |",
            flush=True,
        )


def density_curves(args: argparse.Namespace, label: str) -> dict[str, list[tuple[float, float]]]:
    rhos = args.rhos or (
        [0.5, 1.5, 2.5, 3.5] if args.quick else [0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
    )
    warmup, measure = (10.0, 10.0) if args.quick else (20.0, 30.0)
    print(f"\n(b) speed-density{label}, periodic corridor 17 m x 3 m (measured in the middle 10 m)")
    print("| model | " + " | ".join(f"rho {r}" for r in rhos) + " | largest off Weidmann |")
    print("|---|" + "---|" * (len(rhos) + 1))
    curves = {}
    for m in args.models:
        pts = [speed_density(m, r, args.seed, warmup, measure) for r in rhos]
        curves[m + label] = pts
        off = max(abs(v - weidmann(np.array([d]))[0]) for d, v in pts)
        print(
            f"| {m}{label} | "
            + " | ".join(f"{d:.2f}: {v:.2f}" for d, v in pts)
            + f" | {off:.2f} m/s |",
            flush=True,
        )
    print(
        "| Weidmann | "
        + " | ".join(f"{d:.2f}: {weidmann(np.array([d]))[0]:.2f}" for d, _ in pts)
        + " |"
    )
    return curves


def plot(args: argparse.Namespace, curves: dict[str, list[tuple[float, float]]]) -> None:
    grid = np.linspace(0.2, 5.4, 200)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(grid, weidmann(grid), "k-", lw=2, label="Weidmann (1993)")
    colours = ["C0", "C1", "C2", "C3", "C4"]
    for m, marker, colour in zip(args.models, "osd^v", colours, strict=False):
        for name, v in curves.items():
            if name.split(" ")[0] != m:
                continue
            d, speed = zip(*v, strict=True)
            again = name != m  # the --compare run: solid, beside the dashed first run
            ax.plot(d, speed, marker=marker, ls="-" if again else "--", color=colour,
                    mfc=colour if again else "none", label=name.replace("crowd.", ""))  # fmt: skip
    ax.set_xlabel("density [1/m$^2$]")
    ax.set_ylabel("mean speed [m/s]")
    ax.set_xlim(0, 5.5)
    ax.set_ylim(0, 1.6)
    ax.set_title("Corridor speed-density per crowd.model")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
