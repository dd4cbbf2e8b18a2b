"""The configuration of one training run: :class:`TrainConfig`, its checks, and its JSON form
(the run folder's ``config.json``, which a resumed run must match)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch

from nav_core.errors import ConfigError
from nav_core_trainer.learning.agent import AgentHyperparams, resolve_device

__all__ = [
    "RESUME_FREE",
    "TrainConfig",
    "config_differences",
    "config_json",
    "env_kwargs",
    "env_settings",
    "export_extra",
    "upgrade_config_json",
    "validate",
]


@dataclass
class TrainConfig:
    """Configuration of one TD3 / E2TD3 training run."""

    algo: Literal["td3", "e2td3"] = "e2td3"
    """``e2td3``: expert-noise pre-fill + ``agent.lam`` * MSE to the expert; ``td3``: plain TD3
    (``agent.lam`` is then 0)."""
    reward: Literal["sparse", "dense"] = "sparse"
    """Reward function of the env: (2) sparse waypoint bonus or (1) dense progress."""
    total_steps: int = 200_000
    """Env steps to train for, summed over all vector envs. The defaults of this and the
    other learning fields are the 30-minute recipe (docs/learning.md): about 30 minutes on one
    CPU thread, beating DWA on held-out routes in each measured seed."""
    seed: int = 0
    """Master seed: network init, noise, replay sampling and env resets all derive from it."""
    num_envs: int = 8
    """Number of envs stepped together (one replay stream each)."""
    out: Path = Path("runs")
    """Parent folder of run directories."""
    run_dir: Path | None = None
    """Exact run directory to resume (default: the newest matching run in ``out``)."""
    resume: bool = False
    """Continue a run from its latest checkpoint (same config, ``total_steps`` may grow)."""
    prefill_steps: int = 20_000
    """Env steps before learning starts: expert + noise (e2td3) or uniform actions (td3)."""
    expert_noise_std: float = 0.2
    """Std of the Gaussian noise added to the expert during the e2td3 pre-fill (normalised)."""
    lam_final: float | None = 0.5
    """If set, ``agent.lam`` decays linearly from its value at the first RL update to this value
    at ``total_steps`` (or after ``lam_decay_steps``), as the critic matures; None keeps it
    fixed (``--lam-final None``)."""
    lam_decay_steps: int | None = 100_000
    """With ``lam_final``: env steps after the pre-fill over which ``lam`` decays, then held at
    ``lam_final`` (None: until ``total_steps``)."""
    warm_start_bc_steps: int = 3_000
    """e2td3: behaviour-cloning steps of the actor on the pre-fill before any RL update (and
    again after the DAgger collection); 0 disables. Ignored for td3."""
    dagger_steps: int = 0
    """e2td3: env steps driven by the cloned actor (exploration noise on, no RL updates) after
    the first cloning; their states carry DWA's labels, and cloning runs again on everything.
    Ignored for td3."""
    warm_start_critic_steps: int = 1_000
    """e2td3: critic-only TD steps toward the cloned actor's value before the first RL update;
    0 disables. Ignored for td3."""
    exploration_noise: float = 0.1
    """Std of the exploration noise, normalised units (0.1 = 0.1 * half-range per dim)."""
    agent: AgentHyperparams = field(default_factory=AgentHyperparams)
    """The agent's hyper-parameters; the trainer adds the env's action bounds and costmap size,
    the device and a seed."""
    batch_size: int = 128
    """Mini-batch size."""
    n_step: int = 3
    """Rewards summed into each TD target (n-step returns, cut at episode ends; the replay
    buffer's module doc); 1 is TD3's one-step target."""
    buffer_size: int = 200_000
    """Replay capacity [rows]; 60x60 costmaps take 3639 bytes per row."""
    utd: float = 0.5
    """Gradient updates per env step (update-to-data ratio)."""
    eval_every: int = 20_000
    """Env steps between evaluations on the held-out ``test`` split (0 = only at the end)."""
    eval_episodes: int = 10
    """Episodes per evaluation (one per eval env, deterministic policy)."""
    checkpoint_every: int = 20_000
    """Env steps between periodic checkpoints (each also resets all envs, see module doc)."""
    device: str = "auto"
    """Torch device: ``auto`` (cuda if available, else cpu), ``cpu``, ``cuda``, ``cuda:1``."""
    torch_threads: int = 0
    """CPU threads for torch (0 = auto: one thread, which holds up on a busy machine;
    :mod:`nav_core_trainer.threads`)."""
    map: str | None = None
    """Env map: None (built-in hospital), ``empty_room``, a map file path, or a layout seed."""
    n_pedestrians: int = 12
    """Pedestrians in each env."""
    expert: str = "dwa"
    """The planner E2TD3 pre-fills with and pulls the actor toward: an ``expert`` name of the
    controller registry (``dwa``, ``dwa_social`` with the people cost, ``mppi``, ...;
    ``nav-core evaluate --help`` lists them). Its task settings apply to the training and
    held-out envs; for ``td3`` it only fills ``mse_expert_pct``."""
    world: tuple[str, ...] = ()
    """Engine setting overrides of the training and held-out worlds, as KEY=VALUE (names of
    ``nav_core.default_config()``): e.g. ``--world crowd.reaction.scared=0.2``."""
    task: tuple[str, ...] = ()
    """Task setting overrides of the training and held-out envs, as KEY=VALUE, over the
    expert's: e.g. ``--task social.intrusion_weight=10`` (the social reward term,
    docs/social.md). The evaluation tables report the default reward whatever this says."""
    people_source: Literal["none", "tracker", "ground_truth"] = "none"
    """People in what the policy sees: ``tracker`` (the lidar people tracker's tracks, as a
    robot gets them), ``ground_truth`` (the simulator's, an ablation) or ``none`` (the
    costmap only). The networks then read the ``people`` rows (``fast`` network only;
    docs/tracking.md)."""
    people_k: int = 6
    """Rows of the ``people`` observation (the nearest people) with ``people_source``."""
    clearance_sectors: int = 0
    """The ``clearance`` observation: per sector around the robot, the footprint distance to
    the nearest scan return, finer than the costmap's cells (``nav_core.clearance``; 0: none,
    else 4..64 sectors; ``fast`` network only; docs/learning.md)."""
    speed_limit_margin: float = 0.0
    """> 0: the actor's last layer limits its linear speed to one it can brake from before
    the nearest return ahead (or behind) less this margin [m], from the clearances (needs
    ``clearance_sectors`` >= 16; ``nav_core_trainer.learning.speed_limit``). 0: no limit."""
    randomize: Path | None = None
    """Domain randomisation: a YAML file of per-episode perturbation ranges for the training
    envs (``nav_core.perturbations``, docs/robustness.md; the held-out evaluation stays
    nominal). None trains in the perfect simulator."""
    max_minutes: float = 0.0
    """Stop after this many minutes of training wall time (0: no limit; ``total_steps`` still
    bounds the run). A run stopped by its clock ends as a finished one does (evaluation,
    checkpoint, export); where it stops depends on the machine's speed."""
    snapshot_minutes: float = 0.0
    """Export the actor to ``snapshots/<step>/`` every this many minutes of training wall time
    (0: never): the points of a wall-time learning curve (``tools/wall_time_curves.py``). The
    clock leaves out the time of the exports themselves."""
    log_every: int = 1_000
    """Env steps between TensorBoard writes of the training losses."""
    progress: bool = True
    """Show a tqdm progress bar."""


