"""Find stored numbers that would not hold on another machine (for developers).

Usage: python tools/check_portable.py [--keep DIR [--reuse]] [NOTEBOOK.ipynb ...]
       (default: every notebook in book/; make portable)

nbval compares every number a notebook stored with a fresh run's, within
``nbval_ch6.RELATIVE_TOLERANCE`` or one unit in the last printed digit. Whether a number
holds to that on *another* machine depends on round-off this machine never shows: the
BLAS kernel (OpenBLAS picks one for the CPU: its summation order differs) and numpy's
SIMD paths (chosen by CPU features). This tool runs each notebook twice, side by side, in
fresh kernels:

* **default**: this machine as it is;
* **generic**: OpenBLAS's generic x86-64 kernel (``OPENBLAS_CORETYPE=Prescott``, which
  every x86-64 CPU can run) and numpy without its dispatched SIMD features
  (``NPY_DISABLE_CPU_FEATURES``), the arithmetic of an older or a different CPU.

It then compares, cell by cell and with the plugin's own comparison (cells tagged
``nbval-ignore-output``, measured on one machine, are reported apart): default against
generic (is each printed number robust to round-off?), and the stored notebook against
each run (does what is committed pass on both?). Every number beyond the tolerance, every
text that differs, every figure or metadata record that differs is listed; the exit status
is 1 if there is any. The remedy is never a wider tolerance: print the digits that hold,
or a stable statistic (a bound, a rate, a rounded value), and say on the page why.

The two environment variables are a tool for finding fragile numbers only: they are never
set by the tests or CI. Executed copies go to a temporary folder (``--keep DIR`` keeps
them, as ``DIR/default/...`` and ``DIR/generic/...``).
"""

from __future__ import annotations

import argparse
import ctypes
import difflib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import nbval_ch6  # noqa: E402

#: The OpenBLAS kernel of the generic run: plain SSE3, runs on every x86-64 CPU.
GENERIC_CORETYPE = "Prescott"


def numpy_dispatched_features() -> list[str]:
    """The SIMD feature groups numpy dispatches to on this CPU beyond its baseline."""
    from numpy._core._multiarray_umath import (__cpu_baseline__, __cpu_dispatch__,
                                               __cpu_features__)
    return [f for f in __cpu_dispatch__ if __cpu_features__.get(f) and f not in __cpu_baseline__]


