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
    chapter_times: book/_ext   # reading and running time of each chapter, measured in the build
    what_holds_up: book/_ext   # the result box of the index (book/findings.py)
  # The API reference (book/api.md, book/api/*.md) is generated from the docstrings; these
  # extensions ship with Sphinx (nothing to pin or download). The docstrings are reST (field
  # lists, ``#:`` comments), so napoleon is not loaded: it would read the words before the
  # first colon of every constant's or attribute's docstring ("Axis labels: ...") as a type.
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.autosummary
    - sphinx.ext.viewcode
  config:
    # -- API reference (autodoc imports every module: MUJOCO_GL=egl, which quadlab sets
    # itself on a Linux machine without a display, keeps that headless)
    autodoc_default_options:
      members: true
      undoc-members: true
      show-inheritance: true
    autodoc_member_order: bysource
    autodoc_typehints: description        # types in the parameter list, not in the signature
    autodoc_typehints_description_target: documented_params
    autodoc_typehints_format: short
    autodoc_preserve_defaults: true       # a default shows as written (DPI), not as its value
    autoclass_content: both               # a class's docstring and its __init__'s
    autodoc_inherit_docstrings: false     # not Gymnasium's docstrings for reset, step, render
    # Names imported only for type checking (``if TYPE_CHECKING:``) stay strings in the
    # annotations; these say which object each one is.
    autodoc_type_aliases:
      Rollout: quadlab.measure.rollout.Rollout
      RunConfig: quadlab.runs.config.RunConfig
      Clip: quadlab.studies.clips.Clip
      Figure: matplotlib.figure.Figure
      Axes: matplotlib.axes.Axes
      ArrayLike: numpy.typing.ArrayLike
    autosummary_generate: false           # the pages list their modules; no stub files
    viewcode_line_numbers: true
    # The book builds offline, so there is no intersphinx inventory of the standard library
    # or of the third-party packages the API names in its types and docstrings: such
    # references are left unlinked instead of failing the nitpicky build. Every name of
    # quadlab itself must resolve.
    nitpick_ignore_regex:
      - [py:.*, "(numpy|np|pandas|pd|scipy|matplotlib|torch|gymnasium|gym|mujoco|stable_baselines3|ray|ipywidgets|IPython)(\\..*)?"]
      # ... the same types where an annotation names them as imported (``Axes | None``)
      - [py:class, "Axes|Figure|ArrayLike|Path"]
      - [py:.*, "(pathlib|os|collections|typing|types|concurrent|subprocess|contextlib|json|datetime)(\\..*)?"]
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
