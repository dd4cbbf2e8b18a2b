"""Loading exported policies: the bundled E2TD3 actor, and clear errors for bad folders."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

from nav_core.errors import ConfigError, NavCoreError, PolicyError
from nav_core.policy import BUNDLED_POLICIES, bundled_policy, load_policy
from nav_core_trainer.cli import main


def _obs(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {
        "costmap": rng.integers(0, 256, size=(n, 60, 60), dtype=np.uint8),
        "velocity": np.zeros((n, 2), np.float32),
        "waypoint": np.tile(np.float32([2.0, 0.0]), (n, 1)),
    }


@pytest.mark.parametrize("name", ["e2td3", "e2td3_social", "e2td3_randomized"])
def test_each_bundled_policy_loads_by_name_and_acts_within_bounds(name: str) -> None:
    folder = bundled_policy(name)
    meta = json.loads((folder / "policy.json").read_text())
    assert meta["algo"] == "e2td3"
    assert (folder / "actor.pt2").stat().st_size < 5_000_000  # a small file
    assert (folder / "supervisor.json").is_file()  # +supervisor has its parameters
    policy = load_policy(name)
    a = policy(_obs(5))
    assert a.shape == (5, 2)
    assert np.all(a >= policy.action_low)
    assert np.all(a <= policy.action_high)
    with pytest.raises(PolicyError, match="no bundled policy 'sac'"):
        bundled_policy("sac")
    assert set(BUNDLED_POLICIES) == {"e2td3", "e2td3_social", "e2td3_randomized"}


def test_the_people_aware_policy_says_how_it_was_trained() -> None:
    meta = json.loads((bundled_policy("e2td3_social") / "policy.json").read_text())
    assert meta["expert"] == "dwa_social"
    assert "social.intrusion_weight=10" in meta["task"]
    assert any(w.startswith("crowd.reaction.") for w in meta["world"])


def test_the_randomised_policy_says_what_it_was_trained_through() -> None:
    meta = json.loads((bundled_policy("e2td3_randomized") / "policy.json").read_text())
    ranges = meta["randomize"]
    # it reaches the robustness table's harder levels (docs/robustness.md)
    assert ranges["actuation.delay_steps"] == [0, 2]
    assert ranges["odometry.drift"][1] >= 0.03
    assert ranges["lidar.dropout"][1] >= 0.3


def _copy_bundled(tmp_path: Path) -> Path:
    dst = tmp_path / "export"
    shutil.copytree(bundled_policy("e2td3"), dst)
    return dst


def test_a_missing_folder_is_named_as_given(tmp_path: Path) -> None:
    missing = tmp_path / "no_such_run" / "export"
    with pytest.raises(PolicyError, match=f"policy {missing} does not exist"):
        load_policy(missing)


@pytest.mark.parametrize(
    ("victim", "match"), [("actor.pt2", "cannot be loaded"), ("policy.json", "not valid JSON")]
)
def test_truncated_files_give_a_policy_error_naming_the_file(
    tmp_path: Path, victim: str, match: str
) -> None:
    folder = _copy_bundled(tmp_path)
    data = (folder / victim).read_bytes()
    (folder / victim).write_bytes(data[: len(data) // 2])
    with pytest.raises(PolicyError, match=match) as info:
        load_policy(folder)
    assert victim in str(info.value)
    assert isinstance(info.value, NavCoreError)


def test_metadata_without_the_needed_fields_is_refused(tmp_path: Path) -> None:
    folder = _copy_bundled(tmp_path)
    (folder / "policy.json").write_text(json.dumps({"format": "nav_core.policy/1"}))
    with pytest.raises(PolicyError, match="lacks a field"):
        load_policy(folder)


def test_evaluate_cli_reports_a_bad_policy_with_exit_code_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "gone"
    rc = main(["evaluate", "--algos", "rl", "--rl-policy", str(missing), "--episodes", "1",
               "--out", str(tmp_path / "eval"), "--no-progress"])  # fmt: skip
    assert rc == 2
    err = capsys.readouterr().err
    assert "PolicyError" in err
    assert str(missing) in err


def test_the_robot_navigator_runs_the_bundled_policy_by_default() -> None:
    from nav_core_robot.controller import load_policy as robot_load_policy

    policy = robot_load_policy("e2td3")
    assert policy is not None
    np.testing.assert_array_equal(policy(_obs(3)), load_policy("e2td3")(_obs(3)))
    navigator = pytest.importorskip("nav_core_robot.navigator")
    assert navigator.PARAMETERS["policy"].default == "e2td3"


def test_the_bundled_policy_carries_its_tuned_supervisor(tmp_path: Path) -> None:
    # `rl+dwa+supervisor` and the robot navigator run the bundled policy with the NSGA-II
    # knee tuned for it (docs/supervisor.md); an explicit file still wins.
    from nav_core.supervisor import SupervisorParams
    from nav_core_robot.controller import load_supervisor
    from nav_core_trainer.evaluation.evaluate import EvalConfig, make_controller

    tuned = SupervisorParams.load(bundled_policy("e2td3") / "supervisor.json")
    assert tuned != SupervisorParams()
    assert tuned.action_aware  # it needs the command clearance of the env it drives
    with pytest.raises(ConfigError, match="command_clearance"):
        make_controller("rl+dwa+supervisor", EvalConfig(), 2)

    def clearance(actions: object, horizon: float) -> object:
        raise AssertionError("not stepped here")

    _, sup = make_controller("rl+dwa+supervisor", EvalConfig(), 2, command_clearance=clearance)
    assert sup.params == tuned
    # DWA has no folder: the default supervisor, the same knee under the action-aware rule
    _, sup = make_controller("dwa+supervisor", EvalConfig(), 2, command_clearance=clearance)
    assert sup.params == tuned
    mine = SupervisorParams(hysteresis=0.2)
    mine.save(tmp_path / "mine.yaml")
    _, sup = make_controller(
        "rl+dwa+supervisor",
        EvalConfig(supervisor=tmp_path / "mine.yaml"),
        2,
        command_clearance=clearance,
    )
    assert sup.params == mine
    assert load_supervisor("", "e2td3").params == tuned
    assert load_supervisor("", "dwa").params == tuned
    assert load_supervisor(str(tmp_path / "mine.yaml"), "e2td3").params == mine


def test_the_people_aware_policy_runs_supervised_and_on_the_robot_node() -> None:
    import nav_core
    from nav_core import controllers
    from nav_core_robot.controller import load_policy as robot_policy
    from nav_core_robot.controller import load_supervisor

    env = nav_core.make_vector_env(2, n_pedestrians=2, seed=0)
    built = controllers.build("e2td3_social+supervisor", 2, command_clearance=env.command_clearance)
    assert built.supervisor is not None  # the policy folder's own supervisor.json
    obs, info = env.reset(seed=0)
    actions, _modes = built(obs, info)
    assert np.asarray(actions).shape == (2, 2)
    env.close()
    assert callable(robot_policy("e2td3_social"))
    assert load_supervisor("", "e2td3_social") is not None
