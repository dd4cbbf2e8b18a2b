"""The controller registry (nav_core.controllers): one parser of specs, used by every command."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from nav_core import controllers
from nav_core.controllers import PLANNERS, Planner, parse
from nav_core.errors import ConfigError

TINY_EVAL = ["--episodes", "1", "--num-envs", "1", "--map", "empty_room", "--n-pedestrians", "0",
             "--no-progress"]  # fmt: skip
TINY_TUNE = ["--population", "2", "--generations", "1", "--max-steps", "5", "--n-pedestrians",
             "0", "--eval-episodes", "0", "--map", "empty_room", "--no-progress"]  # fmt: skip


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


def test_parse_reads_names_paths_and_the_supervisor_suffix(tmp_path: Path) -> None:
    spec = parse("rl+dwa+supervisor")
    assert (spec.base, spec.supervised, spec.planner is PLANNERS["rl+dwa"]) == (
        "rl+dwa",
        True,
        True,
    )
    assert parse(" DWA ").planner is PLANNERS["dwa"]
    assert not parse("dwa").learned
    assert parse("e2td3").learned
    folder = parse(f"{tmp_path}+supervisor")
    assert folder.planner is None
    assert folder.path == tmp_path
    assert folder.supervised
    assert parse(tmp_path.name, root=tmp_path.parent).path == tmp_path
    for bad in ("ppo", "", "ppo+supervisor", str(tmp_path / "missing")):
        with pytest.raises(ConfigError, match="unknown algorithm"):
            parse(bad)
    with pytest.raises(ConfigError, match="unknown algorithm 'random'"):
        parse("random", kinds=("expert", "learned"))  # a command that does not run it
    assert controllers.slug("rl+dwa+supervisor") == "rl_dwa_supervisor"
    assert controllers.slug(f"{tmp_path}+supervisor") == f"{tmp_path.name}_supervisor"


def test_folder_names_tell_apart_policies_in_folders_of_one_name() -> None:
    # every `nav-core train` run exports to a folder named `export`
    a, b = "runs/people/run0/export", "runs/no_term/run0/export"
    names = controllers.folder_names(["dwa", a, b, f"{a}+supervisor", f"{b}+supervisor"])
    assert names == {
        "dwa": "dwa",
        a: "people_run0_export",
        b: "no_term_run0_export",
        f"{a}+supervisor": "people_run0_export_supervisor",
        f"{b}+supervisor": "no_term_run0_export_supervisor",
    }
    assert controllers.folder_names(["dwa", "runs/a/export"]) == {
        "dwa": "dwa",
        "runs/a/export": "export",  # the plain slug where nothing clashes
    }
    # the same folder written two ways: only a number tells them apart
    same = controllers.folder_names(["a/export", "./a/export"])
    assert sorted(same.values()) == ["a_export", "a_export-2"]


def test_parsing_and_building_dwa_does_not_import_torch() -> None:
    code = (
        "import sys; from nav_core import controllers as c; "
        "c.build('dwa', 2); c.build('dwa+supervisor', 2, command_clearance=lambda a, h: a); "
        "import nav_core_robot.controller as r; "
        "r.load_policy('dwa'); r.load_supervisor('', 'dwa'); "
        "assert 'torch' not in sys.modules, 'torch imported'"
    )
    # the robot package is on pytest's path (pyproject), not on a fresh interpreter's
    robot = str(Path(__file__).resolve().parents[1] / "robot")
    path = os.pathsep.join(p for p in (robot, os.environ.get("PYTHONPATH", "")) if p)
    subprocess.run([sys.executable, "-c", code], check=True, env={**os.environ, "PYTHONPATH": path})


def test_an_unknown_spec_gets_the_same_one_line_refusal_everywhere(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from nav_core_robot.controller import load_policy, load_supervisor
    from nav_core_trainer.cli import main

    want = controllers.unknown_message("ppo", ("expert", "learned"))
    assert main(["evaluate", "--algos", "ppo", *TINY_EVAL, "--out", str(tmp_path / "e")]) == 2
    assert _one_line(capsys) == f"nav-core evaluate: ConfigError: {want}"
    assert main(["tune-supervisor", "--policy", "ppo", *TINY_TUNE, "--out", str(tmp_path)]) == 2
    assert _one_line(capsys) == f"nav-core tune-supervisor: ConfigError: {want}"
    for load in (load_policy, lambda spec: load_supervisor("", spec)):
        with pytest.raises(ConfigError) as err:
            load("ppo")
        assert str(err.value) == want


class _Spy:
    """Stands in for a registry function: records the specs, then calls the real one."""

    def __init__(self, real: Any) -> None:
        self.real = real
        self.specs: list[str] = []

    def __call__(self, spec: Any, *args: Any, **kwargs: Any) -> Any:
        self.specs.append(spec if isinstance(spec, str) else spec.text)
        return self.real(spec, *args, **kwargs)


def test_every_command_builds_its_controller_through_the_registry(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from nav_core_robot.controller import load_policy, load_supervisor
    from nav_core_trainer.cli import main

    build = _Spy(controllers.build)
    monkeypatch.setattr(controllers, "build", build)
    argv = [
        "evaluate",
        "--algos",
        "dwa",
        "dwa+supervisor",
        *TINY_EVAL,
        "--out",
        str(tmp_path / "e"),
    ]
    assert main(argv) == 0
    assert {"dwa", "dwa+supervisor"} <= set(build.specs)
    build.specs.clear()
    assert (
        main(["tune-supervisor", "--policy", "dwa", *TINY_TUNE, "--out", str(tmp_path / "t")]) == 0
    )
    assert build.specs
    assert set(build.specs) == {"dwa"}
    build.specs.clear()
    argv = ["safety-check", "--episodes", "1", "--worlds", "1", "--episode-steps", "5",
            "--n-pedestrians", "0", "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    assert build.specs == ["random+supervisor"]
    # the robot navigator: its policy and supervisor (navigator.py calls these two)
    parse_spy, sup_spy = _Spy(controllers.parse), _Spy(controllers.build_supervisor)
    monkeypatch.setattr(controllers, "parse", parse_spy)
    monkeypatch.setattr(controllers, "build_supervisor", sup_spy)
    assert load_policy("dwa") is None
    load_supervisor("", "dwa")
    assert parse_spy.specs == ["dwa", "dwa"]
    assert len(sup_spy.specs) == 1


def test_a_new_planner_is_one_registry_entry(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Registered once, the name works in evaluate, tune-supervisor and the robot alike."""
    from nav_core_robot.controller import load_policy
    from nav_core_trainer.cli import main
    from nav_core_trainer.tuning.tune import make_policy

    monkeypatch.setitem(PLANNERS, "expert2", Planner("expert2", "expert", "DWA by another name"))
    argv = ["evaluate", "--algos", "expert2+supervisor", *TINY_EVAL, "--out", str(tmp_path / "e")]
    assert main(argv) == 0
    assert (tmp_path / "e" / "episodes" / "expert2_supervisor").is_dir()
    info = {"expert_action": np.array([[0.5, 0.1]], np.float32)}
    np.testing.assert_array_equal(make_policy("expert2")({}, info), info["expert_action"])
    assert load_policy("expert2") is None


