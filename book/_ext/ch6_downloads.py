"""What the book ships for a reader who runs a notebook outside a clone: "Get the code".

At every HTML build the book's extension ``ch6_book`` writes, into the built site under
``_downloads/ch6/``:

* the ``ch6`` package as a wheel, built from this checkout (``pip wheel --no-deps``);
* every notebook of the book in one zip, in the folders the book has (``problems/``,
  ``solvers.ipynb``), so the links between pages still work;
* the pinned environment, ``requirements/constraints.txt``, as ``ch6-constraints.txt``;

and, before Sphinx reads the sources, the page ``book/generated/get-the-code.md`` that
links them and gives the two commands that set them up. The names carry the version of
``pyproject.toml``, so a reader can tell which book a download belongs to.

``python book/_ext/ch6_downloads.py OUT`` writes the three files into ``OUT`` (the test
of the downloads uses it).
"""

from __future__ import annotations

import shutil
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


def names(version: str) -> dict[str, str]:
    """The file names of the three downloads for a version."""
    return {"wheel": f"ch6-{version}-py3-none-any.whl",
            "notebooks": f"ch6-notebooks-{version}.zip",
            "constraints": "ch6-constraints.txt"}


def notebook_files(root: Path = ROOT) -> list[Path]:
    """The notebooks of the book (what the zip holds)."""
    book = Path(root) / "book"
    return sorted(p for p in book.rglob("*.ipynb")
                  if ".ipynb_checkpoints" not in p.parts and "_build" not in p.parts)


def build(out: Path, version: str, root: Path = ROOT) -> dict[str, Path]:
    """Write the wheel, the notebooks' zip and the constraints into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {k: out / v for k, v in names(version).items()}
    with tempfile.TemporaryDirectory() as tmp:
        run = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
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
    return files


def pdf_tools_missing() -> list[str]:
    return [t for t in TEX_TOOLS if shutil.which(t) is None]


def page(version: str, with_pdf: bool | None = None) -> str:
    """The "Get the code" page (MyST Markdown), for ``book/generated/``. It links the
    PDF when ``make pdf`` can build it here (``with_pdf``: None asks the machine)."""
    n = names(version)
    if with_pdf is None:
        with_pdf = not pdf_tools_missing()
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
           "`make pdf` in a clone of the repository makes one.")
    return f"""<!-- Generated by book/_ext/ch6_downloads.py at book-build time; do not edit. -->

(get-the-code)=
# Get the code

Every page of this book is a Jupyter notebook that you can run and change on your own
machine. A notebook needs the book's small package `ch6` (the Simulink blocks, the
fixed-step solvers, the claims tables); these three files, made with this build of the
book (version {version}), are all you need besides Python 3.11 or newer:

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

If you clone the book's repository instead, `make lab` does all of this for you.

## The book as a PDF

{pdf}
"""


def write_page(generated: Path, version: str) -> Path | None:
    """Write the page into ``generated``; returns it if it changed, else None."""
    import ch6_pages

    return ch6_pages.write_if_changed(Path(generated) / PAGE, page(version))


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
