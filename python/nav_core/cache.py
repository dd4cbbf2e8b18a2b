"""nav_core's on-disk cache: what is slow to derive from a map and the same every time.

Today that is the A* paths of a map's episode routes (a few seconds for the built-in
hospital, once per map and planner setting instead of once per process). Files live in
``$NAV_CORE_CACHE_DIR``, else ``$XDG_CACHE_HOME/nav_core``, else ``~/.cache/nav_core``; set
``NAV_CORE_CACHE_DIR=off`` (or to an empty string) to turn the cache off. Deleting the folder is
always safe. A file is used only by the build of the engine that wrote it, for the same map
and planning costs (the engine checks the costs again). The engine also refuses a file whose
checksum (64-bit FNV-1a over the whole file) does not match, and one whose routes are not the
map's own as A* plans them: ends other than two of the map's places, points that are not
finite, leave the route's ends, lie in an obstacle or jump cells. A refused file is logged
(a warning naming the file and the problem), its routes are planned again and it is replaced.
"""

from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path

from nav_core import _core

__all__ = ["cache_dir", "engine_build_id"]

_log = logging.getLogger(__name__)
_OFF = ("", "0", "off", "none", "false")


def cache_dir() -> Path | None:
    """The cache folder (not created here), or None when the cache is off."""
    env = os.environ.get("NAV_CORE_CACHE_DIR")
    if env is not None:
        return None if env.strip().lower() in _OFF else Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "nav_core"


def engine_build_id() -> str:
    """Tells builds of the compiled engine apart (its file's size and modification time), so
    a rebuilt planner never reads paths an older one wrote."""
    st = Path(_core.__file__).stat()
    return f"{st.st_size}-{st.st_mtime_ns}"


def cache_file(kind: str, *key_parts: object) -> Path | None:
    """``<cache_dir>/<kind>-<digest>.bin`` for a key of reprs, or None when the cache is off."""
    root = cache_dir()
    if root is None:
        return None
    h = hashlib.blake2b(digest_size=12)
    for part in (engine_build_id(), *key_parts):
        h.update(repr(part).encode())
        h.update(b"\0")
    return root / f"{kind}-{h.hexdigest()}.bin"


def load_routes(static_map: object, path: Path | None) -> bool:
    """Fills `static_map`'s route cache from `path`; False when there is nothing usable (no
    file, or one the engine refused: the caller plans again and rewrites it)."""
    if path is None or not path.is_file():
        return False
    try:
        static_map.load_routes(str(path))  # type: ignore[attr-defined]
    except OSError as e:
        _log.warning("ignoring the route cache %s (%s); it will be rewritten", path, e)
        return False
    return True


def save_routes(static_map: object, path: Path | None) -> None:
    """Writes `static_map`'s routes to `path`; a cache that cannot be written is skipped."""
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        static_map.save_routes(str(path))  # type: ignore[attr-defined]
    except OSError as e:
        _log.info("route cache not written to %s: %s", path, e)
