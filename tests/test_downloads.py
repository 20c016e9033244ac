"""The "Get the code" downloads work as the page says, in a fresh environment.

The wheel, the notebooks' zip and the constraints are made exactly as the book build
makes them (``book/_ext/ch6_downloads.py``); a fresh virtual environment gets the wheel
installed with the constraints (pip fetches the dependencies from the package index,
nothing else), and a notebook unpacked from the zip is re-run there with nbval, away from
this checkout: the downloaded notebook reproduces its stored outputs with the shipped
package alone.
"""

from __future__ import annotations

import os
import subprocess
import venv
import zipfile
from pathlib import Path

import pytest

import ch6_downloads
import ch6_pages

ROOT = Path(__file__).resolve().parents[1]

VERSION = ch6_pages.project_version(ROOT)


def test_the_page_links_the_three_files_it_describes() -> None:
    text = ch6_downloads.page(VERSION)
    for name in ch6_downloads.names(VERSION).values():
        assert f'href="../../_downloads/ch6/{name}"' in text
        assert f"`{name}`" in text or name in text.split("```bash", 1)[1]
    assert f"ch6-notebooks-{VERSION}/{ch6_downloads.EXAMPLE}" in text


def test_a_downloaded_notebook_runs_with_the_shipped_wheel(tmp_path: Path) -> None:
    files = ch6_downloads.build(tmp_path / "downloads", VERSION)
    with zipfile.ZipFile(files["notebooks"]) as z:
        members = z.namelist()
        assert f"ch6-notebooks-{VERSION}/{ch6_downloads.EXAMPLE}" in members
        assert len(members) == len(ch6_downloads.notebook_files())
        z.extractall(tmp_path / "reader")
    env_dir = tmp_path / "env"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    install = subprocess.run(
        # --no-compile: no byte-compiling of every installed module (scipy, sympy,
        # matplotlib...), the largest part of the install; Python compiles what it imports
        [str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
         "--no-compile", "-c", str(files["constraints"]), str(files["wheel"]), "nbval",
         "pytest", "ipykernel"], capture_output=True, text=True, env=env, timeout=600)
    assert install.returncode == 0, install.stderr[-3000:]
    here = subprocess.run([str(py), "-c", "import ch6, pathlib; print(ch6.__file__)"],
                          capture_output=True, text=True, env=env, cwd=tmp_path)
    assert str(env_dir) in here.stdout, "ch6 must come from the wheel, not this checkout"
    nb = tmp_path / "reader" / f"ch6-notebooks-{VERSION}" / ch6_downloads.EXAMPLE
    run = subprocess.run(
        [str(py), "-m", "pytest", "--nbval", "-p", "no:cacheprovider", "-q", str(nb)],
        capture_output=True, text=True, env=env, cwd=nb.parent, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert " passed" in run.stdout and "failed" not in run.stdout


def test_a_wheel_that_does_not_build_is_a_clear_error(tmp_path: Path) -> None:
    broken = tmp_path / "root"
    (broken / "requirements").mkdir(parents=True)
    (broken / "pyproject.toml").write_text("[project]\nname = 'ch6'\nversion = '0'\n"
                                           "dependencies = 3\n")
    with pytest.raises(ch6_downloads.DownloadError, match="did not build"):
        ch6_downloads.build(tmp_path / "out", VERSION, broken)


def test_the_page_links_the_pdf_only_where_it_can_be_built() -> None:
    with_pdf = ch6_downloads.page(VERSION, with_pdf=True)
    assert f'href="../../_downloads/ch6/{ch6_downloads.PDF_NAME}"' in with_pdf
    without = ch6_downloads.page(VERSION, with_pdf=False)
    assert ch6_downloads.PDF_NAME not in without and "no PDF" in without
