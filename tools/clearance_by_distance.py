"""What the expert says and what the actor does, by footprint clearance (docs/learning.md,
"What the costmap cannot see").

Reads the episode recordings that ``nav-core evaluate`` writes (``<out>/episodes/<algo>/*.npz``:
per step the footprint distance to the nearest obstacle, the executed action and the expert's)
and bins every step by that distance. Where DWA's answer changes within a few centimetres
(stop, turn in place or back off against drive on) while the actor's does not, the actor
cannot see the difference: the costmap's cells are 0.1 m.

    python tools/clearance_by_distance.py "OUT/*/episodes/ALGO/*.npz" [more patterns]
"""

from __future__ import annotations

import argparse
import glob
import itertools

import numpy as np

EDGES = (0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.15, 0.20)
STOP_SPEED = 0.05  # [m/s] at or below: standing, turning in place or backing off


def table(files: list[str]) -> str:
    """The markdown table of one set of recordings."""
    dist, expert_v, actor_v = [], [], []
    for f in files:
        with np.load(f) as z:
            dist.append(z["min_obstacle_distance"])
            expert_v.append(z["expert_action"][:, 0])
            actor_v.append(z["action"][:, 0])
    d, ev, av = (np.concatenate(x) for x in (dist, expert_v, actor_v))
    lines = [
        f"{len(files)} episodes, {len(d)} steps",
        "",
        "| footprint clearance [m] | steps | DWA: stop, turn or back off % | DWA: mean v [m/s] "
        "| actor: stop, turn or back off % | actor: mean v [m/s] |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for lo, hi in itertools.pairwise(EDGES):
        m = (d >= lo) & (d < hi)
        if not m.any():
            continue
        lines.append(
            f"| {lo:.2f}–{hi:.2f} | {int(m.sum())} | {100 * np.mean(ev[m] <= STOP_SPEED):.1f} "
            f"| {ev[m].mean():+.2f} | {100 * np.mean(av[m] <= STOP_SPEED):.1f} "
            f"| {av[m].mean():+.2f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("patterns", nargs="+", help="glob patterns of episode .npz files")
    args = parser.parse_args()
    for pattern in args.patterns:
        files = sorted(glob.glob(pattern))
        if not files:
            raise SystemExit(f"no episode recordings match {pattern!r}")
        print(f"## {pattern}\n\n{table(files)}\n")


if __name__ == "__main__":
    main()
