"""The robot's control step is the env's: same costmap bytes, waypoint and actions.

Sim scenes are fed through the robot-side path (``nav_core.ControlStep``, what
``nav_core_robot.controller`` runs on a real lidar: the scan, the pose, the measured velocity
and the global path, nothing else) and compared with the env's own observation and info for
the same state.
"""

from __future__ import annotations

import numpy as np
import pytest

import nav_core
from nav_core.env import HospitalNavEnv
from nav_core.supervisor import Supervisor, supervise
from nav_core.world import static_map


def _robot_side(env: HospitalNavEnv, control: nav_core.ControlStep, velocity) -> dict:
    angle_min, angle_increment, _ = env.scan_angles
    x, y, theta = env.robot_pose
    return control.step(
        env.scan(),
        angle_min,
        angle_increment,
        (x, y, theta),
        (float(velocity[0]), float(velocity[1])),
    )


@pytest.mark.parametrize(("seed", "supervised"), [(0, False), (5, False), (3, True)])
def test_robot_side_control_step_matches_the_env(seed: int, supervised: bool) -> None:
    env = HospitalNavEnv(split="train", n_pedestrians=6)
    obs, info = env.reset(seed=seed)
    control = nav_core.ControlStep()  # the engine's defaults, as the env's
    control.set_path(env.global_path, env.robot_pose[:2])
    control.set_map(static_map(env.grid_map))  # re-plans when pushed off the path, as the env
    sup = Supervisor()
    compared = 0
    for _ in range(400):
        out = _robot_side(env, control, obs["velocity"])
        np.testing.assert_array_equal(control.path(), env.global_path)  # re-plans included
        assert np.array_equal(out["costmap"], obs["costmap"]), "costmap bytes differ"
        np.testing.assert_array_equal(np.float32(out["waypoint_robot"]), obs["waypoint"])
        for key in ("expert_action", "safe_action", "backoff_action"):
            np.testing.assert_array_equal(np.float32(out[key]), info[key], err_msg=key)
        assert out["expert_legal"] == bool(info["expert_legal"])
        assert out["safe_escalated"] == bool(info["safe_escalated"])
        # the supervisor's input: what the robot measures is what the env decides on
        assert np.float32(out["scan_clearance"]) == info["scan_clearance"]
        compared += 1
        action = np.asarray(info["expert_action"])
        if supervised:
            action, _ = supervise(sup, action, obs["velocity"], info)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert compared >= 100, f"only {compared} steps compared"
