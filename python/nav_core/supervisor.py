"""The fuzzy safety supervisor (paper Sec. IV "Supervisor"; docs/design.md, "safe policy").

Every control step the supervisor chooses which of three actions the robot executes:

* ``distance < critical_distance`` (0.1 m)   -> the **back-off** action (move away from the
  returns that are close, after checking the way; the env computes it),
* ``distance + radius_offset < radius(|v|)`` -> the **safe** action (pure pursuit at 0.5 m/s;
  ``radius_offset`` 0 by default),
* otherwise                                  -> the **policy** action (E2TD3, DWA, anything).

``distance`` is the footprint distance to the nearest obstacle [m] and ``v`` the robot's linear
velocity [m/s]. The radius comes from a two-rule Mamdani fuzzy system (paper, Algorithm "Fuzzy
Rules for Supervisor Radius"): IF velocity is high THEN radius is big; IF velocity is low THEN
radius is small. The paper writes the second rule as ``ElsIf``; in a Mamdani system both rules
fire in parallel with their own strengths, which is what the authors' skfuzzy code does.

Fuzzy model (all memberships Gaussian, ``exp(-(x - c)^2 / (2 sigma^2))``):

=========  ===============  ============  =================  ==========================
variable   universe         term          centre             width (tuned parameter)
=========  ===============  ============  =================  ==========================
velocity   [0, v_max] m/s   low / high    0 / v_max m/s      ``sigma_v_low/high`` [m/s]
radius     [0, 1.3] m       small / big   0 / 1.3 m          ``sigma_r_small/big`` [m]
=========  ===============  ============  =================  ==========================

``v_max`` is the robot's top speed: the engine's ``robot.v_max`` of the default robot unless
given (``Supervisor(params, v_max=env.single_action_space.high[0])`` for a robot with other
limits); the radius universe is the paper's and does not move.

Min implication, max aggregation, centroid defuzzification over the radius universe. The radius
universe is the paper's [0, 1.3] m (not widened): the centroid of a Gaussian truncated to the
universe never reaches the ends, so the radius lies strictly inside (0, 1.3) m -- with the
defaults it runs from 0.319 m at standstill to 0.981 m at the default robot's top speed.
``|v|`` is clamped to the velocity universe (reverse speeds use ``|v|``, which the default
robot's ``robot.v_min`` keeps inside it anyway).

Two implementations compute the same radius:

* :func:`radius_skfuzzy` -- the reference, built with ``skfuzzy.control`` exactly as the
  authors did (about 1.7 ms per call on one core);
* :class:`FuzzyRadius` -- the fast path: a lookup table over ``|v|`` in [0, v_max] every
  1 mm/s, filled once by :func:`mamdani_radius` (vectorised numpy Mamdani + centroid), then
  linearly interpolated (well under a microsecond per scalar call). It matches the reference to
  better than 1e-3 m (measured: 1e-7 m with the defaults, < 5e-5 m at the corners of
  :data:`SIGMA_RANGE`) over the whole velocity range, wherever a rule fires with a strength
  above ~1e-9. Below that -- only when both velocity sigmas are under ~0.1 m/s, at mid speed --
  skfuzzy's centroid divides by ``max(area, machine eps)`` and returns ~0 m, while the fast
  path keeps the true centroid of the (tiny) aggregate (``tests/test_supervisor.py`` pins both).

The switching itself is :class:`Supervisor` (one or N worlds, vectorised over worlds, with
per-world hysteresis latch and counters of switch events, mode steps and critical steps), and
:class:`SupervisedPolicy` wraps any ``policy(obs) -> action`` with it using the env's ``info``.

Invalid readings never hand control to the policy: a NaN distance counts as 0 m (back off) and a
NaN speed as the top of the velocity universe (largest radius).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import json
import math
import os
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from nav_core import _core
from nav_core.errors import ConfigError
from nav_core.files import atomic_write

__all__ = [
    "CRITICAL_SITUATION_DISTANCE",
    "DEFAULT_SUPERVISOR_FILE",
    "OFF_WHEN_MISSING",
    "POLICY_SUPERVISOR_FILE",
    "RADIUS_BIG_CENTRE",
    "RADIUS_SMALL_CENTRE",
    "RADIUS_UNIVERSE",
    "SIGMA_RANGE",
    "SIGMA_TUNING_BOUNDS",
    "VELOCITY_HIGH_CENTRE",
    "VELOCITY_LOW_CENTRE",
    "VELOCITY_UNIVERSE",
    "FuzzyRadius",
    "MissingParametersWarning",
    "Mode",
    "SupervisedPolicy",
    "Supervisor",
    "SupervisorParams",
    "SupervisorStats",
    "default_params",
    "mamdani_radius",
    "params_for_policy",
    "people_time_to_contact",
    "people_yield",
    "radius_skfuzzy",
    "supervise",
]

# --- the fuzzy model's shape (paper Sec. V "Learning Supervisor Parameters") -------------------
# The velocity universe is [0, v_max] of the robot; these are the default robot's (the engine's
# robot.v_max, read from there). A supervisor for another robot is given its v_max.
_DEFAULT_V_MAX = float(_core.default_config()["robot.v_max"])  # [m/s]
VELOCITY_UNIVERSE: tuple[float, float] = (0.0, _DEFAULT_V_MAX)  # [m/s] |v| is clamped into it
RADIUS_UNIVERSE: tuple[float, float] = (0.0, 1.3)  # [m] centroid is taken over it
VELOCITY_LOW_CENTRE = 0.0  # [m/s]
VELOCITY_HIGH_CENTRE = _DEFAULT_V_MAX  # [m/s] the top of the velocity universe
RADIUS_SMALL_CENTRE = 0.0  # [m]
RADIUS_BIG_CENTRE = 1.3  # [m]

SIGMA_RANGE: tuple[float, float] = (0.05, 5.0)
"""Accepted values of every sigma (inclusive). 0.05 is the narrowest width at which the fast
path's agreement with skfuzzy is tested (a membership then spans ~100 grid steps); above 5 a
membership is flat over its universe and its rule carries no information."""

SIGMA_TUNING_BOUNDS: tuple[float, float] = (0.05, 1.5)
"""Box bounds for NSGA-II over each sigma (velocity sigmas in m/s, radius sigmas in m): from a
membership much narrower than the universe to one as wide as the whole universe."""

CRITICAL_SITUATION_DISTANCE = float(_core.default_task_config()["task.critical_distance"])
"""[m] The paper's critical situation: footprint distance to the nearest obstacle < 0.3 m (the
engine's ``task.critical_distance``, read from there). This
is the metric counted in :attr:`Supervisor.stats` (one definition across the project); it does
not move when ``SupervisorParams.critical_distance`` (the back-off trigger) is changed."""

_DISTANCE_RANGE: tuple[float, float] = (0.0, RADIUS_UNIVERSE[1])  # critical_distance, hysteresis
# command_horizon [s]: the engine's one bound (what command_clearance accepts).
_HORIZON_RANGE: tuple[float, float] = _core.COMMAND_HORIZON_RANGE
_PEOPLE_TTC_RANGE: tuple[float, float] = (0.0, 10.0)  # [s] people_ttc
_EXPERT_SAFE_SPEED_RANGE: tuple[float, float] = (0.0, 3.0)  # [m/s] expert_safe_speed
_ROBOT_RADIUS = float(_core.default_config()["robot.radius"])  # [m] the default robot's
_PERSON_RADIUS = float(_core.default_config()["crowd.radius"])  # [m] a person's body
CLOSING_TOLERANCE = 1e-3
"""[m] a command "closes in" when it brings the clearance more than this below the clearance now."""

# Lookup-table resolution of the fast path and the grid of the numpy Mamdani it is filled from.
_LUT_SPEED_STEP = 0.001  # [m/s]
_MAMDANI_RADIUS_STEP = 0.0005  # [m]
_MAMDANI_CHUNK = 128  # speeds per vectorised block (bounds the temporary to ~2.7 MB per array)

# The skfuzzy reference universes (1 mm/s and 1 mm: fine enough that skfuzzy's piecewise-linear
# memberships change the radius by < 1e-4 m, and the cost per call is the familiar ~2 ms).
_SKFUZZY_SPEED_STEP = 0.001  # [m/s]
_SKFUZZY_RADIUS_STEP = 0.001  # [m]

_MODE_VALUES = np.arange(3, dtype=np.int8)  # POLICY, SAFE, BACKOFF: one-hot counting
_POLICY = 0  # Mode.POLICY as a plain int: numpy compares IntEnum members ~3x slower


class Mode(enum.IntEnum):
    """Which action the supervisor handed to the robot."""

    POLICY = 0
    """The learned (or any) policy's action."""
    SAFE = 1
    """The safe policy's action (pure pursuit, 0.5 m/s, lookahead 0.3 m)."""
    BACKOFF = 2
    """The back-off action (away from close returns, after checking the way)."""


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------


