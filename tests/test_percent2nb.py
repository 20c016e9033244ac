"""Tests of tools/percent2nb.py: a percent-format script becomes an unexecuted notebook."""

from __future__ import annotations

from pathlib import Path

import nbformat

import percent2nb

SCRIPT = '''\
# %% [markdown]
# # Problem 6.0: A title
#
# Some *text*.

# %%
import numpy as np

x = np.ones(3)


# %% {"tags": ["hide-input"]}
print(x)
# %% [markdown] {"tags": ["remove-cell"]}
#no space after the hash
'''


def test_cells_kinds_sources_and_metadata() -> None:
    nb = percent2nb.convert(SCRIPT)
    assert [c.cell_type for c in nb.cells] == ["markdown", "code", "code", "markdown"]
    assert nb.cells[0].source == "# Problem 6.0: A title\n\nSome *text*."
    assert nb.cells[1].source == "import numpy as np\n\nx = np.ones(3)"   # blank ends trimmed
    assert nb.cells[2].metadata == {"tags": ["hide-input"]}
    assert nb.cells[2].source == "print(x)"
    assert nb.cells[3].metadata == {"tags": ["remove-cell"]}
    assert nb.cells[3].source == "no space after the hash"
    assert nb.metadata["kernelspec"]["name"] == "python3"


def test_lines_before_the_first_header_are_dropped() -> None:
    nb = percent2nb.convert("# a preamble\nimport os\n# %%\nx = 1\n")
    assert [c.source for c in nb.cells] == ["x = 1"]


def test_main_writes_a_valid_notebook_with_stable_ids(tmp_path: Path, capsys) -> None:
    script, out = tmp_path / "s.py", tmp_path / "n.ipynb"
    script.write_text(SCRIPT, encoding="utf-8")
    assert percent2nb.main(["percent2nb.py", str(script), str(out)]) == 0
    assert f"wrote {out} (4 cells)" in capsys.readouterr().out
    nb = nbformat.read(out, as_version=4)
    nbformat.validate(nb)
    assert [c.id for c in nb.cells] == ["cell-00", "cell-01", "cell-02", "cell-03"]
    assert all(c.outputs == [] for c in nb.cells if c.cell_type == "code")


def test_main_without_two_paths_prints_the_usage(capsys) -> None:
    assert percent2nb.main(["percent2nb.py"]) == 2
    assert "Usage: python tools/percent2nb.py" in capsys.readouterr().out
