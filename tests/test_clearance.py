"""The ``clearance`` observation: footprint distance to the nearest return per sector.

The costmap's 0.1 m cells alias a robot 2 cm from a wall with one 8 cm away; these clearances
do not. Built by one function (``nav_core.clearance.sector_clearance``) in the env and on the
robot; read by the fast networks when a run sets ``clearance_sectors``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import nav_core
from nav_core.clearance import CLEARANCE_RANGE, check_sectors, sector_clearance
from nav_core.errors import ConfigError
from tiny_runs import tiny_run

N = 720
ANGLE_MIN = -math.pi
ANGLE_INC = 2 * math.pi / N


def _tool(name: str) -> Any:
    """The module of ``tools/<name>.py``."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "tools" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_each_sector_reads_its_nearest_return_minus_the_radius() -> None:
    ranges = np.full(N, np.inf, np.float32)
    bearings = ANGLE_MIN + ANGLE_INC * np.arange(N)
    ahead = int(np.argmin(np.abs(bearings)))  # bearing 0: sector 8 of 16 ([0, 22.5 deg))
    ranges[ahead] = 0.62
    ranges[ahead + 5] = 0.40  # nearer, same sector
    left = int(np.argmin(np.abs(bearings - math.pi / 2)))  # sector 12
    ranges[left] = 0.28  # inside the footprint: clipped to 0
    ranges[left + 20] = np.nan  # not returns (REP 117), whatever their place
    ranges[ahead - 3] = -np.inf
    c = sector_clearance(ranges, ANGLE_MIN, ANGLE_INC, radius=0.3, sectors=16)
    assert c.dtype == np.float32
    assert c.shape == (16,)
    assert c[8] == pytest.approx(0.10, abs=1e-6)
    assert c[12] == 0.0
    rest = np.delete(c, [8, 12])
    assert np.all(rest == CLEARANCE_RANGE)  # no return within range: the clip


def test_a_stack_of_scans_gives_each_its_own_row_and_missing_sectors_read_the_range() -> None:
    rng = np.random.default_rng(0)
    # a 270 degree front lidar: the back sectors have no beam at all
    n, amin, inc = 1080, -0.75 * math.pi, 1.5 * math.pi / 1080
    scans = rng.uniform(0.2, 3.0, (3, n)).astype(np.float32)
    batch = sector_clearance(scans, amin, inc, 0.25, 8)
    for i in range(3):
        np.testing.assert_array_equal(batch[i], sector_clearance(scans[i], amin, inc, 0.25, 8))
    # sectors 0 and 7 span [-180, -135) and [135, 180): behind the lidar's field of view
    assert batch[:, 0].tolist() == [CLEARANCE_RANGE] * 3
    assert batch[:, 7].tolist() == [CLEARANCE_RANGE] * 3
    assert np.all(batch[:, 1:7] < CLEARANCE_RANGE)


@pytest.mark.parametrize("bad", [-1, 1, 3, 65, 2.5, True, "16"])
def test_the_sector_count_is_checked(bad: Any) -> None:
    with pytest.raises(ConfigError, match="clearance_sectors"):
        check_sectors(bad)
    with pytest.raises(ConfigError, match="clearance_sectors"):
        nav_core.make_vector_env(1, map="empty_room", clearance_sectors=bad)


def test_the_env_observes_the_clearances_of_its_scan_and_their_minimum_is_the_footprint_gap() -> (
    None
):
    env = nav_core.make_vector_env(2, seed=3, n_pedestrians=4, clearance_sectors=16)
    assert env.single_observation_space["clearance"].shape == (16,)
    obs, info = env.reset(seed=3)
    for _ in range(30):
        obs, _, _, _, info = env.step(np.tile([0.8, 0.3], (2, 1)).astype(np.float32))
        assert obs["clearance"].shape == (2, 16)
        for i in range(2):
            scene = env.scene(i)
            amin, inc, _ = scene["scan_angles"]
            want = sector_clearance(scene["scan"], amin, inc, env.robot_radius, 16)
            np.testing.assert_array_equal(obs["clearance"][i], want)
            # the nearest return over all sectors is the task's (exact) footprint distance, as
            # far as 0.5 degree beams see it: never nearer, at most a centimetre farther
            gap = min(max(float(info["min_obstacle_distance"][i]), 0.0), CLEARANCE_RANGE)
            nearest = float(obs["clearance"][i].min())
            assert gap - 1e-4 <= nearest <= gap + 0.01
    plain, _ = nav_core.make_vector_env(1, seed=3).reset(seed=3)
    assert "clearance" not in plain


