"""The gymnasium environments: API conformance, reward terms, episodes, batching, errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import nav_core
from nav_core.env import ACTION_HIGH, ACTION_LOW, route_split
from nav_core.errors import ConfigError

# The env checker warns about our physical-unit action box and the unbounded waypoint; those
# are deliberate (documented in nav_core.env), so only those two warnings are allowed here.
CHECKER_WARNINGS = [
    "ignore:.*we recommend using a symmetric and normalized space.*:UserWarning",
    "ignore:.*Box observation space (minimum|maximum) value is.*infinity.*:UserWarning",
]


@pytest.fixture(scope="module")
def room() -> nav_core.GridMap:
    return nav_core.empty_room(8.0, 6.0)


@pytest.mark.filterwarnings(*CHECKER_WARNINGS)
@pytest.mark.parametrize("reward", ["sparse", "dense"])
def test_env_checker_passes(reward: str) -> None:
    env = gym.make("nav_core/HospitalNav-v0", reward=reward, n_pedestrians=4)
    check_env(env.unwrapped, skip_render_check=True)


def test_observation_matches_the_space_and_is_not_blank_after_reset() -> None:
    env = nav_core.HospitalNavEnv(n_pedestrians=3)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert obs["costmap"].dtype == np.uint8
    assert obs["costmap"].shape == (60, 60)
    assert obs["costmap"].max() > 0, "the first observation must show the surroundings"
    assert np.linalg.norm(obs["waypoint"]) > 0.1
    for key in ("expert_action", "safe_action", "backoff_action"):
        assert info[key].shape == (2,)
        assert np.all(info[key] >= ACTION_LOW - 1e-6)
        assert np.all(info[key] <= ACTION_HIGH + 1e-6)
    assert info["min_obstacle_distance"] >= 0.0


@pytest.mark.parametrize("reward", ["sparse", "dense"])
def test_every_reward_term_as_specified(reward: str) -> None:
    env = nav_core.HospitalNavEnv(reward=reward, n_pedestrians=6)
    _obs, info = env.reset(seed=11)
    rng = np.random.default_rng(0)
    seen_collision = seen_bonus = False
    for t in range(300):
        # DWA with noise: reaches waypoints and also comes close to walls.
        action = info["expert_action"] + rng.normal(0.0, [0.2, 0.6])
        obs, r, terminated, truncated, info = env.step(action)
        v = abs(float(obs["velocity"][0]))
        near = info["min_obstacle_distance"] < 0.5
        assert info["r_collision"] == pytest.approx(-(v + 1.0) if near else 0.0, abs=1e-5), t
        assert info["critical"] == (info["min_obstacle_distance"] < 0.3)
        # the lidar's clearance (the supervisor's input) never sees closer than the truth
        assert info["scan_clearance"] >= info["min_obstacle_distance"] - 1e-5, t
        shaping = info["progress"] if reward == "dense" else 10.0 * info["waypoint_reached"]
        assert r == pytest.approx(-0.5 + info["r_collision"] + shaping, abs=1e-4), t
        seen_collision |= near
        seen_bonus |= info["waypoint_reached"]
        if terminated or truncated:
            _obs, info = env.reset()
    assert seen_collision, "the run must come within 0.5 m of an obstacle"
    assert seen_bonus, "the run must reach a waypoint"


def _drive_into_a_wall(room: nav_core.GridMap, penalty: float) -> tuple[np.ndarray, np.ndarray]:
    """Rewards and wall-contact flags of 120 steps at full speed straight ahead."""
    env = nav_core.HospitalNavEnv(map=room, n_pedestrians=0,
                                  task={"task.wall_contact_penalty": penalty})  # fmt: skip
    env.reset(seed=4)
    rewards, contact = [], []
    for _ in range(120):
        _obs, r, terminated, truncated, info = env.step(np.array([ACTION_HIGH[0], 0.0]))
        rewards.append(r)
        contact.append(bool(info["contact_wall"]))
        if terminated or truncated:
            break
    return np.asarray(rewards), np.asarray(contact)


def test_the_wall_contact_penalty_is_paid_in_each_step_touching_a_wall(
    room: nav_core.GridMap,
) -> None:
    assert nav_core.default_task_config()["task.wall_contact_penalty"] == 0.0
    plain, contact = _drive_into_a_wall(room, 0.0)
    penalised, contact_too = _drive_into_a_wall(room, -10.0)
    np.testing.assert_array_equal(contact, contact_too)  # the same drive: a reward term only
    assert contact.sum() >= 5, "the drive must press against a wall"
    np.testing.assert_allclose(penalised - plain, np.where(contact, -10.0, 0.0), atol=1e-5)
    with pytest.raises(ConfigError, match=r"task\.wall_contact_penalty"):
        nav_core.HospitalNavEnv(map=room, task={"task.wall_contact_penalty": 1.0})


def test_progress_is_signed_distance_gained_toward_the_waypoint(room: nav_core.GridMap) -> None:
    env = nav_core.HospitalNavEnv(reward="dense", map=room, n_pedestrians=0)
    obs, info = env.reset(seed=0)
    for _ in range(30):  # face the waypoint first
        obs, _r, _te, _tr, info = env.step(info["expert_action"])
    wp = obs["waypoint"].copy()
    bearing = np.arctan2(wp[1], wp[0])
    forward = np.array([1.0, 0.0], np.float32) if abs(bearing) < 1.0 else np.array([0.0, 0.0])
    _obs, _r, _te, _tr, info_fwd = env.step(forward)
    assert info_fwd["progress"] >= -1e-3
    # Reversing away from a waypoint ahead loses distance: progress is negative, not |.|.
    for _ in range(5):
        obs, _r, _te, _tr, info = env.step(np.array([-0.5, 0.0], np.float32))
    if obs["waypoint"][0] > 0.5 and not info["waypoint_reached"]:
        assert info["progress"] < 0


def test_truncation_is_not_termination_and_pays_nothing_extra() -> None:
    env = nav_core.HospitalNavEnv(reward="sparse", n_pedestrians=0, task={"task.max_steps": 5})
    _obs, info = env.reset(seed=1)
    for t in range(5):
        _obs, r, terminated, truncated, info = env.step(np.zeros(2, np.float32))
        assert not terminated
        assert truncated == (t == 4)
        assert r == pytest.approx(-0.5 + info["r_collision"], abs=1e-5)
    with pytest.raises(ConfigError, match="reset"):
        env.step(np.zeros(2, np.float32))


def test_reaching_the_goal_terminates_with_success(room: nav_core.GridMap) -> None:
    env = nav_core.HospitalNavEnv(map=room, n_pedestrians=0)
    _obs, info = env.reset(seed=2)
    for _ in range(400):
        _obs, _r, terminated, truncated, info = env.step(info["expert_action"])
        if terminated or truncated:
            break
    assert terminated
    assert not truncated
    assert info["is_success"]


@pytest.mark.parametrize(
    "action",
    [np.array([np.nan, 0.0]), np.array([0.0, np.inf]), np.zeros(3), np.zeros((1, 2)), "fast"],
)
def test_bad_actions_raise(action: object) -> None:
    env = nav_core.HospitalNavEnv(n_pedestrians=0)
    env.reset(seed=0)
    with pytest.raises((ConfigError, ValueError)):
        env.step(action)


def test_out_of_bounds_actions_are_clipped(room: nav_core.GridMap) -> None:
    a = nav_core.HospitalNavEnv(map=room, n_pedestrians=0)
    b = nav_core.HospitalNavEnv(map=room, n_pedestrians=0)
    a.reset(seed=5)
    b.reset(seed=5)
    for _ in range(10):
        oa, *_ = a.step(np.array([9.0, -9.0], np.float32))
        ob, *_ = b.step(ACTION_HIGH * np.array([1.0, -1.0], np.float32))
        np.testing.assert_array_equal(oa["costmap"], ob["costmap"])
        np.testing.assert_array_equal(oa["velocity"], ob["velocity"])


def test_batched_env_equals_single_envs() -> None:
    n, seed = 3, 40
    vec = nav_core.make_vector_env(n, n_pedestrians=4, task={"task.max_steps": 60})
    vobs, vinfo = vec.reset(seed=seed)
    singles = [
        nav_core.HospitalNavEnv(n_pedestrians=4, task={"task.max_steps": 60}) for _ in range(n)
    ]
    for i, e in enumerate(singles):
        e.reset(seed=seed + i)
    rng = np.random.default_rng(1)
    ended = 0
    for _t in range(150):
        actions = vinfo["expert_action"] + rng.normal(0, 0.1, (n, 2)).astype(np.float32)
        vobs, vrew, vterm, vtrunc, vinfo = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(actions[i])
            assert (r, te, tr) == (vrew[i], vterm[i], vtrunc[i])
            if te or tr:
                ended += 1
                np.testing.assert_array_equal(vinfo["final_obs"]["costmap"][i], o["costmap"])
                o, info = env.reset()
            for k in ("costmap", "velocity", "waypoint"):
                np.testing.assert_array_equal(vobs[k][i], o[k])
            np.testing.assert_array_equal(vinfo["expert_action"][i], info["expert_action"])
    assert ended >= n, "autoreset must have been exercised"


def test_same_seed_same_episode() -> None:
    runs = []
    for _ in range(2):
        env = nav_core.HospitalNavEnv(n_pedestrians=8)
        obs, info = env.reset(seed=9)
        trace = [obs["costmap"].copy()]
        for _ in range(50):
            obs, _r, _te, _tr, info = env.step(info["expert_action"])
            trace.append(obs["costmap"].copy())
        runs.append(np.stack(trace))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_routes_split_train_from_test() -> None:
    m = nav_core.hospital_map()
    train, test = set(route_split(m, "train")), set(route_split(m, "test"))
    assert train
    assert test
    assert not train & test
    # Both directions of a held-out pair are held out.
    assert all((b, a) in test for a, b in test)
    env = nav_core.HospitalNavEnv(split="test", n_pedestrians=0)
    for s in range(5):
        env.reset(seed=s)
        assert env.route in test


def test_render_and_gif(tmp_path) -> None:
    env = nav_core.HospitalNavEnv(n_pedestrians=4, render_mode="rgb_array")
    _obs, info = env.reset(seed=0)
    frames = [env.render()]
    for _ in range(3):
        _obs, *_rest, info = env.step(info["expert_action"])
        frames.append(env.render())
    f = frames[-1]
    assert f.dtype == np.uint8
    assert f.shape[2] == 3
    assert f.shape[:2] == (env.grid_map.height, env.grid_map.width)
    from nav_core.render import save_animation

    gif = save_animation(frames, tmp_path / "ep.gif")
    assert gif.stat().st_size > 1000
    with pytest.raises(ConfigError):
        save_animation(frames, tmp_path / "ep.avi")


def test_bad_options_raise() -> None:
    with pytest.raises(ConfigError, match="reward"):
        nav_core.HospitalNavEnv(reward="shaped")
    with pytest.raises(ConfigError, match="split"):
        nav_core.HospitalNavEnv(split="validation")
    with pytest.raises(ConfigError, match="n_pedestrians"):
        nav_core.HospitalNavEnv(n_pedestrians=-1)
    with pytest.raises(ConfigError):
        nav_core.HospitalNavEnv(task={"task.no_such_field": 1})
    with pytest.raises(ConfigError):
        nav_core.HospitalNavEnv(map=3.5)  # type: ignore[arg-type]


def test_envs_on_equal_maps_share_what_is_derived_from_the_map() -> None:
    """hospital_map() returns a fresh copy per call; the static map and the routes are still
    built once per process (content-keyed), and a changed map gets its own."""
    import nav_core
    from nav_core.world import map_fingerprint

    a = nav_core.HospitalNavVectorEnv(1, n_pedestrians=0)
    b = nav_core.HospitalNavVectorEnv(2, n_pedestrians=0, split="test")
    assert a._core.static is b._core.static
    m = nav_core.hospital_map()
    m2 = nav_core.hospital_map()
    assert map_fingerprint(m) == map_fingerprint(m2)
    m2.places["extra"] = (20.0, 12.5)
    assert map_fingerprint(m) != map_fingerprint(m2)
    a.close()
    b.close()
