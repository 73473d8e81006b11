"""The study's test protocol from Python: the same fixed test seeds, the same
``episodes.parquet`` and summary as ``cosim eval``, for a policy written in Python."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Optional, Union

import numpy as np

from cosim import _native
from cosim.env import Task, worker_program

#: The reference policy in which SUMO's own driver model drives the ego.
SUMO_DRIVER = "sumo"


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` wrote: the episodes table (``cosim report`` reads its folder) and
    the study's table row as text (each rate as mean (std) over trials)."""

    table: Path
    summary: str

    def __str__(self) -> str:
        return self.summary


def _decider(policy: Any, shape: tuple, deterministic: bool) -> Callable[[bytearray], int]:
    """The protocol's per-decision call: observation bytes → action index."""
    if hasattr(policy, "predict"):  # stable-baselines3 and models like it

        def choose(obs: np.ndarray):
            action, _state = policy.predict(obs, deterministic=deterministic)
            return action

    elif callable(policy):
        choose = policy
    else:
        raise ValueError(
            f"policy {policy!r}: give a callable (a batch of observations → their actions), an "
            f"object with SB3's predict(), or {SUMO_DRIVER!r} for SUMO's own driver"
        )

    def decide(data: bytearray) -> int:
        obs = np.frombuffer(data, dtype=np.float32).reshape((1, *shape))
        action = np.asarray(choose(obs)).reshape(-1)
        if action.size != 1 or not np.issubdtype(action.dtype, np.integer):
            raise ValueError(f"the policy returned {action!r}: one integer action per observation")
        return int(action[0])

    return decide


def evaluate(
    policy: Any,
    scenario: Union[str, os.PathLike] = "roundabout",
    trials: int = 1,
    episodes: int = 100,
    out: Union[str, os.PathLike] = "results/python-eval",
    seed: int = 0,
    backend: Optional[str] = None,
    overrides: Optional[Mapping[str, Any]] = None,
    name: Optional[str] = None,
    deterministic: bool = True,
) -> Evaluation:
    """Tests ``policy`` with the study's protocol: ``trials`` × ``episodes`` episodes on the
    test seeds of run seed ``seed`` (those of ``cosim eval --seed``), every episode written to
    ``out/episodes.parquet`` as it ends.

    ``policy`` is a callable taking a batch of observations (shape (B, V, F)) and returning
    their actions, an object with stable-baselines3's ``predict`` (called with
    ``deterministic``), or ``"sumo"`` for SUMO's own driver. ``name`` labels it in the table
    (by default the function's or the model class's name; ``"python"`` for a lambda).
    """
    task = Task.of(scenario, backend, overrides)
    sumo_drives = isinstance(policy, str) and policy == SUMO_DRIVER
    if sumo_drives:
        decide = lambda data: 0  # noqa: E731 (SUMO drives; the action is ignored)
        label = SUMO_DRIVER
    else:
        decide = _decider(policy, task.observation_space.shape, deterministic)
        label = (
            type(policy).__name__
            if hasattr(policy, "predict")
            else getattr(policy, "__name__", type(policy).__name__)
        )
        if label.startswith("<"):  # a lambda
            label = "python"
    for what, value in (("trials", trials), ("episodes", episodes), ("seed", seed)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ValueError(f"{what} {value!r}: a non-negative integer")
    out = Path(out)
    summary = _native.evaluate(
        decide,
        name or label,
        str(task.scenario_file),
        task.overrides,
        task.backend,
        int(trials),
        int(episodes),
        int(seed),
        str(out),
        worker_program(),
        sumo_drives,
    )
    return Evaluation(table=out / "episodes.parquet", summary=summary)


def read_episodes(path: Union[str, os.PathLike]):
    """An ``episodes.parquet`` (or the folder holding one) as a pandas DataFrame, through
    pyarrow (``pip install pyarrow pandas``); polars users read the path with
    ``polars.read_parquet``."""
    path = Path(path)
    if path.is_dir():
        path = path / "episodes.parquet"
    if not path.is_file():
        raise ValueError(f"{path}: no such episodes table")
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pandas()
