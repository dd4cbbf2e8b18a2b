"""One writer per output folder: a run directory, a sweep, a tuning or an evaluation folder.

Two processes writing one run folder corrupt it (duplicated global steps in ``episodes.csv``,
a checkpoint of one process beside the CSV rows of the other). So every command that writes
a folder first takes an exclusive :func:`fcntl.flock` on a lock file in it (or beside it) and
holds it until it is done. The kernel drops the lock when the holder's process ends however
it ends (``kill -9`` included), so a dead owner never blocks a rerun and there is no stale
lock to clean up. A second writer is refused at once with :class:`FolderInUseError` (the CLI
prints it on one line and exits with status 2); it does not wait.

The lock file stays in place after the owner is done (deleting it would race with a process
about to lock it); it holds the owner's pid and command, for the error message. On a system
without ``fcntl`` (Windows) folders are not locked.
"""

from __future__ import annotations

import contextlib
import os
import socket
from collections.abc import Iterator
from pathlib import Path

from nav_core.errors import NavCoreError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_FILE", "FolderInUseError", "hold_folder"]

LOCK_FILE = ".lock"


class FolderInUseError(NavCoreError):
    """Another live process holds the folder's lock (it is writing there now)."""


@contextlib.contextmanager
def hold_folder(
    folder: str | os.PathLike[str], what: str, lock: Path | None = None
) -> Iterator[Path]:
    """Hold the write lock of ``folder`` (created if missing) for the ``with`` block.

    ``what``: the command holding it, shown to a refused second writer. ``lock``: the lock
    file (default ``folder/.lock``; a folder that is swapped as a whole locks a file beside it).
    Raises :class:`FolderInUseError` if another process holds it.
    """
    folder = Path(folder)
    path = folder / LOCK_FILE if lock is None else Path(lock)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fcntl is None:  # pragma: no cover
        yield path
        return
    # O_CLOEXEC: a program this process starts must not inherit (and keep) the lock
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 512, 0).decode("utf-8", "replace").strip() or "another process"
            raise FolderInUseError(
                f"{folder} is being written by {holder}; two writers would corrupt it: wait "
                f"for that one to end (or stop it), then rerun"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()} ({what})\n".encode(), 0)
        yield path
    finally:
        os.close(fd)  # releases the lock
