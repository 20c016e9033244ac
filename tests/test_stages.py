"""tools/stages.py: the stages of ``make test`` run in order, timed, stopping at a failure
or an interruption, and the times are printed either way."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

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


def test_a_stage_killed_by_a_signal_fails_the_run_with_128_plus_the_signal():
    run = _run("ok=true", "killed=kill -9 $$", "never=echo NEVER")
    assert run.returncode == 128 + 9
    assert "FAILED (exit 137)" in run.stdout and "NEVER" not in run.stdout


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_run_still_prints_the_stage_times(tmp_path, signum):
    started = tmp_path / "started"
    proc = subprocess.Popen([sys.executable, str(TOOL), "ok=true",
                             f"slow=touch {started} && sleep 30", "never=echo NEVER"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not started.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    t0 = time.monotonic()
    proc.send_signal(signum)
    out, _ = proc.communicate(timeout=30)
    assert time.monotonic() - t0 < 15, "the stage was not stopped"
    assert proc.returncode == 128 + signum
    times = out.split("stage times")[1]
    assert "  ok " in times and "  slow " in times and "INTERRUPTED" in times
    assert "never" not in times and "NEVER" not in out and "  total " in times
