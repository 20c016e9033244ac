# Jupyter Book (v1) configuration of the ch6 course companion.
title: "Chapter 6 in Python: Numerical Simulation of Dynamic Systems"
author: "The ch6 contributors"
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [".venv/*", "_build/*", "src/*", "tests/*", "benchmarks/*", "tools/*", "requirements/*", "README.md", "**/.ipynb_checkpoints/*", "book/_ext/*"]

# The PDF of the whole book (make pdf): Sphinx's LaTeX builder with XeLaTeX (the pages
# are full of Unicode: µ, ², →) and Debian's TeX Live.
latex:
  latex_engine: xelatex
  use_jupyterbook_latex: false
  latex_documents:
    targetname: ch6-book.tex

execute:
  # Notebooks are stored executed; nbval (make test) guarantees the stored outputs
  # are what the code produces today, so the book renders them as they are.
  execute_notebooks: "off"

# The references page (book/bibliography.md) and the {cite} roles of the pages.
bibtex_bibfiles:
  - book/references.bib

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

# The project's public repository, where it has one: with `repository: url:` set, every
# page shows the theme's repository button and "Get the code" links the repository
# (book/_ext/ch6_downloads.py). Unset here: no address is made up, and "Get the code"
# ships the source as an archive of the built tree.
# repository:
#   url: <the https address of the repository>

html:
  use_issues_button: false
  use_repository_button: false
  home_page_in_navbar: true
  favicon: "book/_static/favicon.svg"   # without one, every page logs a 404 for /favicon.ico

# Nothing in the book runs code in the browser: no launch buttons, no Thebe (the local
# extension ch6_book also takes sphinx-thebe's script out of every page).
launch_buttons:
  notebook_interface: ""
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

sphinx:
  config:
    html_show_copyright: true
    # make pdf: Sphinx's XeLaTeX default indexes with xindy, which TeX Live's basic
    # packages lack; makeindex does the same job for this book's index.
    latex_use_xindy: false
    # make pdf: figures stay where their cell is (H, not floating to the next page);
    # book/_ext/ch6_latex.py adds its preamble (numbering, tables, no hyphenated code).
    latex_elements:
      figure_align: "H"
    html_static_path: ["book/_static"]
    html_css_files: ["ch6.css"]
    # The theme's light/dark mode on a first visit (without it the theme logs a console
    # error "Got invalid theme mode" on the first page a reader opens).
    html_context:
      default_mode: "light"
    nb_merge_streams: true
    nb_render_markdown_format: myst   # Markdown outputs (the status tables) get MyST tables and links
    # make pdf: the block diagrams are SVG (text as text), which myst-nb's LaTeX priority
    # list lacks (it would print their text listing); rsvgconverter makes them PDF.
    nb_mime_priority_overrides:
      - ["latex", "image/svg+xml", 15]
      # The tables of ch6 (parameters, results, claims) carry text/html for the book and
      # text/latex for its PDF (a real table; book/_ext/ch6_latex.py passes it to LaTeX):
      # the PDF takes the LaTeX before the plain text, the HTML keeps its HTML.
      - ["latex", "text/latex", 16]
      - ["html", "text/html", 30]
    numfig: true
    math_numfig: true
    autodoc_member_order: bysource
    autodoc_typehints: none
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    # No intersphinx (no network at build time): names of numpy/scipy/sympy types stay plain text.
    nitpick_ignore_regex:
      - ["py:class", ".*"]
      - ["py:func", "(scipy|numpy|sympy)\\..*"]
      - ["py:meth", "(scipy|numpy|sympy|OdeSolver)\\..*"]
      - ["py:obj", ".*"]
  # book/_ext/ch6_book.py: per-problem numbering of figures and equations ("Fig. 6.14.2"),
  # the generated pages (status, claims index, Simulink and MATLAB index), no Thebe.
  local_extensions:
    ch6_book: book/_ext
  extra_extensions:
    - sphinx-mathjax-offline   # MathJax shipped with the book: nothing loads from the network
    - sphinx_exercise          # numbered exercises with solutions hidden until opened
    - sphinxcontrib.rsvgconverter   # make pdf: SVG diagrams to PDF with rsvg-convert
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
