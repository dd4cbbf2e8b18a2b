"""The training loop on the toy env: smoke run, exact resume, Ctrl-C, helpers, CLI parsing."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import tyro

from checkpoints import agent_state, assert_same_state
from nav_core.errors import ConfigError, NavCoreError
from nav_core.policy import load_policy
from nav_core.rollout import final_observations, step_info
from nav_core_trainer.learning.agent import AgentHyperparams
from nav_core_trainer.learning.schedule import scheduled_lam
from nav_core_trainer.learning.train import TrainConfig, train
from toy_nav_env import make_toy_vector_env


@pytest.fixture(autouse=True)
def _one_torch_thread() -> Any:
    """Tiny networks run fastest on one thread, and the CI machine is shared."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def tiny_agent(**kw: Any) -> AgentHyperparams:
    """The agent's settings with tiny networks (and ``kw``)."""
    return AgentHyperparams(net_channels=(4, 8), net_hidden=(32, 16), **kw)


def small_config(out: Path, **kw: Any) -> TrainConfig:
    """A few hundred steps with tiny networks: seconds on one CPU core."""
    base = dict(
        algo="e2td3",
        total_steps=320,
        num_envs=4,
        out=out,
        map="empty_room",
        prefill_steps=64,
        batch_size=16,
        buffer_size=2_000,
        utd=0.25,
        eval_every=128,
        eval_episodes=3,
        checkpoint_every=96,
        agent=tiny_agent(),
        warm_start_bc_steps=50,
        warm_start_critic_steps=20,
        log_every=32,
        device="cpu",
        torch_threads=1,
        progress=False,
    )
    base.update(kw)
    return TrainConfig(**base)  # type: ignore[arg-type]


class _Crash(RuntimeError):
    """Stands in for the process being killed."""


def _factory_failing_at(
    fail_step: int, exc: type[BaseException] | None = None, base: Any = make_toy_vector_env
) -> Any:
    """Env factory whose train env fails (or sends SIGINT) once it has taken ``fail_step`` steps."""

    def factory(num_envs: int, **kw: Any) -> Any:
        env = base(num_envs, **kw)
        if kw["split"] != "train":
            return env
        step = env.step
        count = {"n": 0}

        def failing_step(action: np.ndarray) -> Any:
            count["n"] += num_envs
            if count["n"] > fail_step:
                if exc is None:
                    os.kill(os.getpid(), signal.SIGINT)  # a real Ctrl-C, handled between steps
                else:
                    raise exc("killed")
            return step(action)

        env.step = failing_step
        return env

    return factory


def test_smoke_run_writes_checkpoint_tensorboard_csv_and_export(tmp_path: Path) -> None:
    cfg = small_config(tmp_path, total_steps=200, checkpoint_every=1_000)
    res = train(cfg, make_toy_vector_env)
    assert res.run_dir.name.startswith("empty_room-sparse__e2td3__0__")
    assert res.global_step == 200
    assert res.updates == int(0.25 * (200 - 64 + 4))
    for name in ("agent.pt", "buffer.npz", "trainer.pt"):
        assert (res.checkpoint / name).is_file()
    assert list(res.tensorboard.glob("events.out.tfevents.*"))
    assert json.loads((res.run_dir / "config.json").read_text())["algo"] == "e2td3"
    rows = res.episodes_csv.read_text().splitlines()
    assert rows[0] == "global_step,env,return,length,success,cut,phase"
    assert len(rows) - 1 == res.episodes
    assert res.episodes > 4
    assert len(res.evals_csv.read_text().splitlines()) == 1 + 2  # step 128 and the end
    assert set(res.final_eval) >= {"mean_return", "success_rate", "mse_expert_pct",
                                    "mean_distance", "mean_r_collision"}  # fmt: skip
    assert 0.0 <= res.final_eval["success_rate"] <= 1.0
    assert "critic_loss" in res.last_losses
    best = json.loads((res.run_dir / "export_best" / "policy.json").read_text())
    assert best["global_step"] in (128, 200)  # the better of the two evaluations
    assert best["eval"]["success_rate"] == max(
        float(r.split(",")[4]) for r in res.evals_csv.read_text().splitlines()[1:]
    )
    # the export is the trained actor (checkpoint weights, eval mode)
    from nav_core_trainer.learning.agent import AgentConfig, E2TD3Agent

    agent = E2TD3Agent(
        AgentConfig(device="cpu", net_kwargs={"channels": (4, 8), "hidden": (32, 16)})
    )
    agent.load(res.checkpoint / "agent.pt")
    policy = load_policy(res.export)
    obs, _ = make_toy_vector_env(5, seed=7).reset(seed=7)
    np.testing.assert_allclose(policy(obs), agent.act(obs), rtol=1e-5, atol=1e-6)
    assert policy.metadata["global_step"] == 200
    assert policy.metadata["minutes"] > 0  # the training clock at the end


