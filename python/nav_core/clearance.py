"""Footprint clearance by direction, from the scan: the policy's fine view of what is close.

The costmap's 0.1 m cells hardly tell a robot 2 cm from a wall from one 8 cm away, and that
is where DWA's answer changes (turn in place or back off against creep on; docs/learning.md,
"What the costmap cannot see", where this observation is measured as a lever on the policy's
wall grazes: alone it does not remove them). The ``clearance`` observation gives, for each of
``sectors`` equal sectors around the robot, the footprint distance [m] to the nearest scan
return in it, clipped to ``[0, CLEARANCE_RANGE]``. Sector ``k`` spans the robot-frame
bearings ``[-pi + k * 2 pi / sectors, -pi + (k + 1) * 2 pi / sectors)`` (0 is straight ahead,
counter-clockwise positive). Readings that are not finite and non-negative (REP 117's NaN and
inf, a dropped beam) are not returns, as in the costmap; a sector with no return (or no beam:
a 270 degree lidar's back) reads ``CLEARANCE_RANGE``.

The env (``clearance_sectors``) and the robot node compute it with this one function.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import numpy.typing as npt

from nav_core.errors import ConfigError

CLEARANCE_RANGE = 1.0
"""[m] clearances are clipped to this: beyond it nothing about a return matters to contact."""

MAX_SECTORS = 64


def check_sectors(sectors: object) -> int:
    """``sectors`` as an int, ConfigError unless 0 (no clearance observation) or 4..64."""
    ok = isinstance(sectors, int | np.integer) and not isinstance(sectors, bool)
    if not ok or not (sectors == 0 or 4 <= int(sectors) <= MAX_SECTORS):  # type: ignore[operator]
        raise ConfigError(
            f"clearance_sectors must be 0 (none) or an integer in [4, {MAX_SECTORS}], "
            f"got {sectors!r}"
        )
    return int(sectors)  # type: ignore[call-overload]


def sector_of_beams(
    n_beams: int, angle_min: float, angle_increment: float, sectors: int
) -> np.ndarray:
    """``int (n_beams,)``: the sector of each beam (bearing ``angle_min + i * increment``)."""
    bearings = angle_min + angle_increment * np.arange(n_beams, dtype=np.float64)
    wrapped = np.mod(bearings + math.pi, 2.0 * math.pi)
    return np.minimum((wrapped * (sectors / (2.0 * math.pi))).astype(np.int64), sectors - 1)


@functools.lru_cache(maxsize=16)
def _grouping(
    n_beams: int, angle_min: float, angle_increment: float, sectors: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The beams sorted by sector, where each sector's run starts, and which sectors have
    beams (one scan geometry's, kept: every step of an env has the same)."""
    sector = sector_of_beams(n_beams, angle_min, angle_increment, sectors)
    order = np.argsort(sector, kind="stable")
    present, starts = np.unique(sector[order], return_index=True)
    return order, starts, present


def sector_clearance(
    ranges: npt.ArrayLike,
    angle_min: float,
    angle_increment: float,
    radius: float,
    sectors: int,
) -> np.ndarray:
    """``float32 (..., sectors)``: per sector, the footprint clearance ``range - radius`` [m]
    of its nearest return, clipped to ``[0, CLEARANCE_RANGE]``. ``ranges``: one scan
    ``(B,)`` or a stack ``(N, B)`` [m], robot frame."""
    r = np.asarray(ranges, dtype=np.float32)
    order, starts, present = _grouping(
        r.shape[-1], float(angle_min), float(angle_increment), int(sectors)
    )
    with np.errstate(invalid="ignore"):
        is_return = np.isfinite(r) & (r >= 0.0)
    gap = np.where(is_return, r - np.float32(radius), np.float32(np.inf))
    out = np.full((*r.shape[:-1], sectors), np.inf, dtype=np.float32)
    out[..., present] = np.minimum.reduceat(gap[..., order], starts, axis=-1)
    return np.clip(out, 0.0, CLEARANCE_RANGE, out=out)