class MissingParametersWarning(UserWarning):
    """A supervisor parameter file lacks fields: the defaults named in the message stand in."""


def _check_number(name: str, value: object, lo: float, hi: float, *, open_lo: bool) -> float:
    """Return ``value`` as float if it is a real number in the range, else raise ConfigError."""
    lo_bracket = "(" if open_lo else "["
    valid = f"a finite number in {lo_bracket}{lo}, {hi}]"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigError(
            f"SupervisorParams.{name} must be {valid}, got {value!r} of type {type(value).__name__}"
        )
    try:
        x = float(value)
    except OverflowError:  # an int beyond float range, e.g. 10**400 from a JSON file
        bits = int(value).bit_length()
        raise ConfigError(
            f"SupervisorParams.{name} must be {valid}, got an integer of {bits} bits"
        ) from None
    if not math.isfinite(x) or x > hi or x < lo or (open_lo and x == lo):
        raise ConfigError(f"SupervisorParams.{name} must be {valid}, got {x!r}")
    return x


@dataclass(frozen=True)
class SupervisorParams:
    """Parameters of the fuzzy supervisor. The four sigmas are what NSGA-II tunes.

    Every field is validated on construction (also from :meth:`from_dict` and :meth:`load`):
    sigmas must lie in :data:`SIGMA_RANGE` = [0.05, 5.0], ``critical_distance`` and
    ``hysteresis`` in [0, 1.3] m; anything else raises :class:`~nav_core.errors.ConfigError`
    naming the field and its valid range.
    """

    sigma_v_low: float = 0.5
    """[m/s] width of "velocity is low" (Gaussian centred at 0 m/s)."""
    sigma_v_high: float = 0.5
    """[m/s] width of "velocity is high" (Gaussian centred at the top speed ``v_max``)."""
    sigma_r_small: float = 0.4
    """[m] width of "radius is small" (Gaussian centred at 0 m)."""
    sigma_r_big: float = 0.4
    """[m] width of "radius is big" (Gaussian centred at 1.3 m)."""
    critical_distance: float = 0.1
    """[m] back off when the footprint distance to the nearest obstacle is below this. The
    paper's 0.3 m was measured from the lidar centre (0.05 m of footprint clearance for a
    0.25 m robot); 0.1 m from the footprint keeps that intent with a margin. At 0.3 m from the
    footprint the back-off fought DWA beside every door (measured: docs/supervisor.md)."""
    hysteresis: float = 0.0
    """[m] latch: once in SAFE or BACKOFF, stay in SAFE until distance > radius + hysteresis.
    0 switches the latch off (plain thresholds, as in the paper)."""
    backoff_release: float = 0.05
    """[m] latch: once backing off, keep backing off until distance >= critical_distance +
    backoff_release, so that the robot regains real clearance before the safe action takes
    over (0: hand back as soon as distance >= critical_distance, as in the paper)."""
    radius_offset: float = 0.0
    """[m] added to the footprint distance before it is compared with the fuzzy radius: SAFE
    when ``distance + radius_offset < r(|v|)``. 0 measures the radius from the footprint; the
    robot radius (0.25 m) measures it from the robot centre, as the authors' code did."""
    command_horizon: float = 0.0
    """[s] 0: the paper's rule (SAFE whenever ``d < r``). > 0: *action-aware* (beyond the
    paper): inside the radius the policy keeps control while its command, followed for this
    long, does not bring the clearance below the clearance now (it drives along or away from
    what is near) and the safe layer has not escalated (the robot is making progress). It
    takes the SAFE mode's cost in pace only where the policy closes in (measured:
    docs/supervisor.md)."""
    people_ttc: float = 0.0
    """[s] 0: people are obstacles like any other (the paper's rule). > 0: *people-aware*
    (docs/social.md): the robot also yields (SAFE) while the policy's command, held, would
    bring its footprint within ``people_margin`` of a person it sees in less than this, sooner
    than standing still would; the yielding action is the safe action, or a stop (turning
    only) where the safe action closes in on someone as fast. Reads ``info["people"]``."""
    people_margin: float = 0.1
    """[m] the people-aware test's contact: footprints closer than this (person radius: the
    engine's ``crowd.radius``)."""
    expert_safe_speed: float = 0.0
    """[m/s] 0: SAFE executes the safe policy (pure pursuit along the path, the paper's).
    > 0: SAFE executes the expert's action (``info["expert_action"]``) with its speed capped
    at this, so that with ``dwa_social``'s people cost the hand-over keeps its distance from
    people (docs/social.md); the yielding stop and the back-off are unchanged."""
    expert_safe_people_within: float = 0.0
    """[m] with ``expert_safe_speed``: 0 hands over to the expert whatever is near; > 0 only
    while someone's footprint is within this distance of the robot's (``info["people"]``),
    pure pursuit otherwise, so that beside walls the safe policy stays the one that keeps off
    them."""
    expert_safe_nearest_tolerance: float = 0.0
    """[m] with ``expert_safe_people_within``: > 0 hands over to the expert only while that
    person is also the nearest obstacle (the scan's clearance no more than this below the
    person's footprint distance), so that at a door frame or a wall nearer than the person the
    safe policy is pure pursuit; 0: whatever else is near."""

    def __post_init__(self) -> None:
        lo, hi = SIGMA_RANGE
        for name in ("sigma_v_low", "sigma_v_high", "sigma_r_small", "sigma_r_big"):
            value = _check_number(name, getattr(self, name), lo, hi, open_lo=False)
            object.__setattr__(self, name, value)
        for name in ("critical_distance", "hysteresis", "backoff_release", "radius_offset"):
            value = _check_number(name, getattr(self, name), *_DISTANCE_RANGE, open_lo=False)
            object.__setattr__(self, name, value)
        value = _check_number(
            "command_horizon", self.command_horizon, *_HORIZON_RANGE, open_lo=False
        )
        object.__setattr__(self, "command_horizon", value)
        value = _check_number("people_ttc", self.people_ttc, *_PEOPLE_TTC_RANGE, open_lo=False)
        object.__setattr__(self, "people_ttc", value)
        value = _check_number("people_margin", self.people_margin, *_DISTANCE_RANGE, open_lo=False)
        object.__setattr__(self, "people_margin", value)
        value = _check_number(
            "expert_safe_speed", self.expert_safe_speed, *_EXPERT_SAFE_SPEED_RANGE, open_lo=False
        )
        object.__setattr__(self, "expert_safe_speed", value)
        for name in ("expert_safe_people_within", "expert_safe_nearest_tolerance"):
            value = _check_number(name, getattr(self, name), *_DISTANCE_RANGE, open_lo=False)
            object.__setattr__(self, name, value)

    @property
    def people_aware(self) -> bool:
        """Whether the robot also yields to people on a collision course (``people_ttc > 0``)."""
        return self.people_ttc > 0.0

    @property
    def reads_people(self) -> bool:
        """Whether deciding needs ``info["people"]`` (the people-aware test, or an expert
        hand-over near people only)."""
        return self.people_aware or (self.expert_safe and self.expert_safe_people_within > 0)

    @property
    def expert_safe(self) -> bool:
        """Whether SAFE executes the expert's (speed-capped) action (``expert_safe_speed > 0``)."""
        return self.expert_safe_speed > 0.0

    @property
    def action_aware(self) -> bool:
        """Whether SAFE needs the policy's command to close in (``command_horizon > 0``)."""
        return self.command_horizon > 0.0

    @property
    def sigmas(self) -> tuple[float, float, float, float]:
        """``(sigma_v_low, sigma_v_high, sigma_r_small, sigma_r_big)``: the NSGA-II genome."""
        return (self.sigma_v_low, self.sigma_v_high, self.sigma_r_small, self.sigma_r_big)

    def to_dict(self) -> dict[str, float]:
        """All fields as plain floats, in declaration order."""
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SupervisorParams:
        """Build from a mapping; missing fields take their defaults, unknown fields are errors."""
        if not isinstance(data, Mapping):
            raise ConfigError(
                f"supervisor parameters must be a mapping of field -> number, "
                f"got {type(data).__name__}"
            )
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(str(k) for k in data if k not in known)
        if unknown:
            raise ConfigError(
                f"unknown supervisor parameter(s) {unknown}; valid fields are {known}"
            )
        return cls(**dict(data))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the parameters to ``path`` (``.yaml``/``.yml`` as YAML, anything else as JSON).

        The file is written to a temporary sibling and renamed, so an existing file is never
        left half-written.
        """
        path = Path(path)
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml

            text = yaml.safe_dump(self.to_dict(), sort_keys=False)
        else:
            text = json.dumps(self.to_dict(), indent=2) + "\n"
        atomic_write(path, text)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SupervisorParams:
        """Read parameters written by :meth:`save` (JSON, or YAML by suffix)."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError(
                f"supervisor parameter file {str(path)!r} does not exist; write one with "
                f"SupervisorParams.save()"
            ) from None
        except (OSError, UnicodeDecodeError) as e:
            raise ConfigError(f"cannot read supervisor parameter file {str(path)!r}: {e}") from e
        try:
            if path.suffix.lower() in (".yaml", ".yml"):
                import yaml

                data = yaml.safe_load(text)
            else:
                data = json.loads(text)
        except Exception as e:  # json.JSONDecodeError, yaml.YAMLError
            raise ConfigError(
                f"supervisor parameter file {str(path)!r} is not valid "
                f"{'YAML' if path.suffix.lower() in ('.yaml', '.yml') else 'JSON'}: {e}"
            ) from e
        if not isinstance(data, Mapping):
            raise ConfigError(
                f"supervisor parameter file {str(path)!r} must hold a mapping of field -> number "
                f"(e.g. {json.dumps(cls().to_dict())}), got {type(data).__name__}"
            )
        params = cls.from_dict(data)
        # A file from an older version (or typed by hand) may lack fields: say which defaults
        # stand in, so that a run never uses a value nobody chose without a word.
        missing = [
            f.name
            for f in dataclasses.fields(cls)
            if f.name not in data and f.name not in OFF_WHEN_MISSING
        ]
        if missing:
            taken = ", ".join(f"{n}={getattr(params, n)!r}" for n in missing)
            warnings.warn(
                f"supervisor parameter file {str(path)!r} lacks {missing}; "
                f"took the defaults {taken}",
                MissingParametersWarning,
                stacklevel=2,
            )
        return params


