"""Helpers shared by the fuzz harnesses (tests/test_fuzz*.py)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def attempt(fn: Callable[[], T], *errors: type[Exception]) -> tuple[T | None, Exception | None]:
    """``(fn(), None)``, or ``(None, error)`` when ``fn`` raised one of ``errors``; any other
    exception propagates (and fails the test)."""
    try:
        return fn(), None
    except errors as exc:
        return None, exc
