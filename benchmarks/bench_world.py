"""Full world steps per second: one ``World`` on one core, ``BatchWorld`` of 16 on all cores.

A full step is what an environment does per control period: ``step(v, w)`` (robot drive,
social-force pedestrians, rapier2d physics with 2 substeps, then the lidar scan and the
egocentric costmap, both computed inside the step) followed by reading the scan and the costmap
into numpy. The robot drives the fixed action ``(v, w) = (0.5 m/s, 0.3 rad/s)``, a circle of
radius 1.67 m around the lobby of the built-in hospital (the footprint stays > 1 m from walls),
and every world is reset every 400 steps (the episode cap), with a new pedestrian seed.

Cases (defaults: 720 beams, 60x60 costmap at 0.1 m):

* ``single``: one ``World``, pinned to CPU 0;
* ``batch``: one ``BatchWorld`` of 16 worlds, on every CPU of this machine; steps/s counts
  world steps (16 per batch step);

each with 12 and with 100 pedestrians. Every case runs in its own process (pinned with
``os.sched_setaffinity`` before nav_core is imported), so the engine's thread pool sees only the
cores the case may use. Steps/s excludes the resets (timed apart); "with resets" includes them.

    python benchmarks/bench_world.py

Writes ``benchmarks/results/world.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results"
EPISODE_STEPS = 400  # steps between resets (the episode cap)
ACTION = (0.5, 0.3)  # [m/s], [rad/s]: a 1.67 m circle
CIRCLE_RADIUS = ACTION[0] / ACTION[1]  # [m]
GOAL = "room_15"  # the goal only matters to the observation, not to the stepping cost


def machine_info() -> dict[str, Any]:
    """CPU model, core count, this process's CPU affinity and the load averages now."""
    model = ""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        lines = [ln.split(":", 1)[1].strip() for ln in out.splitlines() if "Model name" in ln]
        model = lines[0] if lines else ""
    except OSError:
        pass
    return {
        "date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "cpu_model": model or platform.processor(),
        "nproc": os.cpu_count(),
        "affinity": sorted(os.sched_getaffinity(0)),
        "loadavg_1_5_15": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
    }


def start_pose(grid_map: Any) -> tuple[float, float, float]:
    """Pose whose ``ACTION`` circle is centred on the lobby (x, y, theta) [m, m, rad]."""
    x, y = grid_map.places["lobby"]
    return (float(x), float(y) - CIRCLE_RADIUS, 0.0)


def time_world(
    n_pedestrians: int, steps: int, repeats: int, config: dict[str, float] | None = None
) -> dict[str, Any]:
    """Steps/s of one ``World`` (step + scan + costmap), resets every 400 steps timed apart."""
    import nav_core

    m = nav_core.hospital_map()
    pose, goal = start_pose(m), m.places[GOAL]
    t0 = time.perf_counter()
    w = nav_core.World(m, n_pedestrians=n_pedestrians, seed=0, config=config)
    build_s = time.perf_counter() - t0
    rates, rates_with_resets, reset_ms = [], [], []
    walls = 0
    episode = 0
    for _ in range(repeats + 1):  # the first repeat warms caches and is dropped
        t_step = t_reset = 0.0
        for k in range(0, steps, EPISODE_STEPS):
            t0 = time.perf_counter()
            w.reset(pose, goal, seed=episode)
            t1 = time.perf_counter()
            for _ in range(min(EPISODE_STEPS, steps - k)):
                w.step(*ACTION)
                w.scan()
                w.costmap()
                walls += w.contact_wall
            t2 = time.perf_counter()
            t_reset += t1 - t0
            t_step += t2 - t1
            reset_ms.append((t1 - t0) * 1e3)
            episode += 1
        rates.append(steps / t_step)
        rates_with_resets.append(steps / (t_step + t_reset))
    rates, rates_with_resets = rates[1:], rates_with_resets[1:]
    return {
        "n_worlds": 1,
        "n_pedestrians": n_pedestrians,
        "n_beams": len(w.scan()),
        "costmap": list(w.costmap().shape),
        "steps_per_repeat": steps,
        "repeats": repeats,
        "steps_per_s_median": statistics.median(rates),
        "steps_per_s_best": max(rates),
        "steps_per_s_all": rates,
        "steps_per_s_with_resets_median": statistics.median(rates_with_resets),
        "reset_ms_median": statistics.median(reset_ms),
        "build_s": build_s,
        "wall_contact_steps": int(walls),
    }


