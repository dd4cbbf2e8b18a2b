"""People-aware pieces (docs/social.md): the social layer the expert plans on, the social
reward term in the env's info, and the people-aware supervisor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import nav_core
from nav_core import controllers
from nav_core.scenarios import load_scenario
from nav_core.supervisor import (
    Mode,
    Supervisor,
    SupervisorParams,
    default_params,
    people_time_to_contact,
    people_yield,
    supervise,
)

CORRIDOR = """name: {name}
map: {{draw: corridor, length: 17, width: 2.4}}
robot:
  start: [1.0, 1.2]
  heading: 0
  goal: [13.0, 1.2]
  jitter: {{start: [{jx}, {jy}], heading: {jh}}}
people:
  - start: [{x}, {y}]
    behaviour: stand
time_limit: 30
"""


def _corridor(tmp_path: Path, x: float, y: float, jitter: bool = True):
    """A 2.4 m corridor (centre line y = 1.2) with one person standing at (x, y); the robot
    starts at (1, 1.2) heading along it, jittered (0.3 m, 0.2 m, 10 degrees) or not."""
    path = tmp_path / "corridor.yaml"
    jx, jy, jh = (0.3, 0.2, 10) if jitter else (0, 0, 0)
    path.write_text(CORRIDOR.format(name="standing_person", x=x, y=y, jx=jx, jy=jy, jh=jh))
    return load_scenario(path)


def _closest_pass(scenario, task: dict, worlds: int = 6, seed: int = 3) -> np.ndarray:
    """Per world, the smallest footprint gap [m] to the person while the env's expert drives
    its first episode, and whether it reached the goal."""
    settings = scenario.env_settings()
    settings["task"] = {**settings["task"], **task}
    env = nav_core.make_vector_env(worlds, **settings)
    _, info = env.reset(seed=seed)
    closest = np.full(worlds, np.inf)
    running = np.ones(worlds, bool)
    success = np.zeros(worlds, bool)
    for _ in range(scenario.max_steps):
        gap = np.asarray(info["min_person_distance"], np.float64)
        closest = np.where(running, np.minimum(closest, gap), closest)
        _, _, terminated, truncated, info = env.step(np.asarray(info["expert_action"]))
        success |= running & terminated
        running &= ~(terminated | truncated)
        if not running.any():
            break
    env.close()
    return closest, success


def test_dwa_with_the_people_cost_passes_a_standing_person_farther_than_plain_dwa(tmp_path):
    # the person stands 0.6 m off the centre line, leaving 1.55 m free on the other side
    scenario = _corridor(tmp_path, 7.0, 0.6)
    plain, plain_ok = _closest_pass(scenario, controllers.env_task(controllers.parse("dwa")))
    social, social_ok = _closest_pass(
        scenario, controllers.env_task(controllers.parse("dwa_social"))
    )
    passed = plain_ok & social_ok  # the same episodes (seeded), both past the person
    assert passed.sum() >= 3, (plain_ok, social_ok)
    assert (social[passed] > plain[passed] + 0.1).all(), (plain, social)


def test_the_people_cost_is_off_by_default_and_declared():
    schema = nav_core.settings_schema()
    task = nav_core.default_task_config()
    for key in (
        "people_cost.amplitude",
        "people_cost.path_clearance",
        "social.intrusion_weight",
        "social.passing_side_weight",
    ):
        assert task[key] == 0.0
    for key in ("people_cost.sigma", "people_cost.front_per_speed", "social.personal_space"):
        assert key in task
    flat = str(schema)
    assert "people_cost.amplitude" in flat
    assert "social.intrusion_weight" in flat
    with pytest.raises(nav_core.ConfigError, match=r"people_cost\.amplitude"):
        nav_core.make_vector_env(1, map="empty_room", task={"people_cost.amplitude": 253.0})


def _reward_run(scenario, weight: float) -> np.ndarray:
    """r_social per step while the robot drives at 1 m/s straight at a standing person."""
    settings = scenario.env_settings()
    settings["task"] = {**settings["task"], "social.intrusion_weight": weight}
    env = nav_core.make_vector_env(1, **settings)
    _, info = env.reset(seed=0)
    assert float(info["r_social"][0]) == 0.0
    terms = []
    for _ in range(60):
        _, _, terminated, truncated, info = env.step(np.array([[1.0, 0.0]], np.float32))
        terms.append(float(info["r_social"][0]))
        if terminated[0] or truncated[0]:
            break
    env.close()
    return np.asarray(terms)


def test_the_social_reward_is_zero_far_from_people_and_negative_closing_in(tmp_path):
    # a person walking head-on at the robot who does not step aside (ignore_robot)
    text = CORRIDOR.format(name="head_on", x=8.0, y=1.2, jx=0, jy=0, jh=0).replace(
        "    behaviour: stand",
        "    waypoints: [[1.0, 1.2]]\n    speed: 1.0\n    behaviour: ignore_robot",
    )
    (tmp_path / "head_on.yaml").write_text(text)
    scenario = load_scenario(tmp_path / "head_on.yaml")
    terms = _reward_run(scenario, 1.0)
    assert terms[0] == 0.0  # the person starts 6.5 m away
    assert terms.min() < -0.1  # closing in on them
    assert (terms <= 0.0).all()
    # off by default: every step 0
    assert (_reward_run(scenario, 0.0) == 0.0).all()


def _info(people: np.ndarray) -> dict:
    n = people.shape[0]
    return {
        "safe_action": np.tile([0.5, 0.0], (n, 1)).astype(np.float32),
        "backoff_action": np.tile([-0.15, 0.0], (n, 1)).astype(np.float32),
        "scan_clearance": np.full(n, 5.0, np.float32),  # nothing near: the radius never fires
        "safe_escalated": np.zeros(n, bool),
        "people": people.astype(np.float32),
    }


def _walk(person_velocity: float, people_ttc: float) -> tuple[list[int], list[float]]:
    """A robot commanded 1 m/s straight at x; one person on its line 4 m ahead walking at
    ``person_velocity`` along x. Kinematic: the robot executes the supervisor's choice.
    Returns the modes and the footprint gaps before each step."""
    params = SupervisorParams(people_ttc=people_ttc)
    sup = Supervisor(params, 1)
    robot_x, person_x, dt = 0.0, 4.0, 0.1
    modes, gaps = [], []
    for _ in range(60):
        rel = person_x - robot_x
        people = np.full((1, 8, 4), np.nan)
        people[0, 0] = [rel, 0.0, person_velocity, 0.0]
        action, mode = supervise(sup, np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]]), _info(people))
        modes.append(int(mode[0]))
        gaps.append(rel - 0.5)
        robot_x += float(action[0, 0]) * dt
        person_x += person_velocity * dt
    return modes, gaps


def test_the_people_aware_supervisor_yields_before_contact_on_a_collision_course():
    modes, gaps = _walk(-1.0, 2.0)
    first = modes.index(int(Mode.SAFE))
    assert gaps[first] > 0.5, f"switched only at a gap of {gaps[first]:.2f} m"
    # without the test the static radius never fires here: it drives on into the person
    plain, _ = _walk(-1.0, 0.0)
    assert set(plain) == {int(Mode.POLICY)}


def test_the_people_aware_supervisor_lets_a_person_walking_away_be():
    modes, _ = _walk(1.3, 2.0)
    assert set(modes) == {int(Mode.POLICY)}


def test_time_to_contact_and_the_yielding_action():
    people = np.full((2, 8, 4), np.nan)
    people[0, 0] = [3.0, 0.0, -1.0, 0.0]  # oncoming
    people[1, 0] = [3.0, 0.0, 1.5, 0.0]  # walking away faster than the robot
    ttc = people_time_to_contact(people, np.array([[1.0, 0.0], [1.0, 0.0]]), margin=0.1)
    assert ttc[0] == pytest.approx((3.0 - 0.6) / 2.0)
    assert ttc[1] == np.inf
    # nobody seen: no contact ever
    assert people_time_to_contact(np.full((8, 4), np.nan), np.array([1.0, 0.0])) == np.inf
    assert people_time_to_contact(np.full((8, 4), np.inf), np.array([1.0, 0.0])) == np.inf
    params = SupervisorParams(people_ttc=2.0)
    hit, action = people_yield(params, people, np.tile([1.0, 0.0], (2, 1)), [[0.5, 0.3]] * 2)
    assert hit.tolist() == [True, False]
    # the safe action (0.5 m/s) still closes in on the oncoming person: stop, turning only
    assert action[0].tolist() == [0.0, 0.3]


def test_the_people_aware_test_is_off_in_the_bundled_supervisor_and_a_registry_option():
    assert not default_params().people_aware
    spec = controllers.parse("e2td3_yielding+supervisor")
    assert controllers.build_supervisor(spec).params.people_ttc == 2.0
    assert controllers.build_supervisor(controllers.parse("rl+dwa+supervisor")).params == (
        default_params()
    )
    with pytest.raises(nav_core.ConfigError, match="people"):
        supervise(
            Supervisor(SupervisorParams(people_ttc=1.0), 1),
            np.zeros((1, 2)),
            np.zeros((1, 2)),
            {k: v for k, v in _info(np.full((1, 8, 4), np.nan)).items() if k != "people"},
        )


def test_an_expert_safe_supervisor_hands_over_to_the_capped_expert_action():
    """``expert_safe_speed > 0``: SAFE executes ``info["expert_action"]`` with |v| capped; the
    back-off is unchanged; without the expert's action in info it refuses with a message."""
    info = _info(np.full((3, 8, 4), np.nan))
    info["scan_clearance"] = np.array([5.0, 0.3, 0.05], np.float32)  # open, near, critical
    info["expert_action"] = np.array([[1.2, 0.4], [1.2, -0.4], [-0.9, 0.1]], np.float32)
    params = SupervisorParams(expert_safe_speed=0.8, sigma_r_small=1.0, sigma_r_big=0.05)
    policy = np.tile([1.0, 0.0], (3, 1)).astype(np.float32)
    velocity = np.tile([1.0, 0.0], (3, 1)).astype(np.float32)
    actions, modes = supervise(Supervisor(params, 3), policy, velocity, info)
    assert modes.tolist() == [Mode.POLICY, Mode.SAFE, Mode.BACKOFF]
    assert actions[1].tolist() == pytest.approx([0.8, -0.4])  # the expert's, its speed capped
    assert actions[2].tolist() == pytest.approx([-0.15, 0.0])  # the back-off, not the expert
    pursuit, _ = supervise(Supervisor(SupervisorParams(sigma_r_small=1.0, sigma_r_big=0.05), 3),
                           policy, velocity, info)  # fmt: skip
    assert pursuit[1].tolist() == pytest.approx([0.5, 0.0])  # off: the safe policy's action
    with pytest.raises(nav_core.ConfigError, match="expert_action"):
        supervise(Supervisor(params, 3), policy, velocity,
                  {k: v for k, v in info.items() if k != "expert_action"})  # fmt: skip
    with pytest.raises(nav_core.ConfigError, match="expert_safe_speed"):
        SupervisorParams(expert_safe_speed=-0.1)
    spec = controllers.parse("e2td3_social_dwa_safe+supervisor")
    assert controllers.build_supervisor(spec).params.expert_safe
    assert controllers.env_task(spec) == controllers.SOCIAL_DWA_TASK

    # near people only: the expert's action while someone is within 1 m, else pure pursuit
    info["expert_action"] = np.array([[1.2, 0.4], [1.2, -0.4], [-0.9, 0.1]], np.float32)
    info["people"][1, 0] = [1.45, 0.0, 0.0, 0.0]  # footprints 0.95 m apart
    near = SupervisorParams(**{**params.to_dict(), "expert_safe_people_within": 1.0})
    actions, _ = supervise(Supervisor(near, 3), policy, velocity, info)
    assert actions[1].tolist() == pytest.approx([0.8, -0.4])
    info["people"][1, 0] = [1.55, 0.0, 0.0, 0.0]  # 1.05 m: nobody near, pure pursuit
    actions, _ = supervise(Supervisor(near, 3), policy, velocity, info)
    assert actions[1].tolist() == pytest.approx([0.5, 0.0])
    assert near.reads_people
    assert not params.reads_people
    # ... and only while that person is the nearest obstacle: a wall at 0.3 m keeps pursuit
    info["people"][1, 0] = [1.45, 0.0, 0.0, 0.0]
    nearest = SupervisorParams(**{**near.to_dict(), "expert_safe_nearest_tolerance": 0.1})
    actions, _ = supervise(Supervisor(nearest, 3), policy, velocity, info)
    assert actions[1].tolist() == pytest.approx([0.5, 0.0])
    info["people"][1, 0] = [0.8, 0.0, 0.0, 0.0]  # the person is what is 0.3 m away
    actions, _ = supervise(Supervisor(nearest, 3), policy, velocity, info)
    assert actions[1].tolist() == pytest.approx([0.8, -0.4])
    with pytest.raises(nav_core.ConfigError, match="people"):
        supervise(Supervisor(near, 3), policy, velocity,
                  {k: v for k, v in info.items() if k != "people"})  # fmt: skip


def test_the_tuning_can_count_person_contacts_in_its_second_objective():
    from nav_core_trainer.tuning.config import TuneConfig, validate
    from nav_core_trainer.tuning.episodes import EpisodeStats
    from nav_core_trainer.tuning.fitness import _genome_fitness
    from nav_core_trainer.tuning.genome import params_from_genome

    def ints(*v: int) -> np.ndarray:
        return np.array(v, np.int64)

    stats = EpisodeStats(
        switches=ints(2, 4),
        critical=ints(10, 20),
        steps=ints(100, 100),
        success=np.array([True, False]),
        wall_contacts=ints(0, 0),
        person_contacts=ints(1, 3),
        safe_steps=ints(0, 0),
        backoff_steps=ints(0, 0),
    )
    assert _genome_fitness([stats]).tolist() == [[3.0, 15.0, 0.5]]
    assert _genome_fitness([stats], 10.0).tolist() == [[3.0, 35.0, 0.5]]
    assert params_from_genome([0.5] * 4, 0.3, 2.0).people_ttc == 2.0
    with pytest.raises(nav_core.ConfigError, match="person_contact_weight"):
        validate(TuneConfig(person_contact_weight=-1.0))
