"""``nav-core evaluate``: run algorithms over the same seeded episodes, record, tabulate.

Each algorithm drives a batched hospital env (``num_envs`` worlds) reset with the same seed, so
world ``i``'s ``k``-th episode has the same route, start heading and crowd for every algorithm
(a world's generator is only drawn from at its resets). The episodes run in the one episode
loop, :func:`nav_core.rollout.run_episodes`; every episode is recorded with
:class:`~nav_core.recording.EpisodeRecorder` to ``{out}/episodes/{algo}/w{i}_e{k}.npz``, the
metrics are computed *from those files* (:mod:`nav_core_trainer.evaluation.metrics`), and the
report is written to ``{out}``: ``table.md``, ``table.csv``, ``results.json``, ``metrics.png``.
All of it is built in ``.{out}.partial`` beside ``out`` and swapped in at the end, so a killed
evaluation leaves ``out`` as it was (the previous complete one), never a mix of old and new files.

With ``--jobs N`` (local processes) or ``--ray`` each algorithm's worlds are cut into contiguous
chunks, one job per (algorithm, chunk) (:func:`run_algo` with ``worlds``). World ``i`` keeps its
seed ``seed + i`` and its episode quota, a learned policy runs in fixed tiles
(:class:`~nav_core_trainer.distributed.TiledPolicy`), and the jobs send their recordings back
to be written here, so the files, the table and ``results.json`` are those of ``--jobs 1``.

Algorithms: ``dwa`` (the expert itself), ``rl`` and ``rl+dwa`` (exported actors given by
``rl_policy`` / ``rl_dwa_policy``), a path to any exported policy folder, and any of these
followed by ``+supervisor`` (the fuzzy supervisor with ``supervisor`` parameters), e.g.
``rl+dwa+supervisor``; the names are those of the controller registry
(:mod:`nav_core.controllers`), which builds every controller.

What a record row holds (step ``k`` of an episode): the state the action was chosen in (pose,
velocity, footprint obstacle distance, pedestrians, the expert's action for that state, at
``t = k * dt``), the executed action and its mode, and the outcome of the step (reward,
``r_collision``, wall / person contact). A recording's ``meta.extra`` also holds the planned
path's length and turning at the episode's start (:func:`~nav_core_trainer.evaluation.metrics.
reference_path_extra`: SPL, path efficiency, path irregularity), and when ``dwa`` is among the
algorithms SNQI is normalised against its episodes (:func:`~nav_core_trainer.evaluation.
metrics.add_snqi`; otherwise SNQI stays NaN).
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from nav_core import controllers
from nav_core.errors import ConfigError
from nav_core.files import writing_into
from nav_core_trainer.distributed import (
    Job,
    TiledPolicy,
    check_options,
    open_backend,
    split_evenly,
)
from nav_core_trainer.evaluation.metrics import (
    SNQI_BASELINE,
    Aggregate,
    add_snqi,
    aggregate,
    episode_metrics,
    pedestrian_radii_extra,
    reference_path_extra,
)
from nav_core_trainer.folder_lock import build_beside, check_replaceable

__all__ = [
    "EvalConfig",
    "EvalResult",
    "SensorCapture",
    "cli_evaluate",
    "evaluate",
    "make_controller",
]

DEFAULT_ALGOS = ("dwa", "rl", "rl+dwa", "rl+dwa+supervisor")
SUPERVISED = controllers.SUPERVISED


@dataclass
class EvalConfig:
    """Evaluate navigation algorithms on held-out routes (paper Table I and social metrics)."""

    algos: tuple[str, ...] = DEFAULT_ALGOS
    """Algorithms, in table order: dwa, rl, rl+dwa, a policy folder, each optionally +supervisor."""
    rl_policy: Path | None = None
    """Exported actor folder of the RL (td3) policy (``{run}/export``); needed by ``rl``."""
    rl_dwa_policy: Path | None = None
    """Exported actor folder of the RL+DWA (e2td3) policy used by ``rl+dwa``; None = the E2TD3
    policy shipped with nav_core (trained on the built-in hospital)."""
    supervisor: Path | None = None
    """Supervisor parameter file (JSON/YAML, ``SupervisorParams.save``) for every supervised
    algorithm; None = a learned policy's own ``supervisor.json`` when its folder has one (the
    bundled E2TD3 policy carries the NSGA-II knee tuned for it), else that knee with the
    action-aware rule (``nav_core.supervisor.default_params``; the paper's rule and sigmas:
    a file saved from ``SupervisorParams()``)."""
    steps: int = 10_000
    """Step budget per algorithm (paper: 1e4, about 40 episodes). Each world runs whole episodes
    until it has used ``steps / num_envs``; the episode crossing that line is run to its end."""
    episodes: int = 0
    """If > 0: exactly this many episodes per algorithm instead of a step budget (world ``i``
    runs episodes ``0..`` until the total is reached), the same episodes for every algorithm."""
    num_envs: int = 8
    """Worlds stepped together."""
    split: str = "test"
    """Route split: ``test`` (held-out routes), ``train`` or ``all``."""
    n_pedestrians: int = 12
    """People walking room to room."""
    map: str = "hospital"
    """``hospital`` (built-in), ``empty_room``, ``layout:<seed>`` (a held-out generated floor
    plan) or a map_server YAML path."""
    world: tuple[str, ...] = ()
    """Engine setting overrides for every algorithm's worlds, as KEY=VALUE (names of
    ``nav_core.default_config()``, and ``crowd.model=ttc|orca``): e.g. ``--world
    crowd.model=ttc crowd.speed_mean=1.0``."""
    task: tuple[str, ...] = ()
    """Task setting overrides for every algorithm's env, as KEY=VALUE (names of
    ``nav_core.default_task_config()``), over what the algorithm sets itself: e.g. ``--task
    task.delay_compensation=1`` (docs/robustness.md, "Delay compensation")."""
    reward: str = "sparse"
    """Reward the table reports: ``sparse`` (paper's reward 2, as Table I) or ``dense``."""
    seed: int = 0
    """Seed of the episodes (world ``i`` is seeded ``seed + i``)."""
    out: Path = Path("out/eval")
    """Output folder for the recordings and the report."""
    record_pedestrians: bool = True
    """Store the pedestrians' trajectories in the recordings (needed for the people metrics)."""
    record: Literal["npz", "mcap"] = "npz"
    """``mcap``: also write each episode as ROS 2 messages (``w{i}_e{k}.mcap`` beside its
    ``.npz``: scan, odometry, tf, plan, local costmap, people, cmd_vel, map, supervisor status;
    docs/recording.md) for Foxglove and rosbag2 (needs the ``record`` extra). The metrics are
    computed from the ``.npz`` files either way."""
    live: bool = False
    """Stream world 0 of each algorithm to Foxglove while it runs (the Foxglove WebSocket
    protocol on ``ws://127.0.0.1:{live_port}``, the topics of ``--record mcap``, as ``nav-core
    demo --live``; needs the ``record`` extra and ``--jobs`` 0 or 1)."""
    live_port: int = 8765
    """Port of the live view."""
    live_wait: float = 60.0
    """With ``live``: wait up to this many seconds for a viewer (a subscriber to /tf) before
    driving (0: start at once)."""
    progress: bool = True
    """Show a tqdm progress bar."""
    jobs: int = 0
    """Parallel jobs: 0 or 1 = everything in this process; N = (algorithm, world chunk) jobs
    on N local processes; with ``ray``, 0 = as many at a time as the cluster has CPUs."""
    ray: str | None = None
    """``auto`` (start Ray on this machine) or a Ray cluster address (``host:6379``)."""


@dataclass
class EvalResult:
    """What :func:`evaluate` wrote and computed."""

    out: Path
    table_md: Path
    table_csv: Path
    results_json: Path
    plot: Path
    aggregates: dict[str, dict[str, Aggregate]]
    per_episode: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    recordings: dict[str, list[Path]] = field(default_factory=dict)


Controller = Callable[[dict[str, np.ndarray], dict[str, Any]], tuple[np.ndarray, np.ndarray]]

EVAL_KINDS = ("expert", "learned")
"""Planner kinds evaluate runs (``random`` draws depend on the batch, so not on --jobs)."""


def _options(cfg: EvalConfig) -> dict[str, Any]:
    """The learned planners' options (policy folders) ``cfg`` gives."""
    return {"rl_policy": cfg.rl_policy, "rl_dwa_policy": cfg.rl_dwa_policy}


def make_controller(
    algo: str,
    cfg: EvalConfig,
    num_envs: int,
    first_row: int = 0,
    root: Path | None = None,
    command_clearance: Callable[[Any, float], Any] | None = None,
    costmap_shape: Sequence[int] | None = None,
) -> tuple[Controller, Any]:
    """``(controller, supervisor or None)`` for an algorithm key, built by the registry
    (:func:`nav_core.controllers.build`).

    ``controller(obs, info) -> (actions (N, 2), modes int8 (N,))`` for a batched observation;
    ``first_row`` is the global index of the batch's first world (a job's chunk); ``root``
    the folder a relative policy path in ``algo`` is read from (default: the cwd);
    ``command_clearance`` the env's method of that name (an action-aware supervisor needs it);
    ``costmap_shape`` the env's costmap shape, which a learned policy must read (a PolicyError
    otherwise; None: not checked).
    """
    built = controllers.build(
        algo,
        num_envs,
        options=_options(cfg),
        supervisor=cfg.supervisor,
        root=root,
        command_clearance=command_clearance,
        costmap_shape=costmap_shape,
        wrap=lambda policy: TiledPolicy(policy, first_row),
        kinds=EVAL_KINDS,
    )
    return built, built.supervisor


def world_overrides(cfg: EvalConfig) -> Any:
    """``cfg.world`` as the env's engine overrides (numbers, and strings such as
    ``crowd.model``)."""
    from nav_core.world import parse_overrides

    return parse_overrides(cfg.world)


def task_overrides(cfg: EvalConfig) -> dict[str, Any]:
    """``cfg.task`` as the env's task overrides."""
    from nav_core.world import parse_overrides

    return parse_overrides(cfg.task)


def _validate(cfg: EvalConfig) -> None:
    import warnings

    from nav_core.errors import NavCoreError
    from nav_core.map_spec import resolve_map
    from nav_core.supervisor import SupervisorParams

    problems = []
    if not cfg.algos:
        problems.append("algos is empty: name at least one of dwa, rl, rl+dwa, rl+dwa+supervisor")
    if len(set(cfg.algos)) != len(cfg.algos):
        problems.append(f"algos has duplicates: {list(cfg.algos)}")
    if isinstance(cfg.episodes, bool) or not isinstance(cfg.episodes, int) or cfg.episodes < 0:
        problems.append(f"episodes must be an integer >= 0 (0: use steps), got {cfg.episodes!r}")
    elif cfg.steps < 1 and cfg.episodes < 1:
        problems.append("steps (or episodes) must be >= 1")
    if isinstance(cfg.seed, bool) or not isinstance(cfg.seed, int) or not 0 <= cfg.seed < 2**63:
        problems.append(f"seed must be an integer in [0, 2**63), got {cfg.seed!r}")
    if cfg.num_envs < 1:
        problems.append(f"num_envs must be >= 1, got {cfg.num_envs}")
    if cfg.split not in ("train", "test", "all"):
        problems.append(f"split must be train, test or all, got {cfg.split!r}")
    if cfg.reward not in ("sparse", "dense"):
        problems.append(f"reward must be sparse or dense, got {cfg.reward!r}")
    try:
        check_options(cfg.jobs, cfg.ray)
    except ConfigError as err:
        problems.append(str(err))
    if cfg.live and (cfg.jobs > 1 or cfg.ray is not None):
        problems.append("live streams from this process: use it with --jobs 0 or 1 and no --ray")
    try:  # before anything is written: a bad --map leaves no output folder behind
        grid_map = resolve_map(cfg.map)
    except NavCoreError as err:
        problems.append(f"map: {err}")
    else:
        if cfg.world:  # the engine checks every override's name and range, before anything runs
            from nav_core.env import make_vector_env

            try:
                make_vector_env(1, map=grid_map, config=world_overrides(cfg)).close()
            except NavCoreError as err:
                problems.append(f"world: {err}")
        if cfg.task:  # likewise every task override
            from nav_core.env import make_vector_env

            try:
                make_vector_env(1, map=grid_map, task=task_overrides(cfg)).close()
            except NavCoreError as err:
                problems.append(f"task: {err}")
    if cfg.supervisor is not None:
        # read even when unused, so a broken file is found now and not at the run that needs it
        try:
            SupervisorParams.load(cfg.supervisor)
        except ConfigError as err:
            problems.append(f"supervisor: {err}")
        else:
            if not any(a.endswith(SUPERVISED) for a in cfg.algos):
                warnings.warn(
                    f"--supervisor {cfg.supervisor} is not used: no algorithm of "
                    f"{list(cfg.algos)} ends in {SUPERVISED!r}",
                    stacklevel=2,
                )
    if problems:
        raise ConfigError("invalid EvalConfig: " + "; ".join(problems))


def run_algo(
    algo: str,
    cfg: EvalConfig,
    bar: Any = None,
    worlds: range | None = None,
    root: Path | None = None,
    live: Any = None,
    folder_name: str | None = None,
) -> list[Path]:
    """Drive ``algo`` over the configured episodes; record each; return the episode files.

    ``worlds``: only these (contiguous) worlds of the ``cfg.num_envs``, each with the seed,
    quota and file names it has in the full run (one job's share); None: all of them.
    ``root``: folder a relative policy path in ``algo`` is read from (default: the cwd).
    ``live``: a :class:`~nav_core.live_view.LiveView` that world 0 is streamed to.
    ``folder_name``: the recordings' folder under ``episodes/`` (default: the spec's slug).
    The episodes run in :func:`nav_core.rollout.run_episodes`, the one episode loop.
    """
    from nav_core.env import make_vector_env
    from nav_core.map_spec import resolve_map
    from nav_core.recording import save_episode
    from nav_core.rollout import EpisodeResult, Recording, Schedule, run_episodes

    spec = controllers.parse(algo, root, EVAL_KINDS)
    mine = range(cfg.num_envs) if worlds is None else worlds
    n = len(mine)  # worlds of this env; world k here is world mine[k] of the full run
    env = make_vector_env(
        n,
        reward=cfg.reward,
        split=cfg.split,
        map=resolve_map(cfg.map),
        n_pedestrians=cfg.n_pedestrians,
        config=world_overrides(cfg),
        task={**controllers.env_task(spec), **task_overrides(cfg)},
        **controllers.env_people(spec, _options(cfg)),
    )
    spaces: Any = env.single_observation_space  # a gymnasium Dict (typed as any Space)
    controller, _supervisor = make_controller(
        algo, cfg, n, first_row=mine.start, root=root, command_clearance=env.command_clearance,
        costmap_shape=spaces["costmap"].shape,
    )  # fmt: skip
    folder = Path(cfg.out) / "episodes" / (folder_name or controllers.slug(algo))
    folder.mkdir(parents=True, exist_ok=True)
    if worlds is None:
        for old in folder.glob("*.npz"):
            old.unlink()
    if worlds is None:
        for old in folder.glob("*.mcap"):
            old.unlink()
    ped_radius = float(env.settings["crowd.radius"])
    map_name = cfg.map if not cfg.map.endswith((".yaml", ".yml")) else Path(cfg.map).stem

    # Which episodes each world runs: a number of episodes (of the full run), or a step share.
    if cfg.episodes > 0:
        schedule = Schedule.episodes_in_total(cfg.episodes, cfg.num_envs, mine)
    else:
        schedule = Schedule.step_budget(cfg.steps, cfg.num_envs)

    def extra(i: int, k: int) -> dict[str, Any]:
        a, b = env.episode_routes()[i]
        scene = env.scene(i)  # the planned path at the start: SPL, path efficiency, irregularity
        return {
            "world": mine[i],
            "episode_index": k,
            "route": [a, b],
            "split": cfg.split,
            "n_pedestrians": cfg.n_pedestrians,
            "pedestrian_radius": ped_radius,
            "reward": cfg.reward,
            **reference_path_extra(scene["path"], float(scene["robot_pose"][2])),
            **pedestrian_radii_extra(env.pedestrian_radii(i), ped_radius),
        }

    files: list[Path] = []
    sensing = SensorCapture(env, controller) if cfg.record == "mcap" else None
    driver: Any = controller if sensing is None else sensing
    on_step = None
    if live is not None:
        from nav_core.live_view import LiveWorld
        from nav_core.recording import EpisodeMeta

        meta = EpisodeMeta(source="sim", map_name=map_name, policy_name=algo, seed=cfg.seed,
                           dt=float(env.control_period), robot_radius=float(env.robot_radius),
                           extra={"pedestrian_radius": ped_radius})  # fmt: skip
        driver = LiveWorld(live, env, driver, meta)
        on_step = driver.on_step

    def save(result: EpisodeResult) -> None:
        assert result.recording is not None
        path = folder / f"w{mine[result.world]}_e{result.index:03d}.npz"
        files.append(save_episode(result.recording, path))
        if sensing is not None:
            from nav_core.mcap_recording import write_episode_mcap

            frames = sensing.take(result.world, result.recording.n_steps)
            write_episode_mcap(
                result.recording, path.with_suffix(".mcap"), grid_map=env.grid_map, sensors=frames
            )

    run_episodes(
        env,
        driver,
        seed=[cfg.seed + w for w in mine],
        schedule=schedule,
        recording=Recording(
            pedestrians=cfg.record_pedestrians, policy_name=algo, map_name=map_name, extra=extra
        ),
        on_step=on_step,
        on_episode=save,
        progress=None if bar is None else bar.update,
    )
    env.close()
    return sorted(files)


class SensorCapture:
    """Wraps a controller: keeps each world's scan, costmap and global path at every step (the
    state the action is chosen in), for the episode's MCAP (what the ``.npz`` does not hold)."""

    def __init__(self, env: Any, controller: Any) -> None:
        self.env, self.controller = env, controller
        self.frames: list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = [
            [] for _ in range(env.num_envs)
        ]
        if hasattr(controller, "episode_end"):
            self.episode_end = controller.episode_end

    def __call__(self, obs: Mapping[str, Any], info: Mapping[str, Any]) -> Any:
        for i, frames in enumerate(self.frames):
            scene = self.env.scene(i)
            self.scan_angles = scene["scan_angles"]
            frames.append((scene["scan"], np.array(obs["costmap"][i]), scene["path"]))
        return self.controller(obs, info)

    def take(self, world: int, steps: int) -> Any:
        """The frames of ``world``'s episode that just ended (``steps`` of them)."""
        from nav_core.mcap_recording import SensorFrames

        frames, self.frames[world] = self.frames[world], []
        assert len(frames) == steps, (len(frames), steps)  # one frame per controller call
        return SensorFrames(
            scans=[f[0] for f in frames],
            costmaps=[f[1] for f in frames],
            paths=[f[2] for f in frames],
            scan_angles=self.scan_angles,
            costmap_resolution=float(self.env.settings["costmap.resolution"]),
        )


class _StepCount:
    """Stands in for the progress bar inside a job: counts the steps."""

    def __init__(self) -> None:
        self.n = 0

    def update(self, k: int) -> None:
        self.n += k


def recordings_of(
    algo: str, cfg: EvalConfig, worlds: range, root: str
) -> tuple[list[tuple[str, bytes]], int]:
    """One job: ``algo`` on ``worlds``; the episode files' names and bytes, and the steps run.

    ``root``: the caller's folder, against which a relative policy path in ``algo`` is read.
    The files travel back to the caller, so the workers need no shared file system.
    """
    count = _StepCount()
    with tempfile.TemporaryDirectory(prefix="nav_core_eval_") as tmp:
        job_cfg = replace(cfg, out=Path(tmp), progress=False)
        files = run_algo(algo, job_cfg, count, worlds, root=Path(root))
        # with --record mcap each episode's .mcap travels beside its .npz
        sent = [g for f in files for g in (f, f.with_suffix(".mcap")) if g.exists()]
        return [(f.name, f.read_bytes()) for f in sent], count.n


def _for_workers(cfg: EvalConfig) -> EvalConfig:
    """``cfg`` with its file paths absolute: a worker may run in another folder."""

    def absolute(p: Path | None) -> Path | None:
        return None if p is None else Path(p).resolve()

    is_file = cfg.map.endswith((".yaml", ".yml"))
    return replace(
        cfg,
        rl_policy=absolute(cfg.rl_policy),
        rl_dwa_policy=absolute(cfg.rl_dwa_policy),
        supervisor=absolute(cfg.supervisor),
        map=str(Path(cfg.map).resolve()) if is_file else cfg.map,
    )


def _run_in_jobs(cfg: EvalConfig, backend: Any, bar: Any) -> dict[str, list[Path]]:
    """Every (algorithm, world chunk) as one job; the returned files written under ``out``."""
    from nav_core.files import atomic_write

    # each algorithm over every worker: algorithms differ in cost, so this balances better
    # than one job per algorithm; the split depends on num_envs and the capacity only
    chunks = split_evenly(cfg.num_envs, backend.capacity())
    job_cfg, root = _for_workers(cfg), str(Path.cwd())
    jobs, algo_of = [], []
    names = controllers.folder_names(cfg.algos)
    for algo in cfg.algos:
        for r in chunks:
            name = f"eval-{names[algo]}-w{r.start}-{r.stop - 1}"
            jobs.append(Job(name, recordings_of, (algo, job_cfg, r, root)))
            algo_of.append(algo)
    folders = {algo: Path(cfg.out) / "episodes" / names[algo] for algo in cfg.algos}
    for folder in folders.values():
        folder.mkdir(parents=True, exist_ok=True)
        for old in [*folder.glob("*.npz"), *folder.glob("*.mcap")]:
            old.unlink()
    recordings: dict[str, list[Path]] = {algo: [] for algo in cfg.algos}

    def on_done(i: int, d: Any) -> None:
        files, steps = d.value
        algo = algo_of[i]
        for name, data in files:
            written = atomic_write(folders[algo] / name, data)
            if written.suffix == ".npz":
                recordings[algo].append(written)
        bar.update(steps)

    backend.run(jobs, on_done)
    return {algo: sorted(files) for algo, files in recordings.items()}


def carry_over_extras(old: Path, out: Path) -> None:
    """Move into the new ``out`` what the previous folder held beyond this evaluation's own
    products (other files, other algorithms' recordings), then delete the previous folder."""
    for entry in [*old.iterdir(), *(old / "episodes").glob("*")]:
        dest = out / entry.relative_to(old)
        if entry.exists() and not dest.exists():
            entry.rename(dest)
    shutil.rmtree(old)


def _rebase(result: EvalResult, staging: Path, out: Path) -> EvalResult:
    def moved(p: Path) -> Path:
        return out / p.relative_to(staging)

    return replace(
        result,
        out=out,
        table_md=moved(result.table_md),
        table_csv=moved(result.table_csv),
        results_json=moved(result.results_json),
        plot=moved(result.plot),
        recordings={a: [moved(f) for f in fs] for a, fs in result.recordings.items()},
    )


def evaluate(cfg: EvalConfig) -> EvalResult:
    """Run every algorithm of ``cfg``, record, compute metrics from the files, write the report.

    Everything is built in ``.{out}.partial`` beside ``out`` and swapped in at the end, so a
    kill leaves ``out`` as the previous complete evaluation (never new recordings under an old
    ``results.json``); the next run cleans up what the kill left. One evaluation per ``out`` at
    a time (a lock file ``.{out}.lock`` beside it).
    """
    _validate(cfg)
    out = Path(cfg.out)
    check_replaceable(out, "evaluate", "eval")
    with build_beside(out, "nav-core evaluate", carry_over=carry_over_extras) as staging:
        result = _evaluate_into(cfg, staging)
    return _rebase(result, staging, out)


def _open_live_view(cfg: EvalConfig) -> Any:
    """The live view's server; waits ``cfg.live_wait`` s for a viewer."""
    from nav_core.live_view import LiveView

    view = LiveView(port=cfg.live_port)
    print(f"live view on ws://127.0.0.1:{view.port} (Foxglove: Open connection)")
    if cfg.live_wait > 0 and not view.wait_for_subscriber("/tf", cfg.live_wait):
        print(f"no viewer subscribed within {cfg.live_wait:g} s: evaluating anyway")
    return view


@contextlib.contextmanager
def _closing(view: Any) -> Iterator[None]:
    try:
        yield
    finally:
        if view is not None:
            view.close()


def _evaluate_into(cfg: EvalConfig, out: Path) -> EvalResult:
    """:func:`evaluate`, every file written into the (new, empty) folder ``out``."""
    from tqdm.auto import tqdm

    from nav_core.recording import load_episode
    from nav_core_trainer.evaluation import report

    work = replace(cfg, out=out)  # cfg itself (its real --out) goes into results.json

    # Resolve every controller before the first simulation, so a bad path fails at once.
    def unused(actions: Any, horizon: float) -> Any:
        raise AssertionError("only resolves the controllers; never steps them")

    from nav_core.policy import default_costmap_shape

    for algo in cfg.algos:
        make_controller(
            algo, cfg, 1, command_clearance=unused, costmap_shape=default_costmap_shape()
        )
    recordings: dict[str, list[Path]] = {}
    total = None if cfg.episodes > 0 else cfg.steps * len(cfg.algos)
    view = _open_live_view(cfg) if cfg.live else None
    with (
        _closing(view),
        open_backend(cfg.jobs, cfg.ray) as backend,
        tqdm(
            total=total, desc="evaluate", unit="step", disable=not cfg.progress, dynamic_ncols=True
        ) as bar,
    ):
        if backend.parallel:
            recordings = _run_in_jobs(work, backend, bar)
        else:
            names = controllers.folder_names(cfg.algos)
            for algo in cfg.algos:
                bar.set_postfix_str(algo)
                recordings[algo] = run_algo(algo, work, bar, live=view, folder_name=names[algo])

    per_episode: dict[str, list[dict[str, Any]]] = {}
    for algo, files in recordings.items():
        rows = []
        for f in files:
            ep = load_episode(f)
            m: dict[str, Any] = episode_metrics(ep)
            m.update(
                file=str(f.relative_to(out)),
                world=ep.meta.extra.get("world"),
                episode_index=ep.meta.extra.get("episode_index"),
                route=ep.meta.extra.get("route"),
            )
            rows.append(m)
        per_episode[algo] = rows
    if SNQI_BASELINE in per_episode:  # SNQI is normalised against DWA's episodes
        add_snqi(per_episode, baseline=SNQI_BASELINE)
    aggregates = {algo: aggregate(rows) for algo, rows in per_episode.items()}

    notes = [
        "",
        f"Setup: {cfg.map} map, split `{cfg.split}`, {cfg.n_pedestrians} pedestrians, "
        f"{cfg.reward} reward, seed {cfg.seed}, {cfg.num_envs} worlds, "
        + (f"{cfg.episodes} episodes" if cfg.episodes > 0 else f"{cfg.steps} steps")
        + " per algorithm"
        + (f", engine settings {' '.join(cfg.world)}" if cfg.world else "")
        + (f", task settings {' '.join(cfg.task)}" if cfg.task else "")
        + ". Definitions: docs/evaluation.md.",
    ]
    table_md = report.write_table_md(aggregates, out / "table.md", title="Evaluation", notes=notes)
    table_csv = report.write_table_csv(aggregates, out / "table.csv")
    plot = report.plot_metrics(aggregates, out / "metrics.png")
    # where the episodes ran is not part of the result: --jobs N writes what --jobs 1 writes
    config = {
        k: (str(v) if isinstance(v, Path) else v)
        for k, v in asdict(cfg).items()
        if k not in ("jobs", "ray", "record", "live", "live_port", "live_wait")
        and not (k == "task" and not v)  # (without task overrides: the file as before)
    }
    results_json = report.write_json(
        {"config": config, "aggregates": aggregates, "episodes": per_episode}, out / "results.json"
    )
    return EvalResult(
        out=out,
        table_md=table_md,
        table_csv=table_csv,
        results_json=results_json,
        plot=plot,
        aggregates=aggregates,
        per_episode=per_episode,
        recordings=recordings,
    )


def cli_evaluate(argv: Sequence[str] | None = None) -> int:
    """``nav-core evaluate`` entry point (tyro)."""
    import tyro

    cfg = tyro.cli(EvalConfig, args=None if argv is None else list(argv), prog="nav-core evaluate")
    with writing_into(cfg.out):  # `nav-core` reports a full disk in one line: say where
        result = evaluate(cfg)
    print(result.table_md.read_text())
    print(f"wrote {result.table_md}, {result.table_csv}, {result.results_json}, {result.plot}")
    return 0
