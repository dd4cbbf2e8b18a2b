"""MPPI, the engine's second local planner, as the env's expert (planner tests: next to it in
rust/planners/src/mppi/tests.rs)."""

from __future__ import annotations

import numpy as np
import pytest

import nav_core


def run_episode(task: dict[str, object], seed: int) -> tuple[dict[str, object], list[np.ndarray]]:
    env = nav_core.HospitalNavEnv(map=nav_core.empty_room(8.0, 6.0), n_pedestrians=0, task=task)
    _obs, info = env.reset(seed=seed)
    actions = []
    for _ in range(400):
        actions.append(info["expert_action"].copy())
        _obs, _r, terminated, truncated, info = env.step(info["expert_action"])
        if terminated or truncated:
            break
    return info, actions


def test_mppi_is_an_engine_planner_with_its_settings() -> None:
    assert "mppi" in nav_core._core.local_planners()
    task = nav_core.default_task_config()
    assert task["mppi.batch_size"] == 2000
    assert task["mppi.model_dt"] == 0.05
    # Two weights are this engine's, not Nav2's (0.3 and 3.81): docs/planners.md.
    assert task["mppi.temperature"] == pytest.approx(0.1)
    assert task["mppi.cost_weight"] == 10.0
    # Nav2's 56-step horizon at 1.5 m/s would outrun the 3 m costmap radius: 40 steps.
    assert task["mppi.time_steps"] == 40


def test_mppi_drives_an_episode_to_the_goal_the_same_way_twice() -> None:
    info, actions = run_episode({"local_planner": "mppi"}, seed=2)
    assert info["is_success"]
    again, actions_again = run_episode({"local_planner": "mppi"}, seed=2)
    assert again["is_success"]
    np.testing.assert_array_equal(np.array(actions), np.array(actions_again))
    # Another noise seed, another drive (still to the goal).
    other, actions_other = run_episode({"local_planner": "mppi", "mppi.seed": 5}, seed=2)
    assert other["is_success"]
    assert len(actions_other) != len(actions) or not np.array_equal(actions_other, actions)


def test_an_episode_does_not_depend_on_the_episodes_before_it() -> None:
    # The warm start is forgotten at every reset: the second episode of an env drives as the
    # first episode of a fresh env with the same seed.
    task = {"local_planner": "mppi"}
    env = nav_core.HospitalNavEnv(map=nav_core.empty_room(8.0, 6.0), n_pedestrians=0, task=task)
    for seed in (7, 2):
        _obs, info = env.reset(seed=seed)
        actions = []
        for _ in range(400):
            actions.append(info["expert_action"].copy())
            _obs, _r, terminated, truncated, info = env.step(info["expert_action"])
            if terminated or truncated:
                break
    _info, fresh = run_episode(task, seed=2)
    np.testing.assert_array_equal(np.array(actions), np.array(fresh))
