"""The gymnasium contract of cosim's environments: registration, spaces, check_env, seeds,
info, rendering and bad input."""

import os
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cosim
from cosim import SCENARIOS

IDS = {
    "cosim/Intersection-v0": {},
    "cosim/Roundabout-v0": {},
    "cosim/Junction-v0": {"scenario": str(SCENARIOS["intersection"])},
}


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_without_a_warning(env_id):
    env = gymnasium.make(env_id, **IDS[env_id])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    env.close()
    assert [str(w.message) for w in caught] == []


def test_the_spaces_are_the_scenarios():
    env = gymnasium.make("cosim/Roundabout-v0")
    assert isinstance(env.observation_space, gymnasium.spaces.Box)
    assert env.observation_space.dtype == np.float32
    vehicles, features = env.observation_space.shape
    assert features == 7 and vehicles >= 5
    assert isinstance(env.action_space, gymnasium.spaces.Discrete)
    assert env.unwrapped.action_names[: env.action_space.n] == env.unwrapped.action_names
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (vehicles, features)
    assert env.observation_space.contains(obs)
    assert obs[0, 0] == 1.0, "the ego's row is present"
    env.close()


def play(env, seed, actions):
    """(observations, rewards, terminated, truncated, outcome) of the episode of `seed` with
    actions taken in turn from `actions` (cycled)."""
    obs, info = env.reset(seed=seed)
    seen, rewards, k = [obs], [], 0
    while True:
        obs, reward, terminated, truncated, info = env.step(actions[k % len(actions)])
        k += 1
        seen.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            return np.stack(seen), rewards, terminated, truncated, info["outcome"]


def test_a_seed_is_an_episode_on_every_backend():
    actions = [1, 1, 0, 2, 1]
    episodes = {}
    for backend in ("traci", "native"):
        env = gymnasium.make("cosim/Intersection-v0", backend=backend)
        episodes[backend] = [play(env, 11, actions), play(env, 11, actions), play(env, 12, actions)]
        env.close()
    first, again, other = episodes["traci"]
    np.testing.assert_array_equal(first[0], again[0])
    assert first[1:] == again[1:]
    assert first[0].shape != other[0].shape or not np.array_equal(first[0], other[0])
    for a, b in zip(episodes["traci"], episodes["native"]):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:] == b[1:]


def test_pool_starts_repeat_on_every_backend(tmp_path, monkeypatch):
    """traffic.start = "pool": the episode of a seed starts from a saved state of the pool
    (built into the cache on first use) and repeats on every backend."""
    monkeypatch.setenv("COSIM_CACHE_DIR", str(tmp_path))
    overrides = {"traffic.start": "pool", "traffic.pool_size": 4}
    actions = [2, 1, 0, 1]
    episodes = {}
    for backend in ("traci", "native"):
        env = gymnasium.make("cosim/Roundabout-v0", backend=backend, overrides=overrides)
        episodes[backend] = [play(env, 1, actions), play(env, 1, actions), play(env, 3, actions)]
        env.close()
    first, again, other = episodes["traci"]
    np.testing.assert_array_equal(first[0], again[0])
    assert not np.array_equal(first[0][0], other[0][0]) or first[1:] != other[1:]
    for a, b in zip(episodes["traci"], episodes["native"]):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:] == b[1:]
    assert len(list((tmp_path / "pools").iterdir())) == 1


def test_seeds_drawn_without_one_follow_the_first_seed():
    def outcomes(env):
        env.reset(seed=5)
        rows = []
        for _ in range(3):
            obs, info = env.reset()
            rows.append((info["seed"], obs.tobytes()))
        return rows

    env = gymnasium.make("cosim/Roundabout-v0")
    first, second = outcomes(env), outcomes(env)
    env.close()
    assert first == second
    seeds = [s for s, _ in first]
    assert len(set(seeds)) == 3 and all(0 <= s < 2**40 for s in seeds)


def test_info_carries_what_the_environment_knows():
    env = gymnasium.make("cosim/Roundabout-v0")
    obs, info = env.reset(seed=2)
    assert {"seed", "sumo_seed", "decision", "ego_speed_mps", "ego_position_m"} <= set(info)
    assert info["seed"] == 2 and info["decision"] == 0
    assert info["ego_position_m"].shape == (2,)
    decisions = []
    while True:
        obs, reward, terminated, truncated, info = env.step(1)
        decisions.append(info["decision"])
        assert info["sumo_seed"] > 0 and info["action"] == "IDLE"
        if terminated or truncated:
            break
    assert decisions == list(range(1, len(decisions) + 1))
    assert info["outcome"] in {"collision", "success", "frozen", "blocked"}
    assert info["episode_steps"] == len(decisions)
    assert isinstance(info["other_collisions"], int) and info["other_collisions"] >= 0
    # A collision ends the episode (terminated); the goal ends it where the scenario says so
    # (the roundabout drives on to its time limit, as highway-env's did); the rest is truncated.
    assert terminated or truncated
    if info["outcome"] == "collision":
        assert terminated
    if terminated:
        assert info["outcome"] in {"collision", "success"}
    env.close()


