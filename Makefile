# Bootstrap a local virtual environment, then run. `make demo` and `make test` work from a fresh clone.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-slow lint typecheck bench clean

# the solver kernels are compiled at install: a change to their sources rebuilds them
KERNELS := $(wildcard arrange/solver/*.pxd) arrange/solver/localsearch.py arrange/solver/flows.py arrange/solver/linalg.py arrange/solver/movegains.py

$(STAMP): pyproject.toml setup.py $(KERNELS)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	$(BIN)/python -m compileall -q arrange  # bytecode now, as a regular install does, so no run compiles sources
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/arrange chess

lint: $(STAMP)
	$(BIN)/ruff check arrange tests benchmarks scripts

typecheck: $(STAMP)
	$(BIN)/mypy arrange

test: lint typecheck
	$(BIN)/python -m pytest -q -n auto -m "not slow"

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -n auto -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/solver_table.py

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
