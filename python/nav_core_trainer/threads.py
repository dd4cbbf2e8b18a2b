"""CPU thread defaults that hold up when something else runs on the machine.

Two measured effects (benchmarks/README.md, "Threads on a busy machine"):

* torch's CPU kernels run on OpenMP threads, and GNU OpenMP's threads spin before they sleep
  while they wait for each other. With a second busy process on the same cores, a spinning
  thread burns the time slice its partner needs, and a two-thread training slowed by tens of
  times. ``OMP_WAIT_POLICY=PASSIVE`` makes waiting threads sleep; it must be in the
  environment before torch loads, so this package sets it at import unless the user did.
* the ``fast`` network's small convolutions gain little from a second thread even alone, while
  the env's Rust step already uses every core; ``torch_threads = 0`` ("auto") therefore means
  one torch thread. Pass a count to override (``--torch-threads 2``).

``NAV_CORE_THREAD_DEFAULTS=off`` leaves both to torch (benchmarks use it to measure torch's own
defaults).
"""

from __future__ import annotations

import os

__all__ = ["AUTO_TORCH_THREADS", "apply_openmp_default", "resolve_torch_threads"]

AUTO_TORCH_THREADS = 1
"""Torch CPU threads when a config says 0 ("auto")."""


def _defaults_on() -> bool:
    return os.environ.get("NAV_CORE_THREAD_DEFAULTS", "").strip().lower() not in ("off", "0")


def apply_openmp_default() -> None:
    """Sleeping OpenMP waits (``OMP_WAIT_POLICY=PASSIVE``) unless the user chose a policy.

    Has an effect only before torch is first imported in this process (and in the worker
    processes started after it, which inherit the environment).
    """
    if _defaults_on():
        os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def resolve_torch_threads(requested: int) -> int:
    """The torch thread count to use: ``requested`` when positive, else the auto default.

    Returns 0 (leave torch's own default) only when thread defaults are switched off.
    """
    if requested > 0:
        return requested
    return AUTO_TORCH_THREADS if _defaults_on() else 0
