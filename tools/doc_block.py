"""Write a generated block into a document between two marker comments (the tables in docs/)."""

from __future__ import annotations

from pathlib import Path


def replace_block(doc: Path, begin: str, end: str, text: str) -> None:
    """Put ``text`` between the lines ``begin`` and ``end`` of ``doc``, keeping the rest;
    SystemExit naming the markers when ``doc`` lacks them."""
    content = doc.read_text()
    if begin not in content or end not in content:
        raise SystemExit(f"{doc} lacks the markers {begin} ... {end}")
    before, rest = content.split(begin, 1)
    _, after = rest.split(end, 1)
    doc.write_text(f"{before}{begin}\n{text}\n{end}{after}")
