"""The people-aware policy against DWA, DWA with the people cost and the bundled policy: the
tables of docs/social.md, section "The people-aware policy".

Each setting (held-out hospital routes or a held-out generated layout, a crowd size, a crowd
mix) is one ``nav-core evaluate`` over the same seeded episodes for every algorithm (1e4 steps
per algorithm by default). Per setting: success, time to goal, personal-space intrusion,
person contacts by cause, SNQI, Critical %, wall contacts and return; then the paired
contrasts (the same episodes, paired bootstrap, Holm-corrected over the table) of the
people-aware policy with its supervisor against DWA and against the bundled one with its
supervisor.

Each setting's evaluation is kept under ``--work`` (``{work}/{setting}/results.json``); a
rerun reuses the settings already there with the same configuration, so a killed run
resumes where it stopped.

Usage: python tools/social_policy_table.py [--settings hospital_12 layout7001_12] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from nav_core_trainer.evaluation import stats
from nav_core_trainer.evaluation.evaluate import EvalConfig, evaluate
from nav_core_trainer.evaluation.metrics import METRICS, add_snqi, aggregate

ROOT = Path(__file__).resolve().parents[1]
GROUPS = {
    "baselines": ("dwa", "dwa_social", "rl+dwa+supervisor"),
    "social": ("e2td3_social", "e2td3_social+supervisor"),
    "yielding": ("e2td3_social+supervisor",),
}
YIELDING = "e2td3_social+supervisor, people_ttc 1 s"
"""The ablation of the supervisor's moving-people test: the same policy and supervisor with
``people_ttc`` 1 s set over its parameters (docs/social.md, section 3)."""
ALGOS = GROUPS["baselines"] + GROUPS["social"] + (YIELDING,)
NEW = "e2td3_social+supervisor"
BASELINES = ("dwa", "rl+dwa+supervisor")

REACTIONS = (  # the crowd mix the people-aware policy was trained against (docs/social.md)
    "crowd.reaction.impassive=0.2",
    "crowd.reaction.surprised=0.1",
    "crowd.reaction.curious=0.1",
    "crowd.reaction.scared=0.1",
    "crowd.reaction.threatening=0.05",
    "crowd.kind.patient=0.2",
    "crowd.kind.staff=0.2",
    "crowd.kind.trolley=0.05",
)


@dataclass(frozen=True)
class Setting:
    """One evaluation: a map, a crowd size and engine overrides over the default world."""

    description: str
    map: str = "hospital"
    n_pedestrians: int = 12
    world: tuple[str, ...] = ()


SETTINGS: dict[str, Setting] = {
    "hospital_12": Setting("held-out hospital routes, 12 people (today's social force)"),
    "hospital_24": Setting("held-out hospital routes, 24 people", n_pedestrians=24),
    "layout7001_12": Setting("generated layout 7001, 12 people", map="layout:7001"),
    "layout7002_12": Setting("generated layout 7002, 12 people", map="layout:7002"),
    "layout7001_24": Setting("generated layout 7001, 24 people", "layout:7001", 24),
    "layout7002_24": Setting("generated layout 7002, 24 people", "layout:7002", 24),
    "hospital_mixed_12": Setting(
        "held-out hospital routes, 12 people, reactions and kinds (the training crowd)",
        world=REACTIONS,
    ),
}

# (results.json metric, column header)
COLUMNS = [
    ("success", "Success %"),
    ("time_to_goal", "Time to goal [s]"),
    ("intrusion_pct", "Personal space %"),
    ("contact_person_robot_any", "Robot-caused person-contact eps %"),
    ("contact_person_pedestrian_steps", "Person-caused contact steps"),
    ("snqi", "SNQI"),
    ("critical_pct", "Critical %"),
    ("contact_wall_any", "Wall-contact eps %"),
    ("total_reward", "Return"),
]
CONTRASTS = ("success", "total_reward", "time_to_goal", "intrusion_pct", "snqi")


def run_group(
    name: str,
    group: str,
    algos: tuple[str, ...],
    setting: Setting,
    steps: int,
    jobs: int,
    work: Path,
    supervisor: Path | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """Per-episode rows of ``algos`` in one setting (reused when ``work`` holds them), with
    ``supervisor`` (a parameter file) for every ``+supervisor`` if given."""
    out = work / name / group
    done = out / "results.json"
    same = dict(world=list(setting.world), steps=steps, map=setting.map,
                n_pedestrians=setting.n_pedestrians, algos=list(algos),
                supervisor=None if supervisor is None else str(supervisor))  # fmt: skip
    if done.exists():
        old = json.loads(done.read_text())
        if all(old["config"].get(k) == v for k, v in same.items()):
            print(f"{name}/{group}: reusing {done}")
            # results.json writes an undefined metric (NaN) as null
            return {
                algo: [{k: math.nan if v is None else v for k, v in row.items()} for row in rows]
                for algo, rows in old["episodes"].items()
            }
    print(f"{name}/{group}: evaluating {', '.join(algos)} over {steps} steps each")
    cfg = EvalConfig(
        algos=algos, steps=steps, world=setting.world, out=out, split="test", map=setting.map,
        n_pedestrians=setting.n_pedestrians, jobs=jobs, supervisor=supervisor,
    )  # fmt: skip
    return evaluate(cfg).per_episode


def supervisor_file(group: str, work: Path) -> Path | None:
    """The yielding group's supervisor: the policy's own, with the moving-people test on."""
    if group != "yielding":
        return None
    from nav_core.policy import bundled_policy

    params = json.loads((bundled_policy("e2td3_social") / "supervisor.json").read_text())
    path = work / "yielding_supervisor.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**params, "people_ttc": 1.0}, indent=2))
    return path


def run_setting(
    name: str, setting: Setting, steps: int, jobs: int, work: Path, groups: tuple[str, ...]
) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    """Aggregates and per-episode rows of every algorithm in one setting. The baselines and
    the people-aware policy are evaluated apart (the same seeded episodes: an algorithm's
    episodes do not depend on which others run) and merged; SNQI is normalised against
    DWA's episodes, as in one evaluation."""
    per_episode: dict[str, list[dict[str, Any]]] = {}
    for group in groups:
        supervisor = supervisor_file(group, work)
        rows = run_group(name, group, GROUPS[group], setting, steps, jobs, work, supervisor)
        if group == "yielding":
            rows = {YIELDING: rows[GROUPS[group][0]]}
        per_episode.update(rows)
    if "dwa" in per_episode:
        add_snqi(per_episode, baseline="dwa")
    aggs = {
        a: {k: asdict(v) for k, v in aggregate(rows).items()} for a, rows in per_episode.items()
    }
    return aggs, per_episode


