"""The people-aware policy's ablations in one table (docs/social.md, "Ablations"): the
observation with and without the tracker's people, the reward with and without the social
term, the supervisor with and without the moving-people test.

Three policies trained with one recipe (docs/social.md, section 4) that differ in one thing
each: ``--with-people`` (people rows from the lidar tracker and the social term),
``e2td3_social`` (the bundled one: the costmap only, the social term) and ``--no-term`` (people
rows, no social term); each with its supervisor, and the first also alone and with the
moving-people test (``people_ttc`` 1 s over its supervisor). Beside them DWA, DWA with the
people cost and the bundled RL+DWA policy with its supervisor. Per setting one ``nav-core
evaluate`` per group over the same seeded episodes, kept under ``--work`` so that a rerun (or
tools/social_policy_table.py with the same ``--work``) reuses what is there.

``--tuned-supervisor FILE`` adds the bundled ``e2td3_social`` with that supervisor (one tuned
by NSGA-II with people, docs/social.md) against its own. ``--fast-recipe DIR`` adds a policy
trained with the bundled one's settings but the 30-minute recipe (3-step targets, the
regulariser's weight decayed over 100k steps; docs/learning.md), alone and with its
supervisor, against the bundled one and DWA. ``--tuned-reacting FILE`` adds ``e2td3_social``
with a supervisor tuned among the reacting crowd (``tune-supervisor --world ...``).
``--near-people-handover`` adds ``e2td3_social_dwa_near_people`` (its supervisor hands over to
``dwa_social`` while someone is within 1 m, else to pure pursuit) and
``e2td3_social_dwa_nearest_people`` (the same while that person is the nearest obstacle).

Usage: python tools/social_ablation_table.py --with-people DIR --no-term DIR [--jobs 2]
    [--tuned-supervisor FILE] [--fast-recipe DIR] [--tuned-reacting FILE]
    [--near-people-handover]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

from nav_core_trainer.evaluation import stats
from nav_core_trainer.evaluation.metrics import add_snqi, aggregate

sys.path.insert(0, str(Path(__file__).resolve().parent))
import social_policy_table as spt

PEOPLE = "people rows + social term"
COSTMAP_ONLY = "costmap only + social term (e2td3_social)"
NO_TERM = "people rows, no social term"
SUP = " + supervisor"
TTC = " + supervisor with the moving-people test"
TUNED = COSTMAP_ONLY + " + supervisor tuned with people"
REACTING = COSTMAP_ONLY + " + supervisor tuned among the reacting crowd"
FAST = "costmap only + social term, 30-minute recipe"
NEAR_PEOPLE = COSTMAP_ONLY + " + supervisor handing over to dwa_social near people"
NEAR_PEOPLE_ALGO = "e2td3_social_dwa_near_people+supervisor"
NEAREST = COSTMAP_ONLY + " + supervisor handing over to dwa_social near people, nearest only"
NEAREST_ALGO = "e2td3_social_dwa_nearest_people+supervisor"
BASELINES = ("dwa", "dwa_social", "rl+dwa+supervisor")
ROWS = (*BASELINES, PEOPLE, PEOPLE + SUP, PEOPLE + TTC, COSTMAP_ONLY + SUP, NO_TERM + SUP)
# (a, b, what the contrast ablates)
PAIRS = (
    (PEOPLE + SUP, COSTMAP_ONLY + SUP, "observation: people rows vs costmap only"),
    (PEOPLE + SUP, NO_TERM + SUP, "reward: social term vs none"),
    (PEOPLE + TTC, PEOPLE + SUP, "supervisor: moving-people test vs none"),
    (PEOPLE + SUP, "dwa", "against DWA"),
    (PEOPLE + SUP, "dwa_social", "against DWA with the people cost"),
    (PEOPLE + SUP, "rl+dwa+supervisor", "against the bundled policy + supervisor"),
)
# with --tuned-supervisor
TUNED_PAIRS = ((TUNED, COSTMAP_ONLY + SUP, "supervisor: tuned with people vs the bundled one"),)
# with --fast-recipe
FAST_PAIRS = (
    (FAST + SUP, COSTMAP_ONLY + SUP, "recipe: 30-minute vs the bundled one's"),
    (FAST + SUP, "dwa", "30-minute recipe against DWA"),
    (FAST + SUP, "dwa_social", "30-minute recipe against DWA with the people cost"),
)
# with --tuned-reacting
REACTING_PAIRS = (
    (REACTING, COSTMAP_ONLY + SUP, "supervisor: tuned among the reacting crowd vs the bundled one"),
    (REACTING, "dwa", "supervisor tuned among the reacting crowd against DWA"),
)
# with --near-people-handover
NEAR_PEOPLE_PAIRS = (
    (NEAR_PEOPLE, COSTMAP_ONLY + SUP, "hand-over: dwa_social near people vs pure pursuit"),
    (NEAR_PEOPLE, "dwa", "hand-over to dwa_social near people against DWA"),
)
NEAREST_PAIRS = (
    (NEAREST, COSTMAP_ONLY + SUP, "hand-over: dwa_social near the nearest person vs pure pursuit"),
    (NEAREST, "dwa", "hand-over to dwa_social near the nearest person against DWA"),
)
FAMILIES = (
    (*PAIRS, *TUNED_PAIRS),
    FAST_PAIRS,
    REACTING_PAIRS,
    NEAR_PEOPLE_PAIRS,
    NEAREST_PAIRS,
)
"""Each family's contrasts are Holm-corrected together (rows added later keep the earlier
families' verdicts)."""
EXTRA_ROWS = (TUNED, FAST, FAST + SUP, REACTING, NEAR_PEOPLE, NEAREST)
DEFAULT_SETTINGS = ("hospital_12", "hospital_mixed_12", "hospital_24", "layout7001_12")


