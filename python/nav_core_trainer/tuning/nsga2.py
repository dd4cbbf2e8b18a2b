"""NSGA-II over the sigmas with pymoo, one checkpointed generation at a time.

:class:`SupervisorProblem` is the pymoo problem (two objectives, optionally the success
constraint), :class:`ClipToBounds` keeps every sigma inside the tuning bounds after variation,
and :func:`run_generations` runs ask/tell from the last checkpoint (or the start) to the
configured number of generations, writing ``checkpoint.pkl`` after every one.
"""

from __future__ import annotations

import pickle
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.config import Config as PymooConfig
from pymoo.core.problem import Problem
from pymoo.core.repair import Repair
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM

from nav_core.errors import ConfigError, NavCoreError
from nav_core.files import atomic_write
from nav_core.supervisor import SIGMA_TUNING_BOUNDS
from nav_core_trainer.tuning.config import TuneConfig, config_dict, write_json
from nav_core_trainer.tuning.episodes import PolicyFn
from nav_core_trainer.tuning.fitness import unsupervised_success
from nav_core_trainer.tuning.genome import SIGMA_NAMES

PymooConfig.warnings["not_compiled"] = False  # pymoo prints a notice otherwise

__all__ = [
    "CHECKPOINT",
    "CROSSOVER_ETA",
    "MUTATION_ETA",
    "ClipToBounds",
    "SupervisorProblem",
    "run_generations",
]

MUTATION_ETA = 20.0
"""Polynomial-mutation distribution index: mean step 1/(eta+2) of the range (~0.066)."""
CROSSOVER_ETA = 15.0
"""SBX distribution index (pymoo's NSGA-II default)."""


CHECKPOINT = "checkpoint.pkl"
"""The algorithm's state after the last finished generation, in the output folder."""
# Config fields that may differ when resuming (they do not change what is evaluated).
_RESUMABLE = ("generations", "out", "workers", "progress", "eval_episodes", "jobs", "ray")


class ClipToBounds(Repair):  # type: ignore[misc]
    """Clip every sigma into SIGMA_TUNING_BOUNDS after crossover and mutation."""

    def _do(self, problem: Any, X: np.ndarray, **kwargs: Any) -> np.ndarray:
        return np.clip(X, *SIGMA_TUNING_BOUNDS)


class SupervisorProblem(Problem):  # type: ignore[misc]
    """4 sigmas in SIGMA_TUNING_BOUNDS -> (switches, critical) per episode, both minimised;
    with a ``success_floor``, also the constraint success rate >= floor (pymoo's ``G <= 0``).

    ``evaluate_batch`` (``(k, 4) -> (k, 3)``, the third column the success rate) does the
    work; it holds the Rust env, so it is not pickled with the checkpoint and is attached
    again on resume.
    """

    def __init__(
        self,
        evaluate_batch: Callable[[np.ndarray], np.ndarray] | None = None,
        success_floor: float | None = None,
    ) -> None:
        lo, hi = SIGMA_TUNING_BOUNDS
        n_ieq = 0 if success_floor is None else 1
        super().__init__(n_var=4, n_obj=2, n_ieq_constr=n_ieq, xl=np.full(4, lo), xu=np.full(4, hi))
        self.evaluate_batch = evaluate_batch
        self.success_floor = success_floor

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        if self.evaluate_batch is None:
            raise NavCoreError("SupervisorProblem has no evaluator attached")
        res = self.evaluate_batch(np.clip(x, *SIGMA_TUNING_BOUNDS))
        out["F"] = res[:, :2]
        out["success"] = res[:, 2]
        floor = getattr(self, "success_floor", None)  # (checkpoints from before the option)
        if floor is not None:
            out["G"] = floor - res[:, 2:3]

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["evaluate_batch"] = None
        return state


def _build_algorithm(
    cfg: TuneConfig, evaluate: Callable[[np.ndarray], np.ndarray], success_floor: float | None
) -> Any:
    """NSGA-II (SBX eta 15, PM eta 20, clipping repair), set up for ask/tell."""
    algorithm = NSGA2(
        pop_size=cfg.population,
        crossover=SBX(eta=CROSSOVER_ETA, prob=0.9),
        mutation=PM(eta=MUTATION_ETA),
        repair=ClipToBounds(),
        eliminate_duplicates=True,
    )
    algorithm.setup(
        SupervisorProblem(evaluate, success_floor),
        termination=("n_gen", 10**9),
        seed=cfg.seed,
        verbose=False,
    )
    return algorithm


