"""Physical-trial metrics (paper Table II), free of ROS: pure functions over recorded series.

* time to goal [s] -- from the trial's start to the goal being reached
* negative score -- share of the trial's time during which a person held the "dissatisfied"
  button (0..1; reports print it as %)
* interventions -- number of times a person took over (a deadman/override button press, or a
  burst of teleoperation commands)

and the summary over trials: mean and the half-width of the 95 % confidence interval from
Student's t distribution (``t_{0.975, n-1} * s / sqrt(n)``, NaN for fewer than two trials).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import stats

__all__ = [
    "Stat",
    "TrialResult",
    "count_bursts",
    "count_presses",
    "held_fraction",
    "summarize",
    "summarize_trials",
    "summary_markdown",
]


def _series(
    times: Sequence[float] | npt.ArrayLike, pressed: Sequence[bool] | npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    t = np.asarray(times, dtype=np.float64).reshape(-1)
    b = np.asarray(pressed, dtype=bool).reshape(-1)
    if t.shape != b.shape:
        raise ValueError(f"times and pressed differ in length ({t.size} vs {b.size})")
    if t.size > 1 and np.any(np.diff(t) < 0):
        order = np.argsort(t, kind="stable")
        t, b = t[order], b[order]
    return t, b


def held_fraction(
    times: Sequence[float] | npt.ArrayLike,
    pressed: Sequence[bool] | npt.ArrayLike,
    t_start: float,
    t_end: float,
) -> float:
    """Share of ``[t_start, t_end]`` [s] during which a button was held (0..1).

    ``times`` [s] and ``pressed`` are the button's state as sampled by Joy messages; the state
    holds from one message until the next (sample and hold), the state at ``t_start`` is that
    of the last message at or before it (released if none), and the last state holds until
    ``t_end``.
    """
    if not (math.isfinite(t_start) and math.isfinite(t_end) and t_end > t_start):
        raise ValueError(f"a trial needs finite t_end > t_start, got [{t_start}, {t_end}]")
    t, b = _series(times, pressed)
    before = np.nonzero(t <= t_start)[0]
    state = bool(b[before[-1]]) if before.size else False
    edges = [t_start]
    states = [state]
    inside = (t > t_start) & (t < t_end)
    for ti, bi in zip(t[inside], b[inside], strict=True):
        edges.append(float(ti))
        states.append(bool(bi))
    edges.append(t_end)
    held = sum(e1 - e0 for e0, e1, s in zip(edges[:-1], edges[1:], states, strict=True) if s)
    return held / (t_end - t_start)


def count_presses(
    times: Sequence[float] | npt.ArrayLike,
    pressed: Sequence[bool] | npt.ArrayLike,
    t_start: float,
    t_end: float,
) -> int:
    """Rising edges (released -> pressed) of a button in ``(t_start, t_end]`` [s].

    A button already held at ``t_start`` is not a new press.
    """
    t, b = _series(times, pressed)
    before = np.nonzero(t <= t_start)[0]
    prev = bool(b[before[-1]]) if before.size else False
    presses = 0
    for ti, bi in zip(t, b, strict=True):
        if ti <= t_start or ti > t_end:
            continue
        if bi and not prev:
            presses += 1
        prev = bool(bi)
    return presses


def count_bursts(
    times: Sequence[float] | npt.ArrayLike, t_start: float, t_end: float, gap: float
) -> int:
    """Number of bursts of messages in ``[t_start, t_end]`` [s]; a pause > ``gap`` [s] splits them.

    A teleop joystick publishes a stream of Twists while a person drives; each stream (one
    takeover) counts once.
    """
    if not gap > 0:
        raise ValueError(f"gap must be > 0 s, got {gap}")
    t = np.sort(np.asarray(times, dtype=np.float64).reshape(-1))
    t = t[(t >= t_start) & (t <= t_end)]
    if t.size == 0:
        return 0
    return 1 + int(np.count_nonzero(np.diff(t) > gap))


@dataclass(frozen=True)
class TrialResult:
    """One physical trial's Table II numbers."""

    time_to_goal: float
    """[s] start to goal reached (or to the end of an unsuccessful trial)."""
    negative_score: float
    """Share of the trial's time the dissatisfied button was held (0..1)."""
    interventions: int
    """Takeover events during the trial."""
    success: bool
    """The navigator reached the goal."""


@dataclass(frozen=True)
class Stat:
    """Mean and 95 % Student-t confidence half-width of ``n`` values."""

    mean: float
    ci95: float
    std: float
    n: int


def summarize(values: Iterable[float]) -> Stat:
    """Mean, 95 % CI half-width ``t_{0.975,n-1} s / sqrt(n)`` and sample std (ddof 1).

    ``n = 0`` gives NaN everywhere; ``n = 1`` gives the value and NaN spread.
    """
    x = np.asarray(list(values), dtype=np.float64)
    n = int(x.size)
    if n == 0:
        return Stat(math.nan, math.nan, math.nan, 0)
    mean = float(np.mean(x))
    if n == 1:
        return Stat(mean, math.nan, math.nan, 1)
    std = float(np.std(x, ddof=1))
    half = float(stats.t.ppf(0.975, n - 1)) * std / math.sqrt(n)
    return Stat(mean, half, std, n)


def summarize_trials(results: Sequence[TrialResult]) -> dict[str, Any]:
    """Summary over trials: time to goal over the successful ones, the rest over all."""
    return {
        "n_trials": len(results),
        "n_success": sum(1 for r in results if r.success),
        "time_to_goal": asdict(summarize(r.time_to_goal for r in results if r.success)),
        "negative_score": asdict(summarize(r.negative_score for r in results)),
        "interventions": asdict(summarize(float(r.interventions) for r in results)),
        "trials": [asdict(r) for r in results],
    }


def _fmt(stat: dict[str, Any], scale: float = 1.0, digits: int = 2) -> str:
    mean, ci = stat["mean"], stat["ci95"]
    if mean is None or not math.isfinite(mean):
        return "n/a"
    if ci is None or not math.isfinite(ci):
        return f"{mean * scale:.{digits}f}"
    return f"{mean * scale:.{digits}f} ± {ci * scale:.{digits}f}"


def summary_markdown(summary: dict[str, Any]) -> str:
    """A Table II style markdown table of :func:`summarize_trials`'s output."""
    lines = [
        "| trials | success | time to goal [s] | negative score [%] | interventions |",
        "|---:|---:|---:|---:|---:|",
        f"| {summary['n_trials']} | {summary['n_success']} | {_fmt(summary['time_to_goal'])} | "
        f"{_fmt(summary['negative_score'], 100.0, 1)} | {_fmt(summary['interventions'])} |",
        "",
        "Mean ± half-width of the 95 % confidence interval (Student t, n − 1 degrees of "
        "freedom); time to goal over successful trials only.",
        "",
    ]
    return "\n".join(lines)
