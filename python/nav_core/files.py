"""Writing files so that a reader never sees half of one.

Every file nav_core and its companions (the trainer, the robot nodes) write for later use goes
through :func:`atomic_write`: the data goes to a temporary file in the target's folder, is
flushed to disk, and only then renamed over the target. A crash or an error part way leaves the
previous file untouched (and no temporary file behind).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_write", "writing_into"]


def _read_umask() -> int:
    """The process umask. Reading it means setting it, so it is read once, at import (not on
    every write, where another thread could create a file in between)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def atomic_write(path: str | os.PathLike[str], data: bytes | str, *, parents: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically; return ``path`` as a :class:`~pathlib.Path`.

    ``data`` is written as is (bytes) or UTF-8 encoded without newline translation (str), to a
    temporary file ``.<name>.<random>.tmp`` in ``path``'s folder, flushed and fsynced, then
    renamed over ``path`` with :func:`os.replace` (atomic on POSIX and Windows when both are on
    one file system). On any failure, ``KeyboardInterrupt`` included, the temporary file is
    removed and the error propagates; an existing ``path`` keeps its old content.

    The folder must exist (``FileNotFoundError`` otherwise) unless ``parents=True``, which
    creates it and its parents first. The file gets the permissions a plain ``open`` would
    give it (0o666 less the umask), not :func:`tempfile.mkstemp`'s owner-only 0o600: results,
    tables and figures are meant to be shared.
    """
    target = Path(path)
    if isinstance(data, str):
        payload = data.encode("utf-8")
    elif isinstance(data, (bytes, bytearray, memoryview)):
        payload = bytes(data)
    else:
        raise TypeError(f"atomic_write needs bytes or str data, got {type(data).__name__}")
    if parents:
        target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError) and err.errno is not None and err.filename is None:
            err.filename = str(target)  # a failed write() names no file: name the one meant
        raise
    return target


@contextmanager
def writing_into(out: str | os.PathLike[str]) -> Iterator[None]:
    """An ``OSError`` that names no file (a full disk, say) names ``a file in {out}`` when
    it leaves, so ``nav-core`` can report it in one line that says where."""
    try:
        yield
    except OSError as err:
        if err.filename is None:
            err.filename = f"a file in {out}"
        raise
