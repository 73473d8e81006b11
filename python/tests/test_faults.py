"""Faults: a SUMO that dies mid-episode, and the processes an environment leaves behind."""

import gc
import os
import signal
import subprocess
import sys
import time

import gymnasium

from conftest import children, running


def sumo_children():
    return [pid for pid, name in children(os.getpid()) if name.startswith("sumo")]


def test_a_sumo_killed_mid_episode_is_a_sim_error_and_the_next_reset_works():
    env = gymnasium.make("cosim/Roundabout-v0", backend="traci")
    env.reset(seed=7)
    env.step(1)
    sumos = sumo_children()
    assert sumos, "the TraCI backend runs SUMO processes"
    for pid in sumos:
        os.kill(pid, signal.SIGKILL)
    time.sleep(0.2)
    _, reward, terminated, truncated, info = env.step(1)
    assert info["outcome"] == "sim_error" and truncated and not terminated and reward == 0.0
    obs, info = env.reset(seed=7)
    assert info["seed"] == 7 and obs[0, 0] == 1.0
    _, _, terminated, truncated, info = env.step(1)
    env.close()


def test_closing_or_collecting_an_env_leaves_no_process():
    def ours(before):
        return {pid for pid, _ in children(os.getpid())} - before

    for backend in ("traci", "native"):
        before = {pid for pid, _ in children(os.getpid())}
        env = gymnasium.make("cosim/Intersection-v0", backend=backend)
        env.reset(seed=1)
        # The standby's worker starts on the standby's thread as it prepares the next episode
        # (with native, the episode itself runs in this process): wait for it.
        deadline = time.monotonic() + 10
        while not ours(before) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert ours(before), f"{backend}: a simulation or standby process runs"
        env.close()
        assert not ours(before), f"{backend}: left after close"
        env = gymnasium.make("cosim/Intersection-v0", backend=backend)
        env.reset(seed=1)
        del env
        gc.collect()
        assert not ours(before), f"{backend}: left after garbage collection"


def test_exiting_python_leaves_no_process(tmp_path):
    marker = tmp_path / "pids"
    script = (
        "import os, sys, gymnasium, cosim\n"
        "from pathlib import Path\n"
        f"sys.path.insert(0, {os.path.dirname(__file__)!r})\n"
        "from conftest import children, running\n"
        "env = gymnasium.make('cosim/Roundabout-v0', backend='traci')\n"
        "env.reset(seed=1)\n"
        f"Path({str(marker)!r}).write_text(' '.join(str(p) for p, _ in children(os.getpid())))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    pids = [int(p) for p in marker.read_text().split()]
    assert pids, "the script's environment ran processes"
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(running(p) for p in pids):
        time.sleep(0.1)
    alive = [p for p in pids if running(p)]
    assert not alive, f"processes left after Python exited: {alive}"
