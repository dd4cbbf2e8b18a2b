"""The robustness table of docs/robustness.md: `nav-core evaluate` on the held-out routes under
each real-robot perturbation at two levels, for DWA and the bundled policy, each with and
without the supervisor.

One `nav-core evaluate` run per perturbation level (``--world KEY=VALUE``), each in its own
folder under ``--out``; a level whose folder already holds ``results.json`` is not run again,
so a killed run resumes where it stopped. The table is then written between the markers of
docs/robustness.md (``--write``) or printed.

    PYTHONPATH=python python tools/robustness_table.py --out out/robustness --write
    PYTHONPATH=python python tools/robustness_table.py --out out/robustness --only nominal delay_0.1

More algorithms beside the table's: ``--algos NAME ...`` runs those into ``--out`` and
``--with-results DIR`` tabulates an earlier run's folders first (e.g. the randomised policy
beside the committed rows of docs/results/robustness/).

``--compensated`` runs the supervised algorithms under each delay again with the control step's
delay compensation (``--task task.delay_compensation=1``) and writes the before/after table of
docs/robustness.md, "Delay compensation" (its own markers; the uncompensated rows are read from
the delay levels' folders, run first for the supervised algorithms when missing).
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
DOC = ROOT / "docs" / "robustness.md"
BEGIN, END = "<!-- robustness-table:begin -->", "<!-- robustness-table:end -->"
COMP_BEGIN = "<!-- delay-compensation-table:begin -->"
COMP_END = "<!-- delay-compensation-table:end -->"

ALGOS = ("dwa", "dwa+supervisor", "rl+dwa", "rl+dwa+supervisor")

_FRONT_270 = (
    "lidar.n_beams=1081",
    f"lidar.angle_min={-math.radians(135.0):.6f}",
    f"lidar.angle_increment={math.radians(0.25):.8f}",
)

LEVELS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("nominal", "none (the perfect simulator)", ()),
    ("delay_0.1", "actuation delay 0.1 s (1 period)", ("actuation.delay_steps=1",)),
    ("delay_0.2", "actuation delay 0.2 s (2 periods)", ("actuation.delay_steps=2",)),
    ("drift_1", "odometry drift 1 % of distance", ("odometry.drift=0.01",)),
    ("drift_3", "odometry drift 3 % of distance", ("odometry.drift=0.03",)),
    ("dropout_10", "lidar dropout 10 % of beams", ("lidar.dropout=0.1",)),
    ("dropout_30", "lidar dropout 30 % of beams", ("lidar.dropout=0.3",)),
    ("lidar_270", "270° front lidar, 0.25° (1081 beams)", _FRONT_270),
    ("lidar_360_beams", "360 beams over 360°", ("lidar.n_beams=360",)),
)
"""(folder name, what it is, the engine overrides) per perturbation level, in table order."""

RUN_ORDER = (
    "nominal",
    "delay_0.2",
    "drift_3",
    "dropout_30",
    "lidar_270",
    "delay_0.1",
    "drift_1",
    "dropout_10",
    "lidar_360_beams",
)
"""The order levels are run in: the nominal one and the harder level of each first, so that a
run cut short still compares each perturbation with the perfect simulator."""

SUPERVISED = ("dwa+supervisor", "rl+dwa+supervisor")

COMPENSATED: tuple[tuple[str, str, str], ...] = (
    ("delay_0.1_compensated", "delay_0.1", "actuation delay 0.1 s (1 period)"),
    ("delay_0.2_compensated", "delay_0.2", "actuation delay 0.2 s (2 periods)"),
)
"""(folder name, the uncompensated level it repeats, what it is): the supervised algorithms
under that level's delay with ``task.delay_compensation=1``."""

COMPENSATION = ("task.delay_compensation=1",)

COLUMNS = (
    ("success", "Success %", 1),
    ("critical_pct", "Critical %", 1),
    ("contact_wall_steps", "Wall-contact steps", 2),
    ("contact_person_robot_steps", "Person contacts, robot-caused", 2),
    ("contact_person_pedestrian_steps", "Person contacts, person-caused", 2),
)
"""(metric key, column header, decimals): per-episode means with their 95 % CI."""