def time_batch(
    n_worlds: int,
    n_pedestrians: int,
    steps: int,
    repeats: int,
    config: dict[str, float] | None = None,
) -> dict[str, Any]:
    """World steps/s of a ``BatchWorld`` (step + scans + costmaps), as ``time_world``."""
    import numpy as np

    import nav_core

    m = nav_core.hospital_map()
    pose, goal = start_pose(m), m.places[GOAL]
    t0 = time.perf_counter()
    b = nav_core.BatchWorld(
        m, seeds=list(range(n_worlds)), n_pedestrians=n_pedestrians, config=config
    )
    build_s = time.perf_counter() - t0
    actions = np.tile(np.asarray(ACTION, dtype=np.float32), (n_worlds, 1))
    rates, rates_with_resets, reset_ms = [], [], []
    episode = 0
    for _ in range(repeats + 1):
        t_step = t_reset = 0.0
        for k in range(0, steps, EPISODE_STEPS):
            t0 = time.perf_counter()
            for i in range(n_worlds):
                b.reset(i, pose, goal, seed=episode * n_worlds + i)
            t1 = time.perf_counter()
            for _ in range(min(EPISODE_STEPS, steps - k)):
                b.step(actions)
                b.scans()
                b.costmaps()
            t2 = time.perf_counter()
            t_reset += t1 - t0
            t_step += t2 - t1
            reset_ms.append((t1 - t0) * 1e3)
            episode += 1
        rates.append(n_worlds * steps / t_step)
        rates_with_resets.append(n_worlds * steps / (t_step + t_reset))
    rates, rates_with_resets = rates[1:], rates_with_resets[1:]
    return {
        "n_worlds": n_worlds,
        "n_pedestrians": n_pedestrians,
        "n_beams": int(b.scans().shape[1]),
        "costmap": list(b.costmaps().shape[1:]),
        "batch_steps_per_repeat": steps,
        "repeats": repeats,
        "steps_per_s_median": statistics.median(rates),
        "steps_per_s_best": max(rates),
        "steps_per_s_all": rates,
        "steps_per_s_with_resets_median": statistics.median(rates_with_resets),
        "reset_all_worlds_ms_median": statistics.median(reset_ms),
        "build_s": build_s,
    }


def run_case(args: argparse.Namespace) -> None:
    """Child process: pin, run one case, print its JSON on stdout."""
    cpus = {int(c) for c in args.cpus.split(",")}
    os.sched_setaffinity(0, cpus)  # before nav_core (and its thread pool) is loaded
    before = machine_info()
    if args.case == "single":
        out = time_world(args.peds, args.steps, args.repeats)
    else:
        out = time_batch(args.worlds, args.peds, args.steps, args.repeats)
    out["case"] = args.case
    out["machine_before"] = before
    out["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(out))


def spawn(case: str, peds: int, steps: int, repeats: int, cpus: list[int], worlds: int) -> dict:
    """Runs one case in a fresh process and returns its result."""
    cmd = [
        sys.executable, __file__, "--case", case, "--peds", str(peds), "--steps", str(steps),
        "--repeats", str(repeats), "--worlds", str(worlds), "--cpus", ",".join(map(str, cpus)),
    ]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"case {case} ({peds} pedestrians) failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=["single", "batch"], help=argparse.SUPPRESS)
    ap.add_argument("--cpus", default="0", help=argparse.SUPPRESS)
    ap.add_argument("--peds", type=int, default=12, help=argparse.SUPPRESS)
    ap.add_argument("--steps", type=int, default=2000, help="steps per repeat (single world)")
    ap.add_argument("--batch-steps", type=int, default=800, help="batch steps per repeat")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    ap.add_argument("--worlds", type=int, default=16, help="worlds in the batch")
    ap.add_argument("--pedestrians", default="12,100", help="comma-separated crowd sizes")
    ap.add_argument("--out", type=Path, default=RESULTS / "world.json")
    args = ap.parse_args()
    if args.case is not None:
        run_case(args)
        return

    all_cpus = sorted(os.sched_getaffinity(0))
    rows = []
    for peds in (int(p) for p in args.pedestrians.split(",")):
        single = spawn("single", peds, args.steps, args.repeats, all_cpus[:1], 1)
        batch = spawn("batch", peds, args.batch_steps, args.repeats, all_cpus, args.worlds)
        batch["cores"], single["cores"] = len(all_cpus), 1
        rows.append((peds, single, batch))

    result = {
        "benchmark": "world",
        "machine": machine_info(),
        "action": list(ACTION),
        "episode_steps": EPISODE_STEPS,
        "cases": [{"pedestrians": p, "single": s, "batch": b} for p, s, b in rows],
        "batch_over_single": {
            str(p): b["steps_per_s_median"] / s["steps_per_s_median"] for p, s, b in rows
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    mi = result["machine"]
    print(
        f"world steps/s, hospital map, action {ACTION}, reset every {EPISODE_STEPS} steps; "
        f"{mi['cpu_model']}, {mi['nproc']} CPUs, load {mi['loadavg_1_5_15']}"
    )
    print()
    print(
        "| case | pedestrians | beams | costmap | cores | world steps/s (median) | best "
        "| with resets | reset ms |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for peds, s, b in rows:
        for name, r in (("World x1", s), (f"BatchWorld x{b['n_worlds']}", b)):
            reset = r.get("reset_ms_median", r.get("reset_all_worlds_ms_median"))
            print(
                f"| {name} | {peds} | {r['n_beams']} | {r['costmap'][0]}x{r['costmap'][1]} "
                f"| {r['cores']} | {r['steps_per_s_median']:.0f} | {r['steps_per_s_best']:.0f} "
                f"| {r['steps_per_s_with_resets_median']:.0f} | {reset:.1f} |"
            )
    print()
    for peds, s, b in rows:
        print(
            f"{peds} pedestrians: batch/single = "
            f"{b['steps_per_s_median'] / s['steps_per_s_median']:.2f} "
            f"({len(all_cpus)} cores; load before single {s['machine_before']['loadavg_1_5_15'][0]}"
            f", before batch {b['machine_before']['loadavg_1_5_15'][0]}); "
            f"wall contacts in single: {s['wall_contact_steps']}"
        )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