def test_every_engine_planner_is_a_name_that_runs_it_as_the_expert(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A planner added in Rust needs no Python: the registry offers each of the engine's local
    planners by name, and evaluate, tune-supervisor and the robot's control step hand that
    name to the engine as the expert (``local_planner``)."""
    from nav_core import _core
    from nav_core_robot.controller import (
        ControllerConfig,
        ControllerError,
        NavigationController,
        expert_task,
    )
    from nav_core_trainer.cli import main
    from nav_core_trainer.tuning.config import TuneConfig
    from nav_core_trainer.tuning.fitness import make_tuning_env

    for name in _core.local_planners():
        assert PLANNERS[name].kind == "expert"
        assert PLANNERS[name].local_planner == name
    assert controllers.env_task(parse("dwa+supervisor")) == {"local_planner": "dwa"}
    assert controllers.env_task(parse("rl+dwa")) == {}  # its env keeps DWA: MSE's reference
    assert expert_task("dwa") == {"local_planner": "dwa"}
    assert expert_task("e2td3") == {}

    # a name the engine does not know reaches the engine, which refuses it (so it is passed on)
    engine_planners = [*_core.local_planners(), "mppi2"]
    monkeypatch.setattr(_core, "local_planners", lambda: engine_planners)
    monkeypatch.setattr(controllers, "PLANNERS", dict(PLANNERS))
    controllers._register_engine_planners()
    assert controllers.PLANNERS["mppi2"].local_planner == "mppi2"
    argv = ["evaluate", "--algos", "mppi2", *TINY_EVAL, "--out", str(tmp_path / "e")]
    assert main(argv) == 2
    with pytest.raises(ConfigError, match="local_planner"):
        make_tuning_env(TuneConfig(policy="mppi2", map="empty_room", n_pedestrians=0), 1)
    with pytest.raises(ControllerError, match="local_planner"):
        NavigationController(ControllerConfig(), None, None, expert_task("mppi2"))


def test_tune_and_the_robot_refuse_what_they_cannot_run() -> None:
    from nav_core_robot.controller import load_policy
    from nav_core_trainer.tuning.tune import make_policy

    with pytest.raises(ConfigError, match="without '\\+supervisor'"):
        make_policy("dwa+supervisor")
    for load in (make_policy, load_policy):  # rl's actor comes from evaluate's --rl-policy
        with pytest.raises(ConfigError, match="exported actor folder"):
            load("rl")


def test_register_refuses_a_taken_or_suffixed_name() -> None:
    for name in ("dwa", "x+supervisor"):
        with pytest.raises(ConfigError, match="cannot register"):
            controllers.register(Planner(name, "expert", ""))


def test_supervise_reads_the_env_info_single_batched_and_by_rows() -> None:
    """The one "supervise from info" glue: the same choice as decide / decide_batch."""
    from nav_core.supervisor import Supervisor, supervise

    rng = np.random.default_rng(0)
    n = 6
    info = {
        "safe_action": rng.uniform(-1, 1, (n, 2)).astype(np.float32),
        "backoff_action": rng.uniform(-1, 1, (n, 2)).astype(np.float32),
        "scan_clearance": rng.uniform(0.0, 1.5, n).astype(np.float32),
        "safe_escalated": np.zeros(n, bool),
    }
    velocity = rng.uniform(-0.5, 1.0, (n, 2)).astype(np.float32)
    proposal = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    rows = slice(2, 5)
    got, modes = supervise(Supervisor(None, 3), proposal[rows], velocity, info, rows=rows)
    want, want_modes = Supervisor(None, 3).decide_batch(
        proposal[rows],
        info["safe_action"][rows],
        info["backoff_action"][rows],
        info["scan_clearance"][rows],
        velocity[rows, 0],
    )
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(modes, want_modes)
    for i in range(n):
        one = {k: v[i] for k, v in info.items()}
        action, mode = supervise(Supervisor(), proposal[i], velocity[i], one)
        ref = Supervisor().decide_batch(
            proposal[i : i + 1],
            info["safe_action"][i : i + 1],
            info["backoff_action"][i : i + 1],
            info["scan_clearance"][i : i + 1],
            velocity[i : i + 1, 0],
        )
        np.testing.assert_array_equal(action, ref[0][0])
        assert mode == ref[1][0]
    with pytest.raises(ConfigError, match="info has no 'scan_clearance'"):
        supervise(Supervisor(), proposal[0], velocity[0], {"safe_action": 0, "backoff_action": 0})
