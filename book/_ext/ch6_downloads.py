"""What the book ships for a reader who runs a notebook outside a clone: "Get the code".

At every HTML build the book's extension ``ch6_book`` writes, into the built site under
``_downloads/ch6/``:

* the ``ch6`` package as a wheel, built from this checkout (``pip wheel --no-deps``);
* every notebook of the book in one zip, in the folders the book has (``problems/``,
  ``solvers.ipynb`` and its two pages on stiffness), so the links between pages still work;
* the pinned environment, ``requirements/constraints.txt``, as ``ch6-constraints.txt``;
* the source of the whole project (package, notebooks, tests, tools, Makefile) in one zip,
  ``ch6-source-VERSION.zip``: the files git tracks, as they are in the tree the book is
  built from (without git, from an unpacked archive: every file but the ignored ones), so
  ``make book`` and ``make test`` work in the unpacked folder;

and, before Sphinx reads the sources, the page ``book/generated/get-the-code.md`` that
links them and gives the two commands that set them up. The names carry the version of
``pyproject.toml``, so a reader can tell which book a download belongs to.

Where ``_config.yml`` names the project's repository (``repository: url:``), the page
links it and the theme shows its repository button (:func:`configure_repository`); where
it names none, neither appears (no address is made up).

``python book/_ext/ch6_downloads.py OUT`` writes the four files into ``OUT`` (the test
of the downloads uses it).
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Where the files go in the built HTML site.
DOWNLOADS = Path("_downloads") / "ch6"
PAGE = "get-the-code.md"
#: What ``make pdf`` needs (see the Makefile); without them the page says no PDF was made.
TEX_TOOLS = ("xelatex", "latexmk", "rsvg-convert", "pdftotext", "pdfinfo")
PDF_NAME = "ch6-book.pdf"
#: The notebook opened by the page's example and by the test of the downloads.
EXAMPLE = "problems/p6_01_disk_viscous_friction.ipynb"


class DownloadError(RuntimeError):
    """A download could not be made (the wheel did not build, a file is missing)."""


#: What the source archive leaves out where there is no git to ask (the .gitignore's
#: build output, caches and environments, and git's own folder).
_NOT_SOURCE_DIRS = {".git", ".venv", "_build", "__pycache__", ".ipynb_checkpoints",
                    ".pytest_cache", "build", "dist", ".jupyter_cache", ".ruff_cache"}
_NOT_SOURCE_SUFFIXES = (".pyc", ".egg-info")
_FIXED_DATE = (2026, 1, 1, 0, 0, 0)  # the same bytes at each build


def names(version: str) -> dict[str, str]:
    """The file names of the four downloads for a version."""
    return {"wheel": f"ch6-{version}-py3-none-any.whl",
            "notebooks": f"ch6-notebooks-{version}.zip",
            "constraints": "ch6-constraints.txt",
            "source": f"ch6-source-{version}.zip"}


def source_folder(version: str) -> str:
    """The folder the source archive unpacks into."""
    return f"ch6-{version}"


def source_files(root: Path = ROOT) -> list[Path]:
    """The project's source files, relative to ``root``: what git tracks (as they are in
    the working tree, so the archive is the tree the book is built from), or, where
    ``root`` is not a git checkout (an unpacked source archive), every file except the
    build output, caches and environments that ``.gitignore`` names."""
    root = Path(root)
    files: list[Path] | None = None
    if (root / ".git").exists() and shutil.which("git"):
        run = subprocess.run(["git", "-C", str(root), "ls-files", "-z", "--cached"],
                             capture_output=True, text=True)
        if run.returncode == 0:
            files = [Path(f) for f in run.stdout.split("\0") if f]
    if files is None:
        files = []
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = sorted(d for d in dirnames if d not in _NOT_SOURCE_DIRS
                                 and not d.endswith(_NOT_SOURCE_SUFFIXES))
            rel = Path(dirpath).relative_to(root)
            if rel.as_posix() == "book/generated":  # written at each book build
                dirnames[:] = []
                continue
            files += [rel / f for f in filenames if not f.endswith(_NOT_SOURCE_SUFFIXES)]
    # a tracked file deleted in the tree is not part of the tree; links are not followed
    files = [f for f in files if (root / f).is_file() and not (root / f).is_symlink()]
    if not any(f.as_posix() == "pyproject.toml" for f in files):
        raise DownloadError(f"{root} has no pyproject.toml among its source files: "
                            "not the ch6 project")
    return sorted(files, key=lambda f: f.as_posix())


def write_source_archive(path: Path, version: str, root: Path = ROOT) -> Path:
    """The project's source (:func:`source_files`) as a zip, under ``ch6-VERSION/``,
    with each file's executable bit (``.ci/run``) and a fixed date."""
    folder = source_folder(version)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for rel in source_files(root):
            info = zipfile.ZipInfo(f"{folder}/{rel.as_posix()}", date_time=_FIXED_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            mode = (Path(root) / rel).stat().st_mode
            info.external_attr = (0o100755 if mode & stat.S_IXUSR else 0o100644) << 16
            z.writestr(info, (Path(root) / rel).read_bytes())
    return Path(path)


def repository_url(root: Path = ROOT) -> str | None:
    """The project's repository as ``_config.yml`` names it (``repository: url:``), or
    None where it names none. Read from the file itself: jupyter-book fills in its own
    repository as a default, which is not this project's."""
    import yaml

    path = Path(root) / "_config.yml"
    if not path.exists():
        return None
    config = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    url = (config.get("repository") or {}).get("url")
    if url is None or not str(url).strip():
        return None
    url = str(url).strip()
    if not url.startswith(("https://", "http://")):
        raise DownloadError(f"_config.yml: repository: url: {url!r} is not a web address "
                            "(https://...); set the project's repository or leave it unset")
    return url


def configure_repository(config: object, root: Path = ROOT) -> str | None:
    """Show the theme's repository button where ``_config.yml`` names a repository, and
    no repository at all where it names none (Sphinx ``config``, at config-inited)."""
    url = repository_url(root)
    options = dict(getattr(config, "html_theme_options", None) or {})
    if url:
        options["repository_url"] = url
        options["use_repository_button"] = True
    else:
        options.pop("repository_url", None)
        options["use_repository_button"] = False
        options["use_edit_page_button"] = False
        options["use_issues_button"] = False
    config.html_theme_options = options
    return url


def notebook_files(root: Path = ROOT) -> list[Path]:
    """The notebooks of the book (what the zip holds)."""
    book = Path(root) / "book"
    return sorted(p for p in book.rglob("*.ipynb")
                  if ".ipynb_checkpoints" not in p.parts and "_build" not in p.parts)


def build(out: Path, version: str, root: Path = ROOT) -> dict[str, Path]:
    """Write the wheel, the notebooks' zip, the constraints and the source into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {k: out / v for k, v in names(version).items()}
    with tempfile.TemporaryDirectory() as tmp:
        # --no-build-isolation: with the environment's pinned setuptools (>= 77, as
        # pyproject.toml's build-system asks), not one pip would fetch from the package
        # index for every build: nothing loads from the network at build time
        run = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                              "--no-build-isolation", "--no-index",
                              "--disable-pip-version-check", "-w", tmp, str(root)],
                             capture_output=True, text=True)
        built = list(Path(tmp).glob("ch6-*.whl"))
        if run.returncode != 0 or len(built) != 1:
            raise DownloadError(f"the ch6 wheel did not build (pip wheel exit "
                                f"{run.returncode}):\n{run.stderr[-2000:]}")
        if built[0].name != files["wheel"].name:
            raise DownloadError(f"the wheel is {built[0].name}, but the book links "
                                f"{files['wheel'].name}: is pyproject.toml's version "
                                f"{version}?")
        shutil.copyfile(built[0], files["wheel"])
    folder = f"ch6-notebooks-{version}"
    _CONSTRAINTS_WHAT = ("the exact versions of NumPy, SciPy, SymPy, Matplotlib, JupyterLab "
                         "... that the book was computed with, so the notebooks print the "
                         "same numbers")
    with zipfile.ZipFile(files["notebooks"], "w", zipfile.ZIP_DEFLATED) as z:
        for nb in notebook_files(root):
            info = zipfile.ZipInfo(f"{folder}/{nb.relative_to(Path(root) / 'book').as_posix()}",
                                   date_time=(2026, 1, 1, 0, 0, 0))  # the same bytes each build
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, nb.read_bytes())
    shutil.copyfile(Path(root) / "requirements" / "constraints.txt", files["constraints"])
    write_source_archive(files["source"], version, root)
    return files


def pdf_tools_missing() -> list[str]:
    return [t for t in TEX_TOOLS if shutil.which(t) is None]


def page(version: str, with_pdf: bool | None = None,
         repository: str | None | bool = True) -> str:
    """The "Get the code" page (MyST Markdown), for ``book/generated/``. It links the
    PDF when ``make pdf`` can build it here (``with_pdf``: None asks the machine), and
    the project's repository where one is named (``repository``: an address, None for
    none, True to read ``_config.yml``)."""
    n = names(version)
    if with_pdf is None:
        with_pdf = not pdf_tools_missing()
    if repository is True:
        repository = repository_url(ROOT)
    src = source_folder(version)
    base = "../../" + DOWNLOADS.as_posix()

    def link(key: str) -> str:
        return f'<a href="{base}/{n[key]}" download><code>{n[key]}</code></a>'

    folder = f"ch6-notebooks-{version}"
    _CONSTRAINTS_WHAT = ("the exact versions of NumPy, SciPy, SymPy, Matplotlib, JupyterLab "
                         "... that the book was computed with, so the notebooks print the "
                         "same numbers")
    pdf = (f'The whole book in one file, for printing: <a href="{base}/{PDF_NAME}" '
           f'download><code>{PDF_NAME}</code></a> (every page, figure and diagram).'
           if with_pdf else
           "This build of the book was made without TeX Live, so it has no PDF; "
           "`make pdf` in the unpacked source (below) makes one.")
    clone = (f"The project's repository is <{repository}>; a clone of it "
             f"(`git clone {repository}`) is the same tree with its history, and the same "
             "two commands work there." if repository else
             "This build of the book names no public repository of the project: the "
             "archive above is its source.")
    return f"""<!-- Generated by book/_ext/ch6_downloads.py at book-build time; do not edit. -->

