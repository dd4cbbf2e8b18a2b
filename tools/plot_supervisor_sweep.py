"""Success against Critical % for the supervisor settings of a sweep CSV (one panel per split).

python tools/plot_supervisor_sweep.py docs/results/supervisor/clearance_0.2/sweep.csv OUT.png
"""

from __future__ import annotations

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from nav_core.controllers import SUPERVISED


def main(src: str, out: str) -> None:
    with open(src, encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    splits = sorted({r["split"] for r in rows}, reverse=True)
    fig, axes = plt.subplots(1, len(splits), figsize=(6 * len(splits), 5.2), sharey=True)
    axes = [axes] if len(splits) == 1 else list(axes)
    for ax, split in zip(axes, splits, strict=True):
        seen = set()
        for r in rows:
            alg = r["algorithm"]
            if r["split"] != split:
                continue
            sup = alg.endswith(SUPERVISED)
            key = (alg, r["clearance"], r["radius_offset"]) if sup else (alg,)
            if key in seen:
                continue
            seen.add(key)
            col = "tab:red" if alg.startswith("rl+dwa") else "tab:blue"
            chosen = sup and float(r["clearance"]) == 0.2 and float(r["radius_offset"]) == 0.0
            strong = chosen or not sup
            x, y = float(r["critical_pct"]), float(r["success"])
            ax.errorbar(
                x,
                y,
                xerr=float(r["critical_ci95"]),
                yerr=float(r["success_ci95"]),
                fmt="o" if sup else "s",
                color=col,
                alpha=0.9 if strong else 0.45,
                mfc=col if strong else "white",
                ms=8 if strong else 6,
                capsize=2,
            )
            label = (
                f"c{float(r['clearance']):.2f} o{float(r['radius_offset']):.2f}"
                if sup
                else alg.upper()
            )
            ax.annotate(
                label, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7, color=col
            )
        ax.set_title(f"{split} routes")
        ax.set_xlabel("Critical % (footprint < 0.3 m), mean ± 95 % CI")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("Success %, mean ± 95 % CI")
    fig.suptitle(
        "Supervisor settings, 1e4 steps per algorithm, 12 pedestrians: c = keep-clear margin [m], "
        "o = radius_offset [m]\nblue: DWA, red: RL+DWA (E2TD3); squares: unsupervised; "
        "filled circle: the default (c0.20 o0.00)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(*sys.argv[1:3])
