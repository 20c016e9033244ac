"""Run the longest test files first, so that parallel workers finish together.

``make test`` runs pytest under pytest-xdist with ``--dist loadfile``: every file (a test
module, or a notebook whose cells must run in order) goes whole to one worker, and a
worker takes the next file from the queue when it is almost done with its own. By default
xdist sorts that queue by the number of tests in each file, which puts a file of one slow
test (the downloads' fresh environment, ~100 s) last, where it runs alone while the other
worker has nothing left. This plugin orders the files by their expected wall time instead,
longest first (the order within a file is kept), and ``--no-loadscope-reorder`` in
``pyproject.toml`` tells xdist to keep that order.

Expected times, per file (the part of a node id before ``::``):

* ``_build/test_times.json``, written by every whole run here (``pytest`` on its
  testpaths, as ``make test`` runs it, without ``-k`` or ``-m``: this machine's times,
  merged like ``_build/timings.json``);
* else ``tools/test_times.json``, committed (measured on the developers' 2-core machine;
  refresh it from a full run with ``cp _build/test_times.json tools/test_times.json``);
* else a guess: ``NEW_NOTEBOOK_SECONDS`` for a notebook, ``NEW_FILE_SECONDS`` otherwise.

The order changes no test: each file still runs whole, in its own order, in one worker.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import ch6_timings

ROOT = Path(__file__).resolve().parents[1]
RECORDED = ROOT / "_build" / "test_times.json"
COMMITTED = ROOT / "tools" / "test_times.json"
NEW_NOTEBOOK_SECONDS = 10.0
NEW_FILE_SECONDS = 1.0


def file_of(nodeid: str) -> str:
    """The file of a node id, as xdist's ``loadfile`` groups them."""
    return nodeid.split("::", 1)[0]


def expected_seconds(recorded: Path = RECORDED, committed: Path = COMMITTED) -> dict:
    times = ch6_timings.read_timings(committed)
    times.update(ch6_timings.read_timings(recorded))
    return times


def ordered(items: list, times: dict) -> list:
    """``items`` grouped by file, the files longest first (ties: collection order), each
    file's items in their own order."""
    groups: dict[str, list] = {}
    for item in items:
        groups.setdefault(file_of(item.nodeid), []).append(item)

    def cost(name: str) -> float:
        if name in times:
            return float(times[name])
        return NEW_NOTEBOOK_SECONDS if name.endswith(".ipynb") else NEW_FILE_SECONDS

    order = sorted(groups, key=cost, reverse=True)   # sorted() is stable
    return [item for name in order for item in groups[name]]


def pytest_collection_modifyitems(session, config, items):
    items[:] = ordered(items, expected_seconds())


_seconds: dict[str, float] = defaultdict(float)


def pytest_runtest_logreport(report):
    _seconds[file_of(report.nodeid)] += report.duration


def whole_run(config) -> bool:
    """Whether this run is ``pytest`` on its testpaths, every test selected (a part of a
    file would record the time of that part)."""
    import pytest

    return (config.args_source == pytest.Config.ArgsSource.TESTPATHS
            and not config.option.keyword and not config.option.markexpr
            and Path(str(config.rootpath)).resolve() == ROOT.resolve())


def pytest_sessionfinish(session, exitstatus):
    # the controller (or a run without xdist) sees every report; a worker, its own only
    if hasattr(session.config, "workerinput") or not _seconds:
        return
    if not whole_run(session.config):
        return
    try:
        ch6_timings.record_timings({ROOT / f: s for f, s in _seconds.items()
                                    if (ROOT / f).exists()}, RECORDED)
    except OSError:  # a read-only checkout: the order is a convenience
        pass
    _seconds.clear()
