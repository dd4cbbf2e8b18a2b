"""Evaluation reports: tables (Markdown, CSV), results JSON, the metric bar chart, Table I.

Input everywhere is ``{algo: {metric: Aggregate}}`` from
:func:`nav_core_trainer.evaluation.metrics.aggregate`
(algorithms in table order). :data:`PAPER_TABLE_I` holds the paper's Table I (simulation, sparse
reward) so that a reproduction can be printed beside it.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from nav_core.files import atomic_write
from nav_core_trainer.evaluation.metrics import METRICS, Aggregate

__all__ = [
    "ALGO_LABELS",
    "FIGURE_METRICS",
    "PAPER_TABLE_I",
    "TABLE_I_METRICS",
    "fmt",
    "plot_metrics",
    "table_i_markdown",
    "write_json",
    "write_table_csv",
    "write_table_md",
]

TABLE_I_METRICS = (
    "total_reward",
    "total_r_collision",
    "timesteps",
    "mse_expert_pct",
    "critical_pct",
)
"""The columns of the paper's Table I, in its order."""

FIGURE_METRICS = (
    *TABLE_I_METRICS,
    "success",
    "timeout",
    "contact_person_any",
    "contact_person_robot_any",
    "contact_wall_any",
    "path_length",
    "time_to_goal",
    "spl_pct",
    "stalled_pct",
    "jerk_rms",
    "min_person_distance",
    "ttc_min",
    "intrusion_pct",
    "zone_intimate_pct",
    "zone_personal_pct",
    "safe_pct",
    "backoff_pct",
    "switch_events",
    "snqi",
)
"""The panels of metrics.png: Table I, outcomes, efficiency and the people metrics (every
metric is in table.md, table.csv and results.json)."""

TABLE_I_EXTRA = ("success", "path_length")
"""Columns we add to Table I (the paper has none): standing still earns about what DWA earns
under the sparse reward, so success and distance driven belong beside the return."""

ALGO_LABELS = {
    "dwa": "DWA",
    "rl": "RL",
    "rl+dwa": "RL+DWA",
    "rl+dwa+supervisor": "RL+DWA+Supervisor",
}

PAPER_TABLE_I: dict[str, dict[str, tuple[float, float]]] = {
    "dwa": {
        "total_reward": (15.8, 40.7),
        "total_r_collision": (-175.7, 23.3),
        "timesteps": (225.5, 20.9),
        "mse_expert_pct": (0.0, 0.0),
        "critical_pct": (4.8, 3.3),
    },
    "rl": {
        "total_reward": (-3.2, 45.8),
        "total_r_collision": (-94.0, 18.3),
        "timesteps": (296.3, 40.0),
        "mse_expert_pct": (55.3, 12.4),
        "critical_pct": (20.4, 10.9),
    },
    "rl+dwa": {
        "total_reward": (53.7, 37.2),
        "total_r_collision": (-83.5, 14.0),
        "timesteps": (226.1, 27.0),
        "mse_expert_pct": (23.2, 3.0),
        "critical_pct": (11.4, 6.2),
    },
    "rl+dwa+supervisor": {
        "total_reward": (64.8, 30.9),
        "total_r_collision": (-89.5, 18.1),
        "timesteps": (221.9, 25.2),
        "mse_expert_pct": (20.8, 1.0),
        "critical_pct": (3.5, 0.7),
    },
}
"""Paper Table I (mean +- interval), per algorithm and metric. The DWA row's MSE is 0.0 %."""


def label(algo: str, depth: int = 1) -> str:
    """Display name of an algorithm key (``rl+dwa`` -> ``RL+DWA``; a path keeps its last
    ``depth`` folders: ``runs/a/export`` -> ``export``, with ``depth`` 2 ``a/export``)."""
    if algo in ALGO_LABELS:
        return ALGO_LABELS[algo]
    base, sup = (
        (algo[: -len("+supervisor")], True) if algo.endswith("+supervisor") else (algo, False)
    )
    name = ALGO_LABELS.get(base, "/".join(Path(base).parts[-depth:]) or base)
    return f"{name}+Supervisor" if sup else name


