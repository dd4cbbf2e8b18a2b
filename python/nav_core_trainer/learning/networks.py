"""Actors and twin-Q critics for E2TD3: the paper's network and a lean one for CPUs.

Every network reads the raw observation exactly as the environment returns it:

* ``costmap``  ``uint8 (B, S, S)``, robot-centred, heading up (``docs/conventions.md``),
* ``velocity`` ``float32 (B, 2)``, measured ``(v [m/s], w [rad/s])``,
* ``waypoint`` ``float32 (B, 2)``, next waypoint ``(x, y)`` in the robot frame [m].

Input scaling lives inside the modules (``uint8 / 255``, velocity divided by the action
bounds, waypoint divided by ``waypoint_scale``), so an exported actor needs no preprocessing.

Two families, chosen by name with :func:`make_networks`:

* ``paper`` (:class:`Actor`, :class:`Critic`), the authors' network (paper Fig. 3): the image
  goes through two conv layers with BatchNorm, ReLU and max-pool; velocity and waypoint (and
  the action, in the critic) each go through a small MLP branch; everything is concatenated
  and passed through FC 128 -> 64 -> output. Each twin head has its own image encoder.
  BatchNorm makes train/eval mode matter: the agent keeps every network in eval mode except
  the one being trained inside ``update``.
* ``fast`` (:class:`FastActor`, :class:`FastCritic`), the CPU default: the costmap is
  max-pooled to half resolution (60x60 at 0.1 m -> 30x30 at 0.2 m, still 6 x 6 m; a 1.2 m door
  stays 6 cells wide and max-pooling keeps every lethal cell), two strided convs (no pooling,
  no BatchNorm) and one linear layer with LayerNorm make a compact feature vector. The twin
  critic heads share ONE image encoder (DrQ-v2's layout); the actor keeps a small encoder of
  its own, so behaviour cloning can shape it and an exported actor stands alone.

Each critic head returns ONE Q value (the authors' critic returned two).

Actions: the actor ends in ``tanh``; :meth:`Actor.normalized` returns that ``[-1, 1]`` value
and :meth:`Actor.forward` maps it affinely onto ``[low, high]`` in env units. The critic takes
actions in the normalised ``[-1, 1]`` space.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import torch
from torch import nn

from nav_core.clearance import CLEARANCE_RANGE
from nav_core_trainer.learning.speed_limit import SpeedLimitSettings, StoppingSpeedLimit

__all__ = [
    "NETWORKS",
    "Actor",
    "CostmapEncoder",
    "Critic",
    "FastActor",
    "FastCritic",
    "LeanCostmapEncoder",
    "make_networks",
    "scale_action",
    "unscale_action",
]

NETWORKS = ("fast", "paper")
"""Network families known to :func:`make_networks`."""


def scale_action(a_norm: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """Map a normalised action in ``[-1, 1]`` affinely onto ``[low, high]`` (env units)."""
    return low + (a_norm + 1.0) * 0.5 * (high - low)


def unscale_action(a: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """Inverse of :func:`scale_action`: env units ``[low, high]`` -> ``[-1, 1]``."""
    return 2.0 * (a - low) / (high - low) - 1.0


class CostmapEncoder(nn.Module):
    """Two conv + max-pool + BatchNorm + ReLU stages over a ``uint8 (B, S, S)`` costmap.

    Output: a flat feature vector of :attr:`out_dim` floats per sample.
    """

    def __init__(self, image_size: int = 60, channels: Sequence[int] = (16, 32)) -> None:
        super().__init__()
        c1, c2 = int(channels[0]), int(channels[1])
        # Max-pool comes right after each conv, before BatchNorm and ReLU: the result is the
        # same kind of layer, and normalising the pooled map is about 3x cheaper on a CPU.
        self.net = nn.Sequential(
            # 60x60 -> 30x30 (stride 2) -> 15x15 (pool)
            nn.Conv2d(1, c1, kernel_size=5, stride=2, padding=2),
            nn.MaxPool2d(2),
            nn.BatchNorm2d(c1),
            nn.ReLU(),
            # 15x15 -> 15x15 -> 7x7 (pool)
            nn.Conv2d(c1, c2, kernel_size=3, stride=1, padding=1),
            nn.MaxPool2d(2),
            nn.BatchNorm2d(c2),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            was_training = self.net.training
            self.net.eval()
            probe = self.net(torch.zeros(1, 1, image_size, image_size))
            self.net.train(was_training)
        self.out_dim = int(probe.shape[1])
        self.image_size = int(image_size)
        # NHWC ("channels_last") makes the CPU max-pool kernels several times faster
        self.net.to(memory_format=torch.channels_last)

    def forward(self, costmap: torch.Tensor) -> torch.Tensor:
        """``uint8 (B, S, S)`` (any dtype accepted) -> ``float32 (B, out_dim)``."""
        x = (costmap.to(torch.float32) / 255.0).unsqueeze(1)
        return self.net(x.contiguous(memory_format=torch.channels_last))


def _branch(in_dim: int, out_dim: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(in_dim, out_dim), nn.ReLU())


def _head(in_dim: int, hidden: Sequence[int], out_dim: int) -> nn.Sequential:
    h1, h2 = int(hidden[0]), int(hidden[1])
    return nn.Sequential(
        nn.Linear(in_dim, h1), nn.ReLU(), nn.Linear(h1, h2), nn.ReLU(), nn.Linear(h2, out_dim)
    )


class _ObsEncoder(nn.Module):
    """Costmap CNN + velocity branch + waypoint branch, concatenated."""

    velocity_scale: torch.Tensor
    waypoint_scale: torch.Tensor

    def __init__(
        self,
        image_size: int,
        velocity_scale: torch.Tensor,
        waypoint_scale: float,
        channels: Sequence[int],
        branch_dim: int,
    ) -> None:
        super().__init__()
        self.costmap = CostmapEncoder(image_size, channels)
        self.velocity = _branch(2, branch_dim)
        self.waypoint = _branch(2, branch_dim)
        self.register_buffer("velocity_scale", velocity_scale.clone().to(torch.float32))
        self.register_buffer("waypoint_scale", torch.tensor(float(waypoint_scale)))
        self.out_dim = self.costmap.out_dim + 2 * branch_dim

    def forward(
        self, costmap: torch.Tensor, velocity: torch.Tensor, waypoint: torch.Tensor
    ) -> torch.Tensor:
        img = self.costmap(costmap)
        vel = self.velocity(velocity.to(torch.float32) / self.velocity_scale)
        wp = self.waypoint(waypoint.to(torch.float32) / self.waypoint_scale)
        return torch.cat([img, vel, wp], dim=1)


def _bounds(
    action_low: Sequence[float], action_high: Sequence[float]
) -> tuple[torch.Tensor, torch.Tensor]:
    low = torch.as_tensor(list(action_low), dtype=torch.float32)
    high = torch.as_tensor(list(action_high), dtype=torch.float32)
    if low.shape != (2,) or high.shape != (2,):
        raise ValueError(
            f"action bounds must be (v, w) pairs, got low={list(action_low)}, "
            f"high={list(action_high)}"
        )
    if not bool(torch.all(high > low)):
        raise ValueError(f"action bounds need high > low per dim, got low={low}, high={high}")
    return low, high


class Actor(nn.Module):
    """Deterministic policy ``pi(s)``: raw observation -> ``(v [m/s], w [rad/s])``.

    Args:
        action_low, action_high: env action bounds ``(v, w)``, e.g. ``(-0.5, -1.5)``,
            ``(1.5, 1.5)``.
        image_size: costmap side ``S`` [pixels].
        waypoint_scale: divisor for the waypoint coordinates [m] (about the waypoint distance).
        channels: conv channels of the two image stages.
        branch_dim: width of the velocity / waypoint MLP branches.
        hidden: widths of the two FC layers after concatenation.
    """

    action_low: torch.Tensor
    action_high: torch.Tensor

    def __init__(
        self,
        action_low: Sequence[float],
        action_high: Sequence[float],
        image_size: int = 60,
        waypoint_scale: float = 3.0,
        channels: Sequence[int] = (16, 32),
        branch_dim: int = 32,
        hidden: Sequence[int] = (128, 64),
    ) -> None:
        super().__init__()
        low, high = _bounds(action_low, action_high)
        self.register_buffer("action_low", low)
        self.register_buffer("action_high", high)
        vel_scale = torch.maximum(low.abs(), high.abs())
        self.encoder = _ObsEncoder(image_size, vel_scale, waypoint_scale, channels, branch_dim)
        self.head = _head(self.encoder.out_dim, hidden, 2)
        self.image_size = int(image_size)

    def normalized(
        self, costmap: torch.Tensor, velocity: torch.Tensor, waypoint: torch.Tensor
    ) -> torch.Tensor:
        """The action in normalised units, ``tanh`` output in ``[-1, 1]``, shape ``(B, 2)``."""
        return torch.tanh(self.head(self.encoder(costmap, velocity, waypoint)))

    def forward(
        self, costmap: torch.Tensor, velocity: torch.Tensor, waypoint: torch.Tensor
    ) -> torch.Tensor:
        """The action in env units ``[low, high]``, shape ``(B, 2)``."""
        a = self.normalized(costmap, velocity, waypoint)
        return scale_action(a, self.action_low, self.action_high)


class Critic(nn.Module):
    """Twin Q networks ``Q1(s, a)``, ``Q2(s, a)``; ``a`` in normalised ``[-1, 1]`` units.

    Each head has its own image encoder and returns ONE value per sample, shape ``(B, 1)``.
    Constructor arguments as in :class:`Actor`.
    """

    def __init__(
        self,
        action_low: Sequence[float],
        action_high: Sequence[float],
        image_size: int = 60,
        waypoint_scale: float = 3.0,
        channels: Sequence[int] = (16, 32),
        branch_dim: int = 32,
        hidden: Sequence[int] = (128, 64),
    ) -> None:
        super().__init__()
        low, high = _bounds(action_low, action_high)
        vel_scale = torch.maximum(low.abs(), high.abs())
        self.enc1 = _ObsEncoder(image_size, vel_scale, waypoint_scale, channels, branch_dim)
        self.act1 = _branch(2, branch_dim)
        self.head1 = _head(self.enc1.out_dim + branch_dim, hidden, 1)
        self.enc2 = _ObsEncoder(image_size, vel_scale, waypoint_scale, channels, branch_dim)
        self.act2 = _branch(2, branch_dim)
        self.head2 = _head(self.enc2.out_dim + branch_dim, hidden, 1)

    #: BatchNorm inside: the actor step must re-run the critic in eval mode (see the agent).
    shares_features = False

    def q1(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        action_norm: torch.Tensor,
    ) -> torch.Tensor:
        """First Q head only (used by the actor loss), shape ``(B, 1)``."""
        z = torch.cat([self.enc1(costmap, velocity, waypoint), self.act1(action_norm)], dim=1)
        return self.head1(z)

    def q2(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        action_norm: torch.Tensor,
    ) -> torch.Tensor:
        """Second Q head, shape ``(B, 1)``."""
        z = torch.cat([self.enc2(costmap, velocity, waypoint), self.act2(action_norm)], dim=1)
        return self.head2(z)

    def forward(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        action_norm: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Both heads: ``(Q1, Q2)``, each ``(B, 1)``."""
        return (
            self.q1(costmap, velocity, waypoint, action_norm),
            self.q2(costmap, velocity, waypoint, action_norm),
        )


