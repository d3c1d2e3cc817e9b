# dgrasp: `make reproduce` regenerates results/, `make test` runs the suite; both bootstrap .venv.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DGRASP := $(BIN)/dgrasp
NO_PYBULLET := tests/no_pybullet  # its sitecustomize.py makes `import pybullet` fail in every process
# Worker processes of `make reproduce`: every core by default, one thread each (OPENBLAS/OMP below).
WORKERS ?= $(shell nproc 2>/dev/null || echo 1)
BACKEND ?= local
SCHEDULER ?=

export MPLBACKEND := Agg
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export PYTHONHASHSEED := 0

.DEFAULT_GOAL := help
.PHONY: help venv test test-fast lint format reproduce reproduce-all reproduce-full bench docs clean

help: ## Show this help
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*## "}; {printf "  %-12s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e ".[dev]"
	@touch $(STAMP)

venv: $(STAMP) ## Create .venv and install dgrasp with its dev tools (skipped when up to date)

test: $(STAMP) ## Run the whole test suite: the tests that need no simulator (pybullet blocked), then the simulation
	PYTHONPATH=$(NO_PYBULLET) $(BIN)/python -m pytest -m "not sim"
	$(BIN)/python -m pytest -m sim

test-fast: $(STAMP) ## Run only the tests that need no simulator, with pybullet blocked from import
	PYTHONPATH=$(NO_PYBULLET) $(BIN)/python -m pytest -m "not sim"

lint: $(STAMP) ## ruff check and format check
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP) ## Apply ruff's formatting and safe fixes
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

reproduce: $(STAMP) ## The paper's figures and the headline settings into results/ (tier paper of experiments/studies.yaml)
	$(BIN)/python -m dgrasp.reproduce --tier paper --workers $(WORKERS)

reproduce-all: $(STAMP) ## Every study of experiments/studies.yaml into results/, then the figures and results/README.md
	$(BIN)/python -m dgrasp.reproduce --tier all --workers $(WORKERS)

reproduce-full: $(STAMP) ## The headline settings, 500 trials per controller, on all cores (BACKEND=dask SCHEDULER=ADDR)
	$(BIN)/python -m dgrasp.reproduce --tier full --backend $(BACKEND) $(if $(SCHEDULER),--scheduler $(SCHEDULER))

bench: $(STAMP) ## Benchmarks: print a table and write bench.csv
	$(BIN)/python -m bench

docs: $(STAMP) ## Regenerate the generated blocks of README.md and docs/spec.md from the code
	$(BIN)/python -m dgrasp.cli.docs

clean: ## Remove the venv, caches and scratch outputs (keeps committed results/)
	rm -rf $(VENV) .pytest_cache .ruff_cache build *.egg-info bench.csv
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
