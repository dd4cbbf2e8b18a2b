"""``nav-core train --expert / --world / --task``: the planner E2TD3 learns from, the crowd and
the reward terms of the run's envs, checked before a run starts and recorded in its export."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import nav_core

pytest.importorskip("torch")

from nav_core.errors import ConfigError
from nav_core_trainer.learning.config import (
    TrainConfig,
    config_differences,
    env_settings,
    validate,
)
from nav_core_trainer.learning.train import train
from tiny_runs import tiny_run


def tiny(out: Path, **kw: Any) -> TrainConfig:
    return tiny_run(out, **{"n_pedestrians": 2, **kw})


def test_bad_expert_world_or_task_is_refused_before_the_run(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="expert must be one of dwa"):
        validate(tiny(tmp_path, expert="pure_pursuit"))
    with pytest.raises(ConfigError, match=r"social\.bogus"):
        validate(tiny(tmp_path, task=("social.bogus=1",)))
    with pytest.raises(ConfigError, match=r"crowd\.reaction\.scared"):
        validate(tiny(tmp_path, world=("crowd.reaction.scared=5",)))
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        validate(tiny(tmp_path, task=("social.intrusion_weight",)))
    assert not (tmp_path / "runs").exists()


def test_env_settings_put_the_experts_settings_under_the_given_task() -> None:
    cfg = TrainConfig(
        expert="dwa_social",
        task=("social.intrusion_weight=10", "people_cost.sigma=0.8"),
        world=("crowd.reaction.scared=0.2",),
    )
    settings = env_settings(cfg)
    assert settings["config"] == {"crowd.reaction.scared": 0.2}
    task = settings["task"]
    assert task["local_planner"] == "dwa"
    assert task["people_cost.amplitude"] > 0  # the expert's social layer
    assert task["people_cost.sigma"] == 0.8  # the given value wins over the expert's
    assert task["social.intrusion_weight"] == 10.0
    assert env_settings(TrainConfig()) == {"config": {}, "task": {"local_planner": "dwa"}}


def test_the_run_trains_with_them_and_its_export_says_so(tmp_path: Path) -> None:
    seen: list[dict[str, Any]] = []

    def factory(num_envs: int, **kw: Any) -> Any:
        seen.append(kw)
        return nav_core.make_vector_env(num_envs, **kw)

    cfg = tiny(
        tmp_path / "runs",
        expert="dwa_social",
        task=("social.intrusion_weight=10",),
        world=("crowd.reaction.scared=0.5",),
    )
    result = train(cfg, env_factory=factory)
    for kw in seen:  # training and held-out envs alike
        assert kw["task"]["social.intrusion_weight"] == 10.0
        assert kw["task"]["people_cost.amplitude"] > 0
        assert kw["config"] == {"crowd.reaction.scared": 0.5}
    meta = json.loads((result.export / "policy.json").read_text())
    assert meta["expert"] == "dwa_social"
    assert meta["task"] == ["social.intrusion_weight=10"]
    assert meta["world"] == ["crowd.reaction.scared=0.5"]


def test_a_run_from_before_these_fields_resumes(tmp_path: Path) -> None:
    saved = json.loads(json.dumps(__import__("dataclasses").asdict(TrainConfig()), default=str))
    for added in ("expert", "world", "task"):
        saved.pop(added)
    assert config_differences(saved, TrainConfig()) == []
    assert config_differences(saved, TrainConfig(expert="mppi")) == [
        "expert: run has 'dwa', given 'mppi'"
    ]


def test_the_social_expert_acts_differently_from_dwa_near_people() -> None:
    # the expert the pre-fill copies is the one named: dwa_social's actions differ from DWA's
    def actions(expert: str) -> np.ndarray:
        env = nav_core.make_vector_env(2, seed=4, **env_settings(TrainConfig(expert=expert)))
        _, info = env.reset(seed=4)
        out = [np.asarray(info["expert_action"]).copy()]
        for _ in range(150):
            _, _, _, _, info = env.step(np.asarray(info["expert_action"]))
            out.append(np.asarray(info["expert_action"]).copy())
        env.close()
        return np.stack(out)

    assert not np.allclose(actions("dwa"), actions("dwa_social"))
