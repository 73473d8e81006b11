"""cosim's own vector of environments against gymnasium's SyncVectorEnv on the same seeds."""

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv

import cosim
from conftest import children


def rollout(vector, seed, actions):
    obs, _ = vector.reset(seed=seed)
    frames = [(obs.copy(), None, None, None)]
    for a in actions:
        obs, reward, terminated, truncated, info = vector.step(a)
        frames.append((obs.copy(), reward.copy(), terminated.copy(), truncated.copy()))
    return frames


def test_make_vec_gives_cosims_vector_with_next_step_autoreset():
    vector = gymnasium.make_vec(
        "cosim/Roundabout-v0", num_envs=2, vectorization_mode="vector_entry_point", backend="traci"
    )
    assert isinstance(vector.unwrapped, cosim.JunctionVectorEnv)
    assert isinstance(vector.unwrapped, VectorEnv)
    assert vector.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert vector.observation_space.shape == (2, *vector.single_observation_space.shape)
    vector.close()


def test_the_vector_plays_the_episodes_of_a_sync_vector_env_on_the_same_seeds():
    rng = np.random.default_rng(0)
    # Long enough for every member to end episodes and start new ones (autoreset).
    actions = [rng.integers(0, 3, size=2) for _ in range(60)]
    ours = gymnasium.make_vec(
        "cosim/Intersection-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        backend="traci",
    )
    theirs = SyncVectorEnv(
        [lambda: gymnasium.make("cosim/Intersection-v0", backend="traci") for _ in range(2)],
        autoreset_mode=AutoresetMode.NEXT_STEP,
    )
    a, b = rollout(ours, 21, actions), rollout(theirs, 21, actions)
    ours.close()
    theirs.close()
    ends = sum(int(t.sum() + u.sum()) for _, _, t, u in a[1:])
    assert ends >= 4, f"{ends} episode ends: too few to test autoreset"
    for (oa, ra, ta, ua), (ob, rb, tb, ub) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)
        if ra is not None:
            np.testing.assert_array_equal(ra, rb)
            np.testing.assert_array_equal(ta, tb)
            np.testing.assert_array_equal(ua, ub)


def test_closing_the_vector_ends_its_simulations():
    import os

    before = {pid for pid, _ in children(os.getpid())}
    vector = cosim.JunctionVectorEnv(2, "roundabout", backend="native")
    vector.reset(seed=1)
    vector.step(np.array([1, 1]))
    started = {pid for pid, _ in children(os.getpid())} - before
    assert started, "the native members run in worker processes"
    vector.close()
    left = {pid for pid, _ in children(os.getpid())} & started
    assert not left, f"processes left after close: {left}"
