"""Wall times of the notebooks, kept out of the notebooks: ``_build/timings.json``.

The file is one JSON object, ``{"book/problems/p6_01_....ipynb": seconds, ...}``, keyed by
the path relative to the repository root (POSIX slashes), seconds rounded to 0.1. Each run
merges its timings into it, so re-executing one notebook keeps the others' times. Both
``tools/execute_notebooks.py`` and the nbval run (``conftest.py``) write here; the status
page reads it. ``_build/`` is not committed.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

ROOT = Path(__file__).resolve().parents[1]
TIMINGS = ROOT / "_build" / "timings.json"


def _key(path: Path) -> str:
    path = Path(path).resolve()
    try:
        return path.relative_to(ROOT).as_posix()
    except ValueError:
        return path.as_posix()


def read_timings(file: Path = TIMINGS) -> dict[str, float]:
    try:
        data = json.loads(Path(file).read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        return {}
    return data if isinstance(data, dict) else {}


def record_timings(seconds: dict, file: Path = TIMINGS) -> None:
    """Merge ``{notebook path: seconds}`` into the timings file (atomically replaced)."""
    if not seconds:
        return
    file = Path(file)
    file.parent.mkdir(parents=True, exist_ok=True)
    with open(file.with_name(file.name + ".lock"), "a") as lock:
        if fcntl is not None:  # parallel test workers merge one at a time
            fcntl.flock(lock, fcntl.LOCK_EX)
        data = read_timings(file)
        data.update({_key(p): round(float(s), 1) for p, s in seconds.items()})
        # forget notebooks that were removed or renamed (keys relative to the repository)
        data = {k: v for k, v in data.items()
                if Path(k).is_absolute() or (ROOT / k).exists()}
        fd, tmp = tempfile.mkstemp(dir=file.parent, prefix=".timings-", suffix=".json")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(dict(sorted(data.items())), fh, indent=1)
            fh.write("\n")
        os.replace(tmp, file)
