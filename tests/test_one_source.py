"""One source per setting: an env's spaces and control period are its own (read back from the
engine), derived settings follow their source unless given explicitly, the command horizon has
one bound, and no copy of the robot's speed limits is left in the Python and robot code."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import nav_core
from nav_core import _core
from nav_core.errors import ConfigError
from nav_core.supervisor import (
    VELOCITY_UNIVERSE,
    FuzzyRadius,
    Supervisor,
    SupervisorParams,
    mamdani_radius,
    radius_skfuzzy,
)

ROOT = Path(__file__).resolve().parents[1]
SLOW_ROBOT = {"robot.v_max": 1.0, "robot.w_max": 1.0}


@pytest.fixture(scope="module")
def room() -> nav_core.GridMap:
    return nav_core.empty_room(8.0, 6.0)


def test_the_single_env_action_space_follows_a_robot_override() -> None:
    env = gym.make("nav_core/HospitalNav-v0", config=SLOW_ROBOT, n_pedestrians=0)
    assert env.action_space.low.tolist() == [-0.5, -1.0]
    assert env.action_space.high.tolist() == [1.0, 1.0]
    velocity = env.observation_space["velocity"]
    assert velocity.high.tolist() == [1.0, 1.0]
    # The default robot's box is untouched.
    default = nav_core.HospitalNavEnv(n_pedestrians=0)
    assert default.action_space.high.tolist() == [1.5, 1.5]


def test_the_vector_env_spaces_and_control_period_follow_the_overrides() -> None:
    env = nav_core.make_vector_env(
        3, n_pedestrians=0, config={**SLOW_ROBOT, "timing.control_period": 0.2}
    )
    assert env.single_action_space.high.tolist() == [1.0, 1.0]
    assert env.single_action_space.low.tolist() == [-0.5, -1.0]
    assert env.action_space.shape == (3, 2)
    assert (env.action_space.high == np.float32(1.0)).all()
    assert env.single_observation_space["velocity"].high.tolist() == [1.0, 1.0]
    assert env.control_period == pytest.approx(0.2)
    default = nav_core.make_vector_env(1, n_pedestrians=0)
    assert default.control_period == nav_core.default_config()["timing.control_period"]


def test_actions_are_clipped_to_the_envs_own_box(room: nav_core.GridMap) -> None:
    env = nav_core.HospitalNavEnv(map=room, n_pedestrians=0, config=SLOW_ROBOT)
    env.reset(seed=5)
    for _ in range(12):
        obs, *_ = env.step(np.array([9.0, 9.0], np.float32))
        assert env.action_space.contains(obs["velocity"]), obs["velocity"]


def test_the_inscribed_radius_follows_the_robot_radius_and_an_explicit_value_wins() -> None:
    env = nav_core.HospitalNavEnv(n_pedestrians=0, config={"robot.radius": 0.35})
    assert env.settings["costmap.inscribed_radius"] == pytest.approx(0.35)
    assert env.robot_radius == pytest.approx(0.35)
    given = {"robot.radius": 0.35, "costmap.inscribed_radius": 0.3}
    env = nav_core.HospitalNavEnv(n_pedestrians=0, config=given)
    assert env.settings["costmap.inscribed_radius"] == pytest.approx(0.3)
    # The costmap shows it: the wider robot's inscribed band is wider.
    obs = {}
    for radius in (0.25, 0.45):
        e = nav_core.HospitalNavEnv(n_pedestrians=0, config={"robot.radius": radius})
        o, _ = e.reset(seed=2)
        obs[radius] = int((o["costmap"] >= 253).sum())
    assert obs[0.45] > obs[0.25]


def test_dwa_limits_follow_the_robot_and_an_explicit_value_wins() -> None:
    env = nav_core.make_vector_env(1, n_pedestrians=0, config=SLOW_ROBOT)
    assert env.task_settings["dwa.v_max"] == pytest.approx(1.0)
    assert env.task_settings["dwa.w_max"] == pytest.approx(1.0)
    assert env.task_settings["pure_pursuit.w_max"] == pytest.approx(1.0)
    env = nav_core.make_vector_env(1, n_pedestrians=0, config=SLOW_ROBOT, task={"dwa.v_max": 0.8})
    assert env.task_settings["dwa.v_max"] == pytest.approx(0.8)
    assert env.task_settings["dwa.w_max"] == pytest.approx(1.0)


def test_the_fuzzy_velocity_universe_follows_v_max_and_defaults_to_the_engines() -> None:
    engine_v_max = nav_core.default_config()["robot.v_max"]
    assert (0.0, engine_v_max) == VELOCITY_UNIVERSE
    params = SupervisorParams()
    default, slow = FuzzyRadius(params), FuzzyRadius(params, v_max=1.0)
    assert default.v_max == engine_v_max
    assert slow.v_max == 1.0
    # Bit for bit the default table when the default top speed is given explicitly.
    np.testing.assert_array_equal(FuzzyRadius(params, v_max=engine_v_max).table, default.table)
    # "Velocity is high" is centred at the slower robot's top speed: there the radius is its
    # largest, above the default robot's at that speed; above it |v| is clamped.
    assert slow(1.0) == pytest.approx(slow.table.max())
    assert slow(1.0) > default(1.0) + 0.05
    assert slow(1.4) == slow(1.0)
    # The fast path, the numpy Mamdani and the skfuzzy reference agree on the new universe.
    speeds = np.array([0.0, 0.3, 0.7, 1.0])
    np.testing.assert_allclose(slow(speeds), mamdani_radius(speeds, params, v_max=1.0), atol=1e-4)
    assert radius_skfuzzy(0.7, params, v_max=1.0) == pytest.approx(slow(0.7), abs=1e-3)
    sup = Supervisor(params, 2, v_max=1.0)
    assert sup.radius.v_max == 1.0
    with pytest.raises(ConfigError, match="v_max"):
        Supervisor(params, v_max=0.0)


def test_the_command_horizon_has_one_bound(room: nav_core.GridMap) -> None:
    _, hi = _core.COMMAND_HORIZON_RANGE
    assert SupervisorParams(command_horizon=hi).command_horizon == hi
    with pytest.raises(ConfigError, match="command_horizon"):
        SupervisorParams(command_horizon=hi + 0.01)
    env = nav_core.HospitalNavEnv(map=room, n_pedestrians=0)
    env.reset(seed=1)
    assert not np.isnan(env.command_clearance([0.5, 0.0], hi))
    # The engine refuses what the supervisor refuses (it accepted up to 10 s before).
    with pytest.raises(ConfigError, match="horizon"):
        env.command_clearance([0.5, 0.0], hi + 0.01)


def test_the_defaults_given_explicitly_change_nothing() -> None:
    # Every default passed as an override: the same settings and the same first step.
    cfg = nav_core.default_config()
    explicit = nav_core.HospitalNavEnv(n_pedestrians=2, config=cfg)
    default = nav_core.HospitalNavEnv(n_pedestrians=2)
    assert explicit.settings == default.settings
    assert default.settings == {**cfg, "crowd.n_pedestrians": 2.0}
    (_, ia), (_, ib) = explicit.reset(seed=4), default.reset(seed=4)
    sa, *_ = explicit.step(ia["expert_action"])
    sb, *_ = default.step(ib["expert_action"])
    for key in ("costmap", "velocity", "waypoint"):
        np.testing.assert_array_equal(sa[key], sb[key])


_LIMIT_NAME = re.compile(r"v_max|w_max|v_min|action_(low|high)|VELOCITY_")


def _literal_limits(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, name) of every speed-limit name bound to a literal number: assignments, field
    and argument defaults, keyword arguments and ``{"v_max": (1.5, ...)}`` entries."""
    pairs: list[tuple[str, ast.AST | None]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            pairs += [(ast.unparse(t), node.value) for t in node.targets]
        elif isinstance(node, ast.AnnAssign):
            pairs.append((ast.unparse(node.target), node.value))
        elif isinstance(node, ast.keyword) and node.arg:
            pairs.append((node.arg, node.value))
        elif isinstance(node, ast.arguments):
            args = node.posonlyargs + node.args
            with_default = args[len(args) - len(node.defaults) :]
            pairs += [(a.arg, d) for a, d in zip(with_default, node.defaults, strict=True)]
            pairs += [(a.arg, d) for a, d in zip(node.kwonlyargs, node.kw_defaults, strict=True)]
        elif isinstance(node, ast.Dict):
            pairs += [
                (k.value, v)
                for k, v in zip(node.keys, node.values, strict=True)
                if isinstance(k, ast.Constant) and isinstance(k.value, str)
            ]
    hits = []
    for name, value in pairs:
        if value is None or not _LIMIT_NAME.search(name):
            continue
        # A non-zero number in the bound value (0 is a universe's or a window's lower end).
        if any(isinstance(n, ast.Constant) and type(n.value) is float and n.value != 0.0
               for n in ast.walk(value)):  # fmt: skip
            hits.append((value.lineno, name))
    return hits


def test_no_copied_speed_limit_defaults_are_left_in_python_or_robot_code() -> None:
    # The robot's limits are declared once, in the engine; everything else reads them.
    hits = []
    for folder in ("python", "robot"):
        for path in sorted([*(ROOT / folder).rglob("*.py"), *(ROOT / folder).rglob("*.pyi")]):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            hits += [f"{path.relative_to(ROOT)}:{n}: {name}" for n, name in _literal_limits(tree)]
    assert not hits, "speed limits bound to literals:\n" + "\n".join(hits)
