"""Run the stages of ``make test`` in order and print how long each took (for everyone).

Usage: python tools/stages.py "name=command" ["name=command" ...]

Each command runs in a shell, its output passed through. The run stops at the first stage
that fails (with that stage's exit status); either way it ends with one line per stage
that ran, its wall time, and the total, so every run shows where the time goes.
"""

from __future__ import annotations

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
    for name, command in stages:
        start = time.perf_counter()
        status = subprocess.call(command, shell=True)
        times.append((name, time.perf_counter() - start, status))
        if status:
            break
    total = sum(t for _, t, _ in times)
    print("\nstage times (wall):")
    for name, seconds, code in times:
        mark = "" if code == 0 else f"  FAILED (exit {code})"
        print(f"  {name:<12} {seconds:7.1f} s{mark}")
    print(f"  {'total':<12} {total:7.1f} s ({total / 60:.1f} min)")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
