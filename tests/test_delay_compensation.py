"""Actuation-delay compensation (docs/robustness.md, "Delay compensation"): the task setting is
declared and off by default; without a delay it changes nothing; the robot's control step
compensates as the env's task does; and under a 0.2 s delay the supervised robot reaches a goal
it timed out on without it."""

from __future__ import annotations

import collections

import numpy as np
import pytest

import nav_core
from nav_core import controllers
from nav_core.env import HospitalNavEnv, make_vector_env
from nav_core.rollout import Schedule, run_episodes
from nav_core.world import static_map

COMPENSATE = {"task.delay_compensation": 1}


def test_the_setting_is_declared_and_off_by_default() -> None:
    assert nav_core.default_task_config()["task.delay_compensation"] == 0
    schema = nav_core.settings_schema()["task.delay_compensation"]
    assert (schema["min"], schema["max"]) == (0.0, 1.0)
    assert "in flight" in schema["description"]
    with pytest.raises(nav_core.ConfigError, match=r"task\.delay_compensation"):
        HospitalNavEnv(n_pedestrians=0, task={"task.delay_compensation": 2})


def _trace(task: dict, config: dict, steps: int = 80) -> list[tuple]:
    """What the supervisor and the policy read, step by step, driving the safe action every
    third step (the commands in flight then differ from the expert's)."""
    env = HospitalNavEnv(split="test", n_pedestrians=6, config=config, task=task)
    obs, info = env.reset(seed=3)
    out = []
    for t in range(steps):
        action = info["safe_action"] if t % 3 == 0 else info["expert_action"]
        out.append(
            (
                obs["costmap"].tobytes(),
                obs["velocity"].tobytes(),
                np.asarray(info["expert_action"]).tobytes(),
                np.asarray(info["safe_action"]).tobytes(),
                np.asarray(info["backoff_action"]).tobytes(),
                float(info["scan_clearance"]),
                env.command_clearance(info["expert_action"], 0.3),
            )
        )
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return out


def test_without_a_delay_compensation_changes_nothing() -> None:
    assert _trace(COMPENSATE, {}) == _trace({}, {})


def test_with_a_delay_it_decides_for_another_state() -> None:
    delayed = {"actuation.delay_steps": 2}
    plain, compensated = _trace({}, delayed), _trace(COMPENSATE, delayed)
    # the observation the policy sees stays the sensed one until the actions part ways
    assert plain[0][:2] == compensated[0][:2]
    assert [row[2:] for row in plain] != [row[2:] for row in compensated]


def test_the_robot_control_step_compensates_as_the_env_does() -> None:
    env = HospitalNavEnv(
        split="train", n_pedestrians=6, config={"actuation.delay_steps": 2}, task=COMPENSATE
    )
    obs, info = env.reset(seed=4)
    control = nav_core.ControlStep(task=COMPENSATE)
    control.set_path(env.global_path, env.robot_pose[:2])
    control.set_map(static_map(env.grid_map))
    angle_min, angle_increment, _ = env.scan_angles
    sent = collections.deque([(0.0, 0.0)] * 2, maxlen=2)
    for t in range(60):
        v, w = (float(x) for x in obs["velocity"])
        out = control.step(
            env.scan(),
            angle_min,
            angle_increment,
            tuple(env.robot_pose),
            (v, w),
            in_flight=list(sent),
        )
        assert np.array_equal(out["costmap"], obs["costmap"]), "the policy sees the sensed map"
        for key in ("expert_action", "safe_action", "backoff_action"):
            np.testing.assert_array_equal(np.float32(out[key]), info[key], err_msg=key)
        assert np.float32(out["scan_clearance"]) == info["scan_clearance"]
        cmd = tuple(float(x) for x in info["expert_action"])
        robot_cc = nav_core.command_clearance(
            out["control_scan"], angle_min, angle_increment, cmd, float(env.robot_radius), 0.3
        )
        assert robot_cc == env.command_clearance(info["expert_action"], 0.3)
        action = info["safe_action"] if t % 3 == 0 else info["expert_action"]
        sent.append((float(action[0]), float(action[1])))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break


# World 6 of `nav-core evaluate --algos dwa+supervisor --world actuation.delay_steps=2`
# (seed 0, held-out routes, 12 people): timed out without compensation (docs/robustness.md).
SCENE_SEED = 6


def _supervised_dwa(task: dict) -> tuple[bool, int]:
    env = make_vector_env(
        1,
        split="test",
        n_pedestrians=12,
        config={"actuation.delay_steps": 2},
        task={**controllers.env_task(controllers.parse("dwa+supervisor")), **task},
    )
    controller = controllers.build(
        "dwa+supervisor",
        1,
        command_clearance=env.command_clearance,
        costmap_shape=env.single_observation_space["costmap"].shape,
    )
    (result,) = run_episodes(env, controller, seed=SCENE_SEED, schedule=Schedule())
    env.close()
    return bool(result.success), int(result.contact_wall_steps)


def test_under_a_delay_the_supervised_robot_reaches_the_goal_it_timed_out_on() -> None:
    assert _supervised_dwa({}) == (False, 0)
    assert _supervised_dwa(COMPENSATE) == (True, 0)
