"""The junction environment as a gymnasium ``Env``, on cosim's Rust environment.

An episode is defined by its seed, as in the Rust environment and ``cosim eval``:
``reset(seed=s)`` plays the episode of seed ``s`` (the same traffic, the same outcome for the
same actions, on every backend). Without a seed, the next episode's seed is drawn from the
environment's ``np_random`` (below 2**40, so never one of the test protocol's seeds), one
episode ahead, so that its start is prepared on a standby simulation while this one runs.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import sysconfig
from pathlib import Path
from typing import Any, Mapping, NamedTuple, Optional, Sequence, Union

import gymnasium
import numpy as np
from gymnasium import spaces

from cosim import _native

_DATA = Path(__file__).resolve().parent
#: The study's scenarios by name, shipped with the package.
SCENARIOS = {
    "intersection": _DATA / "scenarios" / "intersection.toml",
    "roundabout": _DATA / "scenarios" / "roundabout.toml",
}
#: Seeds drawn for episodes without one stay below this (the test protocol's start at 2**40).
SEED_LIMIT = 2**40
BACKENDS = ("native", "traci", "libsumo")


def scenario_path(scenario: Union[str, os.PathLike]) -> Path:
    """The scenario file of a name in :data:`SCENARIOS`, or a path to a scenario file."""
    if isinstance(scenario, str) and scenario in SCENARIOS:
        return SCENARIOS[scenario]
    path = Path(scenario)
    if not path.is_file():
        raise ValueError(
            f"scenario {str(scenario)!r} is neither one of {sorted(SCENARIOS)} nor a scenario "
            "file (TOML, as `cosim scenario new` writes them)"
        )
    return path.resolve()


def _toml_value(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            raise ValueError(f"override {key}: {value} is not a finite number")
        return repr(float(value))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(key, v) for v in value) + "]"
    raise ValueError(
        f"override {key}: {value!r} is a {type(value).__name__}; use a bool, number, string or "
        "list of them"
    )


def overrides_list(overrides: Optional[Mapping[str, Any]]) -> list:
    """A dict of dotted scenario keys as the ``key=value`` lines ``cosim --set`` takes."""
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise ValueError(f"overrides must be a dict of dotted keys, not {type(overrides).__name__}")
    lines = []
    for key, value in overrides.items():
        if not isinstance(key, str) or not key:
            raise ValueError(f"override key {key!r}: keys are dotted names such as traffic.density")
        lines.append(f"{key}={_toml_value(key, value)}")
    return lines


def _find_sumo() -> None:
    """Points SUMO_HOME at the eclipse-sumo wheel's SUMO where nothing else is set."""
    if os.environ.get("SUMO_HOME"):
        return
    try:
        import sumo  # the eclipse-sumo wheel
    except ImportError:
        return
    os.environ["SUMO_HOME"] = str(sumo.SUMO_HOME)


def worker_program() -> str:
    """The ``cosim-worker`` executable this package installed (vectors and prefetching run it)."""
    name = "cosim-worker"
    for folder in (sysconfig.get_path("scripts"), str(Path(sys.executable).parent)):
        candidate = Path(folder) / name
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return str(candidate)
    found = shutil.which(name)
    if found is None:
        raise RuntimeError(
            f"cannot find {name}, the worker executable of the cosim package: reinstall it "
            "(pip install ./python)"
        )
    return found


def default_backend() -> str:
    """The fastest backend that runs in this process: native where it was built, else TraCI."""
    _find_sumo()
    return "native" if _native.backend_unavailable("native") is None else "traci"


def check_backend(backend: Optional[str]) -> str:
    if backend is None:
        return default_backend()
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}: use one of {', '.join(BACKENDS)}")
    _find_sumo()
    return backend


def observation_space(bounds: Sequence, vehicles: int) -> spaces.Box:
    low = np.tile(np.array([b[0] for b in bounds], dtype=np.float32), (vehicles, 1))
    high = np.tile(np.array([b[1] for b in bounds], dtype=np.float32), (vehicles, 1))
    return spaces.Box(low=low, high=high, dtype=np.float32)


class Task(NamedTuple):
    """A scenario as an environment is made of it: its file, backend and override lines, and
    the spaces of one environment."""

    scenario_file: Path
    backend: str
    overrides: list
    name: str
    observation_space: spaces.Box
    action_space: spaces.Discrete
    action_names: list

    @classmethod
    def of(cls, scenario, backend: Optional[str], overrides: Optional[Mapping[str, Any]]):
        """The task of these arguments, each refused by name where it is wrong."""
        path, kind = scenario_path(scenario), check_backend(backend)
        lines = overrides_list(overrides)
        name, vehicles, bounds, actions = _native.describe(str(path), lines)
        space = observation_space(bounds, vehicles)
        return cls(path, kind, lines, name, space, spaces.Discrete(len(actions)), actions)


