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
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from nav_core.errors import PolicyError

__all__ = [
    "BUNDLED_POLICIES",
    "METADATA_FILE",
    "POLICY_FILE",
    "TorchPolicy",
    "bundled_policy",
    "check_costmap",
    "default_costmap_shape",
    "load_policy",
    "policy_folder",
]

POLICY_FILE = "actor.pt2"
METADATA_FILE = "policy.json"
_KEYS = ("costmap", "velocity", "waypoint")

BUNDLED_POLICIES = {
    "e2td3": "e2td3_hospital",
    "e2td3_social": "e2td3_hospital_social",
    "e2td3_randomized": "e2td3_hospital_randomized",
}
"""Policies shipped with the package (``nav_core/data/policies/<folder>``), by name: ``e2td3``
is the E2TD3 actor trained on the built-in hospital (see ``docs/learning.md``);
``e2td3_social`` the people-aware one, trained with the social reward term toward DWA with the
people cost, among people who react to the robot (``docs/social.md``); ``e2td3_randomized``
trained through a real robot's delays, drift, dropout and jitter drawn per episode
(``docs/robustness.md``)."""


def bundled_policy(name: str = "e2td3") -> Path:
    """The folder of a policy shipped with nav_core (``actor.pt2`` + ``policy.json``)."""
    if name not in BUNDLED_POLICIES:
        raise PolicyError(f"no bundled policy {name!r}; bundled: {sorted(BUNDLED_POLICIES)}")
    folder = Path(__file__).parent / "data" / "policies" / BUNDLED_POLICIES[name]
    if not (folder / POLICY_FILE).is_file():
        raise PolicyError(
            f"the bundled {name!r} policy is missing from this installation ({folder}); "
            "reinstall nav-core or pass the export folder of a `nav-core train` run"
        )
    return folder


def policy_folder(path: str | Path) -> Path:
    """The export folder of a policy given as a bundled name, its folder or its actor file
    (the folder may also hold the supervisor tuned for the policy)."""
    if isinstance(path, str) and path in BUNDLED_POLICIES:
        return bundled_policy(path)
    p = Path(path)
    return p if p.is_dir() else p.parent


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
        people = obs.get("people")
        self.people_k = int(people["shape"][0]) if people else 0
        """Rows of the ``people`` observation the policy reads (0: it reads none)."""
        clearance = obs.get("clearance")
        self.clearance_sectors = int(clearance["shape"][0]) if clearance else 0
        """Sectors of the ``clearance`` observation the policy reads (0: none)."""
        self.keys = (
            _KEYS
            + (("people",) if self.people_k else ())
            + (("clearance",) if self.clearance_sectors else ())
        )
        self.action_low = np.asarray(self.metadata["action"]["low"], dtype=np.float32)
        self.action_high = np.asarray(self.metadata["action"]["high"], dtype=np.float32)

    def __call__(self, obs: Mapping[str, Any]) -> np.ndarray:
        """Action(s) for ``obs`` in env units (float32)."""
        missing = [k for k in self.keys if k not in obs]
        if missing:
            raise ValueError(f"observation lacks {missing}; expected keys {list(self.keys)}")
        costmap = np.asarray(obs["costmap"])
        single = costmap.ndim == 2
        if costmap.shape[-2:] != self.costmap_shape:
            raise PolicyError(  # a ValueError too
                f"costmap has shape {costmap.shape}, this policy expects (N,) + "
                f"{self.costmap_shape} uint8 images"
            )
        arrays = {}
        for key in self.keys:
            x = np.asarray(obs[key])
            if single:
                x = x[None]
            dtype = np.uint8 if key == "costmap" else np.float32
            arrays[key] = torch.from_numpy(np.ascontiguousarray(x, dtype=dtype))
        with torch.no_grad():
            out = self.module(*(arrays[k] for k in self.keys))
        action = out.numpy().astype(np.float32, copy=False)
        return action[0] if single else action


def default_costmap_shape() -> tuple[int, int]:
    """The costmap of an env built with the engine's defaults (rounded as the engine does),
    known before any env is built."""
    from nav_core import _core

    c = _core.default_config()
    ratio = np.float32(c["costmap.size_m"]) / np.float32(c["costmap.resolution"])
    side = int(np.floor(float(ratio) + 0.5))
    return (side, side)


def check_costmap(policy: TorchPolicy, shape: Sequence[int], name: object) -> None:
    """PolicyError unless ``policy`` (called ``name`` in the message) reads the costmaps of
    ``shape`` that the env gives: before a run, not at its first step."""
    got = tuple(int(x) for x in shape)
    if got != policy.costmap_shape:
        want = " x ".join(map(str, policy.costmap_shape))
        raise PolicyError(
            f"policy {name} reads {want} costmaps but the env gives {' x '.join(map(str, got))} "
            f"(costmap.size_m / costmap.resolution): it was trained with other costmap "
            f"settings; run it with those, or pass a policy trained with these"
        )


def load_policy(path: str | Path) -> TorchPolicy:
    """Load an exported policy from its folder (or from the ``actor.pt2`` file in it), or a
    bundled one by name (:data:`BUNDLED_POLICIES`, e.g. ``"e2td3"``)."""
    if isinstance(path, str) and path in BUNDLED_POLICIES:
        path = bundled_policy(path)
    p = Path(path)
    hint = (
        f"a policy export folder holds {POLICY_FILE} and {METADATA_FILE} (written by "
        "`nav-core train` into <run>/export)"
    )
    if not p.exists():
        raise PolicyError(f"policy {p} does not exist: {hint}")
    folder = p if p.is_dir() else p.parent
    program = folder / POLICY_FILE
    meta = folder / METADATA_FILE
    for f in (program, meta):
        if not f.is_file():
            raise PolicyError(f"{f} not found: {hint}")
    try:
        metadata = json.loads(meta.read_text())
        TorchPolicy(None, metadata)  # the fields it needs are there
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise PolicyError(f"{meta} is not valid JSON (truncated?): {err}") from err
    except (KeyError, TypeError, ValueError) as err:
        raise PolicyError(f"{meta} lacks a field of a nav_core policy: {err!r}") from err
    try:
        module = torch.export.load(str(program)).module()
    except Exception as err:  # torch raises zipfile, pickle and runtime errors alike
        raise PolicyError(
            f"{program} cannot be loaded as a torch.export program (truncated or not written "
            f"by nav_core?): {type(err).__name__}: {err}"
        ) from err
    return TorchPolicy(module, metadata)
