"""Tests of the NSGA-II supervisor tuning (nav_core_trainer.tuning.tune) on tiny budgets."""

from __future__ import annotations

import csv
import json
import pickle
from pathlib import Path

import numpy as np
import pytest

from nav_core.errors import ConfigError
from nav_core.supervisor import SIGMA_TUNING_BOUNDS, SupervisorParams
from nav_core_trainer.tuning.episodes import run_episodes
from nav_core_trainer.tuning.fitness import make_tuning_env
from nav_core_trainer.tuning.tune import (
    CHECKPOINT,
    SIGMA_NAMES,
    ClipToBounds,
    TuneConfig,
    TuneResult,
    knee_point,
    make_policy,
    pareto_mask,
    tune,
)

FILES = (
    "config.json",
    CHECKPOINT,
    "history.json",
    "pareto.csv",
    "pareto.json",
    "supervisor.json",
    "ga.png",
    "pareto.png",
    "before_after.json",
)


def _tiny(out: Path, **kw: object) -> TuneConfig:
    base: dict[str, object] = {
        "population": 4,
        "generations": 2,
        "episodes_per_eval": 2,
        "max_steps": 40,
        "n_pedestrians": 2,
        "eval_episodes": 2,
        "seed": 3,
        "out": out,
        "progress": False,
    }
    base.update(kw)
    return TuneConfig(**base)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> TuneResult:
    return tune(_tiny(tmp_path_factory.mktemp("tune") / "run"))


def test_tiny_run_writes_every_file(tiny_run: TuneResult) -> None:
    for name in FILES:
        assert (tiny_run.out / name).is_file(), name
    for figure in ("ga.png", "pareto.png"):
        assert (tiny_run.out / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    history = json.loads((tiny_run.out / "history.json").read_text())
    assert [g["generation"] for g in history["generations"]] == [1, 2]
    for g in history["generations"]:
        assert {"switches_mean", "switches_std", "critical_mean", "critical_std"} <= set(g)
    assert len(history["evaluations"]) == 2 * 4
    ba = json.loads((tiny_run.out / "before_after.json").read_text())
    for name in ("default", "chosen", "no_supervisor"):
        assert ba[name]["episodes"] == 2
        assert 0.0 <= ba[name]["critical_percent"] <= 100.0
        assert 0.0 <= ba[name]["success_rate"] <= 1.0
    assert ba["no_supervisor"]["switches_per_episode"] == 0.0
    assert ba["default"]["params"] == SupervisorParams().to_dict()


def test_every_evaluated_sigma_respects_the_bounds(tiny_run: TuneResult) -> None:
    lo, hi = SIGMA_TUNING_BOUNDS
    history = json.loads((tiny_run.out / "history.json").read_text())
    x = np.array([[e[n] for n in SIGMA_NAMES] for e in history["evaluations"]])
    assert np.all((x >= lo) & (x <= hi))
    for p in tiny_run.pareto_params:
        assert all(lo <= s <= hi for s in p.sigmas)


def test_chosen_point_is_on_the_pareto_front_and_loads(tiny_run: TuneResult) -> None:
    chosen = SupervisorParams.load(tiny_run.out / "supervisor.json")
    assert chosen == tiny_run.chosen
    assert chosen in tiny_run.pareto_params
    history = json.loads((tiny_run.out / "history.json").read_text())
    f_all = np.array([[e["switches"], e["critical"]] for e in history["evaluations"]])
    # No evaluated individual dominates the chosen point.
    c = np.array(tiny_run.chosen_objectives)
    assert not np.any(np.all(f_all <= c, axis=1) & np.any(f_all < c, axis=1))
    # pareto.csv marks exactly the knee, and it lists the same front.
    with (tiny_run.out / "pareto.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(tiny_run.pareto_params)
    marked = [r for r in rows if r["chosen"] == "1"]
    assert len(marked) == 1
    assert SupervisorParams(**{n: float(marked[0][n]) for n in SIGMA_NAMES}) == chosen
    pareto = json.loads((tiny_run.out / "pareto.json").read_text())
    assert sum(p["chosen"] for p in pareto["points"]) == 1


def test_resume_continues_from_the_last_finished_generation(
    tiny_run: TuneResult, tmp_path: Path
) -> None:
    out = tmp_path / "resumed"
    tune(_tiny(out, generations=1, eval_episodes=0))
    state = pickle.loads((out / CHECKPOINT).read_bytes())
    assert state["generation"] == 1
    assert not (out / "before_after.json").exists()
    resumed = tune(_tiny(out, generations=2, eval_episodes=0))
    assert [g["generation"] for g in resumed.history] == [1, 2]
    # Same seed, same episodes: the interrupted run equals the uninterrupted one.
    ours = json.loads((out / "history.json").read_text())["evaluations"]
    theirs = json.loads((tiny_run.out / "history.json").read_text())["evaluations"]
    assert ours == theirs
    assert resumed.chosen == tiny_run.chosen
    # Nothing left to do: a third call re-evaluates nothing and keeps the same answer.
    again = tune(_tiny(out, generations=2, eval_episodes=0))
    assert len(json.loads((out / "history.json").read_text())["evaluations"]) == 8
    assert again.chosen == tiny_run.chosen


def test_resume_with_a_different_config_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    tune(_tiny(out, generations=1, eval_episodes=0, max_steps=10))
    with pytest.raises(ConfigError, match="action_noise"):
        tune(_tiny(out, generations=2, eval_episodes=0, max_steps=10, action_noise=0.1))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("population", 1, "population"),
        ("generations", 0, "generations"),
        ("episodes_per_eval", 1, "episodes_per_eval"),
        ("max_steps", 0, "max_steps"),
        ("action_noise", -0.1, "action_noise"),
        ("action_noise", float("nan"), "action_noise"),
        ("split", "validation", "split"),
        ("n_pedestrians", -1, "n_pedestrians"),
        ("policy", "/nonexistent/actor", "policy"),
        ("workers", -2, "workers"),
        ("max_success_drop", -0.1, "max_success_drop"),
        ("max_success_drop", 1.5, "max_success_drop"),
        ("world", ("crowd.reaction.scared=2",), "world"),
        ("world", ("crowd.no_such_setting=1",), "world"),
        ("world", ("crowd.reaction.scared",), "KEY=VALUE"),
    ],
)
def test_bad_config_raises_config_error(
    tmp_path: Path, field: str, value: object, match: str
) -> None:
    with pytest.raises(ConfigError, match=match):
        tune(_tiny(tmp_path / "bad", **{field: value}))
    assert not (tmp_path / "bad" / CHECKPOINT).exists()