def run_level(
    name: str,
    overrides: tuple[str, ...],
    args: argparse.Namespace,
    task: tuple[str, ...] = (),
    algos: tuple[str, ...] | None = None,
) -> Path:
    """Runs `nav-core evaluate` for one level unless its results.json exists; its folder."""
    out = args.out / name
    if (out / "results.json").exists():
        print(f"{name}: done before ({out}/results.json)", flush=True)
        return out
    cmd = [
        sys.executable,
        "-m",
        "nav_core_trainer.cli",
        "evaluate",
        "--algos",
        *(algos or args.algos),
        "--steps",
        str(args.steps),
        "--n-pedestrians",
        str(args.n_pedestrians),
        "--seed",
        str(args.seed),
        "--jobs",
        str(args.jobs),
        "--out",
        str(out),
        "--no-progress",
    ]
    if overrides:
        cmd += ["--world", *overrides]
    if task:
        cmd += ["--task", *task]
    print(f"{name}: {' '.join(cmd)}", flush=True)
    t0 = time.monotonic()
    subprocess.run(cmd, check=True, env=os.environ.copy())
    print(f"{name}: {time.monotonic() - t0:.0f} s", flush=True)
    return out


def _cell(agg: dict | None, decimals: int) -> str:
    if not agg or agg.get("mean") is None or not math.isfinite(agg["mean"]):
        return "–"
    mean = f"{agg['mean']:.{decimals}f}"
    rate = decimals == 1  # the two % columns
    if rate and agg.get("low") is not None and agg.get("high") is not None:
        return f"{mean} [{agg['low']:.{decimals}f}, {agg['high']:.{decimals}f}]"
    ci = agg.get("ci95")
    return f"{mean} ± {ci:.{decimals}f}" if ci is not None and math.isfinite(ci) else mean


def _aggregates(folder: Path, level: str) -> dict[str, dict]:
    """``{algorithm: its aggregates}`` of one level's run in ``folder`` ({} if not run)."""
    path = folder / level / "results.json"
    return json.loads(path.read_text())["aggregates"] if path.exists() else {}


def table(args: argparse.Namespace) -> str:
    """The markdown table of every level run so far (levels not run yet are listed as such):
    the ``--with-results`` folders' algorithms first, then ``--out``'s; the last column is
    the success kept against the same algorithm's nominal level."""
    folders = [*args.with_results, args.out]
    nominal: dict[str, float] = {}
    for folder in folders:
        for algo, agg in _aggregates(folder, "nominal").items():
            nominal[algo] = agg.get("success", {}).get("mean")
    head = (
        "| perturbation | algorithm | episodes | "
        + " | ".join(c[1] for c in COLUMNS)
        + " | Success kept % |"
    )
    rows = [head, "|" + "---|" * (4 + len(COLUMNS))]
    missing = []
    for name, label, _overrides in LEVELS:
        found = [_aggregates(folder, name) for folder in folders]
        if not any(found):
            missing.append(name)
            continue
        for aggregates in found:
            for algo, agg in aggregates.items():
                n = agg.get("success", {}).get("n", "")
                cells = [_cell(agg.get(key), d) for key, _, d in COLUMNS]
                base, now = nominal.get(algo), agg.get("success", {}).get("mean")
                kept = f"{100 * now / base:.0f}" if base and now is not None else "–"
                rows.append(f"| {label} | `{algo}` | {n} | " + " | ".join(cells) + f" | {kept} |")
    text = "\n".join(rows)
    if missing:
        text += "\n\nNot run yet: " + ", ".join(missing) + "."
    cfg = (
        f"{args.steps} steps per algorithm, {args.n_pedestrians} people, held-out routes, "
        f"seed {args.seed}"
    )
    return (
        f"{cfg}. Cells: per-episode mean ± 95 % CI (Student t), or for rates mean [low, high] "
        f"(Wilson for success, bootstrap for Critical %).\n\n{text}"
    )


