"""Scenarios for the safety layer: livelocks found in the past and the behaviours that end them.

* the traced door-jamb state (route room_14 -> room_10, train seed 0): supervised DWA used to
  cycle "pure pursuit forward to d < 0.3 m, back off one step" beside the jamb; it must pass;
* a door too narrow for the safe action's old 0.35 m margin (route room_01 -> room_06, test
  split): supervised DWA used to stop in it, the safe action turning in place left and right
  forever; escalated, the safe action squeezes through (``escalation.squeeze_clearance``);
* the same door entered from the corridor (room_06 -> room_01): the escalation's detour led back
  behind the robot and the robot spun in place until the timeout; such a detour now defers to
  the squeeze along the path;
* a corridor blocked by a standing pedestrian: the safe layer (``nav_core.SafetyController``, the
  same controller the env's tasks and the robot node run) escalates to a detour instead of
  waiting in front of the person forever;
* hysteresis hands control back to the policy;
* the two distance references (footprint, robot centre) differ by the robot radius.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import nav_core
from nav_core import SafetyController, Supervisor, SupervisorParams, World
from nav_core.env import HospitalNavEnv
from nav_core.supervisor import Mode

DOOR_JAMB_START = (32.33, 14.65, -3.0)  # [m, m, rad] where the old supervisor livelocked
NARROW_DOOR_START = (4.62, 7.11, 1.6)  # in the door of room_01, 0.31 m from both jambs
# At the corridor end of the same 1.1 m wide, 1 m deep door, facing into it.
NARROW_DOOR_ENTRY = (4.66, 8.55, -1.66)


def _run_supervised_dwa(env: HospitalNavEnv, obs, info, sup: Supervisor, steps: int):
    """DWA under the supervisor until the episode ends; returns (success, steps, modes)."""
    modes = []
    for _ in range(steps):
        expert = np.asarray(info["expert_action"])
        horizon = sup.params.command_horizon
        action, mode = sup.decide(
            expert,
            np.asarray(info["safe_action"]),
            np.asarray(info["backoff_action"]),
            float(info["scan_clearance"]),
            float(obs["velocity"][0]),
            command_clearance=env.command_clearance(expert, horizon) if horizon > 0 else None,
            escalated=bool(info["safe_escalated"]),
        )
        modes.append(int(mode))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return bool(terminated), len(modes), np.bincount(modes, minlength=3)
    return False, len(modes), np.bincount(modes, minlength=3)


# The paper's rule and the action-aware one (SAFE only where the command closes in).
BOTH_RULES = pytest.mark.parametrize(
    "params",
    [SupervisorParams(), SupervisorParams(command_horizon=0.3)],
    ids=["paper-rule", "action-aware"],
)


@BOTH_RULES
def test_the_door_jamb_livelock_is_gone(params: SupervisorParams) -> None:
    env = HospitalNavEnv(split="train", n_pedestrians=12)
    obs, info = env.reset(
        seed=0, options={"route": ("room_14", "room_10"), "start_pose": DOOR_JAMB_START}
    )
    assert env.route == ("room_14", "room_10")
    success, steps, modes = _run_supervised_dwa(env, obs, info, Supervisor(params), 400)
    # Through the door and on to the goal, backing off only now and then.
    assert success, f"no goal in {steps} steps; modes (policy, safe, back-off) = {modes}"
    assert modes[Mode.BACKOFF] < 0.2 * steps, modes


@BOTH_RULES
def test_the_whole_door_jamb_episode_reaches_its_goal(params: SupervisorParams) -> None:
    env = HospitalNavEnv(split="train", n_pedestrians=12)
    obs, info = env.reset(seed=0)
    assert env.route == ("room_14", "room_10")  # the traced episode
    success, steps, modes = _run_supervised_dwa(env, obs, info, Supervisor(params), 400)
    assert success, f"no goal in {steps} steps; modes = {modes}"


@pytest.mark.parametrize(
    ("route", "start"),
    [
        # Traced on the held-out routes (test seed 0, world 1, episode 3): from step 160 to the
        # timeout the robot stood here in SAFE (clearance 0.31 m < r(0) = 0.32 m), every
        # forward arc came closer to a jamb than now, so the safe action only turned in place.
        pytest.param(("room_01", "room_06"), NARROW_DOOR_START, id="squeezed-through"),
        # Traced on the held-out routes (test seed 0, world 6, episode 0): the costmap's
        # inflation closes this door, so the escalation's detour began behind the robot;
        # turning toward it every step spun the robot in place from step 284 to the timeout.
        pytest.param(("room_06", "room_01"), NARROW_DOOR_ENTRY, id="no-backward-detour"),
    ],
)
@BOTH_RULES
def test_a_door_narrower_than_the_safe_margin_is_passed(
    route: tuple[str, str], start: tuple[float, float, float], params: SupervisorParams
) -> None:
    env = HospitalNavEnv(split="test", n_pedestrians=0)
    obs, info = env.reset(seed=0, options={"route": route, "start_pose": start})
    success, steps, modes = _run_supervised_dwa(env, obs, info, Supervisor(params), 400)
    assert success, f"no goal in {steps} steps; modes (policy, safe, back-off) = {modes}"


def test_the_squeeze_clearance_is_checked() -> None:
    SafetyController({"escalation.squeeze_clearance": 0.2})  # a known key, in range
    with pytest.raises(nav_core.ConfigError, match=r"squeeze_clearance. = 2 but it must be in"):
        SafetyController({"escalation.squeeze_clearance": 2.0})


def _to_robot(points: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    d = points - np.array([x, y])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], 1).astype(np.float32)


def test_a_standing_pedestrian_in_a_corridor_does_not_stop_the_safe_layer() -> None:
    # A 3 m wide corridor, a person standing on the path half-way; the robot runs on the safe
    # layer alone (the policy is the safe action itself), as the robot node would.
    corridor = nav_core.empty_room(12.0, 3.0)
    world = World(corridor, n_pedestrians=1, seed=0)
    start, goal = (0.8, 1.7, 0.0), (11.6, 1.7)
    person = (6.2, 1.7)
    world.reset(start, goal)
    world.set_pedestrian(0, person, (0.0, 0.0), goal=person, desired_speed=0.0)
    path = world.plan(start[:2], goal)
    safety, sup = SafetyController(), Supervisor()
    angle_min, angle_increment, _ = world.scan_angles()
    positions, escalated = [], 0
    for _ in range(600):  # 60 s
        pose = world.robot_pose()
        positions.append(pose[:2])
        near = int(np.argmin(np.hypot(*(path - np.array(pose[:2])).T)))
        safe, backoff, esc = safety.update(
            pose[:2],
            _to_robot(path[near:], pose),
            world.costmap(),
            world.scan(),
            angle_min,
            angle_increment,
        )
        escalated += esc
        action, _ = sup.decide(
            np.asarray(safe),
            np.asarray(safe),
            np.asarray(backoff),
            world.min_obstacle_distance(),
            world.robot_velocity()[0],
        )
        world.step(*action)
        assert not world.contact_wall
        assert not world.contact_person
        if math.dist(pose[:2], goal) < 0.5:
            break
    xy = np.asarray(positions)
    assert np.allclose(world.pedestrians()[0, :2], person, atol=0.05), "the person moved"
    assert math.dist(xy[-1], goal) < 0.5, f"stopped at {xy[-1]} (person at {person})"
    assert escalated > 0, "passed without escalating: the person did not block the path"
    # Never longer than the escalation window (3 s) plus 1.5 s without 0.2 m of movement.
    window = 45
    moved = np.hypot(*(xy[window:] - xy[:-window]).T)
    assert moved.min() >= 0.2, f"stalled near {xy[int(np.argmin(moved))]}"


def test_hysteresis_hands_control_back_to_the_policy() -> None:
    env = HospitalNavEnv(split="train", n_pedestrians=0)
    obs, info = env.reset(seed=3)
    sup = Supervisor(SupervisorParams(hysteresis=0.2))
    handbacks = latched = 0
    for _ in range(400):
        d = float(info["scan_clearance"])
        radius = sup.radius(float(obs["velocity"][0]))
        previous = sup.modes[0]
        action, mode = sup.decide(
            np.asarray(info["expert_action"]),
            np.asarray(info["safe_action"]),
            np.asarray(info["backoff_action"]),
            d,
            float(obs["velocity"][0]),
        )
        if previous != Mode.POLICY and mode == Mode.SAFE and radius <= d:
            latched += 1  # beyond the radius but within the hysteresis band: still safe
        if previous != Mode.POLICY and mode == Mode.POLICY:
            handbacks += 1
            assert d > radius + 0.2
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert latched > 0, "never latched beyond the radius"
    assert handbacks > 0, "never handed control back"


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.0])
def test_centre_and_footprint_distances_differ_by_the_robot_radius(heading: float) -> None:
    room = nav_core.empty_room(6.0, 4.0)
    env = HospitalNavEnv(map=room, split="all", n_pedestrians=0)
    radius = nav_core.default_config()["robot.radius"]
    rng = np.random.default_rng(1)
    for _ in range(5):
        x, y = rng.uniform(0.7, 5.7), rng.uniform(0.7, 3.7)
        _, info = env.reset(seed=0, options={"start_pose": (x, y, heading)})
        footprint = float(info["min_obstacle_distance"])
        centre = float(info["min_obstacle_distance_centre"])  # the lidar's nearest return
        walls = min(x - 0.2, 6.2 - x, y - 0.2, 4.2 - y)  # analytic centre distance
        assert centre == pytest.approx(footprint + radius, abs=2e-3)
        assert centre == pytest.approx(walls, abs=2e-3)


def test_the_reward_can_measure_from_the_centre() -> None:
    # Centre 0.6 m from the west wall: footprint 0.35 m (< 0.5 m: r_collision), centre 0.6 m
    # (>= 0.5 m: none).
    room = nav_core.empty_room(6.0, 4.0)
    pose = (0.8, 2.2, math.pi / 2)
    r_collision = {}
    for reference in ("footprint", "centre"):
        env = HospitalNavEnv(
            map=room, split="all", n_pedestrians=0, task={"distance_reference": reference}
        )
        env.reset(seed=0, options={"start_pose": pose})
        _, _, _, _, info = env.step(np.zeros(2, np.float32))
        r_collision[reference] = float(info["r_collision"])
    assert r_collision["footprint"] == pytest.approx(-1.0)
    assert r_collision["centre"] == 0.0


def test_bad_scenario_inputs_are_clear_errors() -> None:
    with pytest.raises(nav_core.ConfigError, match="distance_reference"):
        HospitalNavEnv(n_pedestrians=0, task={"distance_reference": "lidar"})
    env = HospitalNavEnv(n_pedestrians=0)
    with pytest.raises(nav_core.ConfigError, match="start_pose"):
        env.reset(seed=0, options={"start_pose": (1.0, 2.0)})
    with pytest.raises(nav_core.ConfigError, match="start_pose"):
        env.reset(seed=0, options={"start_pose": (-50.0, 2.0, 0.0)})
    with pytest.raises(nav_core.ConfigError, match="stuck_distance"):
        SafetyController({"escalation.stuck_distance": -1.0})
    with pytest.raises(nav_core.ConfigError, match="unknown safety field"):
        SafetyController({"dwa.v_max": 1.0})
    SafetyController({"safety.clearance": 0.35})  # the keep-clear margin, as the env's task
    with pytest.raises(nav_core.ConfigError, match="clearance"):
        SafetyController({"safety.clearance": 6.0})
