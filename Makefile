# The README's two commands: `make demo` and `make test`. Both create the venv when missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
BASE := $(VENV)/.teamsearch-base
STAMP := $(VENV)/.teamsearch-installed
PYTEST_WORKERS ?= 3

.PHONY: demo test test-fast lint typecheck unit bench clean

# What the demo needs: teamsearch and its figures (the base install and the viz extra).
$(BASE): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[viz]'
	touch $(BASE)

# Everything else: the dev extras (tests, lint, ROS, Dask, ...) and numba's on-disk cache of
# every kernel (`teamsearch warm-up`: a minute or more of compiling on a fresh install).
$(STAMP): $(BASE)
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	$(BIN)/teamsearch warm-up
	touch $(STAMP)

# The demo compiles only the kernels it needs before its result, the others after it.
demo: $(BASE)
	$(BIN)/teamsearch demo
	$(BIN)/teamsearch warm-up

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy

# One xdist group per test file (conftest.py; --dist loadgroup): a file's module fixtures are
# built once, and every ROS netns test is in the one group "ros", so two never run beside each
# other (the whole-README run, in its own namespace, is a group of its own). Three workers on
# two cores: the ROS tests spend most of their time waiting on real-time nodes, so a third
# worker fills the idle core (on an idle machine two workers kept 1.2 cores busy).
# Coverage: a summary, no threshold.
unit: $(STAMP)
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist loadgroup \
		--cov=teamsearch --cov-report=term:skip-covered

test: lint typecheck unit

# The inner loop: every test but the slow and the ROS ones, no coverage, no lint.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist loadgroup -m "not slow and not ros" -q

# Every benchmarks/bench_*.py (tens of minutes); BENCH_ARGS=--quick for their short variants,
# --write to also rebuild the tracked BENCHMARKS.md from their sections.
BENCH_ARGS ?=
bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py $(BENCH_ARGS)

clean:
	rm -rf $(VENV) runs .mypy_cache .ruff_cache .pytest_cache .coverage .coverage.*
