"""The run folder's ``checkpoint/``: agent, replay buffer, loop state and RNG states, written
atomically (a kill at any moment leaves a loadable checkpoint)."""

from __future__ import annotations

import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from nav_core.errors import ConfigError, NavCoreError
from nav_core_trainer.learning.agent import E2TD3Agent
from nav_core_trainer.learning.replay import ReplayBuffer

__all__ = ["LoopState", "checkpoint_step", "load_checkpoint", "save_checkpoint"]


@dataclass
class LoopState:
    """The loop's counters and due steps: saved in every checkpoint, restored on resume."""

    global_step: int = 0
    episodes: int = 0
    updates: int = 0
    next_eval: int = 0
    next_checkpoint: int = 0
    next_log: int = 0
    best_eval: list[float] = field(default_factory=list)
    """(success rate, mean return) of the best evaluation so far (``export_best/``)."""
    warm_stage: int = 0
    """0: before cloning; 1: cloned, DAgger collection running; 2: warm start done."""
    episode_rows: int = 0
    eval_rows: int = 0
    final_eval: dict[str, float] = field(default_factory=dict)
    train_seconds: float = 0.0
    """Wall time of the training loop so far [s], over every resumption (``max_minutes``,
    ``snapshot_minutes``); a checkpoint from before it counts from 0. The logs stay free of
    wall time, so a resumed run's logs equal an uninterrupted run's."""
    snapshots: int = 0
    """Actor snapshots exported so far (``snapshot_minutes``)."""


def save_checkpoint(
    run: Path,
    agent: E2TD3Agent,
    buffer: ReplayBuffer,
    state: LoopState,
    rng: np.random.Generator,
    kind: str,
) -> Path:
    """Write ``run/checkpoint`` atomically: build ``checkpoint.tmp``, then swap it in.

    A kill can leave any of these states, and every one is handled here and on load:
    a partial ``checkpoint.tmp`` (discarded: ``checkpoint`` is still whole); ``checkpoint``
    moved to ``checkpoint.old`` before the new one is in place (``.old`` is loaded); the new
    ``checkpoint`` in place with ``checkpoint.old`` not yet removed (removed next time).
    """
    final = run / "checkpoint"
    tmp = run / "checkpoint.tmp"
    old = run / "checkpoint.old"
    if tmp.exists():
        shutil.rmtree(tmp)
    if old.exists() and final.is_dir():
        shutil.rmtree(old)  # a save interrupted after its swap: checkpoint is the newest
    try:
        tmp.mkdir()
        agent.save(tmp / "agent.pt")
        buffer.save(str(tmp / "buffer.npz"))
        torch.save(
            {
                "kind": kind,
                "loop": asdict(state),
                "rng": rng.bit_generator.state,
                "torch_rng": torch.get_rng_state(),
            },
            tmp / "trainer.pt",
        )
    except (OSError, RuntimeError) as err:  # torch wraps a failed write in a RuntimeError
        # A full disk (or a folder gone read-only): drop the half-written copy, which would
        # only take more space, and stop with the last whole checkpoint still in place.
        shutil.rmtree(tmp, ignore_errors=True)
        kept = (
            f"the previous checkpoint (step {checkpoint_step(final)}) is kept: free some "
            f"space and continue with --resume"
            if final.is_dir()
            else "there is no earlier checkpoint"
        )
        if isinstance(err, OSError):
            reason = f"{err.strerror or err} ({err.filename or tmp})"
        else:  # torch reports a short write as e.g. "unexpected pos 704 vs 598"
            reason = f"the write failed ({str(err).splitlines()[0]}; is the disk full?)"
        raise NavCoreError(
            f"cannot write the {kind} checkpoint at step {state.global_step} in {run}: "
            f"{reason}; the partial checkpoint.tmp was removed and {kept}"
        ) from err
    if final.exists():
        final.rename(old)
    tmp.rename(final)
    if old.exists():
        shutil.rmtree(old)
    return final


def checkpoint_step(ckpt: Path) -> int | str:
    """The env step a whole checkpoint folder was saved at ("?" when it cannot be read)."""
    try:
        return int(torch.load(ckpt / "trainer.pt", weights_only=True)["loop"]["global_step"])
    except Exception:
        return "?"


def load_checkpoint(
    run: Path, agent: E2TD3Agent, buffer: ReplayBuffer, rng: np.random.Generator
) -> tuple[LoopState, str]:
    """Restore agent, buffer, ``rng`` and torch's global RNG from the run's checkpoint; return
    the loop state and the checkpoint's kind (``periodic``, ``interrupt`` or ``final``)."""
    ckpt = run / "checkpoint"
    if not (ckpt / "trainer.pt").is_file() and (run / "checkpoint.old" / "trainer.pt").is_file():
        ckpt = run / "checkpoint.old"  # a crash between the two renames
    if not (ckpt / "trainer.pt").is_file():
        raise ConfigError(f"cannot resume {run}: no complete checkpoint in it")
    agent.load(ckpt / "agent.pt")
    buffer.load(str(ckpt / "buffer.npz"))
    tr = torch.load(ckpt / "trainer.pt", weights_only=True)
    rng.bit_generator.state = tr["rng"]
    torch.set_rng_state(tr["torch_rng"])
    loop = dict(tr["loop"])
    return LoopState(**loop), str(tr["kind"])
