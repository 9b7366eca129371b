# Two commands do everything on a fresh machine:
#   make demo   plan the paper's scenario and simulate its case-4 encounter; summaries and figures in results/
#   make test   lint, cargo tests, build the extension, pytest, and each fuzz target for FUZZ_SECONDS
# Both create .venv and install what they need on first use.

PYTHON ?= python3
SHELL := /bin/bash
VENV := .venv
BIN := $(VENV)/bin
TOOLS := $(VENV)/.tools-installed

.PHONY: demo test lint test-rust test-python fuzz fuzz-rust fuzz-python dev bench bench-python clean

# Seconds per fuzz target in `make test` (longer runs: `make fuzz FUZZ_SECONDS=600`).
FUZZ_SECONDS ?= 60
# A fixed mutation seed makes CI's short runs repeat the explored sequence (FUZZ_SEED=0: random).
FUZZ_SEED ?= 1
CARGO_FUZZ_VERSION := 0.13.2
RUST_FUZZ_TARGETS := world cost plan fillet
PYTHON_FUZZ_TARGETS := scenario_file constructors

$(TOOLS): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet "maturin>=1.9.4,<2" "numpy>=1.24" "scipy>=1.10" "matplotlib>=3.7" \
		"pytest>=8" "ruff>=0.6" "hypothesis>=6" "pymap3d>=3.0" "mypy>=1.10" \
		"dask[distributed]>=2024.1" "atheris>=2.3" "filterpy>=1.4.5" "shapely>=2.0" \
		"rasterio>=1.4" "pyproj>=3.6" "pymavlink>=2.4" "mavsdk>=4.1" "jsbsim>=1.2"
	touch $@

# Builds the Rust extension (release) and installs the package in editable mode, with the test-only
# panic probe (see rust/python.rs).
dev: $(TOOLS)
	MATURIN_PEP517_ARGS="--features panic-probe" $(BIN)/pip install --quiet --no-build-isolation -e .

# Every command is seeded, so the demo is the same run every time. The paper's algorithm as written
# is shown for what it is: its result is printed even when infeasible or long (`uavpso plan` exits
# with 3 then, for scripts), without failing the demo.
demo: dev
	$(BIN)/uavpso plan --scenario paper --seed 1 --out results/paper
	$(BIN)/uavpso plan --scenario paper --mode paper --seed 1 --out results/paper-mode \
		|| echo "(the paper's mode: no feasible path with this seed; exit status $$?)"
	$(BIN)/uavpso simulate --scenario paper-case4 --seed 1 --out results/paper-case4
	@echo "summaries and figures are in results/"

lint: $(TOOLS)
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings
	$(BIN)/ruff check python tests benches fuzz
	$(BIN)/ruff format --check python tests benches fuzz

test-rust:
	cargo test

test-python: dev
	$(BIN)/python -m mypy.stubtest uavpso_rs._core --allowlist .stubtest-allowlist
	$(BIN)/pytest

# Each target starts from its corpus in the repository; new inputs go to a scratch folder, so a run
# never changes the checkout. A finding fails the run and leaves its input under fuzz/artifacts/.
fuzz-rust:
	command -v cargo-fuzz >/dev/null || cargo install --quiet --locked cargo-fuzz@$(CARGO_FUZZ_VERSION)
	cd fuzz && cargo fuzz build --sanitizer none -O
	cd fuzz && for t in $(RUST_FUZZ_TARGETS); do \
		scratch=$$(mktemp -d) && \
		cargo fuzz run --sanitizer none -O $$t $$scratch corpus/$$t -- \
			-max_total_time=$(FUZZ_SECONDS) -seed=$(FUZZ_SEED) -max_len=512 -print_final_stats=1 2>&1 | grep -E "^(stat::|Done)|panicked|ERROR" ; \
		test $${PIPESTATUS[0]} -eq 0 || exit 1; rm -rf $$scratch; done

fuzz-python: dev
	mkdir -p fuzz/artifacts
	for t in $(PYTHON_FUZZ_TARGETS); do \
		scratch=$$(mktemp -d) && \
		$(BIN)/python fuzz/atheris/fuzz_$$t.py $$scratch fuzz/atheris/corpus/$$t -max_total_time=$(FUZZ_SECONDS) \
			-seed=$(FUZZ_SEED) -artifact_prefix=fuzz/artifacts/ -print_final_stats=1 2>&1 | grep -E "^(stat::|Done)|Uncaught|ERROR" ; \
		test $${PIPESTATUS[0]} -eq 0 || exit 1; rm -rf $$scratch; done

fuzz: fuzz-rust fuzz-python

test: lint test-rust test-python fuzz

bench:
	cargo bench --bench planner

bench-python: dev
	$(BIN)/python benches/bench_plan.py

clean:
	rm -rf $(VENV) target results
