# contikin task runner. `make help` lists the targets.
SHELL := /bin/bash
.DEFAULT_GOAL := help
CARGO ?= cargo
NO_STD_TARGET := thumbv7em-none-eabihf

.PHONY: help setup demo test lint test-rust no-std doc bench

help: ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*## "}; {printf "  make %-10s %s\n", $$1, $$2}'

setup: ## install what the build needs: Rust components and the no_std target
	rustup component add rustfmt clippy
	rustup target add $(NO_STD_TARGET)

demo: ## the main job: reproduce the paper on its robot and print the tables
	$(CARGO) run --release -p contikin --example paper

lint: setup ## format check, clippy with -D warnings
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --all-features -- -D warnings

test-rust: ## cargo test over the workspace, every feature
	$(CARGO) test --workspace --all-features

no-std: setup ## build the core for a microcontroller (no_std, no heap)
	RUSTFLAGS="-D warnings" $(CARGO) build -p contikin --no-default-features --target $(NO_STD_TARGET)

doc: ## API docs, warnings are errors
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --all-features

test: lint test-rust no-std doc ## everything CI runs: lint, tests, no_std build, docs
	@echo "make test: all checks passed"

bench: ## criterion benchmarks (single core figures in README.md)
	$(CARGO) bench -p contikin-benches
