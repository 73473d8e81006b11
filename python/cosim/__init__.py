"""cosim: SUMO road-junction environments for reinforcement learning, at Rust speed.

Importing the package registers three gymnasium ids:

- ``cosim/Intersection-v0``: the study's 4-way priority intersection (turn left across traffic);
- ``cosim/Roundabout-v0``: the study's two-lane roundabout (second exit);
- ``cosim/Junction-v0``: any scenario file, ``gymnasium.make("cosim/Junction-v0", scenario=path)``
  (including those ``cosim scenario new`` writes).

Each takes ``backend`` ("native", "traci" or "libsumo"), ``overrides`` (a dict of the keys that
``cosim --set`` takes) and ``render_mode`` ("rgb_array"). ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` gives cosim's own vector of environments.

:func:`evaluate` runs the study's test protocol on a policy (a callable or an SB3 model) and
writes the same ``episodes.parquet`` as ``cosim eval``; :func:`read_episodes` reads it back.
"""

from gymnasium.envs.registration import register

from cosim.env import JunctionEnv, SCENARIOS, scenario_path
from cosim.protocol import evaluate, read_episodes
from cosim.vector import JunctionVectorEnv

__all__ = [
    "JunctionEnv",
    "JunctionVectorEnv",
    "SCENARIOS",
    "evaluate",
    "read_episodes",
    "scenario_path",
]

for _id, _scenario in [
    ("cosim/Intersection-v0", "intersection"),
    ("cosim/Roundabout-v0", "roundabout"),
    ("cosim/Junction-v0", None),
]:
    _kwargs = {} if _scenario is None else {"scenario": _scenario}
    register(
        id=_id,
        entry_point="cosim.env:JunctionEnv",
        vector_entry_point="cosim.vector:JunctionVectorEnv",
        kwargs=_kwargs,
        # The time limit is the scenario's own (truncated by the environment itself).
        max_episode_steps=None,
        disable_env_checker=False,
    )
