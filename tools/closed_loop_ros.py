"""Closed loop over ROS 2: the navigator node drives the sim_bridge node on held-out routes; the
env runs the same routes with the same controller in-process. Both rates are printed.

    python tools/closed_loop_ros.py --routes 8 --out runs/closed_loop.json
    python tools/closed_loop_ros.py --routes 40 --world actuation.delay_steps=1 --jobs 3 --out FILE
    python tools/closed_loop_ros.py --routes 40 --world actuation.delay_steps=1 --compensate ...

Both sides run DWA under the default supervisor (the navigator always supervises; the env side
builds the same controller through ``nav_core.controllers``), no pedestrians, the same start
pose (the route's start place, facing the goal) and a 400-step cap. The ROS side runs real
rclpy nodes as processes over loopback DDS (Fast DDS), the bridge in lockstep with the
navigator's commands (``--jobs``: that many routes at once, each in its own ROS domain; the
episodes do not depend on it). ``--world KEY=VALUE`` sets a real-robot perturbation
(docs/robustness.md) on both sides: in the env's engine settings and as the bridge's parameter
of that name. ``--compensate`` turns on delay compensation on both sides: the env's
``task.delay_compensation`` and the navigator's ``actuation_delay_steps`` (the delay set by
``--world actuation.delay_steps``).
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

MAX_STEPS = 400


def bridge_parameters(world: dict[str, float]) -> dict[str, float | int]:
    """The sim_bridge parameters that set the perturbations ``world`` (engine settings)."""
    from nav_core.world import settings_schema
    from nav_core_robot.sim_bridge import PERTURBATIONS

    schema = settings_schema()
    by_key = {key: name for name, key in PERTURBATIONS.items()}
    unknown = sorted(set(world) - set(by_key))
    if unknown:
        raise SystemExit(f"--world: {unknown} are not perturbations; expected {sorted(by_key)}")
    return {
        by_key[key]: int(value) if schema[key]["integer"] else float(value)
        for key, value in world.items()
    }


def compensated_delay(world: dict[str, float], compensate: bool) -> int:
    """Control periods the controllers compensate for: the world's delay with ``compensate``."""
    if not compensate:
        return 0
    delay = int(world.get("actuation.delay_steps", 0))
    if delay == 0:
        raise SystemExit("--compensate needs a delay: --world actuation.delay_steps=K")
    return delay


def env_episode(
    route: tuple[str, str], yaw: float, world: dict[str, float], delay_steps: int = 0
) -> dict[str, Any]:
    """DWA + supervisor in the env: (reached, steps).

    The controller is the navigator's (``nav_core.controllers``: ``dwa`` under the default
    supervisor), the episode loop the one every command uses (``nav_core.rollout``).
    """
    import nav_core
    from nav_core import controllers
    from nav_core.rollout import run_episodes

    env = nav_core.make_vector_env(
        1,
        split="all",
        n_pedestrians=0,
        config=world,
        task={"task.max_steps": MAX_STEPS, "task.delay_compensation": int(delay_steps > 0)},
    )
    start = env.grid_map.places[route[0]]
    high = env.single_action_space.high
    controller = controllers.build(
        "dwa+supervisor", 1, command_clearance=env.command_clearance, v_max=float(high[0])
    )
    options = {"route": route, "start_pose": (*start, yaw)}
    (episode,) = run_episodes(env, controller, seed=0, reset_options=options)
    return {"reached": episode.terminated, "steps": episode.steps}