def _device_problem(device: str) -> str | None:
    """Why ``device`` cannot run the networks here (None: it can): checked before the run
    folder is made, not at the first tensor moved there."""
    try:
        dev = resolve_device(device)
    except (RuntimeError, TypeError) as err:
        return f"device must be auto, cpu, cuda or cuda:<index>, got {device!r} ({err})"
    if dev.type != "cuda":
        return None
    if not torch.cuda.is_available():
        return f"device {device!r} needs a CUDA GPU and torch sees none; use --device cpu or auto"
    if dev.index is not None and dev.index >= torch.cuda.device_count():
        return (
            f"device {device!r}: torch sees {torch.cuda.device_count()} CUDA GPU(s), "
            f"cuda:0 to cuda:{torch.cuda.device_count() - 1}"
        )
    return None


def validate(cfg: TrainConfig) -> None:
    """Raise a :class:`ConfigError` naming every invalid field of ``cfg`` (before any file is
    written)."""
    problems = []
    if cfg.algo not in ("td3", "e2td3"):
        problems.append(f"algo must be 'td3' or 'e2td3', got {cfg.algo!r}")
    if cfg.reward not in ("sparse", "dense"):
        problems.append(f"reward must be 'sparse' or 'dense', got {cfg.reward!r}")
    for name in (
        "total_steps",
        "num_envs",
        "batch_size",
        "buffer_size",
        "eval_episodes",
        "checkpoint_every",
        "log_every",
    ):
        if getattr(cfg, name) < 1:
            problems.append(f"{name} must be >= 1, got {getattr(cfg, name)}")
    for name in (
        "prefill_steps",
        "eval_every",
        "torch_threads",
        "utd",
        "expert_noise_std",
        "exploration_noise",
        "warm_start_bc_steps",
        "dagger_steps",
        "warm_start_critic_steps",
        "max_minutes",
        "snapshot_minutes",
    ):
        if not np.isfinite(getattr(cfg, name)):  # NaN passes every comparison below
            problems.append(f"{name} must be a finite number, got {getattr(cfg, name)}")
        elif getattr(cfg, name) < 0:
            problems.append(f"{name} must be >= 0, got {getattr(cfg, name)}")
    if cfg.lam_final is not None and not np.isfinite(cfg.lam_final):
        problems.append(f"lam_final must be a finite number, got {cfg.lam_final}")
    elif cfg.lam_final is not None and cfg.lam_final < 0:
        problems.append(f"lam_final must be >= 0, got {cfg.lam_final}")
    if isinstance(cfg.seed, bool) or not isinstance(cfg.seed, int) or not 0 <= cfg.seed < 2**63:
        problems.append(f"seed must be an integer in [0, 2**63), got {cfg.seed!r}")
    device_problem = _device_problem(cfg.device)
    if device_problem:
        problems.append(device_problem)
    if not 1 <= cfg.n_step <= 64:
        problems.append(f"n_step must be in [1, 64], got {cfg.n_step}")
    if cfg.lam_decay_steps is not None and cfg.lam_decay_steps <= 0:
        problems.append(f"lam_decay_steps must be > 0, got {cfg.lam_decay_steps}")
    problems += _env_problems(cfg)
    if cfg.people_source not in ("none", "tracker", "ground_truth"):
        problems.append(
            f"people_source must be none, tracker or ground_truth, got {cfg.people_source!r}"
        )
    elif cfg.people_source != "none":
        if not 1 <= cfg.people_k <= 64:
            problems.append(f"people_k must be in [1, 64], got {cfg.people_k}")
        if cfg.agent.network != "fast":
            problems.append("people_source needs agent.network fast (the people input)")
    if cfg.clearance_sectors:
        from nav_core.clearance import check_sectors

        try:
            check_sectors(cfg.clearance_sectors)
        except ConfigError as err:
            problems.append(str(err))
        if cfg.agent.network != "fast":
            problems.append("clearance_sectors needs agent.network fast (the clearance input)")
    if cfg.speed_limit_margin:
        from nav_core_trainer.learning.speed_limit import MIN_SECTORS

        if not 0.0 < cfg.speed_limit_margin <= 0.5:
            problems.append(
                f"speed_limit_margin must be 0 (off) or in (0, 0.5] m, got {cfg.speed_limit_margin}"
            )
        if cfg.clearance_sectors < MIN_SECTORS:
            problems.append(
                f"speed_limit_margin needs clearance_sectors >= {MIN_SECTORS} (the limit reads "
                f"them), got {cfg.clearance_sectors}"
            )
    if cfg.randomize is not None:
        from nav_core.perturbations import load_randomization

        try:
            load_randomization(cfg.randomize)
        except ConfigError as err:
            problems.append(f"randomize: {err}")
    problems += [f"agent.{problem}" for problem in cfg.agent.problems()]
    if problems:
        raise ConfigError("invalid TrainConfig: " + "; ".join(problems))


