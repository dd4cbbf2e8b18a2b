"""E2TD3 learner throughput and replay memory.

Measures, with the default networks on 60x60 costmaps:

* gradient updates per second at batch 256 (one update = a critic step, plus the actor and
  target step every second update, as TD3 does), on CPU with 2 threads by default;
* batched action selection (``act``) latency;
* replay-buffer bytes per row and per transition (one extra row per finished episode).

    PYTHONPATH=python:trainer python benchmarks/bench_updates.py [--threads 2] [--device cpu]
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np
import torch

from nav_core_trainer.agent import AgentConfig, E2TD3Agent
from nav_core_trainer.replay import ReplayBuffer


@dataclass
class BenchConfig:
    """Options of the benchmark."""

    threads: int = 2
    """torch CPU threads."""
    device: str = "cpu"
    """Torch device (``cpu``, ``cuda``, ``auto``)."""
    batch_size: int = 256
    """Mini-batch size."""
    updates: int = 20
    """Timed updates per repeat."""
    repeats: int = 3
    """Repeats (the median is reported)."""
    channels: tuple[int, int] = (16, 32)
    """Conv channels of the two image stages (the trainer's ``net_channels``)."""
    episode_length: int = 225
    """Typical episode length [steps] for the per-transition memory figure (paper Table I)."""


def _fill(buf: ReplayBuffer, steps: int, rng: np.random.Generator) -> None:
    n = buf.num_envs
    for _ in range(steps):
        obs = {
            "costmap": rng.integers(0, 256, size=(n, 60, 60), dtype=np.uint8),
            "velocity": rng.normal(size=(n, 2)).astype(np.float32),
            "waypoint": rng.normal(size=(n, 2)).astype(np.float32),
        }
        done = rng.random(n) < 0.01
        buf.add(obs, rng.normal(size=(n, 2)), rng.normal(size=(n, 2)), rng.normal(size=n),
                done, np.zeros(n, bool), obs)  # fmt: skip


def main(cfg: BenchConfig) -> None:
    """Run the measurements and print them."""
    torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(20_000, num_envs=8, image_size=60)
    _fill(buf, 400, rng)
    agent = E2TD3Agent(AgentConfig(device=cfg.device, net_kwargs={"channels": cfg.channels}))
    print(f"device {agent.device}, torch {torch.__version__}, threads {torch.get_num_threads()}")
    print(f"parameters: actor {sum(p.numel() for p in agent.actor.parameters()):,}, "
          f"critic {sum(p.numel() for p in agent.critic.parameters()):,}")  # fmt: skip

    for _ in range(4):  # warm-up
        agent.update(buf.sample(cfg.batch_size, agent.device))
    rates = []
    for _ in range(cfg.repeats):
        batches = [buf.sample(cfg.batch_size, agent.device) for _ in range(cfg.updates)]
        if agent.device.type == "cuda":
            torch.cuda.synchronize()
        t0 = time.perf_counter()
        for b in batches:
            agent.update(b)
        if agent.device.type == "cuda":
            torch.cuda.synchronize()
        rates.append(cfg.updates / (time.perf_counter() - t0))
    t0 = time.perf_counter()
    for _ in range(cfg.updates):
        buf.sample(cfg.batch_size, agent.device)
    sample_ms = (time.perf_counter() - t0) / cfg.updates * 1e3
    print(
        f"updates/s at batch {cfg.batch_size}: median {statistics.median(rates):.1f} "
        f"(runs: {', '.join(f'{r:.1f}' for r in rates)}); sampling a batch: {sample_ms:.2f} ms"
    )

    obs8 = {k: np.asarray(v[:8]) for k, v in {
        "costmap": rng.integers(0, 256, size=(8, 60, 60), dtype=np.uint8),
        "velocity": rng.normal(size=(8, 2)).astype(np.float32),
        "waypoint": rng.normal(size=(8, 2)).astype(np.float32),
    }.items()}  # fmt: skip
    for _ in range(5):
        agent.act(obs8, 0.1)
    t0 = time.perf_counter()
    for _ in range(50):
        agent.act(obs8, 0.1)
    print(f"act on 8 observations: {(time.perf_counter() - t0) / 50 * 1e3:.2f} ms")

    big = ReplayBuffer(200_000, num_envs=8, image_size=60)
    row = big.bytes_per_row()
    per_transition = row * (1 + 1 / cfg.episode_length)
    print(
        f"replay: {row} bytes/row; {per_transition:.0f} bytes/transition at "
        f"{cfg.episode_length}-step episodes; 2e5 rows = {big.nbytes() / 1e9:.3f} GB "
        f"(obs + next obs as float64, as the original code stored them: "
        f"{2e5 * 2 * 3600 * 8 / 1e9:.1f} GB for the 60x60 images alone)"
    )


if __name__ == "__main__":
    import tyro

    main(tyro.cli(BenchConfig))
