"""The ``nav-core`` command line stays light: importing it loads neither the trainer nor torch
(each subcommand imports what it needs when it runs)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import nav_core

# Needed by one subcommand each (or by the trainer only), never by `import nav_core.cli`.
HEAVY = ("nav_core_trainer", "torch", "tyro", "tqdm", "matplotlib", "pymoo")


def test_importing_the_cli_loads_neither_the_trainer_nor_torch() -> None:
    code = (
        "import sys, nav_core.cli\n"
        f"loaded = sorted(m for m in {HEAVY!r} if m in sys.modules)\n"
        "assert not loaded, loaded\n"
    )
    env = dict(os.environ)
    # the packages this test imported (the repo's in a dev loop, site-packages in CI)
    paths = [str(Path(m.__file__).resolve().parents[1]) for m in (nav_core,)]
    env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr


def test_help_lists_every_command_without_the_trainer(capsys) -> None:
    from nav_core import cli

    assert cli.main([]) == 2
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in out
