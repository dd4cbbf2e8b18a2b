"""The exception tree of nav_core.

Every error nav_core raises on purpose derives from :class:`NavCoreError`, so callers can
catch the whole family with one ``except``. The Rust extension raises these same classes
(it looks them up here), so there is one tree whichever side the error came from.
"""

from __future__ import annotations

__all__ = ["ConfigError", "MapError", "NavCoreError", "PlanningError", "PolicyError"]


class NavCoreError(Exception):
    """Base class of every error raised by nav_core."""


class MapError(NavCoreError, ValueError):
    """A map file or array is missing, malformed or inconsistent (the message names the field)."""


class PlanningError(NavCoreError):
    """No path exists, or a start/goal lies outside the map or inside an obstacle."""


class ConfigError(NavCoreError, ValueError):
    """A configuration value is out of range, of the wrong type, or unknown."""


class PolicyError(NavCoreError, ValueError):
    """An exported policy folder or file is missing, truncated or not a nav_core policy."""