OFF_WHEN_MISSING = (
    "people_ttc",
    "people_margin",
    "expert_safe_speed",
    "expert_safe_people_within",
    "expert_safe_nearest_tolerance",
)
"""Fields whose default switches their feature off: a file without them (every file written
before the option) means exactly what it meant, so no warning."""

POLICY_SUPERVISOR_FILE = "supervisor.json"
"""A policy export folder may hold the supervisor tuned for that policy (``nav-core
tune-supervisor``'s ``supervisor.json``, copied there): :func:`params_for_policy` uses it."""

DEFAULT_SUPERVISOR_FILE = (
    Path(__file__).parent / "data" / "policies" / "e2td3_hospital" / POLICY_SUPERVISOR_FILE
)
"""What ``+supervisor`` means when no parameter file is given: the action-aware rule with the
NSGA-II knee shipped with the bundled E2TD3 policy (docs/supervisor.md). The paper's rule
with the paper's sigmas is ``SupervisorParams()``."""


def default_params() -> SupervisorParams:
    """The default supervisor: :data:`DEFAULT_SUPERVISOR_FILE` (action-aware, bundled knee)."""
    return SupervisorParams.load(DEFAULT_SUPERVISOR_FILE)


def params_for_policy(
    policy_folder: str | os.PathLike[str] | None,
    explicit: str | os.PathLike[str] | None = None,
) -> SupervisorParams:
    """The supervisor parameters to run a policy with.

    ``explicit`` (a parameter file) wins; else the policy folder's ``supervisor.json`` when it
    has one (the bundled E2TD3 policy carries the NSGA-II knee tuned for it); else
    :func:`default_params` (the action-aware rule with that knee; the paper's rule and sigmas
    are ``SupervisorParams()``, which ``--supervisor`` files and ``--preset paper`` give).
    ``policy_folder`` None: a policy without a folder (DWA).
    """
    if explicit:
        return SupervisorParams.load(explicit)
    if policy_folder is not None:
        tuned = Path(policy_folder) / POLICY_SUPERVISOR_FILE
        if tuned.is_file():
            return SupervisorParams.load(tuned)
    return default_params()


