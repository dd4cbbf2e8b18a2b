"""Domain randomisation over the engine's real-robot perturbations (docs/robustness.md).

A randomisation file is YAML, one entry per perturbation setting::

    actuation.delay_steps: [0, 2]     # drawn per episode, uniform (integers: each value alike)
    odometry.drift: [0.0, 0.03]
    lidar.dropout: [0.0, 0.3]
    actuation.lag: 0.05               # a single number: fixed

Every key is one of :data:`PERTURBATION_KEYS` (declared in the engine, with their units and
bounds in ``nav_core.settings_schema()``); each range must lie within the setting's bounds.
The env draws every episode's values from the episode's own seed (a stream apart from the
route's and the crowd's), so a randomised run is deterministic by seed.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from nav_core.errors import ConfigError
from nav_core.world import settings_schema

__all__ = [
    "PERTURBATION_KEYS",
    "Randomization",
    "draw_perturbations",
    "load_randomization",
    "parse_randomization",
]

PERTURBATION_KEYS: tuple[str, ...] = tuple(
    key for key, setting in settings_schema().items() if setting["perturbation"]
)
"""The engine settings an env may change per episode, in the engine's declaration order: those
``nav_core.settings_schema()`` marks ``perturbation`` (the engine's ``PerturbConfig::KEYS``,
declared there once)."""

Randomization = dict[str, tuple[float, float]]
"""``{dotted.name: (low, high)}``; ``low == high`` = fixed."""

_STREAM = 31
"""Mixed into each episode's seed for its draws (issue 31), apart from the route's stream."""


def parse_randomization(spec: Mapping[str, Any], source: str = "randomization") -> Randomization:
    """Checked ranges from a mapping as a randomisation file holds it."""
    if not isinstance(spec, Mapping):
        raise ConfigError(f"{source}: expected a mapping of setting -> [low, high]")
    schema = settings_schema()
    out: Randomization = {}
    for key, value in spec.items():
        if key not in PERTURBATION_KEYS:
            raise ConfigError(
                f"{source}: {key!r} is not a perturbation; expected one of "
                + ", ".join(PERTURBATION_KEYS)
            )
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            low = high = float(value)
        elif (
            isinstance(value, (list, tuple))
            and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            low, high = float(value[0]), float(value[1])
        else:
            raise ConfigError(f"{source}: {key}: expected a number or [low, high], got {value!r}")
        s = schema[key]
        lo_ok = s["min"] is None or low >= s["min"]
        hi_ok = s["max"] is None or high <= s["max"]
        if not (np.isfinite(low) and np.isfinite(high) and low <= high and lo_ok and hi_ok):
            raise ConfigError(
                f"{source}: {key}: [{low:g}, {high:g}] must be an ordered range within "
                f"[{s['min']}, {s['max']}] {s['unit']}".rstrip()
            )
        if s["integer"] and not (low.is_integer() and high.is_integer()):
            raise ConfigError(f"{source}: {key} is a whole number; got [{low:g}, {high:g}]")
        out[key] = (low, high)
    return out


def load_randomization(path: str | Path) -> Randomization:
    """:func:`parse_randomization` of a YAML file."""
    import yaml

    p = Path(path)
    try:
        spec = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ConfigError(f"randomization file {p}: {err}") from err
    return parse_randomization(spec or {}, source=str(p))


def draw_perturbations(ranges: Randomization, episode_seed: int) -> dict[str, float]:
    """One episode's values: uniform in each range (integers: each whole value alike),
    from ``episode_seed`` alone."""
    schema = settings_schema()
    rng = np.random.default_rng([int(episode_seed), _STREAM])
    out: dict[str, float] = {}
    for key in PERTURBATION_KEYS:  # a fixed order: the draws do not depend on the file's
        if key not in ranges:
            continue
        low, high = ranges[key]
        if schema[key]["integer"]:
            out[key] = float(rng.integers(int(low), int(high) + 1))
        else:
            out[key] = float(rng.uniform(low, high))
    return out
