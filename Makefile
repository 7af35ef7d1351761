# Two set-up commands for a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench bench-soak bench-all lint venv clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip setuptools wheel

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/fusionodom demo --out demo_out --force

test: $(STAMP)
	$(BIN)/python -m pytest -q

# Performance benchmarks (< 10 min) -> docs/performance.md, checked against benchmarks/baseline.json.
bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

# One hour of scans through the pipeline (memory flat?): ~30-60 min on 2 cores; then the page.
bench-soak: $(STAMP)
	$(BIN)/python benchmarks/bench_soak.py --json benchmarks/results/soak.json
	$(BIN)/python benchmarks/run_all.py --page-only

# bench plus the older estimator/fuser/simulator/accuracy benchmarks (docs/results.md).
bench-all: $(STAMP)
	$(BIN)/python benchmarks/run_all.py --with-legacy

lint: $(STAMP)
	$(BIN)/ruff check fusionodom tests examples benchmarks

clean:
	rm -rf $(VENV) demo_out
