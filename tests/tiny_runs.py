"""A training run of a few seconds, for tests that need a run folder or an exported policy."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def tiny_run(out: Path, **overrides: Any) -> Any:
    """The TrainConfig of a run of a few seconds on the empty room, with ``overrides``."""
    from nav_core_trainer.learning.config import AgentHyperparams, TrainConfig

    settings: dict[str, Any] = dict(
        total_steps=64, num_envs=2, out=out, map="empty_room", n_pedestrians=3,
        prefill_steps=32, batch_size=8, buffer_size=500, eval_every=0, eval_episodes=1,
        checkpoint_every=64, warm_start_bc_steps=2, warm_start_critic_steps=2, log_every=32,
        device="cpu", torch_threads=1, progress=False,
        agent=AgentHyperparams(net_channels=(4, 8), net_hidden=(32, 16)),
    )  # fmt: skip
    return TrainConfig(**{**settings, **overrides})