def action_index(action: Any, names: Sequence[str]) -> int:
    """An action as the index the environment takes, refused unless it is one of ``names``."""
    value = action
    if isinstance(value, np.ndarray) and value.size == 1 and np.issubdtype(value.dtype, np.integer):
        value = value.reshape(()).item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(
            f"action {action!r} is not an integer: this scenario takes 0..{len(names) - 1} "
            f"({', '.join(names)})"
        )
    if not 0 <= int(value) < len(names):
        raise ValueError(
            f"action {int(value)} is out of range: this scenario takes 0..{len(names) - 1} "
            f"({', '.join(names)})"
        )
    return int(value)


def python_info(info: dict) -> dict:
    """The environment's info with the ego's position as a NumPy array (x, y), metres."""
    position = info.get("ego_position_m")
    if position is not None:
        info["ego_position_m"] = np.asarray(position, dtype=np.float64)
    return info


class JunctionEnv(gymnasium.Env):
    """A SUMO road junction with one learned ego vehicle: observation (V, F) float32, the rows
    the ego's and its nearest vehicles' kinematics; Discrete actions (IDLE, FASTER, SLOWER and,
    on two-lane routes, lane changes); the study's reward. The time limit is ``truncated``, a
    collision or the goal ``terminated``. ``info`` carries the episode's ``outcome`` when it
    ends (collision, success, frozen, blocked, sim_error), its surrogate-safety extremes
    (``min_ttc_s``, ``min_pet_s``, ``max_drac_mps2``, ``max_mdrac_mps2``), the number of other vehicles that crashed
    among themselves (``other_collisions``), and at every step the SUMO seed, the
    decision's index and the ego's speed and position.

    With ``prefetch`` (the default) each next episode's start is prepared on a standby
    simulation on another CPU while the current episode runs.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(
        self,
        scenario: Union[str, os.PathLike] = "roundabout",
        backend: Optional[str] = None,
        overrides: Optional[Mapping[str, Any]] = None,
        render_mode: Optional[str] = None,
        prefetch: bool = True,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r}: cosim renders {self.metadata['render_modes']} "
                "(sumo-gui for a person to watch: `cosim view`)"
            )
        self.render_mode = render_mode
        task = Task.of(scenario, backend, overrides)
        self.scenario_file, self.backend, self.name = task.scenario_file, task.backend, task.name
        self.observation_space, self.action_space = task.observation_space, task.action_space
        self.action_names = task.action_names
        self._env = None
        program = worker_program()
        self._env = _native.Env(
            str(task.scenario_file), task.backend, task.overrides, program, bool(prefetch)
        )
        self._running = False
        self._next_seed: Optional[int] = None

    def _draw_seed(self) -> int:
        return int(self.np_random.integers(0, SEED_LIMIT))

    def _observation(self, data: bytearray) -> np.ndarray:
        return np.frombuffer(data, dtype=np.float32).reshape(self.observation_space.shape)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None and (
            isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0
        ):
            raise ValueError(f"seed {seed!r}: a seed is a non-negative integer or None")
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"options must be a dict or None, not {type(options).__name__}")
        super().reset(seed=None if seed is None else int(seed))
        if seed is not None:
            episode = int(seed)
        elif self._next_seed is not None:
            episode = self._next_seed
        else:
            episode = self._draw_seed()
        self._next_seed = self._draw_seed()
        data, info = self._native().reset(episode, self._next_seed)
        self._running = True
        return self._observation(data), python_info(info)

    def step(self, action):
        if not self._running:
            raise RuntimeError("step() before reset(), or after the episode ended: call reset()")
        index = action_index(action, self.action_names)
        data, reward, terminated, truncated, info = self._native().step(index)
        if terminated or truncated:
            self._running = False
        observation = self._observation(data)
        return observation, float(reward), bool(terminated), bool(truncated), python_info(info)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        height, width, data = self._native().render_rgb()
        return np.frombuffer(data, dtype=np.uint8).reshape(height, width, 3)

    def _native(self):
        if self._env is None:
            raise RuntimeError("the environment is closed")
        return self._env

    def close(self):
        if self._env is not None:
            env, self._env = self._env, None
            self._running = False
            env.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
