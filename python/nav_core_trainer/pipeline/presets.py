"""What a reproduction is set up with: the budgets of its presets and the command's options.

:class:`Preset` holds the budgets (training, tuning and evaluation sizes), :data:`PRESETS` the
``quick`` and ``paper`` ones; :class:`ReproduceConfig` is what ``nav-core reproduce`` parses
(tyro), and :func:`auto_jobs` says what its ``--jobs 0`` means on this machine.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

__all__ = ["PRESETS", "Preset", "ReproduceConfig", "auto_jobs", "usable_cpu_count"]


@dataclass(frozen=True)
class Preset:
    """Budgets of one reproduction."""

    train: Mapping[str, Any]
    """The training runs' settings: :class:`~nav_core_trainer.learning.config.TrainConfig`
    fields and their values (``total_steps``, ``num_envs``, ``prefill_steps``, ...; the others
    keep TrainConfig's defaults). A training stage adds what it trains (``algo``, ``reward``,
    ``seed``) and the command its options (``out``, ``map``, ``n_pedestrians``,
    ``torch_threads``, ``device``, ``progress``): those are not preset here."""
    tune_population: int
    """NSGA-II individuals per generation."""
    tune_generations: int
    """NSGA-II generations."""
    tune_episodes_per_eval: int
    """Episodes averaged into each fitness value."""
    tune_eval_episodes: int
    """Held-out episodes of the tuner's before/after comparison."""
    eval_steps: int
    """Evaluation steps per algorithm (paper: 1e4, ~40 episodes)."""
    eval_envs: int
    """Worlds stepped together in the evaluation."""
    gif_frames: int
    """Frames (0.1 s each) of each example GIF at most."""
    seeds: int = 1
    """Training seeds per algorithm (``seed``, ``seed + 1``, ...): Table I comes from the first,
    the spread of every metric over all of them is reported beside it."""
    layouts: tuple[int, ...] = ()
    """Seeds of generated layouts (``layout:<seed>``, never trained on) on which the four
    algorithms are evaluated too, one Table I each (beyond the paper)."""
    dense_train_steps: int | None = None
    """Env steps of TD3 and E2TD3 on the dense reward (first seed, the ``train`` settings with
    this ``total_steps``), for the second panel of the reward figure; None: no dense-reward
    trainings."""
    tune_max_success_drop: float | None = None
    """Beyond the paper: also tune with the constraint that a supervisor's success on the
    tuning episodes is at most this far below the unsupervised policy's
    (``tune-supervisor --max-success-drop``; stages ``tune_constrained`` and
    ``evaluate_constrained``). None: only the paper's unconstrained tuning."""


PRESETS: dict[str, Preset] = {
    "quick": Preset(
        train=dict(
            total_steps=60_000,  # enough for E2TD3 to reach goals with the fast learner
            prefill_steps=20_000,
            utd=0.25,
            num_envs=8,
            eval_every=10_000,
            eval_episodes=4,
            checkpoint_every=20_000,
            batch_size=128,
            # the recipe this preset was measured with (TrainConfig's defaults are since the
            # 30-minute recipe: docs/learning.md)
            n_step=1,
            lam_final=None,
            lam_decay_steps=None,
        ),
        tune_population=6,
        tune_generations=3,
        tune_episodes_per_eval=2,
        tune_eval_episodes=4,
        eval_steps=2_000,
        eval_envs=8,
        gif_frames=300,
    ),
    # The paper trained 60,000 episodes (~1.35e7 env steps, ~6 h on its machine); here the
    # budget is the recipe of the bundled E2TD3 policy (docs/learning.md), which beats DWA:
    # 480k env steps, lam 5 -> 0.5 over 220k steps after the pre-fill, then held. Here it
    # took about 96 min per training on one CPU thread, two at a time (docs/results/paper).
    "paper": Preset(
        train=dict(
            total_steps=480_000,
            prefill_steps=20_000,
            utd=0.5,
            num_envs=8,
            eval_every=20_000,
            eval_episodes=10,
            checkpoint_every=20_000,
            batch_size=128,
            lam_final=0.5,
            lam_decay_steps=220_000,
            n_step=1,
        ),
        tune_population=16,
        tune_generations=16,
        tune_episodes_per_eval=4,
        tune_eval_episodes=20,
        eval_steps=10_000,
        eval_envs=8,
        gif_frames=400,
        seeds=3,
        layouts=(7001, 7002, 7003),
        # A quarter of the sparse budget (two 26-min runs): enough to see both learn (E2TD3
        # reaches goals within 60k steps on the sparse reward), affordable beside 3 x 2 runs.
        dense_train_steps=120_000,
        # The paper's two objectives favour a supervisor that stays in SAFE (few switches,
        # few critical steps, few goals): one lost goal in the 4 tuning episodes at most.
        tune_max_success_drop=0.25,
    ),
}


@dataclass
class ReproduceConfig:
    """Train RL and RL+DWA, tune the supervisor, evaluate the four, write the report."""

    preset: Literal["quick", "paper"] = "quick"
    """Budgets: ``quick`` (about 4 min on 2 idle CPU cores, 8.4 beside a busy process) or
    ``paper`` (the bundled policy's training recipe, NSGA-II 16 x 16, 1e4 evaluation steps;
    about 96 min per training on one CPU thread, two at a time)."""
    out: Path = Path("out/reproduce")
    """Output folder; rerunning with the same folder continues a stopped run."""
    seed: int = 0
    """Seed of training, tuning and evaluation."""
    map: str = "hospital"
    """Map of every stage (``hospital``, ``empty_room``, ``layout:<seed>``, a YAML path)."""
    n_pedestrians: int = 12
    """People walking room to room."""
    torch_threads: int = 0
    """CPU threads for torch (0 = auto: one thread; :mod:`nav_core_trainer.threads`)."""
    device: str = "auto"
    """Torch device of the training (``auto``, ``cpu``, ``cuda``)."""
    progress: bool = True
    """Show progress bars."""
    jobs: int = 0
    """Parallel jobs: 0 = automatic (without ``ray``: one local process per CPU core, at most
    two, so the two trainings run at once; with ``ray``: cluster-sized); 1 = every stage in
    this process; N = local processes (tuning and evaluation spread over N)."""
    ray: str | None = None
    """``auto`` (start Ray on this machine) or a Ray cluster address (``host:6379``)."""
    until: str | None = None
    """Stop after this stage and write the report over what is done (it lists what is not);
    rerunning without it continues. None: every stage."""


def usable_cpu_count() -> int:
    """CPU cores this process may run on (its affinity mask where the OS has one)."""
    return (
        len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    )


def auto_jobs(jobs: int, ray: str | None) -> int:
    """``--jobs 0`` without Ray: one local process per usable core, at most 2 (the two
    trainings at once, one torch thread each; benchmarks/README.md, "Threads on a busy
    machine"); 1 on a one-core machine. Any other value, or Ray, as given."""
    if jobs != 0 or ray is not None:
        return jobs
    return max(1, min(2, usable_cpu_count()))