def _generation_summary(gen: int, f: np.ndarray, success: np.ndarray) -> dict[str, Any]:
    """One ``history.json`` row: the generation's objective means, stds and bests."""
    return {
        "generation": gen,
        "evaluated": int(f.shape[0]),
        "success_mean": float(success.mean()),
        "switches_mean": float(f[:, 0].mean()),
        "switches_std": float(f[:, 0].std()),
        "critical_mean": float(f[:, 1].mean()),
        "critical_std": float(f[:, 1].std()),
        "switches_best": float(f[:, 0].min()),
        "critical_best": float(f[:, 1].min()),
    }


def _load_checkpoint(cfg: TuneConfig) -> dict[str, Any] | None:
    """The state in ``cfg.out``'s checkpoint (None without one); ConfigError where it is
    unreadable or was made with settings that change what is evaluated."""
    path = cfg.out / CHECKPOINT
    if not path.is_file():
        return None
    try:
        state = pickle.loads(path.read_bytes())
    except Exception as e:
        raise ConfigError(
            f"cannot read the tuning checkpoint {str(path)!r} ({e}); delete it to start over"
        ) from e
    mine = {k: v for k, v in config_dict(cfg).items() if k not in _RESUMABLE}
    theirs = {k: v for k, v in state["config"].items() if k not in _RESUMABLE}
    theirs.setdefault("command_horizon", 0.0)  # checkpoints from before the option
    theirs.setdefault("people_ttc", 0.0)  # (and the people-aware ones)
    theirs.setdefault("person_contact_weight", 0.0)
    theirs.setdefault("world", [])
    if mine != theirs:
        diff = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
        raise ConfigError(
            f"{str(cfg.out)!r} holds a tuning run with a different config ({diff}: "
            f"{ {k: theirs.get(k) for k in diff} }); use another --out or the same settings"
        )
    return state


def run_generations(
    cfg: TuneConfig, evaluate: Callable[[np.ndarray], np.ndarray], policy: PolicyFn, tqdm: Any
) -> tuple[dict[str, Any], list[dict[str, Any]], list[dict[str, Any]]]:
    """NSGA-II from the checkpoint (or the start) to ``cfg.generations``; the run's
    constraint (``success_floor``, None without one), history, archive."""
    state = _load_checkpoint(cfg)
    if state is None:
        constraint: dict[str, Any] = {"success_floor": None}
        if cfg.max_success_drop is not None:
            base = unsupervised_success(cfg, policy)
            constraint = {
                "unsupervised_success": base,
                "max_success_drop": cfg.max_success_drop,
                "success_floor": base - cfg.max_success_drop,
            }
        algorithm = _build_algorithm(cfg, evaluate, constraint["success_floor"])
        state = {
            "config": config_dict(cfg),
            "constraint": constraint,
            "generation": 0,
            "history": [],
            "archive": [],
        }
        write_json(cfg.out / "config.json", state["config"])
    else:
        algorithm = state["algorithm"]
        algorithm.problem.evaluate_batch = evaluate
    history: list[dict[str, Any]] = state["history"]
    archive: list[dict[str, Any]] = state["archive"]

    start = int(state["generation"])
    bar = tqdm(
        total=cfg.generations,
        initial=min(start, cfg.generations),
        desc="NSGA-II",
        unit="gen",
        disable=not cfg.progress,
    )
    for gen in range(start + 1, cfg.generations + 1):
        t0 = time.perf_counter()
        pop = algorithm.ask()
        algorithm.evaluator.eval(algorithm.problem, pop)
        algorithm.tell(infills=pop)
        x, f, success = pop.get("X"), pop.get("F"), pop.get("success")
        history.append(
            {**_generation_summary(gen, f, success), "seconds": time.perf_counter() - t0}
        )
        for xi, fi, si in zip(x, f, success, strict=True):
            archive.append(
                {
                    "generation": gen,
                    **dict(zip(SIGMA_NAMES, map(float, xi), strict=True)),
                    "switches": float(fi[0]),
                    "critical": float(fi[1]),
                    "success": float(si),
                }
            )
        state.update(algorithm=algorithm, generation=gen)
        atomic_write(cfg.out / CHECKPOINT, pickle.dumps(state))
        bar.update(1)
        bar.set_postfix(switches=f"{f[:, 0].mean():.2f}", critical=f"{f[:, 1].mean():.1f}")
    bar.close()
    return state.get("constraint", {"success_floor": None}), history, archive