def labels(algos: Iterable[str]) -> dict[str, str]:
    """Display names of one table's algorithms, told apart: policies exported to folders of
    one name (``runs/a/export``, ``runs/b/export``) show as many parent folders as it takes."""
    algos = list(dict.fromkeys(algos))
    names = {a: label(a) for a in algos}
    for depth in range(2, 1 + max((len(Path(a).parts) for a in algos), default=1)):
        clash = [a for a in algos if list(names.values()).count(names[a]) > 1]
        if not clash:
            break
        names.update({a: label(a, depth) for a in clash})
    return names


def fmt(mean: float, half: float, digits: int = 1) -> str:
    """``"mean +- half"`` with ``digits`` decimals (``"n/a"`` for a NaN mean)."""
    if not math.isfinite(mean):
        return "n/a"
    if not math.isfinite(half):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {half:.{digits}f}"


def fmt_agg(agg: Aggregate, digits: int = 1) -> str:
    """An aggregate as ``"mean ± half"`` (symmetric interval) or ``"mean [low, high]"`` (a
    rate's interval, which stays inside 0-100 %)."""
    if agg.symmetric or not math.isfinite(agg.mean):
        return fmt(agg.mean, agg.ci95, digits)
    lo, hi = agg.interval
    return f"{agg.mean:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _header(key: str) -> str:
    info = METRICS[key]
    unit = f" [{info.unit}]" if info.unit and info.unit not in ("%", "steps") else ""
    return info.label + unit


def write_table_md(
    results: Mapping[str, Mapping[str, Aggregate]],
    path: Path,
    *,
    metrics: Sequence[str] | None = None,
    title: str = "",
    notes: Sequence[str] = (),
) -> Path:
    """One row per algorithm, one column per metric, cells ``mean ± 95 % CI`` (rates:
    ``mean [low, high]``).

    Wide tables are split into groups of columns (Table I's first, then the others).
    """
    keys = list(metrics or METRICS)
    groups = [
        [k for k in keys if k in TABLE_I_METRICS],
        [k for k in keys if k not in TABLE_I_METRICS],
    ]
    lines = [f"# {title}", ""] if title else []
    n_eps = {a: max((agg.n for agg in r.values()), default=0) for a, r in results.items()}
    names = labels(results)
    for group in (g for g in groups if g):
        for start in range(0, len(group), 7):
            cols = group[start : start + 7]
            lines.append("| Algorithm | episodes | " + " | ".join(_header(k) for k in cols) + " |")
            lines.append("|---|---:|" + "---:|" * len(cols))
            for algo, res in results.items():
                cells = [fmt_agg(res[k]) for k in cols]
                lines.append(f"| {names[algo]} | {n_eps[algo]} | " + " | ".join(cells) + " |")
            lines.append("")
    lines += [
        "Cells: mean and 95 % confidence interval over episodes: `mean ± half-width` (Student t)"
        " or, for rates in %, `mean [low, high]` (Wilson for episode rates, bootstrap for"
        " shares of steps), which stays inside 0-100 %."
    ]
    lines += list(notes)
    return atomic_write(path, "\n".join(lines) + "\n", parents=True)


def write_table_csv(results: Mapping[str, Mapping[str, Aggregate]], path: Path) -> Path:
    """Long format: ``algo, metric, mean, ci95, n, low, high`` (one row per algorithm and
    metric; ``low``/``high`` bound the 95 % interval, ``ci95`` is half its width)."""
    rows = [["algo", "metric", "mean", "ci95", "n", "low", "high"]]
    for algo, res in results.items():
        for key, agg in res.items():
            lo, hi = agg.interval
            rows.append([algo, key, repr(agg.mean), repr(agg.ci95), str(agg.n), repr(lo), repr(hi)])
    import io

    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return atomic_write(path, buf.getvalue(), parents=True)


