# jupyter-book 1.x configuration (see https://jupyterbook.org/en/stable/customize/config.html)
title: "quadlab: learning to gallop and trot"
author: The quadlab authors
copyright: "2026"
logo: ""

# Build only the pages listed in _toc.yml; never look inside these folders.
only_build_toc_files: true
exclude_patterns:
  - .venv
  - .venv/**
  - _build
  - _build/**
  - results
  - results/**
  - tests
  - tests/**
  - scripts
  - scripts/**
  - quadlab
  - quadlab/**
  - .git
  - .git/**
  - .ci
  - .ci/**
  - "*.egg-info"
  - "*.egg-info/**"
  - "**.ipynb_checkpoints"
  - ".*/**"               # any hidden folder at the top (.pytest_cache, .mypy_cache, ...)
  - "**/.*/**"            # ... or deeper
  - "**/__pycache__"
  - README.md
  - Thumbs.db
  - .DS_Store

# Every page is re-executed on every build: the library, the shipped results and the
# QUADLAB_QUICK switch all change outputs without changing a cell's source, so a cache
# keyed on sources would show stale pages. A failing cell fails the build.
execute:
  execute_notebooks: force
  timeout: 900            # seconds, per cell
  run_in_temp: false      # cells run with the chapter's folder (book/) as working directory
  allow_errors: false
  stderr_output: show

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - linkify
    - substitution

bibtex_bibfiles:
  - book/references.bib

html:
  favicon: book/_static/favicon.svg
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true
  use_multitoc_numbering: true

# Launch buttons (Binder, Colab) appear once the repository's address is set; publishing is
#   python scripts/notebook_setup.py --url https://github.com/OWNER/NAME
# which fills in the address here, the providers below and every notebook's set-up cell.
repository:
  url: ""
  path_to_book: ""
  branch: main

launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: ""
  colab_url: ""
  jupyterhub_url: ""      # your own hub's address, if you have one
  thebe: false

sphinx:
  local_extensions:
    jb_fixes: book/_ext   # de-duplicated inline scripts, author-year bibliography labels
  config:
    html_context:
      default_mode: auto  # the theme logs a console error on first visit if this is empty
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    bibtex_reference_style: author_year
    bibtex_default_style: quadlab   # plain, with author-year labels (book/_ext/jb_fixes.py)
    numfig: true
    # Offline reading: MathJax, RequireJS and the widget manager are served from the book
    # itself (scripts/fetch_web_assets.py unpacks pinned releases into book/_static/offline;
    # make runs it before every build) instead of from public CDNs.
    html_static_path:
      - book/_static
    mathjax_path: offline/mathjax/tex-mml-chtml.js
    nb_ipywidgets_js:     # in this order; book/_static/widgets-offline.js says why
      offline/requirejs/require.js: {}
      widgets-offline.js: {}
      offline/html-manager/embed-amd.js: {}
