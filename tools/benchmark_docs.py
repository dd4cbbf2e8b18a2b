"""Draws every shipped scenario and writes its definition into docs/benchmark.md.

    PYTHONPATH=python python tools/benchmark_docs.py

Pictures go to docs/benchmark/{suite}/{scenario}.png; the part of docs/benchmark.md between
``<!-- scenarios:begin -->`` and ``<!-- scenarios:end -->`` is replaced by one section per
scenario (its picture and its definition, from the YAML files), so the page cannot drift from
the suites (tests/test_scenarios.py checks that every scenario has its section).
"""

from __future__ import annotations

import sys
from pathlib import Path

from doc_block import replace_block

from nav_core.scenarios import SUITES, Person, Scenario, load_suite
from nav_core_trainer.evaluation.benchmark_report import scenario_picture

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "benchmark.md"
BEGIN, END = "<!-- scenarios:begin -->", "<!-- scenarios:end -->"


def _map_text(s: Scenario) -> str:
    if isinstance(s.map, str):
        return f"`{s.map}`" + (" (the built-in hospital, 40 x 25 m)" if s.map == "hospital" else "")
    params = ", ".join(f"{k} {v} m" for k, v in s.map.items() if k not in ("draw", "obstacles"))
    return f"drawn `{s.map['draw']}`" + (f" ({params})" if params else "")


def _xy(p: tuple[float, float] | tuple[float, ...]) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def _jit(half: tuple[float, float]) -> str:
    return f" ± ({half[0]:g}, {half[1]:g})" if any(half) else ""


def _person(k: int, p: Person) -> str:
    parts = [f"{k}: from {_xy(p.start)}{_jit(p.start_jitter)} m"]
    if p.behaviour == "stand":
        parts.append("stands")
    else:
        route = " → ".join(_xy(w) + (f" (waits {w[2]:g} s)" if w[2] else "") for w in p.waypoints)
        if route:
            parts.append(f"walks {route}")
        parts.append(
            f"at {p.speed:g}" + (f" ± {p.speed_jitter:g}" if p.speed_jitter else "") + " m/s"
        )
        if p.delay or p.delay_jitter:
            parts.append(
                f"after {p.delay:g}" + (f" ± {p.delay_jitter:g}" if p.delay_jitter else "") + " s"
            )
        if p.end != "stop" or p.behaviour == "wander":
            parts.append({"loop": "round and round", "wander": "then wanders"}.get(p.end, ""))
    if p.behaviour == "ignore_robot":
        parts.append("ignores the robot")
    if p.group:
        parts.append(f"group {p.group}")
    return ", ".join(x for x in parts if x)


def _spot(v: object) -> str:
    return f"`{v}`" if isinstance(v, str) else _xy(v)  # type: ignore[arg-type]


def _gatherings(s: Scenario) -> str:
    parts = []
    for c in s.gatherings.get("conversations") or []:
        extra = f", radius {c['radius']:g} m" if "radius" in c else ""
        until = f", for {c['duration']:g} s" if c.get("duration") else ""
        parts.append(f"{c['size']} people talking around {_spot(c['centre'])}{extra}{until}")
    for q in s.gatherings.get("queues") or []:
        d = q.get("direction")
        if d is None:
            way = ""
        else:
            way = f" toward {d:g}°" if isinstance(d, int | float) else f" along {_xy(d)}"
        gap = f", {q['spacing']:g} m apart" if "spacing" in q else ""
        parts.append(f"a queue of {q['length']} at {_spot(q['head'])}{way}{gap}")
    return "; ".join(parts)


def section(s: Scenario, suite: str) -> str:
    r = s.robot
    heading = f"{r.heading:g}°" + (f" ± {r.heading_jitter:g}°" if r.heading_jitter else "")
    lines = [
        f"#### {s.title} (`{s.name}`)",
        "",
        f"![{s.name}](benchmark/{suite}/{s.name}.png)",
        "",
        s.description,
        "",
        f"- Map: {_map_text(s)}; time limit {s.time_limit:g} s.",
        f"- Robot: from {_xy(r.start)}{_jit(r.start_jitter)} m heading {heading} to "
        f"{_xy(r.goal)}{_jit(r.goal_jitter)} m.",
    ]
    if s.people:
        lines.append("- People: " + "; ".join(_person(k, p) for k, p in enumerate(s.people)) + ".")
    if s.crowd:
        lines.append(f"- Crowd: {s.crowd} people walking between random places.")
    if s.world:
        settings = ", ".join(f"`{k}` {v}" for k, v in s.world.items())
        lines.append(f"- Engine settings (`world:`): {settings}.")
    if s.gatherings:
        lines.append("- Gatherings (`gatherings:`): " + _gatherings(s) + ".")
    succ = ["goal reached within the time limit"]
    if s.success.no_person_contact:
        succ.append("no person touched")
    if s.success.no_wall_contact:
        succ.append("no wall touched")
    if s.success.stay_near_person is not None:
        succ.append(
            f"within {s.success.stay_near_distance:g} m of person {s.success.stay_near_person} "
            f"for {100 * s.success.stay_near_share:.0f} % of the steps"
        )
    lines.append("- Success: " + ", ".join(succ) + ".")
    if s.approximation:
        lines.append(f"- Stands in for what the engine lacks: {s.approximation}")
    lines.append(f"- Source: {s.source}. File: `nav_core/data/scenarios/{suite}/`.")
    return "\n".join(lines) + "\n"


def main() -> int:
    parts = []
    for suite in SUITES:
        scenarios = load_suite(suite)
        parts.append(f"### Suite `{suite}` ({len(scenarios)} scenarios)\n")
        for s in scenarios:
            scenario_picture(s, ROOT / "docs" / "benchmark" / suite / f"{s.name}.png")
            parts.append(section(s, suite))
    replace_block(DOC, BEGIN, END, "\n" + "\n".join(parts))
    print(f"wrote {DOC} and the pictures in docs/benchmark/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
