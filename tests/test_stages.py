"""tools/stages.py: the stages of ``make test`` run in order, timed, stopping at a failure."""

import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "stages.py"


def _run(*stages):
    return subprocess.run([sys.executable, str(TOOL), *stages], capture_output=True,
                          text=True, timeout=60)


def test_stages_run_in_order_and_are_timed():
    run = _run("one=echo first", "two=echo second")
    assert run.returncode == 0
    out = run.stdout
    assert out.index("first") < out.index("second") < out.index("stage times")
    assert "  one " in out and "  two " in out and "  total " in out


def test_the_first_failing_stage_stops_the_run_with_its_status():
    run = _run("ok=true", "bad=exit 3", "never=echo NEVER")
    assert run.returncode == 3
    assert "FAILED (exit 3)" in run.stdout and "NEVER" not in run.stdout
    assert "never" not in run.stdout.split("stage times")[1]


def test_a_malformed_stage_is_refused():
    run = _run("no equals sign")
    assert run.returncode == 2 and "is not name=command" in run.stderr
