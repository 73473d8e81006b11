"""The package as installed: an abi3 extension without libtorch, beside a user's torch."""

import subprocess
import sys
from pathlib import Path

from cosim import _native


def test_the_extension_is_abi3_and_does_not_link_libtorch():
    path = Path(_native.__file__)
    assert path.name.endswith(".abi3.so"), path.name
    needed = subprocess.run(["readelf", "-d", path], capture_output=True, text=True).stdout
    assert "NEEDED" in needed
    assert "torch" not in needed and "libpython" not in needed, needed


def test_cosim_and_torch_run_in_one_process():
    script = (
        "import torch, gymnasium, cosim\n"
        "env = gymnasium.make('cosim/Roundabout-v0')\n"
        "obs, _ = env.reset(seed=1)\n"
        "q = torch.nn.Linear(obs.size, 3)(torch.as_tensor(obs).reshape(1, -1))\n"
        "env.step(int(q.argmax()))\n"
        "env.close()\n"
        "print('ok', torch.__version__)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.startswith("ok"), done.stderr
