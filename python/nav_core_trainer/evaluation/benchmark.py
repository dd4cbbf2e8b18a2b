"""``nav-core benchmark``: algorithms over a suite of social-navigation scenarios.

For every scenario of the suite (``francis2023``, ``hospital``, a scenario YAML file or a folder
of them; :mod:`nav_core.scenarios`) and every algorithm, ``N`` episodes run as ``N`` worlds of
one batched env, world ``k`` being episode ``k``: its start, goal, people and crowd are drawn
from the world's generator, seeded ``scenario_seed(seed, scenario) + k``, so episode ``k`` is the
same for every algorithm (paired) and whatever else the suite holds. Each episode is recorded
(:class:`~nav_core.recording.EpisodeRecorder`, with the people and ``meta.extra``: scenario,
episode index, its scripted people, the planned path's length for SPL) to
``{out}/episodes/{scenario}/{algo}/e{k:03d}.npz``; the scenario's success (the goal within its
time limit plus its own conditions, :meth:`Scenario.judge <nav_core.scenarios.Scenario.judge>`)
is the recording's ``meta.success``. Metrics are computed from the files
(:mod:`~nav_core_trainer.evaluation.metrics`), intervals and paired contrasts against the first
algorithm by :mod:`~nav_core_trainer.evaluation.stats`, and the report
(:mod:`~nav_core_trainer.evaluation.benchmark_report`) written to ``{out}``: ``leaderboard.md``,
``results.json``, ``figures/`` (per-scenario small multiples), ``trajectories/`` (one picture
per scenario and algorithm) and ``gifs/`` (one per scenario).

With ``--jobs N`` or ``--ray`` every (algorithm, scenario) is one job; the jobs send their
recordings back, so the files and ``results.json`` are those of ``--jobs 1``. The same command
twice writes the same ``results.json``. A scenario's ``world:`` engine settings (groups,
reactions, the crowd model, perturbations...) are its worlds' config for every algorithm, and
recorded in each episode's ``meta.extra["world_settings"]``; its ``gatherings:`` (conversations
and queues at given spots) in ``meta.extra["gatherings"]``, in map coordinates.
"""

from __future__ import annotations

import tempfile
import zlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from nav_core import controllers
from nav_core.errors import ConfigError
from nav_core.files import atomic_write, writing_into
from nav_core.scenarios import Scenario, load_suite
from nav_core_trainer.distributed import Job, check_options, open_backend
from nav_core_trainer.folder_lock import build_beside, check_replaceable

__all__ = [
    "DEFAULT_ALGOS",
    "BenchmarkConfig",
    "BenchmarkResult",
    "benchmark",
    "cli_benchmark",
    "run_scenario",
    "scenario_seed",
]

DEFAULT_ALGOS = ("dwa", "rl+dwa", "rl+dwa+supervisor")


@dataclass
class BenchmarkConfig:
    """Benchmark navigation algorithms on a suite of social-navigation scenarios."""

    suite: str = "francis2023"
    """``francis2023``, ``hospital``, a scenario YAML file or a folder of them."""
    algos: tuple[str, ...] = DEFAULT_ALGOS
    """Algorithms, in table order (the first is the baseline of the contrasts and of SNQI):
    dwa, rl, rl+dwa, a policy folder, each optionally +supervisor (as ``nav-core evaluate``)."""
    episodes: int = 0
    """Episodes per scenario and algorithm; 0: each scenario's own (``episodes:``, 20)."""
    scenarios: tuple[str, ...] = ()
    """Only these scenarios of the suite (by name); empty: all."""
    rl_policy: Path | None = None
    """Exported actor folder of the RL (td3) policy; needed by ``rl``."""
    rl_dwa_policy: Path | None = None
    """Exported actor folder of the RL+DWA policy; None = the bundled E2TD3 policy."""
    supervisor: Path | None = None
    """Supervisor parameter file for every supervised algorithm; None = the policy's own
    ``supervisor.json`` (the bundled policy's NSGA-II knee), else the default knee."""
    seed: int = 0
    """Seed of the episodes (scenario ``s``'s episode ``k``: ``scenario_seed(seed, s) + k``)."""
    out: Path = Path("out/benchmark")
    """Output folder (replaced as a whole at the end)."""
    gifs: bool = True
    """Write one GIF per scenario (episode 0 of every algorithm side by side)."""
    trajectories: bool = True
    """Write one trajectory picture per scenario and algorithm."""
    progress: bool = True
    """Show a tqdm progress bar."""
    record: Literal["npz", "mcap"] = "npz"
    """``mcap``: also write each episode as ROS 2 messages (``e{k}.mcap`` beside its ``.npz``;
    as ``nav-core evaluate --record mcap``, docs/recording.md). Metrics come from the ``.npz``."""
    jobs: int = 0
    """Parallel jobs: 0 or 1 = in this process; N = (algorithm, scenario) jobs on N processes;
    with ``ray``, 0 = as many at a time as the cluster has CPUs."""
    ray: str | None = None
    """``auto`` (start Ray here) or a Ray cluster address (``host:6379``)."""


@dataclass
class BenchmarkResult:
    """What :func:`benchmark` wrote and computed."""

    out: Path
    leaderboard: Path
    results_json: Path
    per_episode: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    """``{algo: rows}``, each row an episode's metrics with ``scenario`` and ``episode``."""
    files: list[Path] = field(default_factory=list)


def scenario_seed(seed: int, name: str) -> int:
    """The seed of world 0 of scenario ``name`` (world ``k``: this + ``k``): depends on the
    benchmark's seed and the scenario's name only, not on the suite around it."""
    return (int(seed) * 1_000_003 + zlib.crc32(name.encode())) % 2**62


def _eval_config(cfg: BenchmarkConfig) -> Any:
    from nav_core_trainer.evaluation.evaluate import EvalConfig

    return EvalConfig(
        algos=tuple(cfg.algos),
        rl_policy=cfg.rl_policy,
        rl_dwa_policy=cfg.rl_dwa_policy,
        supervisor=cfg.supervisor,
    )


def _episodes(cfg: BenchmarkConfig, scenario: Scenario) -> int:
    return cfg.episodes if cfg.episodes > 0 else scenario.episodes


def run_scenario(
    algo: str, scenario: Scenario, cfg: BenchmarkConfig, root: str | None = None
) -> tuple[list[tuple[str, bytes]], int]:
    """One job: ``algo`` on ``scenario``'s episodes; the episode files' names and bytes, and
    the steps run. ``root``: the folder a relative policy path in ``algo`` is read from."""
    from nav_core.env import make_vector_env
    from nav_core.recording import save_episode
    from nav_core.rollout import EpisodeResult, Recording, Schedule, run_episodes
    from nav_core_trainer.evaluation.evaluate import SensorCapture, make_controller
    from nav_core_trainer.evaluation.metrics import reference_path_extra

    n = _episodes(cfg, scenario)
    settings = scenario.env_settings()
    # the algorithm's own expert settings (an engine planner, dwa_social's people cost)
    spec = controllers.parse(algo, None if root is None else Path(root))
    settings["task"] = {**settings["task"], **controllers.env_task(spec)}
    ecfg = _eval_config(cfg)
    options = {"rl_policy": ecfg.rl_policy, "rl_dwa_policy": ecfg.rl_dwa_policy}
    env = make_vector_env(n, **settings, **controllers.env_people(spec, options))
    spaces: Any = env.single_observation_space
    controller: Any
    controller, _ = make_controller(
        algo,
        _eval_config(cfg),
        n,
        root=None if root is None else Path(root),
        command_clearance=env.command_clearance,
        costmap_shape=spaces["costmap"].shape,
    )
    sensing = SensorCapture(env, controller) if cfg.record == "mcap" else None
    radius = float(env.settings["crowd.radius"])
    first = scenario_seed(cfg.seed, scenario.name)

    def extra(i: int, k: int) -> dict[str, Any]:
        from nav_core_trainer.evaluation.metrics import pedestrian_radii_extra

        scene = env.scene(i)
        people = env.scripts(i)
        return {
            "scenario": scenario.name,
            "episode": i,
            "world": i,
            "episode_index": k,
            "route": [scenario.name, "goal"],
            "pedestrian_radius": radius,
            "scripted_people": len(people),
            "people": people,
            "crowd": scenario.crowd,
            "time_limit": scenario.time_limit,
            # the scenario's engine settings, for every algorithm alike (only when it has any)
            **({"world_settings": dict(scenario.world)} if scenario.world else {}),
            # where its conversations and queues stood (map frame, as the world completed
            # them; their people follow the scripted ones and the crowd), only when it has any
            **({"gatherings": env.gatherings(i)} if scenario.gatherings else {}),
            **reference_path_extra(scene["path"], float(scene["robot_pose"][2])),
            **pedestrian_radii_extra(env.pedestrian_radii(i), radius),
        }

    files: list[tuple[str, bytes]] = []
    steps = 0

    def save(result: EpisodeResult) -> None:
        nonlocal steps
        ep = result.recording
        assert ep is not None
        verdict = scenario.judge(ep)
        ep.meta.success = bool(verdict["success"])
        ep.meta.extra.update(
            goal_reached=verdict["goal_reached"],
            failures=verdict["failures"],
            stay_near_share=verdict["stay_near_share"],
        )
        steps += result.steps
        with tempfile.TemporaryDirectory(prefix="nav_core_bench_") as tmp:
            path = save_episode(ep, Path(tmp) / f"e{result.world:03d}.npz")
            files.append((path.name, path.read_bytes()))
            if sensing is not None:
                from nav_core.mcap_recording import write_episode_mcap

                frames = sensing.take(result.world, ep.n_steps)
                bag = path.with_suffix(".mcap")
                write_episode_mcap(ep, bag, grid_map=env.grid_map, sensors=frames)
                files.append((bag.name, bag.read_bytes()))

    run_episodes(
        env,
        controller if sensing is None else sensing,
        seed=first,
        schedule=Schedule(episodes=1),
        recording=Recording(
            pedestrians=True, policy_name=algo, map_name=scenario.name, extra=extra
        ),
        on_episode=save,
    )
    env.close()
    return sorted(files), steps


