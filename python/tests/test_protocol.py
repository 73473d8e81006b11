"""The study's test protocol from Python against `cosim eval` on the same seeds."""

import numpy as np
import pyarrow.parquet as pq
import pytest

import cosim
from conftest import run

COLUMNS = ["seed", "sumo_seed", "trial", "episode", "steps", "reward", "outcome", "distance_m"]


def idle(obs):
    """Always IDLE (action 1 of both study scenarios), for a batch of observations."""
    return np.ones(len(obs), dtype=np.int64)


def table(path):
    return pq.read_table(path).to_pandas()[COLUMNS].sort_values("seed").reset_index(drop=True)


@pytest.mark.parametrize("scenario", ["intersection", "roundabout"])
def test_a_python_policy_gives_cosim_evals_table(scenario, tmp_path, cosim_binary):
    ours = cosim.evaluate(
        idle, scenario=scenario, trials=2, episodes=3, out=tmp_path / "py", backend="traci"
    )
    run(
        [
            cosim_binary,
            "eval",
            "--scenario",
            cosim.SCENARIOS[scenario],
            "--policy",
            "idle",
            "--trials",
            "2",
            "--episodes",
            "3",
            "--out",
            tmp_path / "cli",
            "--backend",
            "traci",
        ]
    )
    python, cli = table(ours.table), table(tmp_path / "cli" / "episodes.parquet")
    assert len(python) == 6
    assert python.equals(cli), f"\n{python}\n{cli}"
    assert "collision" in ours.summary and "2 trial(s) × 3 episodes" in ours.summary
    assert set(cosim.read_episodes(tmp_path / "py")["algo"]) == {"idle"}
    report = run([cosim_binary, "report", tmp_path / "py", "--out", tmp_path / "rep"])
    assert "idle" in report.stdout


def test_the_python_env_steps_as_the_protocol_played(tmp_path):
    """The same seed and actions through the gymnasium env: the episode the protocol recorded."""
    ours = cosim.evaluate(idle, scenario="roundabout", episodes=2, out=tmp_path, backend="native")
    env = cosim.JunctionEnv("roundabout", backend="native")
    for row in table(ours.table).itertuples():
        _, info = env.reset(seed=int(row.seed))
        steps, reward = 0, 0.0
        while True:
            _, r, terminated, truncated, info = env.step(1)
            steps, reward = steps + 1, reward + r
            if terminated or truncated:
                break
        assert (steps, info["outcome"], info["sumo_seed"]) == (
            row.steps,
            row.outcome,
            row.sumo_seed,
        )
        assert reward == pytest.approx(row.reward, abs=1e-9)
    env.close()


def test_bad_protocols_and_policies_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="trial"):
        cosim.evaluate(idle, trials=0, episodes=1, out=tmp_path)
    with pytest.raises(ValueError, match="policy"):
        cosim.evaluate(42, episodes=1, out=tmp_path)
    with pytest.raises(RuntimeError, match="integer action"):
        cosim.evaluate(lambda obs: [0.5], episodes=1, out=tmp_path / "float")
