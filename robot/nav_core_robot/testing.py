"""Helpers for tests and benchmarks that run the nodes as processes over loopback.

* :func:`ros_env` -- environment for a child process: its own ``ROS_DOMAIN_ID``, Fast DDS,
  discovery limited to this machine, ``PYTHONPATH`` reaching this package (nav_core is installed).
* :class:`NodeProcess` -- one node (``python -m nav_core_robot.<node>``) with a params file,
  stopped with SIGINT/SIGTERM and a bounded wait; its log is kept for failure messages.
* :class:`Peer` -- an rclpy node in the calling process, in its own context and domain, with
  ``spin_until(predicate, timeout)``.
"""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import rclpy
import yaml
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

__all__ = ["NodeProcess", "Peer", "next_domain_id", "ros_env"]

_REPO = Path(__file__).resolve().parents[2]
# Domain ids 1..200 (Fast DDS allows 0..232), offset by the pid so that two test runs on one
# machine (other engineers, CI jobs) rarely share one; every caller gets the next id.
_DOMAIN_IDS = itertools.count((os.getpid() * 37) % 150)


def next_domain_id() -> int:
    """A fresh ROS_DOMAIN_ID in 1..200 for one test."""
    return 1 + next(_DOMAIN_IDS) % 200


def ros_env(domain_id: int, extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """Environment for a node process: its domain, Fast DDS, localhost-only discovery."""
    env = dict(os.environ)
    # nav_core itself comes from the installed package (its compiled extension lives there,
    # not in python/ after a non-editable install); only this package is taken from the tree.
    paths = [str(_REPO / "robot")]
    if env.get("PYTHONPATH"):
        paths.append(env["PYTHONPATH"])
    env.update(
        {
            "ROS_DOMAIN_ID": str(domain_id),
            "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "PYTHONPATH": os.pathsep.join(paths),
            "PYTHONUNBUFFERED": "1",
            "RCUTILS_COLORIZED_OUTPUT": "0",
        }
    )
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; the range above replaces it
    env.update(extra or {})
    return env


class NodeProcess:
    """A node started as ``python -m nav_core_robot.<module>`` with ``params`` as a YAML file."""

    def __init__(
        self,
        module: str,
        params: Mapping[str, Any],
        *,
        domain_id: int,
        workdir: Path,
        node_name: str | None = None,
    ) -> None:
        self.module = module
        name = node_name or module
        workdir.mkdir(parents=True, exist_ok=True)
        self.params_file = workdir / f"{name}.params.yaml"
        self.params_file.write_text(
            yaml.safe_dump({name: {"ros__parameters": dict(params)}}), encoding="utf-8"
        )
        self.log_file = workdir / f"{name}.log"
        self._log = self.log_file.open("wb")
        cmd = [
            sys.executable,
            "-m",
            f"nav_core_robot.{module}",
            "--ros-args",
            "--params-file",
            str(self.params_file),
        ]
        self.proc = subprocess.Popen(
            cmd,
            env=ros_env(domain_id),
            stdout=self._log,
            stderr=subprocess.STDOUT,
            cwd=str(workdir),
        )

    def alive(self) -> bool:
        """True while the process runs."""
        return self.proc.poll() is None

    def log(self) -> str:
        """Everything the node printed so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log_file.read_text(encoding="utf-8", errors="replace")

    def stop(self, sig: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Send ``sig``, wait up to ``timeout`` s (then kill); return the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5.0)
        self._log.close()
        return int(self.proc.returncode)

    def __enter__(self) -> NodeProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


class Peer:
    """An rclpy node in this process, in its own context on ``domain_id``."""

    def __init__(self, domain_id: int, name: str = "test_peer") -> None:
        os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.context = Context()
        rclpy.init(
            context=self.context,
            domain_id=domain_id,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        with warnings.catch_warnings():
            # The first node imports rosidl type support -> lark -> the deprecated
            # sre_parse/sre_constants: a DeprecationWarning that pytest turns into an error.
            warnings.filterwarnings(
                "ignore",
                message="module 'sre_(parse|constants)' is deprecated",
                category=DeprecationWarning,
            )
            self.node: Node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds`` (wall)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=max(deadline - time.monotonic(), 0.0))

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Process callbacks until ``predicate()`` or ``timeout`` s (wall); return predicate()."""
        deadline = time.monotonic() + timeout
        while not predicate():
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return bool(predicate())
            self.executor.spin_once(timeout_sec=min(remaining, 0.05))
        return True

    def connect_service(self, client: Any, probe: Any, timeout: float = 60.0) -> bool:
        """Wait until ``client``'s service answers ``probe``, a request that changes nothing.

        ``service_is_ready`` only says the request path is matched; until the server has also
        matched the reply path, it drops its response ("failed to send response"). Probing
        until one answer arrives makes the first real call safe to make once."""
        deadline = time.monotonic() + timeout
        if not self.spin_until(client.service_is_ready, timeout=timeout):
            return False
        while time.monotonic() < deadline:
            future = client.call_async(probe)
            if self.spin_until(future.done, timeout=min(2.0, max(deadline - time.monotonic(), 0))):
                return True
            client.remove_pending_request(future)
        return False

    def close(self) -> None:
        """Destroy the node and shut the context down."""
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> Peer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
