"""nav-core evaluate on a tiny budget: same episodes for every algorithm, report files, metrics
recomputable from the recordings."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("nav_core._core")

from nav_core.errors import ConfigError
from nav_core.recording import Mode, load_episode
from nav_core_trainer.evaluation.evaluate import EvalConfig, evaluate
from nav_core_trainer.evaluation.metrics import METRICS, aggregate, episode_metrics


@pytest.fixture(scope="module")
def exported_policy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An (untrained) exported actor: what a user hands to ``nav-core evaluate``."""
    import torch

    from nav_core_trainer.learning.export import export_actor
    from nav_core_trainer.learning.networks import Actor

    torch.manual_seed(0)
    actor = Actor((-0.5, -1.5), (1.5, 1.5), image_size=60)
    return export_actor(actor, tmp_path_factory.mktemp("policy") / "my_policy")


def _cfg(out: Path, algos: tuple[str, ...], **kw: object) -> EvalConfig:
    base = dict(map="empty_room", n_pedestrians=2, num_envs=2, seed=5, out=out, progress=False)
    base.update(kw)
    return EvalConfig(algos=algos, **base)  # type: ignore[arg-type]


def test_tiny_evaluation_writes_tables_json_and_plot(tmp_path: Path, exported_policy: Path) -> None:
    algos = ("dwa", f"{exported_policy}+supervisor")
    result = evaluate(_cfg(tmp_path / "ev", algos, steps=100))
    out = tmp_path / "ev"
    for name in ("table.md", "table.csv", "results.json", "metrics.png"):
        assert (out / name).stat().st_size > 0, name  # exists and is not empty
    md = (out / "table.md").read_text()
    assert "| DWA |" in md
    assert "my_policy+Supervisor" in md
    with (out / "table.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {r["algo"] for r in rows} == set(algos)
    assert {r["metric"] for r in rows} == set(METRICS)
    data = json.loads((out / "results.json").read_text())
    assert list(data["aggregates"]) == list(algos)
    for algo in algos:
        files = result.recordings[algo]
        # each world used its 50-step share, finishing the episode that crossed it
        steps = [load_episode(f).n_steps for f in files]
        assert sum(steps) >= 100
        assert len(data["episodes"][algo]) == len(files)
        # the table is what the recordings give (one metric definition)
        again = aggregate([episode_metrics(load_episode(f)) for f in files])
        assert data["aggregates"][algo]["timesteps"]["mean"] == pytest.approx(
            again["timesteps"].mean
        )
        assert data["aggregates"][algo]["timesteps"]["n"] == len(files)
    dwa = [load_episode(f) for f in result.recordings["dwa"]]
    assert all(np.array_equal(e.action, e.expert_action) for e in dwa)  # DWA drives itself
    assert result.aggregates["dwa"]["mse_expert_pct"].mean == 0.0
    assert all(np.all(e.mode == Mode.POLICY) for e in dwa)


@pytest.mark.parametrize("jobs", [1, 2])
def test_policies_exported_to_folders_of_one_name_keep_their_own_recordings(
    tmp_path: Path, jobs: int
) -> None:
    # Two runs' `export` folders: each spec's episodes must be its own (they once shared the
    # recordings folder `export_supervisor`, and one policy's files stood for both).
    import torch

    from nav_core_trainer.learning.export import export_actor
    from nav_core_trainer.learning.networks import Actor

    specs = []
    for seed, run in enumerate(("run_a", "run_b")):
        torch.manual_seed(seed)
        actor = Actor((-0.5, -1.5), (1.5, 1.5), image_size=60)
        specs.append(f"{export_actor(actor, tmp_path / run / 'export')}+supervisor")
    result = evaluate(_cfg(tmp_path / "ev", tuple(specs), episodes=2, jobs=jobs))
    a, b = (result.recordings[s] for s in specs)
    assert {f.parent for f in a}.isdisjoint({f.parent for f in b})
    for spec in specs:
        assert len(result.recordings[spec]) == 2
        assert all(load_episode(f).meta.policy_name == spec for f in result.recordings[spec])
    first = [load_episode(f).action for f in a]
    second = [load_episode(f).action for f in b]
    assert not all(
        x.shape == y.shape and np.array_equal(x, y) for x, y in zip(first, second, strict=True)
    )


def test_every_algorithm_sees_the_same_episodes(tmp_path: Path) -> None:
    result = evaluate(_cfg(tmp_path, ("dwa", "dwa+supervisor"), episodes=4))
    by_algo = {}
    for algo, files in result.recordings.items():
        assert len(files) == 4
        eps = [load_episode(f) for f in files]
        by_algo[algo] = {(e.meta.extra["world"], e.meta.extra["episode_index"]): e for e in eps}
    a, b = by_algo["dwa"], by_algo["dwa+supervisor"]
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].meta.extra["route"] == b[key].meta.extra["route"]
        np.testing.assert_array_equal(a[key].pose[0], b[key].pose[0])  # same start and heading
        np.testing.assert_array_equal(a[key].goal, b[key].goal)
        np.testing.assert_array_equal(a[key].pedestrians[0], b[key].pedestrians[0])  # same crowd


def test_rl_without_a_policy_and_unknown_algorithms_are_config_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="rl-policy"):
        evaluate(_cfg(tmp_path, ("rl",), steps=10))  # rl+dwa falls back on the bundled policy
    with pytest.raises(ConfigError, match="unknown algorithm"):
        evaluate(_cfg(tmp_path, ("ppo",), steps=10))
    with pytest.raises(ConfigError, match="duplicates"):
        evaluate(_cfg(tmp_path, ("dwa", "dwa"), steps=10))
    assert not (tmp_path / "table.md").exists()


def test_world_overrides_reach_every_world_and_bad_ones_fail_before_running(
    tmp_path: Path,
) -> None:
    base = evaluate(_cfg(tmp_path / "sf", ("dwa",), episodes=2))
    ttc = evaluate(_cfg(tmp_path / "ttc", ("dwa",), episodes=2, world=("crowd.model=ttc",)))
    a, b = (load_episode(r.recordings["dwa"][0]) for r in (base, ttc))
    np.testing.assert_array_equal(a.pedestrians[0], b.pedestrians[0])  # same people at reset
    n = min(a.n_steps, b.n_steps)
    assert not np.array_equal(a.pedestrians[:n], b.pedestrians[:n])  # moved by another model
    assert "crowd.model=ttc" in ttc.table_md.read_text()
    for bad, message in [
        (("crowd.model=tt",), "crowd.model"),
        (("crowd.bogus=1",), "unknown field"),
        (("crowd.model",), "KEY=VALUE"),
    ]:
        with pytest.raises(ConfigError, match=message):
            evaluate(_cfg(tmp_path / "bad", ("dwa",), steps=10, world=bad))
    assert not (tmp_path / "bad").exists()


def test_supervised_modes_are_recorded(tmp_path: Path) -> None:
    result = evaluate(_cfg(tmp_path, ("dwa+supervisor",), episodes=2))
    m = result.aggregates["dwa+supervisor"]
    total = m["safe_pct"].mean + m["backoff_pct"].mean
    eps = [load_episode(f) for f in result.recordings["dwa+supervisor"]]
    share = 100 * np.mean([np.mean(e.mode != Mode.POLICY) for e in eps])
    assert math.isclose(total, share, rel_tol=1e-9, abs_tol=1e-9)