def test_the_world_overrides_reach_every_tuning_world_and_a_resume_compares_them(
    tmp_path: Path,
) -> None:
    from nav_core_trainer.tuning.fitness import make_tuning_env

    world = ("crowd.reaction.scared=0.5", "crowd.kind.staff=0.25")
    env = make_tuning_env(_tiny(tmp_path / "w", world=world), 2)
    assert (env.settings["crowd.reaction.scared"], env.settings["crowd.kind.staff"]) == (0.5, 0.25)
    assert make_tuning_env(_tiny(tmp_path / "w"), 1).settings["crowd.reaction.scared"] == 0.0
    out = tmp_path / "run"
    tune(_tiny(out, generations=1, eval_episodes=0, max_steps=10, world=world))
    assert json.loads((out / "config.json").read_text())["world"] == list(world)
    with pytest.raises(ConfigError, match="world"):
        tune(_tiny(out, generations=2, eval_episodes=0, max_steps=10))


def test_a_success_floor_keeps_the_chosen_supervisor_among_those_reaching_goals(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A made-up fitness: wide small-radius sigmas (sigma_r_small > 0.7) score best on both
    # objectives but reach no goal, like a supervisor that keeps the robot in SAFE.
    import nav_core_trainer.tuning.nsga2 as nsga2_module
    import nav_core_trainer.tuning.tune as tune_module

    def fitness(x: np.ndarray) -> np.ndarray:
        stays_safe = x[:, 2] > 0.7
        switches = np.where(stays_safe, 1.0, 5.0) + x[:, 0]
        critical = np.where(stays_safe, 10.0, 30.0) + x[:, 1]
        return np.c_[switches, critical, np.where(stays_safe, 0.0, 1.0)]

    monkeypatch.setattr(tune_module, "make_evaluator", lambda cfg, policy, backend: fitness)
    monkeypatch.setattr(nsga2_module, "unsupervised_success", lambda cfg, policy: 1.0)

    free = tune(_tiny(tmp_path / "free", population=8, generations=3, eval_episodes=0))
    assert free.chosen.sigma_r_small > 0.7  # the paper's problem picks the one in SAFE

    run = tune(
        _tiny(
            tmp_path / "floor",
            population=8,
            generations=3,
            eval_episodes=0,
            max_success_drop=0.25,
        )
    )
    assert run.chosen.sigma_r_small <= 0.7
    pareto = json.loads((run.out / "pareto.json").read_text())
    assert pareto["constraint"]["success_floor"] == pytest.approx(0.75)
    assert all(p["success"] == 1.0 for p in pareto["points"])
    evaluations = json.loads((run.out / "history.json").read_text())["evaluations"]
    assert any(e["success"] == 0.0 for e in evaluations)  # the constraint did bind
    assert pareto["feasible_evaluations"] < len(evaluations)


def test_same_params_on_the_same_episodes_score_the_same() -> None:
    # Common random numbers: individuals are compared on identical episodes and noise.
    cfg = _tiny(Path("unused"), max_steps=30)
    p = SupervisorParams(sigma_r_small=0.2)
    env = make_tuning_env(cfg, 3 * 2)
    a, _other, c = run_episodes(
        env, [p, SupervisorParams(), p], [5, 6], make_policy("dwa"), action_noise=0.3, max_steps=30
    )
    for key in ("switches", "critical", "steps", "safe_steps", "backoff_steps"):
        np.testing.assert_array_equal(getattr(a, key), getattr(c, key))
    assert np.all(a.steps <= 30)
    assert np.all(a.switches <= a.safe_steps + a.backoff_steps)  # events, not steps


def test_action_aware_and_paper_rule_individuals_share_one_evaluation() -> None:
    # Each individual judged by its own rule (and horizon) in the shared vector env: an
    # action-aware set scores as it does alone, and differently from the paper's rule.
    cfg = _tiny(Path("unused"), max_steps=40)
    aware = SupervisorParams(command_horizon=0.3)
    paper, seeds = SupervisorParams(), [5, 6]
    policy = make_policy("dwa")
    mixed = run_episodes(
        make_tuning_env(cfg, 3 * 2), [paper, aware, SupervisorParams(command_horizon=0.6)], seeds,
        policy, action_noise=0.3, max_steps=40,
    )  # fmt: skip
    alone = run_episodes(
        make_tuning_env(cfg, 2), [aware], seeds, policy, action_noise=0.3, max_steps=40
    )
    for key in ("switches", "critical", "steps", "safe_steps", "backoff_steps"):
        np.testing.assert_array_equal(getattr(mixed[1], key), getattr(alone[0], key))
    assert mixed[1].safe_steps.sum() < mixed[0].safe_steps.sum()


def test_run_episodes_checks_the_number_of_worlds() -> None:
    env = make_tuning_env(_tiny(Path("unused"), max_steps=10), 3)
    with pytest.raises(ConfigError, match="worlds"):
        run_episodes(env, [None], [0, 1], make_policy("dwa"), action_noise=0.0, max_steps=10)


def test_pareto_mask_and_knee() -> None:
    f = np.array([[0.0, 10.0], [1.0, 1.0], [10.0, 0.0], [2.0, 2.0], [1.0, 1.0], [0.0, 11.0]])
    np.testing.assert_array_equal(pareto_mask(f), [True, True, True, False, True, False])
    front = f[pareto_mask(f)]
    assert knee_point(front) == 1  # (1, 1): normalised (0.1, 0.1), nearest the utopia
    assert knee_point(np.array([[3.0, 5.0]])) == 0
    assert knee_point(np.array([[1.0, 2.0], [1.0, 1.0]])) == 1  # constant objective -> 0


def test_repair_clips_into_the_tuning_bounds() -> None:
    lo, hi = SIGMA_TUNING_BOUNDS
    x = np.array([[-1.0, 0.0, 0.7, 9.0]])
    np.testing.assert_array_equal(ClipToBounds()._do(None, x), [[lo, lo, 0.7, hi]])


def test_cli_command_runs_and_reports_bad_config(tmp_path: Path) -> None:
    from nav_core_trainer.cli import main

    out = tmp_path / "cli"
    args = ["--population", "2", "--generations", "1", "--max-steps", "5", "--n-pedestrians", "0"]
    args += ["--eval-episodes", "0", "--no-progress", "--out", str(out)]
    assert main(["tune-supervisor", *args]) == 0
    assert SupervisorParams.load(out / "supervisor.json") in [
        SupervisorParams(**{n: e[n] for n in SIGMA_NAMES})
        for e in json.loads((out / "history.json").read_text())["evaluations"]
    ]
    assert main(["tune-supervisor", "--episodes-per-eval", "1", "--out", str(tmp_path / "x")]) == 2


def test_ctrl_c_says_how_to_continue(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import nav_core_trainer.tuning.tune as tune_module

    def interrupted(cfg: TuneConfig) -> TuneResult:
        raise KeyboardInterrupt

    monkeypatch.setattr(tune_module, "tune", interrupted)
    with pytest.raises(KeyboardInterrupt):
        tune_module.cli_tune(["--out", str(tmp_path / "t")])
    assert "to continue: the same `nav-core tune-supervisor` command" in capsys.readouterr().out
