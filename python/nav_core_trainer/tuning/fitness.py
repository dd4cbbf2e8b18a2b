"""Fitness of genomes: a generation's supervisors on the tuning episodes, serial or in jobs.

:func:`make_evaluator` gives NSGA-II its ``(k, 4) sigmas -> (k, 3)`` function (switches and
critical steps per episode, the objectives, and the success rate): one vector env in this
process, or the population cut into contiguous chunks, one job each (:func:`evaluate_chunk`),
with the same fitness values as the serial run. :func:`run_in_new_env` runs any parameter sets
with the tuning's noise and step cap (the baseline success and the before/after comparison).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nav_core.map_spec import resolve_map
from nav_core.supervisor import SupervisorParams
from nav_core_trainer.distributed import Job, split_evenly
from nav_core_trainer.tuning.behaviour_policy import make_policy, parse_policy
from nav_core_trainer.tuning.config import TuneConfig
from nav_core_trainer.tuning.episodes import EpisodeStats, PolicyFn, run_episodes
from nav_core_trainer.tuning.genome import params_from_genome

__all__ = [
    "evaluate_chunk",
    "make_evaluator",
    "make_tuning_env",
    "run_in_new_env",
    "unsupervised_success",
]


def make_tuning_env(cfg: TuneConfig, num_envs: int) -> Any:
    """A vector env of ``num_envs`` worlds on the tuning's map, split, crowd and step cap, with
    the behaviour policy's engine planner as its expert when the policy is a planner name, and
    the observation a learned policy reads (people rows, clearances)."""
    import nav_core
    from nav_core import controllers
    from nav_core.world import parse_overrides

    spec = parse_policy(cfg.policy)
    return nav_core.make_vector_env(
        num_envs,
        split=cfg.split,
        map=resolve_map(cfg.map),
        n_pedestrians=cfg.n_pedestrians,
        config=parse_overrides(cfg.world),
        task={"task.max_steps": cfg.max_steps, **controllers.env_task(spec)},
        **controllers.env_people(spec),
    )


# A worker process evaluates one chunk per generation: keep its env and policy between them
# (a hospital env takes a while to build). Keyed by everything that shapes them.
_WORKER_CACHE: dict[tuple[Any, ...], Any] = {}


def _cached(key: tuple[Any, ...], build: Callable[[], Any]) -> Any:
    """``build()``, kept under ``key`` for the next chunk (the oldest of 8 dropped)."""
    if key not in _WORKER_CACHE:
        if len(_WORKER_CACHE) >= 8:
            _WORKER_CACHE.pop(next(iter(_WORKER_CACHE)))
        _WORKER_CACHE[key] = build()
    return _WORKER_CACHE[key]


def _genome_fitness(
    stats: Sequence[EpisodeStats], person_contact_weight: float = 0.0
) -> np.ndarray:
    """``(k, 3)``: switches and critical steps per episode (the objectives), success rate.
    ``person_contact_weight`` > 0: the second objective also counts each person-contact step
    as that many critical steps (``TuneConfig.person_contact_weight``)."""
    w = float(person_contact_weight)
    return np.array(
        [
            [
                s.switches.mean(),
                s.critical.mean() + w * s.person_contacts.mean() if w > 0 else s.critical.mean(),
                s.success.mean(),
            ]
            for s in stats
        ],
        np.float64,
    )


def evaluate_chunk(cfg: TuneConfig, x: np.ndarray, first: int) -> np.ndarray:
    """Fitness ``(k, 3)`` of the genomes ``x`` (``(k, 4)``), individuals ``first..first+k-1``.

    One job of a distributed generation: the same episodes, noise and policy rows as those
    individuals get in the serial run's single vector env.
    """
    n_ep = cfg.episodes_per_eval  # (the job runner sized RAYON_NUM_THREADS to the job's CPUs)
    env_key = (cfg.map, cfg.split, cfg.n_pedestrians, tuple(cfg.world), cfg.max_steps,
               len(x) * n_ep)  # fmt: skip
    env = _cached(("env", *env_key), lambda: make_tuning_env(cfg, len(x) * n_ep))
    policy = _cached(("policy", cfg.policy, first * n_ep),
                     lambda: make_policy(cfg.policy, first_row=first * n_ep))  # fmt: skip
    stats = run_episodes(
        env,
        [params_from_genome(row, cfg.command_horizon, cfg.people_ttc) for row in x],
        [cfg.seed + e for e in range(n_ep)],
        policy,
        action_noise=cfg.action_noise,
        max_steps=cfg.max_steps,
        noise_seed=cfg.seed,
    )
    return _genome_fitness(stats, cfg.person_contact_weight)


def _for_workers(cfg: TuneConfig) -> TuneConfig:
    """``cfg`` with its file paths absolute: a worker may run in another folder."""
    # a registered name means the same everywhere; a folder is made absolute
    named = parse_policy(cfg.policy).planner is not None
    policy = cfg.policy if named else str(Path(cfg.policy).resolve())
    is_file = cfg.map.endswith((".yaml", ".yml"))
    return dataclasses.replace(cfg, policy=policy, map=str(Path(cfg.map).resolve()) if is_file
                               else cfg.map)  # fmt: skip


def make_evaluator(cfg: TuneConfig, policy: PolicyFn, backend: Any) -> Callable[[np.ndarray], Any]:
    """NSGA-II's fitness function, serial or in jobs: ``(k, 4)`` sigmas -> ``(k, 3)`` switches
    and critical steps per episode (the objectives) and the success rate."""
    if backend.parallel:
        cpus = float(max(cfg.workers, 1))
        chunks = backend.capacity(cpus)
        job_cfg = _for_workers(cfg)

        def in_jobs(x: np.ndarray) -> np.ndarray:
            # each chunk's individuals (hence world rows) are fixed before anything runs
            jobs = [
                Job(f"tune-{r.start}-{r.stop - 1}", evaluate_chunk, (job_cfg, x[r], r.start), cpus)
                for r in split_evenly(len(x), chunks)
            ]
            return np.concatenate([d.value for d in backend.run(jobs)])

        return in_jobs

    episode_seeds = [cfg.seed + e for e in range(cfg.episodes_per_eval)]
    env = make_tuning_env(cfg, cfg.population * cfg.episodes_per_eval)

    def here(x: np.ndarray) -> np.ndarray:
        sets: list[SupervisorParams | None] = [
            params_from_genome(row, cfg.command_horizon, cfg.people_ttc) for row in x
        ]
        if len(sets) < cfg.population:  # pymoo may drop duplicates: pad, ignore the extras
            sets += [sets[0]] * (cfg.population - len(sets))
        stats = run_episodes(
            env,
            sets,
            episode_seeds,
            policy,
            action_noise=cfg.action_noise,
            max_steps=cfg.max_steps,
            noise_seed=cfg.seed,
        )
        return _genome_fitness(stats, cfg.person_contact_weight)[: len(x)]

    return here


def run_in_new_env(
    cfg: TuneConfig, sets: list[SupervisorParams | None], seeds: list[int], policy: PolicyFn
) -> list[EpisodeStats]:
    """``sets`` (None: no supervisor) on episodes ``seeds`` with the tuning's noise and cap,
    in an env made for them."""
    env = make_tuning_env(cfg, len(sets) * len(seeds))
    return run_episodes(
        env,
        sets,
        seeds,
        policy,
        action_noise=cfg.action_noise,
        max_steps=cfg.max_steps,
        noise_seed=cfg.seed,
    )


def unsupervised_success(cfg: TuneConfig, policy: PolicyFn) -> float:
    """Success rate of the behaviour policy without a supervisor on the tuning episodes (the
    same episodes, noise and step cap as every individual)."""
    seeds = [cfg.seed + e for e in range(cfg.episodes_per_eval)]
    return float(run_in_new_env(cfg, [None], seeds, policy)[0].success.mean())
