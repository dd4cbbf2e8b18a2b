"""People in what the policy sees: ``nav-core train --people-source tracker|ground_truth``.

The networks read the ``people`` rows (present, x, y, vx, vy) through an order-free encoder,
the replay buffer stores them, the export takes them as a fourth input, and evaluate builds
the env that gives them to a policy whose ``policy.json`` says it reads them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from nav_core import controllers  # noqa: E402
from nav_core.errors import ConfigError  # noqa: E402
from nav_core.policy import load_policy  # noqa: E402
from nav_core_trainer.learning.agent import AgentHyperparams  # noqa: E402
from nav_core_trainer.learning.config import TrainConfig, validate  # noqa: E402
from nav_core_trainer.learning.networks import FastActor, PeopleEncoder  # noqa: E402
from nav_core_trainer.learning.replay import ReplayBuffer  # noqa: E402
from nav_core_trainer.learning.train import train  # noqa: E402


def people_rows(rng: np.random.Generator, b: int, k: int, present: int) -> np.ndarray:
    rows = np.zeros((b, k, 5), np.float32)
    rows[:, :present, 0] = 1.0
    rows[:, :present, 1:] = rng.normal(0.0, 2.0, (b, present, 4))
    return rows


def test_the_people_feature_ignores_row_order_and_absent_rows() -> None:
    torch.manual_seed(0)
    enc = PeopleEncoder()
    rows = people_rows(np.random.default_rng(1), 4, 6, 3)
    base = enc(torch.from_numpy(rows))
    shuffled = rows[:, [2, 0, 5, 1, 4, 3]]
    assert torch.allclose(enc(torch.from_numpy(shuffled)), base)
    junk = rows.copy()
    junk[:, 3:, 1:] = np.inf  # absent rows may hold anything
    assert torch.allclose(enc(torch.from_numpy(junk)), base)
    moved = rows.copy()
    moved[:, 0, 1] += 1.0  # a present person's position does count
    assert not torch.allclose(enc(torch.from_numpy(moved)), base)


def test_an_actor_that_reads_people_needs_them() -> None:
    actor = FastActor((-0.5, -1.0), (1.5, 1.0), image_size=60, people_k=4)
    costmap = torch.zeros(2, 60, 60, dtype=torch.uint8)
    v, w = torch.zeros(2, 2), torch.ones(2, 2)
    with pytest.raises(ValueError, match="reads people"):
        actor(costmap, v, w)
    rows = torch.from_numpy(people_rows(np.random.default_rng(2), 2, 4, 2))
    assert actor(costmap, v, w, rows).shape == (2, 2)


def test_the_buffer_stores_and_restores_the_people_rows(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    buf = ReplayBuffer(64, 2, image_size=8, seed=0, people_k=3)

    def obs() -> dict[str, np.ndarray]:
        return {
            "costmap": rng.integers(0, 255, (2, 8, 8), dtype=np.uint8),
            "velocity": rng.normal(size=(2, 2)).astype(np.float32),
            "waypoint": rng.normal(size=(2, 2)).astype(np.float32),
            "people": people_rows(rng, 2, 3, 2),
        }

    stored = [obs() for _ in range(6)]
    zeros, flags = np.zeros((2, 2), np.float32), np.zeros(2, bool)
    for o in stored:
        buf.add(o, zeros, zeros, np.zeros(2, np.float32), flags, flags)
    batch = buf.sample(16)
    assert batch.obs["people"].shape == (16, 3, 5)
    assert batch.next_obs["people"].shape == (16, 3, 5)
    seen = {bytes(p.numpy().tobytes()) for p in batch.obs["people"]}
    rows_in = {bytes(o["people"][e].tobytes()) for o in stored for e in range(2)}
    assert seen <= rows_in
    buf.save(str(tmp_path / "buf.npz"))
    other = ReplayBuffer(64, 2, image_size=8, seed=0, people_k=3)
    other.load(str(tmp_path / "buf.npz"))
    np.testing.assert_array_equal(other.people, buf.people)


def test_people_source_is_checked() -> None:
    with pytest.raises(ConfigError, match="people_source"):
        validate(TrainConfig(people_source="lidar", device="cpu"))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="people_k"):
        validate(TrainConfig(people_source="tracker", people_k=0, device="cpu"))
    with pytest.raises(ConfigError, match="fast"):
        validate(
            TrainConfig(
                people_source="tracker", device="cpu", agent=AgentHyperparams(network="paper")
            )
        )


def test_a_people_aware_run_exports_a_policy_that_evaluate_feeds(tmp_path: Path) -> None:
    seen: list[dict[str, Any]] = []

    def factory(num_envs: int, **kw: Any) -> Any:
        import nav_core

        seen.append(kw)
        return nav_core.make_vector_env(num_envs, **kw)

    cfg = TrainConfig(
        total_steps=64, num_envs=2, out=tmp_path / "runs", map="empty_room", n_pedestrians=3,
        prefill_steps=32, batch_size=8, buffer_size=500, eval_every=0, eval_episodes=1,
        checkpoint_every=64, warm_start_bc_steps=2, warm_start_critic_steps=2, log_every=32,
        device="cpu", torch_threads=1, progress=False, people_source="ground_truth", people_k=4,
        agent=AgentHyperparams(net_channels=(4, 8), net_hidden=(32, 16)),
    )  # fmt: skip
    result = train(cfg, env_factory=factory)
    assert all(kw["people_source"] == "ground_truth" and kw["people_k"] == 4 for kw in seen)
    meta = json.loads((result.export / "policy.json").read_text())
    assert meta["observation"]["people"]["shape"] == [4, 5]
    assert meta["people_source"] == "ground_truth"

    policy = load_policy(result.export)
    assert policy.people_k == 4
    rng = np.random.default_rng(5)
    obs = {
        "costmap": np.zeros((60, 60), np.uint8),
        "velocity": np.zeros(2, np.float32),
        "waypoint": np.array([2.0, 0.0], np.float32),
    }
    with pytest.raises(ValueError, match="people"):
        policy(obs)
    a = policy({**obs, "people": people_rows(rng, 1, 4, 2)[0]})
    b = policy({**obs, "people": people_rows(rng, 1, 4, 2)[0]})
    assert a.shape == (2,)
    assert not np.array_equal(a, b)  # the people rows are read

    spec = controllers.parse(str(result.export))
    assert controllers.env_people(spec) == {"people_source": "ground_truth", "people_k": 4}
    assert controllers.env_people(controllers.parse("dwa")) == {}
    assert controllers.env_people(controllers.parse("e2td3")) == {}  # the bundled one: none

    from nav_core_trainer.evaluation.evaluate import EvalConfig, evaluate

    out = evaluate(
        EvalConfig(algos=(str(result.export),), episodes=2, num_envs=2, map="empty_room",
                   n_pedestrians=3, out=tmp_path / "eval", progress=False)
    )  # fmt: skip
    assert len(next(iter(out.per_episode.values()))) == 2
