"""How long ``gym.make("nav_core/HospitalNav-v0")`` takes: cold (a fresh process) and warm
(another env on the same map in the same process, which reuses the static map and routes).

    python benchmarks/bench_env_construction.py [--repeats 3]
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

CHILD = """
import time, json
t0 = time.perf_counter()
import gymnasium as gym
import nav_core
t1 = time.perf_counter()
env = gym.make("nav_core/HospitalNav-v0")
t2 = time.perf_counter()
envs = [gym.make("nav_core/HospitalNav-v0") for _ in range(8)]
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "cold_s": t2 - t1, "warm_s": (t3 - t2) / 8}))
"""


@dataclass
class Config:
    """Options of the benchmark."""

    repeats: int = 3
    """Fresh processes (the median is reported)."""
    json: Path | None = Path("benchmarks/results/env_construction.json")
    """Where to write the figures (None: print only)."""


def main(cfg: Config) -> None:
    """Time ``cfg.repeats`` fresh processes and print the medians."""
    runs = []
    for _ in range(cfg.repeats):
        out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                             check=True)  # fmt: skip
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    print(f"import nav_core {med['import_s']:.2f} s; first env (cold) {med['cold_s']:.2f} s; "
          f"each further env on the same map {med['warm_s'] * 1e3:.1f} ms "
          f"(median of {cfg.repeats} processes)")  # fmt: skip
    if cfg.json is not None:
        cfg.json.parent.mkdir(parents=True, exist_ok=True)
        result = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                  "load": os.getloadavg(), "median": med, "runs": runs}  # fmt: skip
        cfg.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    import tyro

    main(tyro.cli(Config))