def env_settings(cfg: TrainConfig) -> dict[str, Any]:
    """The ``config`` (engine overrides) and ``task`` (the expert's settings, then
    ``cfg.task``) keyword arguments of the run's envs."""
    from nav_core import controllers
    from nav_core.world import parse_overrides

    experts = [n for n, p in controllers.PLANNERS.items() if p.kind == "expert"]
    if cfg.expert.strip().lower() not in experts:
        raise ConfigError(f"expert must be one of {', '.join(experts)}, got {cfg.expert!r}")
    spec = controllers.parse(cfg.expert, kinds=("expert",))
    task = {**controllers.env_task(spec), **parse_overrides(cfg.task)}
    return {"config": parse_overrides(cfg.world), "task": task}


def env_kwargs(cfg: TrainConfig) -> dict[str, Any]:
    """The ``make_vector_env`` keyword arguments of the run's envs but the split and seed: the
    reward, map and crowd, the expert's and the given settings, and the observation's extra
    keys (people rows, clearances)."""
    kw: dict[str, Any] = dict(reward=cfg.reward, map=cfg.map, n_pedestrians=cfg.n_pedestrians)
    if cfg.world or cfg.task or cfg.expert != "dwa":  # the expert's and the given settings
        kw.update(env_settings(cfg))
    if cfg.people_source != "none":  # the people rows in the observation
        kw.update(people_source=cfg.people_source, people_k=cfg.people_k)
    if cfg.clearance_sectors:  # the clearances in the observation
        kw.update(clearance_sectors=cfg.clearance_sectors)
    return kw


