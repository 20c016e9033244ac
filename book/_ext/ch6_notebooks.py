"""Reading the stored notebooks of the book: the one reader of their JSON.

The book's extension (``ch6_pages``, ``ch6_stored``, ``ch6_topics``), the checks of
``tools/notebook_checks.py`` and the tests read notebooks through these functions, and
the output metadata keys they look for are the ones the ``ch6`` package defines
(:data:`CLAIMS_KEY`, :data:`DIAGRAM_KEY`, :data:`PARAMETERS_KEY`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterator

from ch6.claims import METADATA_KEY as CLAIMS_KEY
from ch6.diagram import METADATA_KEY as DIAGRAM_KEY
from ch6.params import METADATA_KEY as PARAMETERS_KEY

__all__ = ["load", "source", "outputs", "output_metadata", "heading", "CLAIMS_KEY",
           "DIAGRAM_KEY", "PARAMETERS_KEY"]


def load(path: Path) -> dict:
    """The notebook at ``path`` as JSON data (OSError, ValueError if it cannot be read)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def source(cell: dict) -> str:
    """A cell's source as one string."""
    src = cell.get("source", "")
    return src if isinstance(src, str) else "".join(src)


def outputs(nb: dict) -> Iterator[tuple[int, dict, dict]]:
    """(cell index, cell, output) of every output of the code cells."""
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        for out in cell.get("outputs", []):
            yield i, cell, out


def output_metadata(nb: dict, key: str) -> Iterator[tuple[int, Any]]:
    """(cell index, value) of every output whose metadata holds ``key``."""
    for i, _, out in outputs(nb):
        meta = out.get("metadata") or {}
        if key in meta:
            yield i, meta[key]


def heading(nb: dict) -> str | None:
    """The first line of the first Markdown cell that starts with ``# `` (its text)."""
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "markdown":
            first = source(cell).strip().splitlines()[:1]
            if first and first[0].startswith("# "):
                return first[0][2:].strip()
    return None