def test_a_run_with_clearances_exports_a_policy_that_evaluate_and_the_robot_feed(
    tmp_path: Path,
) -> None:
    from nav_core import controllers
    from nav_core.policy import load_policy
    from nav_core.supervisor import Supervisor
    from nav_core_robot import convert
    from nav_core_robot.controller import ControllerConfig, NavigationController
    from nav_core_trainer.learning.train import train

    seen: list[dict[str, Any]] = []

    def factory(num_envs: int, **kw: Any) -> Any:
        seen.append(kw)
        return nav_core.make_vector_env(num_envs, **kw)

    # both extra inputs, people rows and clearances: their order matters
    cfg = tiny_run(
        tmp_path / "runs", clearance_sectors=12, people_source="ground_truth", people_k=2
    )
    result = train(cfg, env_factory=factory)
    assert all(kw["clearance_sectors"] == 12 for kw in seen)
    meta = json.loads((result.export / "policy.json").read_text())
    assert meta["observation"]["clearance"]["shape"] == [12]

    policy = load_policy(result.export)
    assert policy.clearance_sectors == 12
    assert policy.keys[-2:] == ("people", "clearance")
    obs = {
        "costmap": np.zeros((60, 60), np.uint8),
        "velocity": np.zeros(2, np.float32),
        "waypoint": np.array([2.0, 0.0], np.float32),
        "people": np.zeros((2, 5), np.float32),
    }
    with pytest.raises(ValueError, match="clearance"):
        policy(obs)
    # the clearances reach the actor: a wall at 2 cm and open space give different actions
    near = policy({**obs, "clearance": np.zeros(12, np.float32)})
    far = policy({**obs, "clearance": np.full(12, CLEARANCE_RANGE, np.float32)})
    assert not np.allclose(near, far)

    spec = controllers.parse(str(result.export))
    kwargs = controllers.env_people(spec)
    assert kwargs["clearance_sectors"] == 12
    assert kwargs["people_k"] == 2

    # on the robot, the same function of the received scan
    fed: list[dict[str, np.ndarray]] = []

    class Recording:
        people_k = policy.people_k
        clearance_sectors = policy.clearance_sectors

        def __call__(self, o: dict[str, np.ndarray]) -> np.ndarray:
            fed.append(o)
            return policy(o)

    ranges = np.full(N, np.inf, np.float32)
    ranges[N // 2] = 0.5  # a return straight ahead
    scan = convert.scan_to_numpy(convert.scan_from_numpy(ranges, ANGLE_MIN, ANGLE_INC, 10.0))
    ctrl = NavigationController(ControllerConfig(), Recording(), Supervisor())
    ctrl.set_path(np.stack([np.linspace(0.0, 6.0, 61), np.zeros(61)], axis=1))
    ctrl.step(scan, (0.0, 0.0, 0.0), (0.0, 0.0))
    radius = ControllerConfig().robot_radius
    want = sector_clearance(ranges, ANGLE_MIN, ANGLE_INC, radius, 12)
    np.testing.assert_array_equal(fed[-1]["clearance"], want)
    assert fed[-1]["clearance"][6] == pytest.approx(0.5 - radius)


def test_the_clearance_table_bins_each_step_by_its_footprint_distance(tmp_path: Path) -> None:
    tool = _tool("clearance_by_distance")
    # three steps at 1 cm (DWA turns in place twice, the actor never) and one at 5 cm
    np.savez(
        tmp_path / "e.npz",
        min_obstacle_distance=np.array([0.01, 0.01, 0.01, 0.05]),
        expert_action=np.array([[0.0, 0.5], [-0.15, 0.0], [0.3, 0.0], [0.4, 0.0]]),
        action=np.array([[0.2, 0.0], [0.2, 0.0], [0.2, 0.0], [0.1, 0.0]]),
    )
    rows = tool.table([str(tmp_path / "e.npz")]).splitlines()
    assert rows[0] == "1 episodes, 4 steps"
    assert rows[4] == "| 0.00–0.02 | 3 | 66.7 | +0.05 | 0.0 | +0.20 |"
    assert rows[5] == "| 0.04–0.06 | 1 | 0.0 | +0.40 | 0.0 | +0.10 |"
    assert len(rows) == 6  # empty bins are left out


def test_the_critic_survey_reads_a_run_and_ranks_the_actions_it_compares(tmp_path: Path) -> None:
    from nav_core_trainer.learning.train import train

    tool = _tool("critic_at_walls")
    cfg = tiny_run(tmp_path / "runs", n_pedestrians=2, clearance_sectors=8)
    run = train(cfg, env_factory=None).export.parent
    # every step counts as near a wall: the survey compares the three actions at each one
    s = tool.survey(run, steps=5, within=100.0, seed=0, num_envs=2)
    assert s["near_steps"] == 10
    assert 0 <= s["disagree_steps"] <= 10
    if s["disagree_steps"]:
        assert 0.0 <= s["critic_prefers_actor_pct"] <= 100.0
    assert np.isfinite(s["q_spread"])
