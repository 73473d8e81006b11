#!/usr/bin/env bash
# The one set-up step: a project-local virtual environment (.venv/) with SUMO, libsumo,
# SUMO's Python client and libtorch, all from PyPI. Idempotent: when .venv already holds
# exactly these requirements it does nothing.
set -euo pipefail
cd "$(dirname "$0")/.."

python=${PYTHON:-python3.11}
venv=.venv
stamp="$venv/.cosim-setup"
want=$(cat scripts/requirements.txt scripts/requirements-libtorch.txt | sha256sum | cut -d' ' -f1)

if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    exit 0
fi

if ! command -v "$python" >/dev/null 2>&1; then
    echo "setup: $python not found; cosim needs CPython 3.11 (libsumo ships a cp311 module)." >&2
    echo "       Install it, or point PYTHON at a python3.11 binary." >&2
    exit 1
fi
if [ ! -x "$venv/bin/python" ]; then
    echo "setup: creating $venv with $python"
    "$python" -m venv "$venv"
fi
pip=("$venv/bin/python" -m pip --disable-pip-version-check --quiet)
echo "setup: installing SUMO 1.28.0, libsumo, traci, sumolib"
"${pip[@]}" install -r scripts/requirements.txt
echo "setup: installing libtorch 2.15.0 (torch wheel without its CUDA stack)"
"${pip[@]}" install --no-deps -r scripts/requirements-libtorch.txt
echo "$want" > "$stamp"
echo "setup: done"