def ros_episode(
    route: tuple[str, str],
    yaw: float,
    workdir: Path,
    world: dict[str, float],
    domain: int,
    delay_steps: int = 0,
) -> dict[str, Any]:
    """The navigator node driving the sim_bridge node: (reached, steps)."""
    from std_msgs.msg import String

    from nav_core_robot.testing import NodeProcess, Peer

    bridge_params = {
        "map": "hospital",
        "n_pedestrians": 0,
        "seed": 0,
        "start_place": route[0],
        "start_yaw": yaw,
        "goal_place": route[1],
        "publish_goal": True,
        "lockstep": True,
        "step_rate": 0.0,
        "lockstep_timeout": 1.0,  # a slow answer (a loaded machine) is waited for, not skipped
        # Unlimited: the world already runs while the navigator waits for its map and goal,
        # so the 400-step cap is counted from the navigator's first driving command.
        "max_steps": 0,
        **bridge_parameters(world),
    }
    nav_params = {
        "use_sim_time": True,
        "policy": "dwa",
        "supervisor_params": "",
        "control_rate": 10.0,
        "trigger": "timer",
        "scan_timeout": 0.5,
        "odom_timeout": 0.5,
        "log_throttle": 0.0,
        "actuation_delay_steps": delay_steps,
    }
    statuses: list[dict[str, Any]] = []
    period = 1.0 / nav_params["control_rate"]
    with (
        Peer(domain) as peer,
        NodeProcess("navigator", nav_params, domain_id=domain, workdir=workdir) as nav,
    ):
        last_wall = [time.monotonic()]

        def on_status(msg: Any) -> None:
            statuses.append(json.loads(msg.data))
            last_wall[0] = time.monotonic()

        sub = peer.node.create_subscription(String, "/nav_status", on_status, 50)
        # (a loaded machine takes its time to import and start the node)
        if not peer.spin_until(lambda: sub.get_publisher_count() > 0, 180.0):
            raise RuntimeError(f"navigator did not come up:\n{nav.log()}")
        with NodeProcess("sim_bridge", bridge_params, domain_id=domain, workdir=workdir) as bridge:

            def driving_steps() -> float:  # the navigator's clock is the bridge's /clock
                start = next((st for st in statuses if st["state"] == "driving"), None)
                if start is None:
                    return 0.0
                return (float(statuses[-1]["stamp"]) - float(start["stamp"])) / period

            def done() -> bool:
                return (
                    any(st["state"] == "goal_reached" for st in statuses)
                    or not (nav.alive() and bridge.alive())
                    or driving_steps() >= MAX_STEPS
                    or (bool(statuses) and time.monotonic() - last_wall[0] > 10.0)
                )

            peer.spin_until(done, timeout=300.0)
            peer.spin_for(0.3)  # a goal reached on the very last step
            if not (nav.alive() and bridge.alive()):
                raise RuntimeError(f"a node died:\n{nav.log()}\n{bridge.log()}")
    start = next((st for st in statuses if st["state"] == "driving"), None)
    reached_at = next((st for st in statuses if st["state"] == "goal_reached"), None)
    if start is None or reached_at is None:
        return {"reached": False, "steps": MAX_STEPS}
    steps = round((float(reached_at["stamp"]) - float(start["stamp"])) / period)
    return {"reached": steps <= MAX_STEPS, "steps": min(steps, MAX_STEPS)}


def run_route(
    k: int, route: tuple[str, str], world: dict[str, float], domain: int, delay_steps: int = 0
) -> dict[str, Any]:
    """Both sides of one route (route ``k``): its row of the results."""
    import nav_core

    grid_map = nav_core.hospital_map()
    (sx, sy), (gx, gy) = grid_map.places[route[0]], grid_map.places[route[1]]
    yaw = math.atan2(gy - sy, gx - sx)
    t0 = time.perf_counter()
    env = env_episode(route, yaw, world, delay_steps)
    with tempfile.TemporaryDirectory() as tmp:
        ros = ros_episode(route, yaw, Path(tmp), world, domain, delay_steps)
    print(
        f"[{k + 1}] {route[0]} -> {route[1]}: env "
        f"{'reached' if env['reached'] else 'timeout'} ({env['steps']} steps), ROS "
        f"{'reached' if ros['reached'] else 'timeout'} ({ros['steps']} steps) "
        f"[{time.perf_counter() - t0:.0f} s]",
        flush=True,
    )
    return {"route": list(route), "env": env, "ros": ros}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--routes", type=int, default=8, help="held-out routes to run")
    parser.add_argument("--out", type=Path, default=None, help="write the results as JSON")
    parser.add_argument(
        "--world",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="real-robot perturbations on both sides, e.g. actuation.delay_steps=1",
    )
    parser.add_argument(
        "--compensate",
        action="store_true",
        help="delay compensation on both sides (env task.delay_compensation, navigator "
        "actuation_delay_steps)",
    )
    parser.add_argument("--jobs", type=int, default=1, help="routes run at once")
    args = parser.parse_args(argv)
    import nav_core
    from nav_core.env import route_split
    from nav_core.world import parse_overrides

    world = {k: float(v) for k, v in parse_overrides(args.world).items()}
    bridge_parameters(world)  # refuse a setting the bridge cannot pass before any run
    delay_steps = compensated_delay(world, args.compensate)

    from nav_core_robot.testing import next_domain_id

    routes = route_split(nav_core.hospital_map(), "test")[: args.routes]
    domains = [next_domain_id() for _ in routes]  # one ROS domain per route, all distinct
    jobs = [
        (k, (route[0], route[1]), world, domains[k], delay_steps) for k, route in enumerate(routes)
    ]
    if args.jobs > 1:
        spawn = multiprocessing.get_context("spawn")  # (this process has imported rclpy)
        with ProcessPoolExecutor(args.jobs, mp_context=spawn) as pool:
            rows = list(pool.map(run_route, *zip(*jobs, strict=True)))
    else:
        rows = [run_route(*job) for job in jobs]
    n = len(rows)
    same = sum(r["env"] == r["ros"] for r in rows)
    env_rate = sum(r["env"]["reached"] for r in rows) / n
    ros_rate = sum(r["ros"]["reached"] for r in rows) / n
    print(
        f"\n{n} held-out routes: env {100 * env_rate:.0f} % reached, ROS "
        f"{100 * ros_rate:.0f} %; the same outcome in the same steps on {same} / {n}"
    )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        payload = {
            "world": world,
            "delay_compensation_steps": delay_steps,
            "routes": rows,
            "env_success": env_rate,
            "ros_success": ros_rate,
            "same_steps": same,
        }
        args.out.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
