"""The test files run longest first, each whole and in its own order (tools/ch6_test_order.py)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import ch6_test_order
from ch6_test_order import ROOT, file_of, ordered


def _items(*nodeids: str) -> list:
    return [SimpleNamespace(nodeid=n) for n in nodeids]


def test_files_go_longest_first_and_keep_their_own_order():
    items = _items("tests/test_a.py::one", "tests/test_a.py::two",
                   "book/problems/p6_01.ipynb::Cell 0", "book/problems/p6_01.ipynb::Cell 1",
                   "tests/test_slow.py::only", "src/ch6/x.py::ch6.x.f",
                   "tests/test_a.py::three")
    times = {"tests/test_a.py": 2.0, "book/problems/p6_01.ipynb": 30.0,
             "tests/test_slow.py": 100.0, "src/ch6/x.py": 0.1}
    got = [i.nodeid for i in ordered(items, times)]
    assert got == ["tests/test_slow.py::only",
                   "book/problems/p6_01.ipynb::Cell 0", "book/problems/p6_01.ipynb::Cell 1",
                   "tests/test_a.py::one", "tests/test_a.py::two", "tests/test_a.py::three",
                   "src/ch6/x.py::ch6.x.f"]
    assert sorted(got) == sorted(i.nodeid for i in items)   # nothing lost, nothing added


def test_unknown_files_are_guessed_and_ties_keep_the_collection_order():
    items = _items("tests/test_new.py::t", "book/new.ipynb::Cell 0", "tests/test_b.py::t",
                   "tests/test_c.py::t")
    got = [file_of(i.nodeid) for i in ordered(items, {"tests/test_c.py": 5.0})]
    # a new notebook counts as 10 s, a new module as 1 s (collection order among equals)
    assert got == ["book/new.ipynb", "tests/test_c.py", "tests/test_new.py",
                   "tests/test_b.py"]


def test_recorded_times_override_the_committed_ones(tmp_path):
    committed, recorded = tmp_path / "committed.json", tmp_path / "recorded.json"
    committed.write_text(json.dumps({"tests/test_a.py": 1.0, "tests/test_b.py": 9.0}))
    assert ch6_test_order.expected_seconds(recorded, committed) == {
        "tests/test_a.py": 1.0, "tests/test_b.py": 9.0}       # nothing recorded yet
    recorded.write_text(json.dumps({"tests/test_a.py": 20.0}))
    assert ch6_test_order.expected_seconds(recorded, committed) == {
        "tests/test_a.py": 20.0, "tests/test_b.py": 9.0}


def test_the_committed_times_name_files_that_exist():
    times = json.loads(ch6_test_order.COMMITTED.read_text(encoding="utf-8"))
    assert times and all((ROOT / f).is_file() for f in times), [
        f for f in times if not (ROOT / f).is_file()]
    assert all(isinstance(s, (int, float)) and s >= 0 for s in times.values())


def test_this_run_is_in_that_order(request):
    """The order pytest was given is the plugin's: the longest known file first."""
    session_files = list(dict.fromkeys(file_of(i.nodeid) for i in request.session.items))
    times = ch6_test_order.expected_seconds()
    known = [f for f in session_files if f in times]
    assert [times[f] for f in known] == sorted((times[f] for f in known), reverse=True)


def _config(source, keyword="", worker=False):
    import pytest

    config = SimpleNamespace(args_source=getattr(pytest.Config.ArgsSource, source),
                             option=SimpleNamespace(keyword=keyword, markexpr=""),
                             rootpath=ROOT)
    if worker:
        config.workerinput = {}
    return config


def test_a_whole_run_records_its_file_times_and_a_partial_run_does_not(tmp_path,
                                                                       monkeypatch):
    recorded = tmp_path / "_build" / "test_times.json"
    monkeypatch.setattr(ch6_test_order, "RECORDED", recorded)
    monkeypatch.setattr(ch6_test_order, "_seconds", ch6_test_order.defaultdict(float))

    def finish(config):
        for when, seconds in (("setup", 0.5), ("call", 2.0), ("teardown", 0.25)):
            ch6_test_order.pytest_runtest_logreport(SimpleNamespace(
                nodeid="tests/test_stages.py::test_x", duration=seconds, when=when))
        ch6_test_order.pytest_sessionfinish(SimpleNamespace(config=config), 0)

    for partial in (_config("ARGS"), _config("TESTPATHS", keyword="x"),
                    _config("TESTPATHS", worker=True)):
        finish(partial)
        assert not recorded.exists()
        ch6_test_order._seconds.clear()
    finish(_config("TESTPATHS"))
    assert json.loads(recorded.read_text()) == {"tests/test_stages.py": 2.8}  # 0.1 s
