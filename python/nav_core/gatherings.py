"""Conversations and queues at given spots of a map (docs/crowd.md, "Gatherings at given spots").

A gatherings spec is a mapping with two lists, each entry placing people of its own (after the
crowd, from every reset on)::

    {"conversations": [{"centre": (x, y) or "place", "size": 3,
                        "radius": 0.6, "duration": 0}],          # radius, duration optional
     "queues": [{"head": (x, y) or "place", "length": 4,
                 "direction": (dx, dy) or degrees, "spacing": 0.8, "service_time": 20}]}

``centre`` and ``head`` take map coordinates [m] or the name of one of the map's places
(``GridMap.places``, e.g. ``python/nav_core/data/hospital_places.yaml``). A queue's
``direction`` runs from the head (the desk) toward the tail, as ``(dx, dy)`` or a heading in
degrees (0: +x); without one the line runs along the freest of 16 directions. A conversation's
``radius`` is its members' circle (default: neighbours ``crowd.conversations.spacing`` apart),
``duration`` the seconds before it disperses (0: it never does); a queue's ``spacing`` defaults
to ``crowd.queues.spacing``, its ``service_time`` to ``crowd.queues.service_time``.

:func:`resolve_gatherings` turns names into coordinates; the engine checks the rest (keys,
counts, ranges, and, when a world takes them, that every member's spot lies inside the map and
clear of walls): ``World.set_gatherings``, ``HospitalNavEnv.set_gatherings`` and
``EpisodeSpec.gatherings`` all go through it.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

from nav_core import _core
from nav_core.errors import ConfigError
from nav_core.maps import GridMap

__all__ = ["check_gatherings", "resolve_gatherings"]

_SPOT_KEY = {"conversations": "centre", "queues": "head"}


def resolve_gatherings(gatherings: Any, grid_map: GridMap | None) -> dict[str, list[dict]]:
    """The engine form of ``gatherings`` (a copy): every ``centre`` / ``head`` given as a place
    name replaced by that place's (x, y) on ``grid_map``, a queue's ``direction`` given in
    degrees replaced by (dx, dy). ConfigError ``conversations[k].centre: ...`` for an unknown
    place (or any name without a map); the rest is the engine's to check."""
    if gatherings is None:
        return {"conversations": [], "queues": []}
    if not isinstance(gatherings, Mapping):
        raise ConfigError(
            f"gatherings: expected a mapping with keys conversations, queues, got {gatherings!r}"
        )
    out: dict[str, Any] = dict(gatherings)
    for group, spot_key in _SPOT_KEY.items():
        items = gatherings.get(group)
        if items is None:
            continue
        if not isinstance(items, Sequence) or isinstance(items, str | bytes):
            raise ConfigError(f"{group}: expected a list of mappings, got {items!r}")
        resolved = []
        for k, item in enumerate(items):
            if not isinstance(item, Mapping):
                resolved.append(item)  # the engine names it
                continue
            entry = dict(item)
            spot = entry.get(spot_key)
            if isinstance(spot, str):
                entry[spot_key] = _place(grid_map, spot, f"{group}[{k}].{spot_key}")
            elif isinstance(spot, list):
                entry[spot_key] = tuple(spot)
            direction = entry.get("direction")
            if group == "queues" and _is_number(direction):
                a = math.radians(float(direction))
                entry["direction"] = (math.cos(a), math.sin(a))
            elif isinstance(direction, list):
                entry["direction"] = tuple(direction)
            resolved.append(entry)
        out[group] = resolved
    return out


def check_gatherings(gatherings: Any) -> None:
    """The engine's check of keys, types and numbers (not the map: a world checks that when it
    takes them); place names stand in as (0, 0). ConfigError naming the key."""
    probe = resolve_gatherings(_names_to_origin(gatherings), None)
    _core.check_gatherings(probe)


def _names_to_origin(gatherings: Any) -> Any:
    if not isinstance(gatherings, Mapping):
        return gatherings
    out = dict(gatherings)
    for group, spot_key in _SPOT_KEY.items():
        items = gatherings.get(group)
        if isinstance(items, Sequence) and not isinstance(items, str | bytes):
            out[group] = [
                {**i, spot_key: (0.0, 0.0)}
                if isinstance(i, Mapping) and isinstance(i.get(spot_key), str)
                else i
                for i in items
            ]
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _place(grid_map: GridMap | None, name: str, path: str) -> tuple[float, float]:
    places = {} if grid_map is None else grid_map.places
    if name not in places:
        known = ", ".join(sorted(places)) if places else "none (give (x, y) [m])"
        raise ConfigError(f"{path}: unknown place {name!r}; the map's places: {known}")
    x, y = places[name]
    return (float(x), float(y))