def compensation_table(args: argparse.Namespace) -> str:
    """The supervised algorithms under each delay without and with delay compensation."""
    head = "| delay | algorithm | compensation | episodes | " + " | ".join(c[1] for c in COLUMNS)
    rows = [head + " |", "|" + "---|" * (4 + len(COLUMNS))]
    nominal = args.out / "nominal" / "results.json"
    sources = [("nominal", "none", "–", nominal)] if nominal.exists() else []
    for name, plain, label in COMPENSATED:
        sources.append((plain, label, "off", args.out / plain / "results.json"))
        sources.append((name, label, "**on**", args.out / name / "results.json"))
    missing = []
    for name, label, comp, path in sources:
        if not path.exists():
            missing.append(name)
            continue
        aggregates = json.loads(path.read_text())["aggregates"]
        for algo in SUPERVISED:
            agg = aggregates.get(algo)
            if agg is None:
                continue
            n = agg.get("success", {}).get("n", "")
            cells = [_cell(agg.get(key), d) for key, _, d in COLUMNS]
            rows.append(f"| {label} | `{algo}` | {comp} | {n} | " + " | ".join(cells) + " |")
    text = "\n".join(rows)
    if missing:
        text += "\n\nNot run yet: " + ", ".join(missing) + "."
    return (
        f"{args.steps} steps per algorithm, {args.n_pedestrians} people, held-out routes, "
        f"seed {args.seed}; cells as above.\n\n{text}"
    )


def write_doc(text: str, begin: str = BEGIN, end: str = END) -> None:
    replace_block(DOC, begin, end, text)
    print(f"wrote the table into {DOC}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("out/robustness"))
    p.add_argument("--steps", type=int, default=10_000, help="per algorithm (the paper's 1e4)")
    p.add_argument("--n-pedestrians", type=int, default=12)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=1, help="nav-core evaluate --jobs")
    p.add_argument("--only", nargs="*", help="level folder names to run (default: all)")
    p.add_argument("--algos", nargs="+", default=list(ALGOS), help="nav-core evaluate --algos")
    p.add_argument(
        "--with-results",
        type=Path,
        nargs="*",
        default=[],
        help="earlier runs' folders (one sub-folder per level) whose rows come first",
    )
    p.add_argument("--table-only", action="store_true", help="run nothing, only the table")
    p.add_argument("--write", action="store_true", help="write the table into docs/robustness.md")
    p.add_argument(
        "--compensated",
        action="store_true",
        help="the supervised algorithms under each delay with delay compensation, and their table",
    )
    args = p.parse_args(argv)
    if args.compensated:
        return main_compensated(args)
    names = [lv[0] for lv in LEVELS]
    unknown = sorted(set(args.only or ()) - set(names))
    if unknown:
        p.error(f"unknown levels {unknown}; expected some of {names}")
    if not args.table_only:
        by_name = {lv[0]: lv[2] for lv in LEVELS}
        for name in RUN_ORDER:
            if args.only and name not in args.only:
                continue
            run_level(name, by_name[name], args)
            if args.write:  # the table grows as levels finish
                write_doc(table(args))
    text = table(args)
    if args.write:
        write_doc(text)
    else:
        print(text)
    return 0


def main_compensated(args: argparse.Namespace) -> int:
    """``--compensated``: each delay level (when missing) and its compensated repetition."""
    by_name = {lv[0]: lv[2] for lv in LEVELS}
    if not args.table_only:
        for name, plain, _label in COMPENSATED:
            if args.only and name not in args.only and plain not in args.only:
                continue
            # (only the supervised algorithms: what the table compares)
            run_level(plain, by_name[plain], args, algos=SUPERVISED)
            run_level(name, by_name[plain], args, task=COMPENSATION, algos=SUPERVISED)
    text = compensation_table(args)
    if args.write:
        write_doc(text, COMP_BEGIN, COMP_END)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