# --------------------------------------------------------------------------------------------
# Fuzzy radius
# --------------------------------------------------------------------------------------------


def _require_clearance(value: Any) -> Any:
    if value is None:
        raise ConfigError(
            "an action-aware supervisor (command_horizon > 0) needs command_clearance: the "
            "clearance while following the policy's command (nav_core.command_clearance, or "
            "the env's command_clearance method)"
        )
    return value


def _gauss(x: npt.NDArray[np.float64], centre: float, sigma: float) -> npt.NDArray[np.float64]:
    """Gaussian membership ``exp(-(x - centre)^2 / (2 sigma^2))`` (same formula as gaussmf)."""
    return np.exp(-((x - centre) ** 2) / (2.0 * sigma * sigma))


def _top_speed(v_max: float | None) -> float:
    """[m/s] the velocity universe's top: ``v_max`` checked, or the default robot's."""
    if v_max is None:
        return _DEFAULT_V_MAX
    if isinstance(v_max, bool) or not isinstance(v_max, int | float | np.integer | np.floating):
        raise ConfigError(f"v_max must be a finite number > 0 [m/s], got {v_max!r}")
    top = float(v_max)
    if not (math.isfinite(top) and top > 0.0):
        raise ConfigError(f"v_max must be a finite number > 0 [m/s], got {v_max!r}")
    return top


def _clamp_speed(speed: npt.ArrayLike, top: float) -> npt.NDArray[np.float64]:
    """``|v|`` clamped to the velocity universe [0, top]; NaN becomes the top (largest radius)."""
    s = np.abs(np.asarray(speed, dtype=np.float64))
    return np.clip(np.where(np.isnan(s), top, s), 0.0, top)


def mamdani_radius(
    speed: npt.ArrayLike,
    params: SupervisorParams,
    *,
    radius_step: float = _MAMDANI_RADIUS_STEP,
    v_max: float | None = None,
) -> npt.NDArray[np.float64]:
    """Supervisor radius [m] for speeds [m/s], by a vectorised numpy Mamdani system.

    Rule strengths are the velocity memberships at ``|v|`` (clamped to [0, v_max], the default
    robot's ``robot.v_max`` when None; "high" is centred at ``v_max``); each
    rule's output set is its radius membership clipped at that strength (min implication); the
    two are combined with max and defuzzified by the centroid over [0, 1.3] m, integrating the
    piecewise-linear aggregate on a grid of ``radius_step`` [m] exactly (trapezoids), as skfuzzy's
    ``centroid`` does. This is what :class:`FuzzyRadius` tabulates; call that for speed.
    """
    top = _top_speed(v_max)
    s = _clamp_speed(speed, top)
    shape = s.shape
    s = s.ravel()
    n_r = round((RADIUS_UNIVERSE[1] - RADIUS_UNIVERSE[0]) / radius_step) + 1
    r = np.linspace(*RADIUS_UNIVERSE, n_r)
    mu_small = _gauss(r, RADIUS_SMALL_CENTRE, params.sigma_r_small)
    mu_big = _gauss(r, RADIUS_BIG_CENTRE, params.sigma_r_big)
    w_low = _gauss(s, VELOCITY_LOW_CENTRE, params.sigma_v_low)
    w_high = _gauss(s, top, params.sigma_v_high)
    h = np.diff(r)  # [m] segment widths
    x1 = r[:-1]
    out = np.empty_like(s)
    for i in range(0, s.size, _MAMDANI_CHUNK):
        block = slice(i, i + _MAMDANI_CHUNK)
        agg = np.maximum(
            np.minimum(w_low[block, None], mu_small), np.minimum(w_high[block, None], mu_big)
        )
        y1, y2 = agg[:, :-1], agg[:, 1:]
        # Trapezoid from x1 to x1 + h with heights y1, y2: area and first moment about 0.
        area = 0.5 * h * (y1 + y2)
        moment = area * x1 + h * h * (y1 + 2.0 * y2) / 6.0
        out[block] = moment.sum(axis=1) / area.sum(axis=1)
    return out.reshape(shape)


class FuzzyRadius:
    """Fast supervisor radius r(|v|) [m]: a lookup table filled by :func:`mamdani_radius`.

    The table holds the radius every 1 mm/s over [0, v_max] (1501 entries for the default
    robot, built in tens of milliseconds); a call linearly interpolates it. Accepts a scalar
    (returns ``float``) or an array of any shape (returns an array of that shape). ``|v|`` is
    used, clamped to the universe; NaN counts as the top speed. ``v_max`` [m/s]: the robot's
    top speed (None: the default robot's ``robot.v_max``).
    """

    __slots__ = ("_inv_step", "_last", "_table_list", "params", "speeds", "table", "v_max")

    def __init__(self, params: SupervisorParams | None = None, v_max: float | None = None) -> None:
        self.params = params if params is not None else SupervisorParams()
        self.v_max = _top_speed(v_max)
        """[m/s] top of the velocity universe."""
        n = round(self.v_max / _LUT_SPEED_STEP) + 1
        self.speeds: npt.NDArray[np.float64] = np.linspace(0.0, self.v_max, n)
        """[m/s] table nodes."""
        self.table: npt.NDArray[np.float64] = mamdani_radius(
            self.speeds, self.params, v_max=self.v_max
        )
        """[m] radius at each node."""
        self.speeds.setflags(write=False)
        self.table.setflags(write=False)
        self._table_list: list[float] = self.table.tolist()
        self._inv_step = (n - 1) / self.v_max
        self._last = n - 1

    def scalar(self, speed: float) -> float:
        """Radius [m] for one speed [m/s], in pure Python (no numpy dispatch)."""
        s = abs(speed)
        if not s < self.v_max:  # also catches NaN
            return self._table_list[self._last]
        x = s * self._inv_step
        i = int(x)
        if i >= self._last:
            return self._table_list[self._last]
        t = self._table_list
        return t[i] + (x - i) * (t[i + 1] - t[i])

    def __call__(self, speed: npt.ArrayLike) -> Any:
        """Radius [m] for ``speed`` [m/s]: ``float`` for a scalar, an array for an array."""
        if isinstance(speed, float | int) and not isinstance(speed, bool):
            return self.scalar(float(speed))
        arr = np.asarray(speed, dtype=np.float64)
        if arr.ndim == 0:
            return self.scalar(float(arr))
        return self.array(arr)

    def array(self, speed: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """Radius [m] for a float64 array of speeds [m/s] (no argument conversion)."""
        # fmin (not minimum) maps NaN to the top speed; np.interp holds the ends beyond.
        return np.interp(np.fmin(np.abs(speed), self.v_max), self.speeds, self.table)

    def __repr__(self) -> str:
        return f"FuzzyRadius({self.params!r}, v_max={self.v_max!r})"


@functools.lru_cache(maxsize=32)
def _skfuzzy_simulation(
    params: SupervisorParams, speed_step: float, radius_step: float, top: float
) -> Any:
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    n_v = round(top / speed_step) + 1
    n_r = round((RADIUS_UNIVERSE[1] - RADIUS_UNIVERSE[0]) / radius_step) + 1
    velocity = ctrl.Antecedent(np.linspace(0.0, top, n_v), "velocity")
    radius = ctrl.Consequent(np.linspace(*RADIUS_UNIVERSE, n_r), "radius", "centroid")
    velocity["low"] = fuzz.gaussmf(velocity.universe, VELOCITY_LOW_CENTRE, params.sigma_v_low)
    velocity["high"] = fuzz.gaussmf(velocity.universe, top, params.sigma_v_high)
    radius["small"] = fuzz.gaussmf(radius.universe, RADIUS_SMALL_CENTRE, params.sigma_r_small)
    radius["big"] = fuzz.gaussmf(radius.universe, RADIUS_BIG_CENTRE, params.sigma_r_big)
    rules = [
        ctrl.Rule(velocity["high"], radius["big"]),
        ctrl.Rule(velocity["low"], radius["small"]),
    ]
    # cache=False: skfuzzy would otherwise memoise by input and time a dictionary look-up.
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), clip_to_bounds=True, cache=False)


