"""The report of ``nav-core benchmark``: leaderboard, results.json, figures, trajectories, GIFs.

- ``leaderboard.md``: every algorithm by metric family (task, safety, social space, motion,
  the supervisor), pooled over the suite's episodes, with the paired contrast of each algorithm
  against the first one (Holm-corrected over the leaderboard's metrics); then success per
  scenario and every per-scenario difference from the first algorithm on the headline metrics
  (a second Holm family).
- ``results.json``: the configuration, the scenarios (their YAML form), every episode's
  metrics, the intervals per scenario and pooled, both families of contrasts, SNQI's baseline.
- ``figures/{metric}.png``: small multiples, one panel per scenario, one bar per algorithm.
- ``trajectories/{scenario}/{algo}.png``: every episode's robot path (green: success, red:
  failure) and the people's paths over the map.
- ``gifs/{scenario}.gif``: episode 0 of every algorithm side by side.
- :func:`scenario_picture`: a scenario's definition drawn over its map (docs/benchmark.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nav_core import controllers
from nav_core.maps import GridMap
from nav_core.recording import Episode
from nav_core.scenarios import Scenario
from nav_core_trainer.evaluation.metrics import METRICS, Aggregate
from nav_core_trainer.evaluation.report import labels, write_json

__all__ = [
    "FAMILIES",
    "HEADLINE",
    "SMALL_MULTIPLES",
    "leaderboard_markdown",
    "scenario_picture",
    "trajectory_picture",
    "write_report",
]

FAMILIES: dict[str, tuple[str, ...]] = {
    "Task": ("success", "timeout", "spl_pct", "time_to_goal", "path_efficiency_pct"),
    "Safety": (
        "collision_steps",
        "contact_person_any",
        "contact_person_robot_any",
        "contact_wall_any",
        "near_miss_steps",
        "min_person_distance",
        "ttc_min",
    ),
    "Social space": (
        "intrusion_pct",
        "zone_intimate_pct",
        "zone_personal_pct",
        "space_compliance_pct",
    ),
    "Motion": (
        "velocity_mean",
        "acceleration_mean",
        "jerk_mean",
        "path_irregularity",
        "stalled_time",
        "failure_to_progress",
    ),
    "Overall": ("snqi",),
    "Supervisor": ("safe_pct", "backoff_pct", "switch_events"),
}
"""The leaderboard's metric families (definitions: docs/metrics.md)."""

HEADLINE = ("success", "collision_steps", "min_person_distance", "time_to_goal", "snqi")
"""Metrics contrasted per scenario."""

SMALL_MULTIPLES = (
    "success",
    "collision_steps",
    "min_person_distance",
    "intrusion_pct",
    "time_to_goal",
    "snqi",
)
"""Metrics drawn as small multiples (one panel per scenario)."""