def _check_exact_resume(tmp_path: Path, factory: Any, **kw: Any) -> None:
    full = train(small_config(tmp_path / "full", **kw), factory)
    # the "killed" run dies at step 260, after the periodic checkpoints at 96 and 192
    cfg = small_config(tmp_path / "killed", **kw)
    with pytest.raises(_Crash):
        train(cfg, _factory_failing_at(260, _Crash, base=factory))
    (run,) = (tmp_path / "killed").iterdir()
    loop = torch.load(run / "checkpoint" / "trainer.pt", weights_only=True)["loop"]
    assert loop["global_step"] == 192
    resumed = train(dataclasses.replace(cfg, resume=True), factory)
    assert resumed.run_dir == run
    assert resumed.global_step == full.global_step == 320
    assert resumed.updates == full.updates
    assert_same_state(agent_state(full.run_dir), agent_state(resumed.run_dir))
    assert resumed.episodes_csv.read_text() == full.episodes_csv.read_text()
    assert resumed.evals_csv.read_text() == full.evals_csv.read_text()
    assert resumed.final_eval == full.final_eval


@pytest.mark.parametrize("algo", ["e2td3", "td3"])
def test_killed_and_resumed_run_equals_uninterrupted_run(tmp_path: Path, algo: str) -> None:
    _check_exact_resume(tmp_path, make_toy_vector_env, algo=algo)


def test_killed_and_resumed_run_equals_uninterrupted_run_on_nav_core_env(tmp_path: Path) -> None:
    """The same exactness on the real env: hospital map with pedestrians."""
    _check_exact_resume(tmp_path, _real_env_factory(), algo="e2td3", map=None, n_pedestrians=6)


def test_ctrl_c_checkpoints_and_resume_finishes(tmp_path: Path) -> None:
    cfg = small_config(tmp_path, total_steps=240, checkpoint_every=1_000)
    res = train(cfg, _factory_failing_at(150))  # SIGINT during the step after 148
    assert res.interrupted
    tr = torch.load(res.checkpoint / "trainer.pt", weights_only=True)
    assert tr["kind"] == "interrupt"
    assert tr["loop"]["global_step"] == res.global_step == 152
    cut = [r.split(",") for r in res.episodes_csv.read_text().splitlines()[1:]]
    assert sum(int(r[5]) for r in cut) >= 1  # open episodes were closed as cut
    done = train(dataclasses.replace(cfg, resume=True), make_toy_vector_env)
    assert not done.interrupted
    assert done.global_step == 240
    assert done.updates == int(0.25 * (240 - 64 + 4))


def test_keyboard_interrupt_exception_also_checkpoints(tmp_path: Path) -> None:
    cfg = small_config(tmp_path, total_steps=200, checkpoint_every=1_000)
    res = train(cfg, _factory_failing_at(100, KeyboardInterrupt))
    assert res.interrupted
    assert res.global_step == 100
    assert (res.export / "actor.pt2").is_file()


def test_resume_refuses_a_different_config(tmp_path: Path) -> None:
    cfg = small_config(tmp_path, total_steps=96)
    train(cfg, make_toy_vector_env)
    other_lam = dataclasses.replace(cfg.agent, lam=0.5)
    with pytest.raises(ConfigError, match=r"agent\.lam: run has 5\.0, given 0\.5"):
        train(dataclasses.replace(cfg, resume=True, agent=other_lam), make_toy_vector_env)
    with pytest.raises(ConfigError, match="found no run"):
        train(dataclasses.replace(cfg, resume=True, seed=3), make_toy_vector_env)


def test_a_run_folder_with_the_flat_config_json_of_before_resumes_exactly(tmp_path: Path) -> None:
    """Run folders written before the agent's settings were nested (flat ``lam``, one ``lr``)
    resume as if written today."""
    full = train(small_config(tmp_path / "full", total_steps=192), make_toy_vector_env)
    cfg = small_config(tmp_path / "old", total_steps=96)
    run = train(cfg, make_toy_vector_env).run_dir
    nested = json.loads((run / "config.json").read_text())
    agent = nested.pop("agent")
    agent["lr"] = agent.pop("actor_lr")
    del agent["critic_lr"]
    (run / "config.json").write_text(json.dumps({**nested, **agent}))  # the old layout
    resumed = train(dataclasses.replace(cfg, resume=True, total_steps=192), make_toy_vector_env)
    assert resumed.run_dir == run
    assert json.loads((run / "config.json").read_text())["agent"]["critic_lr"] == 3e-4
    assert_same_state(agent_state(full.run_dir), agent_state(resumed.run_dir))
    assert resumed.episodes_csv.read_text() == full.episodes_csv.read_text()


