"""TD3 and E2TD3 (paper Algorithm 1) in one agent.

E2TD3 changes TD3 in two places: the replay buffer is pre-filled with the expert's noisy
actions (done by the trainer), and the actor loss gets a regulariser towards the expert:

    actor_loss = -Q1(s, pi(s)).mean() / mean|Q1| + lam * MSE(pi(s), clip(a_e))

with both actions in normalised ``[-1, 1]`` units and the expert's action clipped inside the
``tanh`` range (DWA often commands a limit, which ``tanh`` reaches only at infinity). Dividing
the Q term by its (detached) mean magnitude, as TD3+BC does, keeps ``lam`` a relative weight:
without it the MSE (at most a few tenths) is swamped once |Q| grows to tens or hundreds.
``normalize_lambda=False`` gives the paper's raw ``-Q + lam * MSE``; ``lam = 0`` is plain TD3
(the Q term is then never rescaled).

The expert action stored with every transition is DWA's action *at the state visited*, also
for the agent's own transitions, so the regulariser relabels the learner's states with the
expert's choice, as DAgger does.

Warm start (E2TD3, before the first RL update): :meth:`bc_update` clones the expert on the
pre-fill, :meth:`critic_update` fits the critic to the cloned policy by TD, and
:meth:`sync_targets` copies both into their targets.

Everything that depends on the action's scale is done in normalised units (``[-1, 1]`` per
dimension, the affine image of ``[low, high]``): exploration noise, target policy smoothing
(noise ``0.2``, clip ``0.5`` = TD3's ``0.2 * max`` and ``0.5 * max`` applied per dimension to the
half-range), the critic's action input and the MSE. Actions that leave or enter the agent
(``act``, the replay buffer) are in env units.

Train/eval mode (the ``paper`` network's BatchNorm): all four networks stay in eval mode,
except that ``update`` puts the critic in train mode for its regression step and the actor in
train mode for its policy step. Targets and action selection always run in eval mode. Target
networks are updated by Polyak averaging of parameters AND BatchNorm running statistics. The
``fast`` network has no BatchNorm, and its actor step reuses the image features of the critic
step (detached) instead of encoding the batch a second time.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from nav_core.env import ACTION_HIGH, ACTION_LOW
from nav_core_trainer.learning.networks import (
    EXTRA_KEYS,
    NETWORKS,
    make_networks,
    unscale_action,
)
from nav_core_trainer.learning.replay import OBS_KEYS, Batch

__all__ = ["AgentConfig", "AgentHyperparams", "E2TD3Agent", "resolve_device"]


def resolve_device(device: str) -> torch.device:
    """``"auto"`` -> ``cuda`` when available, else ``cpu``; anything else is passed to torch."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


