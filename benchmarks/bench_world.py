"""Full world steps per second: one ``World`` on one core, ``BatchWorld`` of 16 on all cores.

A full step is what an environment does per control period: ``step(v, w)`` (robot drive,
social-force pedestrians, rapier2d physics with 2 substeps, then the lidar scan and the
egocentric costmap, both computed inside the step) followed by reading the scan and the costmap
into numpy. The robot drives the fixed action ``(v, w) = (0.5 m/s, 0.3 rad/s)``, a circle of
radius 1.67 m around the lobby of the built-in hospital (the footprint stays > 1 m from walls),
and every world is reset every 400 steps (the episode cap), with a new pedestrian seed.

Cases (defaults: 720 beams, 60x60 costmap at 0.1 m), each with 12 and with 100 pedestrians:

* ``World x1``: one ``World``, this thread pinned to the first CPU;
* ``BatchWorld x16``: 16 worlds stepped by one ``BatchWorld.step`` on the engine's thread pool
  (one thread per CPU of this process); steps/s counts world steps (16 per batch step).

The machine may be shared, so the two cases alternate in rounds (single chunk, batch chunk,
single, ...) and each reported figure is the median over rounds; the batch/single ratio is
the median of the per-round ratios. The first round warms up and is dropped. Steps/s excludes
the resets (timed apart); "with resets" includes them (over all timed rounds). Beside wall
time, each chunk's CPU time (``time.process_time``, all threads) is recorded: "steps per CPU-s"
is what a core delivers when it is not shared, and "CPU-s per s" says how much of the machine
the case actually got (1.0 = one whole core; 2.0 = both).

    python benchmarks/bench_world.py

Writes ``benchmarks/results/world.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import statistics
import subprocess
import time
from collections.abc import Callable
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

import nav_core

RESULTS = Path(__file__).resolve().parent / "results"
EPISODE_STEPS = 400  # steps between resets (the episode cap)
ACTION = (0.5, 0.3)  # [m/s], [rad/s]: a 1.67 m circle
CIRCLE_RADIUS = ACTION[0] / ACTION[1]  # [m]
GOAL = "room_15"  # the goal only matters to the observation, not to the stepping cost


def machine_info() -> dict[str, Any]:
    """CPU model, core count, this thread's CPU affinity, load averages, and which nav_core
    build (git HEAD, hash and time of the compiled extension) is being timed."""
    model = ""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        lines = [ln.split(":", 1)[1].strip() for ln in out.splitlines() if "Model name" in ln]
        model = lines[0] if lines else ""
    except OSError:
        pass
    core = Path(nav_core._core.__file__)
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"],
        capture_output=True,
        text=True,
        check=False,
        cwd=Path(__file__).parent,
    ).stdout.strip()
    return {
        "date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "git_head": head,
        # the extension is rebuilt by others as they work: which build was timed
        "nav_core_core_sha256_16": hashlib.sha256(core.read_bytes()).hexdigest()[:16],
        "nav_core_core_mtime_utc": datetime.fromtimestamp(
            core.stat().st_mtime, timezone.utc
        ).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "cpu_model": model or platform.processor(),
        "nproc": os.cpu_count(),
        "affinity": sorted(os.sched_getaffinity(0)),
        "loadavg_1_5_15": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
    }


def start_pose(grid_map: nav_core.GridMap) -> tuple[float, float, float]:
    """Pose whose ``ACTION`` circle is centred on the lobby (x, y, theta) [m, m, rad]."""
    x, y = grid_map.places["lobby"]
    return (float(x), float(y) - CIRCLE_RADIUS, 0.0)


class Case:
    """One timed thing: a step, a reset, a chunk length, and the per-round results.

    The case counts its own steps and resets before step 0, 400, 800, ... whatever the chunk
    length, so every case sees the same episodes however the rounds cut them.
    """

    def __init__(
        self,
        name: str,
        step: Callable[[], None],
        reset: Callable[[], None],
        steps: int,
        world_steps_per_step: int = 1,
        cpus: set[int] | None = None,
    ) -> None:
        self.name = name
        self.step, self.reset = step, reset
        self.steps = steps  # per chunk
        self.scale = world_steps_per_step
        self.cpus = cpus  # this thread's affinity while timing (None: leave as is)
        self.count = 0  # steps taken so far
        self.rates: list[float] = []  # world steps/s per chunk (wall clock), resets excluded
        self.cpu_rates: list[float] = []  # world steps per CPU second (all threads) per chunk
        self.step_s: list[float] = []
        self.reset_s: list[float] = []  # per chunk
        self.reset_ms: list[float] = []  # per reset

    def run_chunk(self) -> None:
        """Times one chunk of ``steps`` steps (resets timed apart) and records it."""
        if self.cpus is not None:
            os.sched_setaffinity(0, self.cpus)
        t_step = t_reset = cpu_step = 0.0
        left = self.steps
        while left > 0:
            if self.count % EPISODE_STEPS == 0:
                t0 = time.perf_counter()
                self.reset()
                dt = time.perf_counter() - t0
                t_reset += dt
                self.reset_ms.append(dt * 1e3)
            n = min(left, EPISODE_STEPS - self.count % EPISODE_STEPS)
            c0, t0 = time.process_time(), time.perf_counter()
            for _ in range(n):
                self.step()
            t_step += time.perf_counter() - t0
            cpu_step += time.process_time() - c0
            self.count += n
            left -= n
        self.rates.append(self.scale * self.steps / t_step)
        self.cpu_rates.append(self.scale * self.steps / cpu_step)
        self.step_s.append(t_step)
        self.reset_s.append(t_reset)

    def summary(self) -> dict[str, Any]:
        """Median and best rate over the rounds after the first (warm-up), and the rate with
        resets over all those rounds together."""
        k = 1 if len(self.rates) > 1 else 0
        rates = self.rates[k:]
        n = self.scale * self.steps * len(rates)
        return {
            "steps_per_chunk": self.steps,
            "world_steps_per_step": self.scale,
            "rounds_timed": len(rates),
            "steps_per_s_median": statistics.median(rates),
            "steps_per_s_best": max(rates),
            "steps_per_s_all": rates,
            "steps_per_cpu_s_median": statistics.median(self.cpu_rates[k:]),
            # cores this case actually got while timed (1 = a whole core): low when shared
            "cpu_s_per_wall_s_median": statistics.median(
                w / c for c, w in zip(self.cpu_rates[k:], rates, strict=True)
            ),
            "steps_per_s_with_resets": n / (sum(self.step_s[k:]) + sum(self.reset_s[k:])),
            "reset_ms_median": statistics.median(self.reset_ms),
            "resets": len(self.reset_ms),
        }


def run_rounds(cases: list[Case], rounds: int) -> None:
    """Times every case once per round, in order, ``rounds`` times."""
    for _ in range(rounds):
        for c in cases:
            c.run_chunk()


def world_case(
    n_pedestrians: int,
    steps: int,
    config: dict[str, float] | None = None,
    cpus: set[int] | None = None,
    grid_map: nav_core.GridMap | None = None,
    pose: tuple[float, float, float] | None = None,
    goal: tuple[float, float] | None = None,
) -> tuple[Case, nav_core.World]:
    """A ``World`` case: step + scan + costmap, reset with a new seed every 400 steps."""
    m = grid_map if grid_map is not None else nav_core.hospital_map()
    pose = pose if pose is not None else start_pose(m)
    goal = goal if goal is not None else m.places[GOAL]
    w = nav_core.World(m, n_pedestrians=n_pedestrians, seed=0, config=config)
    episode = [0]

    def reset() -> None:
        w.reset(pose, goal, seed=episode[0])
        episode[0] += 1

    def step() -> None:
        w.step(*ACTION)
        w.scan()
        w.costmap()

    return Case(f"World x1, {n_pedestrians} peds", step, reset, steps, cpus=cpus), w


def batch_case(
    n_worlds: int, n_pedestrians: int, steps: int, cpus: set[int] | None = None
) -> tuple[Case, nav_core.BatchWorld]:
    """A ``BatchWorld`` case: step + scans + costmaps, all worlds reset every 400 steps."""
    m = nav_core.hospital_map()
    pose, goal = start_pose(m), m.places[GOAL]
    b = nav_core.BatchWorld(m, seeds=list(range(n_worlds)), n_pedestrians=n_pedestrians)
    actions = np.tile(np.asarray(ACTION, dtype=np.float32), (n_worlds, 1))
    episode = [0]

    def reset() -> None:
        for i in range(n_worlds):
            b.reset(i, pose, goal, seed=episode[0] * n_worlds + i)
        episode[0] += 1

    def step() -> None:
        b.step(actions)
        b.scans()
        b.costmaps()

    name = f"BatchWorld x{n_worlds}, {n_pedestrians} peds"
    return Case(name, step, reset, steps, world_steps_per_step=n_worlds, cpus=cpus), b


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="single-world steps per round")
    ap.add_argument("--batch-steps", type=int, default=400, help="batch steps per round")
    ap.add_argument("--rounds", type=int, default=6, help="rounds (the first is dropped)")
    ap.add_argument("--worlds", type=int, default=16, help="worlds in the batch")
    ap.add_argument("--pedestrians", default="12,100", help="comma-separated crowd sizes")
    ap.add_argument("--out", type=Path, default=RESULTS / "world.json")
    args = ap.parse_args()

    before = machine_info()
    all_cpus = set(os.sched_getaffinity(0))
    first = {min(all_cpus)}
    rows = []
    for peds in (int(p) for p in args.pedestrians.split(",")):
        # Build and step the batch first, with every CPU allowed, so that the engine's thread
        # pool starts one thread per CPU; single-world chunks then pin only this thread.
        batch, b = batch_case(args.worlds, peds, args.batch_steps, cpus=all_cpus)
        single, w = world_case(peds, args.steps, cpus=first)
        batch.step()
        t0 = time.perf_counter()
        run_rounds([single, batch], args.rounds)
        elapsed = time.perf_counter() - t0
        walls = 0
        w.reset(start_pose(w.grid_map), w.grid_map.places[GOAL], seed=12345)
        for _ in range(EPISODE_STEPS):
            w.step(*ACTION)
            walls += w.contact_wall
        per_round = [bb / ss for bb, ss in zip(batch.rates[1:], single.rates[1:], strict=True)]
        s, bt = single.summary(), batch.summary()
        s.update(n_worlds=1, cores=1, n_beams=len(w.scan()), costmap=list(w.costmap().shape))
        bt.update(
            n_worlds=args.worlds,
            cores=len(all_cpus),
            n_beams=int(b.scans().shape[1]),
            costmap=list(b.costmaps().shape[1:]),
        )
        rows.append(
            {
                "pedestrians": peds,
                "single": s,
                "batch": bt,
                "batch_over_single_per_round": per_round,
                "batch_over_single_median": statistics.median(per_round),
                # what the batch could reach with every core to itself: its CPU-time rate times
                # the cores, over the single world's CPU-time rate (an upper bound)
                "batch_over_single_cpu_bound": bt["steps_per_cpu_s_median"]
                * len(all_cpus)
                / s["steps_per_cpu_s_median"],
                "wall_contact_steps_check_episode": walls,
                "elapsed_s": elapsed,
                "loadavg_after": [round(x, 2) for x in os.getloadavg()],
            }
        )
    os.sched_setaffinity(0, all_cpus)

    result = {
        "benchmark": "world",
        "machine": before,
        "loadavg_after": [round(x, 2) for x in os.getloadavg()],
        "action": list(ACTION),
        "episode_steps": EPISODE_STEPS,
        "cases": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")

    print(
        f"world steps/s, hospital map, action {ACTION}, reset every {EPISODE_STEPS} steps; "
        f"{before['cpu_model']}, CPUs {sorted(all_cpus)}, load {before['loadavg_1_5_15']} "
        f"before, {result['loadavg_after']} after; median of {args.rounds - 1} rounds"
    )
    print()
    print(
        "| case | pedestrians | beams | costmap | cores | world steps/s (median) | best "
        "| with resets | reset ms (all worlds) | steps per CPU-s | CPU-s per s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        for name, r in (("World x1", row["single"]), (f"BatchWorld x{args.worlds}", row["batch"])):
            print(
                f"| {name} | {row['pedestrians']} | {r['n_beams']} "
                f"| {r['costmap'][0]}x{r['costmap'][1]} | {r['cores']} "
                f"| {r['steps_per_s_median']:.0f} | {r['steps_per_s_best']:.0f} "
                f"| {r['steps_per_s_with_resets']:.0f} | {r['reset_ms_median']:.1f} "
                f"| {r['steps_per_cpu_s_median']:.0f} | {r['cpu_s_per_wall_s_median']:.2f} |"
            )
    print()
    for row in rows:
        rr = ", ".join(f"{x:.2f}" for x in row["batch_over_single_per_round"])
        print(
            f"{row['pedestrians']} pedestrians: batch/single = "
            f"{row['batch_over_single_median']:.2f} (per round: {rr}; {len(all_cpus)} cores; "
            f"batch got {row['batch']['cpu_s_per_wall_s_median']:.2f} CPU-s per s; "
            f"bound with all cores free: {row['batch_over_single_cpu_bound']:.2f}); "
            f"wall contacts in a check episode: {row['wall_contact_steps_check_episode']}"
        )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