def test_invalid_config_is_reported_with_the_field(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="num_envs must be >= 1, got 0"):
        train(small_config(tmp_path, num_envs=0), make_toy_vector_env)
    bad_agent = AgentHyperparams(critic_lr=float("nan"), policy_delay=0)
    with pytest.raises(
        ConfigError,
        match=r"agent\.policy_delay must be >= 1, got 0; .*"
        r"agent\.critic_lr must be a finite number > 0",
    ):
        train(small_config(tmp_path, agent=bad_agent), make_toy_vector_env)
    assert not list(tmp_path.iterdir())  # refused before any run folder was made


def test_lam_schedule_is_linear_from_the_first_update_to_the_end(tmp_path: Path) -> None:
    cfg = TrainConfig(agent=AgentHyperparams(lam=5.0), lam_final=1.0, lam_decay_steps=None,
                      total_steps=120,
                      prefill_steps=20)  # fmt: skip
    assert [scheduled_lam(cfg, s) for s in (0, 20, 70, 120, 500)] == [5.0, 5.0, 3.0, 1.0, 1.0]
    assert scheduled_lam(dataclasses.replace(cfg, lam_final=None), 70) == 5.0
    with pytest.raises(ConfigError, match="lam_final must be >= 0, got -1"):
        train(small_config(tmp_path, lam_final=-1.0), make_toy_vector_env)


def test_lam_decay_steps_ends_the_decay_early_and_holds_lam_final(tmp_path: Path) -> None:
    cfg = TrainConfig(agent=AgentHyperparams(lam=5.0), lam_final=1.0, lam_decay_steps=50,
                      total_steps=120, prefill_steps=20)  # fmt: skip
    assert [scheduled_lam(cfg, s) for s in (20, 45, 70, 120)] == [5.0, 3.0, 1.0, 1.0]
    with pytest.raises(ConfigError, match="lam_decay_steps must be > 0, got 0"):
        train(small_config(tmp_path, lam_final=1.0, lam_decay_steps=0), make_toy_vector_env)


def test_killed_and_resumed_n_step_run_equals_uninterrupted_run(tmp_path: Path) -> None:
    _check_exact_resume(tmp_path, make_toy_vector_env, n_step=3)


def test_n_step_out_of_range_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="n_step must be in \\[1, 64\\], got 0"):
        train(small_config(tmp_path, n_step=0), make_toy_vector_env)


def test_a_run_out_of_minutes_ends_as_a_finished_one(tmp_path: Path) -> None:
    # 0.0001 min = 6 ms of training: far short of the 1e6 steps asked for
    res = train(small_config(tmp_path, total_steps=1_000_000, max_minutes=1e-4),
                make_toy_vector_env)  # fmt: skip
    assert 0 < res.global_step < 1_000_000
    assert not res.interrupted
    assert res.final_eval
    assert (res.export / "policy.json").is_file()
    loop = torch.load(res.checkpoint / "trainer.pt", weights_only=True)["loop"]
    assert loop["global_step"] == res.global_step
    assert loop["train_seconds"] >= 60.0 * 1e-4


def test_snapshots_export_the_actor_with_the_minutes_it_had_trained(tmp_path: Path) -> None:
    # 3e-3 min = 0.18 s; the run trains for longer than that (its warm start and evaluations)
    cfg = small_config(tmp_path, snapshot_minutes=3e-3)
    res = train(cfg, make_toy_vector_env)
    snaps = sorted((res.run_dir / "snapshots").iterdir())
    assert snaps, "no snapshot"
    meta = [json.loads((d / "policy.json").read_text()) for d in snaps]
    steps = [m["global_step"] for m in meta]
    assert steps == sorted(steps)
    assert [d.name for d in snaps] == [f"{k:09d}" for k in steps]
    minutes = [m["minutes"] for m in meta]
    assert minutes == sorted(minutes)
    assert minutes[0] >= 3e-3
    load_policy(snaps[-1])  # a policy like any export

    def trained_seconds() -> float:
        loop = torch.load(res.checkpoint / "trainer.pt", weights_only=True)["loop"]
        return float(loop["train_seconds"])

    # the clock goes on over a resumption, from the checkpoint's seconds
    first = trained_seconds()
    assert first >= 60.0 * minutes[-1]
    train(dataclasses.replace(cfg, resume=True, total_steps=400), make_toy_vector_env)
    assert trained_seconds() > first


