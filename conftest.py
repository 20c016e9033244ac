"""Root conftest: the book's nbval run also compares figures and ch6 output metadata.

The plugin lives in ``tools/nbval_ch6.py`` (see its docstring); it also records each
notebook's wall time in ``_build/timings.json``. ``tools/ch6_test_order.py`` runs the
longest files first, so that the parallel workers of ``make test`` finish together.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "tools"))

pytest_plugins = ["nbval_ch6", "ch6_test_order"]
