"""``nav-core benchmark``: the same command twice gives the same results, --jobs gives what one
process gives, a bad scenario file is one line naming the field, the report has its parts."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from nav_core.recording import load_episode
from nav_core_trainer import cli
from nav_core_trainer.evaluation.benchmark import BenchmarkConfig, benchmark, scenario_seed

ARGS = [
    "benchmark", "--suite", "francis2023", "--scenarios", "frontal_approach", "join_group",
    "--algos", "dwa", "dwa+supervisor", "--episodes", "3", "--no-progress", "--no-gifs",
]  # fmt: skip


def test_the_same_command_twice_gives_identical_results(tmp_path: Path) -> None:
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        assert cli.main([*ARGS, "--out", str(out)]) == 0
    a, b = ((o / "results.json").read_bytes() for o in outs)
    assert a == b
    assert (outs[0] / "leaderboard.md").read_text() == (outs[1] / "leaderboard.md").read_text()
    results = json.loads(a)
    assert results["algos"] == ["dwa", "dwa+supervisor"]
    rows = results["episodes"]["dwa"]
    assert sorted((r["scenario"], r["episode"]) for r in rows) == [
        (s, k) for s in ("frontal_approach", "join_group") for k in range(3)
    ]
    # the report's parts
    out = outs[0]
    for name in ("success", "min_person_distance", "snqi"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 0
    for s in ("frontal_approach", "join_group"):
        for algo in ("dwa", "dwa_supervisor"):
            assert (out / "trajectories" / s / f"{algo}.png").exists()
    board = (out / "leaderboard.md").read_text()
    for family in (
        "## Task",
        "## Safety",
        "## Social space",
        "## Motion",
        "## Success per scenario",
    ):
        assert family in board
    # recordings: the people, the scenario, SPL's reference path, the scenario's verdict
    ep = load_episode(out / "episodes" / "join_group" / "dwa" / "e000.npz")
    x = ep.meta.extra
    assert (x["scenario"], x["episode"], x["scripted_people"]) == ("join_group", 0, 3)
    assert ep.pedestrians.shape[1] == 3
    assert x["shortest_path_length"] > 3.0
    assert ep.meta.success == (x["goal_reached"] and not ep.contact_person.any())
    assert ep.meta.seed == scenario_seed(0, "join_group")


def test_jobs_write_what_one_process_writes(tmp_path: Path) -> None:
    cfg = BenchmarkConfig(
        suite="francis2023",
        scenarios=("narrow_doorway",),
        algos=("dwa",),
        episodes=2,
        out=tmp_path / "serial",
        progress=False,
        gifs=False,
        trajectories=False,
    )
    serial = benchmark(cfg)
    parallel = benchmark(BenchmarkConfig(**{**cfg.__dict__, "out": tmp_path / "jobs", "jobs": 2}))
    assert serial.results_json.read_bytes() == parallel.results_json.read_bytes()


def test_a_bad_scenario_file_is_one_line_naming_the_field(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump(
            {
                "name": "mine",
                "map": {"draw": "corridor"},
                "robot": {"start": [1, 1], "goal": [10, 1]},
                "people": [{"start": [5, 1], "speed": "fast"}],
            }
        )
    )
    out = tmp_path / "out"
    assert cli.main(["benchmark", "--suite", str(bad), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "nav-core benchmark: ScenarioError: scenario 'mine': people[0].speed: expected a number "
        "in [0, 5], got 'fast'"
    ]
    assert not out.exists()


def test_unknown_scenarios_and_algorithms_are_refused_up_front(tmp_path: Path) -> None:
    from nav_core.errors import ConfigError

    with pytest.raises(ConfigError, match=r"scenario\(s\) \['nope'\] not in suite"):
        benchmark(BenchmarkConfig(scenarios=("nope",), out=tmp_path / "o", progress=False))
    with pytest.raises(ConfigError, match="unknown algorithm 'teleport'"):
        benchmark(BenchmarkConfig(algos=("teleport",), out=tmp_path / "o", progress=False))
    assert not (tmp_path / "o").exists()


def test_a_scenarios_world_settings_hold_for_every_algorithm(tmp_path: Path) -> None:
    import numpy as np

    from nav_core import controllers
    from nav_core.scenarios import Scenario
    from nav_core_trainer.evaluation.benchmark import run_scenario

    def scenario(world: dict | None) -> Scenario:
        data = {
            "name": "room",
            "map": {"draw": "room", "length": 10, "width": 8},
            "robot": {"start": [1.0, 1.0], "goal": [9.0, 7.0]},
            "crowd": 6,
            "time_limit": 3,
        }
        return Scenario.from_dict({**data, **({"world": world} if world else {})})

    world = {"crowd.groups.fraction": 1.0, "crowd.reaction.scared": 0.5}
    cfg = BenchmarkConfig(episodes=1, progress=False, out=tmp_path / "o")
    tracks = {}
    for algo in ("dwa", "dwa+supervisor"):
        for key, s in (("with", scenario(world)), ("without", scenario(None))):
            files, _ = run_scenario(algo, s, cfg)
            (_, data), *_ = files
            path = tmp_path / f"{controllers.slug(algo)}_{key}.npz"
            path.write_bytes(data)
            ep = load_episode(path)
            tracks[(algo, key)] = ep.pedestrians
            assert ep.meta.extra.get("world_settings") == (world if key == "with" else None)
        # the section's groups and reactions move the crowd otherwise, for each algorithm
        with_, without = tracks[(algo, "with")], tracks[(algo, "without")]
        assert with_.shape == without.shape
        assert not np.allclose(with_[-1], without[-1])


def test_a_scenarios_gatherings_are_recorded_in_each_episode(tmp_path: Path) -> None:
    import numpy as np

    from nav_core.scenarios import Scenario
    from nav_core_trainer.evaluation.benchmark import run_scenario

    s = Scenario.from_dict(
        {
            "name": "talk",
            "map": {"draw": "room", "length": 10, "width": 8},
            "robot": {"start": [1.0, 1.0], "goal": [9.0, 7.0]},
            "crowd": 2,
            "gatherings": {"conversations": [{"centre": [5.0, 4.0], "size": 3}]},
            "time_limit": 2,
        }
    )
    files, _ = run_scenario("dwa", s, BenchmarkConfig(episodes=1, progress=False))
    (_, data), *_ = files
    path = tmp_path / "e.npz"
    path.write_bytes(data)
    ep = load_episode(path)
    (talk,) = ep.meta.extra["gatherings"]["conversations"]
    assert np.allclose(talk["centre"], (5.0, 4.0))
    assert talk["size"] == 3
    assert talk["radius"] == pytest.approx(0.8 / (2 * np.sin(np.pi / 3)), abs=1e-6)
    # its people follow the crowd: on their circle around the centre at the first step
    members = ep.pedestrians[0, 2:5, :2]
    assert np.allclose(np.hypot(*(members - (5.0, 4.0)).T), talk["radius"], atol=0.05)


def test_a_bad_world_setting_is_one_line_naming_the_file_and_key(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump(
            {
                "name": "mine",
                "map": {"draw": "corridor"},
                "robot": {"start": [1, 1], "goal": [10, 1]},
                "world": {"crowd.reaction.scared": 2},
            }
        )
    )
    out = tmp_path / "out"
    assert cli.main(["benchmark", "--suite", str(bad), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"nav-core benchmark: ScenarioError: {bad} (scenario 'mine'): world.crowd.reaction.scared: "
        "got 2, expected a finite number in [0, 1]"
    ]
    assert not out.exists()