def test_final_observations_reads_both_final_obs_layouts() -> None:
    nxt = {"velocity": np.array([[1.0, 1.0], [2.0, 2.0]], np.float32)}
    done = np.array([False, True])
    dict_layout = {"final_obs": {"velocity": np.array([[0.0, 0.0], [9.0, 9.0]], np.float32)}}
    obj = np.full(2, None, dtype=object)
    obj[1] = {"velocity": np.array([9.0, 9.0], np.float32)}
    for info in (dict_layout, {"final_obs": obj}):
        out = final_observations(info, nxt, done)
        np.testing.assert_array_equal(out["velocity"], [[1.0, 1.0], [9.0, 9.0]])
    with pytest.raises(NavCoreError, match="SAME_STEP"):
        final_observations({}, nxt, done)
    info = {"is_success": np.array([False, False]), "final_info": {"is_success": [False, True]}}
    np.testing.assert_array_equal(step_info(info, "is_success", done), [False, True])


def test_tyro_parses_the_train_config() -> None:
    args = [
        "--algo",
        "td3",
        "--num-envs",
        "2",
        "--map",
        "empty_room",
        "--resume",
        "--agent.net-channels",
        "8",
        "16",
        "--agent.actor-lr",
        "1e-3",
    ]
    cfg = tyro.cli(TrainConfig, args=args)
    assert (cfg.algo, cfg.num_envs, cfg.map, cfg.resume) == ("td3", 2, "empty_room", True)
    assert cfg.agent.net_channels == (8, 16)
    assert (cfg.agent.actor_lr, cfg.agent.critic_lr) == (1e-3, 3e-4)
    assert cfg.prefill_steps == 20_000
    assert cfg.batch_size == 128
    # "None" switches the lam decay off from the command line (the old recipes' fixed lam)
    cfg = tyro.cli(TrainConfig, args=["--lam-final", "None", "--lam-decay-steps", "None"])
    assert (cfg.lam_final, cfg.lam_decay_steps) == (None, None)


def test_e2td3_learns_the_toy_task(tmp_path: Path) -> None:
    """E2TD3 beats a random policy by far and succeeds on most held-out episodes (~40 s)."""
    cfg = small_config(
        tmp_path,
        total_steps=3_200,
        num_envs=8,
        prefill_steps=800,
        batch_size=32,
        buffer_size=20_000,
        utd=0.5,
        agent=tiny_agent(actor_lr=1e-3, critic_lr=1e-3),
        eval_every=0,
        eval_episodes=16,
        checkpoint_every=10_000,
    )
    res = train(cfg, make_toy_vector_env)
    # random actions: mean return about -49 and 10 % success; the expert: +1 and 100 %
    assert res.final_eval["success_rate"] >= 0.75
    assert res.final_eval["mean_return"] > -15.0


def _real_env_factory() -> Any:
    nav_core = pytest.importorskip("nav_core")
    make = getattr(nav_core, "make_vector_env", None)
    if make is None:
        pytest.skip("nav_core.make_vector_env is not built yet")
    return make


def test_real_env_smoke_run(tmp_path: Path) -> None:
    """The trainer runs unchanged on nav_core's own vector env (empty room, no pedestrians)."""
    factory = _real_env_factory()
    cfg = small_config(tmp_path, total_steps=160, n_pedestrians=0, prefill_steps=64,
                       eval_episodes=2, eval_every=0, checkpoint_every=96)  # fmt: skip
    res = train(cfg, factory)
    assert res.global_step == 160
    assert (res.checkpoint / "agent.pt").is_file()
    assert (res.export / "actor.pt2").is_file()
    assert res.final_eval["episodes"] == 2.0


@pytest.mark.slow
def test_e2td3_learns_the_empty_room_of_nav_core(tmp_path: Path) -> None:
    """On nav_core's own env (empty room, no pedestrians), E2TD3 with the default learner
    (fast network, normalised regulariser lam = 5, BC + critic warm start, batch 128)
    reaches the goal. Only the budgets are shrunk.

    Untrained or timed-out episodes score about -510 (400 steps); DWA scores about -50.
    """
    factory = _real_env_factory()
    defaults = TrainConfig()
    cfg = TrainConfig(
        algo="e2td3",
        map="empty_room",
        n_pedestrians=0,
        total_steps=6_000,
        num_envs=8,
        prefill_steps=2_000,
        warm_start_bc_steps=1_000,
        warm_start_critic_steps=300,
        buffer_size=40_000,
        utd=0.25,
        eval_every=0,
        eval_episodes=16,
        checkpoint_every=100_000,
        out=tmp_path,
        device="cpu",
        torch_threads=1,
        progress=False,
    )
    assert (cfg.agent, cfg.batch_size) == (defaults.agent, defaults.batch_size)
    res = train(cfg, factory)
    assert res.final_eval["success_rate"] >= 0.6
    assert res.final_eval["mean_return"] > -250.0
    assert res.final_eval["mean_distance"] > 1.0  # it drives, not stands


