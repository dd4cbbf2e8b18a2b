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


def _robot_side(env: HospitalNavEnv, control: nav_core.ControlStep, velocity, **people) -> dict:
    angle_min, angle_increment, _ = env.scan_angles
    x, y, theta = env.robot_pose
    return control.step(
        env.scan(),
        angle_min,
        angle_increment,
        (x, y, theta),
        (float(velocity[0]), float(velocity[1])),
        **people,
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


@pytest.mark.parametrize("planner", ["orca", "social_force", "dwa_social"])
def test_fed_the_envs_people_the_robot_side_expert_is_the_envs(planner: str) -> None:
    """The planners that read people (ORCA, the social-force robot, DWA with the people cost)
    decide on the robot side as in the env when ``ControlStep.step`` is handed the people the
    env's task gives them (its ground truth, ``env.people_seen()``, in the map frame); the
    control step then also gives the people-aware supervisor the env's ``info["people"]``.
    Without the people the same states give other actions (the people are what is compared)."""
    from nav_core import controllers

    task = controllers.env_task(controllers.parse(planner))
    env = HospitalNavEnv(split="train", n_pedestrians=12, task=task)
    obs, info = env.reset(seed=1)
    control = nav_core.ControlStep(task=task)
    blind = nav_core.ControlStep(task=task)  # the same expert, never told about people
    assert control.reads_people
    assert blind.reads_people
    for c in (control, blind):
        c.set_path(env.global_path, env.robot_pose[:2])
        c.set_map(static_map(env.grid_map))
    compared = with_people = blind_differs = 0
    for _ in range(200):
        seen = env.people_seen()
        assert seen.shape[1] == 5  # (x, y, vx, vy, radius), map frame
        out = _robot_side(env, control, obs["velocity"], people=seen)
        assert np.array_equal(out["costmap"], obs["costmap"]), "costmap bytes differ"
        for key in ("expert_action", "safe_action", "backoff_action"):
            np.testing.assert_array_equal(np.float32(out[key]), info[key], err_msg=key)
        assert out["expert_legal"] == bool(info["expert_legal"])
        np.testing.assert_array_equal(out["people"], info["people"])
        compared += 1
        with_people += len(seen) > 0
        plain = _robot_side(env, blind, obs["velocity"])
        assert "people" not in plain  # no people given: no supervisor input made up
        blind_differs += not np.array_equal(plain["expert_action"], out["expert_action"])
        obs, _, terminated, truncated, info = env.step(np.asarray(info["expert_action"]))
        if terminated or truncated:
            break
    assert compared >= 100, f"only {compared} steps compared"
    assert with_people >= 30, f"people seen in only {with_people} of {compared} steps"
    assert blind_differs > 0, "the people never changed the expert's action"


def test_the_control_steps_people_are_checked() -> None:
    control = nav_core.ControlStep(task={"local_planner": "orca"})
    control.set_path(np.array([[0.0, 0.0], [5.0, 0.0]], np.float32), (0.0, 0.0))
    ranges = np.full(360, np.inf, np.float32)
    args = (ranges, -np.pi, 2 * np.pi / 360, (0.0, 0.0, 0.0), (0.0, 0.0))
    with pytest.raises(nav_core.ConfigError, match=r"people.*\(N, 4\) or \(N, 5\)"):
        control.step(*args, people=np.zeros((1, 3)))
    with pytest.raises(nav_core.ConfigError, match="radius must be > 0"):
        control.step(*args, people=[[1.0, 0.0, 0.0, 0.0, 0.0]])
    # a row not all finite is nobody (the env's inf rows), as no row at all
    out = control.step(*args, people=[[np.inf] * 4])
    assert np.isinf(out["people"]).all()
    assert out["people"].shape == (8, 4)
