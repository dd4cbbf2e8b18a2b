"""Walking groups, conversations and queues (crowd.groups.*, crowd.conversations.*,
crowd.queues.*) from Python: declared settings, off by default, the env and the sim bridge."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import nav_core

KEYS = ("crowd.groups.fraction", "crowd.conversations.count", "crowd.queues.count")


def test_settings_are_declared_and_off_by_default() -> None:
    schema = nav_core.settings_schema()
    defaults = nav_core.default_config()
    for key in KEYS:
        assert schema[key]["default"] == 0, key
        assert defaults[key] == 0, key
    assert schema["crowd.groups.size_max"]["max"] == 4
    with pytest.raises(nav_core.ConfigError, match=r"crowd\.groups\.fraction"):
        nav_core.World(nav_core.empty_room(8, 4), n_pedestrians=2, config={KEYS[0]: 1.5})


def test_defaults_are_todays_crowd_and_groups_change_it() -> None:
    room = nav_core.empty_room(12, 8)

    def run(config: dict[str, Any]) -> np.ndarray:
        w = nav_core.World(room, n_pedestrians=10, seed=3, config=config)
        w.reset(robot_pose=(1.0, 1.0, 0.0), goal=(8.0, 5.0))
        for _ in range(60):
            w.step(0.4, 0.1)
        return w.pedestrians()

    base = run({})
    assert np.array_equal(base, run({key: 0 for key in KEYS}))
    on = {"crowd.groups.fraction": 0.6, "crowd.conversations.count": 1}
    assert not np.array_equal(base, run(on))
    assert np.array_equal(run(on), run(on))


def test_env_config_reaches_the_engine() -> None:
    env = nav_core.HospitalNavEnv(n_pedestrians=8, config={"crowd.groups.fraction": 0.5})
    assert env.engine_config["crowd.groups.fraction"] == 0.5
    env.reset(seed=1)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))


def test_sim_bridge_parameters() -> None:
    sim_bridge = pytest.importorskip("nav_core_robot.sim_bridge")
    params = {
        "crowd_groups_fraction": 0.0,
        "crowd_conversations": 0,
        "crowd_queues": 0,
        "crowd_headway_time": 0.0,
    }
    assert sim_bridge._together_config(params) == {}
    params["crowd_queues"] = 2
    assert sim_bridge._together_config(params) == {"crowd.queues.count": 2.0}