def test_e2td3_warm_start_clones_the_expert_before_the_first_rl_update(tmp_path: Path) -> None:
    """Right after the warm start (no RL update yet) the actor is close to the expert."""
    cfg = small_config(tmp_path, total_steps=1_000, num_envs=8, prefill_steps=800,
                       batch_size=64, buffer_size=4_000, warm_start_bc_steps=400,
                       warm_start_critic_steps=50, eval_every=0, eval_episodes=8,
                       agent=tiny_agent(actor_lr=1e-3, critic_lr=1e-3),
                       checkpoint_every=10_000, utd=0.0)  # fmt: skip
    cold = train(dataclasses.replace(cfg, warm_start_bc_steps=0, out=tmp_path / "cold"),
                 make_toy_vector_env)  # fmt: skip
    warm = train(cfg, make_toy_vector_env)
    assert warm.updates == 0  # utd 0: only the warm start learned
    assert cold.updates == 0
    assert "warm_bc_bc_mse" in warm.last_losses
    assert "warm_critic_critic_loss" in warm.last_losses
    assert warm.final_eval["mse_expert_pct"] < 0.5 * cold.final_eval["mse_expert_pct"]


@pytest.mark.parametrize("leftover", ["partial_tmp", "swapped_out", "old_not_removed"])
def test_resume_survives_every_state_an_interrupted_save_leaves(
    tmp_path: Path, leftover: str
) -> None:
    """A kill inside the checkpoint save leaves one of three states; each resumes and saves."""
    import shutil

    cfg = small_config(tmp_path, total_steps=192, checkpoint_every=96, eval_every=0)
    first = train(cfg, make_toy_vector_env)
    run = first.run_dir
    ckpt, tmp, old = run / "checkpoint", run / "checkpoint.tmp", run / "checkpoint.old"
    if leftover == "partial_tmp":  # killed while writing the new checkpoint
        tmp.mkdir()
        (tmp / "agent.pt").write_bytes(b"trunc")
    elif leftover == "swapped_out":  # killed between the two renames
        shutil.copytree(ckpt, tmp)
        ckpt.rename(old)
    else:  # killed after the swap, before the old one was removed
        shutil.copytree(ckpt, old)
    resumed = train(
        dataclasses.replace(cfg, resume=True, run_dir=run, total_steps=288), make_toy_vector_env
    )
    assert resumed.global_step == 288
    assert (ckpt / "trainer.pt").is_file()
    assert not tmp.exists()
    assert not old.exists()
    state = torch.load(ckpt / "trainer.pt", weights_only=True)
    assert state["loop"]["global_step"] == 288


def test_out_under_a_plain_file_is_a_config_error(tmp_path: Path) -> None:
    blocker = tmp_path / "plain_file"
    blocker.write_text("not a folder")
    with pytest.raises(ConfigError, match="cannot create the run directory"):
        train(small_config(blocker / "runs"), make_toy_vector_env)


def test_train_help_names_the_command(capsys: pytest.CaptureFixture[str]) -> None:
    from nav_core_trainer.learning.train import cli_train

    with pytest.raises(SystemExit):
        cli_train(["--help"])
    assert capsys.readouterr().out.lstrip().startswith("usage: nav-core train")


def test_the_defaults_are_the_30_minute_recipe() -> None:
    """docs/learning.md measures the 30-minute recipe; ``nav-core train`` with no options must
    be it. The bundled randomised policy was trained with it (plus its randomisation file)."""
    from nav_core.policy import bundled_policy

    path = bundled_policy("e2td3_randomized") / "train_config.json"
    from nav_core_trainer.learning.config import upgrade_config_json

    recipe = upgrade_config_json(json.loads(path.read_text()))
    defaults = json.loads(json.dumps(dataclasses.asdict(TrainConfig()), default=str))
    chosen_on_top = {"randomize", "torch_threads", "progress"}
    differing = {
        k: (defaults[k], v)
        for k, v in recipe.items()
        if k not in chosen_on_top and defaults[k] != v
    }
    assert differing == {}
    assert defaults["agent"] == recipe["agent"]
