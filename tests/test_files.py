"""nav_core.files.atomic_write: the one atomic file write of nav_core, the trainer and the robot."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from nav_core import files
from nav_core.files import atomic_write


def _leftovers(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_writes_bytes_and_returns_the_path(tmp_path):
    target = tmp_path / "data.bin"
    out = atomic_write(str(target), b"\x00\x01binary\xff")
    assert out == target
    assert target.read_bytes() == b"\x00\x01binary\xff"
    assert _leftovers(tmp_path) == []


def test_writes_text_as_utf8_without_newline_translation(tmp_path):
    target = tmp_path / "table.csv"
    atomic_write(target, "a,b\r\nü,ß\n")
    assert target.read_bytes() == "a,b\r\nü,ß\n".encode()


def test_replaces_an_existing_file(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    atomic_write(target, "new")
    assert target.read_text() == "new"
    assert _leftovers(tmp_path) == []


def test_parent_folder_must_exist_unless_parents(tmp_path):
    target = tmp_path / "a" / "b" / "out.txt"
    with pytest.raises(FileNotFoundError):
        atomic_write(target, "x")
    assert not (tmp_path / "a").exists()
    assert atomic_write(target, "x", parents=True).read_text() == "x"


def test_rejects_other_data_types(tmp_path):
    with pytest.raises(TypeError, match="bytes or str"):
        atomic_write(tmp_path / "x", 3)  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fail_at", ["fsync", "replace"])
def test_failed_write_keeps_the_old_content_and_no_temp_file(tmp_path, monkeypatch, fail_at):
    target = tmp_path / "supervisor.json"
    target.write_text("old content")

    def boom(*args, **kwargs):
        raise OSError(f"simulated {fail_at} failure")

    monkeypatch.setattr(files.os, fail_at, boom)
    with pytest.raises(OSError, match=f"simulated {fail_at} failure"):
        atomic_write(target, "new content")
    monkeypatch.undo()
    assert target.read_text() == "old content"
    assert sorted(os.listdir(tmp_path)) == ["supervisor.json"]


def test_interrupt_during_write_leaves_no_temp_file(tmp_path, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(files.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic_write(tmp_path / "new.txt", "x")
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_new_files_get_the_usual_permissions_not_owner_only(tmp_path: Path) -> None:
    target = atomic_write(tmp_path / "table.md", "| a |\n")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask
