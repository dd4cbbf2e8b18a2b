"""The training loop of paper Algorithm 1: :class:`TrainingRun` holds one run's envs, agent,
replay buffer, logs and counters, and each step of the loop is one of its methods.

The order of everything that draws random numbers (the seeding in :meth:`TrainingRun.__init__`,
the pre-fill's noise, the agent's updates, the env resets) is what makes a resumed run equal an
uninterrupted one; keep it when changing the loop (tests/test_trainer_train.py checks it).
"""

from __future__ import annotations

import signal
import threading
import time
from collections import deque
from collections.abc import Iterator, Mapping
from contextlib import ExitStack, contextmanager
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from nav_core.errors import ConfigError
from nav_core.rollout import final_observations, step_info
from nav_core_trainer.learning.agent import AgentConfig, E2TD3Agent, resolve_device
from nav_core_trainer.learning.checkpoint import LoopState, load_checkpoint, save_checkpoint
from nav_core_trainer.learning.config import TrainConfig, env_kwargs, export_extra, speed_limit
from nav_core_trainer.learning.csv_log import EPISODE_FIELDS, EVAL_FIELDS, CsvLog
from nav_core_trainer.learning.export import export_actor
from nav_core_trainer.learning.held_out import evaluate
from nav_core_trainer.learning.replay import Batch, ReplayBuffer
from nav_core_trainer.learning.schedule import agent_lam, run_phases, scheduled_lam
from nav_core_trainer.learning.seeding import env_reset_seed, eval_seed, seed_everything
from nav_core_trainer.learning.vector_env import EnvFactory, check_spaces, expert_actions

__all__ = ["TrainingRun", "make_agent"]

WARM_DONE = 2
"""``LoopState.warm_stage`` once the warm start is over (and for TD3, which has none)."""


def make_agent(
    cfg: TrainConfig,
    low: np.ndarray,
    high: np.ndarray,
    image_size: int,
    seed: int,
    people_k: int = 0,
    settings: Mapping[str, float] | None = None,
) -> E2TD3Agent:
    """The run's agent (``cfg.agent``) for an env with action bounds ``low``/``high``,
    ``image_size`` costmaps, ``people_k`` people rows (0: none), ``cfg.clearance_sectors``
    clearances and engine ``settings`` (the speed limit's footprint and braking; needed only
    with ``cfg.speed_limit_margin``). Its weights come from torch's global RNG, seeded before."""
    if cfg.speed_limit_margin and settings is None:
        raise ConfigError("the speed limit needs the env's engine settings")
    hyperparams = replace(cfg.agent, lam=agent_lam(cfg))
    return E2TD3Agent(
        AgentConfig(
            **asdict(hyperparams),
            action_low=tuple(float(x) for x in low),
            action_high=tuple(float(x) for x in high),
            image_size=image_size,
            device=str(resolve_device(cfg.device)),
            seed=seed,
            people_k=people_k,
            clearance_sectors=cfg.clearance_sectors,
            speed_limit=speed_limit(cfg, settings or {}),
        )
    )


class TrainingRun:
    """One training run in progress, in the run folder ``run``.

    ``__init__`` seeds everything and builds the envs, agent, buffer and logs (restoring the
    checkpoint when ``cfg.resume``); :meth:`train` runs the loop to ``cfg.total_steps`` or a
    Ctrl-C; :meth:`finish` adds the closing evaluation and checkpoint. Everything that must be
    closed is registered on ``stack``.
    """

    def __init__(self, cfg: TrainConfig, run: Path, factory: EnvFactory, stack: ExitStack) -> None:
        from torch.utils.tensorboard import SummaryWriter  # heavy: imported when a run starts

        self.cfg = cfg
        self.run_dir = run
        # ---- seeds, envs, agent, buffer (everything seeded here, in this order)
        seeds = seed_everything(cfg.seed)
        self.rng = np.random.default_rng(seeds["trainer"])
        # the env reads the map spec (nav_core.map_spec.resolve_map: "7001" is a layout seed)
        env_kw = env_kwargs(cfg)
        train_kw: dict[str, Any] = dict(env_kw)
        if cfg.randomize is not None:  # per-episode perturbations (docs/robustness.md)
            from nav_core.perturbations import load_randomization

            train_kw["randomize"] = load_randomization(cfg.randomize)
        self.envs = factory(cfg.num_envs, split="train", seed=cfg.seed, **train_kw)
        stack.callback(self.envs.close)
        self.eval_envs = factory(
            cfg.eval_episodes, split="test", seed=eval_seed(cfg.seed), **env_kw
        )
        stack.callback(self.eval_envs.close)
        self.low, self.high, image_size = check_spaces(self.envs, cfg.num_envs)
        people_k = cfg.people_k if cfg.people_source != "none" else 0
        self.agent = make_agent(
            cfg, self.low, self.high, image_size, seeds["agent"], people_k,
            getattr(self.envs, "settings", None),
        )  # fmt: skip
        self.buffer = ReplayBuffer(
            cfg.buffer_size,
            cfg.num_envs,
            image_size,
            seed=seeds["buffer"],
            people_k=people_k,
            clearance_sectors=cfg.clearance_sectors,
        )
        self.phases = run_phases(cfg)

        # ---- counters: fresh, or the checkpoint's (which also restores agent, buffer, RNGs)
        self.state = LoopState(
            next_eval=cfg.eval_every,
            next_checkpoint=cfg.checkpoint_every,
            warm_stage=0 if self.phases.warm_start else WARM_DONE,
        )
        self.resumed_kind: str | None = None
        if cfg.resume:
            self.state, self.resumed_kind = load_checkpoint(run, self.agent, self.buffer, self.rng)

        # ---- logs (a resumed run cuts them back to what its checkpoint saw)
        self.episodes_csv = CsvLog(
            run / "episodes.csv", EPISODE_FIELDS, self.state.episode_rows if cfg.resume else None
        )
        stack.callback(self.episodes_csv.close)
        self.evals_csv = CsvLog(
            run / "evals.csv", EVAL_FIELDS, self.state.eval_rows if cfg.resume else None
        )
        stack.callback(self.evals_csv.close)
        self.writer = SummaryWriter(
            log_dir=str(run / "tb"), purge_step=self.state.global_step if cfg.resume else None
        )
        stack.callback(self.writer.close)

        # ---- per-env episode sums and the progress bar's running means (not checkpointed)
        n = cfg.num_envs
        self.ep_return = np.zeros(n)
        self.ep_length = np.zeros(n, dtype=np.int64)
        self.recent_returns: deque[float] = deque(maxlen=20)
        self.recent_success: deque[float] = deque(maxlen=20)
        self.last_losses: dict[str, float] = {}
        self.checkpoint_path = run / "checkpoint"
        self.interrupted = False
        self.obs: dict[str, np.ndarray] = {}
        self.expert = np.zeros((n, 2), dtype=np.float32)
        self._sps_start = (time.perf_counter(), self.state.global_step)
        self.start_clock()

    # ------------------------------------------------------------------ the training clock
    def start_clock(self) -> None:
        """The clock goes on from the checkpoint's seconds (0 for a new run)."""
        self._clock_start = time.perf_counter()
        self._clock_base = self.state.train_seconds
        self._clock_paused = 0.0

    def clock(self) -> float:
        """Wall seconds of training so far, over every resumption, without snapshot exports."""
        return self._clock_base + time.perf_counter() - self._clock_start - self._clock_paused

    def out_of_time(self) -> bool:
        """Whether ``max_minutes`` of training wall time are spent."""
        return bool(self.cfg.max_minutes) and self.clock() >= 60.0 * self.cfg.max_minutes

    def snapshot_if_due(self) -> None:
        """Export the actor to ``snapshots/<step>/`` each ``snapshot_minutes`` of the clock."""
        cfg, state = self.cfg, self.state
        if not cfg.snapshot_minutes:
            return
        minutes = self.clock() / 60.0
        if minutes < (state.snapshots + 1) * cfg.snapshot_minutes:
            return
        started = time.perf_counter()
        extra = {**export_extra(cfg), "global_step": state.global_step, "minutes": minutes}
        export_actor(
            self.agent.actor, self.run_dir / "snapshots" / f"{state.global_step:09d}", extra
        )
        state.snapshots = int(minutes // cfg.snapshot_minutes)
        self._clock_paused += time.perf_counter() - started

    # ------------------------------------------------------------------ episodes and logs
    def log_episode(self, i: int, success: bool, cut: bool) -> None:
        """Log env ``i``'s episode (``cut``: ended by a reset, its return is partial)."""
        state = self.state
        phase = "prefill" if state.global_step <= self.cfg.prefill_steps else "train"
        self.episodes_csv.write(
            {
                "global_step": state.global_step,
                "env": i,
                "return": float(self.ep_return[i]),
                "length": int(self.ep_length[i]),
                "success": int(success),
                "cut": int(cut),
                "phase": phase,
            }
        )
        state.episodes += 1
        if not cut:
            self.recent_returns.append(float(self.ep_return[i]))
            self.recent_success.append(float(success))
            self.writer.add_scalar("charts/episodic_return", self.ep_return[i], state.global_step)
            self.writer.add_scalar("charts/episodic_length", self.ep_length[i], state.global_step)
            self.writer.add_scalar("charts/success", float(success), state.global_step)
        self.ep_return[i] = 0.0
        self.ep_length[i] = 0

    def cut_open_episodes(self) -> None:
        """End every open episode in the buffer (as a truncation) and log it as cut."""
        for i in self.buffer.close_episodes(self.obs):
            self.log_episode(int(i), False, True)

    def reset_envs(self) -> None:
        """Reset all envs with the seed of this step (the start, and every periodic checkpoint)."""
        self.obs, info = self.envs.reset(seed=env_reset_seed(self.cfg.seed, self.state.global_step))
        self.expert = expert_actions(info, self.cfg.num_envs)

    # ------------------------------------------------------------------ evaluation, checkpoints
    def evaluate_held_out(self) -> None:
        """Evaluate on the held-out split; log it, and export the actor if it is the best yet."""
        cfg, state = self.cfg, self.state
        metrics = evaluate(self.agent, self.eval_envs, eval_seed(cfg.seed))
        state.final_eval = metrics
        self.evals_csv.write({"global_step": state.global_step, **metrics})
        self.evals_csv.flush()
        for k, v in metrics.items():
            self.writer.add_scalar(f"eval/{k}", v, state.global_step)
        # the best evaluation so far (success first, then return) is kept as export_best/
        score = [metrics["success_rate"], metrics["mean_return"]]
        if state.global_step > cfg.prefill_steps and (
            not state.best_eval or score > state.best_eval
        ):
            state.best_eval = score
            export_actor(self.agent.actor, self.run_dir / "export_best", extra={
                **export_extra(cfg), "global_step": state.global_step,
                "selected_by": "trainer eval (success, then return)",
                "eval": metrics,
            })  # fmt: skip

    def save_checkpoint(self, kind: str) -> None:
        """Flush the logs and write a ``kind`` checkpoint that remembers their row counts."""
        self.episodes_csv.flush()
        self.evals_csv.flush()
        self.writer.flush()
        self.state.episode_rows, self.state.eval_rows = self.episodes_csv.rows, self.evals_csv.rows
        self.state.train_seconds = self.clock()
        self.checkpoint_path = save_checkpoint(
            self.run_dir, self.agent, self.buffer, self.state, self.rng, kind
        )

    # ------------------------------------------------------------------ E2TD3's warm start
    def warm_steps(self, kind: str, steps: int) -> None:
        """``steps`` warm-start gradient steps (``bc`` or ``critic``) on the buffer."""
        from tqdm.auto import tqdm

        step_fn = self.agent.bc_update if kind == "bc" else self.agent.critic_update
        metrics: dict[str, float] = {}
        for _ in tqdm(
            range(steps), desc=f"warm start: {kind}", disable=not self.cfg.progress, leave=False
        ):
            metrics = step_fn(self.sample())
        for k, v in metrics.items():
            self.writer.add_scalar(f"warm_start/{kind}_{k}", v, self.state.global_step)
        if metrics:
            self.last_losses.update({f"warm_{kind}_{k}": v for k, v in metrics.items()})

    def warm_start(self) -> None:
        """E2TD3's warm start, run at fixed env steps so that resuming replays it exactly."""
        cfg, state, phases = self.cfg, self.state, self.phases
        if state.warm_stage == 0 and state.global_step >= phases.bc_starts:
            self.warm_steps("bc", cfg.warm_start_bc_steps)
            state.warm_stage = 1
        if state.warm_stage == 1 and state.global_step >= phases.learning_starts:
            if phases.dagger_steps:
                self.warm_steps("bc", cfg.warm_start_bc_steps)  # the actor's states, relabelled
            self.warm_steps("critic", cfg.warm_start_critic_steps)
            self.agent.sync_targets()
            state.warm_stage = WARM_DONE

    # ------------------------------------------------------------------ one loop step
    def prefill_action(self) -> np.ndarray:
        """An action of the pre-fill: the expert plus noise (E2TD3) or uniform (TD3)."""
        cfg, low, high, n = self.cfg, self.low, self.high, self.cfg.num_envs
        if cfg.algo == "e2td3":  # E2TD3: expert (DWA) + Gaussian noise
            half = 0.5 * (high - low)
            a = self.expert + self.rng.normal(0.0, cfg.expert_noise_std, size=(n, 2)) * half
        else:  # TD3: uniform random actions
            a = self.rng.uniform(low, high, size=(n, 2))
        return np.clip(a, low, high).astype(np.float32)

    def collect(self) -> None:
        """Step every env once, store the transitions and log the episodes that ended."""
        cfg, state = self.cfg, self.state
        if state.global_step < cfg.prefill_steps:
            action = self.prefill_action()
        else:
            action = self.agent.act(self.obs, noise_std=cfg.exploration_noise)
        next_obs, reward, term, trunc, info = self.envs.step(action)
        term, trunc = np.asarray(term, dtype=bool), np.asarray(trunc, dtype=bool)
        done = term | trunc
        final = final_observations(info, next_obs, done)
        self.buffer.add(self.obs, action, self.expert, reward, term, trunc, final)
        self.obs, self.expert = next_obs, expert_actions(info, cfg.num_envs)
        state.global_step += cfg.num_envs
        self.ep_return += np.asarray(reward, dtype=np.float64)
        self.ep_length += 1
        if done.any():
            succ = step_info(info, "is_success", done, False).astype(bool)
            for i in np.flatnonzero(done):
                self.log_episode(int(i), bool(succ[i]), False)

    def sample(self) -> Batch:
        """A mini-batch of the replay buffer (``n_step`` returns when set)."""
        cfg = self.cfg
        return self.buffer.sample(
            cfg.batch_size, self.agent.device, n_step=cfg.n_step, gamma=cfg.agent.gamma
        )

    def learn(self) -> None:
        """Catch the RL updates up with ``utd`` * (env steps since learning started)."""
        cfg, state, agent = self.cfg, self.state, self.agent
        if state.global_step < self.phases.learning_starts or state.warm_stage != WARM_DONE:
            return
        target = int(cfg.utd * (state.global_step - self.phases.learning_starts + cfg.num_envs))
        if self.phases.decays_lam:
            agent.config.lam = scheduled_lam(cfg, state.global_step)
        while state.updates < target:
            self.last_losses = agent.update(self.sample())
            state.updates += 1
        if state.global_step >= state.next_log and self.last_losses:
            for k, v in self.last_losses.items():
                self.writer.add_scalar(f"losses/{k}", v, state.global_step)
            t_start, step_start = self._sps_start
            sps = (state.global_step - step_start) / (time.perf_counter() - t_start)
            self.writer.add_scalar("charts/SPS", sps, state.global_step)
            state.next_log = state.global_step + cfg.log_every

    def evaluate_if_due(self) -> None:
        cfg, state = self.cfg, self.state
        if cfg.eval_every and state.global_step >= state.next_eval:
            self.evaluate_held_out()
            while state.next_eval <= state.global_step:
                state.next_eval += cfg.eval_every

    def checkpoint_if_due(self) -> None:
        """The exactness scheme (see train.py): end open episodes, reset with (seed, step), save."""
        state = self.state
        if state.global_step >= state.next_checkpoint:
            self.cut_open_episodes()
            self.reset_envs()
            while state.next_checkpoint <= state.global_step:
                state.next_checkpoint += self.cfg.checkpoint_every
            self.save_checkpoint("periodic")

    # ------------------------------------------------------------------ the whole run
    def train(self) -> None:
        """Run the loop to ``total_steps``; a Ctrl-C stops it after the current step with an
        ``interrupt`` checkpoint (and sets :attr:`interrupted`)."""
        from tqdm.auto import tqdm

        cfg, state = self.cfg, self.state
        if self.resumed_kind is not None and self.resumed_kind != "periodic":
            print(
                f"resuming {self.run_dir} from a {self.resumed_kind} checkpoint at step "
                f"{state.global_step}: episodes restart fresh here (not bit-identical to an "
                "uninterrupted run)"
            )
        self.reset_envs()
        bar = tqdm(
            total=cfg.total_steps,
            initial=state.global_step,
            disable=not cfg.progress,
            desc=f"{cfg.algo} {cfg.reward}",
            unit="step",
            dynamic_ncols=True,
        )
        self._sps_start = (time.perf_counter(), state.global_step)
        self.start_clock()
        try:
            with _defer_sigint() as stop:
                while state.global_step < cfg.total_steps and not self.out_of_time():
                    if state.warm_stage < WARM_DONE:
                        self.warm_start()
                    self.collect()
                    self.learn()
                    self.evaluate_if_due()
                    self.checkpoint_if_due()
                    self.snapshot_if_due()
                    self._show_progress(bar)
                    if stop.is_set():
                        raise KeyboardInterrupt
        except KeyboardInterrupt:
            self.interrupted = True
            self.cut_open_episodes()
            self.save_checkpoint("interrupt")
            print(
                f"\ninterrupted at step {state.global_step}: checkpoint in "
                f"{self.checkpoint_path} (a resumed run restarts its episodes fresh)"
            )
        finally:
            bar.close()

    def finish(self) -> None:
        """After a whole run: evaluate and checkpoint the last step, unless the loop just did."""
        cfg, state = self.cfg, self.state
        if self.interrupted:
            return
        if not state.final_eval or state.next_eval - cfg.eval_every != state.global_step:
            self.evaluate_held_out()
        if state.next_checkpoint - cfg.checkpoint_every != state.global_step:
            self.cut_open_episodes()
            self.save_checkpoint("final")

    def _show_progress(self, bar: Any) -> None:
        bar.update(self.cfg.num_envs)
        if self.recent_returns:
            bar.set_postfix(
                ret=f"{np.mean(self.recent_returns):.1f}",
                succ=f"{np.mean(self.recent_success):.2f}",
                refresh=False,
            )


@contextmanager
def _defer_sigint() -> Iterator[threading.Event]:
    """Turn the first Ctrl-C into a flag the loop checks between steps (second one raises)."""
    flag = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum: int, frame: Any) -> None:
        if flag.is_set():
            raise KeyboardInterrupt
        flag.set()

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)
