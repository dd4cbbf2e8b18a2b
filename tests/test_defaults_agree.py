"""One value per setting: the engine declares each one (default, unit, range), the robot
controller and the nodes' ROS parameters read that declaration, and the nodes' YAML files and
docs/robot.md are generated from their tables (a policy deployed on the robot must see what
it saw in training)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import pytest
import yaml

import nav_core

ROOT = Path(__file__).resolve().parents[1]


def test_the_schema_declares_every_numeric_setting_with_its_default() -> None:
    schema = nav_core.settings_schema()
    world = nav_core.default_config()
    task = {k: v for k, v in nav_core.default_task_config().items() if not isinstance(v, str)}
    assert set(schema) == set(world) | set(task)
    for key, s in schema.items():
        assert s["scope"] == ("world" if key in world else "task"), key
        assert s["default"] == {**world, **task}[key], key
        assert s["description"], key
        assert isinstance(s["unit"], str), key
        assert isinstance(s["default"], int) == s["integer"], key
        lo, hi = s["min"], s["max"]
        assert lo is None or (s["default"] >= lo if s["min_inclusive"] else s["default"] > lo), key
        assert hi is None or (s["default"] <= hi if s["max_inclusive"] else s["default"] < hi), key
    assert (schema["robot.radius"]["unit"], schema["robot.radius"]["min"]) == ("m", 0.05)
    assert schema["dwa.v_max"]["min_inclusive"] is False  # (0, 20]: DWA needs a positive speed


def test_the_controller_defaults_are_the_engines() -> None:
    from nav_core_robot.controller import ENGINE_SETTINGS, ROBOT_SETTINGS, ControllerConfig

    schema = nav_core.settings_schema()
    defaults = {f.name: f.default for f in fields(ControllerConfig)}
    assert set(defaults) == set(ENGINE_SETTINGS) | set(ROBOT_SETTINGS)
    assert not set(ENGINE_SETTINGS) & set(ROBOT_SETTINGS)
    for name, key in ENGINE_SETTINGS.items():
        assert defaults[name] == schema[key]["default"], name


def _node_tables() -> dict[str, Mapping[str, Any]]:
    pytest.importorskip("rclpy", reason="the nodes' tables import rclpy")
    from nav_core_robot import parameters

    return parameters.node_tables()


def test_every_mirrored_parameter_is_the_engines_setting() -> None:
    from nav_core.perturbations import PERTURBATION_KEYS
    from nav_core_robot.controller import ENGINE_SETTINGS

    schema = nav_core.settings_schema()
    tables = _node_tables()
    for name, key in ENGINE_SETTINGS.items():
        assert tables["navigator"][name].engine == key, name
    mirrored = [(n, name, p) for n, t in tables.items() for name, p in t.items() if p.engine]
    # + sim_bridge's crowd size, its 8 reaction and kind shares and its groups, conversations
    # and queues (3), its headway time (1), its real-robot perturbations, the logger's radius
    assert len(mirrored) == len(ENGINE_SETTINGS) + 2 + 8 + 3 + 1 + len(PERTURBATION_KEYS)
    for node, name, p in mirrored:
        s = schema[p.engine]
        b = p.bounds
        declared = (b.min, b.max, b.min_inclusive, b.max_inclusive)
        assert p.default == s["default"], (node, name)
        assert declared == (s["min"], s["max"], s["min_inclusive"], s["max_inclusive"]), name
        assert p.description.endswith(f"the engine's {p.engine}"), (node, name)


def test_the_yaml_files_and_docs_tables_are_generated_from_the_parameter_tables() -> None:
    _node_tables()
    from nav_core_robot.parameters import generated_files

    stale = [
        str(path.relative_to(ROOT))
        for path, text in generated_files(ROOT).items()
        if path.read_text(encoding="utf-8") != text
    ]
    assert not stale, (
        f"{stale} differ from the PARAMETERS tables; run "
        "PYTHONPATH=python:robot python tools/robot_parameters.py --write"
    )


def test_each_yaml_file_loads_to_its_tables_defaults() -> None:
    for node, table in _node_tables().items():
        loaded = yaml.safe_load((ROOT / f"robot/config/{node}.yaml").read_text(encoding="utf-8"))
        assert loaded == {node: {"ros__parameters": {n: p.default for n, p in table.items()}}}


def test_every_task_default_is_a_valid_override() -> None:
    # One list of task fields: what default_task_config() reports, the env and the robot's
    # control step accept, with the same defaults (an env built from them behaves the same).
    task = nav_core.default_task_config()
    assert {"reward", "distance_reference", "backoff.mode", "dwa.v_samples"} <= set(task)
    env = nav_core.HospitalNavEnv(n_pedestrians=0, task=task)
    default = nav_core.HospitalNavEnv(n_pedestrians=0)
    (obs_a, info_a), (obs_b, info_b) = env.reset(seed=1), default.reset(seed=1)
    assert (obs_a["costmap"] == obs_b["costmap"]).all()
    for key in ("expert_action", "safe_action", "backoff_action"):
        assert (info_a[key] == info_b[key]).all(), key
    nav_core.ControlStep(task=task)
    for key, value in task.items():
        if isinstance(value, str):
            continue
        with pytest.raises(nav_core.ConfigError, match=key.replace(".", r"\.")):
            nav_core.HospitalNavEnv(n_pedestrians=0, task={key: float("nan")})


def test_action_bounds_and_distances_come_from_the_engine() -> None:
    from nav_core.env import ACTION_HIGH, ACTION_LOW
    from nav_core.supervisor import CRITICAL_SITUATION_DISTANCE
    from nav_core_trainer.evaluation import metrics
    from nav_core_trainer.tuning import episodes

    engine, task = nav_core.default_config(), nav_core.default_task_config()
    assert list(ACTION_LOW) == [engine["robot.v_min"], -engine["robot.w_max"]]
    assert list(ACTION_HIGH) == [engine["robot.v_max"], engine["robot.w_max"]]
    env = nav_core.HospitalNavEnv(n_pedestrians=0)
    assert (env.action_space.low == ACTION_LOW).all()
    assert (env.action_space.high == ACTION_HIGH).all()
    for module in (metrics, episodes):
        assert (module.ACTION_LOW == ACTION_LOW).all(), module.__name__
        assert (module.ACTION_HIGH == ACTION_HIGH).all(), module.__name__
    assert (
        metrics.CRITICAL_DISTANCE == CRITICAL_SITUATION_DISTANCE == task["task.critical_distance"]
    )
    assert task["task.collision_distance"] == metrics.COLLISION_DISTANCE
