"""Shared fixtures: small known maps and the built-in hospital.

``room_6x4`` and ``room_20x20`` come from :func:`nav_core.empty_room` (0.05 m cells, 0.2 m walls),
so their free interiors are exactly ``[0.2, 0.2 + w] x [0.2, 0.2 + h]`` [m]: tests compute
analytic distances to those four wall faces. ``corridor`` is hand-made with
:class:`nav_core.GridMap`.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pytest

import nav_core
from nav_core.maps import FREE, OCCUPIED


def pytest_configure(config: pytest.Config) -> None:
    """One on-disk route cache for the session and the processes it starts, never the user's."""
    os.environ["NAV_CORE_CACHE_DIR"] = tempfile.mkdtemp(prefix="nav_core_test_cache_")


@pytest.fixture(scope="session")
def room_6x4() -> nav_core.GridMap:
    """Walled room, free interior [0.2, 6.2] x [0.2, 4.2] m, 0.05 m cells."""
    return nav_core.empty_room(6.0, 4.0)


@pytest.fixture(scope="session")
def room_20x20() -> nav_core.GridMap:
    """Walled room, free interior [0.2, 20.2] x [0.2, 20.2] m, 0.05 m cells."""
    return nav_core.empty_room(20.0, 20.0)


@pytest.fixture(scope="session")
def hospital() -> nav_core.GridMap:
    """The built-in hospital floor."""
    return nav_core.hospital_map()


@pytest.fixture(scope="session")
def corridor() -> nav_core.GridMap:
    """A straight corridor: free interior x in [0.2, 20.2], y in [0.2, 2.6] m (2.4 m wide).

    0.05 m cells, 0.2 m walls all round; no named places.
    """
    res = 0.05
    occ = np.full((56, 408), OCCUPIED, dtype=np.int8)  # 2.8 m x 20.4 m
    occ[4:-4, 4:-4] = FREE
    return nav_core.GridMap(occupancy=occ, resolution=res)


# -- hypothesis profiles (the fuzz harness, tests/test_fuzz.py) ---------------------------------
# "ci" (default): bounded and derandomised, so a CI run is reproducible. "long": a randomised
# search of 2000 examples per test, selected with NAV_CORE_FUZZ=long.
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile(
    "ci",
    max_examples=50,
    deadline=None,
    derandomize=True,
    database=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "long",
    max_examples=2000,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
_FUZZ_PROFILE = os.environ.get("NAV_CORE_FUZZ") or "ci"
if _FUZZ_PROFILE not in ("ci", "long"):
    raise pytest.UsageError(f"NAV_CORE_FUZZ must be 'ci' or 'long', got {_FUZZ_PROFILE!r}")
settings.load_profile(_FUZZ_PROFILE)
