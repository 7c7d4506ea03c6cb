# Set-up, demo and tests. Every target builds with the release profile only, so HiGHS (compiled
# from source by the highs-sys crate, ~3-5 min) is built once and reused by run, test and bench.

CARGO ?= cargo
SHELL := /bin/bash
export PATH := $(HOME)/.cargo/bin:$(PATH)

.PHONY: all deps build demo test lint fmt bench sample clean

all: build

# Debian packages HiGHS' build needs (cmake, a C++ compiler, libclang for bindgen), installed
# with apt only when missing; and a Rust toolchain via rustup when cargo is absent.
deps:
	@missing=""; \
	command -v cmake >/dev/null 2>&1 || missing="$$missing cmake"; \
	command -v g++ >/dev/null 2>&1 || missing="$$missing g++"; \
	command -v make >/dev/null 2>&1 || missing="$$missing make"; \
	ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1 || ls /usr/lib/*/libclang*.so* >/dev/null 2>&1 || missing="$$missing libclang-dev clang"; \
	command -v $(CARGO) >/dev/null 2>&1 || missing="$$missing curl ca-certificates"; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	fi; \
	if ! command -v $(CARGO) >/dev/null 2>&1; then \
	  curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal; \
	fi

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

bench: deps
	$(CARGO) bench

clean:
	$(CARGO) clean