def speed_limit(cfg: TrainConfig, settings: Mapping[str, float]) -> dict[str, float]:
    """The actor's speed limit (``SpeedLimitSettings`` fields) for a run whose env has these
    engine ``settings`` (footprint, braking, period); ``{}`` without one."""
    if not cfg.speed_limit_margin:
        return {}
    return {
        "radius": float(settings["robot.radius"]),
        "accel": float(settings["robot.acc_v"]),
        "period": float(settings["timing.control_period"]),
        "margin": float(cfg.speed_limit_margin),
    }


def _env_problems(cfg: TrainConfig) -> list[str]:
    """Why the expert, world or task settings cannot build an env (the engine checks every
    name and range on a one-world env, before any file is written)."""
    try:
        settings = env_settings(cfg)
    except ConfigError as err:
        return [f"expert/world/task: {err}"]
    if not (cfg.world or cfg.task or cfg.expert != "dwa"):
        return []
    from nav_core.env import make_vector_env
    from nav_core.errors import NavCoreError
    from nav_core.map_spec import resolve_map

    try:
        make_vector_env(1, map=resolve_map(cfg.map), n_pedestrians=cfg.n_pedestrians,
                        **settings).close()  # fmt: skip
    except (NavCoreError, ValueError) as err:
        return [f"expert/world/task: {err}"]
    return []


