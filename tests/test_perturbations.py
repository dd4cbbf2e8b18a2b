"""The real-robot perturbations seen from Python (docs/robustness.md): they are engine
settings like any other, off by default; a dropped beam is what the robot's navigator reads as
no return; with drift the waypoints are followed in the drifted frame, as the robot's control
step does with the pose it believes; domain randomisation draws per episode, by seed."""

from __future__ import annotations

import json

import numpy as np
import pytest

import nav_core
from nav_core.env import HospitalNavEnv, HospitalNavVectorEnv
from nav_core.errors import ConfigError
from nav_core.perturbations import (
    PERTURBATION_KEYS,
    draw_perturbations,
    load_randomization,
    parse_randomization,
)
from nav_core.world import static_map


def test_every_perturbation_is_a_declared_engine_setting_off_by_default() -> None:
    defaults = nav_core.default_config()
    schema = nav_core.settings_schema()
    for key in PERTURBATION_KEYS:
        assert defaults[key] == 0.0, key
        assert schema[key]["description"], key
        assert schema[key]["min"] == 0.0, key
        assert schema[key]["max"] is not None, key


def test_the_engine_takes_exactly_these_keys_per_episode() -> None:
    # The list is the engine's (settings_schema marks them): the engine takes every one and
    # refuses every other world setting.
    assert "actuation.delay_steps" in PERTURBATION_KEYS
    assert "timing.jitter" in PERTURBATION_KEYS
    env = HospitalNavVectorEnv(1, n_pedestrians=0)
    batch = env._core.batch
    batch.set_perturbations(0, {k: 0.0 for k in PERTURBATION_KEYS})
    defaults = nav_core.default_config()
    others = [k for k, s in nav_core.settings_schema().items() if s["scope"] == "world"]
    others = [k for k in others if k not in PERTURBATION_KEYS]
    assert "robot.v_max" in others
    for key in others:
        with pytest.raises(ConfigError, match="not a perturbation"):
            batch.set_perturbations(0, {key: float(defaults[key])})
    with pytest.raises(ConfigError, match=r"lidar\.dropout"):
        batch.set_perturbations(0, {"lidar.dropout": 1.5})


def _robot_side(env: HospitalNavEnv, control: nav_core.ControlStep, velocity, pose, ranges):
    angle_min, angle_increment, _ = env.scan_angles
    return control.step(
        ranges, angle_min, angle_increment, tuple(pose), (float(velocity[0]), float(velocity[1]))
    )


def test_dropped_beams_read_as_the_robot_navigator_reads_them() -> None:
    # The env's scan carries NaN (REP 117: invalid); the robot's scan conversion turns NaN
    # into "no return"; the control step then gives the env's costmap and actions exactly.
    pytest.importorskip("sensor_msgs")
    from nav_core_robot.convert import scan_from_numpy, scan_to_numpy

    env = HospitalNavEnv(split="train", n_pedestrians=6, config={"lidar.dropout": 0.3})
    obs, info = env.reset(seed=4)
    control = nav_core.ControlStep()
    control.set_path(env.global_path, env.robot_pose[:2])
    control.set_map(static_map(env.grid_map))
    angle_min, angle_increment, range_max = env.scan_angles
    dropped = 0
    for _ in range(60):
        scan = env.scan()
        nan = int(np.isnan(scan).sum())
        dropped += nan
        data = scan_to_numpy(scan_from_numpy(scan, angle_min, angle_increment, range_max))
        assert data.n_invalid == nan
        assert not np.isnan(data.ranges).any()
        out = _robot_side(env, control, obs["velocity"], env.robot_pose, data.ranges)
        assert np.array_equal(out["costmap"], obs["costmap"])
        for key in ("expert_action", "safe_action", "backoff_action"):
            np.testing.assert_array_equal(np.float32(out[key]), info[key], err_msg=key)
        assert np.float32(out["scan_clearance"]) == info["scan_clearance"]
        obs, _, terminated, truncated, info = env.step(info["expert_action"])
        if terminated or truncated:
            break
    assert 0.25 < dropped / (60 * 720) < 0.35


def test_with_drift_the_waypoints_are_followed_in_the_drifted_frame() -> None:
    env = HospitalNavEnv(split="train", n_pedestrians=0, config={"odometry.drift": 0.05})
    obs, info = env.reset(seed=2)
    batch = env._core.batch
    control = nav_core.ControlStep()
    control.set_path(env.global_path, env.robot_pose[:2])
    control.set_map(static_map(env.grid_map))
    apart = 0.0
    for _ in range(80):
        seen = batch.estimated_pose(0)
        apart = float(np.hypot(seen[0] - env.robot_pose[0], seen[1] - env.robot_pose[1]))
        out = _robot_side(env, control, obs["velocity"], seen, env.scan())
        np.testing.assert_array_equal(np.float32(out["waypoint_robot"]), obs["waypoint"])
        np.testing.assert_array_equal(np.float32(out["expert_action"]), info["expert_action"])
        obs, _, terminated, truncated, info = env.step(info["expert_action"])
        if terminated or truncated:
            break
    assert apart > 0.1, "the seen pose never drifted"


