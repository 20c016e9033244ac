"""Test-suite hooks: the hypothesis profiles; a skipped Scilab or Octave check is said loudly.

Hypothesis (tests/solvers/test_properties.py) runs with the profile "ci" unless
``--hypothesis-profile=long`` is given: "ci" is derandomized (the same examples on every
run, so CI is reproducible) with a bounded budget; "long" draws many more random examples,
for a search by hand. Neither writes an example database into the tree.
"""

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis.configuration import set_hypothesis_home_dir

# hypothesis caches what it extracts from the sources even without a database: keep that
# out of the tree too
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "ch6-hypothesis")
_COMMON = dict(database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=12, derandomize=True, **_COMMON)
settings.register_profile("long", max_examples=400, **_COMMON)
settings.load_profile("ci")


#: The tests that need a program from Debian (skipped loudly without it, failed in CI).
_EXTERNAL = {"test_xcos.py": "Scilab", "test_octave.py": "Octave"}


def pytest_terminal_summary(terminalreporter):
    for file, program in _EXTERNAL.items():
        skipped = [r for r in terminalreporter.stats.get("skipped", [])
                   if file in getattr(r, "nodeid", "")]
        if skipped:
            reason = (skipped[0].longrepr[2].removeprefix("Skipped: ")
                      if isinstance(skipped[0].longrepr, tuple) else "")
            terminalreporter.write_sep(
                "!", f"{len(skipped)} {program} test(s) SKIPPED: {reason}", red=True, bold=True)
