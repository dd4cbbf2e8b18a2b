"""The options of a tuning run (:class:`TuneConfig`), their validation and their JSON form."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nav_core.errors import ConfigError, NavCoreError
from nav_core.files import atomic_write
from nav_core.map_spec import resolve_map
from nav_core.supervisor import SupervisorParams
from nav_core_trainer.distributed import check_options
from nav_core_trainer.tuning.behaviour_policy import parse_policy

__all__ = ["TuneConfig", "config_dict", "validate", "write_json"]


@dataclass
class TuneConfig:
    """NSGA-II tuning of the supervisor sigmas (paper: 16 individuals x 16 generations)."""

    policy: str = "dwa"
    """Behaviour policy, a spec of the controller registry (``nav_core.controllers``) without
    ``+supervisor``: ``dwa`` (the env's expert action), ``e2td3`` / ``rl+dwa`` (the bundled
    E2TD3 actor) or the folder of an exported actor (``actor.pt2`` + ``policy.json``, written by
    ``nav-core train``)."""
    action_noise: float = 0.3
    """Std of the Gaussian noise added to the policy's action, in units of the action
    half-range (1 m/s, 1.5 rad/s): the paper's "policy plus randomised actions"."""
    generations: int = 16
    """NSGA-II generations (the first evaluates the random initial population)."""
    population: int = 16
    """Individuals per generation (also offspring per generation)."""
    episodes_per_eval: int = 2
    """Episodes averaged into each fitness value (>= 2: one episode is too noisy)."""
    max_steps: int = 400
    """Step cap of an episode (0.1 s per step); reaching it is a timeout."""
    split: str = "train"
    """Route split of the tuning episodes: ``train``, ``test`` or ``all``."""
    map: str = "hospital"
    """Map: ``hospital``, ``empty_room``, ``layout:<seed>`` or a map_server YAML path."""
    n_pedestrians: int = 12
    """People walking room to room in every world."""
    world: tuple[str, ...] = ()
    """Engine setting overrides of every tuning world, as KEY=VALUE (names of
    ``nav_core.default_config()``): e.g. the crowd that reacts to the robot,
    ``--world crowd.reaction.scared=0.1 crowd.kind.staff=0.2``."""
    seed: int = 0
    """Seeds NSGA-II and the episodes (episode e uses env seed ``seed + e``)."""
    eval_episodes: int = 20
    """Held-out episodes for before_after.json (default vs chosen params; 0 skips it)."""
    max_success_drop: float | None = None
    """None: the paper's problem (two objectives, no constraint). A number in [0, 1]: also
    the constraint that an individual's success rate on the tuning episodes is at most this
    far below the unsupervised policy's on the same episodes; NSGA-II ranks feasible
    individuals first and the knee is chosen among them (the paper's two objectives reward a
    supervisor that stays in SAFE and so reaches few goals within the step cap)."""
    command_horizon: float = 0.0
    """[s] 0: the paper's supervisor. > 0: tune the action-aware supervisor (SAFE only where
    the policy's command, followed this long, closes in; ``SupervisorParams.command_horizon``),
    which the chosen ``supervisor.json`` then carries."""
    people_ttc: float = 0.0
    """[s] 0: the supervisor treats people as any obstacle. > 0: tune the people-aware
    supervisor (it also yields while the policy's command would reach a person sooner than
    this; ``SupervisorParams.people_ttc``, docs/social.md), which the chosen
    ``supervisor.json`` then carries."""
    person_contact_weight: float = 0.0
    """0: the paper's objectives. > 0: the second objective (critical steps per episode) also
    counts each step touching a person as this many critical steps, so that NSGA-II weighs
    person contacts (docs/social.md)."""
    out: Path = Path("runs/tune")
    """Output folder (resumed when it holds a checkpoint of the same config)."""
    workers: int = 0
    """CPU threads: sets RAYON_NUM_THREADS (world stepping; only effective before the first
    world is stepped in this process), and the CPUs each job declares with ``jobs`` / ``ray``
    (0 = library defaults, 1 per job). A learned policy always runs on one torch thread (its
    actions must not depend on the thread count)."""
    jobs: int = 0
    """Parallel fitness jobs per generation: 0 or 1 = one vector env in this process; N = the
    population split over N local processes; with ``ray``, 0 = one job per cluster CPU."""
    ray: str | None = None
    """``auto`` (start Ray on this machine) or a Ray cluster address (``host:6379``)."""
    progress: bool = True
    """Show a tqdm progress bar over generations."""