def test_a_randomisation_file_is_checked(tmp_path) -> None:
    good = tmp_path / "dr.yaml"
    good.write_text(
        "actuation.delay_steps: [0, 2]\nodometry.drift: [0.0, 0.03]\nactuation.lag: 0.05\n"
    )
    assert load_randomization(good) == {
        "actuation.delay_steps": (0.0, 2.0),
        "odometry.drift": (0.0, 0.03),
        "actuation.lag": (0.05, 0.05),
    }
    for bad, match in [
        ({"robot.v_max": [0, 1]}, "not a perturbation"),
        ({"lidar.dropout": [0.5, 0.1]}, "ordered range"),
        ({"lidar.dropout": [0.0, 2.0]}, "within"),
        ({"actuation.delay_steps": [0, 1.5]}, "whole number"),
        ({"odometry.drift": "a lot"}, "expected a number"),
    ]:
        with pytest.raises(ConfigError, match=match):
            parse_randomization(bad)


def test_domain_randomisation_draws_per_episode_by_seed() -> None:
    ranges = parse_randomization({"actuation.delay_steps": [0, 2], "lidar.dropout": [0.0, 0.3]})
    draws = [draw_perturbations(ranges, s) for s in range(200)]
    assert draws[7] == draw_perturbations(ranges, 7)
    assert {d["actuation.delay_steps"] for d in draws} == {0.0, 1.0, 2.0}
    assert all(0.0 <= d["lidar.dropout"] <= 0.3 for d in draws)

    def run(seed: int, randomize) -> list[np.ndarray]:
        env = HospitalNavVectorEnv(2, n_pedestrians=4, randomize=randomize)
        _obs, info = env.reset(seed=seed)
        scans = []
        for _ in range(30):
            _obs, *_rest, info = env.step(info["expert_action"])
            scans.append(np.array([env._core.batch.scan(i) for i in range(2)]))
        return scans

    a, b = run(3, ranges), run(3, ranges)
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))
    plain = run(3, None)
    assert not all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, plain, strict=True))
    # Randomising draws nothing from the route's stream: the same routes either way.
    env_r = HospitalNavVectorEnv(2, n_pedestrians=4, randomize=ranges)
    env_p = HospitalNavVectorEnv(2, n_pedestrians=4)
    env_r.reset(seed=9)
    env_p.reset(seed=9)
    assert env_r.episode_routes() == env_p.episode_routes()


def test_train_refuses_a_bad_randomisation_file_before_it_starts(tmp_path) -> None:
    pytest.importorskip("torch")
    from nav_core_trainer.learning.config import TrainConfig, validate

    bad = tmp_path / "dr.yaml"
    bad.write_text("robot.v_max: [0.5, 1.0]\n")
    with pytest.raises(ConfigError, match="randomize"):
        validate(TrainConfig(randomize=bad, device="cpu"))
    good = tmp_path / "ok.yaml"
    good.write_text("lidar.dropout: [0.0, 0.3]\n")
    validate(TrainConfig(randomize=good, device="cpu"))


def test_train_randomises_the_training_envs_only(tmp_path) -> None:
    pytest.importorskip("torch")
    from nav_core_trainer.learning.agent import AgentHyperparams
    from nav_core_trainer.learning.config import TrainConfig
    from nav_core_trainer.learning.train import train

    ranges = tmp_path / "dr.yaml"
    ranges.write_text("actuation.delay_steps: [0, 2]\nlidar.dropout: [0.0, 0.3]\n")
    seen: list[tuple[str, object]] = []

    def factory(num_envs: int, **kw):
        seen.append((kw["split"], kw.get("randomize")))
        return nav_core.make_vector_env(num_envs, **kw)

    cfg = TrainConfig(
        total_steps=64,
        num_envs=2,
        out=tmp_path / "runs",
        map="empty_room",
        n_pedestrians=2,
        prefill_steps=32,
        batch_size=8,
        buffer_size=500,
        eval_every=0,
        eval_episodes=1,
        checkpoint_every=64,
        warm_start_bc_steps=2,
        warm_start_critic_steps=2,
        log_every=32,
        device="cpu",
        torch_threads=1,
        progress=False,
        randomize=ranges,
        agent=AgentHyperparams(net_channels=(4, 8), net_hidden=(32, 16)),
    )
    run = train(cfg, env_factory=factory)
    assert seen[0] == ("train", load_randomization(ranges))
    assert seen[1] == ("test", None)
    # The exported policy records the ranges it was trained through.
    meta = json.loads((run.export / "policy.json").read_text())
    assert meta["randomize"] == {"actuation.delay_steps": [0, 2], "lidar.dropout": [0.0, 0.3]}


def test_the_sim_bridge_passes_every_perturbation_through() -> None:
    # One bridge parameter per engine perturbation; only those set reach the world (the
    # default bridge world is today's), as the engine settings of the same names.
    sim_bridge = pytest.importorskip("nav_core_robot.sim_bridge")
    assert sorted(sim_bridge.PERTURBATIONS.values()) == sorted(PERTURBATION_KEYS)
    params = {name: spec.default for name, spec in sim_bridge.PARAMETERS.items()}
    assert sim_bridge._perturbation_config(params) == {}
    params.update(actuation_delay_steps=1, actuation_lag=0.05)
    config = sim_bridge._perturbation_config(params)
    assert config == {"actuation.delay_steps": 1.0, "actuation.lag": 0.05}
    nav_core.World(nav_core.hospital_map(), n_pedestrians=0, config=config)  # the engine takes it
