"""Comparing training checkpoints in tests: an agent's saved state, and exact equality."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch


def agent_state(run_dir: str | Path) -> dict[str, Any]:
    """The agent state (weights, optimisers) of a run's latest checkpoint."""
    return torch.load(Path(run_dir) / "checkpoint" / "agent.pt", weights_only=True)


def assert_same_state(a: Any, b: Any, where: str = "") -> None:
    """``a`` equals ``b`` exactly: tensors bit for bit, dicts and sequences item by item."""
    if isinstance(a, torch.Tensor):
        assert torch.equal(a, b), where
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same_state(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same_state(x, y, f"{where}[{i}]")
    else:
        assert a == b, where