def _check_int(name: str, value: object, lo: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise ConfigError(f"TuneConfig.{name} must be an integer >= {lo}, got {value!r}")


def validate(cfg: TuneConfig) -> None:
    """Raise ConfigError naming the first invalid field of ``cfg`` and its valid values."""
    _check_int("generations", cfg.generations, 1)
    _check_int("population", cfg.population, 2)
    _check_int("episodes_per_eval", cfg.episodes_per_eval, 2)
    _check_int("max_steps", cfg.max_steps, 1)
    _check_int("n_pedestrians", cfg.n_pedestrians, 0)
    _check_int("eval_episodes", cfg.eval_episodes, 0)
    _check_int("workers", cfg.workers, 0)
    _check_int("seed", cfg.seed, 0)
    check_options(cfg.jobs, cfg.ray)
    drop = cfg.max_success_drop
    if drop is not None and (
        isinstance(drop, bool) or not isinstance(drop, int | float) or not 0.0 <= drop <= 1.0
    ):
        raise ConfigError(
            f"TuneConfig.max_success_drop must be None or a success-rate drop in [0, 1] "
            f"(e.g. 0.25), got {drop!r}"
        )
    noise = cfg.action_noise
    if (
        isinstance(noise, bool)
        or not isinstance(noise, int | float)
        or not (math.isfinite(noise) and noise >= 0)
    ):
        raise ConfigError(
            f"TuneConfig.action_noise must be a finite number >= 0 (std in action half-ranges, "
            f"e.g. 0.3), got {noise!r}"
        )
    try:
        SupervisorParams(command_horizon=cfg.command_horizon)
    except ConfigError as err:
        raise ConfigError(f"TuneConfig.command_horizon: {err}") from None
    try:
        SupervisorParams(people_ttc=cfg.people_ttc)
    except ConfigError as err:
        raise ConfigError(f"TuneConfig.people_ttc: {err}") from None
    weight = cfg.person_contact_weight
    if (
        isinstance(weight, bool)
        or not isinstance(weight, int | float)
        or not (math.isfinite(weight) and 0 <= weight <= 1e3)
    ):
        raise ConfigError(
            f"TuneConfig.person_contact_weight must be a number in [0, 1000] (critical steps "
            f"per person-contact step, e.g. 10), got {weight!r}"
        )
    if cfg.split not in ("train", "test", "all"):
        raise ConfigError(f"TuneConfig.split must be 'train', 'test' or 'all', got {cfg.split!r}")
    parse_policy(cfg.policy)
    try:  # (cached: the tuning's envs read it again)
        resolve_map(cfg.map)
    except NavCoreError as err:
        raise ConfigError(f"TuneConfig.map {cfg.map!r}: {err}") from None
    if cfg.world:
        _check_world(cfg)


def _check_world(cfg: TuneConfig) -> None:
    """The engine checks every override's name and range on a one-world env, before any run."""
    import nav_core
    from nav_core.world import parse_overrides

    try:
        nav_core.make_vector_env(1, map=resolve_map(cfg.map), n_pedestrians=cfg.n_pedestrians,
                                 config=parse_overrides(cfg.world)).close()  # fmt: skip
    except (NavCoreError, ValueError) as err:
        raise ConfigError(f"TuneConfig.world: {err}") from None


def write_json(path: Path, obj: Any) -> None:
    """``obj`` as indented JSON, written atomically (the tuner's JSON files)."""
    atomic_write(path, json.dumps(obj, indent=2) + "\n")


def config_dict(cfg: TuneConfig) -> dict[str, Any]:
    """``cfg`` as JSON-ready values (``config.json``, and the checkpoint's copy a resume
    compares with)."""
    d = dataclasses.asdict(cfg)
    d["out"] = str(cfg.out)
    d["world"] = list(cfg.world)
    return d