def _validate(cfg: BenchmarkConfig) -> list[Scenario]:
    from nav_core.supervisor import SupervisorParams

    problems = []
    if not cfg.algos:
        problems.append("algos is empty: name at least one, e.g. dwa")
    if len(set(cfg.algos)) != len(cfg.algos):
        problems.append(f"algos has duplicates: {list(cfg.algos)}")
    if isinstance(cfg.episodes, bool) or not isinstance(cfg.episodes, int) or cfg.episodes < 0:
        problems.append(
            f"episodes must be an integer >= 0 (0: each scenario's own), got {cfg.episodes!r}"
        )
    if isinstance(cfg.seed, bool) or not isinstance(cfg.seed, int) or not 0 <= cfg.seed < 2**40:
        problems.append(f"seed must be an integer in [0, 2**40), got {cfg.seed!r}")
    try:
        check_options(cfg.jobs, cfg.ray)
    except ConfigError as err:
        problems.append(str(err))
    if cfg.supervisor is not None:
        try:
            SupervisorParams.load(cfg.supervisor)
        except ConfigError as err:
            problems.append(f"supervisor: {err}")
    if problems:
        raise ConfigError("invalid BenchmarkConfig: " + "; ".join(problems))
    scenarios = load_suite(cfg.suite)
    if cfg.scenarios:
        names = [s.name for s in scenarios]
        missing = [n for n in cfg.scenarios if n not in names]
        if missing:
            raise ConfigError(f"scenario(s) {missing} not in suite {cfg.suite!r}; it has {names}")
        scenarios = [s for s in scenarios if s.name in cfg.scenarios]
    return scenarios


def _for_workers(cfg: BenchmarkConfig) -> BenchmarkConfig:
    def absolute(p: Path | None) -> Path | None:
        return None if p is None else Path(p).resolve()

    return replace(
        cfg,
        rl_policy=absolute(cfg.rl_policy),
        rl_dwa_policy=absolute(cfg.rl_dwa_policy),
        supervisor=absolute(cfg.supervisor),
    )


def benchmark(cfg: BenchmarkConfig) -> BenchmarkResult:
    """Run every algorithm on every scenario of ``cfg.suite``, record, compute, report.

    The report is built in ``.{out}.partial`` beside ``out`` and swapped in at the end, so a
    killed run leaves ``out`` as it was. One benchmark per ``out`` at a time (``.{out}.lock``).
    """
    scenarios = _validate(cfg)
    out = Path(cfg.out)
    check_replaceable(out, "benchmark", "benchmark")
    with build_beside(out, "nav-core benchmark") as staging:
        result = _benchmark_into(cfg, scenarios, staging)

    def moved(p: Path) -> Path:
        return out / p.relative_to(staging)

    return replace(
        result,
        out=out,
        leaderboard=moved(result.leaderboard),
        results_json=moved(result.results_json),
        files=[moved(f) for f in result.files],
    )