(get-the-code)=
# Get the code

Every page of this book is a Jupyter notebook that you can run and change on your own
machine. A notebook needs the book's small package `ch6` (the Simulink blocks, the
fixed-step solvers, the claims tables); these three files, made with this build of the
book (version {version}), are all you need besides Python 3.11 or newer (the whole
project's source is {link("source")}, {{ref}}`below <get-the-source>`):

| file | what it is |
|---|---|
| {link("wheel")} | the package `ch6`, to install with pip |
| {link("notebooks")} | every notebook of the book, in the book's folders |
| {link("constraints")} | {_CONSTRAINTS_WHAT} |

Put them in one folder, make a virtual environment there
(`python3 -m venv ch6-env` and `. ch6-env/bin/activate`; on Windows
`ch6-env\\Scripts\\activate`), then:

```bash
pip install -c {n["constraints"]} "{n["wheel"]}[lab]"
python -m zipfile -e {n["notebooks"]} . && jupyter lab {folder}
```

The first command installs `ch6` with JupyterLab, at the pinned versions (pip fetches
them from the package index); the second unpacks the notebooks and opens them. Open
`{EXAMPLE}` to start, and run it top to bottom: it prints what this page of the book
shows. To re-run a notebook and compare every output with the one stored in it, as the
book's own tests do, `pip install -c {n["constraints"]} nbval` and
`python -m pytest --nbval {folder}/{EXAMPLE}`.

(get-the-source)=
## The whole project

{link("source")} is the source of this build of the book (version {version}): the
package, every notebook, the tests, the tools and the `Makefile` that builds and checks
the book. Unpack it, and in its folder (you need Python 3.11 or newer with `venv`, and
`make`) the two commands of its `README.md` set everything up:

```bash
python -m zipfile -e {n["source"]} . && cd {src}
make book    # the pinned environment in .venv, then the HTML book in _build/html
make test    # lint, unit tests, every notebook re-run and compared, the book, its checks
```

`make lab` opens the notebooks in JupyterLab in that environment.
{clone}

## The book as a PDF

{pdf}
"""


def write_page(generated: Path, version: str) -> Path | None:
    """Write the page into ``generated`` (``ROOT/book/generated``, whose ``_config.yml``
    names the repository or not); returns it if it changed, else None."""
    import ch6_pages

    root = Path(generated).resolve().parents[1]
    return ch6_pages.write_if_changed(Path(generated) / PAGE,
                                      page(version, repository=repository_url(root)))


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python book/_ext/ch6_downloads.py OUT_DIR", file=sys.stderr)
        return 2
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import ch6_pages

    for f in build(Path(argv[0]), ch6_pages.project_version(ROOT)).values():
        print(f)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
