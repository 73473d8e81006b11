"""Shared fixtures of the Python package's tests. They run against a real SUMO (the set-up's
eclipse-sumo wheel): a missing SUMO fails the session, it never skips."""

import os
import subprocess
from pathlib import Path

import pytest

import cosim
from cosim import _native

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session", autouse=True)
def sumo_is_there():
    cosim.env.default_backend()  # points SUMO_HOME at the eclipse-sumo wheel
    missing = _native.backend_unavailable("traci")
    assert missing is None, f"the Python tests need SUMO: {missing}"


@pytest.fixture(scope="session")
def cosim_binary() -> Path:
    """The cosim CLI that `make test` built (COSIM_BIN), for side-by-side runs."""
    path = Path(os.environ.get("COSIM_BIN", REPO / "target" / "debug" / "cosim"))
    assert path.is_file(), f"{path}: no cosim binary; run the tests with `make test`"
    return path


def children(pid: int) -> list:
    """Every process below `pid` (its descendants), as (pid, command name)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        name = stat[stat.index("(") + 1 : stat.rindex(")")]
        state, parent = stat[stat.rindex(")") + 2 :].split()[:2]
        if int(parent) == pid and state != "Z":
            found.append((int(entry.name), name))
    return found + [d for c, _ in found for d in children(c)]


def running(pid: int) -> bool:
    """Whether process `pid` exists and is not a zombie."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def run(command, **kwargs) -> subprocess.CompletedProcess:
    done = subprocess.run(command, capture_output=True, text=True, **kwargs)
    assert done.returncode == 0, f"{command}: {done.stderr}"
    return done
