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
import shutil
import subprocess
import sys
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


@pytest.fixture(scope="module")
def built_downloads(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The downloads, made once for the module as the book build makes them."""
    return ch6_downloads.build(tmp_path_factory.mktemp("downloads"), VERSION)


def test_a_downloaded_notebook_runs_with_the_shipped_wheel(
        built_downloads: dict[str, Path], tmp_path: Path) -> None:
    files = built_downloads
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


def _members(archive: Path) -> list[str]:
    with zipfile.ZipFile(archive) as z:
        return sorted(z.namelist())


def test_the_source_archive_is_the_tree_and_sets_up_as_the_page_says(
        built_downloads: dict[str, Path], tmp_path: Path) -> None:
    archive = built_downloads["source"]
    folder = ch6_downloads.source_folder(VERSION)
    members = _members(archive)
    assert members and all(m.startswith(f"{folder}/") for m in members)
    inside = {m.removeprefix(f"{folder}/") for m in members}
    for needed in ("pyproject.toml", "Makefile", "README.md", "requirements/constraints.txt",
                   "src/ch6/__init__.py", "_config.yml", "_toc.yml", "book/intro.md",
                   "book/" + ch6_downloads.EXAMPLE, ".ci/run"):
        assert needed in inside, needed
    assert not {m for m in inside if m.startswith((".venv/", "_build/", ".git/", "book/generated/"))
                or "__pycache__" in m}
    # The page links it and gives the README's two commands, in the unpacked folder.
    text = ch6_downloads.page(VERSION, repository=None)
    assert f'href="../../_downloads/ch6/{archive.name}"' in text
    assert f"python -m zipfile -e {archive.name} . && cd {folder}" in text
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for command in ("make book", "make test"):
        assert f"\n{command}    #" in text and f"\n{command}    #" in readme, command
    # Unpacked (no git there), it is a project that builds: its own archive lists the
    # same files, its Makefile has both targets, and its package builds as a wheel.
    with zipfile.ZipFile(archive) as z:
        z.extractall(tmp_path / "reader")
    unpacked = tmp_path / "reader" / folder
    assert not (unpacked / ".git").exists()
    again = ch6_downloads.write_source_archive(tmp_path / "again.zip", VERSION, unpacked)
    assert _members(again) == members
    dry = subprocess.run(["make", "-n", "book"], cwd=unpacked, capture_output=True,
                         text=True)
    assert dry.returncode == 0 and "jupyter-book build" in dry.stdout, dry.stderr
    assert "\ntest: $(STAMP)" in (unpacked / "Makefile").read_text(encoding="utf-8")
    wheel = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                            "--disable-pip-version-check", "-w", str(tmp_path / "w"),
                            str(unpacked)], capture_output=True, text=True)
    assert wheel.returncode == 0, wheel.stderr[-2000:]
    assert [w.name for w in (tmp_path / "w").iterdir()] == [built_downloads["wheel"].name]


def test_the_source_archive_from_a_clean_clone_holds_what_git_tracks(tmp_path: Path) -> None:
    if not (ROOT / ".git").exists() or shutil.which("git") is None:
        pytest.skip("not a git checkout: nothing to clone")
    clone = tmp_path / "clone"
    run = subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    tracked = subprocess.run(["git", "-C", str(clone), "ls-files"], capture_output=True,
                             text=True, check=True).stdout.split()
    archive = ch6_downloads.write_source_archive(tmp_path / "src.zip", VERSION, clone)
    folder = ch6_downloads.source_folder(VERSION)
    assert _members(archive) == sorted(f"{folder}/{f}" for f in tracked)
    with zipfile.ZipFile(archive) as z:  # the executable bit survives (.ci/run)
        assert (z.getinfo(f"{folder}/.ci/run").external_attr >> 16) & 0o100


def test_the_repository_is_linked_only_where_config_names_it(tmp_path: Path) -> None:
    assert ch6_downloads.repository_url(tmp_path) is None  # no _config.yml
    (tmp_path / "_config.yml").write_text("title: t\n")
    assert ch6_downloads.repository_url(tmp_path) is None

    class Config:
        html_theme_options = {"repository_url": "https://github.com/executablebooks/jupyter-book",
                              "use_repository_button": False}

    config = Config()
    assert ch6_downloads.configure_repository(config, tmp_path) is None
    assert "repository_url" not in config.html_theme_options  # jupyter-book's default: gone
    assert config.html_theme_options["use_repository_button"] is False
    without = ch6_downloads.page(VERSION, repository=None)
    assert "git clone" not in without and "names no public repository" in without

    url = "https://git.example.org/course/ch6"
    (tmp_path / "_config.yml").write_text(f"title: t\nrepository:\n  url: {url}\n")
    assert ch6_downloads.repository_url(tmp_path) == url
    assert ch6_downloads.configure_repository(config, tmp_path) == url
    assert config.html_theme_options["repository_url"] == url
    assert config.html_theme_options["use_repository_button"] is True
    generated = tmp_path / "book" / "generated"
    generated.mkdir(parents=True)
    text = ch6_downloads.write_page(generated, VERSION).read_text(encoding="utf-8")
    assert f"<{url}>" in text and f"git clone {url}" in text

    (tmp_path / "_config.yml").write_text("repository:\n  url: git@host:ch6.git\n")
    with pytest.raises(ch6_downloads.DownloadError, match="not a web address"):
        ch6_downloads.repository_url(tmp_path)