def _json_safe(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, Mapping):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, Aggregate):
        return _json_safe(x.to_dict())
    if isinstance(x, Path):
        return str(x)
    return x


def write_json(data: Mapping[str, Any], path: Path) -> Path:
    """JSON with NaN/inf written as ``null``, Paths as strings, Aggregates as dicts."""
    return atomic_write(path, json.dumps(_json_safe(data), indent=2) + "\n", parents=True)


def plot_metrics(
    results: Mapping[str, Mapping[str, Aggregate]],
    path: Path,
    *,
    metrics: Sequence[str] | None = None,
) -> Path:
    """Bar chart, one panel per metric (default :data:`FIGURE_METRICS`), one bar per algorithm
    with its 95 % interval as error bar (clipped at 0 for a metric with a unit: counts,
    distances, times, speeds and shares cannot be negative, a Student-t interval can)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [
        k
        for k in (metrics or FIGURE_METRICS)
        if any(math.isfinite(r[k].mean) for r in results.values())
    ]
    cols = min(5, max(1, len(keys)))
    rows = max(1, math.ceil(len(keys) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.9 * rows), squeeze=False)
    algos = list(results)
    colors = [f"C{i}" for i in range(len(algos))]
    for ax, key in zip(axes.flat, keys, strict=False):
        means = [results[a][key].mean for a in algos]
        means = [m if math.isfinite(m) else 0.0 for m in means]
        # asymmetric error bars: a rate's interval stays inside 0-100 %
        errs = [[0.0] * len(algos), [0.0] * len(algos)]
        for j, a in enumerate(algos):
            lo, hi = results[a][key].interval
            if METRICS[key].unit:
                lo = max(lo, 0.0)
            if math.isfinite(lo) and math.isfinite(hi):
                errs[0][j], errs[1][j] = max(means[j] - lo, 0.0), max(hi - means[j], 0.0)
        ax.bar(
            range(len(algos)),
            means,
            yerr=errs,
            color=colors,
            capsize=3,
        )
        ax.set_xticks(
            range(len(algos)), list(labels(algos).values()), rotation=30, ha="right", fontsize=7
        )
        info = METRICS[key]
        unit = f" [{info.unit}]" if info.unit and not info.label.endswith(info.unit) else ""
        ax.set_title(info.label + unit, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    for ax in list(axes.flat)[len(keys) :]:
        ax.axis("off")
    fig.suptitle(
        "mean and 95 % CI over episodes (rates: Wilson; shares of steps: bootstrap)", fontsize=10
    )
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def table_i_markdown(results: Mapping[str, Mapping[str, Aggregate]]) -> str:
    """The paper's Table I with our numbers beside the paper's, one row per algorithm."""
    head = (
        "| Algorithm | "
        + " | ".join(f"{METRICS[k].label} (ours) | (paper)" for k in TABLE_I_METRICS)
        + " | "
        + " | ".join(f"{METRICS[k].label} (ours)" for k in TABLE_I_EXTRA)
        + " |"
    )
    lines = [head, "|---|" + "---:|---:|" * len(TABLE_I_METRICS) + "---:|" * len(TABLE_I_EXTRA)]
    names = labels(results)
    for algo, res in results.items():
        paper = PAPER_TABLE_I.get(algo, {})
        cells = []
        for k in TABLE_I_METRICS:
            ours = fmt_agg(res[k])
            theirs = fmt(*paper[k]) if k in paper else "—"
            if k in ("mse_expert_pct", "critical_pct") and k in paper:
                theirs += " %" if theirs != "n/a" else ""
            cells += [ours + (" %" if k.endswith("_pct") and ours != "n/a" else ""), theirs]
        for k in TABLE_I_EXTRA:
            if k not in res:
                cells.append("—")
            elif METRICS[k].percent:  # aggregates hold shares in % already
                cells.append(fmt_agg(res[k]) + " %")
            else:
                cells.append(fmt_agg(res[k]))
        lines.append(f"| {names[algo]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
