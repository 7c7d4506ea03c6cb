# Set-up, demo and tests. Every target builds with the release profile only, so HiGHS (compiled
# from source by the highs-sys crate, ~3-5 min) is built once and reused by run, test and bench.

CARGO ?= cargo
SHELL := /bin/bash
export PATH := $(HOME)/.cargo/bin:$(PATH)

.PHONY: all deps build demo test pytest slurm-test lint fmt bench sample clean

# The Python package's virtual environment (git-ignored, created once and reused while its
# requirements are unchanged): maturin, pytest, and Hercules 2.2 + hycon 0.8 from PyPI.
PYTHON ?= python3
VENV := $(CURDIR)/.venv

all: build

# System packages HiGHS' build needs (cmake, a C++ compiler, make, the libclang bindgen loads), installed
# with apt only when missing. The check mirrors bindgen's own search: see scripts/deps.sh. There is no
# rustup fallback: the image ships cargo, and rustup's servers are not reachable from these machines.
deps:
	@scripts/deps.sh install

# `--workspace` everywhere: the binary, the tests, the benches and the Python module then resolve
# their dependencies' features alike, so nothing (HiGHS, parquet, nalgebra) is compiled twice.
build: deps
	$(CARGO) build --release --workspace

# The main job: compare every supervisor of the built-in default scenario.
demo: build
	./target/release/hwb compare

test: deps
	$(CARGO) test --release --workspace
	$(MAKE) pytest

# Builds the extension module into the venv (`maturin develop`, the release profile: the
# workbench's artifacts, HiGHS included, are reused) and runs the Python tests.
pytest: $(VENV)/.ready
	test -x target/release/hwb || $(CARGO) build --release --workspace
	cd python && VIRTUAL_ENV=$(VENV) PATH=$(VENV)/bin:$(PATH) $(VENV)/bin/maturin develop --release --quiet
	$(VENV)/bin/python -m pytest -q python/tests

$(VENV)/.ready: python/requirements-test.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -r python/requirements-test.txt
	touch $@

# A real single-node Slurm on this machine (installs slurm-wlm and munge with apt when missing):
# the README's job array of sweep shards and its merge job, checked byte for byte against the
# unsharded sweep; the daemons it starts are stopped at the end.
slurm-test: build
	scripts/slurm_test.sh

lint: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --all-targets -- -D warnings
	$(CARGO) clippy --release -p hwb-python -- -D warnings

fmt:
	$(CARGO) fmt --all

# Regenerates the committed sample report (reports/sample/, machine-dependent compute times included);
# `make demo` writes reports/paper_charging/, which is git-ignored, so a checkout stays clean.
sample: build
	./target/release/hwb compare --out reports/sample

bench: deps
	$(CARGO) bench --workspace

clean:
	$(CARGO) clean
