# The two commands of the README: `make run` (the main job) and `make test` (the suite).
# Each first runs the idempotent set-up (scripts/setup.sh: .venv/ with SUMO, libsumo and
# libtorch from PyPI), so both work on a fresh machine with Rust and Python 3.11.

CARGO ?= cargo
# cargo-nextest runs each test in its own process (libsumo allows one simulation per
# process); plain `cargo test` is the fallback where it is not installed.
TEST_RUNNER := $(shell command -v cargo-nextest >/dev/null 2>&1 && echo "nextest run" || echo test)

.PHONY: setup build run test check nets clean

setup:
	@bash scripts/setup.sh

build: setup
	$(CARGO) build --release

# The main job: train attention-DQN on the roundabout, test it with the study's protocol and
# write the report (results/roundabout-attn-dqn-s1/).
run: build
	target/release/cosim check
	target/release/cosim run --net sumo_nets/roundabout.net.xml

test: setup
	$(CARGO) $(TEST_RUNNER)

check: setup
	$(CARGO) run --release -- check

# Rebuild sumo_nets/*.net.xml from their plain-XML sources.
nets: setup
	bash sumo_nets/build.sh

clean:
	$(CARGO) clean
