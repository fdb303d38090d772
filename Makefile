# Quick start (fresh machine):  make main   |   make test
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup main test bench

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[robotics,plot,progress,test,nest,dev]'
	touch $(STAMP)

main: setup
	$(PY) -m robotics train rstdp --scenario scenario1 --perception height_band --seed 0 \
		--out runs/quickstart --force

test: setup
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

bench: setup
	$(PY) benchmarks/run_all.py
