"""The pinned environment works on the Pythons the README promises (issue 6, item 4).

* Every pin of requirements/constraints.txt that is installed here admits Python 3.11.2
  (Debian 12's python3), 3.12 and 3.13, by its own Requires-Python metadata. (soupsieve
  4.1.5 needs >= 3.11.5: ``make env`` stopped with ResolutionImpossible on Debian 12.)
* The Makefile checks the interpreter before anything else and says what it needs.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from importlib import metadata
from pathlib import Path

import pytest
from packaging.specifiers import SpecifierSet
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
PROMISED = ["3.11.2", "3.11.7", "3.12.0", "3.13.0"]


def _pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements" / "constraints.txt").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.-]+)==([^\s;#]+)", line.strip())
        if m:
            pins[m.group(1)] = m.group(2)
    return pins


def test_every_installed_pin_admits_the_promised_pythons():
    checked, bad = 0, []
    for name, pinned in _pins().items():
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            continue
        if Version(dist.version) != Version(pinned):
            continue  # not the pinned release here: its metadata says nothing about the pin
        spec = dist.metadata.get("Requires-Python")
        checked += 1
        if spec:
            excluded = [v for v in PROMISED if Version(v) not in SpecifierSet(spec)]
            if excluded:
                bad.append(f"{name}=={pinned} requires Python {spec}: excludes {excluded}")
    assert checked >= 50, f"only {checked} pins could be checked"
    assert not bad, "\n".join(bad)


def test_pyproject_promises_the_same_pythons():
    text = (ROOT / "pyproject.toml").read_text()
    spec = SpecifierSet(re.search(r'requires-python\s*=\s*"([^"]+)"', text).group(1))
    assert all(Version(v) in spec for v in PROMISED)
    readme = (ROOT / "README.md").read_text()
    assert "PYTHON=" in readme and "3.11.2" in readme and "3.13" in readme


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
@pytest.mark.parametrize("version", ["3.10.13", None])
def test_makefile_checks_the_interpreter_first(tmp_path, version):
    for f in ("Makefile", "pyproject.toml"):
        shutil.copy(ROOT / f, tmp_path / f)
    (tmp_path / "requirements").mkdir()
    shutil.copy(ROOT / "requirements" / "constraints.txt", tmp_path / "requirements")
    if version:  # an old Python: answers --version, fails the version check
        fake = tmp_path / "oldpython"
        fake.write_text(f'#!/bin/sh\n[ "$1" = "--version" ] && echo "Python {version}"\n'
                        f"exit 1\n")
        fake.chmod(0o755)
        python = str(fake)
    else:
        python = str(tmp_path / "no-such-python")
    run = subprocess.run(["make", f"PYTHON={python}", "env"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode != 0
    assert "needs Python 3.11 or newer" in run.stdout and "make PYTHON=" in run.stdout
    if version:
        assert f"Python {version}" in run.stdout
    assert not (tmp_path / ".venv").exists()  # nothing was created
