"""Load an exported E2TD3 actor and run it on nav_core observations (torch + numpy only).

This module imports nothing from the trainer, so it can live in ``nav_core`` itself: the
exported program (``actor.pt2``, written by ``torch.export``) contains the whole network,
including the input scaling (``uint8 / 255``, velocity and waypoint scales) and the affine map
of the ``tanh`` output onto the action bounds. ``policy.json`` beside it describes the expected
observation shapes and the action bounds.

TorchScript (``torch.jit``) is deprecated in current torch and warns on save and on load, so
the export uses ``torch.export`` instead; it needs nothing but torch to load.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

__all__ = ["METADATA_FILE", "POLICY_FILE", "TorchPolicy", "load_policy"]

POLICY_FILE = "actor.pt2"
METADATA_FILE = "policy.json"
_KEYS = ("costmap", "velocity", "waypoint")


class TorchPolicy:
    """A deterministic policy: observation dict -> action ``(v [m/s], w [rad/s])``.

    Call it with one observation (``costmap (S, S)``, ``velocity (2,)``, ``waypoint (2,)``)
    to get ``float32 (2,)``, or with a batch (leading axis ``N``) to get ``float32 (N, 2)``.
    """

    def __init__(self, module: Any, metadata: Mapping[str, Any]) -> None:
        self.module = module
        self.metadata = dict(metadata)
        obs = self.metadata["observation"]
        self.costmap_shape = tuple(int(x) for x in obs["costmap"]["shape"])
        self.action_low = np.asarray(self.metadata["action"]["low"], dtype=np.float32)
        self.action_high = np.asarray(self.metadata["action"]["high"], dtype=np.float32)

    def __call__(self, obs: Mapping[str, Any]) -> np.ndarray:
        """Action(s) for ``obs`` in env units (float32)."""
        missing = [k for k in _KEYS if k not in obs]
        if missing:
            raise ValueError(f"observation lacks {missing}; expected keys {list(_KEYS)}")
        costmap = np.asarray(obs["costmap"])
        single = costmap.ndim == 2
        if costmap.shape[-2:] != self.costmap_shape:
            raise ValueError(
                f"costmap has shape {costmap.shape}, this policy expects (N,) + "
                f"{self.costmap_shape} uint8 images"
            )
        arrays = {}
        for key in _KEYS:
            x = np.asarray(obs[key])
            if single:
                x = x[None]
            dtype = np.uint8 if key == "costmap" else np.float32
            arrays[key] = torch.from_numpy(np.ascontiguousarray(x, dtype=dtype))
        with torch.no_grad():
            out = self.module(arrays["costmap"], arrays["velocity"], arrays["waypoint"])
        action = out.numpy().astype(np.float32, copy=False)
        return action[0] if single else action


def load_policy(path: str | Path) -> TorchPolicy:
    """Load an exported policy from its folder (or from the ``actor.pt2`` file in it)."""
    p = Path(path)
    folder = p if p.is_dir() else p.parent
    program = folder / POLICY_FILE
    meta = folder / METADATA_FILE
    for f in (program, meta):
        if not f.is_file():
            raise FileNotFoundError(
                f"{f} not found: a policy export folder holds {POLICY_FILE} and {METADATA_FILE} "
                "(written by nav_core_trainer.export.export_actor / `nav-core train`)"
            )
    metadata = json.loads(meta.read_text())
    module = torch.export.load(str(program)).module()
    return TorchPolicy(module, metadata)
