# contikin task runner. `make help` lists the targets.
SHELL := /bin/bash
.DEFAULT_GOAL := help
CARGO ?= cargo
NO_STD_TARGET := thumbv7em-none-eabihf

VENV := .venv
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
PYTHON ?= python3

.PHONY: help setup browser venv demo test lint test-rust test-python package-check fuzz rust-example no-std doc bench

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*## "}; {printf "  make %-10s %s\n", $$1, $$2}'

setup: ## install what the build needs: Rust components and the no_std target
	rustup component add rustfmt clippy
	rustup target add $(NO_STD_TARGET)

browser: ## Debian's chromium for the view's browser tests (Playwright drives it; no browser download)
	command -v chromium > /dev/null || ($(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q chromium)

venv: ## build the Python package into .venv (pip install ".[test]"; maturin compiles the core)
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	@echo "building the Python package (maturin compiles the Rust core in release mode: a few minutes on a fresh machine)"
	$(VENV)/bin/python -m pip install --progress-bar on ".[test]"

demo: venv ## the main job: the paper's robot, tables and PNG pictures in out/demo
	$(VENV)/bin/contikin demo --out out/demo

lint: setup ## format check, clippy with -D warnings
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --all-features -- -D warnings

test-rust: ## cargo test over the workspace, every feature
	$(CARGO) test --workspace --all-features

test-python: venv browser ## pytest, and the typed stubs checked against the binary
	$(VENV)/bin/python -m pytest
	cd $(VENV) && bin/python -m mypy.stubtest --ignore-disjoint-bases contikin._contikin
	$(VENV)/bin/python -m mypy python/contikin

no-std: setup ## build the core for a microcontroller (no_std, no heap)
	RUSTFLAGS="-D warnings" $(CARGO) build -p contikin --no-default-features --target $(NO_STD_TARGET)

doc: ## API docs, warnings are errors
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --all-features

package-check: venv ## release wheel into a fresh venv, used away from the source tree; sdist builds
	rm -rf target/package-check && mkdir -p target/package-check
	$(VENV)/bin/python -m pip install --quiet "maturin>=1.9,<2"
	$(VENV)/bin/maturin build --release --quiet --out target/package-check/wheels
	$(VENV)/bin/maturin sdist --out target/package-check/sdist
	$(PYTHON) -m venv target/package-check/venv
	target/package-check/venv/bin/python -m pip install --quiet target/package-check/wheels/*.whl
	cd /tmp && $(CURDIR)/target/package-check/venv/bin/python -c "import contikin, numpy; r = contikin.Robot.paper().ik([100, -100, 230]); assert r.converged, r; print('wheel OK:', contikin.__file__)"
	cd /tmp && $(CURDIR)/target/package-check/venv/bin/contikin ik 100 -100 230 --json > /dev/null

fuzz: ## cargo fuzz on servo-link's decoders, simulators and file parsers and the core's statics, 60 s each (needs nightly and cargo-fuzz)
	cd fuzz && for t in decoders maestro_sim ssc32_sim files statics; do cargo +nightly fuzz run $$t -- -max_total_time=60 || exit 1; done

rust-example: ## the Rust side of the main job: the paper reproduced from Rust
	$(CARGO) run --release -p contikin --example paper

test: lint test-rust no-std doc test-python package-check ## everything CI runs: lint, Rust and Python tests, no_std build, docs
	@echo "make test: all checks passed"

bench: venv ## criterion benchmarks, then benches/compare.py (numpy, scipy, Python vs Rust), compare_dynamics.py (PyElastica) and compare_sweep.py (Dask)
	$(CARGO) bench -p contikin-benches
	$(VENV)/bin/python -m pip install --quiet ".[test,bench]"
	$(VENV)/bin/python benches/compare.py
	$(VENV)/bin/python benches/compare_dynamics.py
	$(VENV)/bin/python benches/compare_sweep.py
	$(VENV)/bin/python benches/compare_view.py
