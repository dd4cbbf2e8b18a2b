"""nav_core's world beside IR-SIM 2.12 and PySocialForce 1.1.2, steps/s on one core, one run.

Every simulator runs in this one process, one after the other, at 10 Hz (0.1 s per step):

* nav_core ``World``, 20 pedestrians, 360-beam lidar (``{"lidar.n_beams": 360}``), 60x60
  costmap, in the built-in hospital and in an empty 20 x 20 m room (the scene the others get).
  A step is ``step(v, w)`` (drive, social forces, rapier2d with 2 substeps, lidar, costmap)
  plus reading the scan and the costmap.
* IR-SIM 2.12.0, headless (``irsim.make(..., headless=True)``: no figure, no window, no input
  devices; ``render`` is never called): a 20 x 20 m room walled by one linestring, a
  differential-drive robot (r 0.25 m) with a 360-beam, 360 degree, 10 m ``lidar2d``, and
  20 pedestrians as one obstacle group with IR-SIM's native group social-force behaviour
  (``group_behavior: sfm``; its ORCA needs the separate ``pyrvo`` package) wandering to random
  goals. A step is ``env.step(action)`` plus ``env.get_lidar_scan()``. With
  ``--irsim-hospital STEPS`` IR-SIM also runs in the hospital, given as its grid map
  (``obstacle_map``, the same 0.05 m cells): its lidar sees the walls (at a checked pose its
  nearest return was within 5 mm of nav_core's), but its social force only takes linestring
  walls, so there the pedestrians walk through walls; this row is about the cost of IR-SIM's
  lidar and collision checks on a grid map.
* PySocialForce 1.1.2: 20 pedestrians in the same walled room (the 4 walls as line obstacles),
  its default forces and config except ``step_width = 0.1`` s (set at the config's top level,
  where its ``PedState`` reads it; otherwise it steps 0.4 s); crowd only, no robot, no
  sensor. A step is ``Simulator.step()``; pedestrians that reach their goal get a new random
  one (numpy, inside the timed loop).

The robot drives ``(v, w) = (0.5 m/s, 0.3 rad/s)`` (a 1.67 m circle) wherever there is one;
every simulator is reset every 400 steps (resets timed apart; "with resets" includes them).
The machine may be shared, so the simulators take turns in rounds (a chunk of steps each, in
order, then again); each figure is the median over rounds and each ratio the median of the
per-round ratios. The first round warms up (numba compiles PySocialForce's kernels) and is
dropped. "steps per CPU-s" divides by the process's CPU time instead of wall time (the rate of
an unshared core); "CPU-s per s" is the share of a core the simulator got while timed.

Run on one core::

    taskset -c 0 python benchmarks/bench_baselines.py [--irsim-hospital 20]

Writes ``benchmarks/results/baselines.json``.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import statistics
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bench_world import (
    ACTION,
    CIRCLE_RADIUS,
    RESULTS,
    Case,
    machine_info,
    run_rounds,
    world_case,
)

ROOM_M = 20.0  # side of the open room [m]
N_PEDS = 20
N_BEAMS = 360
STEP_DOES = {
    "nav_core": f"robot + crowd + {N_BEAMS}-beam lidar + 60x60 costmap",
    "IR-SIM": f"robot + crowd (group SFM) + {N_BEAMS}-beam lidar",
    "PySocialForce": "crowd only",
}


class Sim:
    """A simulator under test: its timed case, where its pedestrians are, and labels."""

    def __init__(
        self, simulator: str, scene: str, case: Case, positions: Callable[[], Any], **meta: Any
    ) -> None:
        self.simulator, self.scene, self.case, self.positions = simulator, scene, case, positions
        self.meta = meta


def mean_speed(sim: Sim, n: int = 10) -> float:
    """Mean pedestrian speed over ``n`` steps of 0.1 s, from displacements [m/s] (a check that
    the crowd walks); run after the timing, so it does not disturb it."""
    p0 = np.asarray(sim.positions(), dtype=np.float64)
    for _ in range(n):
        sim.case.step()
    p1 = np.asarray(sim.positions(), dtype=np.float64)
    return float(np.mean(np.linalg.norm(p1 - p0, axis=1)) / (0.1 * n))


def nav_core_sim(scene: str, steps: int) -> Sim:
    """nav_core ``World`` with 20 pedestrians and 360 beams in the hospital or the room."""
    import nav_core

    config = {"lidar.n_beams": float(N_BEAMS)}
    if scene == "hospital":
        case, w = world_case(N_PEDS, steps, config=config)
    else:
        m = nav_core.empty_room(ROOM_M, ROOM_M)
        x, y = m.places["centre"]
        pose = (x, y - CIRCLE_RADIUS, 0.0)
        case, w = world_case(
            N_PEDS, steps, config=config, grid_map=m, pose=pose, goal=m.places["north_east"]
        )
    return Sim("nav_core", scene, case, lambda: w.pedestrians()[:, :2], n_beams=len(w.scan()))


def irsim_world(path: Path, scene: str) -> None:
    """Writes the IR-SIM world file: robot with lidar, 20 social-force pedestrians, and either the
    walled room (one linestring) or the hospital as an IR-SIM grid map (``obstacle_map`` image)."""
    if scene == "room":
        width = height = ROOM_M
        x, y = ROOM_M / 2, ROOM_M / 2
        walls: list[dict[str, Any]] = [
            {
                "shape": {
                    "name": "linestring",
                    "vertices": [[0, 0], [width, 0], [width, height], [0, height], [0, 0]],
                },
                "state": [0, 0, 0],
            }
        ]
        world_map: dict[str, Any] = {}
    else:
        from PIL import Image

        import nav_core

        m = nav_core.hospital_map()
        h, w = m.occupancy.shape
        width, height = w * m.resolution, h * m.resolution
        x, y = m.places["lobby"]
        # IR-SIM reads images top row = highest y, dark = occupied (it flips and transposes)
        img = np.where(np.flipud(m.obstacle_mask()), 0, 255).astype(np.uint8)
        png = path.with_name("hospital.png")
        Image.fromarray(img, "L").save(png)
        walls, world_map = [], {"obstacle_map": str(png), "mdownsample": 1}
    spread = {"range_low": [1, 1, -math.pi], "range_high": [width - 1, height - 1, math.pi]}
    world = {
        "world": {
            "height": float(height),
            "width": float(width),
            "step_time": 0.1,
            "sample_time": 0.1,
            "offset": [0, 0],
            "collision_mode": "unobstructed",  # nothing stops on contact (as in the others)
            "control_mode": "auto",
            **world_map,
        },
        "robot": [
            {
                "kinematics": {"name": "diff"},
                "shape": {"name": "circle", "radius": 0.25},
                "state": [float(x), float(y) - CIRCLE_RADIUS, 0.0],
                "goal": [float(width) - 1, float(height) - 1, 0.0],
                "vel_min": [-0.5, -1.5],
                "vel_max": [1.5, 1.5],
                "sensors": [
                    {
                        "name": "lidar2d",
                        "range_min": 0.0,
                        "range_max": 10.0,
                        "angle_range": 2 * math.pi,
                        "number": N_BEAMS,
                        "noise": False,
                    }
                ],
            }
        ],
        "obstacle": [
            {
                "number": N_PEDS,
                "distribution": {"name": "random", **spread},
                "kinematics": {"name": "omni"},
                "shape": {"name": "circle", "radius": 0.25},
                "group_behavior": {"name": "sfm", "vmax": 1.34, "wander": True, **spread},
                "vel_min": [-1.5, -1.5],
                "vel_max": [1.5, 1.5],
                "arrive_mode": "position",
                "goal_threshold": 0.3,
            },
            *walls,
        ],
    }
    path.write_text(yaml.safe_dump(world, sort_keys=False))


def irsim_sim(scene: str, steps: int, workdir: Path) -> Sim:
    """IR-SIM 2.12 headless, 20 pedestrians (group SFM) + 360-beam lidar, in ``scene``."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import irsim

    path = workdir / f"irsim_{scene}.yaml"
    irsim_world(path, scene)
    t0 = time.perf_counter()
    env = irsim.make(str(path), headless=True, log_level="ERROR", seed=0)
    build_s = time.perf_counter() - t0
    action = np.array([[ACTION[0]], [ACTION[1]]])
    peds = [o for o in env.obstacle_list if o.shape == "circle"]
    if len(peds) != N_PEDS:
        raise SystemExit(f"IR-SIM world has {len(peds)} circular obstacles, expected {N_PEDS}")

    def step() -> None:
        env.step(action)
        env.get_lidar_scan()

    return Sim(
        "IR-SIM " + irsim.__version__,
        scene,
        Case(f"IR-SIM {scene}", step, env.reset, steps),
        lambda: [p.state[:2, 0] for p in peds],
        n_beams=len(env.get_lidar_scan()["ranges"]),
        build_s=build_s,
    )


