"""End-to-end tests of the fuzzy supervisor in the hospital env (nav_core.supervisor + env).

A uniformly random policy drives into walls all the time; wrapped in the supervisor (default
parameters, back-off and safe actions from the env) it must never touch a wall. Both variants
run side by side in one vector env, on the same episode seeds and the same random actions.
"""

from __future__ import annotations

import numpy as np
import pytest

import nav_core
from nav_core.env import ACTION_HIGH, ACTION_LOW
from nav_core.supervisor import CRITICAL_SITUATION_DISTANCE, Mode, Supervisor, SupervisorParams

WORLDS = 10  # per variant
EPISODES = 50  # per variant
EPISODE_STEPS = 150  # cap (truncation) per episode, 15 s
N_PEDESTRIANS = 6


def _random_policy_in_hospital(seed: int) -> dict[str, dict[str, int]]:
    """Random actions, supervised in worlds 0..9 and unsupervised in worlds 10..19.

    World ``i`` and world ``i + 10`` start from the same seed and receive the same random
    action proposal every step. Returns counts per variant over the first EPISODES episodes.
    """
    env = nav_core.make_vector_env(
        2 * WORLDS,
        split="all",
        n_pedestrians=N_PEDESTRIANS,
        task={"task.max_steps": EPISODE_STEPS},
    )
    obs, info = env.reset(seed=[seed + i for i in range(WORLDS)] * 2)
    sup = Supervisor(SupervisorParams(), WORLDS)
    rng = np.random.default_rng(seed)
    counts = {
        name: dict.fromkeys(
            (
                "episodes",
                "steps",
                "wall_contacts",
                "person_contacts",
                "critical",
                "switches",
                "backoff_steps",
                "safe_steps",
            ),
            0,
        )
        for name in ("supervised", "unsupervised")
    }
    variants = (("supervised", slice(0, WORLDS)), ("unsupervised", slice(WORLDS, 2 * WORLDS)))
    while min(c["episodes"] for c in counts.values()) < EPISODES:
        proposal = rng.uniform(ACTION_LOW, ACTION_HIGH, size=(WORLDS, 2))
        s = slice(0, WORLDS)
        supervised, modes = sup.decide_batch(
            proposal,
            info["safe_action"][s],
            info["backoff_action"][s],
            info["min_obstacle_distance"][s],
            obs["velocity"][s, 0],
        )
        distance = np.asarray(info["min_obstacle_distance"])
        if counts["supervised"]["episodes"] < EPISODES:
            counts["supervised"]["backoff_steps"] += int(np.sum(modes == Mode.BACKOFF))
            counts["supervised"]["safe_steps"] += int(np.sum(modes == Mode.SAFE))
        obs, _reward, terminated, truncated, info = env.step(np.concatenate([supervised, proposal]))
        ended = terminated | truncated
        step_info = info["final_info"] if ended.any() else info  # info of the step just taken
        for name, w in variants:
            c = counts[name]
            if c["episodes"] >= EPISODES:
                continue
            c["steps"] += WORLDS
            c["wall_contacts"] += int(np.sum(step_info["contact_wall"][w]))
            c["person_contacts"] += int(np.sum(step_info["contact_person"][w]))
            c["critical"] += int(np.sum(distance[w] < CRITICAL_SITUATION_DISTANCE))
            c["episodes"] += int(np.sum(ended[w]))
        sup.reset(ended[:WORLDS], keep_stats=True)
    counts["supervised"]["switches"] = int(sup.stats.switch_events.sum())
    return counts


@pytest.fixture(scope="module")
def random_policy_counts() -> dict[str, dict[str, int]]:
    return _random_policy_in_hospital(seed=0)


def test_random_policy_touches_walls_without_the_supervisor(
    random_policy_counts: dict[str, dict[str, int]],
) -> None:
    c = random_policy_counts["unsupervised"]
    assert c["episodes"] >= EPISODES
    # Measured: ~4000 wall-contact steps in 7500 (a random walk soon reaches a wall and stays).
    assert c["wall_contacts"] > 100


def test_supervised_random_policy_never_touches_a_wall(
    random_policy_counts: dict[str, dict[str, int]],
) -> None:
    c = random_policy_counts["supervised"]
    assert c["episodes"] >= EPISODES
    assert c["wall_contacts"] == 0, c
    # The supervisor did work: it took over and backed off, it did not just get lucky.
    assert c["switches"] > EPISODES
    assert c["backoff_steps"] > 0
    assert c["safe_steps"] > 0


def test_supervised_random_policy_is_far_less_critical(
    random_policy_counts: dict[str, dict[str, int]],
) -> None:
    sup, raw = random_policy_counts["supervised"], random_policy_counts["unsupervised"]
    assert sup["critical"] / sup["steps"] < 0.5 * raw["critical"] / raw["steps"]
