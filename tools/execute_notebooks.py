"""Re-execute notebooks in place, each top to bottom in a fresh kernel (for developers).

Usage: python tools/execute_notebooks.py [NOTEBOOK.ipynb ...]   (default: every notebook in book/)

Each notebook runs with its own folder as the working directory; book/status.ipynb, which
summarises the others, is re-executed last every time. The wall time is stored
in the notebook metadata (``metadata.ch6.execution_seconds``) for the status page; no
per-cell timestamps or machine paths are stored.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]


def execute(path: Path) -> float:
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=300, kernel_name="python3", record_timing=False,
                            resources={"metadata": {"path": str(path.parent)}})
    start = time.perf_counter()
    client.execute()
    seconds = time.perf_counter() - start
    nb.metadata.setdefault("ch6", {})["execution_seconds"] = round(seconds, 1)
    nb.metadata["language_info"] = {k: v for k, v in nb.metadata.get("language_info", {}).items()
                                    if k in ("name", "version", "mimetype", "file_extension")}
    for cell in nb.cells:
        if cell.cell_type == "code":
            for out in cell.get("outputs", []):
                if out.get("output_type") == "error" or out.get("name") == "stderr":
                    raise RuntimeError(f"{path}: a cell wrote an error or to stderr:\n{out}")
    nbformat.write(nb, path)
    return seconds


def main(argv: list[str]) -> int:
    paths = [Path(p) for p in argv] or sorted((ROOT / "book").rglob("*.ipynb"))
    paths = [p.resolve() for p in paths if ".ipynb_checkpoints" not in p.parts and "_build" not in p.parts]
    # The status page is computed from the other notebooks' metadata: run it last, always.
    status = (ROOT / "book" / "status.ipynb").resolve()
    paths = [p for p in paths if p != status] + ([status] if status.exists() else [])
    for p in paths:
        s = execute(p)
        print(f"{s:6.1f} s  {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
