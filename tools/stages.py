"""Run the stages of ``make test`` in order and print how long each took (for everyone).

Usage: python tools/stages.py "name=command" ["name=command" ...]

Each command runs in a shell, its output passed through. The run stops at the first stage
that fails (with that stage's exit status), or when it is interrupted (Ctrl-C, or a
SIGTERM such as a CI time limit sends: status 128 + the signal); either way it ends with
one line per stage that ran, its wall time, and the total, so every run shows where the
time goes.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time


def main(argv: list[str]) -> int:
    stages = []
    for arg in argv:
        name, sep, command = arg.partition("=")
        if not sep or not name or not command:
            print(f"stages: {arg!r} is not name=command", file=sys.stderr)
            return 2
        stages.append((name, command))
    times, status = [], 0
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        for name, command in stages:
            start = time.perf_counter()
            status = _run(command)
            times.append((name, time.perf_counter() - start, status))
            if status:
                break
    finally:
        signal.signal(signal.SIGTERM, previous)
    total = sum(t for _, t, _ in times)
    print("\nstage times (wall):", flush=True)
    for name, seconds, code in times:
        mark = "" if code == 0 else f"  FAILED (exit {code})"
        if code in _INTERRUPTS:
            mark = f"  INTERRUPTED ({_INTERRUPTS[code]})"
        print(f"  {name:<12} {seconds:7.1f} s{mark}")
    print(f"  {'total':<12} {total:7.1f} s ({total / 60:.1f} min)", flush=True)
    return status


#: Exit statuses of an interrupted stage (128 + the signal, as a shell reports them).
_INTERRUPTS = {128 + signal.SIGINT: "SIGINT", 128 + signal.SIGTERM: "SIGTERM"}


class _Interrupt(Exception):
    def __init__(self, signum: int) -> None:
        self.signum = signum


def _raise_interrupt(signum, frame):
    raise _Interrupt(signum)


def _run(command: str) -> int:
    """The exit status of ``command`` (128 + N if a signal N ended it or this run)."""
    # its own process group, so that an interruption stops all of it (a shell's children
    # too), not only the shell
    proc = subprocess.Popen(command, shell=True, process_group=0)
    try:
        code = proc.wait()
    except (KeyboardInterrupt, _Interrupt) as stop:
        signum = getattr(stop, "signum", signal.SIGINT)
        _signal_group(proc, signum)
        try:
            proc.wait(timeout=STOP_SECONDS)
        except subprocess.TimeoutExpired:
            _signal_group(proc, signal.SIGKILL)
            proc.wait()
        return 128 + signum
    return 128 - code if code < 0 else code


#: Seconds an interrupted stage has to stop (pytest prints its summary) before it is killed.
STOP_SECONDS = 20


def _signal_group(proc: subprocess.Popen, signum: int) -> None:
    try:
        os.killpg(proc.pid, signum)
    except ProcessLookupError:
        pass


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
