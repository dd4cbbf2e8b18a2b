"""Wall-time learning curves: held-out success and return against minutes of training, per
recipe (mean and 95 % band over seeds), with DWA's level drawn, and the minute at which each
seed first beats DWA.

Each run folder is a `nav-core train --snapshot-minutes M` run: its ``snapshots/<step>/``
actors (``policy.json`` says at which minute of training each was taken) and its final
``export/``. Every actor drives ``--steps`` env steps of held-out routes (`nav-core evaluate
--algos rl+dwa --split test`, the same episodes for every actor and for DWA); an evaluation
whose folder holds ``results.json`` is not run again, so a killed run resumes.

"Beats DWA", as everywhere in these docs: success at least DWA's and total reward above DWA's
with separate 95 % intervals (the actor's low end above DWA's high end).

    PYTHONPATH=python python tools/wall_time_curves.py --out OUT \\
        --runs today=RUN_A,RUN_B,RUN_C nstep=RUN_D,RUN_E,RUN_F --jobs 2 --results docs/results/X
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path
from typing import Any

from nav_core_trainer.evaluation.evaluate import EvalConfig, evaluate
from nav_core_trainer.learning.curves import ci95

METRICS = ("success", "total_reward", "contact_wall_any", "contact_wall_steps", "critical_pct")


def actors(run: Path) -> list[tuple[float, int, Path]]:
    """(minutes, env step, folder) of a run's snapshots and final export, in training order."""
    found = []
    for folder in [*sorted((run / "snapshots").glob("*")), run / "export"]:
        meta_file = folder / "policy.json"
        if not meta_file.is_file():
            continue
        meta = json.loads(meta_file.read_text())
        minutes = meta.get("minutes")
        if minutes is None:  # an export written before it said: the final checkpoint's clock
            minutes = checkpoint_minutes(run)
        found.append((float(minutes), int(meta["global_step"]), folder))
    if not found:
        raise SystemExit(f"{run}: no snapshots/ or export/ with a policy.json")
    if len(found) > 1 and found[-1][1] == found[-2][1]:  # the export is the last snapshot's actor
        found.pop()
    return sorted(found)


def checkpoint_minutes(run: Path) -> float:
    import torch

    loop = torch.load(run / "checkpoint" / "trainer.pt", weights_only=True)["loop"]
    if "train_seconds" not in loop:
        raise SystemExit(f"{run}: its checkpoint has no training clock (train it again)")
    return float(loop["train_seconds"]) / 60.0


def aggregates(out: Path, algo: str, policy: Path | None, args: argparse.Namespace) -> dict:
    """The aggregates of `algo` (``rl+dwa`` with ``policy``, or ``dwa``) evaluated into
    ``out``; evaluated first unless ``out/results.json`` exists."""
    results = out / "results.json"
    if not results.is_file():
        t0 = time.monotonic()
        evaluate(
            EvalConfig(
                algos=(algo,),
                rl_dwa_policy=policy,
                steps=args.steps,
                split="test",
                seed=args.seed,
                out=out,
                record_pedestrians=False,
                progress=False,
                jobs=args.jobs,
            )
        )
        print(f"{out}: {time.monotonic() - t0:.0f} s", flush=True)
    return json.loads(results.read_text())["aggregates"][algo]


