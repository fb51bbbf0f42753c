# Set-up and checks on a fresh machine: `make demo`, `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo test lint format bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Stamp files: reinstall only when pyproject.toml changes.
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/inspro budget --plot demo-budget.png
	$(BIN)/inspro drift --plot demo-drift.png

test: $(VENV)/.installed-test
	$(BIN)/ruff check inspro tests benchmarks
	$(BIN)/ruff format --check inspro tests benchmarks
	$(BIN)/mypy
	$(BIN)/python -m pytest

lint: $(VENV)/.installed-test
	$(BIN)/ruff check inspro tests benchmarks
	$(BIN)/ruff format --check inspro tests benchmarks
	$(BIN)/mypy

format: $(VENV)/.installed-test
	$(BIN)/ruff format inspro tests benchmarks
	$(BIN)/ruff check --fix inspro tests benchmarks

bench: $(VENV)/.installed-test
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	$(BIN)/python benchmarks/bench_schuler.py
	$(BIN)/python benchmarks/bench_local_level.py
	cd benchmarks && ../$(BIN)/python bench_budget.py
	$(BIN)/python benchmarks/bench_stochastic.py
	$(BIN)/python benchmarks/bench_aided.py
	$(BIN)/python benchmarks/bench_cli.py
	$(BIN)/python benchmarks/bench_aided_budget.py

clean:
	rm -rf $(VENV) demo-drift.png demo-budget.png .pytest_cache
