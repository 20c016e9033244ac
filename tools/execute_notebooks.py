"""Re-execute notebooks in place, each top to bottom in a fresh kernel (for developers).

Usage: python tools/execute_notebooks.py [NOTEBOOK.ipynb ...]   (default: every notebook in book/)

Each notebook runs with its own folder as the working directory.

The saved notebook depends only on its code and the package, so re-executing an unchanged
notebook leaves it byte-identical (a clean ``git status``): no per-cell timestamps, no
machine paths, no wall time and no Python version in the notebook (the same file on
every interpreter), and consecutive stream outputs of the same
name are merged into one (as nbval compares them). The wall time of each notebook goes to
``_build/timings.json`` instead (see ``ch6_timings``), which the book's generated status
page reads.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from ch6_timings import record_timings  # noqa: E402


def normalise_streams(outputs: list) -> list:
    """Merge consecutive stream outputs of the same name (stdout chunks split by timing)."""
    merged: list = []
    for out in outputs:
        prev = merged[-1] if merged else None
        if (out.get("output_type") == "stream" and prev is not None
                and prev.get("output_type") == "stream" and prev.get("name") == out.get("name")):
            prev["text"] = "".join(prev["text"]) + "".join(out["text"])
        else:
            if out.get("output_type") == "stream":
                out["text"] = "".join(out["text"])
            merged.append(out)
    return merged


def execute(path: Path, dest: Path | None = None) -> float:
    """Run the notebook at ``path`` in a fresh kernel (its folder as the working
    directory) and save it with its outputs to ``dest`` (default: in place)."""
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=300, kernel_name="python3", record_timing=False,
                            resources={"metadata": {"path": str(path.parent)}})
    start = time.perf_counter()
    client.execute()
    seconds = time.perf_counter() - start
    ch6 = nb.metadata.get("ch6", {})
    ch6.pop("execution_seconds", None)  # old notebooks stored it; timings live in _build now
    if not ch6:
        nb.metadata.pop("ch6", None)
    # No Python version either: the same notebook saved by 3.11.2 and 3.13 is the same file.
    nb.metadata["language_info"] = {k: v for k, v in nb.metadata.get("language_info", {}).items()
                                    if k in ("name", "mimetype", "file_extension")}
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = normalise_streams(cell.get("outputs", []))
            for out in cell.outputs:
                if out.get("output_type") == "error" or out.get("name") == "stderr":
                    raise RuntimeError(f"{path}: a cell wrote an error or to stderr:\n{out}")
    nbformat.write(nb, dest or path)
    return seconds


def main(argv: list[str]) -> int:
    paths = [Path(p) for p in argv] or sorted((ROOT / "book").rglob("*.ipynb"))
    paths = [p.resolve() for p in paths
             if ".ipynb_checkpoints" not in p.parts and "_build" not in p.parts]
    for p in paths:
        s = execute(p)
        inside = ROOT in p.parents
        if inside:
            record_timings({p: s})  # at once, so an interrupted run keeps what it measured
        print(f"{s:6.1f} s  {p.relative_to(ROOT) if inside else p}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
