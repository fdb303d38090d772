# Quick start (fresh machine):  make main   |   make test
# make main installs the robotics extra (no torch); make test every extra, torch included.
# Outside a workplace that provides torch's CPU wheel, add its index for the small CPU build
# (the default torch wheel on PyPI is a multi-GB CUDA build):
#   make test TORCH_INDEX=https://download.pytorch.org/whl/cpu
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
TORCH_INDEX ?=
# pytest processes of make test (pytest-xdist, a whole file per process: module fixtures)
TEST_WORKERS ?= 2
MAIN_EXTRAS := robotics
TEST_EXTRAS := robotics,fcn,dqn,plot,progress,test,nest,dev,docs,ray
MAIN_STAMP := $(VENV)/.installed-main
TEST_STAMP := $(VENV)/.installed-test

.PHONY: setup setup-test main test docs bench browser

setup: $(MAIN_STAMP)

setup-test: $(TEST_STAMP)

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

$(MAIN_STAMP): pyproject.toml | $(VENV)/bin/python
	$(PIP) install --quiet -e '.[$(MAIN_EXTRAS)]'
	touch $@

$(TEST_STAMP): pyproject.toml $(MAIN_STAMP)
	$(if $(TORCH_INDEX),$(PIP) install --quiet torch==2.13.0 --index-url $(TORCH_INDEX))
	$(PIP) install --quiet -e '.[$(TEST_EXTRAS)]'
	touch $@

main: setup
	$(PY) -m robotics train rstdp --scenario scenario1 --perception height_band --seed 0 \
		--out runs/quickstart --force

test: setup-test
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

docs: setup-test
	rm -rf docs/_build docs/_autosummary docs/auto_examples docs/sg_execution_times.rst
	$(PY) -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "documentation in docs/_build/html/index.html"

bench: setup-test
	$(PY) benchmarks/run_all.py

# Chromium for the report's browser test (Debian's package; needs root). Best effort: without a
# browser that test skips and the report's HTML is still checked.
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  timeout 900 sh -c 'apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1 \
	    || (apt-get update -q >/dev/null 2>&1 && \
	        apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1)' || \
	  echo "Chromium could not be installed: the report's browser test will skip"
