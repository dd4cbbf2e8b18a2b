"""The actor's stopping-distance speed limit: never faster than it can stop before a return.

The policy alone grazes walls by creeping on where DWA turns or backs off (docs/learning.md,
"What the costmap cannot see"), because its critic ranks the creep higher. DWA never does:
its admissible velocities are those from which the robot can brake to a stop before the
nearest obstacle on the path. :class:`StoppingSpeedLimit` gives the actor the same rule as
its last layer, from the ``clearance`` observation, so the critic and the regulariser see
the limited action in training and every exported policy carries it.

The robot's footprint is a disc of radius ``r``: rotating in place moves no part of it closer
to anything, so only the linear speed is limited. The limit keeps a ``margin`` all round: it
plans for a disc of radius ``R = r + margin`` (the engine reports contact a little before the
bodies touch). A sector whose nearest return is at range ``rho = r + c`` (``c`` its
clearance) may hold that return at any bearing of the sector, widened by ``turn`` [rad] for
the heading's change while braking. A return at bearing ``phi`` lies on the straight path
ahead when ``rho |sin phi| < R``, after a travel of ``rho cos phi - sqrt(R^2 - (rho sin
phi)^2)``; farther returns of the same sector only lie farther along it. The free travel
ahead (behind: ``phi + pi``) is the least of these over every sector and sampled bearing,
and the linear speed is limited to the largest ``v`` with ``v T + v^2 / (2 a) <= free`` (one
control period ``T`` at ``v``, then braking at the acceleration limit ``a``). The limit never
excludes ``v = 0``, and a robot within the margin of a wall beside it must turn away from it
before it drives on; the angular speed is left as the actor gives it. In training the limit
passes its gradient straight through to the actor's own speed, so the critic's and the
regulariser's pull still reach an actor whose speed the limit holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import torch
from torch import nn

MIN_SECTORS = 16
"""Fewer, wider sectors place their nearest return too loosely for a useful limit."""


@dataclass(frozen=True)
class SpeedLimitSettings:
    """What :class:`StoppingSpeedLimit` is built from (the run's env and its own margins)."""

    radius: float
    """[m] the footprint radius (``robot.radius``)."""
    accel: float
    """[m/s^2] the linear acceleration limit the robot brakes at (``robot.acc_v``)."""
    period: float
    """[s] one control period (``timing.control_period``)."""
    margin: float = 0.03
    """[m] kept free all round the footprint (the engine's early contacts, the sectors'
    bearing steps, the scan's noise)."""
    turn: float = 0.1
    """[rad] each sector's bearings widened by this (the heading turns while braking)."""

    def problems(self) -> list[str]:
        out = [
            f"{name} must be > 0, got {getattr(self, name)}"
            for name in ("radius", "accel", "period")
            if not getattr(self, name) > 0.0
        ]
        out += [
            f"{name} must be >= 0, got {getattr(self, name)}"
            for name in ("margin", "turn")
            if not getattr(self, name) >= 0.0
        ]
        return out


class StoppingSpeedLimit(nn.Module):
    """``forward(v, clearance)``: ``v`` [m/s] ``(B,)`` clamped to what stops in time.

    Args:
        sectors: the clearance observation's sectors (``nav_core.clearance``'s layout;
            at least :data:`MIN_SECTORS`).
        settings: footprint, braking and margins.
        samples: bearings sampled per (widened) sector.
    """

    def __init__(self, sectors: int, settings: SpeedLimitSettings, samples: int = 9) -> None:
        super().__init__()
        if sectors < MIN_SECTORS:
            raise ValueError(f"the speed limit needs >= {MIN_SECTORS} sectors, got {sectors}")
        problems = settings.problems()
        if problems:
            raise ValueError("invalid speed limit: " + "; ".join(problems))
        self.settings = settings
        width = 2.0 * math.pi / sectors
        lo = -math.pi + width * torch.arange(sectors, dtype=torch.float64) - settings.turn
        steps = torch.linspace(0.0, 1.0, samples, dtype=torch.float64)
        bearings = lo[:, None] + steps[None, :] * (width + 2.0 * settings.turn)
        self.register_buffer("cos", torch.cos(bearings).float(), persistent=False)
        self.register_buffer("sin_abs", torch.sin(bearings).abs().float(), persistent=False)

    def free_travel(self, clearance: torch.Tensor) -> torch.Tensor:
        """``(B, 2)`` [m]: how far the footprint with its margin can move straight ahead and
        straight back before it reaches a return, from the clearances ``(B, sectors)`` [m]."""
        r = self.settings.radius
        big = r + self.settings.margin  # the disc the limit plans for
        rho = (clearance.to(torch.float32) + r).unsqueeze(-1)  # (B, sectors, 1)
        lateral = rho * self.sin_abs
        inside = lateral < big
        depth = torch.sqrt((big * big - lateral * lateral).clamp_min(0.0))
        along = rho * self.cos
        out = []
        for sign in (1.0, -1.0):
            ahead = sign * along
            travel = torch.where(inside & (ahead > 0.0), ahead - depth, torch.inf)
            out.append(travel.flatten(1).amin(dim=1).clamp_min(0.0))
        return torch.stack(out, dim=1)

    def admissible(self, free: torch.Tensor) -> torch.Tensor:
        """[m/s] the largest speed with ``v T + v^2 / (2 a) <= free``."""
        a, t = self.settings.accel, self.settings.period
        return a * (torch.sqrt(t * t + 2.0 * free.clamp_min(0.0) / a) - t)

    def forward(self, v: torch.Tensor, clearance: torch.Tensor) -> torch.Tensor:
        cap = self.admissible(self.free_travel(clearance))
        limited = torch.minimum(torch.maximum(v, -cap[:, 1]), cap[:, 0])
        # The value is the limited speed, the gradient the unlimited one's (straight through):
        # a clamp's zero gradient would leave an actor held at a wall unable to learn DWA's
        # back-off (measured: it froze there, docs/learning.md).
        return v + (limited - v).detach()

    def extra_repr(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in vars(self.settings).items())


def speed_limit_json(limit: StoppingSpeedLimit | None) -> dict[str, Any]:
    """What an exported policy's ``policy.json`` says of its speed limit (``{}``: none)."""
    if limit is None:
        return {}
    s = limit.settings
    return {
        "speed_limit": {
            "rule": "v T + v^2 / (2 a) <= free straight travel of a disc of radius + margin",
            "radius_m": s.radius,
            "accel_mps2": s.accel,
            "period_s": s.period,
            "margin_m": s.margin,
            "turn_rad": s.turn,
        }
    }
