"""cosim's own vector of junction environments as a gymnasium ``VectorEnv``.

Each member runs on a thread of its own beside its simulation (a SUMO process, or a worker
process for the in-process backends), all stepped at once in Rust: no Python multiprocessing.

Autoreset follows gymnasium 1.x's default, ``AutoresetMode.NEXT_STEP``: the step after the one
where a member's episode ended starts that member's next episode (its action is ignored, its
reward is 0 and its terminated and truncated are False), as ``SyncVectorEnv`` does. Member ``i``
plays the episodes that a single :class:`cosim.JunctionEnv` reset with member ``i``'s seed would
play (``reset(seed=s)`` gives member ``i`` the seed ``s + i``), so a vector and a
``SyncVectorEnv`` of single environments on the same seeds see the same episodes.
"""

from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cosim import _native
from cosim.env import SEED_LIMIT, Task, action_index, python_info, worker_program

#: How many seeds in a row a member tries when episodes end before their start (no_start).
START_TRIES = 10


class JunctionVectorEnv(VectorEnv):
    """``num_envs`` junction environments of one scenario, stepped at once."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        scenario: Union[str, os.PathLike] = "roundabout",
        backend: Optional[str] = None,
        overrides: Optional[Mapping[str, Any]] = None,
        render_mode: Optional[str] = None,
    ):
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or num_envs < 1
        ):
            raise ValueError(f"num_envs {num_envs!r}: a vector needs one member or more")
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: cosim's vectors do not render")
        self.num_envs = int(num_envs)
        self.render_mode = None
        task = Task.of(scenario, backend, overrides)
        self.scenario_file, self.backend, self.name = task.scenario_file, task.backend, task.name
        self.single_observation_space = task.observation_space
        self.single_action_space = task.action_space
        self.action_names = task.action_names
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._vector = None
        self._vector = _native.Vector(
            str(task.scenario_file), task.backend, task.overrides, self.num_envs, worker_program()
        )
        self._rngs = [None] * self.num_envs
        self._next = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = False

    def _draw(self, i: int) -> int:
        if self._rngs[i] is None:
            self._rngs[i] = seeding.np_random(None)[0]
        return int(self._rngs[i].integers(0, SEED_LIMIT))

    def _reset_work(self, i: int, seed: Optional[int]):
        """Member i's next episode: `seed`, or the one drawn ahead; and the one after it."""
        if seed is not None:
            self._rngs[i] = seeding.np_random(seed)[0]
            episode = seed
        elif self._next[i] is not None:
            episode = self._next[i]
        else:
            episode = self._draw(i)
        self._next[i] = self._draw(i)
        return ("reset", episode, self._next[i])

    def _observations(self, data: bytearray) -> np.ndarray:
        return np.frombuffer(data, dtype=np.float32).reshape(self.single_observation_space.shape)

    def _advance(self, work):
        """Runs `work`, starting again (at each member's next seed) every member whose episode
        ended before its start, and returns the answers."""
        answers = self._native().advance(work)
        for _ in range(START_TRIES):
            again = [
                self._reset_work(i, None)
                if work[i] is not None and work[i][0] == "reset" and answers[i][1].get("unstarted")
                else None
                for i in range(self.num_envs)
            ]
            if all(w is None for w in again):
                return answers
            retried = self._native().advance(again)
            for i, w in enumerate(again):
                if w is not None:
                    answers[i] = retried[i]
        raise RuntimeError(f"no episode could start in {START_TRIES} seeds in a row")

    def reset(self, *, seed: Union[int, Sequence[Optional[int]], None] = None, options=None):
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"options must be a dict or None, not {type(options).__name__}")
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
        for s in seeds:
            if s is not None and (
                isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0
            ):
                raise ValueError(f"seed {s!r}: a seed is a non-negative integer or None")
        work = [self._reset_work(i, None if s is None else int(s)) for i, s in enumerate(seeds)]
        answers = self._advance(work)
        obs = np.empty(self.observation_space.shape, dtype=np.float32)
        infos: dict = {}
        for i, (data, info) in enumerate(answers):
            obs[i] = self._observations(data)
            infos = self._add_info(infos, python_info(info), i)
        self._autoreset[:] = False
        self._started = True
        return obs, infos

    def step(self, actions):
        if not self._started:
            raise RuntimeError("step() before reset(): call reset()")
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(
                f"actions of shape {actions.shape}: this vector takes one action per member, "
                f"shape ({self.num_envs},)"
            )
        work = [
            self._reset_work(i, None)
            if self._autoreset[i]
            else ("step", action_index(actions[i], self.action_names), None)
            for i in range(self.num_envs)
        ]
        answers = self._advance(work)
        obs = np.empty(self.observation_space.shape, dtype=np.float32)
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        terminated = np.zeros(self.num_envs, dtype=np.bool_)
        truncated = np.zeros(self.num_envs, dtype=np.bool_)
        infos: dict = {}
        for i, answer in enumerate(answers):
            if work[i][0] == "reset":
                data, info = answer
            else:
                data, rewards[i], terminated[i], truncated[i], info = answer
            obs[i] = self._observations(data)
            infos = self._add_info(infos, python_info(info), i)
        self._autoreset = terminated | truncated
        return obs, rewards, terminated, truncated, infos

    def _native(self):
        if self._vector is None:
            raise RuntimeError("the vector is closed")
        return self._vector

    def close_extras(self, **kwargs):
        if self._vector is not None:
            vector, self._vector = self._vector, None
            vector.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
