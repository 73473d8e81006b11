# The two commands of the README: `make run` (the main job) and `make test` (the suites, Rust
# and Python).
# Each first runs the idempotent set-up (scripts/setup.sh: .venv/ with SUMO, libsumo and
# libtorch from PyPI), so both work on a fresh machine with Rust and Python 3.11.

CARGO ?= cargo
# cargo-nextest runs each test in its own process (libsumo allows one simulation per
# process); where it is not installed, plain `cargo test` runs the suite one test at a time
# (its threaded harness would run the libsumo and process-counting tests together).
# `make test TEST_RUNNER=fallback` runs the fallback on any machine (CI does, once).
FALLBACK_RUNNER := test -- --test-threads=1
TEST_RUNNER ?= $(shell command -v cargo-nextest >/dev/null 2>&1 && echo "nextest run" || echo fallback)
ifeq ($(TEST_RUNNER),fallback)
override TEST_RUNNER := $(FALLBACK_RUNNER)
endif

# Cargo's build output (CI points CARGO_TARGET_DIR elsewhere); the Python tests run its cosim.
TARGET_DIR := $(or $(CARGO_TARGET_DIR),target)
# `make test PYTHON_TESTS=no` runs the Rust suite alone (CI's second, fallback run does).
PYTHON_TESTS ?= yes
# The suites' pools of saved traffic states, kept apart from the user's cache (CI points
# COSIM_CACHE_DIR at an empty folder of its own).
TEST_CACHE_DIR := $(or $(COSIM_CACHE_DIR),$(TARGET_DIR)/test-cache)

.PHONY: setup build run test python lint check nets clean

setup:
	@bash scripts/setup.sh

build: setup
	$(CARGO) build --release

# The main job: train attention-DQN on the roundabout, test it with the study's protocol and
# write the report (results/roundabout-attn-dqn-s1/).
run: build
	target/release/cosim check
	target/release/cosim run --net sumo_nets/roundabout.net.xml

# The Rust suite, then the Python package built into .venv/ (unoptimised, sharing the suite's
# build) and its pytest tests against the cosim binary the suite built.
test: setup
	COSIM_CACHE_DIR=$(TEST_CACHE_DIR) $(CARGO) $(TEST_RUNNER)
ifeq ($(PYTHON_TESTS),yes)
	PROFILE=dev bash scripts/python.sh
	COSIM_CACHE_DIR=$(TEST_CACHE_DIR) COSIM_BIN=$(TARGET_DIR)/debug/cosim .venv/bin/python -m pytest python/tests
endif

# The Python package (python/), optimised, installed into .venv/ with what its tests need.
python: setup
	bash scripts/python.sh

# Formatting and lints, as CI checks them.
lint: setup
	$(CARGO) fmt --all --check
	$(CARGO) clippy --all-targets -- -D warnings
	$(CARGO) clippy -p cosim-python -- -D warnings

check: setup
	$(CARGO) run --release -- check

# Rebuild sumo_nets/*.net.xml from their plain-XML sources.
nets: setup
	bash sumo_nets/build.sh

clean:
	$(CARGO) clean