def radius_skfuzzy(
    speed: float,
    params: SupervisorParams | None = None,
    *,
    speed_step: float = _SKFUZZY_SPEED_STEP,
    radius_step: float = _SKFUZZY_RADIUS_STEP,
    v_max: float | None = None,
) -> float:
    """Reference supervisor radius [m] for one speed [m/s], computed by skfuzzy.control.

    Antecedent "velocity" and Consequent "radius" with gaussmf terms, the two rules, a
    ``ControlSystemSimulation`` and centroid defuzzification, on universes sampled every
    ``speed_step`` [m/s] and ``radius_step`` [m] (velocity over [0, ``v_max``], the default
    robot's when None). Slow (~2 ms per call): use :class:`FuzzyRadius`.
    """
    params = params if params is not None else SupervisorParams()
    top = _top_speed(v_max)
    s = abs(float(speed))
    if math.isnan(s):
        s = top
    sim = _skfuzzy_simulation(params, float(speed_step), float(radius_step), top)
    sim.input["velocity"] = min(s, top)
    with warnings.catch_warnings():
        # scikit-fuzzy 0.5 calls np.maximum(a, b, out) positionally, deprecated in numpy 2.4.
        warnings.filterwarnings(
            "ignore",
            message="Passing more than 2 positional arguments",
            category=DeprecationWarning,
        )
        sim.compute()
    return float(sim.output["radius"])


# --------------------------------------------------------------------------------------------
# Switching
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SupervisorStats:
    """Per-world counters since the last reset, each an ``int64`` array of shape ``(N,)``."""

    switch_events: npt.NDArray[np.int64]
    """POLICY -> SAFE and POLICY -> BACKOFF transitions (events, not active steps)."""
    policy_steps: npt.NDArray[np.int64]
    """Steps that executed the policy's action."""
    safe_steps: npt.NDArray[np.int64]
    """Steps that executed the safe action."""
    backoff_steps: npt.NDArray[np.int64]
    """Steps that executed the back-off action."""
    critical_steps: npt.NDArray[np.int64]
    """Steps in a critical situation (distance < 0.3 m, :data:`CRITICAL_SITUATION_DISTANCE`)."""

    @property
    def steps(self) -> npt.NDArray[np.int64]:
        """All steps per world."""
        return self.policy_steps + self.safe_steps + self.backoff_steps


