"""ORCA and the social-force robot, the engine's local planners that read people (the
simulator's ground truth: privileged information), as the env's expert and as evaluate's rows
(planner-level tests: rust/planners/tests/people_planners.rs)."""

from __future__ import annotations

import numpy as np
import pytest

import nav_core
from nav_core_trainer.cli import main

PEOPLE_PLANNERS = ("orca", "social_force")


def run_episode(task: dict[str, object], seed: int, people: int = 0) -> tuple[dict, np.ndarray]:
    env = nav_core.HospitalNavEnv(
        map=nav_core.empty_room(8.0, 6.0), n_pedestrians=people, task=task
    )
    _obs, info = env.reset(seed=seed)
    actions = []
    for _ in range(400):
        actions.append(info["expert_action"].copy())
        _obs, _r, terminated, truncated, info = env.step(info["expert_action"])
        if terminated or truncated:
            break
    return info, np.array(actions)


def test_they_are_engine_planners_with_their_settings() -> None:
    assert set(PEOPLE_PLANNERS) <= set(nav_core._core.local_planners())
    task = nav_core.default_task_config()
    world = nav_core.default_config()
    # the robot's limits and footprint are followed
    assert task["orca.v_max"] == task["social_force.v_max"] == world["robot.v_max"]
    assert task["orca.radius"] == world["robot.radius"]
    assert task["social_force.speed"] == world["robot.v_max"]
    schema = nav_core.settings_schema()
    assert schema["orca.time_horizon"]["unit"] == "s"
    assert "privileged" in schema["orca.range"]["description"]


@pytest.mark.parametrize("name", PEOPLE_PLANNERS)
def test_each_drives_an_episode_to_the_goal_the_same_way_twice(name: str) -> None:
    info, actions = run_episode({"local_planner": name}, seed=2, people=3)
    again, actions_again = run_episode({"local_planner": name}, seed=2, people=3)
    assert info["is_success"]
    assert again["is_success"]
    np.testing.assert_array_equal(actions, actions_again)


def test_evaluate_gives_each_a_row(tmp_path) -> None:
    argv = ["evaluate", "--algos", *PEOPLE_PLANNERS, "--episodes", "1", "--num-envs", "1",
            "--map", "empty_room", "--n-pedestrians", "2", "--no-progress",
            "--out", str(tmp_path / "e")]  # fmt: skip
    assert main(argv) == 0
    for name in PEOPLE_PLANNERS:
        assert (tmp_path / "e" / "episodes" / name).is_dir()
