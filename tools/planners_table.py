"""The "every planner" table of docs/planners.md: `nav-core evaluate` of every local planner and
the E2TD3 policies trained toward DWA and toward MPPI, on the held-out routes of the built-in
hospital and two generated layouts (1e4 steps per algorithm, 12 people).

One `nav-core evaluate` run per map, each in its own folder under ``--out``; a map whose
folder already holds ``results.json`` is not run again, so a killed run resumes. The table is
written between the markers of docs/planners.md (``--write``) or printed.

    PYTHONPATH=python python tools/planners_table.py --rl-mppi RUN/export --write
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

from doc_block import replace_block

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "planners.md"
BEGIN, END = "<!-- planners-table:begin -->", "<!-- planners-table:end -->"

MAPS = ("hospital", "layout:7001", "layout:7002")
PLANNERS = ("dwa", "mppi", "orca", "social_force", "rl+dwa")
"""The registry's planners; RL+MPPI is the exported policy given by ``--rl-mppi``."""
LABELS = {
    "dwa": "DWA",
    "mppi": "MPPI",
    "orca": "ORCA",
    "social_force": "social force",
    "rl+dwa": "RL+DWA",
}

COLUMNS = (
    ("success", "success %", 1, "rate"),
    ("total_reward", "return", 1, "mean"),
    ("critical_pct", "Critical %", 1, "rate"),
    ("time_to_goal", "time to goal [s]", 1, "mean"),
    ("contact_wall_any", "episodes w/ wall contact %", 1, "rate"),
    ("contact_person_any", "episodes w/ person contact %", 1, "rate"),
    ("contact_person_robot_any", "episodes w/ robot-caused person contact %", 1, "rate"),
)
"""(metric key, column header, decimals, style): "rate" cells carry their interval."""


def _slug(map_name: str) -> str:
    return map_name.replace(":", "_")


def run_map(map_name: str, args: argparse.Namespace) -> Path:
    """Runs `nav-core evaluate` for one map unless its results.json exists; its folder."""
    out = args.out / _slug(map_name)
    if (out / "results.json").exists():
        print(f"{map_name}: done before ({out}/results.json)", flush=True)
        return out
    algos = [*PLANNERS, str(args.rl_mppi)]
    cmd = [
        sys.executable, "-m", "nav_core_trainer.cli", "evaluate", "--algos", *algos,
        "--steps", str(args.steps), "--n-pedestrians", str(args.n_pedestrians),
        "--split", "test", "--map", map_name, "--seed", str(args.seed),
        "--jobs", str(args.jobs), "--out", str(out), "--no-progress",
    ]  # fmt: skip
    print(f"{map_name}: {' '.join(cmd)}", flush=True)
    t0 = time.monotonic()
    subprocess.run(cmd, check=True, env=os.environ.copy())
    print(f"{map_name}: {time.monotonic() - t0:.0f} s", flush=True)
    return out


def _cell(agg: dict | None, decimals: int, style: str) -> str:
    if not agg or agg.get("mean") is None or not math.isfinite(agg["mean"]):
        return "–"
    mean = f"{agg['mean']:.{decimals}f}"
    if style == "rate" and agg.get("low") is not None and agg.get("high") is not None:
        return f"{mean} [{agg['low']:.{decimals}f}, {agg['high']:.{decimals}f}]"
    ci = agg.get("ci95")
    if style == "mean" and ci is not None and math.isfinite(ci):
        return f"{mean} ± {ci:.{decimals}f}"
    return mean


def table(args: argparse.Namespace) -> str:
    """The markdown table of every map run so far."""
    head = "| map | algorithm | episodes | " + " | ".join(c[1] for c in COLUMNS)
    head += " | person contacts robot-caused / person-caused |"
    rows = [head, "|---|---|" + "---:|" * (2 + len(COLUMNS))]
    missing = []
    for map_name in MAPS:
        path = args.out / _slug(map_name) / "results.json"
        if not path.exists():
            missing.append(map_name)
            continue
        aggregates = json.loads(path.read_text())["aggregates"]
        for algo, agg in aggregates.items():
            label = LABELS.get(algo, "RL+MPPI")
            n = agg.get("success", {}).get("n", "")
            cells = [_cell(agg.get(key), d, style) for key, _, d, style in COLUMNS]
            by = (
                _cell(agg.get("contact_person_robot_steps"), 1, "mean")
                + " / "
                + _cell(agg.get("contact_person_pedestrian_steps"), 1, "mean")
            )
            rows.append(f"| {map_name} | {label} | {n} | " + " | ".join(cells) + f" | {by} |")
    text = "\n".join(rows)
    if missing:
        text += "\n\nNot run yet: " + ", ".join(missing) + "."
    return text


CONTRASTS = (("rl+dwa", "dwa"), ("RL+MPPI", "mppi"))
"""Each E2TD3 policy against the planner it was regularised toward."""
CONTRAST_METRICS = ("success", "total_reward", "critical_pct", "time_to_goal")


def contrasts(args: argparse.Namespace) -> str:
    """Paired contrasts (the same episodes; paired bootstrap, Holm-corrected over each map's
    contrasts) of each E2TD3 policy against its expert."""
    from nav_core_trainer.evaluation.stats import compare

    rows = [
        "| map | contrast | metric | pairs | difference [95 % interval] | p (Holm) | verdict |",
        "|---|---|---|---:|---:|---:|---|",
    ]
    for map_name in MAPS:
        path = args.out / _slug(map_name) / "results.json"
        if not path.exists():
            continue
        episodes = json.loads(path.read_text())["episodes"]
        # (a metric an episode has none of, e.g. time to goal of a failure, is None there)
        named = {
            (k if k in LABELS else "RL+MPPI"): [
                {m: (math.nan if x is None else x) for m, x in row.items()} for row in rows
            ]
            for k, rows in episodes.items()
        }
        pairs = [(a, b) for a, b in CONTRASTS if a in named and b in named]
        for c in compare(named, pairs, CONTRAST_METRICS):
            a = LABELS.get(c.a, c.a)
            b = LABELS.get(c.b, c.b)
            rows.append(
                f"| {map_name} | {a} − {b} | {c.metric} | {c.n} | "
                f"{c.mean_diff:+.1f} [{c.low:+.1f}, {c.high:+.1f}] | {c.p_holm:.3g} | "
                f"{c.verdict} |"
            )
    return "\n".join(rows)


def write_doc(text: str) -> None:
    replace_block(DOC, BEGIN, END, text)
    print(f"wrote the table into {DOC}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rl-mppi", type=Path, required=True, help="the RL+MPPI export folder")
    p.add_argument("--out", type=Path, default=Path("out/planners"))
    p.add_argument("--steps", type=int, default=10_000, help="per algorithm (the paper's 1e4)")
    p.add_argument("--n-pedestrians", type=int, default=12)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=1, help="nav-core evaluate --jobs")
    p.add_argument("--table-only", action="store_true", help="run nothing, only the table")
    p.add_argument("--write", action="store_true", help="write the table into docs/planners.md")
    args = p.parse_args(argv)
    if not args.table_only:
        if not (args.rl_mppi / "policy.json").is_file():
            p.error(f"--rl-mppi {args.rl_mppi}: no exported policy there (policy.json)")
        for map_name in MAPS:
            run_map(map_name, args)
    text = table(args) + "\n\n" + contrasts(args)
    if args.write:
        write_doc(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
