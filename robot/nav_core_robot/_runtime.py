"""Process plumbing shared by the nodes: init/shutdown and spinning until Ctrl-C or SIGTERM."""

from __future__ import annotations

import contextlib
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from types import FrameType

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from nav_core.errors import NavCoreError

__all__ = ["ros_session", "run_node"]


def _sigterm_as_keyboard_interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def ros_session(args: Sequence[str] | None = None) -> Iterator[None]:
    """Initialise rclpy for one process and shut it down on exit.

    rclpy's own signal handlers are left out on purpose: they shut the context down from
    inside the signal, after which a node can no longer publish its final zero command. Here
    SIGINT (Python's default) and SIGTERM both raise ``KeyboardInterrupt`` in the spinning
    thread, the node cleans up with a valid context, then the context is shut down.

    ``rclpy.init`` returns a context manager in rclpy builds that have it (Kilted, newer
    Jazzy syncs) and None in older Jazzy wheels; both are handled.
    """
    previous = signal.signal(signal.SIGTERM, _sigterm_as_keyboard_interrupt)
    try:
        ctx = rclpy.init(
            args=list(args) if args is not None else None,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        if ctx is not None and hasattr(ctx, "__enter__"):
            with ctx:
                yield
        else:
            try:
                yield
            finally:
                rclpy.try_shutdown()
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_node(
    make_node: Callable[[], Node],
    args: Sequence[str] | None = None,
    on_shutdown: Callable[[Node], None] | None = None,
    spin: Callable[[Node], None] | None = None,
) -> int:
    """Create the node, spin it until Ctrl-C / SIGTERM, run ``on_shutdown``; return 0.

    Returns 2 (after one line on stderr) when the node cannot start because of a bad
    parameter or file.

    ``spin`` replaces ``rclpy.spin`` (the sim bridge runs its own stepping loop).
    ``on_shutdown`` runs while the context is still valid, so it can still publish (the
    navigator sends its final zero Twist there).
    """
    with ros_session(args):
        try:
            node = make_node()
        except (NavCoreError, ValueError, OSError) as exc:
            # A bad parameter or file: say what was wrong, exit non-zero, no traceback.
            print(f"[nav_core_robot] cannot start: {exc}", file=sys.stderr)
            return 2
        try:
            if spin is None:
                rclpy.spin(node)
            else:
                spin(node)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            if on_shutdown is not None:
                with contextlib.suppress(Exception):
                    on_shutdown(node)
            node.destroy_node()
    return 0
