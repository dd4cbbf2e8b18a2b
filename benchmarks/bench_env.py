"""Environment throughput: steps/s of the single env and of the batched env, DWA at every step.

Every step of either env runs the world (robot, 12 pedestrians, rapier2d, 720-beam lidar,
60x60 costmap), the rewards, and DWA + pure pursuit + back-off for the new state (the expert
action the E2TD3 regulariser needs). The action fed back is DWA's own, so episodes are
realistic (people, doors, goals reached and autoreset).

    python benchmarks/bench_env.py                # both cores
    taskset -c 0 python benchmarks/bench_env.py   # one core

Each figure is the median of `--repeats` timed runs (this shared VM's speed drifts by tens of
per cent between runs; the range is printed too). Prints a markdown table and writes
benchmarks/results/env.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

import nav_core

RESULTS = Path(__file__).with_name("results")


def cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system


def summary(runs: list[tuple[float, float]]) -> dict[str, float]:
    """Median steps/s (and its run's CPU-s per s) and the range over `runs` of (steps/s, CPU)."""
    ordered = sorted(runs)
    rate, cpu = ordered[len(ordered) // 2]
    return {
        "steps_per_s": rate,
        "cpu_s_per_s": cpu,
        "min_steps_per_s": ordered[0][0],
        "max_steps_per_s": ordered[-1][0],
        "runs": len(runs),
    }


def bench_single(steps: int, seed: int, repeats: int) -> dict[str, float]:
    env = nav_core.HospitalNavEnv(split="train")
    _obs, info = env.reset(seed=seed)
    runs = []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), cpu_seconds()
        for _ in range(steps):
            _obs, _r, term, trunc, info = env.step(info["expert_action"])
            if term or trunc:
                _obs, info = env.reset()
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
        runs.append((steps / wall, cpu / wall))
    return summary(runs)


def bench_batched(
    num_envs: int, batch_steps: int, seed: int, repeats: int, clearance_sectors: int = 0
) -> dict[str, float]:
    env = nav_core.make_vector_env(
        num_envs, split="train", seed=seed, clearance_sectors=clearance_sectors
    )
    _obs, info = env.reset(seed=seed)
    runs = []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), cpu_seconds()
        for _ in range(batch_steps):
            _obs, _r, _term, _trunc, info = env.step(info["expert_action"])
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
        runs.append((num_envs * batch_steps / wall, cpu / wall))
    return summary(runs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="single-env steps")
    parser.add_argument("--batch-steps", type=int, default=400, help="batched steps (x num_envs)")
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per figure")
    parser.add_argument("--out", type=Path, default=RESULTS / "env.json", help="result JSON")
    parser.add_argument(
        "--clearance-sectors",
        type=int,
        default=0,
        help="also time the batched env with the clearance observation of this many sectors",
    )
    args = parser.parse_args()
    single = bench_single(args.steps, args.seed, args.repeats)
    batched = bench_batched(args.num_envs, args.batch_steps, args.seed, args.repeats)
    rows = [("single", single), (f"batched x{args.num_envs}", batched)]
    with_clearance = None
    if args.clearance_sectors:
        with_clearance = bench_batched(
            args.num_envs, args.batch_steps, args.seed, args.repeats, args.clearance_sectors
        )
        name = f"batched x{args.num_envs}, {args.clearance_sectors} clearance sectors"
        rows.append((name, with_clearance))
    load = os.getloadavg()
    result = {
        "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
        "affinity": sorted(os.sched_getaffinity(0)),
        "load_average": load,
        "git": subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True
        ).stdout.strip(),
        "single": single,
        "batched": {"num_envs": args.num_envs, **batched},
    }
    if with_clearance is not None:
        result["batched_clearance"] = {
            "num_envs": args.num_envs,
            "clearance_sectors": args.clearance_sectors,
            **with_clearance,
        }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print("| env | steps/s (median) | range | CPU-s per s |\n|---|---|---|---|")
    for name, r in rows:
        print(
            f"| {name} (DWA expert every step) | {r['steps_per_s']:.0f} | "
            f"{r['min_steps_per_s']:.0f}-{r['max_steps_per_s']:.0f} | {r['cpu_s_per_s']:.2f} |"
        )
    print(f"\nload average {np.round(load, 2).tolist()} on {os.cpu_count()} CPUs, {result['date']}")


if __name__ == "__main__":
    main()