def test_per_step_safety_measures_come_with_the_episodes_end_when_asked_for():
    keys = {"tet_s", "tit_s2", "tet_serious_s", "max_jerk_mps3", "hard_brakings", "conflicts", "serious_conflicts"}
    for per_step in (False, True):
        env = gymnasium.make("cosim/Intersection-v0", overrides={"safety.per_step": per_step})
        env.reset(seed=3)
        while True:
            _, _, terminated, truncated, info = env.step(0)  # SLOWER: brakes to a stop
            if terminated or truncated:
                break
        env.close()
        if per_step:
            assert keys <= set(info), sorted(info)
            assert info["hard_brakings"] >= 1 and info["max_decel_mps2"] >= 4.0
        else:
            assert not keys & set(info), "only with safety.per_step"


def test_rgb_array_is_the_frame_cosim_render_draws():
    env = gymnasium.make("cosim/Intersection-v0", render_mode="rgb_array")
    env.reset(seed=1)
    env.step(1)
    frame = env.render()
    env.close()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[:2] == (900, 900)
    red = (frame[:, :, 0] > 200) & (frame[:, :, 1] < 60) & (frame[:, :, 2] < 60)
    assert red.sum() > 20, "the ego is drawn in red"
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 5


def test_overrides_reach_the_scenario():
    env = gymnasium.make("cosim/Roundabout-v0", overrides={"observation.vehicles": 8})
    assert env.observation_space.shape == (8, 7)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (8, 7)
    env.close()


def test_the_time_left_feature_is_a_bounded_clock_in_the_egos_row():
    features = ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h", "time_left"]
    env = gymnasium.make("cosim/Roundabout-v0", overrides={"observation.features": features})
    assert env.observation_space.shape == (15, 8)
    space = env.observation_space
    assert (space.low[:, 7] == 0).all() and (space.high[:, 7] == 1).all()
    obs, _ = env.reset(seed=2)
    clock = [obs[0, 7]]
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(4)  # SLOWER: wait to the time limit
        assert env.observation_space.contains(obs) and not obs[1:, 7].any()
        clock.append(obs[0, 7])
        done = terminated or truncated
    env.close()
    assert truncated and clock[-1] == 0.0
    assert np.all(np.diff(clock) < 0), clock


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"overrides": {"traffic.no_such_key": 1}}, "no_such_key"),
        ({"overrides": {"traffic.density": "high"}}, "density"),
        ({"backend": "carla"}, "unknown backend 'carla'"),
        ({"render_mode": "ansi"}, "render_mode 'ansi'"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make("cosim/Roundabout-v0", **kwargs)


def test_human_rendering_is_gymnasiums_window_on_the_rgb_frames():
    # cosim draws rgb_array only; gymnasium.make wraps it in HumanRendering for "human".
    with pytest.raises(ValueError, match="render_mode 'human'"):
        cosim.JunctionEnv("roundabout", render_mode="human")


def test_an_unknown_scenario_is_refused_by_name(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(ValueError, match="nowhere.toml"):
        gymnasium.make("cosim/Junction-v0", scenario=str(missing))
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "x"\n[sumo]\nnet = 3\n')
    with pytest.raises(ValueError, match="broken.toml"):
        gymnasium.make("cosim/Junction-v0", scenario=str(broken))


@pytest.mark.parametrize("action", [5, -1, 1.5, "IDLE", None, True, np.array([1, 2])])
def test_a_wrong_action_is_a_value_error(action):
    env = gymnasium.make("cosim/Roundabout-v0").unwrapped
    env.reset(seed=1)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    env.step(np.int64(1))  # the episode goes on
    env.close()


def test_step_before_reset_and_after_the_end_are_runtime_errors():
    env = cosim.JunctionEnv("intersection")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(1)
    env.reset(seed=4)
    while True:
        _, _, terminated, truncated, _ = env.step(0)
        if terminated or truncated:
            break
    with pytest.raises(RuntimeError, match="reset"):
        env.step(1)
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset(seed=1)


def test_a_missing_sumo_is_a_runtime_error(tmp_path):
    script = (
        "import cosim, gymnasium\n"
        "try:\n"
        "    gymnasium.make('cosim/Roundabout-v0', backend='traci').reset(seed=1)\n"
        "except RuntimeError as e:\n"
        "    print('RuntimeError:', e)\n"
    )
    empty = tmp_path / "empty"
    empty.mkdir()
    environment = {**os.environ, "SUMO_HOME": str(empty), "PATH": str(empty)}
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=environment
    )
    assert done.returncode == 0, done.stderr
    assert "RuntimeError:" in done.stdout and "sumo" in done.stdout, done.stdout + done.stderr
