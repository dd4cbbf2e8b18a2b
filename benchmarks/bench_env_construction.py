"""How long ``gym.make("nav_core/HospitalNav-v0")`` takes: a fresh process without the
on-disk route cache (every route planned), a fresh process that finds it (``nav_core.cache``),
and another env on the same map in the same process (static map and routes shared).

    python benchmarks/bench_env_construction.py [--repeats 3]

Targets (issue 15): a second env in the same process <= 0.3 s, a cold first one <= 2 s.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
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
print(json.dumps({"import_s": t1 - t0, "first_env_s": t2 - t1, "next_env_s": (t3 - t2) / 8}))
"""


@dataclass
class Config:
    """Options of the benchmark."""

    repeats: int = 3
    """Fresh processes per case (the median is reported)."""
    json: Path | None = Path("benchmarks/results/env_construction.json")
    """Where to write the figures (None: print only)."""


def _child(cache_dir: str) -> dict[str, float]:
    env = {**os.environ, "NAV_CORE_CACHE_DIR": cache_dir}
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                         check=True, env=env)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(cfg: Config) -> None:
    """Time ``cfg.repeats`` fresh processes per case and print the medians."""
    with tempfile.TemporaryDirectory() as tmp:
        _child(tmp)  # fills the cache
        cases = {"no disk cache": "off", "disk cache": tmp}
        runs = {name: [_child(d) for _ in range(cfg.repeats)] for name, d in cases.items()}
    med = {name: {k: statistics.median(r[k] for r in rs) for k in rs[0]}
           for name, rs in runs.items()}  # fmt: skip
    for name, m in med.items():
        print(f"{name:>14}: import nav_core {m['import_s']:.2f} s;"
              f" first env {m['first_env_s']:.2f} s;"
              f" each further env on the same map {m['next_env_s'] * 1e3:.1f} ms"
              f" (median of {cfg.repeats} processes)")  # fmt: skip
    if cfg.json is not None:
        cfg.json.parent.mkdir(parents=True, exist_ok=True)
        result = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                  "load": os.getloadavg(), "median": med, "runs": runs}  # fmt: skip
        cfg.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    import tyro

    main(tyro.cli(Config))
