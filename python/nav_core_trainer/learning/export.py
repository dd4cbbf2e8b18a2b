"""Export the trained actor for deployment: ``actor.pt2`` (``torch.export``) + ``policy.json``.

The exported program is the actor in eval mode (BatchNorm uses its running statistics) with
the input scaling and the action scaling inside, for any batch size >= 1. Load it with
:func:`nav_core.policy.load_policy`, which needs only torch and numpy.
"""

from __future__ import annotations

import copy
import inspect
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from torch import nn

from nav_core.clearance import CLEARANCE_RANGE
from nav_core.policy import METADATA_FILE, POLICY_FILE
from nav_core_trainer.learning.speed_limit import speed_limit_json

__all__ = ["export_actor"]

MAX_BATCH = 65_536


def export_actor(
    actor: nn.Module, out_dir: str | Path, extra: Mapping[str, Any] | None = None
) -> Path:
    """Write ``out_dir/actor.pt2`` and ``out_dir/policy.json``; returns the folder.

    Args:
        actor: the trained actor (copied; the original is left untouched, on its device).
        out_dir: destination folder (created).
        extra: additional JSON-serialisable metadata (algo, step, seed, ...).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # plain (NCHW) weights: torch.export's serialiser warns on channels_last storages
    model = copy.deepcopy(actor).cpu().eval().to(memory_format=torch.contiguous_format)
    size = int(model.image_size)
    people_k = int(getattr(model, "people_k", 0))
    sectors = int(getattr(model, "clearance_sectors", 0))
    example: tuple[torch.Tensor, ...] = (
        torch.zeros(2, size, size, dtype=torch.uint8),
        torch.zeros(2, 2, dtype=torch.float32),
        torch.zeros(2, 2, dtype=torch.float32),
    )
    if people_k:  # the extra inputs in the order the network reads them (EXTRA_KEYS)
        example += (torch.zeros(2, people_k, 5, dtype=torch.float32),)
    if sectors:
        example += (torch.zeros(2, sectors, dtype=torch.float32),)
    batch = torch.export.Dim("batch", min=1, max=MAX_BATCH)
    shapes: tuple[Any, ...] = tuple({0: batch} for _ in example)
    if len(example) > 3 and _takes_extras(model):  # forward(costmap, velocity, waypoint, *extras)
        shapes = (*shapes[:3], shapes[3:])
    program = torch.export.export(model, example, dynamic_shapes=shapes)
    torch.export.save(program, str(out / POLICY_FILE))
    metadata = {
        "format": "nav_core.policy/1",
        "program": POLICY_FILE,
        "observation": {
            "costmap": {"shape": [size, size], "dtype": "uint8"},
            "velocity": {"shape": [2], "dtype": "float32", "units": ["m/s", "rad/s"]},
            "waypoint": {
                "shape": [2],
                "dtype": "float32",
                "units": ["m", "m"],
                "frame": "robot (x forward, y left)",
            },
            **(
                {
                    "people": {
                        "shape": [people_k, 5],
                        "dtype": "float32",
                        "rows": ["present", "x", "y", "vx", "vy"],
                        "units": ["", "m", "m", "m/s", "m/s"],
                        "frame": "robot (x forward, y left)",
                    }
                }
                if people_k
                else {}
            ),
            **(
                {
                    "clearance": {
                        "shape": [sectors],
                        "dtype": "float32",
                        "units": "m",
                        "range": CLEARANCE_RANGE,
                        "sectors": "k spans bearings [-pi + 2 pi k / n, -pi + 2 pi (k + 1) / n)",
                        "frame": "robot (x forward, y left)",
                    }
                }
                if sectors
                else {}
            ),
        },
        "action": {
            "names": ["v", "w"],
            "units": ["m/s", "rad/s"],
            "low": [float(x) for x in model.action_low],
            "high": [float(x) for x in model.action_high],
            **speed_limit_json(getattr(model, "speed_limit", None)),
        },
        "torch_version": torch.__version__,
        **dict(extra or {}),
    }
    (out / METADATA_FILE).write_text(json.dumps(metadata, indent=2))
    return out


def _takes_extras(model: nn.Module) -> bool:
    """Whether ``model.forward`` takes its extra inputs as ``*extras`` (the fast actor)."""
    params = inspect.signature(model.forward).parameters.values()
    return any(p.kind is inspect.Parameter.VAR_POSITIONAL for p in params)