def beats(row: dict[str, Any], dwa: dict) -> bool:
    return (
        row["success"] >= dwa["success"]["mean"]
        and row["total_reward_low"] > dwa["total_reward"]["high"]
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--runs", nargs="+", required=True, help="RECIPE=RUN_DIR[,RUN_DIR...]")
    p.add_argument("--out", type=Path, required=True, help="evaluation folders (resumable)")
    p.add_argument("--results", type=Path, help="write curves.csv, summary.json, the figure here")
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--target-minutes", type=float, default=30.0)
    p.add_argument("--labels", nargs="*", default=[], help="RECIPE=TEXT: the figure's legend")
    args = p.parse_args(argv)

    dwa = aggregates(args.out / "dwa", "dwa", None, args)
    rows: list[dict[str, Any]] = []
    for spec in args.runs:
        recipe, _, dirs = spec.partition("=")
        for run in (Path(d) for d in dirs.split(",")):
            seed = json.loads((run / "config.json").read_text())["seed"]
            for index, (minutes, step, folder) in enumerate(actors(run)):
                agg = aggregates(args.out / recipe / f"seed{seed}" / folder.name, "rl+dwa",
                                 folder, args)  # fmt: skip
                row: dict[str, Any] = {"recipe": recipe, "seed": seed, "index": index,
                                       "final": folder.name == "export",
                                       "minutes": round(minutes, 2), "global_step": step,
                                       "episodes": agg["success"]["n"]}  # fmt: skip
                for m in METRICS:
                    row[m] = agg[m]["mean"]
                    row[f"{m}_low"], row[f"{m}_high"] = agg[m]["low"], agg[m]["high"]
                row["beats_dwa"] = beats(row, dwa)
                rows.append(row)

    summary = summarise(rows, dwa, args.target_minutes)
    print(json.dumps(summary, indent=2))
    if args.results:
        args.results.mkdir(parents=True, exist_ok=True)
        with (args.results / "curves.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        (args.results / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        labels = dict(spec.partition("=")[::2] for spec in args.labels)
        plot(rows, dwa, args.results / "wall_time_curves.png", labels)
    return 0


def summarise(rows: list[dict[str, Any]], dwa: dict, target: float) -> dict[str, Any]:
    """Per recipe and seed: the first minute it beats DWA, and its final actor's numbers."""
    out: dict[str, Any] = {
        "dwa": {m: dwa[m] for m in ("success", "total_reward", "contact_wall_any")},
        "recipes": {},
    }
    for recipe in dict.fromkeys(r["recipe"] for r in rows):
        seeds = {}
        for seed in dict.fromkeys(r["seed"] for r in rows if r["recipe"] == recipe):
            mine = [r for r in rows if r["recipe"] == recipe and r["seed"] == seed]
            first = next((r["minutes"] for r in mine if r["beats_dwa"]), None)
            final = mine[-1]
            seeds[str(seed)] = {
                "first_minute_beating_dwa": first,
                "within_target": first is not None and first <= target,
                "final": {k: final[k] for k in ("minutes", "global_step", "success",
                                                 "total_reward", "total_reward_low",
                                                 "contact_wall_any", "beats_dwa")},
            }  # fmt: skip
        hits = sum(s["within_target"] for s in seeds.values())
        out["recipes"][recipe] = {"seeds": seeds, f"beat_dwa_within_{target:g}_min": hits}
    return out


def plot(rows: list[dict[str, Any]], dwa: dict, path: Path, labels: dict[str, str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, metric, label in ((axes[0], "success", "held-out success %"),
                              (axes[1], "total_reward", "held-out total reward")):  # fmt: skip
        d = dwa[metric]
        ax.axhline(d["mean"], color="k", lw=1.2, label="DWA")
        ax.axhspan(d["low"], d["high"], color="k", alpha=0.1)
        for recipe in dict.fromkeys(r["recipe"] for r in rows):
            mine = [r for r in rows if r["recipe"] == recipe]
            xs, ms, hs = [], [], []
            for index in sorted({r["index"] for r in mine}):
                at = [r for r in mine if r["index"] == index]
                if len(at) < len({r["seed"] for r in mine}):
                    continue  # a snapshot not every seed reached
                xs.append(sum(r["minutes"] for r in at) / len(at))
                m, h = ci95([r[metric] for r in at])
                ms.append(m)
                hs.append(h)
            (line,) = ax.plot(xs, ms, marker="o", ms=3, label=labels.get(recipe, recipe))
            # a rate's band stays inside 0-100 %
            low, top = (0.0, 100.0) if metric == "success" else (-math.inf, math.inf)
            ax.fill_between(xs, [max(m - h, low) for m, h in zip(ms, hs, strict=True)],
                            [min(m + h, top) for m, h in zip(ms, hs, strict=True)],
                            color=line.get_color(), alpha=0.2)  # fmt: skip
        ax.set_xlabel("minutes of training")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle("held-out routes, 1e4 steps per point; band: 95 % over seeds")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    raise SystemExit(main())