@dataclass
class AgentHyperparams:
    """What a training run chooses about :class:`E2TD3Agent` (``nav-core train --agent.<name>``);
    the rest of :class:`AgentConfig` comes from the env and the run's seed and device.
    Defaults: TD3 paper / docs/design.md."""

    gamma: float = 0.99
    """Discount factor."""
    tau: float = 0.005
    """Polyak rate of the target networks."""
    actor_lr: float = 3e-4
    """Adam learning rate of the actor."""
    critic_lr: float = 3e-4
    """Adam learning rate of the critic."""
    policy_noise: float = 0.2
    """Target policy smoothing noise std, normalised action units (= 0.2 * half-range)."""
    noise_clip: float = 0.5
    """Clip of the smoothing noise, normalised action units."""
    policy_delay: int = 2
    """Actor and target updates happen every ``policy_delay`` critic updates."""
    lam: float = 5.0
    """Weight of the expert MSE in the actor loss, relative to the normalised Q term with
    ``normalize_lambda`` (the paper's raw loss used 1; measured here with normalisation on the
    hospital: 1 lost every goal once RL updates began, 5 and 20 kept 70-80 %); 0 gives plain
    TD3, which is what the trainer uses for ``algo=td3``."""
    lam_near_obstacles: float = 0.0
    """Extra weight of the expert MSE on samples taken at an obstacle (the costmap marks the
    robot's centre inscribed: its footprint within about one 0.1 m pixel of a return;
    :func:`near_obstacle`): such a sample's MSE counts ``1 + lam_near_obstacles`` times. 0:
    every sample alike (the paper's). Keeps DWA's pull where the policy alone touches walls
    once ``lam`` has decayed (docs/learning.md)."""
    normalize_lambda: bool = True
    """TD3+BC-style scaling: divide the Q term by mean |Q| (detached), so ``lam`` is relative
    (without it the MSE is swamped once |Q| grows). Applies only when ``lam > 0``."""
    bc_target_clip: float = 0.98
    """Expert actions are clipped to ``[-clip, clip]`` (normalised units) as MSE targets."""
    reward_scale: float = 1.0
    """Rewards are multiplied by this inside the critic's TD target (returns shrink alike)."""
    network: Literal["fast", "paper"] = "fast"
    """Networks: ``fast`` (CPU default: half-resolution strided encoder, one encoder shared by
    the twin critics, no BatchNorm) or ``paper`` (the authors' conv + BatchNorm + pool)."""
    net_channels: tuple[int, int] | None = None
    """Conv channels of the two image stages (None: the network's default, fast (8, 16),
    paper (16, 32))."""
    net_hidden: tuple[int, int] | None = None
    """Widths of the two FC layers after the features (None: the network's default,
    fast (128, 128), paper (128, 64))."""

    def network_sizes(self) -> dict[str, tuple[int, ...]]:
        """The ``channels`` / ``hidden`` keyword arguments of the networks that are set."""
        sizes = {"channels": self.net_channels, "hidden": self.net_hidden}
        return {k: tuple(v) for k, v in sizes.items() if v is not None}

    def problems(self) -> list[str]:
        """What is wrong with these values, one message per field (empty: nothing)."""
        problems = []
        if self.policy_delay < 1:
            problems.append(f"policy_delay must be >= 1, got {self.policy_delay}")
        for name in ("policy_noise", "noise_clip", "lam", "lam_near_obstacles", "reward_scale"):
            value = getattr(self, name)
            if not np.isfinite(value):  # NaN passes every comparison below
                problems.append(f"{name} must be a finite number, got {value}")
            elif value < 0:
                problems.append(f"{name} must be >= 0, got {value}")
        for name in ("actor_lr", "critic_lr"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                problems.append(f"{name} must be a finite number > 0, got {value}")
        if not 0.0 < self.tau <= 1.0:
            problems.append(f"tau must be in (0, 1], got {self.tau}")
        if not 0.0 <= self.gamma <= 1.0:
            problems.append(f"gamma must be in [0, 1], got {self.gamma}")
        if not 0.0 < self.bc_target_clip <= 1.0:
            problems.append(f"bc_target_clip must be in (0, 1], got {self.bc_target_clip}")
        if self.network not in NETWORKS:
            names = " or ".join(repr(n) for n in NETWORKS)
            problems.append(f"network must be {names}, got {self.network!r}")
        return problems


@dataclass
class AgentConfig(AgentHyperparams):
    """Everything :class:`E2TD3Agent` is built from: the hyper-parameters and what the env and
    the run give (action bounds, costmap size, device, seed)."""

    action_low: Sequence[float] = tuple(float(x) for x in ACTION_LOW)
    """Lower action bounds ``(v [m/s], w [rad/s])`` (default: the default robot's; training
    passes its env's ``single_action_space.low``)."""
    action_high: Sequence[float] = tuple(float(x) for x in ACTION_HIGH)
    """Upper action bounds ``(v [m/s], w [rad/s])`` (see ``action_low``)."""
    image_size: int = 60
    """Costmap side [pixels]."""
    waypoint_scale: float = 3.0
    """Divisor of the waypoint coordinates inside the networks [m]."""
    device: str = "auto"
    """Torch device: ``"auto"`` (cuda if available, else cpu), ``"cpu"``, ``"cuda"``, ..."""
    seed: int = 0
    """Seeds the exploration-noise and smoothing-noise generators (weights: see trainer)."""
    people_k: int = 0
    """Rows of the ``people`` observation the networks read (0: none; the ``fast`` network
    only)."""
    clearance_sectors: int = 0
    """Sectors of the ``clearance`` observation the networks read (0: none; the ``fast``
    network only)."""
    speed_limit: dict[str, float] = field(default_factory=dict)
    """The actor's stopping-distance speed limit (``SpeedLimitSettings`` fields; empty: none;
    needs ``clearance_sectors``). Applied to the exploration and smoothing noise's actions too."""
    net_kwargs: dict[str, Any] = field(default_factory=dict)
    """Other keyword arguments of the networks (``feature_dim``, ...; see ``make_networks``)."""


INSCRIBED_COST = 253
"""costmap_2d's inscribed value: a cell whose centre is within the robot radius of a return."""


def near_obstacle(costmap: torch.Tensor) -> torch.Tensor:
    """``float32 (B, 1)``: 1 where the robot-centred costmap ``(B, S, S)`` is inscribed (or
    lethal) at the robot's centre (its central 2 x 2 pixels, 1 x 1 for an odd side), else 0."""
    c, lo = costmap.shape[-1] // 2, (costmap.shape[-1] + 1) % 2
    centre = costmap[:, c - lo : c + 1, c - lo : c + 1]
    return (centre.amax(dim=(1, 2)) >= INSCRIBED_COST).float().unsqueeze(-1)


def _extras(o: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, ...]:
    """The observation's extra inputs the networks read, in their order (``EXTRA_KEYS``)."""
    return tuple(o[k] for k in EXTRA_KEYS if k in o)


def inputs(o: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, ...]:
    """The networks' observation arguments in order: costmap, velocity, waypoint, then the
    people rows and the clearances when the observation has them."""
    return (o["costmap"], o["velocity"], o["waypoint"], *_extras(o))


def critic_inputs(
    o: Mapping[str, torch.Tensor], action_norm: torch.Tensor
) -> tuple[torch.Tensor, ...]:
    """The critics' arguments: costmap, velocity, waypoint, the action, then the extra inputs
    as :func:`inputs`."""
    return (o["costmap"], o["velocity"], o["waypoint"], action_norm, *_extras(o))


def _soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """``target <- tau * source + (1 - tau) * target`` for parameters and float buffers."""
    with torch.no_grad():
        for tp, sp in zip(target.parameters(), source.parameters(), strict=True):
            tp.lerp_(sp, tau)
        for tb, sb in zip(target.buffers(), source.buffers(), strict=True):
            if tb.dtype.is_floating_point:
                tb.lerp_(sb, tau)
            else:
                tb.copy_(sb)  # BatchNorm's num_batches_tracked


class E2TD3Agent:
    """Actor, twin critic, targets and optimisers: ``act``, ``update``, ``save``, ``load``."""

    def __init__(self, config: AgentConfig) -> None:
        self.config = config
        if config.network not in NETWORKS:
            raise ValueError(f"unknown network {config.network!r}; expected one of {NETWORKS}")
        if not 0.0 < config.bc_target_clip <= 1.0:
            raise ValueError(f"bc_target_clip must be in (0, 1], got {config.bc_target_clip}")
        self.device = resolve_device(config.device)
        kw = dict(
            action_low=config.action_low,
            action_high=config.action_high,
            image_size=config.image_size,
            waypoint_scale=config.waypoint_scale,
            **config.network_sizes(),
            **config.net_kwargs,
        )
        if config.people_k:
            kw["people_k"] = int(config.people_k)
        if config.clearance_sectors:
            kw["clearance_sectors"] = int(config.clearance_sectors)
        if config.speed_limit:
            kw["speed_limit"] = dict(config.speed_limit)
        actor, critic = make_networks(config.network, **kw)
        self.actor = actor.to(self.device)
        self.critic = critic.to(self.device)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        for net in (self.actor, self.critic, self.actor_target, self.critic_target):
            net.eval()
        for net in (self.actor_target, self.critic_target):
            net.requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=config.actor_lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=config.critic_lr)
        self.low: torch.Tensor = self.actor.action_low
        self.high: torch.Tensor = self.actor.action_high
        self.total_updates = 0
        seeds = np.random.SeedSequence([int(config.seed), 0xE2DD3]).generate_state(2)
        self.np_rng = np.random.default_rng(int(seeds[0]))
        self.torch_gen = torch.Generator(device=self.device)
        self.torch_gen.manual_seed(int(seeds[1]))

    # ------------------------------------------------------------------ acting
    def _obs_to_torch(self, obs: Mapping[str, Any]) -> tuple[dict[str, torch.Tensor], bool]:
        costmap = np.asarray(obs["costmap"])
        single = costmap.ndim == 2
        out = {}
        for key in OBS_KEYS + tuple(getattr(self.actor, "extra_keys", ())):
            x = np.asarray(obs[key])
            if single:
                x = x[None]
            out[key] = torch.as_tensor(x, device=self.device)
        return out, single

    @torch.no_grad()
    def act(self, obs: Mapping[str, Any], noise_std: float = 0.0) -> np.ndarray:
        """Policy action(s) in env units, ``float32 (N, 2)`` (or ``(2,)`` for one unbatched obs).

        Args:
            obs: observation dict, batched (leading ``N``) or single.
            noise_std: Gaussian exploration noise std in normalised units (fraction of each
                dimension's half-range; docs/design.md: 0.1). The noisy action is clipped to bounds.
        """
        o, single = self._obs_to_torch(obs)
        self.actor.eval()
        a = self.actor.normalized(*inputs(o)).cpu().numpy()
        if noise_std > 0.0:
            a = a + self.np_rng.normal(0.0, noise_std, size=a.shape)
            a = self._limited(self.actor, np.clip(a, -1.0, 1.0), o)
        a = np.clip(a, -1.0, 1.0)
        low = self.low.cpu().numpy()
        high = self.high.cpu().numpy()
        env_a = (low + (a + 1.0) * 0.5 * (high - low)).astype(np.float32)
        return env_a[0] if single else env_a

    # ------------------------------------------------------------------ learning
    def normalize(self, action: torch.Tensor) -> torch.Tensor:
        """Env-unit actions -> normalised ``[-1, 1]`` units."""
        return unscale_action(action, self.low, self.high)

    @torch.no_grad()
    def smoothed_target_action(self, nxt: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """TD3 target policy smoothing: ``clip(pi'(s') + clip(N(0, sigma~), -c, c), -1, 1)``."""
        cfg = self.config
        self.actor_target.eval()
        a_next = self.actor_target.normalized(*inputs(nxt))
        if cfg.policy_noise > 0.0:
            noise = (
                torch.randn(a_next.shape, generator=self.torch_gen, device=self.device)
                * cfg.policy_noise
            )
            a_next = a_next + noise.clamp(-cfg.noise_clip, cfg.noise_clip)
            a_next = self._limited(self.actor_target, a_next.clamp(-1.0, 1.0), nxt)
        return a_next.clamp(-1.0, 1.0)

    def _limited(self, actor: nn.Module, a_norm: Any, o: Mapping[str, torch.Tensor]) -> Any:
        """A noisy normalised action within ``actor``'s speed limit (as is; none set)."""
        if getattr(actor, "speed_limit", None) is None:
            return a_norm
        as_array = isinstance(a_norm, np.ndarray)
        a = torch.as_tensor(a_norm, dtype=torch.float32, device=self.device)
        out = actor.limit(a, *_extras(o))
        return out.cpu().numpy() if as_array else out

    @torch.no_grad()
    def critic_target_value(self, batch: Batch) -> torch.Tensor:
        """TD target ``y = r + gamma * (1 - terminated) * min(Q1', Q2')(s', a~)``, ``(B, 1)``.

        ``a~`` from :meth:`smoothed_target_action`. Truncation is not termination: a truncated
        transition bootstraps from ``s'``. An n-step batch brings its own discount
        (``gamma ** k``, ``Batch.discount``) for its ``k``-step reward sums.
        """
        cfg = self.config
        self.critic_target.eval()
        nxt = batch.next_obs
        a_next = self.smoothed_target_action(nxt)
        q1, q2 = self.critic_target(*critic_inputs(nxt, a_next))
        reward = batch.reward * cfg.reward_scale
        discount = cfg.gamma if batch.discount is None else batch.discount
        return reward + discount * (1.0 - batch.terminated) * torch.min(q1, q2)

    def bc_target(self, expert_action: torch.Tensor) -> torch.Tensor:
        """Expert actions (env units) -> normalised MSE targets inside the ``tanh`` range."""
        clip = self.config.bc_target_clip
        return self.normalize(expert_action).clamp(-clip, clip)

    def actor_loss(
        self, batch: Batch, critic_features: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """E2TD3 actor loss on ``batch`` with the networks in their current modes.

        ``-Q1(s, pi(s)).mean() + lam * MSE(pi(s), a_e)`` (normalised actions); with
        ``normalize_lambda`` (and ``lam > 0``) the Q term is divided by ``mean |Q1|``
        (detached). ``critic_features``: the critic's (detached) features of ``batch.obs``,
        to score ``pi(s)`` without encoding the images again (``fast`` network only).
        """
        cfg = self.config
        o = batch.obs
        pi = self.actor.normalized(*inputs(o))
        if critic_features is not None:
            q = self.critic.q1_from_features(critic_features, pi)
        else:
            q = self.critic.q1(*critic_inputs(o, pi))
        q_term = -q.mean()
        if cfg.normalize_lambda and cfg.lam > 0.0:
            q_term = q_term / q.abs().mean().detach().clamp_min(1e-6)
        # --- E2TD3: the expert regulariser (lam = 0 is TD3) -------------------------------
        target = self.bc_target(batch.expert_action)
        bc_mse = F.mse_loss(pi, target)
        bc_term = bc_mse
        if cfg.lam_near_obstacles > 0.0:
            per_sample = (pi - target).pow(2).mean(-1, keepdim=True)
            weight = 1.0 + cfg.lam_near_obstacles * near_obstacle(o["costmap"])
            bc_term = (weight * per_sample).mean()
        loss = q_term + cfg.lam * bc_term
        # -----------------------------------------------------------------------------------
        return loss, {
            "actor_loss": loss.item(),
            "q_pi": q.mean().item(),
            "bc_mse": bc_mse.item(),
        }

    def _critic_step(self, batch: Batch) -> tuple[dict[str, float], torch.Tensor | None]:
        """One critic regression step; returns metrics and the batch's features (fast net)."""
        y = self.critic_target_value(batch)
        self.critic.train()
        o = batch.obs
        a = self.normalize(batch.action)
        features = None
        if self.critic.shares_features:
            features = self.critic.features(*inputs(o))
            q1, q2 = self.critic.heads(features, a)
        else:
            q1, q2 = self.critic(*critic_inputs(o, a))
        critic_loss = F.mse_loss(q1, y) + F.mse_loss(q2, y)
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        self.critic.eval()
        metrics = {
            "critic_loss": critic_loss.item(),
            "q1": q1.mean().item(),
            "target_q": y.mean().item(),
        }
        return metrics, None if features is None else features.detach()

    def update(self, batch: Batch) -> dict[str, float]:
        """One TD3 iteration: a critic step, and every ``policy_delay`` an actor + target step."""
        cfg = self.config
        self.total_updates += 1
        metrics, features = self._critic_step(batch)
        if self.total_updates % cfg.policy_delay == 0:
            self.actor.train()  # critic stays in eval mode: it only scores pi(s)
            self.critic.requires_grad_(False)  # gradients flow through it, not into it
            loss, actor_metrics = self.actor_loss(batch, features)
            self.actor_opt.zero_grad(set_to_none=True)
            loss.backward()
            self.actor_opt.step()
            self.critic.requires_grad_(True)
            self.actor.eval()
            _soft_update(self.critic_target, self.critic, cfg.tau)
            _soft_update(self.actor_target, self.actor, cfg.tau)
            metrics.update(actor_metrics)
        return metrics

    # ------------------------------------------------------------------ warm start
    def bc_update(self, batch: Batch) -> dict[str, float]:
        """One behaviour-cloning step of the actor: ``MSE(pi(s), clip(a_e))``, normalised."""
        self.actor.train()
        o = batch.obs
        pi = self.actor.normalized(*inputs(o))
        loss = F.mse_loss(pi, self.bc_target(batch.expert_action))
        self.actor_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.actor_opt.step()
        self.actor.eval()
        return {"bc_mse": loss.item()}

    def critic_update(self, batch: Batch) -> dict[str, float]:
        """One critic step toward the current target actor's value (policy evaluation), then
        a Polyak step of the critic target; the actor is left alone."""
        metrics, _ = self._critic_step(batch)
        _soft_update(self.critic_target, self.critic, self.config.tau)
        return metrics

    def sync_targets(self) -> None:
        """Copy the actor and the critic into their targets (after a warm start)."""
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic_target.load_state_dict(self.critic.state_dict())

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        """Networks, optimisers, update counter and RNG states (all restorable exactly)."""
        return {
            "config": {
                k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self.config).items()
            },
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "total_updates": self.total_updates,
            "np_rng": self.np_rng.bit_generator.state,
            "torch_gen": self.torch_gen.get_state(),
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore from :meth:`state_dict` output."""
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critic_target.load_state_dict(state["critic_target"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.total_updates = int(state["total_updates"])
        self.np_rng.bit_generator.state = state["np_rng"]
        self.torch_gen.set_state(state["torch_gen"].cpu())
        for net in (self.actor, self.critic, self.actor_target, self.critic_target):
            net.eval()

    def save(self, path: str | Path) -> None:
        """Write :meth:`state_dict` to ``path`` with ``torch.save``."""
        torch.save(self.state_dict(), Path(path))

    def load(self, path: str | Path) -> None:
        """Read a file written by :meth:`save` (``weights_only``: no code is unpickled)."""
        state = torch.load(Path(path), map_location=self.device, weights_only=True)
        self.load_state_dict(state)
