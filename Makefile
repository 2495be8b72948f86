# quadlab: build, test and check the library and its executable book.
#
#   make test           the one test command (CI runs exactly this, through .ci/run)
#   make lint           ruff (lint and format), mypy on the core layers, the import layers
#   make book           full build of the book into _build/html (every page re-executed)
#   make book-student   the same without the exercise solutions, into _build/student/html
#   make browser-check  open every built chapter in headless Chromium and check it
#   make lab            open the chapters in JupyterLab, with this environment's kernel
#   make grade          grade the assignments (book/assignments; see there)
#   make clean          remove _build
#
# On a fresh machine only python3.11 (or python3) and make are needed: the first target
# that needs the environment creates .venv from requirements.txt (the one source of
# versions) and installs quadlab into it in editable mode.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help
.DELETE_ON_ERROR:

# Headless MuJoCo rendering (Mesa software EGL); must be set before mujoco is imported.
MUJOCO_GL ?= egl
export MUJOCO_GL
# Do not export MPLBACKEND=Agg here: notebook kernels inherit it and would then drop every
# inline figure (plt.show() does nothing under Agg); an inherited one is dropped too.
unexport MPLBACKEND

VENV      := .venv
PY        := $(VENV)/bin/python
JB        := $(VENV)/bin/jupyter-book
STAMP     := $(VENV)/.installed
BUILD_DIR := _build
HTML_DIR  := $(BUILD_DIR)/html
BOOTSTRAP_PYTHON := $(shell command -v python3.11 2>/dev/null || command -v python3 2>/dev/null)

# apt-get needs root; use sudo when we are not root.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
JB_FLAGS := -W -n --keep-going --all

.PHONY: help env web-assets lab test book-checks lint unit-tests grade grade-solutions nbval book book-quick book-student browser-deps browser-check lab-check clean

help:
	@echo "make test | lint | book | book-student | lab | grade | browser-check | clean   (see the Makefile header)"

# ---------------------------------------------------------------- environment
$(STAMP): requirements.txt pyproject.toml
	@if [ ! -x "$(PY)" ]; then \
	  if [ -z "$(BOOTSTRAP_PYTHON)" ]; then echo "error: need python3.11 (or python3) on PATH" >&2; exit 1; fi; \
	  echo "creating $(VENV) with $(BOOTSTRAP_PYTHON)"; \
	  "$(BOOTSTRAP_PYTHON)" -m venv $(VENV); \
	fi
	$(PY) -m pip install -r requirements.txt
	$(PY) -m pip install -e . --no-deps
	touch $@

env: $(STAMP)

# The book's JavaScript (MathJax, RequireJS, the widget manager), pinned and unpacked into
# book/_static/offline so the built book reads offline; see scripts/fetch_web_assets.py.
WEB_ASSETS := book/_static/offline/assets.json
$(WEB_ASSETS): scripts/fetch_web_assets.py | $(STAMP)
	$(PY) scripts/fetch_web_assets.py

web-assets: $(WEB_ASSETS)

