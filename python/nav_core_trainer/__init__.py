"""nav_core_trainer: E2TD3 (TD3 + DWA-seeded replay + lambda * MSE to DWA) for nav_core.

Modules (imported lazily, so ``nav_core_trainer.plots`` works without loading torch):

* :mod:`~nav_core_trainer.networks` - Actor, twin-Q Critic
* :mod:`~nav_core_trainer.replay` - uint8 replay buffer, one stream per env
* :mod:`~nav_core_trainer.agent` - :class:`E2TD3Agent` (``act``, ``update``, ``save``, ``load``)
* :mod:`~nav_core_trainer.train` - :class:`TrainConfig`, :func:`train`, :func:`cli_train`
* :mod:`~nav_core_trainer.export` / :mod:`nav_core.policy` - deployable actor
* :mod:`~nav_core_trainer.plots` - the paper's reward figure, :func:`cli_plot`
"""

from __future__ import annotations

import importlib
from typing import Any

from nav_core_trainer.threads import apply_openmp_default

# Before any submodule imports torch: OpenMP threads that sleep while waiting (threads.py).
apply_openmp_default()

__all__ = [
    "AgentConfig",
    "E2TD3Agent",
    "EvalConfig",
    "ReplayBuffer",
    "ReproduceConfig",
    "TrainConfig",
    "TrainResult",
    "cli_evaluate",
    "cli_plot",
    "cli_reproduce",
    "cli_train",
    "evaluate",
    "export_actor",
    "reproduce",
    "train",
]

_WHERE = {
    "AgentConfig": "agent",
    "E2TD3Agent": "agent",
    "ReplayBuffer": "replay",
    "TrainConfig": "train",
    "TrainResult": "train",
    "cli_train": "train",
    "train": "train",
    "export_actor": "export",
    "cli_plot": "plots",
    "EvalConfig": "evaluate",
    "evaluate": "evaluate",
    "cli_evaluate": "evaluate",
    "ReproduceConfig": "reproduce",
    "reproduce": "reproduce",
    "cli_reproduce": "reproduce",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f"nav_core_trainer.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'nav_core_trainer' has no attribute {name!r}")
