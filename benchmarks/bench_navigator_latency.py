"""Scan in -> /cmd_vel out latency of the navigator node over loopback.

Starts ``python -m nav_core_robot.navigator`` as its own process (trigger ``scan``: it acts
on every scan), publishes odometry and a 720-beam corridor scan from this process, and times
each scan's publication to the arrival of the command it caused (``time.perf_counter``, one
machine, so one clock). Also times ``NavigationController.step`` in-process, to split the
latency into computation and ROS transport.

    PYTHONPATH=python:robot python benchmarks/bench_navigator_latency.py --samples 300

Prints median / p99 / max in milliseconds and writes them as JSON with ``--out``.
"""

from __future__ import annotations

import functools
import json
import math
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String
from tqdm import tqdm

from nav_core_robot import convert
from nav_core_robot.controller import (
    ControllerConfig,
    NavigationController,
    load_policy,
    load_supervisor,
)
from nav_core_robot.testing import NodeProcess, Peer, next_domain_id

N_BEAMS = 720
ANGLE_MIN = -math.pi
ANGLE_INC = 2 * math.pi / N_BEAMS


@dataclass
class Config:
    """Latency benchmark settings."""

    samples: int = 300
    """Number of timed scans."""
    warmup: int = 20
    """Scans sent before timing starts (JIT-free, but caches and DDS buffers warm up)."""
    period: float = 0.05
    """[s] pause between two scans (the navigator is idle in between)."""
    policy: str = "dwa"
    """Navigator policy: 'dwa' or an exported actor folder (actor.pt2 + policy.json)."""
    out: Path | None = None
    """Write the results as JSON here."""


def corridor_scan(half_width: float = 1.5) -> np.ndarray:
    """A corridor along x, walls at y = ±half_width [m]; inf beyond 10 m."""
    a = ANGLE_MIN + ANGLE_INC * np.arange(N_BEAMS)
    with np.errstate(divide="ignore"):
        r = half_width / np.abs(np.sin(a))
    r[r > 10.0] = np.inf
    return r.astype(np.float32)


def _stats_ms(samples_s: list[float]) -> dict[str, float]:
    ms = np.asarray(samples_s) * 1e3
    return {
        "median_ms": float(np.median(ms)),
        "p99_ms": float(np.percentile(ms, 99)),
        "max_ms": float(np.max(ms)),
        "n": int(ms.size),
    }


def _more_than(items: list[float], n: int) -> bool:
    return len(items) > n


def bench_in_process(cfg: Config, scan: np.ndarray, path: np.ndarray) -> dict[str, float]:
    """Time ``NavigationController.step`` alone (no ROS)."""
    ctrl = NavigationController(ControllerConfig(), load_policy(cfg.policy), load_supervisor(""))
    ctrl.set_path(path)
    msg = convert.scan_from_numpy(scan, ANGLE_MIN, ANGLE_INC, 10.0)
    data = convert.scan_to_numpy(msg)
    times = []
    for i in range(cfg.warmup + cfg.samples):
        t0 = time.perf_counter()
        convert.scan_to_numpy(msg)
        ctrl.step(data, (0.0, 0.0, 0.0), (0.3, 0.0))
        if i >= cfg.warmup:
            times.append(time.perf_counter() - t0)
    return _stats_ms(times)


def bench_over_ros(cfg: Config, scan: np.ndarray, path: np.ndarray) -> dict[str, object]:
    """Time scan publication -> command arrival through the navigator process."""
    domain = next_domain_id()
    params = {
        "policy": cfg.policy,
        "trigger": "scan",
        "control_rate": 10.0,
        "scan_timeout": 1.0,
        "odom_timeout": 1.0,
    }
    with tempfile.TemporaryDirectory() as tmp, Peer(domain, "latency_bench") as peer:
        nav = NodeProcess("navigator", params, domain_id=domain, workdir=Path(tmp))
        try:
            node = peer.node
            scan_pub = node.create_publisher(LaserScan, "/scan", 10)
            odom_pub = node.create_publisher(Odometry, "/odom", 10)
            plan_pub = node.create_publisher(PathMsg, "/plan", 1)
            arrivals: list[float] = []
            states: list[str] = []
            reasons: list[str] = []
            node.create_subscription(
                Twist, "/cmd_vel", lambda m: arrivals.append(time.perf_counter()), 100
            )

            def on_status(m: String) -> None:
                s = json.loads(m.data)
                states.append(s["state"])
                if s.get("reason"):
                    reasons.append(s["reason"])

            node.create_subscription(String, "/nav_status", on_status, 100)
            pubs = (scan_pub, odom_pub, plan_pub)
            if not peer.spin_until(
                lambda: all(p.get_subscription_count() > 0 for p in pubs), timeout=30.0
            ):
                raise RuntimeError(f"navigator did not come up:\n{nav.log()}")
            odom = convert.odometry_from_state((0.0, 0.0, 0.0), (0.3, 0.0))
            odom_pub.publish(odom)
            plan_pub.publish(convert.path_from_numpy(path))
            peer.spin_for(0.5)
            latencies: list[float] = []
            lost = 0
            for i in tqdm(range(cfg.warmup + cfg.samples), desc="scans", leave=False):
                odom_pub.publish(odom)
                n = len(arrivals)
                stamp = convert.seconds_to_stamp(time.time())
                msg = convert.scan_from_numpy(scan, ANGLE_MIN, ANGLE_INC, 10.0, stamp=stamp)
                t0 = time.perf_counter()
                scan_pub.publish(msg)
                if not peer.spin_until(functools.partial(_more_than, arrivals, n), timeout=2.0):
                    lost += 1
                    continue
                if i >= cfg.warmup:
                    latencies.append(arrivals[n] - t0)
                peer.spin_for(cfg.period)
            driving = states.count("driving")
            return {
                **_stats_ms(latencies),
                "lost": lost,
                "driving_share": driving / max(len(states), 1),
                "last_reason": reasons[-1] if reasons else None,
            }
        finally:
            nav.stop()


def main(cfg: Config) -> int:
    scan = corridor_scan()
    path = np.stack([np.linspace(0.0, 5.0, 51), np.zeros(51)], axis=1).astype(np.float32)
    result: dict[str, object] = {
        "machine": platform.processor() or platform.machine(),
        "python": sys.version.split()[0],
        "policy": cfg.policy,
    }
    try:
        result["controller_step"] = bench_in_process(cfg, scan, path)
    except (AttributeError, ImportError) as exc:
        result["controller_step"] = {"error": f"{type(exc).__name__}: {exc}"}
    result["scan_to_cmd_vel"] = bench_over_ros(cfg, scan, path)
    text = json.dumps(result, indent=2)
    print(text)
    ros = result["scan_to_cmd_vel"]
    assert isinstance(ros, dict)
    if ros.get("driving_share", 0.0) < 0.9:
        print(
            "WARNING: the navigator was not driving for most scans (last reason: "
            f"{ros.get('last_reason')}); the latency is that of its fallback path",
            file=sys.stderr,
        )
    if cfg.out is not None:
        cfg.out.parent.mkdir(parents=True, exist_ok=True)
        cfg.out.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(tyro.cli(Config)))