def _benchmark_into(cfg: BenchmarkConfig, scenarios: list[Scenario], out: Path) -> BenchmarkResult:
    from tqdm.auto import tqdm

    from nav_core.policy import default_costmap_shape
    from nav_core.recording import load_episode
    from nav_core_trainer.evaluation import benchmark_report
    from nav_core_trainer.evaluation.evaluate import make_controller
    from nav_core_trainer.evaluation.metrics import add_snqi, episode_metrics

    def unused(actions: Any, horizon: float) -> Any:
        raise AssertionError("only resolves the controllers; never steps them")

    # Resolve every controller before the first simulation, so a bad path fails at once.
    for algo in cfg.algos:
        make_controller(
            algo,
            _eval_config(cfg),
            1,
            command_clearance=unused,
            costmap_shape=default_costmap_shape(),
        )
    pairs = [(algo, s) for algo in cfg.algos for s in scenarios]
    names = controllers.folder_names(cfg.algos)
    folders = {(algo, s.name): out / "episodes" / s.name / names[algo] for algo, s in pairs}
    written: dict[tuple[str, str], list[Path]] = {}
    job_cfg, root = _for_workers(cfg), str(Path.cwd())
    total = sum(_episodes(cfg, s) for _, s in pairs)
    with (
        open_backend(cfg.jobs, cfg.ray) as backend,
        tqdm(
            total=total,
            desc="benchmark",
            unit="episode",
            disable=not cfg.progress,
            dynamic_ncols=True,
        ) as bar,
    ):

        def keep(algo: str, s: Scenario, files: list[tuple[str, bytes]]) -> None:
            folder = folders[(algo, s.name)]
            paths = [atomic_write(folder / n, d, parents=True) for n, d in files]
            written[(algo, s.name)] = [f for f in paths if f.suffix == ".npz"]  # .mcap: beside
            bar.update(len(files))

        if backend.parallel:
            jobs = [
                Job(f"bench-{names[a]}-{s.name}", run_scenario, (a, s, job_cfg, root))
                for a, s in pairs
            ]

            def on_done(i: int, d: Any) -> None:
                keep(pairs[i][0], pairs[i][1], d.value[0])

            backend.run(jobs, on_done)
        else:
            for algo, s in pairs:
                bar.set_postfix_str(f"{algo} {s.name}")
                keep(algo, s, run_scenario(algo, s, job_cfg, root)[0])

    per_episode: dict[str, list[dict[str, Any]]] = {algo: [] for algo in cfg.algos}
    episodes: dict[tuple[str, str], list[Any]] = {}
    for algo, s in pairs:
        eps = [load_episode(f) for f in written[(algo, s.name)]]
        episodes[(algo, s.name)] = eps
        for f, ep in zip(written[(algo, s.name)], eps, strict=True):
            row: dict[str, Any] = episode_metrics(ep)
            x = ep.meta.extra
            row.update(
                scenario=s.name,
                episode=int(x["episode"]),
                world=int(x["episode"]),
                episode_index=0,
                goal_reached=float(bool(x["goal_reached"])),
                stay_near_share=x["stay_near_share"],
                failures=list(x["failures"]),
                file=str(f.relative_to(out)),
            )
            per_episode[algo].append(row)
    snqi_baseline = None
    if "dwa" in per_episode:
        snqi_baseline = add_snqi(per_episode, baseline="dwa")
    report = benchmark_report.write_report(
        out,
        cfg=cfg,
        config={
            k: (str(v) if isinstance(v, Path) else v)
            for k, v in asdict(cfg).items()
            if k not in ("jobs", "ray", "progress", "out", "record")
        },
        scenarios=scenarios,
        per_episode=per_episode,
        episodes=episodes,
        snqi_baseline=snqi_baseline,
    )
    files = sorted(f for fs in written.values() for f in fs)
    return BenchmarkResult(
        out=out,
        leaderboard=report["leaderboard"],
        results_json=report["results_json"],
        per_episode=per_episode,
        files=files,
    )


def cli_benchmark(argv: Sequence[str] | None = None) -> int:
    """``nav-core benchmark`` entry point (tyro)."""
    import tyro

    cfg = tyro.cli(
        BenchmarkConfig, args=None if argv is None else list(argv), prog="nav-core benchmark"
    )
    with writing_into(cfg.out):
        result = benchmark(cfg)
    print(result.leaderboard.read_text())
    print(f"wrote {result.leaderboard}, {result.results_json} and the figures in {result.out}")
    return 0