class Supervisor:
    """Chooses policy, safe or back-off action per step, for one or ``num_worlds`` worlds.

    Per world it keeps the previous mode (for the hysteresis latch and to count switch events;
    after a reset the previous mode is POLICY, so starting an episode inside the radius counts
    as one switch) and counters, see :attr:`stats`.

    Decision, with ``d`` the footprint distance [m] and ``r = radius(|v|) - radius_offset`` [m]:
    ``d < critical_distance`` (or the previous mode was BACKOFF and ``d < critical_distance +
    backoff_release``) -> BACKOFF; elif ``d < r`` -> SAFE; elif hysteresis > 0 and the previous
    mode was SAFE or BACKOFF and ``d <= r + hysteresis`` -> SAFE; else POLICY. Action-aware
    (``params.command_horizon > 0``), SAFE also needs the policy's command to close in
    (``command_clearance < d - CLOSING_TOLERANCE``; NaN counts as closing) or the safe layer to
    have escalated; otherwise the policy keeps control.

    ``v_max`` [m/s]: the robot's top speed, the top of the fuzzy velocity universe (None: the
    default robot's ``robot.v_max``; for an env with other robot limits pass its
    ``single_action_space.high[0]``).
    """

    def __init__(
        self,
        params: SupervisorParams | None = None,
        num_worlds: int = 1,
        *,
        v_max: float | None = None,
    ) -> None:
        if isinstance(num_worlds, bool) or not isinstance(num_worlds, int | np.integer):
            raise ConfigError(f"num_worlds must be an int >= 1, got {num_worlds!r}")
        if num_worlds < 1:
            raise ConfigError(f"num_worlds must be an int >= 1, got {num_worlds}")
        self.params = params if params is not None else SupervisorParams()
        self.radius = FuzzyRadius(self.params, v_max)
        self.num_worlds = int(num_worlds)
        n = self.num_worlds
        self._prev = np.zeros(n, dtype=np.int8)  # Mode of the previous step
        self._counts = np.zeros((n, 3), dtype=np.int64)  # steps per Mode
        self._switches = np.zeros(n, dtype=np.int64)
        self._critical = np.zeros(n, dtype=np.int64)

    # ---- state ----------------------------------------------------------------------------

    def reset(self, world_mask: npt.ArrayLike | None = None, *, keep_stats: bool = False) -> None:
        """Start new episodes in the worlds of ``world_mask`` (bool (N,); all worlds if None).

        Their previous mode becomes POLICY (the latch opens) and, unless ``keep_stats``, their
        counters go to zero -- read :attr:`stats` first if the counts are needed. With
        ``keep_stats=True`` counts accumulate over episodes (e.g. one NSGA-II fitness
        evaluation over several auto-resetting episodes).
        """
        if world_mask is None:
            sel: Any = slice(None)
        else:
            sel = np.asarray(world_mask)
            if sel.dtype != np.bool_ or sel.shape != (self.num_worlds,):
                raise ConfigError(
                    f"world_mask must be a bool array of shape ({self.num_worlds},), "
                    f"got dtype {sel.dtype} shape {sel.shape}"
                )
        self._prev[sel] = Mode.POLICY
        if keep_stats:
            return
        self._counts[sel] = 0
        self._switches[sel] = 0
        self._critical[sel] = 0

    @property
    def modes(self) -> npt.NDArray[np.int8]:
        """The mode each world executed on its last step (POLICY after a reset), copy."""
        return self._prev.copy()

    @property
    def stats(self) -> SupervisorStats:
        """Copies of the per-world counters since the last reset."""
        return SupervisorStats(
            switch_events=self._switches.copy(),
            policy_steps=self._counts[:, Mode.POLICY].copy(),
            safe_steps=self._counts[:, Mode.SAFE].copy(),
            backoff_steps=self._counts[:, Mode.BACKOFF].copy(),
            critical_steps=self._critical.copy(),
        )

    # ---- one world ------------------------------------------------------------------------

    def decide(
        self,
        policy_action: Any,
        safe_action: Any,
        backoff_action: Any,
        min_distance: float,
        speed: float,
        *,
        world: int = 0,
        command_clearance: float | None = None,
        escalated: bool = False,
        yield_to_people: bool = False,
    ) -> tuple[Any, Mode]:
        """Pick the action for one world; returns ``(the chosen action object, its Mode)``.

        ``min_distance`` [m] is the footprint distance to the nearest obstacle (NaN counts as
        0), ``speed`` [m/s] the linear velocity (its magnitude is used). Action-aware
        supervisors also need ``command_clearance`` [m] (the clearance while following the
        policy's action for ``command_horizon``: ``nav_core.command_clearance``) and
        ``escalated`` (the safe layer's no-progress flag). ``yield_to_people``: the people-aware
        test fired (:func:`people_yield`): SAFE unless backing off.
        """
        d = float(min_distance)
        if d != d:
            d = 0.0
        p = self.params
        prev = int(self._prev[world])
        if d < p.critical_distance or (
            prev == Mode.BACKOFF and d < p.critical_distance + p.backoff_release
        ):
            mode = Mode.BACKOFF
        else:
            r = self.radius.scalar(float(speed)) - p.radius_offset
            inside = d < r or (p.hysteresis > 0.0 and prev != Mode.POLICY and d <= r + p.hysteresis)
            if inside and p.action_aware:
                cc = _require_clearance(command_clearance)
                inside = bool(escalated) or not cc >= d - CLOSING_TOLERANCE
            mode = Mode.SAFE if inside or yield_to_people else Mode.POLICY
        if prev == Mode.POLICY and mode != Mode.POLICY:
            self._switches[world] += 1
        if d < CRITICAL_SITUATION_DISTANCE:
            self._critical[world] += 1
        self._counts[world, mode] += 1
        self._prev[world] = mode
        if mode == Mode.POLICY:
            return policy_action, mode
        if mode == Mode.SAFE:
            return safe_action, mode
        return backoff_action, mode

    # ---- N worlds -------------------------------------------------------------------------

    def _per_world(self, name: str, value: npt.ArrayLike) -> npt.NDArray[np.float64]:
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape != (self.num_worlds,):
            raise ConfigError(
                f"{name} must have shape ({self.num_worlds},) (one per world), got {arr.shape}"
            )
        return arr

    def decide_modes(
        self,
        min_distance: npt.ArrayLike,
        speed: npt.ArrayLike,
        *,
        command_clearance: npt.ArrayLike | None = None,
        escalated: npt.ArrayLike | None = None,
        yield_to_people: npt.ArrayLike | None = None,
    ) -> npt.NDArray[np.int8]:
        """Advance all worlds one step and return their modes (``int8 (N,)``, Mode values).

        ``command_clearance`` [m] and ``escalated`` (bool), both ``(N,)``: see :meth:`decide`
        (needed by action-aware supervisors only; ``escalated`` defaults to all False);
        ``yield_to_people`` bool ``(N,)``: the people-aware test fired (SAFE unless backing off).
        """
        d = self._per_world("min_distance", min_distance)
        p = self.params
        r = self.radius.array(self._per_world("speed", speed)) - p.radius_offset
        prev = self._prev
        # Written as negated >= so that a NaN distance backs off and counts as critical.
        backoff = ~(d >= p.critical_distance)
        if p.backoff_release > 0.0:
            backoff |= (prev == Mode.BACKOFF) & ~(d >= p.critical_distance + p.backoff_release)
        safe = d < r
        if p.hysteresis > 0.0:
            safe |= (prev != _POLICY) & (d <= r + p.hysteresis)
        if p.action_aware:
            cc = self._per_world("command_clearance", _require_clearance(command_clearance))
            closing = ~(cc >= d - CLOSING_TOLERANCE)
            if escalated is not None:
                closing |= np.asarray(escalated, dtype=bool).reshape(self.num_worlds)
            safe &= closing
        if yield_to_people is not None:
            safe |= np.asarray(yield_to_people, dtype=bool).reshape(self.num_worlds)
        # BACKOFF (2) wins over SAFE (1) wins over POLICY (0).
        mode = np.maximum(safe.view(np.int8), backoff.view(np.int8) << 1)
        self._switches += (prev == _POLICY) & (mode != _POLICY)
        self._critical += ~(d >= CRITICAL_SITUATION_DISTANCE)
        self._counts += mode[:, None] == _MODE_VALUES
        prev[:] = mode
        return mode

    def decide_batch(
        self,
        policy_action: npt.ArrayLike,
        safe_action: npt.ArrayLike,
        backoff_action: npt.ArrayLike,
        min_distance: npt.ArrayLike,
        speed: npt.ArrayLike,
        *,
        command_clearance: npt.ArrayLike | None = None,
        escalated: npt.ArrayLike | None = None,
        yield_to_people: npt.ArrayLike | None = None,
    ) -> tuple[npt.NDArray[Any], npt.NDArray[np.int8]]:
        """Pick the actions of all N worlds at once (no Python loop over worlds).

        Actions have a leading world axis ``(N, ...)`` (normally ``(N, 2)`` of ``(v, w)``);
        ``min_distance`` [m] and ``speed`` [m/s] are ``(N,)``; ``command_clearance``,
        ``escalated`` and ``yield_to_people`` as in :meth:`decide_modes`. Returns the chosen
        actions ``(N, ...)`` and the modes ``int8 (N,)``.
        """
        pa, sa, ba = (np.asarray(a) for a in (policy_action, safe_action, backoff_action))
        for name, a in (("policy_action", pa), ("safe_action", sa), ("backoff_action", ba)):
            if a.ndim < 1 or a.shape[0] != self.num_worlds:
                raise ConfigError(
                    f"{name} must have a leading world axis of length {self.num_worlds}, "
                    f"got shape {a.shape}"
                )
        mode = self.decide_modes(
            min_distance,
            speed,
            command_clearance=command_clearance,
            escalated=escalated,
            yield_to_people=yield_to_people,
        )
        sel = mode.reshape((-1,) + (1,) * (pa.ndim - 1))
        return np.choose(sel, (pa, sa, ba)), mode

    def __repr__(self) -> str:
        return f"Supervisor({self.params!r}, num_worlds={self.num_worlds})"


