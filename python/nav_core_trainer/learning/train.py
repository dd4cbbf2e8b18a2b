"""Training loop for TD3 / E2TD3 on nav_core's vector env (paper Algorithm 1).

``train(cfg, env_factory=None) -> TrainResult`` runs one training job; ``cli_train(argv)`` is
the command-line entry point (tyro). A run directory ``{out}/{env}__{algo}__{seed}__{time}``
receives: ``config.json``, ``episodes.csv`` (one row per finished episode), ``evals.csv``,
``tb/`` (TensorBoard), ``checkpoint/`` (the latest checkpoint), ``export/`` (the final actor,
``torch.export``) and ``export_best/`` (the actor of the best evaluation: success, then return).

Exactness on resume. The env's internal state cannot be saved, so at every periodic
checkpoint step the trainer ends all open episodes (stored as truncations, which bootstrap)
and resets all envs with a seed derived from ``(seed, step)``; an uninterrupted run does the
same reset at the same step. A run killed at any point and resumed (``--resume``) from its
last periodic checkpoint therefore ends bit-identical to the uninterrupted run (same device,
same torch thread count; tested on CPU; on a GPU, cuDNN's non-deterministic kernels can break
bit-identity unless ``torch.use_deterministic_algorithms(True)`` is set). A Ctrl-C (or the
end of training) also writes a checkpoint, but
resuming from that one starts fresh episodes at that step, so the run continues correctly but
is no longer bit-identical to an uninterrupted one.

Episodes cut by these resets are logged with ``cut = 1`` (their returns are partial).

The pieces, one module each under ``learning/``: ``config`` (:class:`TrainConfig`, its checks),
``run_dir`` (run folders), ``seeding``, ``schedule`` (the env steps of each phase, lam's decay),
``vector_env`` (reading the env's steps), ``csv_log``, ``checkpoint``, ``held_out`` (the
evaluation) and ``loop`` (:class:`~nav_core_trainer.learning.loop.TrainingRun`, the loop's steps).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from nav_core.errors import NavCoreError
from nav_core.files import atomic_write, writing_into
from nav_core_trainer.folder_lock import hold_folder
from nav_core_trainer.learning.config import TrainConfig, config_json, export_extra, validate
from nav_core_trainer.learning.export import export_actor
from nav_core_trainer.learning.loop import TrainingRun
from nav_core_trainer.learning.run_dir import open_run_dir
from nav_core_trainer.learning.vector_env import EnvFactory, default_env_factory
from nav_core_trainer.threads import resolve_torch_threads

__all__ = ["TrainConfig", "TrainResult", "cli_train", "train"]


@dataclass
class TrainResult:
    """What :func:`train` produced (paths inside the run directory and final numbers)."""

    run_dir: Path
    checkpoint: Path
    export: Path
    episodes_csv: Path
    evals_csv: Path
    tensorboard: Path
    global_step: int
    episodes: int
    updates: int
    interrupted: bool
    final_eval: dict[str, float] = field(default_factory=dict)
    last_losses: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Where the run is and how far it got, as JSON-ready values (sweep and reproduce)."""
        return {
            "run_dir": str(self.run_dir),
            "export": str(self.export),
            "global_step": self.global_step,
            "episodes": self.episodes,
            "updates": self.updates,
            "final_eval": self.final_eval,
        }


def train(cfg: TrainConfig, env_factory: EnvFactory | None = None) -> TrainResult:
    """Train TD3 / E2TD3 as configured; returns paths and final numbers.

    Args:
        cfg: the run's configuration.
        env_factory: ``factory(num_envs, *, reward, split, map, n_pedestrians, seed)``
            returning a gymnasium VectorEnv with SAME_STEP autoreset (default:
            ``nav_core.make_vector_env``).
    """
    validate(cfg)
    factory = env_factory or default_env_factory
    threads = resolve_torch_threads(cfg.torch_threads)
    if threads:
        torch.set_num_threads(threads)
    run = open_run_dir(cfg)
    with ExitStack() as stack:
        # one writer per run folder (a second `train --resume`, or a worker left running)
        stack.enter_context(hold_folder(run, f"nav-core train, {cfg.algo} seed {cfg.seed}"))
        atomic_write(run / "config.json", json.dumps(config_json(cfg), indent=2))
        training = TrainingRun(cfg, run, factory, stack)
        training.train()
        training.finish()
        state = training.state
        export_path = export_actor(
            training.agent.actor,
            run / "export",
            extra={
                **export_extra(cfg),
                "global_step": state.global_step,
                "minutes": round(training.clock() / 60.0, 3),
            },
        )
        return TrainResult(
            run_dir=run,
            checkpoint=training.checkpoint_path,
            export=export_path,
            episodes_csv=run / "episodes.csv",
            evals_csv=run / "evals.csv",
            tensorboard=run / "tb",
            global_step=state.global_step,
            episodes=state.episodes,
            updates=state.updates,
            interrupted=training.interrupted,
            final_eval=dict(state.final_eval),
            last_losses=dict(training.last_losses),
        )


def cli_train(argv: Sequence[str] | None = None) -> int:
    """``nav-core train`` entry point: parse a :class:`TrainConfig` with tyro and train."""
    import sys

    import tyro

    cfg = tyro.cli(TrainConfig, args=None if argv is None else list(argv), prog="nav-core train")
    try:
        with writing_into(cfg.out):  # `nav-core` reports a full disk in one line: say where
            result = train(cfg)
    except NavCoreError as err:  # the one-line form of `nav-core`, on stderr
        print(f"nav-core train: {type(err).__name__}: {err}", file=sys.stderr)
        return 2
    print(f"run: {result.run_dir}")
    print(f"policy: {result.export}")
    if result.final_eval:
        print("final eval: " + ", ".join(f"{k}={v:.3g}" for k, v in result.final_eval.items()))
    if result.interrupted:  # how to continue is the command's to say (sweep and reproduce differ)
        print("to continue: the same `nav-core train` command with --resume")
    return 130 if result.interrupted else 0
