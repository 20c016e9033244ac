"""The "Get the code" downloads work as the page says, away from this checkout.

The wheel, the notebooks' zip and the constraints are made exactly as the book build
makes them (``book/_ext/ch6_downloads.py``). A notebook unpacked from the zip is re-run
with nbval in a fresh virtual environment into which pip installed the wheel alone
(``--no-deps``, from the file: no package index), with this environment's third-party
packages on its path (but not its ``.pth`` files, so not the checkout's editable ch6):
the downloaded notebook reproduces its stored outputs with the shipped package and the
pinned releases. That those are the pinned releases, and that the wheel's dependencies
are all pinned, is checked from the metadata (the wheel's ``Requires-Dist`` and, through
them, every installed dependency's): each is pinned in the shipped constraints at a
version its requirement admits, and that version is the one installed here.

That the shipped constraints install is not re-proved here by a second download of every
dependency: ``ch6-constraints.txt`` is ``requirements/constraints.txt`` byte for byte
(asserted below), and ``make`` builds its own ``.venv`` from that file
(``pip install -c requirements/constraints.txt -e ".[test,book,lab]"``, a superset of what
the page installs) before any test runs.
"""

from __future__ import annotations

import email
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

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


def _clean_env() -> dict[str, str]:
    """This process's environment without what would put the checkout on a path."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}


def test_a_downloaded_notebook_runs_with_the_shipped_wheel(
        built_downloads: dict[str, Path], tmp_path: Path) -> None:
    files = built_downloads
    with zipfile.ZipFile(files["notebooks"]) as z:
        members = z.namelist()
        assert f"ch6-notebooks-{VERSION}/{ch6_downloads.EXAMPLE}" in members
        assert len(members) == len(ch6_downloads.notebook_files())
        z.extractall(tmp_path / "reader")
    env_dir = tmp_path / "env"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    env = _clean_env()
    # pip installs the wheel alone, from the file, while the new environment sees nothing
    # else (this environment's ch6 would otherwise count as installed)
    install = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet",
         "--disable-pip-version-check", "--no-index", "--no-deps", "--no-compile",
         str(files["wheel"])], capture_output=True, text=True, env=env, timeout=300)
    assert install.returncode == 0, install.stderr[-3000:]
    # Then this environment's packages (the pinned ones: see the next test) go on its path
    # through a .pth file: its lines only extend sys.path, after the new environment's own
    # site-packages, and the .pth files of the folders it names (the editable install of
    # this checkout's ch6 among them) are not run.
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          capture_output=True, text=True, env=env, check=True).stdout.strip()
    assert Path(site).is_relative_to(env_dir), site
    ours = dict.fromkeys(sysconfig.get_path(k) for k in ("purelib", "platlib"))
    (Path(site) / "ch6-test-pinned-packages.pth").write_text("\n".join(ours) + "\n")
    here = subprocess.run(
        [str(py), "-c", "import ch6, numpy\n"
         "from jupyter_client.kernelspec import KernelSpecManager\n"
         "print(ch6.__file__, numpy.__file__, sep='\\n')\n"
         "print(KernelSpecManager().get_kernel_spec('python3').argv[0])"],
        capture_output=True, text=True, env=env, cwd=tmp_path)
    assert here.returncode == 0, here.stderr[-2000:]
    ch6_file, numpy_file, kernel_python = here.stdout.splitlines()
    assert Path(ch6_file).is_relative_to(env_dir), (
        f"ch6 must come from the wheel, not this checkout: {ch6_file}")
    assert any(Path(numpy_file).is_relative_to(p) for p in ours), numpy_file
    # the notebook's kernel is this new environment's Python (jupyter_client starts a
    # kernelspec's "python" as the Python that asks for the kernel)
    assert kernel_python in (str(py), "python", "python3", "python%d.%d" % sys.version_info[:2]), (
        f"the kernel python3 would be {kernel_python}, not the new environment's Python")
    nb = tmp_path / "reader" / f"ch6-notebooks-{VERSION}" / ch6_downloads.EXAMPLE
    # nbval is the one pytest plugin, as where a reader installed it (not the plugins of
    # this environment, hypothesis among them, which only cost seconds to import)
    run = subprocess.run(
        [str(py), "-m", "pytest", "-p", "nbval.plugin", "--nbval", "-p", "no:cacheprovider",
         "-q", str(nb)], capture_output=True, text=True,
        env=dict(env, PYTEST_DISABLE_PLUGIN_AUTOLOAD="1"), cwd=nb.parent, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert " passed" in run.stdout and "failed" not in run.stdout


def _pins(text: str) -> dict[str, Version]:
    pins = {}
    for line in text.splitlines():
        m = re.match(r"^([A-Za-z0-9_.-]+)==([^\s;#]+)", line.strip())
        if m:
            pins[canonicalize_name(m.group(1))] = Version(m.group(2))
    return pins


def unpinned_dependencies(requires: list[str], pins: dict[str, Version],
                          extras: tuple[str, ...]) -> tuple[list[str], set[str]]:
    """What is wrong with ``requires`` (a wheel's ``Requires-Dist``, with ``extras``) and
    all they need in turn, on this machine: each must be pinned in ``pins``, the pin must
    satisfy the requirement, and the pinned release must be the one installed here (whose
    own requirements are followed). Returns the problems and the packages checked."""
    problems, seen = [], set()
    todo = [(Requirement(r), ("",) + extras) for r in requires]
    while todo:
        req, with_extras = todo.pop()
        if req.marker is not None and not any(req.marker.evaluate({"extra": e})
                                              for e in with_extras):
            continue
        name = canonicalize_name(req.name)
        if name not in pins:
            problems.append(f"{req} is not pinned in the constraints")
            continue
        if not req.specifier.contains(pins[name], prereleases=True):
            problems.append(f"{req} does not admit the pinned {name}=={pins[name]}")
        key = f"{name}[{','.join(sorted(req.extras))}]"
        if key in seen:
            continue
        seen.add(key)
        try:
            installed = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            problems.append(f"{name}=={pins[name]} is pinned but not installed here")
            continue
        if Version(installed.version) != pins[name]:
            problems.append(f"{name} {installed.version} is installed here, the constraints "
                            f"pin {pins[name]} (make env installs the pins)")
            continue
        todo += [(Requirement(r), ("",) + tuple(sorted(req.extras)))
                 for r in installed.requires or []]
    return problems, {k.split("[")[0] for k in seen}


def test_the_wheels_dependencies_are_the_shipped_pins_installed_here(
        built_downloads: dict[str, Path]) -> None:
    shipped = built_downloads["constraints"].read_bytes()
    assert shipped == (ROOT / "requirements" / "constraints.txt").read_bytes()
    with zipfile.ZipFile(built_downloads["wheel"]) as z:
        meta = email.message_from_bytes(z.read(f"ch6-{VERSION}.dist-info/METADATA"))
    requires = meta.get_all("Requires-Dist") or []
    extras = tuple(meta.get_all("Provides-Extra") or [])
    assert {"lab", "test", "book"} <= set(extras), extras   # the page installs [lab]
    # ... and nbval, which the page tells a reader to install to compare the outputs
    problems, checked = unpinned_dependencies(requires + ["nbval"],
                                              _pins(shipped.decode()), extras)
    assert not problems, "\n".join(problems)
    assert {"numpy", "scipy", "sympy", "matplotlib", "jupyterlab", "nbval",
            "ipykernel"} <= checked and len(checked) >= 50, sorted(checked)


def test_unpinned_or_other_dependencies_are_reported() -> None:
    pins = {"numpy": Version(metadata.version("numpy"))}
    problems, _ = unpinned_dependencies(["numpy>=1.26"], pins, ())
    assert problems == []
    problems, _ = unpinned_dependencies(["numpy>=1.26", "scipy>=1.11",
                                         'nbval>=0.11; extra == "test"'], pins, ())
    assert problems == ["scipy>=1.11 is not pinned in the constraints"]
    problems, _ = unpinned_dependencies([f"numpy>{pins['numpy']}"], pins, ())
    assert problems and "does not admit the pinned" in problems[0]
    other = {"numpy": Version("1.0")}
    problems, _ = unpinned_dependencies(["numpy"], other, ())
    assert problems and "is installed here, the constraints pin 1.0" in problems[0]


def test_a_wheel_that_does_not_build_is_a_clear_error(tmp_path: Path) -> None:
    broken = tmp_path / "root"
    (broken / "requirements").mkdir(parents=True)
    # pip rejects it before it sets up a build environment (which costs seconds)
    (broken / "pyproject.toml").write_text("[build-system]\nrequires = 'setuptools'\n"
                                           "[project]\nname = 'ch6'\nversion = '0'\n")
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