def environments() -> dict[str, dict[str, str]]:
    base = {k: v for k, v in os.environ.items()
            if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    generic = dict(base, OPENBLAS_CORETYPE=GENERIC_CORETYPE)
    features = numpy_dispatched_features()
    if features:
        generic["NPY_DISABLE_CPU_FEATURES"] = " ".join(features)
    return {"default": base, "generic": generic}


def arithmetic() -> str:
    """This process's BLAS kernels and numpy SIMD features, in one line."""
    import numpy  # noqa: F401  (loads numpy's OpenBLAS)
    import scipy.linalg  # noqa: F401  (loads scipy's)
    from numpy._core._multiarray_umath import __cpu_features__

    kernels = []
    with open("/proc/self/maps", encoding="utf-8") as maps:
        libs = sorted({line.split()[-1] for line in maps if "openblas" in line.lower()})
    for lib in libs:
        handle = ctypes.CDLL(lib)
        for name in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename",
                     "openblas_get_corename"):
            fn = getattr(handle, name, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                kernels.append(f"{Path(lib).name.split('-')[0]}: {fn().decode()}")
                break
    from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__

    simd = [f for f in [*__cpu_baseline__, *__cpu_dispatch__] if __cpu_features__.get(f)]
    return f"OpenBLAS {', '.join(kernels) or '?'}; numpy SIMD in use: {' '.join(simd)}"


# --- the child: execute notebooks into a folder -------------------------------------------

def execute_into(folder: Path, paths: list[Path]) -> None:
    import execute_notebooks

    print(f"  [{folder.name}] {arithmetic()}", flush=True)
    for path in paths:
        out = folder / path.relative_to(ROOT)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.unlink(missing_ok=True)
        try:
            seconds = execute_notebooks.execute(path, out)
        except Exception as exc:  # the comparison reports the notebook as not run
            print(f"  [{folder.name}] FAILED  {path.relative_to(ROOT)}: "
                  f"{type(exc).__name__}: {str(exc)[-300:]}", flush=True)
            continue
        print(f"  [{folder.name}] {seconds:5.1f} s  {path.relative_to(ROOT)}", flush=True)


# --- comparison ---------------------------------------------------------------------------

def _texts(output: dict) -> dict[str, str]:
    """The text fields of one output that nbval compares (images are compared apart)."""
    if output.get("output_type") == "stream":
        return {output.get("name", "stream"): nbval_ch6._joined(output.get("text", ""))}
    fields = {}
    for key, value in output.get("data", {}).items():
        value = nbval_ch6._joined(value)
        if isinstance(value, str) and (not key.startswith("image/") or key == "image/svg+xml"):
            fields[key] = value
    return fields


def _diff(a: str, b: str, width: int = 400) -> str:
    lines = [line for line in difflib.unified_diff(a.splitlines(), b.splitlines(),
                                                   lineterm="", n=0)
             if not line.startswith(("---", "+++", "@@"))]
    text = " | ".join(lines)
    return text if len(text) <= width else text[:width] + " ..."


def compare_outputs(ref: list, new: list) -> list[str]:
    """What differs between two cells' outputs, as nbval with the ch6 plugin sees it."""
    if len(ref) != len(new):
        return [f"{len(ref)} outputs became {len(new)}"]
    problems = []
    for a, b in zip(ref, new):
        ta, tb = _texts(a), _texts(b)
        if set(ta) != set(tb):
            problems.append(f"output kinds {sorted(ta)} became {sorted(tb)}")
            continue
        for key in ta:
            found = nbval_ch6.compare_text(ta[key], tb[key])
            if found is None:
                problems.append(f"{key}: the text differs: {_diff(ta[key], tb[key])}")
            else:
                problems.extend(f"{key}: {why}" for why in found)
    problems.extend(p.replace("\n", " ") for p in nbval_ch6.compare_extras(new, ref))
    return problems


#: The tag with which a cell's outputs are measured on one machine and not compared
#: (nbval's own; the stored-notebook tests list every such cell with its reason).
IGNORED = "nbval-ignore-output"


def compare_notebooks(ref_path: Path, new_path: Path,
                      ignored: list | None = None) -> list[tuple[int, str]]:
    """The differences between two copies of a notebook, cell by cell, as nbval sees them:
    cells tagged ``nbval-ignore-output`` are left out (their differences are appended to
    ``ignored``, if given, for information)."""
    ref = json.loads(ref_path.read_text(encoding="utf-8"))["cells"]
    new = json.loads(new_path.read_text(encoding="utf-8"))["cells"]
    if len(ref) != len(new):
        return [(-1, f"{len(ref)} cells became {len(new)}")]
    found = []
    code = [(a, b) for a, b in zip(ref, new) if a.get("cell_type") == "code"]
    for i, (a, b) in enumerate(code):  # numbered as nbval names them ("Cell 12")
        diffs = [(i, p) for p in compare_outputs(a.get("outputs", []), b.get("outputs", []))]
        if IGNORED in (a.get("metadata") or {}).get("tags", []):
            if ignored is not None:
                ignored.extend(diffs)
        else:
            found.extend(diffs)
    return found


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebooks", nargs="*", type=Path)
    parser.add_argument("--keep", type=Path, help="keep the executed copies in this folder")
    parser.add_argument("--reuse", action="store_true",
                        help="compare the copies already in --keep DIR, run nothing")
    parser.add_argument("--execute-into", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    paths = [p.resolve() for p in args.notebooks] or sorted(
        p for p in (ROOT / "book").rglob("*.ipynb")
        if ".ipynb_checkpoints" not in p.parts and "_build" not in p.parts)
    if args.execute_into:
        execute_into(args.execute_into, paths)
        return 0

    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="ch6-portable-"))
    envs = environments()
    print(f"check_portable: {len(paths)} notebook(s), runs side by side in {work}")
    for name, env in envs.items():
        extra = {k: env[k] for k in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")
                 if k in env}
        print(f"  {name}: {extra or 'this machine as it is'}")
    if not (args.reuse and args.keep):
        start = time.perf_counter()
        children = {name: subprocess.Popen(
            [sys.executable, __file__, "--execute-into", str(work / name), *map(str, paths)],
            env=env, cwd=ROOT) for name, env in envs.items()}
        failed = [name for name, child in children.items() if child.wait() != 0]
        if failed:
            print(f"check_portable: the {' and '.join(failed)} run failed (see above)")
            return 2
        print(f"check_portable: both runs done in {time.perf_counter() - start:.0f} s")

    pairs = [("default", "generic"), ("stored", "default"), ("stored", "generic")]
    total = 0
    for path in paths:
        rel = path.relative_to(ROOT)
        copies = {"stored": path, **{name: work / name / rel for name in envs}}
        missing = [name for name, copy in copies.items() if not copy.exists()]
        if missing:
            total += 1
            print(f"{rel}: no {' and no '.join(missing)} run (it failed: see above)")
            continue
        for a, b in pairs:
            measured: list = []
            for cell, why in compare_notebooks(copies[a], copies[b], measured):
                total += 1
                print(f"{rel} cell {cell} [{a} -> {b}]: {why}")
            for cell in sorted({cell for cell, _ in measured}):
                n = sum(c == cell for c, _ in measured)
                print(f"{rel} cell {cell} [{a} -> {b}]: {n} difference(s) in a cell measured "
                      f"on one machine ({IGNORED}), not compared")
    tol = nbval_ch6.RELATIVE_TOLERANCE
    if total:
        print(f"check_portable: {total} difference(s) beyond the tolerance (relative {tol:g}, "
              "or one unit in the last printed digit)")
        return 1
    print(f"check_portable: {len(paths)} notebook(s): every stored number, text and figure "
          f"agrees between the default and the generic arithmetic and with the stored "
          f"notebook (relative {tol:g}, or one unit in the last printed digit)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