def ttc_supervisor(policy: Path, work: Path) -> Path:
    """The policy's own supervisor with the moving-people test on (``people_ttc`` 1 s)."""
    params = json.loads((policy / "supervisor.json").read_text())
    path = work / "ablation_ttc_supervisor.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**params, "people_ttc": 1.0}, indent=2))
    return path


def run_setting(
    name: str,
    people: Path,
    no_term: Path,
    steps: int,
    jobs: int,
    work: Path,
    tuned: Path | None = None,
    fast: Path | None = None,
    reacting: Path | None = None,
    near_people: bool = False,
) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    """Aggregates and per-episode rows of every row of the table in one setting."""
    setting = spt.SETTINGS[name]
    run = lambda group, algos, sup=None: spt.run_group(  # noqa: E731
        name, group, algos, setting, steps, jobs, work, sup
    )
    rows = dict(run("baselines", BASELINES))
    p, n = str(people), str(no_term)
    got = run("ablation", (p, p + "+supervisor", "e2td3_social+supervisor", n + "+supervisor"))
    rows[PEOPLE] = got[p]
    rows[PEOPLE + SUP] = got[p + "+supervisor"]
    rows[COSTMAP_ONLY + SUP] = got["e2td3_social+supervisor"]
    rows[NO_TERM + SUP] = got[n + "+supervisor"]
    got = run("ablation_ttc", (p + "+supervisor",), ttc_supervisor(people, work))
    rows[PEOPLE + TTC] = got[p + "+supervisor"]
    if tuned is not None:
        rows[TUNED] = run("tuned_supervisor", ("e2td3_social+supervisor",), tuned)[
            "e2td3_social+supervisor"
        ]
    if fast is not None:
        f = str(fast)
        got = run("fast_recipe", (f, f + "+supervisor"))
        rows[FAST], rows[FAST + SUP] = got[f], got[f + "+supervisor"]
    if reacting is not None:
        got = run("reacting_supervisor", ("e2td3_social+supervisor",), reacting)
        rows[REACTING] = got["e2td3_social+supervisor"]
    if near_people:
        got = run("near_people_handover", (NEAR_PEOPLE_ALGO, NEAREST_ALGO))
        rows[NEAR_PEOPLE], rows[NEAREST] = got[NEAR_PEOPLE_ALGO], got[NEAREST_ALGO]
    add_snqi(rows, baseline="dwa")
    aggs = {a: {k: asdict(v) for k, v in aggregate(r).items()} for a, r in rows.items()}
    return aggs, rows