def cell(agg: dict[str, Any], key: str) -> str:
    """``mean [low, high]`` (a rate's interval, in %) or ``mean ± half-width``."""
    m = agg[key]
    mean, low, high, half = (float(m[k]) for k in ("mean", "low", "high", "ci95"))
    rate = METRICS[key].percent or METRICS[key].unit == "%"
    if rate and math.isfinite(low) and math.isfinite(high):
        return f"{mean:.1f} [{low:.1f}, {high:.1f}]"
    return f"{mean:.2f} ± {half:.2f}" if math.isfinite(half) else f"{mean:.2f}"


def contrasts(per_episode: dict[str, list[dict[str, Any]]]) -> list[stats.Contrast]:
    """The new policy with its supervisor against each baseline, on the same episodes."""
    pairs = [(NEW, b) for b in BASELINES]
    if YIELDING in per_episode:
        pairs.append((YIELDING, NEW))
    return stats.compare(per_episode, pairs=pairs, metrics=CONTRASTS)


def write_tables(results: dict[str, Any], steps: int, path: Path) -> None:
    lines = [
        "# The people-aware policy against DWA and the bundled policy",
        "",
        "Generated by `python tools/social_policy_table.py` (split `test`, seed 0, "
        f"{steps} steps per algorithm and setting, `nav-core evaluate` per setting; every "
        "algorithm of a setting ran the same seeded episodes). Cells: mean and 95 % interval "
        "(Wilson for episode rates, bootstrap for shares of steps, Student t otherwise).",
        "",
        "| Setting | Algorithm | episodes | " + " | ".join(h for _, h in COLUMNS) + " |",
        "|---|---|---|" + "---|" * len(COLUMNS),
    ]
    for name, (aggs, _) in results.items():
        for algo in ALGOS:
            n = int(aggs[algo]["success"]["n"])
            cells = " | ".join(cell(aggs[algo], k) for k, _ in COLUMNS)
            lines.append(f"| {name} | {algo} | {n} | {cells} |")
    lines += [
        "",
        f"Paired contrasts of `{NEW}` (a) against each baseline (b), and of the yielding "
        f"supervisor (a) against `{NEW}` (b): mean of a − b on the "
        "episodes both ran, paired-bootstrap 95 % interval, Holm-corrected per setting over "
        "the contrasts shown; the verdict says whether a is better, worse or not "
        "distinguishable.",
        "",
        "| Setting | b | metric | pairs | a − b | 95 % interval | Holm p | verdict |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, (_, per_episode) in results.items():
        for c in contrasts(per_episode):
            lines.append(
                f"| {name} | {c.b} | {c.metric} | {c.n} | {c.mean_diff:+.2f} | "
                f"[{c.low:+.2f}, {c.high:+.2f}] | {c.p_holm:.3f} | {c.verdict} |"
            )
    lines += ["", "Settings:", ""]
    for n in results:
        st = SETTINGS[n]
        world = f" --world {' '.join(st.world)}" if st.world else ""
        lines.append(
            f"- `{n}`: {st.description} (`--map {st.map} --n-pedestrians {st.n_pedestrians}"
            f"{world}`)"
        )
    path.write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settings", nargs="*", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument(
        "--groups",
        nargs="*",
        default=list(GROUPS),
        choices=list(GROUPS),
        help="evaluate only these algorithm groups (the table needs both)",
    )
    ap.add_argument("--work", type=Path, default=ROOT / "out" / "social_policy")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "social")
    args = ap.parse_args()
    results = {
        name: run_setting(
            name, SETTINGS[name], args.steps, args.jobs, args.work, tuple(args.groups)
        )
        for name in args.settings
    }
    if set(args.groups) != set(GROUPS):
        print("evaluated only some groups: no tables written")
        return
    args.out.mkdir(parents=True, exist_ok=True)
    write_tables(results, args.steps, args.out / "policy.md")
    summary = {
        name: {
            "aggregates": {a: {k: aggs[a][k] for k, _ in COLUMNS} for a in ALGOS},
            "contrasts": [asdict(c) for c in contrasts(per_episode)],
        }
        for name, (aggs, per_episode) in results.items()
    }
    (args.out / "policy.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {args.out / 'policy.md'}")


if __name__ == "__main__":
    main()