def pysocialforce_sim(steps: int, workdir: Path, seed: int = 0) -> Sim:
    """PySocialForce 1.1.2, 20 pedestrians in the walled room, crowd only."""
    # Importing pysocialforce opens ./file.log and sets the root logger to DEBUG: import it
    # from the scratch folder, then quiet the root logger (numba logs its compiler at DEBUG).
    cwd = Path.cwd()
    os.chdir(workdir)
    try:
        import pysocialforce as psf
    finally:
        os.chdir(cwd)
    logging.getLogger().setLevel(logging.WARNING)
    default = Path(psf.__file__).parent / "config" / "default.toml"
    # PedState reads ``step_width`` from the top level of the config (the ``[scene]`` entry is
    # not what it reads; without a top-level key it steps 0.4 s), so set it there, at 10 Hz.
    cfg = workdir / "psf.toml"
    cfg.write_text("step_width = 0.1\n" + default.read_text())
    s = ROOM_M
    walls = [[0, s, 0, 0], [s, s, 0, s], [0, s, s, s], [0, 0, 0, s]]  # (x0, x1, y0, y1)
    rng = np.random.default_rng(seed)
    sim: list[Any] = [None]

    def reset() -> None:
        pos = rng.uniform(1, s - 1, (N_PEDS, 2))
        goal = rng.uniform(1, s - 1, (N_PEDS, 2))
        speed = np.clip(rng.normal(1.34, 0.26, N_PEDS), 0.6, 2.0)  # also its desired speed
        d = goal - pos
        vel = d / np.linalg.norm(d, axis=1, keepdims=True) * speed[:, None]
        state = np.hstack([pos, vel, goal])
        sim[0] = psf.Simulator(state, groups=None, obstacles=walls, config_file=str(cfg))
        if sim[0].peds.step_width != 0.1:
            raise SystemExit(f"PySocialForce steps {sim[0].peds.step_width} s, expected 0.1 s")

    def step() -> None:
        sim[0].step()
        st = sim[0].peds.state
        arrived = np.linalg.norm(st[:, 0:2] - st[:, 4:6], axis=1) < 0.5
        if arrived.any():
            st[arrived, 4:6] = rng.uniform(1, s - 1, (int(arrived.sum()), 2))

    reset()
    return Sim(
        "PySocialForce 1.1.2",
        "room",
        Case("PySocialForce room", step, reset, steps),
        lambda: sim[0].peds.pos().copy(),
        n_beams=0,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nav-steps", type=int, default=2000, help="nav_core steps per round")
    ap.add_argument("--irsim-steps", type=int, default=100, help="IR-SIM steps per round")
    ap.add_argument("--psf-steps", type=int, default=400, help="PySocialForce steps per round")
    ap.add_argument(
        "--irsim-hospital",
        type=int,
        default=0,
        metavar="STEPS",
        help="also time IR-SIM in the hospital (grid map), STEPS per round (slow: ~2 steps/s)",
    )
    ap.add_argument("--rounds", type=int, default=5, help="rounds (the first is dropped)")
    ap.add_argument("--out", type=Path, default=RESULTS / "baselines.json")
    args = ap.parse_args()

    before = machine_info()
    if len(before["affinity"]) != 1:
        print(f"note: running on CPUs {before['affinity']}; use `taskset -c 0` for one core")
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        sims = [
            nav_core_sim("hospital", args.nav_steps),
            nav_core_sim("room", args.nav_steps),
            irsim_sim("room", args.irsim_steps, work),
            pysocialforce_sim(args.psf_steps, work),
        ]
        if args.irsim_hospital:
            sims.append(irsim_sim("hospital", args.irsim_hospital, work))
        t0 = time.perf_counter()
        run_rounds([sm.case for sm in sims], args.rounds)
        elapsed = time.perf_counter() - t0
        speeds = [mean_speed(sm) for sm in sims]

    ours, ours_room = sims[0].case, sims[1].case

    def ratio(a: Case, b: Case) -> float:
        """Median over timed rounds of a's rate / b's rate in the same round."""
        return statistics.median(x / y for x, y in zip(a.rates[1:], b.rates[1:], strict=True))

    rows = []
    for sm, speed in zip(sims, speeds, strict=True):
        r = sm.case.summary()
        r.update(simulator=sm.simulator, scene=sm.scene, n_pedestrians=N_PEDS, **sm.meta)
        r["ped_mean_speed"] = speed
        r["nav_core_hospital_over_this"] = ratio(ours, sm.case)
        r["nav_core_room_over_this"] = ratio(ours_room, sm.case)
        rows.append(r)
    result = {
        "benchmark": "baselines",
        "machine": before,
        "loadavg_after": [round(x, 2) for x in os.getloadavg()],
        "elapsed_s": elapsed,
        "rounds": args.rounds,
        "action": list(ACTION),
        "rows": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    print(
        f"{N_PEDS} pedestrians, 10 Hz, reset every 400 steps, CPUs {before['affinity']} "
        f"({before['cpu_model']}), load {before['loadavg_1_5_15']} before, "
        f"{result['loadavg_after']} after; median of {args.rounds - 1} rounds"
    )
    print()
    print(
        "| simulator | scene | what a step does | steps/s (median) | best | with resets "
        "| ped. speed [m/s] | nav_core hospital ÷ this | nav_core room ÷ this "
        "| steps per CPU-s | CPU-s per s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        what = next(v for k, v in STEP_DOES.items() if r["simulator"].startswith(k))
        if r["simulator"].startswith("IR-SIM") and r["scene"] == "hospital":
            what += " (grid map; crowd ignores it)"
        print(
            f"| {r['simulator']} | {r['scene']} | {what} | {r['steps_per_s_median']:.1f} "
            f"| {r['steps_per_s_best']:.1f} | {r['steps_per_s_with_resets']:.1f} "
            f"| {r['ped_mean_speed']:.2f} | {r['nav_core_hospital_over_this']:.1f} "
            f"| {r['nav_core_room_over_this']:.1f} | {r['steps_per_cpu_s_median']:.1f} "
            f"| {r['cpu_s_per_wall_s_median']:.2f} |"
        )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