def write_table(results: dict[str, Any], steps: int, path: Path) -> None:
    lines = [
        "# The people-aware policy: ablations",
        "",
        "Generated by `python tools/social_ablation_table.py` (split `test`, seed 0, "
        f"{steps} steps per algorithm and setting; every row of a setting ran the same seeded "
        "episodes). Cells: mean and 95 % interval.",
        "",
        "| Setting | Algorithm | episodes | " + " | ".join(h for _, h in spt.COLUMNS) + " |",
        "|---|---|---|" + "---|" * len(spt.COLUMNS),
    ]
    for name, (aggs, _) in results.items():
        for algo in (a for a in (*ROWS, *EXTRA_ROWS) if a in aggs):
            n = int(aggs[algo]["success"]["n"])
            cells = " | ".join(spt.cell(aggs[algo], k) for k, _ in spt.COLUMNS)
            lines.append(f"| {name} | {algo} | {n} | {cells} |")
    lines += [
        "",
        "Paired contrasts (a − b on the episodes both ran, paired bootstrap 95 % interval, "
        "Holm-corrected per setting within each family: the ablation's, the 30-minute recipe's, "
        "the supervisor tuned among the reacting crowd's, the hand-over near people's):",
        "",
        "| Setting | ablates | a | b | metric | pairs | a − b | 95 % interval | Holm p | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    what = {(a, b): w for family in FAMILIES for a, b, w in family}
    for name, (_, rows) in results.items():
        for c in contrasts(rows):
            lines.append(
                f"| {name} | {what[(c.a, c.b)]} | {c.a} | {c.b} | {c.metric} | {c.n} | "
                f"{c.mean_diff:+.2f} | [{c.low:+.2f}, {c.high:+.2f}] | {c.p_holm:.3f} | "
                f"{c.verdict} |"
            )
    lines += ["", "Settings:", ""]
    for n in results:
        st = spt.SETTINGS[n]
        world = f" --world {' '.join(st.world)}" if st.world else ""
        lines.append(
            f"- `{n}`: {st.description} (`--map {st.map} --n-pedestrians {st.n_pedestrians}"
            f"{world}`)"
        )
    path.write_text("\n".join(lines) + "\n")


def contrasts(rows: dict[str, list[dict[str, Any]]]) -> list[stats.Contrast]:
    """Every family's contrasts, each family Holm-corrected over its own (:data:`FAMILIES`)."""
    out = []
    for family in FAMILIES:
        pairs = [(a, b) for a, b, _ in family if a in rows and b in rows]
        if pairs:
            out += stats.compare(rows, pairs=pairs, metrics=spt.CONTRASTS)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--with-people", type=Path, required=True, help="policy folder")
    ap.add_argument("--no-term", type=Path, required=True, help="policy folder")
    ap.add_argument("--settings", nargs="*", default=list(DEFAULT_SETTINGS),
                    choices=list(spt.SETTINGS))  # fmt: skip
    ap.add_argument("--tuned-supervisor", type=Path, help="a supervisor.json for e2td3_social")
    ap.add_argument("--fast-recipe", type=Path, help="policy folder (the 30-minute recipe)")
    ap.add_argument(
        "--tuned-reacting", type=Path, help="supervisor.json for e2td3_social (reacting crowd)"
    )
    ap.add_argument(
        "--near-people-handover",
        action="store_true",
        help="add e2td3_social_dwa_near_people and e2td3_social_dwa_nearest_people",
    )
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--work", type=Path, default=spt.ROOT / "out" / "social_policy")
    ap.add_argument("--out", type=Path, default=spt.ROOT / "docs" / "social" / "ablation.md")
    args = ap.parse_args()
    people, no_term = args.with_people.resolve(), args.no_term.resolve()
    tuned = args.tuned_supervisor.resolve() if args.tuned_supervisor else None
    fast = args.fast_recipe.resolve() if args.fast_recipe else None
    reacting = args.tuned_reacting.resolve() if args.tuned_reacting else None
    results = {
        name: run_setting(
            name,
            people,
            no_term,
            args.steps,
            args.jobs,
            args.work,
            tuned,
            fast,
            reacting,
            args.near_people_handover,
        )
        for name in args.settings
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_table(results, args.steps, args.out)
    summary = {
        name: {
            "aggregates": {
                a: {k: aggs[a][k] for k, _ in spt.COLUMNS}
                for a in (*ROWS, *EXTRA_ROWS)
                if a in aggs
            },
            "contrasts": [asdict(c) for c in contrasts(rows)],
        }
        for name, (aggs, rows) in results.items()
    }
    args.out.with_suffix(".json").write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
