"""The actor's stopping-distance speed limit (``nav_core_trainer.learning.speed_limit``).

Its last layer keeps the linear speed to one the robot can brake from before the nearest
return on its straight path, from the clearance sectors: the geometry, the braking rule, the
actor, the trainer's noisy actions, the exported policy and a robot driven at a wall.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nav_core
from nav_core.clearance import sector_clearance
from nav_core.errors import ConfigError
from tiny_runs import tiny_run

torch = pytest.importorskip("torch")

from nav_core_trainer.learning.speed_limit import (  # noqa: E402
    SpeedLimitSettings,
    StoppingSpeedLimit,
)

N = 720
ANGLE_MIN = -math.pi
ANGLE_INC = 2 * math.pi / N
RADIUS = 0.25
SECTORS = 64
LIMIT = SpeedLimitSettings(radius=RADIUS, accel=2.5, period=0.1, margin=0.03, turn=0.1)


def _wall(side: str, gap: float) -> np.ndarray:
    """A scan of one straight wall ``gap`` [m] from the footprint: ahead, behind or left."""
    bearings = ANGLE_MIN + ANGLE_INC * np.arange(N)
    toward = {"ahead": np.cos(bearings), "behind": -np.cos(bearings), "left": np.sin(bearings)}
    facing = toward[side]
    ranges = np.full(N, np.inf, np.float32)
    hit = facing > 1e-6
    ranges[hit] = (RADIUS + gap) / facing[hit]
    ranges[ranges > 10.0] = np.inf
    return ranges


def _clearance(ranges: np.ndarray) -> Any:
    c = sector_clearance(ranges[None], ANGLE_MIN, ANGLE_INC, RADIUS, SECTORS)
    return torch.as_tensor(c)


@pytest.mark.parametrize("gap", [0.0, 0.03, 0.1, 0.4])
def test_the_free_travel_toward_a_wall_is_its_distance_less_the_margin(gap: float) -> None:
    limit = StoppingSpeedLimit(SECTORS, LIMIT)
    want = max(gap - LIMIT.margin, 0.0)
    ahead, behind = limit.free_travel(_clearance(_wall("ahead", gap)))[0].tolist()
    assert ahead == pytest.approx(want, abs=2e-3)
    # nothing behind within the clearances' 1 m range
    assert behind == pytest.approx(1.0 - LIMIT.margin, abs=1e-4)
    ahead, behind = limit.free_travel(_clearance(_wall("behind", gap)))[0].tolist()
    assert behind == pytest.approx(want, abs=2e-3)


def test_a_wall_alongside_limits_the_speed_only_when_it_is_close() -> None:
    limit = StoppingSpeedLimit(SECTORS, LIMIT)
    caps = [
        float(limit.admissible(limit.free_travel(_clearance(_wall("left", gap))))[0, 0])
        for gap in (0.0, 0.02, 0.05, 0.1, 0.3)
    ]
    assert caps[:2] == [0.0, 0.0]  # within the margin: turn away first
    assert 0.0 < caps[2] < caps[3] < 1.5 < caps[4]  # along a wall at 30 cm: no limit


@settings(max_examples=60, deadline=None)
@given(free=st.floats(0.0, 2.0), margin=st.floats(0.0, 0.1))
def test_the_limit_is_the_largest_speed_that_stops_within_the_free_travel(
    free: float, margin: float
) -> None:
    s = SpeedLimitSettings(radius=RADIUS, accel=2.5, period=0.1, margin=margin)
    v = float(StoppingSpeedLimit(SECTORS, s).admissible(torch.tensor([free])))
    assert v >= 0.0
    assert v * s.period + v * v / (2 * s.accel) == pytest.approx(free, abs=1e-5)


def test_bad_settings_and_too_few_sectors_are_refused() -> None:
    with pytest.raises(ValueError, match="sectors"):
        StoppingSpeedLimit(8, LIMIT)
    with pytest.raises(ValueError, match="accel"):
        StoppingSpeedLimit(SECTORS, SpeedLimitSettings(radius=0.25, accel=0.0, period=0.1))
    with pytest.raises(ValueError, match="margin"):
        StoppingSpeedLimit(
            SECTORS, SpeedLimitSettings(radius=0.25, accel=1.0, period=0.1, margin=-1.0)
        )


def _actor(speed_limit: dict[str, float] | None, v: float = 1.0, w: float = 0.3) -> Any:
    """A fast actor whose output is a constant ``tanh`` pair (v, w) before any limit."""
    from nav_core_trainer.learning.networks import FastActor

    torch.manual_seed(0)
    actor = FastActor(
        nav_core.env.ACTION_LOW, nav_core.env.ACTION_HIGH, channels=(4, 8), hidden=(16, 16),
        clearance_sectors=SECTORS, speed_limit=speed_limit,
    )  # fmt: skip
    last = actor.head[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.atanh(torch.tensor([v, w])))
    return actor.eval()


def _obs(clearance: Any, n: int = 1) -> tuple[Any, ...]:
    return (
        torch.zeros(n, 60, 60, dtype=torch.uint8),
        torch.zeros(n, 2),
        torch.tensor([[2.0, 0.0]] * n),
        clearance.expand(n, -1),
    )


@torch.no_grad()
def test_the_actor_limits_its_linear_speed_and_keeps_its_turn() -> None:
    free = _actor(None, v=0.95)
    limited = _actor(vars(LIMIT), v=0.95)
    for gap in (0.0, 0.05, 0.2):
        obs = _obs(_clearance(_wall("ahead", gap)))
        a, b = free(*obs)[0], limited(*obs)[0]
        cap = float(limited.speed_limit.admissible(torch.tensor([gap - LIMIT.margin])))
        assert float(b[0]) == pytest.approx(min(cap, float(a[0])), abs=0.02)
        assert float(b[1]) == pytest.approx(float(a[1]), abs=1e-5)
    open_space = _obs(torch.full((1, SECTORS), 1.0))
    torch.testing.assert_close(free(*open_space), limited(*open_space))
    # backing toward a wall behind is limited the same way
    back = _actor(vars(LIMIT), v=-0.99)
    v = float(back(*_obs(_clearance(_wall("behind", 0.0))))[0, 0])
    assert v == pytest.approx(0.0, abs=1e-6)


def test_the_limit_passes_the_gradient_to_the_actors_own_speed() -> None:
    # held at a wall, the actor must still learn DWA's back-off from the regulariser
    limit = StoppingSpeedLimit(SECTORS, LIMIT)
    v = torch.tensor([0.8, 0.8], requires_grad=True)
    clearance = torch.cat([_clearance(_wall("ahead", 0.0)), torch.full((1, SECTORS), 1.0)])
    out = limit(v, clearance)
    assert out.detach().tolist() == pytest.approx([0.0, 0.8])
    loss = (out - torch.tensor([-0.15, 0.8])).pow(2).sum()
    loss.backward()
    assert v.grad is not None
    assert float(v.grad[0]) == pytest.approx(2 * 0.15)  # toward backing off
    assert float(v.grad[1]) == pytest.approx(0.0)


def test_the_trainers_noisy_actions_obey_the_limit(tmp_path: Path) -> None:
    from nav_core_trainer.learning.agent import AgentConfig, E2TD3Agent

    config = AgentConfig(
        action_low=nav_core.env.ACTION_LOW, action_high=nav_core.env.ACTION_HIGH,
        net_channels=(4, 8), net_hidden=(16, 16), device="cpu",
        clearance_sectors=SECTORS, speed_limit=vars(LIMIT), policy_noise=0.5,
    )  # fmt: skip
    agent = E2TD3Agent(config)
    wall = _clearance(_wall("ahead", 0.01)).numpy().repeat(64, axis=0)
    obs = {
        "costmap": np.zeros((64, 60, 60), np.uint8),
        "velocity": np.zeros((64, 2), np.float32),
        "waypoint": np.tile([2.0, 0.0], (64, 1)).astype(np.float32),
        "clearance": wall,
    }
    action = agent.act(obs, noise_std=1.0)  # noise large enough to say "drive" often
    assert np.all(action[:, 0] <= 1e-6)
    assert np.ptp(action[:, 1]) > 0.5  # the turn is left to the noise
    o, _ = agent._obs_to_torch(obs)
    target = agent.smoothed_target_action(o)
    v = agent.low[0] + (target[:, 0] + 1.0) * 0.5 * (agent.high[0] - agent.low[0])
    assert bool(torch.all(v <= 1e-5))


def _drive_at_walls(actor: Any, steps: int = 120) -> int:
    """Steps with wall contact while ``actor`` drives 4 robots at full speed, no turn."""
    env = nav_core.make_vector_env(
        4, map="empty_room", n_pedestrians=0, seed=1, clearance_sectors=SECTORS
    )
    obs, _ = env.reset(seed=1)
    contacts = 0
    for _ in range(steps):
        with torch.no_grad():
            a = actor(
                torch.as_tensor(obs["costmap"]), torch.as_tensor(obs["velocity"]),
                torch.as_tensor(obs["waypoint"]), torch.as_tensor(obs["clearance"]),
            ).numpy()  # fmt: skip
        obs, _, _, _, info = env.step(a.astype(np.float32))
        contacts += int(np.sum(info["contact_wall"]))
    env.close()
    return contacts


def test_a_robot_driven_straight_at_the_walls_stops_short_of_them() -> None:
    assert _drive_at_walls(_actor(None, v=0.99, w=0.0)) > 0  # the test can fail
    assert _drive_at_walls(_actor(vars(LIMIT), v=0.99, w=0.0)) == 0
    # driving in circles too (the turn moves the walls onto the path while braking)
    assert _drive_at_walls(_actor(None, v=0.99, w=0.2)) > 0
    assert _drive_at_walls(_actor(vars(LIMIT), v=0.99, w=0.2)) == 0


def test_a_run_with_the_limit_exports_a_policy_that_carries_it(tmp_path: Path) -> None:
    from nav_core.policy import load_policy
    from nav_core_trainer.learning.train import train

    cfg = tiny_run(tmp_path / "runs", clearance_sectors=SECTORS, speed_limit_margin=0.03)
    result = train(cfg)
    meta = json.loads((result.export / "policy.json").read_text())
    limit = meta["action"]["speed_limit"]
    assert limit["margin_m"] == 0.03
    assert limit["accel_mps2"] == nav_core.default_config()["robot.acc_v"]
    policy = load_policy(result.export)
    obs = {
        "costmap": np.zeros((60, 60), np.uint8),
        "velocity": np.zeros(2, np.float32),
        "waypoint": np.array([2.0, 0.0], np.float32),
    }
    touching = sector_clearance(_wall("ahead", 0.0), ANGLE_MIN, ANGLE_INC, RADIUS, SECTORS)
    behind = sector_clearance(_wall("behind", 0.0), ANGLE_MIN, ANGLE_INC, RADIUS, SECTORS)
    boxed = np.minimum(touching, behind)
    assert float(policy({**obs, "clearance": boxed})[0]) == pytest.approx(0.0, abs=1e-6)
    saved = json.loads((result.run_dir / "config.json").read_text())
    assert saved["speed_limit_margin"] == 0.03


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (dict(speed_limit_margin=0.02), "clearance_sectors >= 16"),
        (dict(speed_limit_margin=0.02, clearance_sectors=8), "clearance_sectors >= 16"),
        (dict(speed_limit_margin=-0.1, clearance_sectors=32), "speed_limit_margin must be"),
    ],
)
def test_a_limit_without_enough_clearance_sectors_is_refused(
    tmp_path: Path, overrides: dict[str, Any], match: str
) -> None:
    from nav_core_trainer.learning.config import validate

    with pytest.raises(ConfigError, match=match):
        validate(tiny_run(tmp_path, **overrides))
