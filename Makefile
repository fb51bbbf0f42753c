# Set-up and checks on a fresh machine: `make demo`, `make test`; `make docs` the site.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
# installs follow the lock (requirements/lock.txt); `make test-latest` drops it
INSTALL_FLAGS ?= -c requirements/lock.txt
# uv installs the environment (~15 s from a fresh clone against pip's ~70 s: it resolves and
# unpacks in parallel); the bytecode compiled at install, as pip does (this machine sets
# PYTHONDONTWRITEBYTECODE: without it every process would compile the packages' sources)
UV_VERSION ?= 0.13.15
INSTALL = $(BIN)/uv pip install --quiet --compile-bytecode --python $(BIN)/python
export NO_MKDOCS_2_WARNING := 1

.PHONY: demo test test-latest docs figures lock lint format bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(BIN)/uv: | $(BIN)/python
	$(BIN)/python -m pip install --quiet uv==$(UV_VERSION)

# Stamp files: reinstall only when pyproject.toml changes.
$(VENV)/.installed: pyproject.toml requirements/lock.txt | $(BIN)/uv
	$(INSTALL) $(INSTALL_FLAGS) -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml requirements/lock.txt | $(BIN)/uv
	$(INSTALL) $(INSTALL_FLAGS) -e '.[test,docs]'
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/inspro budget --plot demo-budget.png
	$(BIN)/inspro drift --plot demo-drift.png

test: $(VENV)/.installed-test
	$(BIN)/ruff check inspro tests benchmarks
	$(BIN)/ruff format --check inspro tests benchmarks
	@# mypy (one core, ~17 s from a clean clone) beside the suite; its report after pytest's.
	@# The suite keeps bytecode (__pycache__, ignored by git) even where the environment says
	@# PYTHONDONTWRITEBYTECODE: without it each worker re-compiles inspro and re-rewrites
	@# the test modules' asserts (collection 6.2-7.0 s -> 4.4-4.8 s), each kernel and CLI
	@# subprocess compiles inspro again
	report=$$(mktemp); $(BIN)/mypy > $$report 2>&1 & pid=$$!; \
	  env -u PYTHONDONTWRITEBYTECODE $(BIN)/python -m pytest; status=$$?; \
	  wait $$pid; typed=$$?; cat $$report; rm -f $$report; \
	  test $$status -eq 0 && test $$typed -eq 0
	@# strict, not --quiet: --quiet drops the warnings that strict counts (a docstring's)
	$(BIN)/mkdocs build --strict  # the notebooks' executed copies come from pytest

# the site, strict (a broken link or reference is an error), into site/, then served on
# this machine only (search needs a server: a browser runs it only there; DOCS_PORT=0 or
# NO_SERVE=1 builds only). Formulas and pages work offline from file:// too.
DOCS_PORT ?= 8000
docs: $(VENV)/.installed-test
	$(BIN)/mkdocs build --strict
	@if [ -z "$(NO_SERVE)" ] && [ "$(DOCS_PORT)" != "0" ]; then \
	  echo "the site: http://127.0.0.1:$(DOCS_PORT)/ (Ctrl-C stops; NO_SERVE=1 builds only)"; \
	  $(BIN)/python -m http.server $(DOCS_PORT) --bind 127.0.0.1 --directory site; fi

# every committed figure (docs/*.png) redrawn by its command, and docs/figures.json (what
# each was drawn from: tests/test_figures.py fails when one is older than its inputs);
# FIGURES="cruise-budget.png allan.png" redraws those only (~10 s each, a design 1 min)
figures: $(VENV)/.installed-test
	$(BIN)/python tests/figure_commands.py $(FIGURES)

# the same checks against the newest releases of every dependency (a venv of its own)
test-latest:
	rm -f .venv-latest/.installed-test
	$(MAKE) test VENV=.venv-latest INSTALL_FLAGS="--upgrade"

# refresh the lock: the newest releases in a fresh venv, frozen (then run `make test`)
lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e '.[test,docs,bench]'
	( sed -n '/^#/p' requirements/lock.txt; .venv-lock/bin/python -m pip freeze --exclude-editable ) > requirements/lock.txt.part
	mv requirements/lock.txt.part requirements/lock.txt
	rm -rf .venv-lock

lint: $(VENV)/.installed-test
	$(BIN)/ruff check inspro tests benchmarks
	$(BIN)/ruff format --check inspro tests benchmarks
	$(BIN)/mypy

format: $(VENV)/.installed-test
	$(BIN)/ruff format inspro tests benchmarks
	$(BIN)/ruff check --fix inspro tests benchmarks

bench: $(VENV)/.installed-test
	$(INSTALL) $(INSTALL_FLAGS) -e '.[test,bench]'
	$(BIN)/python benchmarks/bench_schuler.py
	$(BIN)/python benchmarks/bench_local_level.py
	cd benchmarks && ../$(BIN)/python bench_budget.py
	$(BIN)/python benchmarks/bench_stochastic.py
	$(BIN)/python benchmarks/bench_aided.py
	$(BIN)/python benchmarks/bench_cli.py
	$(BIN)/python benchmarks/bench_aided_budget.py
	$(BIN)/python benchmarks/bench_allan.py

clean:
	rm -rf $(VENV) .venv-latest demo-drift.png demo-budget.png .pytest_cache site docs/notebooks
