# Set-up, demo and tests. Every target builds with the release profile only, so HiGHS (compiled
# from source by the highs-sys crate, ~3-5 min) is built once and reused by run, test and bench.

CARGO ?= cargo
SHELL := /bin/bash
export PATH := $(HOME)/.cargo/bin:$(PATH)

.PHONY: all deps build demo test lint fmt bench sample clean

all: build

# System packages HiGHS' build needs (cmake, a C++ compiler, make, the libclang bindgen loads), installed
# with apt only when missing. The check mirrors bindgen's own search: see scripts/deps.sh. There is no
# rustup fallback: the image ships cargo, and rustup's servers are not reachable from these machines.
deps:
	@scripts/deps.sh install

build: deps
	$(CARGO) build --release

# The main job: compare every supervisor of the built-in default scenario.
demo: build
	./target/release/hwb compare

test: deps
	$(CARGO) test --release

lint: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --all-targets -- -D warnings

fmt:
	$(CARGO) fmt --all

# Regenerates the committed sample report (reports/sample/, machine-dependent compute times included);
# `make demo` writes reports/paper_charging/, which is git-ignored, so a checkout stays clean.
sample: build
	./target/release/hwb compare --out reports/sample

bench: deps
	$(CARGO) bench

clean:
	$(CARGO) clean
