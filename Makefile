# ch6 task runner. Every target creates the pinned environment in .venv first (from
# requirements/constraints.txt), so each works on a fresh machine with only python3.

PYTHON ?= python3
# Parallel test workers (pytest-xdist); each notebook runs whole in one worker, in order.
JOBS   ?= auto
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: help env book pdf print-tex-packages test unit lint nbval execute portable bench clean lock lab check-site

# make pdf needs these programs, from Debian's TeX Live and friends (.ci/run installs them).
TEX_TOOLS    := xelatex xdvipdfmx latexmk rsvg-convert pdftotext pdfinfo
TEX_PACKAGES := latexmk texlive-xetex texlive-latex-extra texlive-fonts-recommended \
                fonts-freefont-otf librsvg2-bin poppler-utils

help:
	@echo "make book     build the HTML book into _build/html (warnings are errors)"
	@echo "make lint     ruff check . (the line length and rules of pyproject.toml)"
	@echo "make test     lint + unit tests + nbval (strict) over every notebook + the book build"
	@echo "              (in parallel: JOBS=auto workers; JOBS=0 runs serially)"
	@echo "make pdf      the whole book as one PDF (_build/latex/ch6-book.pdf), checked"
	@echo "make check-site  check the built book in headless Chromium (every page)"
	@echo "make execute  re-execute the notebooks in place, each in a fresh kernel"
	@echo "make portable stored numbers that would not hold on another CPU (NB=... for some)"
	@echo "make lab      open the problem notebooks in JupyterLab (kernel: this environment)"
	@echo "make bench    ODE4 against a bare numpy RK4 loop; ODE1BE, ODE14X against ODE4"
	@echo "make clean    remove _build/ and caches"

# The pinned set is installed by uv (pinned too, installed by pip): the same versions
# pip would install, downloaded and unpacked in parallel and byte-compiled up front as
# pip does. The compiling is most of the work (about 80 s of CPU either way here); pip
# does it all on one core, uv on every core.
$(STAMP): pyproject.toml requirements/constraints.txt
	@$(PYTHON) -c 'import sys, venv, ensurepip; sys.exit(sys.version_info < (3, 11))' \
	  >/dev/null 2>&1 || { \
	  echo "ch6 needs Python 3.11 or newer (3.11, 3.12 and 3.13 are tested) with the venv"; \
	  echo "module, to create .venv. PYTHON=$(PYTHON) is not that:"; \
	  { $(PYTHON) --version || true; } 2>&1 | sed 's/^/    /'; \
	  echo "Install one (Debian/Ubuntu: apt install python3 python3-venv) or name it:"; \
	  echo "    make PYTHON=python3.12 test"; \
	  exit 1; }
	$(PYTHON) -m venv $(VENV) || { rm -rf $(VENV); \
	  echo "Could not create .venv with PYTHON=$(PYTHON). On Debian/Ubuntu install its venv"; \
	  echo "package (apt install python3-venv), or name another one: make PYTHON=python3.12"; \
	  exit 1; }
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c requirements/constraints.txt pip setuptools uv
	$(BIN)/uv pip install --quiet --python $(BIN)/python --compile-bytecode \
	  -c requirements/constraints.txt -e ".[test,book,lab]"
	@touch $@

env: $(STAMP)

book: $(STAMP)
	$(BIN)/jupyter-book build . --warningiserror --nitpick --keep-going
	@echo "Book: _build/html/index.html"

unit: $(STAMP)
	$(BIN)/python -m pytest src tests

nbval: $(STAMP)
	$(BIN)/python -m pytest book -n $(JOBS)

lint: $(STAMP)
	$(BIN)/ruff check .

# The stages in order, each timed (tools/stages.py prints the times at the end). The PDF
# (mostly one XeLaTeX process) is built while the browser check reads the HTML pages on
# the other core; the check waits for the PDF's copy in the book before its link check.
PDF_IN_BOOK := _build/html/_downloads/ch6/ch6-book.pdf
test: $(STAMP)
	@$(BIN)/python tools/stages.py \
	  "lint=$(BIN)/ruff check ." \
	  "pytest=$(BIN)/python -m pytest -n $(JOBS) --durations=12" \
	  "book=$(MAKE) --no-print-directory book" \
	  "pdf+check-site=$(MAKE) --no-print-directory pdf & pdf=\$$!; \
	    $(BIN)/python tools/check_site.py --wait-for $(PDF_IN_BOOK); site=\$$?; \
	    wait \$$pdf; pdf=\$$?; exit \$$(( pdf ? pdf : site ))"

print-tex-packages:
	@echo $(TEX_PACKAGES)

# The whole book as a PDF: jupyter-book's LaTeX builder with XeLaTeX, then checked
# (tools/check_pdf.py: titles in order, no "??", nothing off the page) and copied into
# the HTML book. Without TeX Live it says so loudly and skips (in CI it fails).
# batchmode: the passes' transcript goes to _build/latex/ch6-book.log only (11,000 lines
# otherwise); on an error its "!" lines are printed here. (Not latexmk -xelatex: it saves
# xdvipdfmx's CPU on two passes but runs it after XeLaTeX, not beside it on the 2nd core.)
pdf: $(STAMP)
	@missing=""; for t in $(TEX_TOOLS); do command -v $$t >/dev/null 2>&1 || missing="$$missing $$t"; done; \
	if [ -n "$$missing" ]; then \
	  echo "!!!!!!!! PDF SKIPPED: missing$$missing"; \
	  echo "!!!!!!!! Debian: apt-get install $(TEX_PACKAGES)"; \
	  if [ -n "$$CI" ]; then exit 1; fi; exit 0; fi; \
	LATEXOPTS="-interaction=batchmode -halt-on-error" \
	  $(BIN)/jupyter-book build . --builder pdflatex \
	  || { sed -n '/^!/,+3p' _build/latex/ch6-book.log 2>/dev/null | head -40; exit 1; }; \
	$(BIN)/python tools/check_pdf.py

# The built book in headless Chromium (Debian's chromium package); skips loudly without it.
check-site: $(STAMP)
	$(BIN)/python tools/check_site.py

execute: $(STAMP)
	$(BIN)/python tools/execute_notebooks.py $(NB)

# JupyterLab on this machine only (127.0.0.1), in the project's environment, on the problems.
lab: $(STAMP)
	$(BIN)/jupyter lab --ip=127.0.0.1 --notebook-dir=. --LabApp.default_url=/lab/tree/book/problems \
	  $(if $(filter 0,$(shell id -u)),--allow-root,)

# Every notebook run twice side by side, on this machine's arithmetic and on a generic one
# (OpenBLAS Prescott kernel, numpy without dispatched SIMD): lists fragile stored numbers.
portable: $(STAMP)
	$(BIN)/python tools/check_portable.py $(NB)

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_ode4.py

clean:
	rm -rf _build .pytest_cache
	find . -name __pycache__ -not -path "./$(VENV)/*" -prune -exec rm -rf {} +
	find . -name .ipynb_checkpoints -not -path "./$(VENV)/*" -prune -exec rm -rf {} +

# Re-pin the environment after changing dependencies in pyproject.toml.
lock:
	rm -rf .venv-lock && $(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip uv
	.venv-lock/bin/python -m pip install --quiet -e ".[test,book,lab]"
	(echo "# Pinned environment of ch6 (pip constraints). Regenerate with: make lock"; \
	 .venv-lock/bin/python -m pip freeze --all --exclude-editable | grep -v '^ch6') > requirements/constraints.txt
	rm -rf .venv-lock
