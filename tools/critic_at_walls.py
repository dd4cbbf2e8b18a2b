"""What a trained critic thinks of creeping on at a wall (docs/learning.md, "What the costmap
cannot see").

Loads a run's final checkpoint (actor and twin critic), drives the actor alone on held-out
routes, and at every step whose footprint is within ``--within`` of an obstacle compares the
critic's value (the smaller of its two heads, as TD3's targets use) of three actions: the
actor's, DWA's (the expert the actor is pulled toward) and standing still. If the critic ranks
the actor's creep above DWA's stop or turn, the objective pays for creeping; if it ranks DWA's
higher, the actor has not caught up with its own critic.

    python tools/critic_at_walls.py RUN_DIR [RUN_DIR ...] --steps 2000
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

import nav_core
from nav_core_trainer.learning.agent import critic_inputs
from nav_core_trainer.learning.config import (
    AgentHyperparams,
    TrainConfig,
    env_kwargs,
    upgrade_config_json,
)
from nav_core_trainer.learning.loop import make_agent
from nav_core_trainer.learning.networks import unscale_action

STOP_SPEED = 0.05  # [m/s] at or below: standing, turning in place or backing off


def load_run(run: Path) -> tuple[TrainConfig, Any]:
    """The run's TrainConfig and its agent with the last checkpoint's weights."""
    saved = upgrade_config_json(json.loads((run / "config.json").read_text()))
    agent = AgentHyperparams(**saved.pop("agent"))
    known = TrainConfig.__dataclass_fields__
    cfg = TrainConfig(**{k: v for k, v in saved.items() if k in known}, agent=agent)
    low = np.asarray(nav_core.env.ACTION_LOW, np.float32)
    high = np.asarray(nav_core.env.ACTION_HIGH, np.float32)
    settings = nav_core.default_config() if cfg.speed_limit_margin else None
    learner = make_agent(cfg, low, high, 60, 0, settings=settings)
    learner.load(run / "checkpoint" / "agent.pt")
    return cfg, learner


def q_min(learner: Any, obs: dict[str, torch.Tensor], action: np.ndarray) -> np.ndarray:
    """The smaller head's Q of env-unit ``action`` (N, 2) in ``obs``."""
    a = torch.as_tensor(action, dtype=torch.float32)
    a_norm = unscale_action(a, learner.low, learner.high)
    with torch.no_grad():
        q1, q2 = learner.critic(*critic_inputs(obs, a_norm))
    return torch.minimum(q1, q2).squeeze(-1).numpy()


def survey(run: Path, steps: int, within: float, seed: int, num_envs: int) -> dict[str, Any]:
    cfg, learner = load_run(run)
    env = nav_core.make_vector_env(num_envs, split="test", seed=seed, **env_kwargs(cfg))
    obs, info = env.reset(seed=seed)
    rows = []
    for _ in range(steps):
        action = learner.act(obs)
        dist = np.asarray(info["min_obstacle_distance"])
        near = dist < within
        if near.any():
            o, _ = learner._obs_to_torch({k: v[near] for k, v in obs.items()})
            mine = action[near]
            expert = np.asarray(info["expert_action"], np.float32)[near]
            rows.append(np.stack([
                dist[near], mine[:, 0], expert[:, 0], q_min(learner, o, mine),
                q_min(learner, o, expert), q_min(learner, o, np.zeros_like(expert)),
            ], axis=1))  # fmt: skip
        obs, _, _, _, info = env.step(action)
    env.close()
    r = np.concatenate(rows) if rows else np.zeros((0, 6))
    dwa_stops = r[:, 2] <= STOP_SPEED
    actor_creeps = r[:, 1] > STOP_SPEED
    disagree = dwa_stops & actor_creeps
    return {
        "run": str(run),
        "steps": steps * num_envs,
        "near_steps": len(r),
        "disagree_steps": int(disagree.sum()),
        "critic_prefers_actor_pct": _mean(100.0 * (r[disagree, 3] > r[disagree, 4])),
        "q_actor_minus_q_dwa": _mean(r[disagree, 3] - r[disagree, 4]),
        "q_actor_minus_q_stop": _mean(r[disagree, 3] - r[disagree, 5]),
        "q_spread": float(np.std(r[:, 3])) if len(r) else float("nan"),
    }


def _mean(x: np.ndarray) -> float:
    """The mean, NaN for no steps."""
    return float(np.mean(x)) if len(x) else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders with a checkpoint")
    parser.add_argument("--steps", type=int, default=2000, help="steps of each of the worlds")
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--within", type=float, default=0.04, help="footprint distance [m]")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(
        "| run | near-wall steps | DWA stops/turns, actor creeps | critic ranks the creep "
        "higher % | Q(actor) - Q(DWA) | Q(actor) - Q(stand) | Q spread (std) |\n"
        "|---|---:|---:|---:|---:|---:|---:|"
    )
    for run in args.runs:
        s = survey(run, args.steps, args.within, args.seed, args.num_envs)
        print(
            f"| {run.name} | {s['near_steps']} | {s['disagree_steps']} | "
            f"{s['critic_prefers_actor_pct']:.1f} | {s['q_actor_minus_q_dwa']:+.2f} | "
            f"{s['q_actor_minus_q_stop']:+.2f} | {s['q_spread']:.2f} |"
        )


if __name__ == "__main__":
    main()