# The policies the book's live players run (book/_static/player; ignored by git): the seed-0
# runs of quadlab.web.export.PLAYER_CONDITIONS, exported again only when the manifest of a
# seed-0 run, the exporter or the body it exports (quadlab/sim) changed. Written in _build,
# then moved in, so a failed export leaves the old set whole.
PLAYER_POLICIES := book/_static/player/policies/index.js
$(PLAYER_POLICIES): $(wildcard results/*-s0-*/manifest.json) quadlab/web/export.py $(wildcard quadlab/sim/*.py quadlab/sim/assets/*) | $(STAMP)
	rm -rf $(BUILD_DIR)/player-policies && mkdir -p $(BUILD_DIR)
	$(PY) -m quadlab.cli export-web --player-set --results results -o $(BUILD_DIR)/player-policies > /dev/null
	rm -rf $(@D)
	mv $(BUILD_DIR)/player-policies $(@D)
	@echo "exported $$(ls $(@D) | grep -vc '^index.js$$') policies for the book's players into $(@D)"

.PHONY: player-policies
player-policies: $(PLAYER_POLICIES)

# ---------------------------------------------------------------- tests
# The one test command. Every step must pass; make stops at the first that fails
# (pytest's exit code 5, "no tests collected", is a failure too). Each chapter is executed
# once, by the quick build (nbval, which ran them all a second time, is its own target now:
# its exact-output cells each assert what they print). Two single-threaded streams share the
# two cores: the unit tests on one, the quick build and its browser and JupyterLab checks on
# the other (about the same length); each stream's output is printed whole when it ends.
test: $(STAMP) browser-deps
	$(MAKE) lint
	$(MAKE) -j2 --output-sync=target unit-tests book-checks

# The book's stream of make test: the quick build, then the checks of its pages and of a
# chapter in JupyterLab, one after the other.
book-checks: $(STAMP) browser-deps
	$(MAKE) book-quick
	$(MAKE) browser-check
	$(MAKE) lab-check

# Style and structure: ruff's lint rules and formatter, mypy on the core layers (util, sim,
# measure, runs), and the layer order of [tool.importlinter] (all configured in pyproject.toml).
LINTED := quadlab tests scripts book/assignments/grade.py book/findings.py book/chapters book/_ext
lint: $(STAMP)
	$(VENV)/bin/ruff check $(LINTED)
	$(VENV)/bin/ruff format --check $(LINTED)
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports

unit-tests: $(STAMP)
	QUADLAB_QUICK=1 MUJOCO_GL=$(MUJOCO_GL) $(PY) -m pytest tests

# nbval-lax: every cell must run; outputs are compared only for cells whose first line
# is "# NBVAL_CHECK_OUTPUT".
nbval: $(STAMP)
	QUADLAB_QUICK=1 MUJOCO_GL=$(MUJOCO_GL) $(PY) -m pytest --nbval-lax --nbval-current-env -p no:cacheprovider book/*.ipynb

# ---------------------------------------------------------------- JupyterLab
# Quick mode unless QUADLAB_QUICK is set otherwise: every chapter runs in a minute or two.
LAB_FLAGS ?= $(shell [ "$$(id -u)" = 0 ] && echo --allow-root)
lab: $(STAMP)
	cd book && QUADLAB_QUICK=$${QUADLAB_QUICK:-1} MUJOCO_GL=$(MUJOCO_GL) ../$(VENV)/bin/jupyter lab $(LAB_FLAGS) 01_introduction.ipynb

# ---------------------------------------------------------------- assignments
# make grade                 grade the templates, or students' copies: make grade NOTEBOOKS="a1.ipynb ..."
#                            (prints "a1_energy: 3/8 checks pass" and why each failing check fails)
# make grade-solutions       the instructor's solutions: every check must pass (make test grades them in-process, tests/test_assignments.py)
NOTEBOOKS ?=
grade: $(STAMP)
	MUJOCO_GL=$(MUJOCO_GL) $(PY) book/assignments/grade.py $(NOTEBOOKS)

grade-solutions: $(STAMP)
	MUJOCO_GL=$(MUJOCO_GL) $(PY) book/assignments/grade.py --solutions

# ---------------------------------------------------------------- book
# Full build: chapters read the shipped results and run the longer live demos.
# QUADLAB_BOOK_BUILD=1 makes the prose guards (quadlab.util.prose) fail the build.
book: $(STAMP) $(WEB_ASSETS) $(PLAYER_POLICIES)
	QUADLAB_BOOK_BUILD=1 QUADLAB_QUICK=0 $(JB) build . $(JB_FLAGS)

# Quick build (used by make test): every budget shrunk through QUADLAB_QUICK=1.
book-quick: $(STAMP) $(WEB_ASSETS) $(PLAYER_POLICIES)
	QUADLAB_BOOK_BUILD=1 QUADLAB_QUICK=1 $(JB) build . $(JB_FLAGS)

# Student edition: built from a copy of the sources with every solution block removed, so
# neither the pages nor the notebooks they offer hold one (scripts/student_edition.py).
book-student: $(STAMP) $(WEB_ASSETS) $(PLAYER_POLICIES)
	QUADLAB_BOOK_BUILD=1 QUADLAB_QUICK=$${QUADLAB_QUICK:-0} $(PY) scripts/student_edition.py

browser-deps:
	@if [ ! -x /usr/bin/chromium ] || [ ! -x /usr/bin/chromedriver ]; then \
	  echo "installing Debian chromium and chromium-driver"; \
	  $(SUDO) apt-get update; \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y --no-install-recommends chromium chromium-driver; \
	fi

# ... and a page whose markup broke (tests/data/broken_page) must fail it for each fault.
BROKEN_PAGE_FAULTS := "raw MyST printed as text" "a code block shows MyST roles" "no reading-time line" "the players did not start" "px tall at 1280 px"
browser-check: $(STAMP) browser-deps
	$(PY) scripts/browser_check.py $(HTML_DIR)
	@rc=0; out=$$($(PY) scripts/browser_check.py tests/data/broken_page --page book/09_broken.html) || rc=$$?; \
	  if [ $$rc -ne 1 ]; then echo "$$out"; echo "browser check: the broken page gave exit $$rc, expected 1" >&2; exit 1; fi; \
	  for fault in $(BROKEN_PAGE_FAULTS); do \
	    if ! grep -q "$$fault" <<< "$$out"; then echo "$$out"; echo "browser check missed: $$fault" >&2; exit 1; fi; \
	  done; \
	  echo "browser check: the broken page fails it for each of its five faults, as it must"

# JupyterLab in a real browser (scripts/lab_check.py): chapter 2's MyST renders, its cells run,
# its slider moves the plot. The check must fail on tests/data/lab_broken.ipynb, run without the
# MyST renderer, and for each of its three faults: raw MyST, a slider that changes nothing, an error.
LAB_BROKEN_FAULTS := "raw MyST shows as text" "output did not change" "ended with RuntimeError"
lab-check: $(STAMP) browser-deps
	$(PY) scripts/lab_check.py book/02_quadruped.ipynb
	@rc=0; out=$$($(PY) scripts/lab_check.py tests/data/lab_broken.ipynb --without-myst) || rc=$$?; \
	  if [ $$rc -ne 1 ]; then echo "$$out"; echo "lab check: the broken notebook gave exit $$rc, expected 1" >&2; exit 1; fi; \
	  for fault in $(LAB_BROKEN_FAULTS); do \
	    if ! grep -q "FAIL: .*$$fault" <<< "$$out"; then echo "$$out"; echo "lab check missed: $$fault" >&2; exit 1; fi; \
	  done; \
	  echo "lab check: the broken notebook fails it for each of its three faults, as it must"

clean:
	rm -rf $(BUILD_DIR)

# ---------------------------------------------------------------- benchmarks
# Kept in the repository; targets in quadlab/bench.py (env step <= 1.3x raw MuJoCo;
# the sweep pool >= 1.6x one SB3 process on 2 cores).
.PHONY: bench-env bench-train bench-learn
bench-env: $(STAMP)
	$(PY) -m quadlab.bench env

bench-train: $(STAMP)
	$(PY) -m quadlab.bench train

# SAC and PPO side by side, one process each, 5 minutes of wall time each (gallop, speed 3).
bench-learn: $(STAMP)
	$(PY) -m quadlab.bench learn --seconds 300
