"""nav-core reproduce: every stage runs (tiny budgets), writes its marker, and a rerun skips it."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("nav_core._core")

from nav_core.errors import ConfigError
from nav_core_trainer.pipeline import presets, runners, stage_graph
from nav_core_trainer.pipeline import reproduce as rp
from nav_core_trainer.pipeline.claims import check_claims, check_learning_claim, check_tuning_claim
from nav_core_trainer.pipeline.markers import StageClock
from nav_core_trainer.pipeline.report import command_line
from nav_core_trainer.pipeline.stage_graph import TrainStage

TINY = presets.Preset(
    train=dict(
        total_steps=192,
        prefill_steps=96,
        utd=0.25,
        num_envs=2,
        eval_every=0,
        eval_episodes=2,
        checkpoint_every=96,
        batch_size=16,
    ),
    tune_population=2,
    tune_generations=1,
    tune_episodes_per_eval=2,
    tune_eval_episodes=0,
    eval_steps=60,
    eval_envs=2,
    gif_frames=5,
)


def _cfg(out: Path) -> rp.ReproduceConfig:
    # jobs=1: every stage in this process, where the stage counters below can see it
    return rp.ReproduceConfig(
        preset="quick",
        out=out,
        map="empty_room",
        n_pedestrians=2,
        torch_threads=1,
        progress=False,
        jobs=1,
    )


@pytest.fixture
def tiny_preset(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """The quick preset shrunk to seconds, with a call counter around every real stage."""
    monkeypatch.setitem(presets.PRESETS, "quick", TINY)
    calls: dict[str, int] = {}
    for name in ("run_train_stage", "run_tune_stage", "run_evaluate_stage", "run_report_stage"):
        real = getattr(rp, name)

        def counted(*args, _real=real, _name=name, **kwargs):
            calls[_name] = calls.get(_name, 0) + 1
            return _real(*args, **kwargs)

        monkeypatch.setattr(rp, name, counted)
    return calls


@pytest.mark.slow
def test_reproduce_runs_every_stage_then_skips_them(
    tmp_path: Path, tiny_preset: dict[str, int]
) -> None:
    out = tmp_path / "repro"
    done = rp.reproduce(_cfg(out), log=lambda s: None)
    assert list(done) == list(stage_graph.STAGES)
    assert tiny_preset == {
        "run_train_stage": 2, "run_tune_stage": 1, "run_evaluate_stage": 1, "run_report_stage": 1
    }  # fmt: skip
    for stage in stage_graph.STAGES:
        assert (out / "stages" / f"{stage}.json").is_file()
    # the two trainings really ran with the tiny budget and exported a policy
    assert done["train_rl"]["global_step"] == TINY.train["total_steps"]
    assert Path(done["train_rl_dwa"]["export"], "actor.pt2").is_file()
    report = out / "report"
    for name in ("README.md", "table_i.md", "learning_curves.png", "metrics.png", "dwa.gif",
                 "rl.gif", "rl_dwa.gif", "rl_dwa_supervisor.gif", "claims.json"):  # fmt: skip
        assert (report / name).is_file(), name
    table = (report / "table_i.md").read_text()
    assert "RL+DWA+Supervisor" in table
    assert "64.8 ± 30.9" in table
    claims = json.loads((report / "claims.json").read_text())["claims"]
    assert len(claims) == 5  # Table I's three, learning speed (AUC), NSGA-II over generations
    assert all(isinstance(c["holds"], bool) for c in claims)
    assert claims[3]["seeds"] == {"e2td3": 1, "td3": 1}
    assert claims[3]["significant"] is False  # one seed each: no interval

    logs: list[str] = []
    tiny_preset.clear()
    again = rp.reproduce(_cfg(out), log=logs.append)
    assert tiny_preset == {}  # nothing re-ran
    assert sum("skipped" in line for line in logs) == len(stage_graph.STAGES)
    assert again["evaluate"] == done["evaluate"] | {"seconds": again["evaluate"]["seconds"]}

    # a run stopped after training and tuning continues with the missing stages only
    (out / "stages" / "report.json").unlink()
    (out / "stages" / "evaluate.json").unlink()
    rp.reproduce(_cfg(out), log=lambda s: None)
    assert tiny_preset == {"run_evaluate_stage": 1, "run_report_stage": 1}


def test_reproduce_refuses_a_folder_of_another_setup(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "repro"
    out.mkdir()
    (out / "reproduce.json").write_text(json.dumps({"preset": "paper", "seed": 0}))
    monkeypatch.setattr(rp, "run_train_stage", lambda *a, **k: pytest.fail("must not train"))
    with pytest.raises(ConfigError, match="different setup"):
        rp.reproduce(_cfg(out), log=lambda s: None)


def test_ctrl_c_in_a_stage_says_how_to_continue(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(*args: object, **kwargs: object) -> dict:
        raise KeyboardInterrupt

    monkeypatch.setattr(rp, "run_train_stage", interrupted)
    logs: list[str] = []
    with pytest.raises(KeyboardInterrupt):
        rp.reproduce(_cfg(tmp_path / "repro"), log=logs.append)
    assert logs[-1] == rp.CONTINUE_HINT


def test_tune_stage_without_tuner_fails_clearly(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    from nav_core.errors import NavCoreError

    monkeypatch.setitem(sys.modules, "nav_core_trainer.tuning.tune", None)  # import now fails
    with pytest.raises(NavCoreError, match=r"tune stage needs nav_core_trainer\.tuning\.tune"):
        runners.run_tune_stage(_cfg(tmp_path), "dwa")


def test_presets_document_the_budgets() -> None:
    quick, paper = presets.PRESETS["quick"], presets.PRESETS["paper"]
    assert quick.tune_population == 6
    assert quick.tune_generations == 3
    assert paper.tune_population == 16
    assert paper.tune_generations == 16
    assert paper.eval_steps == 10_000
    assert dataclasses.asdict(quick).keys() == dataclasses.asdict(paper).keys()


@pytest.mark.parametrize("preset", sorted(presets.PRESETS))
def test_every_training_stage_of_a_preset_gets_its_train_settings(
    preset: str, tmp_path: Path
) -> None:
    p = presets.PRESETS[preset]
    cfg = rp.ReproduceConfig(preset=preset, out=tmp_path, map="empty_room", seed=4)
    for stage, what in stage_graph.train_stages(cfg).items():
        tcfg = runners.train_config(cfg, what)  # a key that is no TrainConfig field fails here
        dense = what.reward == "dense"
        for name, value in p.train.items():
            want = p.dense_train_steps if dense and name == "total_steps" else value
            assert getattr(tcfg, name) == want, (stage, name)
        stage_fields = (tcfg.algo, tcfg.reward, tcfg.seed, tcfg.map)
        assert stage_fields == (what.algo, what.reward, what.seed, "empty_room")


def test_the_paper_preset_trains_e2td3_with_the_bundled_policys_recipe(tmp_path: Path) -> None:
    # The paper's 1.35e7 env steps do not fit a CPU; the preset trains as the bundled policy
    # was trained (docs/learning.md), so a paper run here reproduces that recipe.
    from nav_core.policy import bundled_policy
    from nav_core_trainer.learning.config import upgrade_config_json

    # (the bundled recipe's config.json predates the nested agent settings: flat lam, one lr)
    recipe = upgrade_config_json(
        json.loads((bundled_policy("e2td3") / "train_config.json").read_text())
    )
    tcfg = runners.train_config(
        rp.ReproduceConfig(preset="paper", out=tmp_path), TrainStage("e2td3", 0)
    )
    for field in (
        "total_steps",
        "prefill_steps",
        "utd",
        "batch_size",
        "num_envs",
        "lam_final",
        "lam_decay_steps",
        "n_step",
        "eval_every",
        "eval_episodes",
        "checkpoint_every",
        "seed",
    ):
        assert getattr(tcfg, field) == recipe[field], field
    for field in ("lam", "network", "actor_lr", "critic_lr"):
        assert getattr(tcfg.agent, field) == recipe["agent"][field], field
    quick = runners.train_config(
        rp.ReproduceConfig(preset="quick", out=tmp_path), TrainStage("e2td3", 0)
    )
    assert quick.lam_final is None  # the quick preset is unchanged
    assert quick.lam_decay_steps is None
    assert quick.n_step == 1


def _summary(e2td3: list[float], td3: list[float]) -> dict:
    def algo(aucs: list[float]) -> dict:
        from nav_core_trainer.learning.curves import ci95

        mean, half = ci95(np.asarray(aucs))
        m = {"auc_mean": mean, "auc_ci95_half": half, "auc_per_seed": aucs}
        return {"seeds": list(range(len(aucs))), "metrics": {"success_rate": m}}

    return {"e2td3": algo(e2td3), "td3": algo(td3)}


def test_the_reward_claim_needs_the_goals_too() -> None:
    from nav_core_trainer.evaluation.metrics import Aggregate

    def agg(success_rl_dwa: float) -> dict:
        a = {
            "dwa": {"total_reward": (-220, 30), "success": (95, 6), "stalled_pct": (2, 1)},
            "rl": {"total_reward": (-210, 10), "success": (0, 0), "stalled_pct": (60, 5)},
            "rl+dwa": {"total_reward": (-100, 20), "success": (success_rl_dwa, 5)},
            "rl+dwa+supervisor": {},
        }
        for k in ("mse_expert_pct", "critical_pct"):
            for row in a.values():
                row[k] = (5, 1)
        return {
            algo: {k: Aggregate(m, h, 40) for k, (m, h) in row.items()} for algo, row in a.items()
        }

    reward, mse, _ = check_claims(agg(100.0))
    assert reward["holds"] is True
    assert reward["significant"] is True
    assert reward["numbers"]["success dwa"] == (95, 6)
    # standing still earns about DWA's reward: a higher return with fewer goals does not count
    assert check_claims(agg(80.0))[0]["holds"] is False
    assert mse["context"]["stalled % rl"] == (60, 5)
    assert all(math.isnan(v) for v in mse["context"]["stalled % rl+dwa"])  # not measured


def test_the_learning_claim_compares_areas_over_seeds() -> None:
    c = check_learning_claim(_summary([0.6, 0.7, 0.65], [0.0, 0.01, 0.0]))
    assert c["holds"] is True
    assert c["significant"] is True
    c = check_learning_claim(_summary([0.3, 0.7, 0.1], [0.2, 0.0, 0.4]))
    assert c["holds"] is True
    assert c["significant"] is False  # the intervals overlap
    c = check_learning_claim(_summary([0.6], [0.0]))
    assert c["significant"] is False  # one seed: no interval, never significant
    assert check_learning_claim(_summary([0.1, 0.2], [0.5, 0.6]))["holds"] is False


def test_the_tuning_claim_needs_both_objectives_to_fall() -> None:
    def gen(g: int, sw: float, crit: float, std: float = 1.0) -> dict:
        return {
            "generation": g,
            "evaluated": 16,
            "switches_mean": sw,
            "switches_std": std,
            "critical_mean": crit,
            "critical_std": std,
        }

    c = check_tuning_claim({"generations": [gen(1, 10, 46), gen(2, 9, 40), gen(16, 5, 30)]})
    assert c["holds"] is True
    assert c["significant"] is True
    assert set(c["numbers"]) == {
        "switches, generation 1",
        "switches, generation 16",
        "critical, generation 1",
        "critical, generation 16",
    }
    c = check_tuning_claim({"generations": [gen(1, 10, 46, 7), gen(16, 8, 32, 7)]})
    assert c["holds"] is True
    assert c["significant"] is False  # wide spread: the intervals overlap
    c = check_tuning_claim({"generations": [gen(1, 10, 46), gen(16, 11, 30)]})
    assert c["holds"] is False  # switches rose


@pytest.mark.slow
def test_a_preset_with_every_extra_stage_runs_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # seeds, layouts, the dense reward and the success-constrained tuning
    preset = dataclasses.replace(
        TINY, seeds=2, layouts=(7001,), dense_train_steps=144, tune_max_success_drop=0.5
    )
    monkeypatch.setitem(presets.PRESETS, "quick", preset)
    cfg = _cfg(tmp_path / "repro")
    # Table I's stages first, so --until gives the main result before the extra trainings
    assert stage_graph.stages(cfg) == [
        "train_rl",
        "train_rl_dwa",
        "tune",
        "evaluate",
        "tune_constrained",
        "evaluate_constrained",
        "evaluate_layout7001",
        "train_rl_seed1",
        "train_rl_dwa_seed1",
        "train_rl_dense",
        "train_rl_dwa_dense",
        "evaluate_seed1",
        "report",
    ]
    assert stage_graph.train_stages(cfg)["train_rl_dwa_seed1"] == TrainStage("e2td3", 1, "sparse")
    assert stage_graph.train_stages(cfg)["train_rl_dense"] == TrainStage("td3", 0, "dense")

    # up to the layouts: a provisional report, no extra training started
    done = rp.reproduce(dataclasses.replace(cfg, until="evaluate_layout7001"), log=lambda s: None)
    assert list(done) == [*stage_graph.stages(cfg)[:7], "report"]
    assert len(list((tmp_path / "repro/train").iterdir())) == 2
    report = tmp_path / "repro/report"
    text = (report / "README.md").read_text()
    assert "**Provisional**" in text
    assert "train_rl_seed1" in text
    assert "layout:7001" in text
    assert not (report / "table_seeds.md").exists()
    claims = json.loads((report / "claims.json").read_text())["claims"]
    assert claims[3]["seeds"] == {"e2td3": 1, "td3": 1}
    assert claims[5]["claim"].startswith("beyond the paper")
    assert "NSGA-II with a success constraint" in text
    pareto = json.loads((tmp_path / "repro/tune_constrained/pareto.json").read_text())
    assert pareto["constraint"]["max_success_drop"] == 0.5
    constrained = json.loads((tmp_path / "repro/eval_constrained/results.json").read_text())
    assert list(constrained["aggregates"]) == ["rl+dwa+supervisor"]

    # the rest: the finished stages are skipped, the report is written again over all of them
    done = rp.reproduce(cfg, log=lambda s: None)
    assert list(done) == stage_graph.stages(cfg)
    assert sorted(done["report"]["covers"]) == sorted(stage_graph.stages(cfg)[:-1])
    assert done["train_rl_dwa_seed1"]["export"] != done["train_rl_dwa"]["export"]
    dense = json.loads((Path(done["train_rl_dwa_dense"]["run_dir"]) / "config.json").read_text())
    assert (dense["reward"], dense["total_steps"], dense["seed"]) == ("dense", 144, 0)
    assert done["train_rl_dwa_dense"]["global_step"] >= 144
    seed1 = json.loads((tmp_path / "repro/eval_seed1/results.json").read_text())
    assert list(seed1["aggregates"]) == ["rl", "rl+dwa", "rl+dwa+supervisor"]
    layout = json.loads((tmp_path / "repro/eval_layout7001/results.json").read_text())
    assert layout["config"]["map"] == "layout:7001"
    assert layout["config"]["split"] == "all"
    text = (report / "README.md").read_text()
    assert "Provisional" not in text
    spread = (report / "table_seeds.md").read_text()
    assert "RL+DWA+Supervisor" in spread
    assert "| DWA |" not in spread  # DWA does not depend on the seed: not rerun
    assert (report / "table_i_layout7001.md").is_file()
    claims = json.loads((report / "claims.json").read_text())["claims"]
    assert claims[3]["seeds"] == {"e2td3": 2, "td3": 2}  # the dense runs are not in claim 4

    logs: list[str] = []
    rp.reproduce(cfg, log=logs.append)  # nothing new: the report is not written again
    assert any("report: done earlier" in line for line in logs)
    # --until before finished stages: the report still covers them (nothing to rewrite)
    logs.clear()
    done = rp.reproduce(dataclasses.replace(cfg, until="evaluate"), log=logs.append)
    assert any("report: done earlier" in line for line in logs)
    assert set(done) == set(stage_graph.stages(cfg))


def test_until_must_name_a_stage_of_the_preset(tmp_path: Path) -> None:
    cfg = dataclasses.replace(_cfg(tmp_path / "repro"), until="evaluate_layout9")
    with pytest.raises(ConfigError, match="--until must be a stage of the quick preset"):
        rp.reproduce(cfg)
    assert not (tmp_path / "repro").exists()  # refused before anything was written


def test_the_report_gives_the_command_that_made_it() -> None:
    cfg = rp.ReproduceConfig(preset="paper", out=Path("out/paper"), jobs=2, progress=False)
    assert command_line(cfg) == (
        "nav-core reproduce --preset paper --out out/paper --no-progress --jobs 2"
    )
    assert command_line(dataclasses.replace(cfg, until="evaluate")) == command_line(cfg)
    # the default preset and folder are named too: the line alone says what ran
    assert command_line(rp.ReproduceConfig()) == (
        "nav-core reproduce --preset quick --out out/reproduce"
    )


def test_jobs_0_means_both_trainings_at_once_on_two_or_more_cores(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(presets, "usable_cpu_count", lambda: 2)
    assert presets.auto_jobs(0, None) == 2
    monkeypatch.setattr(presets, "usable_cpu_count", lambda: 16)
    assert presets.auto_jobs(0, None) == 2  # two trainings: more processes would idle
    monkeypatch.setattr(presets, "usable_cpu_count", lambda: 1)
    assert presets.auto_jobs(0, None) == 1
    assert presets.auto_jobs(1, None) == 1
    assert presets.auto_jobs(3, None) == 3
    assert presets.auto_jobs(0, "auto") == 0  # Ray: cluster-sized, as before


def test_an_interrupted_stage_keeps_its_time_for_the_rerun(tmp_path: Path) -> None:
    import time

    partial = tmp_path / "stages" / "tune.partial.json"

    def interrupted_stage() -> None:
        with StageClock(tmp_path, ["tune"], period=0.02):
            time.sleep(0.2)
            assert partial.is_file()  # on disk while it runs: a kill -9 loses a period at most
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        interrupted_stage()
    first = json.loads(partial.read_text())["seconds"]
    assert first >= 0.2
    with StageClock(tmp_path, ["tune"]) as clock:
        total = clock.finish("tune", seconds=5.0)
    assert total == pytest.approx(first + 5.0)
    assert not partial.exists()


@pytest.mark.slow
def test_a_committed_run_continues_from_a_fresh_checkout(
    tmp_path: Path, tiny_preset: dict[str, int]
) -> None:
    # Run up to the evaluation here, commit what the run's own .gitignore lets through, clone
    # it elsewhere and finish there: only the report runs, from the committed products.
    import shutil
    import subprocess

    repo = tmp_path / "repo"
    out = repo / "results" / "repro"
    rp.reproduce(_cfg(out), log=lambda s: None)
    (out / "stages" / "report.json").unlink()
    shutil.rmtree(out / "report")

    def git(*args: str, cwd: Path = repo) -> str:
        return subprocess.run(
            ["git", *args], cwd=cwd, check=True, capture_output=True, text=True
        ).stdout

    git("init", "-q")
    git("add", "-A")
    files = git("ls-files").split()
    assert not any("/checkpoint/" in f or f.endswith("checkpoint.pkl") for f in files)
    assert any(f.endswith("export/actor.pt2") for f in files)
    assert all(f.endswith("w0_e000.npz") for f in files if f.endswith(".npz"))
    assert sum(f.endswith(".npz") for f in files) == 4  # one recording per algorithm
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "run")
    clone = tmp_path / "elsewhere"
    git("clone", "-q", str(repo), str(clone), cwd=tmp_path)

    tiny_preset.clear()
    done = rp.reproduce(_cfg(clone / "results" / "repro"), log=lambda s: None)
    assert tiny_preset == {"run_report_stage": 1}
    assert Path(done["train_rl_dwa"]["export"]).is_relative_to(clone)
    assert (clone / "results/repro/report/rl_dwa_supervisor.gif").is_file()