# --------------------------------------------------------------------------------------------
# Any policy, supervised
# --------------------------------------------------------------------------------------------

INFO_SAFE_ACTION = "safe_action"
INFO_BACKOFF_ACTION = "backoff_action"
INFO_MIN_DISTANCE = "scan_clearance"
INFO_ESCALATED = "safe_escalated"
INFO_PEOPLE = "people"
INFO_EXPERT_ACTION = "expert_action"


def people_time_to_contact(
    people: npt.ArrayLike,
    commands: npt.ArrayLike,
    margin: float = 0.0,
    robot_radius: float = _ROBOT_RADIUS,
    person_radius: float = _PERSON_RADIUS,
) -> npt.NDArray[np.float64]:
    """Time [s] until the robot, holding each command, comes within ``margin`` of a person.

    ``people``: ``(N, K, 4)`` (or ``(K, 4)`` for one world) rows (x, y, vx, vy) in the robot
    frame [m, m/s] (``info["people"]``; a row not all finite, inf or NaN, is nobody);
    ``commands``: ``(N, 2)`` (or ``(2,)``) (v, w). Both move in straight lines over the
    prediction (the robot along its heading at ``v``; the turn rate is left out: a
    short-horizon test). Returns ``(N,)`` (or a
    float): the smallest time over the people; 0 for someone already within the margin while
    the gap still shrinks, ``inf`` when nobody is on a collision course.
    """
    p = np.asarray(people, np.float64)
    c = np.asarray(commands, np.float64)
    single = p.ndim == 2
    if single:
        p, c = p[None], c.reshape(1, 2)
    if p.ndim != 3 or p.shape[-1] != 4 or c.shape != (p.shape[0], 2):
        raise ConfigError(
            f"people must be (N, K, 4) and commands (N, 2), got {p.shape} and {c.shape}"
        )
    pos, vel = p[..., :2], p[..., 2:].copy()
    vel[..., 0] -= c[:, :1]  # the person's velocity relative to the robot
    reach = robot_radius + person_radius + margin
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (vel**2).sum(-1)
        b = 2.0 * (pos * vel).sum(-1)
        cc = (pos**2).sum(-1) - reach**2
        disc = b * b - 4.0 * a * cc
        t = (-b - np.sqrt(disc)) / (2.0 * a)
        ttc = np.where((a > 1e-12) & (disc >= 0.0) & (b < 0.0) & (t >= 0.0), t, np.inf)
        ttc = np.where((cc <= 0.0) & (b < 0.0), 0.0, ttc)
    ttc = np.where(np.isfinite(p).all(-1), ttc, np.inf)
    out = ttc.min(-1) if ttc.shape[-1] else np.full(ttc.shape[0], np.inf)
    return float(out[0]) if single else out


def people_yield(
    params: SupervisorParams, people: Any, proposal: Any, safe: Any
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64]]:
    """The people-aware test (``params.people_ttc > 0``), batched: ``(yield (N,), action
    (N, 2))``. A world yields when ``proposal``, held, reaches a person's margin sooner than
    ``people_ttc`` and sooner than standing still would (the robot's own motion closes in);
    its yielding action is ``safe``, or ``(0, w_safe)`` (stop, turn only) where the safe action
    closes in as fast."""
    people = np.asarray(people, np.float64)
    if people.ndim == 2:  # one world
        people = people[None]
    proposal = np.asarray(proposal, np.float64).reshape(-1, 2)
    safe = np.asarray(safe, np.float64).reshape(-1, 2)
    still = np.zeros_like(proposal)
    m, limit = params.people_margin, params.people_ttc
    t_still = people_time_to_contact(people, still, m)
    t_policy = people_time_to_contact(people, proposal, m)
    t_safe = people_time_to_contact(people, safe, m)
    closing = (t_policy < limit) & (t_policy < t_still)
    stop = (t_safe < limit) & (t_safe < t_still)
    action = safe.copy()
    action[stop, 0] = 0.0
    return closing, action


def people_footprint_distance(
    people: npt.ArrayLike,
    robot_radius: float = _ROBOT_RADIUS,
    person_radius: float = _PERSON_RADIUS,
) -> npt.NDArray[np.float64]:
    """Footprint-to-footprint distance [m] to the nearest person, ``(N,)`` from ``(N, K, 4)``
    people rows (or a float from ``(K, 4)``); ``inf`` with nobody seen."""
    p = np.asarray(people, np.float64)
    single = p.ndim == 2
    if single:
        p = p[None]
    d = np.hypot(p[..., 0], p[..., 1]) - robot_radius - person_radius
    d = np.where(np.isfinite(p).all(-1), d, np.inf)
    out = d.min(-1) if d.shape[-1] else np.full(d.shape[0], np.inf)
    return float(out[0]) if single else out


def expert_safe_action(
    params: SupervisorParams,
    expert: Any,
    pursuit: Any,
    people: Any = None,
    clearance: Any = None,
) -> npt.NDArray[np.float64]:
    """The safe action(s) ``(v, w)`` (``(2,)`` or ``(N, 2)``) of an expert-safe supervisor:
    the expert's with ``|v|`` capped at ``params.expert_safe_speed``, or where
    ``params.expert_safe_people_within > 0`` and nobody is that near (``people``), or with
    ``params.expert_safe_nearest_tolerance > 0`` something nearer than that person (the scan's
    ``clearance``), the safe policy's ``pursuit``."""
    a = np.array(expert, dtype=np.float64)
    if a.shape[-1:] != (2,):
        raise ConfigError(f"info[{INFO_EXPERT_ACTION!r}] must end in (v, w), got shape {a.shape}")
    cap = params.expert_safe_speed
    a[..., 0] = np.clip(a[..., 0], -cap, cap)
    if params.expert_safe_people_within > 0:
        person = people_footprint_distance(people)
        near = person < params.expert_safe_people_within
        if params.expert_safe_nearest_tolerance > 0:
            wall = np.asarray(clearance, np.float64)
            near = near & ~(wall < person - params.expert_safe_nearest_tolerance)
        a = np.where(np.reshape(near, (*np.shape(near), 1)), a, np.asarray(pursuit, np.float64))
    return a


