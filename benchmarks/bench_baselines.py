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
  goals. A step is ``env.step(action)`` plus ``env.get_lidar_scan()``.
* PySocialForce 1.1.2: 20 pedestrians in the same walled room (the 4 walls as line obstacles),
  its default forces and config except ``step_width = 0.1`` s (its default is 1 s); crowd only,
  no robot, no sensor. A step is ``Simulator.step()``; pedestrians that reach their goal get a
  new random one (numpy, inside the timed loop).

The robot drives ``(v, w) = (0.5 m/s, 0.3 rad/s)`` (a 1.67 m circle) wherever there is one;
every simulator is reset every 400 steps (resets timed apart; "with resets" includes them). The
first repeat of each warms up (numba compiles PySocialForce's kernels) and is dropped.

Run on one core::

    taskset -c 0 python benchmarks/bench_baselines.py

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

from bench_world import ACTION, CIRCLE_RADIUS, EPISODE_STEPS, RESULTS, machine_info, time_world

ROOM_M = 20.0  # side of the open room [m]
N_PEDS = 20
N_BEAMS = 360


def timed_loop(
    step: Callable[[], None], reset: Callable[[], None], steps: int, repeats: int
) -> dict[str, Any]:
    """Steps/s of ``step`` with ``reset`` every 400 steps (timed apart); first repeat dropped."""
    rates, rates_with_resets, reset_ms = [], [], []
    for _ in range(repeats + 1):
        t_step = t_reset = 0.0
        for k in range(0, steps, EPISODE_STEPS):
            t0 = time.perf_counter()
            reset()
            t1 = time.perf_counter()
            for _ in range(min(EPISODE_STEPS, steps - k)):
                step()
            t2 = time.perf_counter()
            t_reset += t1 - t0
            t_step += t2 - t1
            reset_ms.append((t1 - t0) * 1e3)
        rates.append(steps / t_step)
        rates_with_resets.append(steps / (t_step + t_reset))
    rates, rates_with_resets = rates[1:], rates_with_resets[1:]
    return {
        "steps_per_repeat": steps,
        "repeats": repeats,
        "steps_per_s_median": statistics.median(rates),
        "steps_per_s_best": max(rates),
        "steps_per_s_all": rates,
        "steps_per_s_with_resets_median": statistics.median(rates_with_resets),
        "reset_ms_median": statistics.median(reset_ms),
    }


def mean_speed(positions: Callable[[], np.ndarray], step: Callable[[], None], n: int = 10) -> float:
    """Mean pedestrian speed over ``n`` steps of 0.1 s, from displacements [m/s] (a sanity check
    that the crowd walks)."""
    p0 = np.asarray(positions(), dtype=np.float64)
    for _ in range(n):
        step()
    p1 = np.asarray(positions(), dtype=np.float64)
    return float(np.mean(np.linalg.norm(p1 - p0, axis=1)) / (0.1 * n))


def bench_nav_core(scene: str, steps: int, repeats: int) -> dict[str, Any]:
    """nav_core ``World`` with 20 pedestrians and 360 beams in ``scene`` (hospital or room)."""
    import nav_core

    config = {"lidar.n_beams": float(N_BEAMS)}
    if scene == "hospital":
        out = time_world(N_PEDS, steps, repeats, config=config)
        m = nav_core.hospital_map()
        x, y = m.places["lobby"]
        pose, goal = (x, y - CIRCLE_RADIUS, 0.0), m.places["room_15"]
    else:
        m = nav_core.empty_room(ROOM_M, ROOM_M)
        x, y = m.places["centre"]
        pose, goal = (x, y - CIRCLE_RADIUS, 0.0), m.places["north_east"]
        w = nav_core.World(m, n_pedestrians=N_PEDS, seed=0, config=config)
        episode = [0]

        def reset() -> None:
            w.reset(pose, goal, seed=episode[0])
            episode[0] += 1

        def step() -> None:
            w.step(*ACTION)
            w.scan()
            w.costmap()

        out = timed_loop(step, reset, steps, repeats)
        out["n_beams"] = len(w.scan())
    w = nav_core.World(m, n_pedestrians=N_PEDS, seed=1, config=config)
    w.reset(pose, goal, seed=1)
    for _ in range(50):
        w.step(*ACTION)
    out["ped_mean_speed"] = mean_speed(lambda: w.pedestrians()[:, :2], lambda: w.step(*ACTION))
    out.update(simulator="nav_core", scene=scene, n_pedestrians=N_PEDS)
    return out


def irsim_world(path: Path) -> None:
    """Writes the IR-SIM world file: walled room, robot with lidar, 20 social-force pedestrians."""
    s = ROOM_M
    world = {
        "world": {
            "height": s,
            "width": s,
            "step_time": 0.1,
            "sample_time": 0.1,
            "offset": [0, 0],
            "collision_mode": "unobstructed",  # nothing stops on contact (as in the others)
            "control_mode": "auto",
        },
        "robot": [
            {
                "kinematics": {"name": "diff"},
                "shape": {"name": "circle", "radius": 0.25},
                "state": [s / 2, s / 2 - CIRCLE_RADIUS, 0.0],
                "goal": [s - 1, s - 1, 0.0],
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
                "distribution": {
                    "name": "random",
                    "range_low": [1, 1, -math.pi],
                    "range_high": [s - 1, s - 1, math.pi],
                },
                "kinematics": {"name": "omni"},
                "shape": {"name": "circle", "radius": 0.25},
                "group_behavior": {
                    "name": "sfm",
                    "vmax": 1.34,
                    "wander": True,
                    "range_low": [1, 1, -math.pi],
                    "range_high": [s - 1, s - 1, math.pi],
                },
                "vel_min": [-1.5, -1.5],
                "vel_max": [1.5, 1.5],
                "arrive_mode": "position",
                "goal_threshold": 0.3,
            },
            {
                "shape": {
                    "name": "linestring",
                    "vertices": [[0, 0], [s, 0], [s, s], [0, s], [0, 0]],
                },
                "state": [0, 0, 0],
            },
        ],
    }
    path.write_text(yaml.safe_dump(world, sort_keys=False))


def bench_irsim(steps: int, repeats: int, workdir: Path) -> dict[str, Any]:
    """IR-SIM 2.12 headless, 20 pedestrians (group SFM) + 360-beam lidar."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import irsim

    path = workdir / "irsim_world.yaml"
    irsim_world(path)
    env = irsim.make(str(path), headless=True, log_level="ERROR", seed=0)
    action = np.array([[ACTION[0]], [ACTION[1]]])
    peds = [o for o in env.obstacle_list if o.shape == "circle"]
    if len(peds) != N_PEDS:
        raise SystemExit(f"IR-SIM world has {len(peds)} circular obstacles, expected {N_PEDS}")

    def step() -> None:
        env.step(action)
        env.get_lidar_scan()

    out = timed_loop(step, env.reset, steps, repeats)
    env.reset()
    for _ in range(20):
        step()
    out["ped_mean_speed"] = mean_speed(lambda: [p.state[:2, 0] for p in peds], step)
    out["n_beams"] = len(env.get_lidar_scan()["ranges"])
    out.update(simulator="IR-SIM " + irsim.__version__, scene="room", n_pedestrians=N_PEDS)
    return out


def bench_pysocialforce(steps: int, repeats: int, workdir: Path, seed: int = 0) -> dict[str, Any]:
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
        speed = np.clip(rng.normal(1.34, 0.26, N_PEDS), 0.6, 2.0)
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

    out = timed_loop(step, reset, steps, repeats)
    reset()
    for _ in range(20):
        step()
    out["ped_mean_speed"] = mean_speed(lambda: sim[0].peds.pos().copy(), step)
    out.update(simulator="PySocialForce 1.1.2", scene="room", n_pedestrians=N_PEDS, n_beams=0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nav-steps", type=int, default=2000, help="nav_core steps per repeat")
    ap.add_argument("--irsim-steps", type=int, default=400, help="IR-SIM steps per repeat")
    ap.add_argument("--psf-steps", type=int, default=1200, help="PySocialForce steps per repeat")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    ap.add_argument("--out", type=Path, default=RESULTS / "baselines.json")
    args = ap.parse_args()

    before = machine_info()
    if len(before["affinity"]) != 1:
        print(f"note: running on CPUs {before['affinity']}; use `taskset -c 0` for one core")
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        rows = [
            bench_nav_core("hospital", args.nav_steps, args.repeats),
            bench_nav_core("room", args.nav_steps, args.repeats),
            bench_irsim(args.irsim_steps, args.repeats, work),
            bench_pysocialforce(args.psf_steps, args.repeats, work),
        ]
    ours = rows[0]["steps_per_s_median"]
    ours_room = rows[1]["steps_per_s_median"]
    names = [r["simulator"] + "/" + r["scene"] for r in rows]
    rates = [r["steps_per_s_median"] for r in rows]
    result = {
        "benchmark": "baselines",
        "machine": before,
        "loadavg_after": [round(x, 2) for x in os.getloadavg()],
        "action": list(ACTION),
        "episode_steps": EPISODE_STEPS,
        "rows": rows,
        "ratios": {
            "nav_core_hospital_over": {n: ours / r for n, r in zip(names, rates, strict=True)},
            "nav_core_room_over": {n: ours_room / r for n, r in zip(names, rates, strict=True)},
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    print(
        f"{N_PEDS} pedestrians, 10 Hz, reset every {EPISODE_STEPS} steps, CPUs "
        f"{before['affinity']} ({before['cpu_model']}), load {before['loadavg_1_5_15']} before, "
        f"{result['loadavg_after']} after"
    )
    print()
    print(
        "| simulator | scene | what a step does | steps/s (median) | best | with resets "
        "| ped. speed [m/s] | nav_core hospital ÷ this | nav_core room ÷ this |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    does = {
        "nav_core": f"robot + crowd + {N_BEAMS}-beam lidar + 60x60 costmap",
        "IR-SIM": f"robot + crowd (group SFM) + {N_BEAMS}-beam lidar",
        "PySocialForce": "crowd only",
    }
    for r in rows:
        what = next(v for k, v in does.items() if r["simulator"].startswith(k))
        rate = r["steps_per_s_median"]
        print(
            f"| {r['simulator']} | {r['scene']} | {what} | {rate:.0f} "
            f"| {r['steps_per_s_best']:.0f} | {r['steps_per_s_with_resets_median']:.0f} "
            f"| {r['ped_mean_speed']:.2f} | {ours / rate:.1f} | {ours_room / rate:.1f} |"
        )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
