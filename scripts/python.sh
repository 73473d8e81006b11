#!/usr/bin/env bash
# The Python package into the project's .venv/ (after scripts/setup.sh): what its build and
# tests need (scripts/requirements-python.txt; stable-baselines3 and the libraries that
# `import torch` loads, without pip resolving torch's requirements again), then the package
# itself, built from python/ by maturin. PROFILE=dev builds the extension unoptimised (the
# tests: it shares the Rust suite's build artefacts); the default is release.
set -euo pipefail
cd "$(dirname "$0")/.."

venv=.venv
pip=("$venv/bin/python" -m pip --disable-pip-version-check --quiet)
stamp="$venv/.cosim-python-setup"
want=$(cat scripts/requirements-python.txt scripts/requirements-sb3.txt \
    scripts/requirements-torch-python.txt | sha256sum | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "python: installing gymnasium, pytest, maturin, stable-baselines3 and torch's libraries"
    "${pip[@]}" install -r scripts/requirements-python.txt -r scripts/requirements-torch-python.txt
    "${pip[@]}" install --no-deps -r scripts/requirements-sb3.txt
    echo "$want" > "$stamp"
fi

profile=${PROFILE:-release}
# maturin's build backend runs the maturin program from PATH.
export PATH="$PWD/$venv/bin:$PATH"
echo "python: building and installing the cosim package (python/, $profile profile)"
MATURIN_PEP517_ARGS="--profile $profile" \
    "${pip[@]}" install --no-build-isolation --force-reinstall --no-deps ./python
