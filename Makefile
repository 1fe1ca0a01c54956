# The README's two commands: `make demo` and `make test`. Both create the venv when missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.teamsearch-installed
PYTEST_WORKERS ?= 2

.PHONY: demo test lint typecheck unit bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	$(BIN)/teamsearch warm-up
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/teamsearch demo

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy

# One file per xdist worker (--dist loadfile): a file's module fixtures are built once, and the
# ROS node tests (one file) never run beside each other. Coverage: a summary, no threshold.
unit: $(STAMP)
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist loadfile \
		--cov=teamsearch --cov-report=term:skip-covered

test: lint typecheck unit

# Every benchmarks/bench_*.py (tens of minutes); BENCH_ARGS=--quick for their short variants,
# --write to also rebuild the tracked BENCHMARKS.md from their sections.
BENCH_ARGS ?=
bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py $(BENCH_ARGS)

clean:
	rm -rf $(VENV) runs .mypy_cache .ruff_cache .pytest_cache .coverage .coverage.*