def export_extra(cfg: TrainConfig) -> dict[str, Any]:
    """What an exported policy's ``policy.json`` records of the run that trained it."""
    extra: dict[str, Any] = {"algo": cfg.algo, "reward": cfg.reward, "seed": cfg.seed}
    if cfg.world or cfg.task or cfg.expert != "dwa":  # older exports: DWA, default settings
        extra.update(expert=cfg.expert, world=list(cfg.world), task=list(cfg.task))
    if cfg.people_source != "none":
        extra["people_source"] = cfg.people_source
    if cfg.randomize is not None:  # the ranges themselves: the file may not travel with it
        from nav_core.perturbations import load_randomization

        ranges = load_randomization(cfg.randomize)
        extra["randomize"] = {key: [lo, hi] for key, (lo, hi) in ranges.items()}
    return extra


def config_json(cfg: TrainConfig) -> dict[str, Any]:
    """``cfg`` as the JSON object of the run folder's ``config.json``: the agent's settings
    nested under ``"agent"``, paths as strings, tuples as lists."""
    return _plain_json(asdict(cfg))


def _plain_json(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain_json(v) for v in value]
    return str(value) if isinstance(value, Path) else value


ADDED_FIELDS: dict[str, Any] = {
    "expert": "dwa",
    "world": [],
    "task": [],
    "people_source": "none",
    "people_k": 6,
    "clearance_sectors": 0,
    "speed_limit_margin": 0.0,
    "n_step": 1,
    "max_minutes": 0.0,
    "snapshot_minutes": 0.0,
}
"""Fields added after runs were made, with the value those runs had (a run folder from before
them resumes)."""

ADDED_AGENT_FIELDS: dict[str, Any] = {"lam_near_obstacles": 0.0}
"""The same for the agent's settings (``agent.*``)."""

RESUME_FREE = {
    "total_steps", "resume", "run_dir", "out", "progress", "device", "torch_threads",
    "max_minutes", "snapshot_minutes",
}  # fmt: skip
"""Fields that may differ between a run and its resumption."""


def config_differences(saved: dict[str, Any], cfg: TrainConfig) -> list[str]:
    """``"name: run has X, given Y"`` for every field (``agent.lam`` for the agent's) in which
    ``cfg`` differs from a run's ``config.json`` ``saved``, but for :data:`RESUME_FREE` ones.

    A ``config.json`` from before the agent's settings were nested (flat ``lam``, ``lr``, ...)
    is read as today's shape, so such a run folder resumes too."""
    was, now = _dotted(upgrade_config_json(saved)), _dotted(config_json(cfg))
    return [
        f"{k}: run has {was.get(k)!r}, given {now[k]!r}"
        for k in sorted(now)
        if k not in RESUME_FREE and was.get(k) != now[k]
    ]


def upgrade_config_json(saved: dict[str, Any]) -> dict[str, Any]:
    """A ``config.json`` written before the agent's settings moved under ``"agent"`` in
    today's shape (its one ``lr`` became ``actor_lr`` and ``critic_lr``); today's unchanged."""
    saved = {**ADDED_FIELDS, **saved}
    if "agent" in saved:
        return {**saved, "agent": {**ADDED_AGENT_FIELDS, **saved["agent"]}}
    agent_fields = {f.name for f in fields(AgentHyperparams)}
    top = {k: v for k, v in saved.items() if k not in agent_fields and k != "lr"}
    agent = {k: v for k, v in saved.items() if k in agent_fields}
    if "lr" in saved:
        agent["actor_lr"] = agent["critic_lr"] = saved["lr"]
    return {**top, "agent": {**ADDED_AGENT_FIELDS, **agent}}


def _dotted(config: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"agent": {"lam": 5}}`` -> ``{"agent.lam": 5}``."""
    flat: dict[str, Any] = {}
    for k, v in config.items():
        if isinstance(v, dict):
            flat.update(_dotted(v, f"{prefix}{k}."))
        else:
            flat[f"{prefix}{k}"] = v
    return flat