def _from_info(info: Mapping[str, Any], key: str) -> Any:
    try:
        return info[key]
    except (KeyError, TypeError):
        raise ConfigError(
            f"info has no {key!r}; the supervisor needs the env to put "
            f"{INFO_SAFE_ACTION!r}, {INFO_BACKOFF_ACTION!r} and {INFO_MIN_DISTANCE!r} "
            f"in info (the nav_core envs and ControlStep.step do)"
        ) from None


def supervise(
    supervisor: Supervisor,
    proposal: Any,
    velocity: Any,
    info: Mapping[str, Any],
    *,
    command_clearance: Any = None,
    rows: slice | None = None,
) -> tuple[Any, Any]:
    """The supervisor's choice for ``proposal`` from an env's ``info`` (or the dict of
    ``ControlStep.step``): the one place that says which entries it reads.

    ``velocity``: the observation's ``(v, w)`` (single) or ``(N, 2)`` (batched); ``info``
    gives the safe and back-off actions, the scan clearance [m] and ``safe_escalated``;
    ``command_clearance``: the clearance of ``proposal`` followed for the supervisor's
    ``command_horizon`` (an action-aware supervisor needs it; None: the paper's rule);
    ``rows``: batched, the worlds of ``info`` and ``velocity`` this supervisor decides for
    (None: all). Returns ``(action, Mode)`` single, ``(actions (N, 2), modes int8 (N,))``
    batched.
    """
    v = np.asarray(velocity)
    params = supervisor.params
    safe = _from_info(info, INFO_SAFE_ACTION)
    backoff = _from_info(info, INFO_BACKOFF_ACTION)
    distance = _from_info(info, INFO_MIN_DISTANCE)
    escalated = info.get(INFO_ESCALATED) if isinstance(info, Mapping) else None
    seen = None
    if params.reads_people:
        seen = info.get(INFO_PEOPLE) if isinstance(info, Mapping) else None
        if seen is None:
            raise ConfigError(
                f"a people-aware supervisor (people_ttc > 0 or expert_safe_people_within > 0) "
                f"needs info[{INFO_PEOPLE!r}]: the people the robot sees, rows (x, y, vx, vy) "
                f"in the robot frame (the nav_core envs put the simulator's; on a robot, a "
                f"people tracker's)"
            )
    if params.expert_safe:
        expert = _from_info(info, INFO_EXPERT_ACTION)
        dtype = np.asarray(safe).dtype
        safe = expert_safe_action(params, expert, safe, seen, distance).astype(dtype)
    people = seen if params.people_aware else None
    if v.ndim == 1:
        yielding = False
        if people is not None:
            hit, action = people_yield(supervisor.params, people, proposal, safe)
            yielding, safe = bool(hit[0]), action[0].astype(np.asarray(safe).dtype)
        return supervisor.decide(
            np.asarray(proposal),
            np.asarray(safe),
            np.asarray(backoff),
            float(distance),
            float(v[0]),
            command_clearance=None if command_clearance is None else float(command_clearance),
            escalated=bool(escalated) if escalated is not None else False,
            yield_to_people=yielding,
        )
    if v.ndim == 2:
        w = slice(None) if rows is None else rows
        safe_rows = np.asarray(safe)[w]
        yield_rows = None
        if people is not None:
            yield_rows, action = people_yield(
                supervisor.params, np.asarray(people)[w], proposal, safe_rows
            )
            safe_rows = action.astype(safe_rows.dtype)
        return supervisor.decide_batch(
            proposal,
            safe_rows,
            np.asarray(backoff)[w],
            np.asarray(distance)[w],
            v[w, 0],
            command_clearance=command_clearance,
            escalated=None if escalated is None else np.asarray(escalated)[w],
            yield_to_people=yield_rows,
        )
    raise ConfigError(f"obs['velocity'] must have shape (2,) or (N, 2), got {v.shape}")


class SupervisedPolicy:
    """Wraps any ``policy(obs) -> action`` with a :class:`Supervisor`.

    Contract with the env (single and vector): ``obs`` is a dict with ``"costmap"`` (uint8),
    ``"velocity"`` ``(v, w)`` float32 and ``"waypoint"`` float32; ``info`` carries
    ``"safe_action"`` ``(v, w)``, ``"backoff_action"`` ``(v, w)`` and
    ``"scan_clearance"`` [m] (the footprint distance to the nearest lidar return, what a robot
    measures; the env's ground-truth ``"min_obstacle_distance"`` is for metrics). Batched (a
    vector env's dict of arrays), every entry has a leading world axis N and the supervisor
    must have ``num_worlds == N``; single, entries are
    scalars / ``(2,)`` arrays and world 0 is used. Mode of the last call: :attr:`last_mode`.
    The policy is called every step, whichever action is executed, so a stateful policy sees
    every observation. When episodes end, call ``supervisor.reset(done_mask)`` (or
    ``reset(done_mask, keep_stats=True)``) so that a new episode does not start latched.

    An action-aware supervisor (``command_horizon > 0``) also needs
    ``command_clearance(actions, horizon) -> clearances`` (the env's method of that name) and
    reads ``info["safe_escalated"]`` when the env puts it there.
    """

    def __init__(
        self,
        policy: Callable[[Any], Any],
        supervisor: Supervisor,
        command_clearance: Callable[[Any, float], Any] | None = None,
    ) -> None:
        if supervisor.params.action_aware and command_clearance is None:
            raise ConfigError(
                "the supervisor is action-aware (command_horizon > 0): pass "
                "command_clearance=env.command_clearance to SupervisedPolicy"
            )
        self.policy = policy
        self.supervisor = supervisor
        self.command_clearance = command_clearance
        self.last_mode: Mode | npt.NDArray[np.int8] | None = None

    def act(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> tuple[Any, Any]:
        """Return ``(action, mode)``: single ``((2,), Mode)``, batched ``((N, 2), int8 (N,))``."""
        try:
            velocity = np.asarray(obs["velocity"])
        except (KeyError, TypeError):
            raise ConfigError(
                "obs must be a dict with a 'velocity' entry (v, w) [m/s, rad/s]"
            ) from None
        for key in (INFO_SAFE_ACTION, INFO_BACKOFF_ACTION, INFO_MIN_DISTANCE):
            _from_info(info, key)  # before the policy runs, as ever
        policy_action = self.policy(obs)
        clearance = None
        if self.supervisor.params.action_aware:  # (the constructor checked command_clearance)
            assert self.command_clearance is not None
            commands = np.asarray(policy_action, dtype=np.float32)
            clearance = self.command_clearance(commands, self.supervisor.params.command_horizon)
        action, mode = supervise(
            self.supervisor, policy_action, velocity, info, command_clearance=clearance
        )
        self.last_mode = mode
        return action, mode

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> Any:
        """The supervised action only (see :meth:`act`)."""
        return self.act(obs, info)[0]