def _compact(x: Any) -> Any:
    """``x`` for results.json: Aggregates as dicts, floats to 6 significant digits (the file
    holds every episode's metrics; 17 digits would triple it for nothing)."""
    if isinstance(x, Aggregate):
        x = x.to_dict()
    if isinstance(x, Mapping):
        return {str(k): _compact(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_compact(v) for v in x]
    if isinstance(x, float | np.floating):
        return float(f"{float(x):.6g}") if math.isfinite(x) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def _key(row: Mapping[str, Any]) -> tuple[str, int]:
    return (str(row["scenario"]), int(row["episode"]))


def _cell(agg: Aggregate, key: str) -> str:
    info = METRICS.get(key)
    if not math.isfinite(agg.mean):
        return "–"
    # (episode rates are in % already: metrics.wilson95)
    digits = 0 if info is not None and (info.percent or info.unit == "%") else 2
    if info is not None and info.unit in ("steps", "events", ""):
        digits = 1 if info.unit else 2
    m = agg.mean
    lo, hi = agg.interval
    if math.isfinite(lo) and math.isfinite(hi):
        return f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"
    return f"{m:.{digits}f}"


def _mark(verdict: str) -> str:
    return {"better": " ▲", "worse": " ▼", "higher": " ↑", "lower": " ↓"}.get(verdict, "")


def _header(key: str) -> str:
    info = METRICS[key]
    return (
        f"{info.label} [{info.unit}]"
        if info.unit and info.unit != "%"
        else (f"{info.label} %" if info.percent else info.label)
    )


def leaderboard_markdown(
    *,
    title: str,
    notes: Sequence[str],
    algos: Sequence[str],
    scenarios: Sequence[Scenario],
    intervals: Mapping[str, Mapping[str, Mapping[str, Aggregate]]],
    pooled_contrasts: Sequence[Any],
    scenario_contrasts: Sequence[Any],
) -> str:
    """The leaderboard as markdown (see the module docstring)."""
    base = algos[0]
    shown = labels(algos)
    verdict = {(c.a, c.metric): c.verdict for c in pooled_contrasts}
    lines = [f"# {title}", "", *notes, ""]
    lines += [
        f"Pooled over every episode of every scenario: mean [95 % interval]. ▲ / ▼: better / "
        f"worse than {shown[base]} on the same episodes (paired bootstrap, Holm-corrected over "
        "this table; ↑ / ↓ for metrics with no better direction). Definitions: "
        "docs/metrics.md.",
        "",
    ]
    for family, keys in FAMILIES.items():
        keys = tuple(k for k in keys if k in METRICS)
        lines += [f"## {family}", ""]
        lines.append("| Algorithm | " + " | ".join(_header(k) for k in keys) + " |")
        lines.append("|---|" + "---|" * len(keys))
        for algo in algos:
            pooled = intervals[algo]["pooled"]
            cells = [
                _cell(pooled[k], k) + (_mark(verdict.get((algo, k), "")) if algo != base else "")
                for k in keys
            ]
            lines.append(f"| {shown[algo]} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += [
        "## Success per scenario",
        "",
        f"Success % (goal within the time limit and the scenario's own conditions), 95 % Wilson "
        f"interval; ▲ / ▼ against {shown[base]} per scenario (Holm over every scenario and "
        f"headline metric).",
        "",
        "| Scenario | " + " | ".join(shown[a] for a in algos) + " |",
        "|---|" + "---|" * len(algos),
    ]
    by = {(c.a, c.group, c.metric): c.verdict for c in scenario_contrasts}
    for s in scenarios:
        cells = []
        for algo in algos:
            agg = intervals[algo][s.name]["success"]
            mark = _mark(by.get((algo, s.name, "success"), "")) if algo != base else ""
            cells.append(_cell(agg, "success") + mark)
        lines.append(f"| {s.title or s.name} | " + " | ".join(cells) + " |")
    lines += ["", f"## Where an algorithm differs from {shown[base]}", ""]
    diffs = [c for c in scenario_contrasts if c.group != "pooled" and c.verdict != "no difference"]
    if not diffs:
        lines.append(
            "No per-scenario difference on the headline metrics survives Holm's correction."
        )
    else:
        lines += [
            "| Scenario | Algorithm | Metric | Difference (algorithm − baseline) [95 %] | p (Holm) "
            "| Verdict |",
            "|---|---|---|---|---|---|",
        ]
        for c in diffs:
            info = METRICS[c.metric]
            unit = " pp" if info.percent else (f" {info.unit}" if info.unit else "")
            lines.append(
                f"| {c.group} | {shown[c.a]} | {info.label} | {c.mean_diff:+.2f}{unit} "
                f"[{c.low:+.2f}, {c.high:+.2f}] | {c.p_holm:.3g} | {c.verdict} |"
            )
    lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------------- pictures
def _crop(grid_map: GridMap, points: np.ndarray, margin: float = 1.5) -> tuple[float, ...]:
    """(x0, x1, y0, y1) [m]: the points' bounding box plus ``margin``, inside the map."""
    ox, oy, _ = grid_map.origin
    w, h = grid_map.size_m
    pts = points[np.all(np.isfinite(points), axis=1)]
    if pts.size == 0:
        return (ox, ox + w, oy, oy + h)
    x0, y0 = pts.min(axis=0) - margin
    x1, y1 = pts.max(axis=0) + margin
    return (max(ox, x0), min(ox + w, x1), max(oy, y0), min(oy + h, y1))


def _draw_map(ax: Any, grid_map: GridMap) -> None:
    ox, oy, _ = grid_map.origin
    w, h = grid_map.size_m
    occ = grid_map.obstacle_mask()
    ax.imshow(
        np.where(occ, 0.25, 0.97),
        cmap="gray",
        vmin=0,
        vmax=1,
        origin="lower",
        extent=(ox, ox + w, oy, oy + h),
        interpolation="nearest",
    )


def _figure(extent: tuple[float, ...], width_in: float = 5.0) -> tuple[Any, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x0, x1, y0, y1 = extent
    aspect = (y1 - y0) / max(1e-6, x1 - x0)
    fig, ax = plt.subplots(
        figsize=(width_in, max(1.5, min(1.2 * width_in, width_in * aspect)) + 0.7)
    )
    return fig, ax


def _scenario_points(s: Scenario) -> np.ndarray:
    pts = [s.robot.start, s.robot.goal]
    for p in s.people:
        pts.append(p.start)
        pts += [w[:2] for w in p.waypoints]
    placed = s.placed_gatherings if s.gatherings else {}
    pts += [tuple(c["centre"]) for c in placed.get("conversations", [])]
    pts += [tuple(q["head"]) for q in placed.get("queues", [])]
    return np.asarray(pts, float)


def _draw_gatherings(ax: Any, gatherings: Mapping[str, Any]) -> None:
    """A conversation's members' circle (dotted, its centre marked) and a queue's places (rings,
    the head filled), in dark red, each labelled."""
    import matplotlib.patches as patches

    color = "darkred"
    for c in gatherings["conversations"]:
        (x, y), r = c["centre"], float(c["radius"])
        ax.add_patch(patches.Circle((x, y), r + 0.25, fc="none", ec=color, lw=1.0, ls=":"))
        ax.plot(x, y, marker="+", color=color, ms=6)
        ax.text(x, y - r - 0.6, f"talking: {c['size']}", fontsize=6, color=color, ha="center")
    for q in gatherings["queues"]:
        (hx, hy), (dx, dy) = q["head"], q["direction"]
        n, s = math.hypot(dx, dy), float(q["spacing"])
        for j in range(int(q["length"])):
            p = (hx + dx / n * s * j, hy + dy / n * s * j)
            ax.add_patch(patches.Circle(p, 0.25, fc=color if j == 0 else "none", ec=color, lw=1.2))
        ax.text(hx, hy + 0.5, f"queue: {q['length']}", fontsize=6, color=color, ha="center")


def scenario_picture(scenario: Scenario, path: Path, grid_map: GridMap | None = None) -> Path:
    """``scenario`` drawn over its map: the robot's start (heading arrow) and goal with their
    jitter boxes, every person's start and route (dashed; a ring: a standing person; numbers:
    waits), the crowd's size in the title."""
    import matplotlib.patches as patches
    import matplotlib.pyplot as plt

    m = scenario.grid_map() if grid_map is None else grid_map
    extent = _crop(m, _scenario_points(scenario))
    fig, ax = _figure(extent, 6.5)
    _draw_map(ax, m)
    r = scenario.robot

    def box(c: Sequence[float], half: Sequence[float], color: str) -> None:
        if half[0] > 0 or half[1] > 0:
            ax.add_patch(
                patches.Rectangle(
                    (c[0] - half[0], c[1] - half[1]),
                    2 * half[0],
                    2 * half[1],
                    fill=False,
                    ec=color,
                    lw=0.8,
                    ls=":",
                )
            )

    box(r.start, r.start_jitter, "tab:red")
    box(r.goal, r.goal_jitter, "tab:purple")
    ax.add_patch(patches.Circle(r.start, 0.25, color="tab:red", zorder=5))
    th = math.radians(r.heading)
    ax.annotate(
        "",
        xy=(r.start[0] + 0.8 * math.cos(th), r.start[1] + 0.8 * math.sin(th)),
        xytext=r.start,
        arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 1.5},
        zorder=6,
    )
    ax.plot(*r.goal, marker="*", ms=14, color="tab:purple", zorder=5)
    palette = (
        "tab:blue",
        "tab:green",
        "tab:orange",
        "tab:cyan",
        "tab:brown",
        "tab:olive",
        "tab:pink",
        "tab:gray",
    )
    for k, p in enumerate(scenario.people):
        head = next((j for j, q in enumerate(scenario.people) if p.group and q.group == p.group), k)
        color = palette[head % len(palette)]
        box(p.start, p.start_jitter, color)
        if p.behaviour == "stand":
            ax.add_patch(patches.Circle(p.start, 0.25, fc="none", ec=color, lw=1.6, zorder=4))
        else:
            ax.add_patch(patches.Circle(p.start, 0.25, color=color, zorder=4))
        pts = [p.start, *[w[:2] for w in p.waypoints]]
        if len(pts) > 1:
            xs, ys = zip(*pts, strict=True)
            ax.plot(xs, ys, ls="--", lw=1.0, color=color, zorder=3)
            a, b = np.asarray(pts[-2], float), np.asarray(pts[-1], float)
            ax.annotate(
                "",
                xy=tuple(b),
                xytext=tuple(a + 0.85 * (b - a)),
                arrowprops={"arrowstyle": "->", "color": color, "lw": 1.0},
            )
        for w in p.waypoints:
            if w[2] > 0:
                ax.text(w[0], w[1] + 0.3, f"wait {w[2]:g} s", fontsize=6, color=color, ha="center")
        if p.group and any(q.group == p.group for q in scenario.people[:k]):
            continue  # one label per group
        size = sum(q.group == p.group for q in scenario.people) if p.group else 1
        tag = {"ignore_robot": " (ignores robot)", "wander": " (wanders)"}.get(p.behaviour, "")
        tag += f", group of {size}" if size > 1 else ""
        speed = "stands" if p.behaviour == "stand" else f"{p.speed:g} m/s"
        delay = f", after {p.delay:g} s" if p.delay else ""
        ax.text(
            p.start[0],
            p.start[1] - 0.55,
            f"{k}: {speed}{delay}{tag}",
            fontsize=6,
            color=color,
            ha="center",
        )
    if scenario.gatherings:
        _draw_gatherings(ax, scenario.completed_gatherings(m))
    crowd = f", crowd of {scenario.crowd}" if scenario.crowd else ""
    ax.set_title(
        f"{scenario.title or scenario.name}{crowd} ({scenario.time_limit:g} s)", fontsize=9
    )
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _episode_points(episodes: Sequence[Episode]) -> np.ndarray:
    parts = [ep.pose[:, :2] for ep in episodes]
    for ep in episodes:
        k = int(ep.meta.extra.get("scripted_people", 0))
        if ep.pedestrians.shape[1] and k:
            parts.append(ep.pedestrians[:, :k, :2].reshape(-1, 2).astype(float))
        parts.append(np.asarray(ep.goal, float).reshape(1, 2))
    return np.concatenate(parts) if parts else np.zeros((0, 2))


def trajectory_picture(
    grid_map: GridMap,
    episodes: Sequence[Episode],
    path: Path,
    title: str,
    extent: tuple[float, ...] | None = None,
) -> Path:
    """Every episode's robot path (green: success, red: failure) and people's paths (thin
    grey; the scripted people in blue) over ``grid_map``."""
    import matplotlib.pyplot as plt

    extent = extent or _crop(grid_map, _episode_points(episodes), 1.0)
    fig, ax = _figure(extent, 6.0)
    _draw_map(ax, grid_map)
    for ep in episodes:
        k = int(ep.meta.extra.get("scripted_people", 0))
        peds = ep.pedestrians
        for j in range(peds.shape[1]):
            ax.plot(
                peds[:, j, 0],
                peds[:, j, 1],
                lw=0.5,
                color="tab:blue" if j < k else "0.6",
                alpha=0.35 if j < k else 0.25,
            )
    for ep in episodes:
        ok = bool(ep.meta.success)
        ax.plot(
            ep.pose[:, 0], ep.pose[:, 1], lw=0.9, color="tab:green" if ok else "tab:red", alpha=0.8
        )
        ax.plot(ep.pose[0, 0], ep.pose[0, 1], "o", ms=2.5, color="k")
        ax.plot(ep.goal[0], ep.goal[1], "*", ms=5, color="tab:purple")
        if ep.contact_person.any():
            c = ep.pose[ep.contact_person, :2]
            ax.plot(c[:, 0], c[:, 1], "x", ms=4, color="k")
    n_ok = sum(bool(ep.meta.success) for ep in episodes)
    ax.set_title(f"{title}: {n_ok}/{len(episodes)} succeeded", fontsize=8)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.tick_params(labelsize=6)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _gif(
    grid_map: GridMap,
    runs: Sequence[tuple[str, Episode]],
    path: Path,
    extent: tuple[float, ...],
    every: int = 2,
    max_frames: int = 150,
) -> Path:
    """Episode 0 of each algorithm side by side, every ``every``-th step, cropped to ``extent``."""
    from PIL import Image, ImageDraw

    from nav_core.render import draw_scene, map_image, save_animation

    bg = map_image(grid_map)
    ox, oy, _ = grid_map.origin
    res = grid_map.resolution
    h = bg.height
    x0, x1, y0, y1 = extent
    box = (
        int((x0 - ox) / res),
        int(h - (y1 - oy) / res),
        int((x1 - ox) / res),
        int(h - (y0 - oy) / res),
    )
    width = box[2] - box[0]
    scale = min(1.0, 360.0 / max(1, width))
    length = max(ep.n_steps for _, ep in runs)
    steps = list(range(0, length, every))[:max_frames]
    shown = labels(name for name, _ in runs)
    frames = []
    for t in steps:
        panels = []
        for name, ep in runs:
            k = min(t, ep.n_steps - 1)
            peds = ep.pedestrians[k]
            peds = peds[np.all(np.isfinite(peds), axis=1)]
            img = draw_scene(
                grid_map,
                robot_pose=ep.pose[k],
                robot_radius=ep.meta.robot_radius,
                pedestrians=peds,
                goal=(float(ep.goal[0]), float(ep.goal[1])),
                background=bg,
                pedestrian_radius=float(ep.meta.extra.get("pedestrian_radius", 0.25)),
            )
            panel = Image.fromarray(img).crop(box)
            if scale < 1.0:
                panel = panel.resize(
                    (max(1, int(panel.width * scale)), max(1, int(panel.height * scale)))
                )
            canvas = Image.new("RGB", (panel.width, panel.height + 14), (255, 255, 255))
            canvas.paste(panel, (0, 14))
            done = "" if t < ep.n_steps else (" ✓" if ep.meta.success else " ✗")
            ImageDraw.Draw(canvas).text((2, 1), f"{shown[name]}{done}", fill=(0, 0, 0))
            panels.append(canvas)
        full = Image.new(
            "RGB",
            (sum(p.width for p in panels) + 4 * (len(panels) - 1), panels[0].height),
            (255, 255, 255),
        )
        x = 0
        for p in panels:
            full.paste(p, (x, 0))
            x += p.width + 4
        frames.append(np.asarray(full))
    return save_animation(frames, path, fps=max(1, round(10 / every)))


def _small_multiples(
    key: str,
    algos: Sequence[str],
    scenarios: Sequence[Scenario],
    intervals: Mapping[str, Mapping[str, Mapping[str, Aggregate]]],
    path: Path,
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    info = METRICS[key]
    cols = min(6, len(scenarios))
    rows = math.ceil(len(scenarios) / cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(1.9 * cols, 1.7 * rows + 0.6), squeeze=False, sharey=True
    )
    for ax in axes.flat[len(scenarios) :]:
        ax.axis("off")
    for ax, s in zip(axes.flat, scenarios, strict=False):
        for i, algo in enumerate(algos):
            agg = intervals[algo][s.name][key]
            m = agg.mean
            lo, hi = agg.interval
            if not math.isfinite(m):
                continue
            err = [[max(0.0, m - lo)], [max(0.0, hi - m)]] if math.isfinite(lo) else None
            ax.bar(i, m, color=f"C{i}", yerr=err, capsize=2, width=0.7)
        ax.set_title(s.title or s.name, fontsize=6.5)
        ax.set_xticks([])
        ax.tick_params(labelsize=6)
    handles = [plt.Rectangle((0, 0), 1, 1, color=f"C{i}") for i in range(len(algos))]
    fig.legend(
        handles, list(labels(algos).values()), loc="lower center", ncol=len(algos), fontsize=7
    )
    unit = "%" if info.percent else info.unit
    fig.suptitle(
        f"{info.label}{f' [{unit}]' if unit else ''} per scenario (95 % intervals)", fontsize=9
    )
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------- the report
def write_report(
    out: Path,
    *,
    cfg: Any,
    config: Mapping[str, Any],
    scenarios: Sequence[Scenario],
    per_episode: Mapping[str, list[dict[str, Any]]],
    episodes: Mapping[tuple[str, str], Sequence[Episode]],
    snqi_baseline: Mapping[str, tuple[float, float]] | None,
) -> dict[str, Path]:
    """Every report file of a benchmark into ``out``; returns the leaderboard's and
    ``results.json``'s paths."""
    from nav_core_trainer.evaluation import stats

    algos = list(per_episode)
    metrics = list(METRICS)
    intervals = {
        algo: stats.grouped_intervals(rows, group="scenario", metrics=metrics)
        for algo, rows in per_episode.items()
    }
    board = [k for keys in FAMILIES.values() for k in keys]
    pooled = stats.compare(per_episode, metrics=board, key=_key) if len(algos) > 1 else []
    per_scenario = (
        [
            c
            for c in stats.compare(per_episode, metrics=HEADLINE, group="scenario", key=_key)
            if c.group != stats.POOLED
        ]
        if len(algos) > 1
        else []
    )
    n_eps = sorted(
        {len([r for r in per_episode[algos[0]] if r["scenario"] == s.name]) for s in scenarios}
    )
    notes = [
        f"Suite `{cfg.suite}`: {len(scenarios)} scenarios, "
        f"{'/'.join(map(str, n_eps))} episodes per scenario and algorithm (the same episodes "
        f"for every algorithm), seed {cfg.seed}. Scenarios: docs/benchmark.md.",
    ]
    md = leaderboard_markdown(
        title=f"Benchmark: {cfg.suite}",
        notes=notes,
        algos=algos,
        scenarios=scenarios,
        intervals=intervals,
        pooled_contrasts=pooled,
        scenario_contrasts=per_scenario,
    )
    from nav_core.files import atomic_write

    leaderboard = atomic_write(out / "leaderboard.md", md)
    results_json = write_json(
        _compact(
            {
                "config": dict(config),
                "algos": algos,
                "scenarios": [s.to_dict() for s in scenarios],
                "intervals": intervals,
                "contrasts": {
                    "pooled": [c.to_dict() for c in pooled],
                    "per_scenario": [c.to_dict() for c in per_scenario],
                },
                "snqi_baseline": dict(snqi_baseline) if snqi_baseline is not None else None,
                "episodes": per_episode,
            }
        ),
        out / "results.json",
    )
    for key in SMALL_MULTIPLES:
        _small_multiples(key, algos, scenarios, intervals, out / "figures" / f"{key}.png")
    names = controllers.folder_names(algos)  # the recordings' folder names
    shown = labels(algos)
    for s in scenarios:
        m = s.grid_map()
        runs = [(algo, episodes[(algo, s.name)]) for algo in algos]
        extent = _crop(m, np.concatenate([_episode_points(eps) for _, eps in runs]), 1.0)
        if cfg.trajectories:
            for algo, eps in runs:
                trajectory_picture(
                    m,
                    eps,
                    out / "trajectories" / s.name / f"{names[algo]}.png",
                    f"{s.title or s.name}, {shown[algo]}",
                    extent,
                )
        if cfg.gifs:
            first = [(algo, eps[0]) for algo, eps in runs if eps]
            if first:
                _gif(m, first, out / "gifs" / f"{s.name}.gif", extent)
    return {"leaderboard": leaderboard, "results_json": results_json}