# ---------------------------------------------------------------------------- fast network
class LeanCostmapEncoder(nn.Module):
    """``uint8 (B, S, S)`` costmap -> ``float32 (B, feature_dim)``, cheap on a CPU.

    Max-pool 2x2 on the raw ``uint8`` image (``S`` -> ``S/2``: any lethal cell survives; done
    as two strided maxima, many times faster on a CPU than ``MaxPool2d`` on floats), then
    conv ``c1`` @ 4x4 stride 2, ReLU,
    conv ``c2`` @ 3x3 stride 2, ReLU, flatten, linear to ``feature_dim``, LayerNorm, tanh
    (DrQ-v2's trunk: a bounded, normalised feature for the MLP heads). For ``S = 60``:
    30x30 -> 14x14 -> 6x6. The default sizes were chosen by measured update speed on a
    2-core CPU (``benchmarks/bench_updates.py``).
    """

    def __init__(
        self, image_size: int = 60, channels: Sequence[int] = (8, 16), feature_dim: int = 64
    ) -> None:
        super().__init__()
        c1, c2 = int(channels[0]), int(channels[1])
        if image_size < 16 or image_size % 2:
            raise ValueError(
                f"the fast encoder needs an even costmap side of at least 16, got {image_size}"
            )
        self.conv = nn.Sequential(
            nn.Conv2d(1, c1, kernel_size=4, stride=2),
            nn.ReLU(),
            nn.Conv2d(c1, c2, kernel_size=3, stride=2),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            flat = int(self.conv(torch.zeros(1, 1, image_size // 2, image_size // 2)).shape[1])
        self.trunk = nn.Sequential(
            nn.Linear(flat, int(feature_dim)), nn.LayerNorm(int(feature_dim)), nn.Tanh()
        )
        self.image_size = int(image_size)
        self.out_dim = int(feature_dim)

    def forward(self, costmap: torch.Tensor) -> torch.Tensor:
        """``uint8 (B, S, S)`` (any dtype accepted) -> ``float32 (B, out_dim)``."""
        rows = torch.maximum(costmap[:, 0::2], costmap[:, 1::2])
        pooled = torch.maximum(rows[:, :, 0::2], rows[:, :, 1::2])
        x = (pooled.to(torch.float32) / 255.0).unsqueeze(1)
        return self.trunk(self.conv(x))


class _Scales(nn.Module):
    """Velocity and waypoint divided by fixed scales, concatenated: ``(B, 4)``."""

    velocity_scale: torch.Tensor
    waypoint_scale: torch.Tensor

    def __init__(self, velocity_scale: torch.Tensor, waypoint_scale: float) -> None:
        super().__init__()
        self.register_buffer("velocity_scale", velocity_scale.clone().to(torch.float32))
        self.register_buffer("waypoint_scale", torch.tensor(float(waypoint_scale)))

    def forward(self, velocity: torch.Tensor, waypoint: torch.Tensor) -> torch.Tensor:
        v = velocity.to(torch.float32) / self.velocity_scale
        w = waypoint.to(torch.float32) / self.waypoint_scale
        return torch.cat([v, w], dim=1)


def _mlp(in_dim: int, hidden: Sequence[int], out_dim: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(in_dim, int(h)), nn.ReLU()]
        in_dim = int(h)
    layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


class PeopleEncoder(nn.Module):
    """``float32 (B, k, 5)`` people rows ``(present, x, y, vx, vy)`` (robot frame, m and m/s)
    -> ``float32 (B, out_dim)``.

    One small MLP per row (shared), its ReLU output zeroed for absent rows, then the maximum
    over the rows: the feature does not depend on the rows' order or on how many are present
    (a deep set). Positions are divided by ``position_scale``, velocities by
    ``velocity_scale``.
    """

    def __init__(
        self, out_dim: int = 32, position_scale: float = 3.0, velocity_scale: float = 1.5
    ) -> None:
        super().__init__()
        self.row = nn.Sequential(
            nn.Linear(4, out_dim), nn.ReLU(), nn.Linear(out_dim, out_dim), nn.ReLU()
        )
        scale = [position_scale, position_scale, velocity_scale, velocity_scale]
        self.register_buffer("scale", torch.tensor(scale, dtype=torch.float32))
        self.out_dim = int(out_dim)

    def forward(self, people: torch.Tensor) -> torch.Tensor:
        """``(B, k, 5)`` -> ``(B, out_dim)``."""
        people = people.to(torch.float32)
        present = (people[..., :1] > 0.5).to(torch.float32)
        # absent rows may hold anything (inf beyond the nearest): zero them before the MLP
        rows = torch.where(
            present > 0, people[..., 1:] / self.scale, torch.zeros_like(people[..., 1:])
        )
        return (self.row(rows) * present).amax(dim=1)


class FastActor(nn.Module):
    """The CPU default policy: :class:`LeanCostmapEncoder` + MLP over (image, v, w, waypoint).

    Same interface as :class:`Actor` (``normalized``, ``forward``, ``action_low``/``high``,
    ``image_size``). Args as :class:`Actor`; ``feature_dim`` is the encoder's output width.
    """

    action_low: torch.Tensor
    action_high: torch.Tensor

    def __init__(
        self,
        action_low: Sequence[float],
        action_high: Sequence[float],
        image_size: int = 60,
        waypoint_scale: float = 3.0,
        channels: Sequence[int] = (8, 16),
        feature_dim: int = 64,
        hidden: Sequence[int] = (128, 128),
        people_k: int = 0,
        clearance_sectors: int = 0,
        speed_limit: Mapping[str, float] | None = None,
    ) -> None:
        super().__init__()
        low, high = _bounds(action_low, action_high)
        self.register_buffer("action_low", low)
        self.register_buffer("action_high", high)
        self.costmap = LeanCostmapEncoder(image_size, channels, feature_dim)
        self.scales = _Scales(torch.maximum(low.abs(), high.abs()), waypoint_scale)
        extra_dim = _init_extra_inputs(self, people_k, clearance_sectors)
        self.head = _mlp(self.costmap.out_dim + 4 + extra_dim, hidden, 2)
        self.image_size = int(image_size)
        self.speed_limit: StoppingSpeedLimit | None = None
        if speed_limit:  # the last layer: a linear speed it can stop from (speed_limit.py)
            if not clearance_sectors:
                raise ValueError("the speed limit reads the clearance input: clearance_sectors > 0")
            self.speed_limit = StoppingSpeedLimit(
                clearance_sectors, SpeedLimitSettings(**speed_limit)
            )

    def normalized(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        *extras: torch.Tensor,
    ) -> torch.Tensor:
        """The action in normalised units, ``tanh`` output in ``[-1, 1]``, shape ``(B, 2)``.
        ``extras``: the inputs of :attr:`extra_keys`, in that order. With a speed limit the
        linear speed is the limited one (:meth:`limit`)."""
        z = _features(self, costmap, velocity, waypoint, extras)
        return self.limit(torch.tanh(self.head(z)), *extras)

    def limit(self, a_norm: torch.Tensor, *extras: torch.Tensor) -> torch.Tensor:
        """``a_norm`` (normalised ``(B, 2)``) with its linear speed within the speed limit
        for these observations' clearances; unchanged without one (the trainer applies it to
        the noisy actions too, so every action it executes or bootstraps from obeys it)."""
        if self.speed_limit is None:
            return a_norm
        clearance = extras[self.extra_keys.index("clearance")]
        lo, hi = self.action_low[0], self.action_high[0]
        v = self.speed_limit(scale_action(a_norm[:, 0], lo, hi), clearance)
        return torch.stack((unscale_action(v, lo, hi), a_norm[:, 1]), dim=1)

    def forward(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        *extras: torch.Tensor,
    ) -> torch.Tensor:
        """The action in env units ``[low, high]``, shape ``(B, 2)``."""
        a = self.normalized(costmap, velocity, waypoint, *extras)
        return scale_action(a, self.action_low, self.action_high)


class FastCritic(nn.Module):
    """Twin Q heads over ONE shared :class:`LeanCostmapEncoder`; ``a`` in ``[-1, 1]`` units.

    Besides :class:`Critic`'s interface (``q1``, ``q2``, ``forward``) it exposes the split
    :meth:`features` / :meth:`heads`, so one update encodes each batch of images once: the
    critic regression and the actor's ``Q1(s, pi(s))`` reuse the same (detached) features.
    """

    #: no BatchNorm: the actor step may reuse the critic step's features.
    shares_features = True

    def __init__(
        self,
        action_low: Sequence[float],
        action_high: Sequence[float],
        image_size: int = 60,
        waypoint_scale: float = 3.0,
        channels: Sequence[int] = (8, 16),
        feature_dim: int = 64,
        hidden: Sequence[int] = (128, 128),
        people_k: int = 0,
        clearance_sectors: int = 0,
    ) -> None:
        super().__init__()
        low, high = _bounds(action_low, action_high)
        self.costmap = LeanCostmapEncoder(image_size, channels, feature_dim)
        self.scales = _Scales(torch.maximum(low.abs(), high.abs()), waypoint_scale)
        extra_dim = _init_extra_inputs(self, people_k, clearance_sectors)
        in_dim = self.costmap.out_dim + 4 + extra_dim + 2
        self.head1 = _mlp(in_dim, hidden, 1)
        self.head2 = _mlp(in_dim, hidden, 1)

    def features(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        *extras: torch.Tensor,
    ) -> torch.Tensor:
        """The shared observation features, ``(B, feature_dim + 4 [+ the extra inputs'])``."""
        return _features(self, costmap, velocity, waypoint, extras)

    def heads(
        self, features: torch.Tensor, action_norm: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Both Q values from :meth:`features` output, each ``(B, 1)``."""
        z = torch.cat([features, action_norm], dim=1)
        return self.head1(z), self.head2(z)

    def q1_from_features(self, features: torch.Tensor, action_norm: torch.Tensor) -> torch.Tensor:
        """First Q head from :meth:`features` output, ``(B, 1)``."""
        return self.head1(torch.cat([features, action_norm], dim=1))

    def q1(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        action_norm: torch.Tensor,
        *extras: torch.Tensor,
    ) -> torch.Tensor:
        """First Q head only, shape ``(B, 1)``."""
        features = self.features(costmap, velocity, waypoint, *extras)
        return self.q1_from_features(features, action_norm)

    def q2(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        action_norm: torch.Tensor,
        *extras: torch.Tensor,
    ) -> torch.Tensor:
        """Second Q head, shape ``(B, 1)``."""
        return self.heads(self.features(costmap, velocity, waypoint, *extras), action_norm)[1]

    def forward(
        self,
        costmap: torch.Tensor,
        velocity: torch.Tensor,
        waypoint: torch.Tensor,
        action_norm: torch.Tensor,
        *extras: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Both heads: ``(Q1, Q2)``, each ``(B, 1)``."""
        return self.heads(self.features(costmap, velocity, waypoint, *extras), action_norm)


EXTRA_KEYS = ("people", "clearance")
"""The observation keys beyond costmap, velocity and waypoint a fast network may read, in the
order its ``extras`` arguments take them."""


def _init_extra_inputs(net: FastActor | FastCritic, people_k: int, clearance_sectors: int) -> int:
    """Sets up ``net``'s extra inputs (``people``: a :class:`PeopleEncoder`; ``clearance``:
    the sectors' clearances [m] divided by ``CLEARANCE_RANGE``) and returns their width."""
    net.people = PeopleEncoder() if people_k > 0 else None
    net.people_k = int(people_k)
    net.clearance_sectors = int(clearance_sectors)
    net.extra_keys = tuple(
        key for key, n in zip(EXTRA_KEYS, (people_k, clearance_sectors), strict=True) if n > 0
    )
    return (0 if net.people is None else net.people.out_dim) + net.clearance_sectors


def _features(
    net: FastActor | FastCritic,
    costmap: torch.Tensor,
    velocity: torch.Tensor,
    waypoint: torch.Tensor,
    extras: Sequence[torch.Tensor],
) -> torch.Tensor:
    """The fast networks' observation features: image, scaled (v, w, waypoint), then each
    extra input the network reads (``net.extra_keys``, which it then requires)."""
    if len(extras) != len(net.extra_keys):
        raise ValueError(
            f"this network reads {' and '.join(net.extra_keys) or 'no extra inputs'}: pass "
            f"them after the waypoint ((B, k, 5) people rows, (B, n) clearances), "
            f"got {len(extras)} extra inputs"
        )
    parts = [net.costmap(costmap), net.scales(velocity, waypoint)]
    for key, x in zip(net.extra_keys, extras, strict=True):
        if key == "people":
            parts.append(net.people(x))
        else:
            parts.append(x.to(torch.float32) / CLEARANCE_RANGE)
    return torch.cat(parts, dim=1)


def make_networks(network: str, **kwargs: Any) -> tuple[nn.Module, nn.Module]:
    """``(actor, critic)`` of the named family (:data:`NETWORKS`) built with ``kwargs``.

    ``kwargs``: ``action_low``, ``action_high``, ``image_size``, ``waypoint_scale`` and the
    family's own sizes (``channels``, ``hidden``; ``feature_dim`` for ``fast``, ``branch_dim``
    for ``paper``).
    """
    speed_limit = kwargs.pop("speed_limit", None)  # the actor's last layer only
    if network == "fast":
        return FastActor(**kwargs, speed_limit=speed_limit), FastCritic(**kwargs)
    if network == "paper":
        if kwargs.pop("people_k", 0) or kwargs.pop("clearance_sectors", 0) or speed_limit:
            raise ValueError(
                "the people and clearance inputs and the speed limit exist in the fast network only"
            )
        return Actor(**kwargs), Critic(**kwargs)
    raise ValueError(f"unknown network {network!r}; expected one of {list(NETWORKS)}")
