# Two commands do everything on a fresh machine:
#   make demo   plan the paper's scenario and simulate its case-4 encounter; summaries and figures in results/
#   make test   lint, cargo tests, build the extension, pytest
# Both create .venv and install what they need on first use.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
TOOLS := $(VENV)/.tools-installed

.PHONY: demo test lint test-rust test-python dev bench bench-python clean

$(TOOLS): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet "maturin>=1.9.4,<2" "numpy>=1.24" "scipy>=1.10" "matplotlib>=3.7" \
		"pytest>=8" "ruff>=0.6" "hypothesis>=6" "pymap3d>=3.0" "mypy>=1.10" \
		"dask[distributed]>=2024.1"
	touch $@

# Builds the Rust extension (release) and installs the package in editable mode, with the test-only
# panic probe (see rust/python.rs).
dev: $(TOOLS)
	MATURIN_PEP517_ARGS="--features panic-probe" $(BIN)/pip install --quiet --no-build-isolation -e .

demo: dev
	$(BIN)/uavpso plan --scenario paper --out results/paper
	$(BIN)/uavpso plan --scenario paper --mode paper --out results/paper-mode
	$(BIN)/uavpso simulate --scenario paper-case4 --out results/paper-case4
	@echo "summaries and figures are in results/"

lint: $(TOOLS)
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings
	$(BIN)/ruff check python tests benches
	$(BIN)/ruff format --check python tests benches

test-rust:
	cargo test

test-python: dev
	$(BIN)/python -m mypy.stubtest uavpso_rs._core --allowlist .stubtest-allowlist
	$(BIN)/pytest

test: lint test-rust test-python

bench:
	cargo bench --bench planner

bench-python: dev
	$(BIN)/python benches/bench_plan.py

clean:
	rm -rf $(VENV) target results
