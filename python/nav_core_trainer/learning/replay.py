"""Replay buffer for E2TD3: each costmap stored once, as ``uint8``.

Layout: one ring ("stream") per vector-env index. A stream is the env's observation sequence,
row after row; row ``j`` holds the observation ``s_t`` together with the transition that starts
from it (action, expert action, reward, terminated, truncated). The next observation ``s_{t+1}``
of row ``j`` is simply row ``j + 1`` of the same stream. When an episode ends, the true last
observation (``final_obs`` under SAME_STEP autoreset) is written as one extra observation-only
row (``valid = False``) before the next episode's first row. So next observations cost one row
per *episode*, not one per transition (the authors' buffer held two float64 copies, ~46 GB).

A row can be sampled when it is a transition (``valid``) and its successor row is written
(it is not the newest row of its stream). Sampling is uniform over those rows.

n-step returns (``sample(..., n_step=n, gamma=g)``): a sampled row's reward becomes the
discounted sum of up to ``n`` rewards of its stream, cut at the episode's end (terminated or
truncated) and at the newest row, and its next observation the row after the last one summed;
``Batch.discount`` carries ``g ** k`` for the ``k`` steps summed. The intermediate actions are
the behaviour policy's, so the target is biased off-policy; small ``n`` (3) is the usual
trade (DrQ-v2, Rainbow).

Memory per row for a 60x60 costmap: 3600 (uint8 image) + 4 * (2 + 2 + 2 + 2 + 1) (velocity,
waypoint, action, expert action, reward as float32) + 3 flags = 3639 bytes; 2e5 rows = 0.73 GB.
See :meth:`ReplayBuffer.bytes_per_row`.

Actions are stored in env units (what was sent to the env); the agent normalises them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

__all__ = ["Batch", "ReplayBuffer"]

OBS_KEYS = ("costmap", "velocity", "waypoint")


@dataclass
class Batch:
    """A mini-batch of transitions as torch tensors on one device.

    ``obs`` / ``next_obs``: dicts with ``costmap`` ``uint8 (B, S, S)``, ``velocity``
    ``float32 (B, 2)``, ``waypoint`` ``float32 (B, 2)``. ``action``, ``expert_action``:
    ``float32 (B, 2)`` in env units. ``reward``, ``terminated``, ``truncated``: ``float32 (B, 1)``
    (flags as 0/1).
    """

    obs: dict[str, torch.Tensor]
    action: torch.Tensor
    expert_action: torch.Tensor
    reward: torch.Tensor
    next_obs: dict[str, torch.Tensor]
    terminated: torch.Tensor
    truncated: torch.Tensor
    discount: torch.Tensor | None = None
    """``float32 (B, 1)``: the bootstrap's discount ``gamma ** k`` of n-step samples (``k`` the
    steps summed into ``reward``); None for one-step samples (the agent's ``gamma``)."""


class ReplayBuffer:
    """FIFO replay of ``capacity`` rows shared evenly between ``num_envs`` streams.

    Args:
        capacity: total rows (transitions plus one observation-only row per finished episode).
        num_envs: number of vector-env streams; every :meth:`add` takes one row per env.
        image_size: costmap side ``S`` [pixels].
        seed: seed of the buffer's own sampling generator (saved in :meth:`state_dict`).
        people_k: rows of the ``people`` observation, stored beside the others (0: none);
            ``float32 (k, 5)``, 20 k bytes per row.
        clearance_sectors: sectors of the ``clearance`` observation, stored beside the others
            (0: none); ``float32 (n,)``, 4 n bytes per row.
    """

    def __init__(
        self,
        capacity: int,
        num_envs: int,
        image_size: int = 60,
        seed: int = 0,
        people_k: int = 0,
        clearance_sectors: int = 0,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if capacity < 4 * num_envs:
            raise ValueError(
                f"capacity {capacity} is too small for {num_envs} envs: need at least "
                f"{4 * num_envs} rows (4 per env stream)"
            )
        self.num_envs = int(num_envs)
        self.stream_capacity = int(capacity) // self.num_envs
        self.capacity = self.stream_capacity * self.num_envs
        self.image_size = int(image_size)
        n, c, s = self.num_envs, self.stream_capacity, self.image_size
        self.costmap = np.zeros((n, c, s, s), dtype=np.uint8)
        self.velocity = np.zeros((n, c, 2), dtype=np.float32)
        self.waypoint = np.zeros((n, c, 2), dtype=np.float32)
        self.people_k = int(people_k)
        if self.people_k:
            self.people = np.zeros((n, c, self.people_k, 5), dtype=np.float32)
        self.clearance_sectors = int(clearance_sectors)
        if self.clearance_sectors:
            self.clearance = np.zeros((n, c, self.clearance_sectors), dtype=np.float32)
        self.obs_keys = OBS_KEYS + self._optional_arrays()
        self.action = np.zeros((n, c, 2), dtype=np.float32)
        self.expert_action = np.zeros((n, c, 2), dtype=np.float32)
        self.reward = np.zeros((n, c), dtype=np.float32)
        self.terminated = np.zeros((n, c), dtype=np.bool_)
        self.truncated = np.zeros((n, c), dtype=np.bool_)
        self.valid = np.zeros((n, c), dtype=np.bool_)
        self.pos = np.zeros(n, dtype=np.int64)  # next row to write, per stream
        self.count = np.zeros(n, dtype=np.int64)  # rows written so far (<= stream_capacity)
        self.rng = np.random.default_rng(seed)

    # ------------------------------------------------------------------ sizes
    def bytes_per_row(self) -> int:
        """Bytes one row occupies (image + vectors + flags)."""
        arrays = [getattr(self, k) for k in self._arrays() if k not in ("pos", "count")]
        return int(sum(a.nbytes for a in arrays) // self.capacity)

    def nbytes(self) -> int:
        """Total bytes of the stored arrays."""
        return self.bytes_per_row() * self.capacity

    def __len__(self) -> int:
        """Rows currently held (transitions and observation-only rows)."""
        return int(self.count.sum())

    def num_samplable(self) -> int:
        """Transitions that :meth:`sample` can return right now."""
        total = 0
        for e in range(self.num_envs):
            k = int(self.count[e])
            total += int(self.valid[e, :k].sum())
            if k and self.valid[e, (self.pos[e] - 1) % self.stream_capacity]:
                total -= 1  # newest row: its successor is not written yet
        return total

    # ------------------------------------------------------------------ writing
    def _write(self, envs: np.ndarray, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Write observation rows for streams ``envs`` and advance them; returns the rows."""
        rows = self.pos[envs].copy()
        for key in self.obs_keys:
            getattr(self, key)[envs, rows] = obs[key]
        self.pos[envs] = (rows + 1) % self.stream_capacity
        self.count[envs] = np.minimum(self.count[envs] + 1, self.stream_capacity)
        return rows

    def add(
        self,
        obs: dict[str, np.ndarray],
        action: np.ndarray,
        expert_action: np.ndarray,
        reward: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        final_obs: dict[str, np.ndarray] | None = None,
    ) -> None:
        """Store one vector step: a transition per env.

        Args:
            obs: the observations ``s_t`` the actions were chosen from (batched, leading ``N``).
            action: ``(N, 2)`` actions sent to the env [env units].
            expert_action: ``(N, 2)`` the expert's action for ``s_t`` [env units].
            reward: ``(N,)`` rewards.
            terminated, truncated: ``(N,)`` flags of this step.
            final_obs: batched true last observations; rows are read where
                ``terminated | truncated``. Required when any episode ended.
        """
        n = self.num_envs
        envs = np.arange(n)
        rows = self._write(envs, {k: np.asarray(obs[k]) for k in self.obs_keys})
        self.action[envs, rows] = np.asarray(action, dtype=np.float32).reshape(n, 2)
        self.expert_action[envs, rows] = np.asarray(expert_action, dtype=np.float32).reshape(n, 2)
        self.reward[envs, rows] = np.asarray(reward, dtype=np.float32).reshape(n)
        term = np.asarray(terminated, dtype=np.bool_).reshape(n)
        trunc = np.asarray(truncated, dtype=np.bool_).reshape(n)
        self.terminated[envs, rows] = term
        self.truncated[envs, rows] = trunc
        self.valid[envs, rows] = True
        done = np.flatnonzero(term | trunc)
        if done.size:
            if final_obs is None:
                raise ValueError(
                    "final_obs is required when an episode ends (terminated or truncated): "
                    "pass the true last observations (info['final_obs'] under SAME_STEP)"
                )
            self._write_final(done, {k: np.asarray(final_obs[k])[done] for k in self.obs_keys})

    def _write_final(self, envs: np.ndarray, obs: dict[str, np.ndarray]) -> None:
        rows = self._write(envs, obs)
        self.action[envs, rows] = 0.0
        self.expert_action[envs, rows] = 0.0
        self.reward[envs, rows] = 0.0
        self.terminated[envs, rows] = False
        self.truncated[envs, rows] = False
        self.valid[envs, rows] = False

    def close_episodes(self, next_obs: dict[str, np.ndarray]) -> np.ndarray:
        """End every open episode as a truncation whose last observation is ``next_obs``.

        Used when the trainer resets all envs outside the env's own episode ends (checkpoint
        resets, Ctrl-C): the newest transition of each stream that still waits for its
        successor is marked ``truncated`` (so it bootstraps) and ``next_obs`` is written as its
        successor. Returns the env indices that were closed.
        """
        newest = (self.pos - 1) % self.stream_capacity
        envs = np.arange(self.num_envs)
        open_envs = envs[(self.count > 0) & self.valid[envs, newest]]
        if open_envs.size:
            self.truncated[open_envs, newest[open_envs]] = True
            self._write_final(
                open_envs, {k: np.asarray(next_obs[k])[open_envs] for k in self.obs_keys}
            )
        return open_envs

    # ------------------------------------------------------------------ sampling
    def sample_indices(self, batch_size: int) -> tuple[np.ndarray, np.ndarray]:
        """Uniform ``(env, row)`` indices of ``batch_size`` samplable transitions."""
        if self.num_samplable() == 0:
            raise ValueError("the replay buffer holds no complete transition yet: add() first")
        counts = self.count
        cum = np.cumsum(counts)
        total = int(cum[-1])
        newest = (self.pos - 1) % self.stream_capacity
        envs_out: list[np.ndarray] = []
        rows_out: list[np.ndarray] = []
        need = int(batch_size)
        while need > 0:
            u = self.rng.integers(0, total, size=need)
            e = np.searchsorted(cum, u, side="right")
            r = u - (cum[e] - counts[e])
            ok = self.valid[e, r] & (r != newest[e])
            envs_out.append(e[ok])
            rows_out.append(r[ok])
            need -= int(ok.sum())
        return np.concatenate(envs_out), np.concatenate(rows_out)

    def sample(
        self,
        batch_size: int,
        device: torch.device | str = "cpu",
        n_step: int = 1,
        gamma: float = 0.99,
    ) -> Batch:
        """A uniform mini-batch of transitions as torch tensors on ``device``; with ``n_step``
        > 1, n-step transitions discounted by ``gamma`` (module doc)."""
        e, r = self.sample_indices(batch_size)
        dev = torch.device(device)

        def t(x: np.ndarray) -> torch.Tensor:
            return torch.from_numpy(np.ascontiguousarray(x)).to(dev, non_blocking=True)

        def col(x: np.ndarray) -> torch.Tensor:
            return t(x.astype(np.float32).reshape(-1, 1))

        if n_step > 1:
            last, reward, steps = self._n_step_window(e, r, int(n_step), float(gamma))
            discount: torch.Tensor | None = col(np.power(np.float32(gamma), steps))
        else:
            last, reward, discount = r, self.reward[e, r], None
        rn = (last + 1) % self.stream_capacity
        return Batch(
            obs={k: t(getattr(self, k)[e, r]) for k in self.obs_keys},
            action=t(self.action[e, r]),
            expert_action=t(self.expert_action[e, r]),
            reward=col(reward),
            next_obs={k: t(getattr(self, k)[e, rn]) for k in self.obs_keys},
            terminated=col(self.terminated[e, last]),
            truncated=col(self.truncated[e, last]),
            discount=discount,
        )

    def _n_step_window(
        self, e: np.ndarray, r: np.ndarray, n_step: int, gamma: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For samplable rows ``(e, r)``: the last row summed, the discounted reward sum and
        the number of steps summed (1 to ``n_step``), stopping after an episode's last
        transition and before a row whose successor is not written yet."""
        cap = self.stream_capacity
        newest = (self.pos[e] - 1) % cap
        last = r.copy()
        reward = self.reward[e, r].astype(np.float64)
        steps = np.ones(r.shape, dtype=np.int64)
        going = ~(self.terminated[e, r] | self.truncated[e, r])
        for j in range(1, n_step):
            nxt = (r + j) % cap
            going &= self.valid[e, nxt] & (nxt != newest)
            if not going.any():
                break
            reward[going] += gamma**j * self.reward[e[going], nxt[going]]
            last[going] = nxt[going]
            steps[going] = j + 1
            going &= ~(self.terminated[e, nxt] | self.truncated[e, nxt])
        return last, reward.astype(np.float32), steps

    # ------------------------------------------------------------------ checkpoints
    _ARRAYS = (
        "costmap", "velocity", "waypoint", "action", "expert_action", "reward",
        "terminated", "truncated", "valid", "pos", "count",
    )  # fmt: skip

    def _arrays(self) -> tuple[str, ...]:
        """The arrays a checkpoint holds (``people`` and ``clearance`` only when stored)."""
        return self._ARRAYS + self._optional_arrays()

    def _optional_arrays(self) -> tuple[str, ...]:
        """The observation arrays stored only when the observation has them, in the order the
        networks read them (``networks.EXTRA_KEYS``)."""
        return (("people",) if self.people_k else ()) + (
            ("clearance",) if self.clearance_sectors else ()
        )

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to restore the buffer exactly (arrays are not copied)."""
        state: dict[str, Any] = {k: getattr(self, k) for k in self._arrays()}
        state["rng_state"] = self.rng.bit_generator.state
        state["shape"] = (self.num_envs, self.stream_capacity, self.image_size)
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore from :meth:`state_dict` output; the buffer's shape must match."""
        shape = tuple(int(x) for x in state["shape"])
        mine = (self.num_envs, self.stream_capacity, self.image_size)
        if shape != mine:
            raise ValueError(
                f"replay buffer shape mismatch: checkpoint has (envs, rows/env, image) = {shape}, "
                f"this buffer is {mine}; use the same num_envs, buffer_size and image size"
            )
        for k in self._arrays():
            getattr(self, k)[...] = state[k]
        self.rng.bit_generator.state = state["rng_state"]

    def save(self, path: str) -> None:
        """Write the buffer to ``path`` (an uncompressed ``.npz``; only the rows written so far)."""
        state = self.state_dict()
        rng = state.pop("rng_state")
        shape = state.pop("shape")
        rows = int(self.count.max())
        arrays = {k: (v if k in ("pos", "count") else v[:, :rows]) for k, v in state.items()}
        np.savez(
            path,
            shape=np.asarray(shape, dtype=np.int64),
            rows=np.asarray(rows, dtype=np.int64),
            rng_state=np.asarray(repr(rng)),
            **arrays,
        )

    def load(self, path: str) -> None:
        """Read a buffer written by :meth:`save`."""
        import ast

        with np.load(path, allow_pickle=False) as f:
            shape = tuple(int(x) for x in f["shape"])
            mine = (self.num_envs, self.stream_capacity, self.image_size)
            if shape != mine:
                raise ValueError(
                    f"replay buffer shape mismatch: {path} has (envs, rows/env, image) = "
                    f"{shape}, this buffer is {mine}; use the same num_envs, buffer_size and "
                    "image size"
                )
            rows = int(f["rows"])
            state: dict[str, Any] = {}
            for k in self._arrays():
                if k in ("pos", "count"):
                    state[k] = f[k]
                else:
                    full = np.zeros_like(getattr(self, k))
                    full[:, :rows] = f[k]
                    state[k] = full
            state["shape"] = tuple(int(x) for x in f["shape"])
            state["rng_state"] = ast.literal_eval(str(f["rng_state"]))
        self.load_state_dict(state)
