"""Convert a percent-format script (``# %%`` cells) into a Jupyter notebook (unexecuted).

Cell headers:
    # %%                          a code cell
    # %% [markdown]               a markdown cell (each line starts with "# ")
    # %% {"tags": ["hide-input"]} a code cell with this JSON metadata
    # %% [markdown] {...}         a markdown cell with metadata

Usage: python tools/percent2nb.py SCRIPT.py NOTEBOOK.ipynb
Then run `make execute NB=NOTEBOOK.ipynb` to execute it in a fresh kernel.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import nbformat

HEADER = re.compile(r"^# %%(?P<md> \[markdown\])?\s*(?P<meta>\{.*\})?\s*$")


def convert(text: str) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    cells: list[tuple[bool, dict, list[str]]] = []
    for line in text.splitlines():
        m = HEADER.match(line)
        if m:
            cells.append((bool(m["md"]), json.loads(m["meta"]) if m["meta"] else {}, []))
        elif cells:
            cells[-1][2].append(line)
    for is_md, meta, lines in cells:
        while lines and not lines[-1].strip():
            lines.pop()
        while lines and not lines[0].strip():
            lines.pop(0)
        if is_md:
            src = "\n".join(ln[2:] if ln.startswith("# ") else ln.lstrip("#") for ln in lines)
            cell = nbformat.v4.new_markdown_cell(src, metadata=meta)
        else:
            cell = nbformat.v4.new_code_cell("\n".join(lines), metadata=meta)
        nb.cells.append(cell)
    nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python",
                                 "name": "python3"}
    nb.metadata["language_info"] = {"name": "python"}
    return nb


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__)
        return 2
    nb = convert(Path(argv[1]).read_text(encoding="utf-8"))
    nbformat.validator.normalize(nb)
    for i, c in enumerate(nb.cells):
        c["id"] = f"cell-{i:02d}"
    nbformat.write(nb, argv[2])
    print(f"wrote {argv[2]} ({len(nb.cells)} cells)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
