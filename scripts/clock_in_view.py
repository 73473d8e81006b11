"""Does the roundabout's observation tell the time while the ego waits?

The ego brakes to a stop (always SLOWER) for 13 decisions, and a ridge regression of the
decision index (4 to 13, the ego standing still) on the observation, its rows after the ego's
sorted by distance to undo the shuffle, is fitted on two thirds of the episodes and scored on
the others. In cosim (`--sim cosim`, this repository's package) and in highway-env configured
as the study configured it (`--sim highway-env`: `pip install highway-env==1.12.2` first).
docs/experiments.md, "Why the roundabout's learners drift to waiting", has the figures.

    python scripts/clock_in_view.py --sim cosim --episodes 300
"""

import argparse

import gymnasium as gym
import numpy as np

SLOWER = 4  # in both simulators' roundabout action sets
DECISIONS = 13
FIRST = 4  # from here on the ego stands still


def make(sim: str) -> gym.Env:
    if sim == "cosim":
        import cosim  # noqa: F401  (registers the ids)

        return gym.make("cosim/Roundabout-v0", backend="traci")
    import highway_env

    gym.register_envs(highway_env)
    observation = {
        "type": "Kinematics",
        "vehicles_count": 15,
        "features": ["presence", "x", "y", "vx", "vy", "cos_h", "sin_h"],
        "features_range": {"x": [-100, 100], "y": [-100, 100], "vx": [-20, 20], "vy": [-20, 20]},
        "absolute": True,
        "order": "shuffled",
    }
    return gym.make("roundabout-v0", config={"observation": observation, "duration": DECISIONS})


def waiting_episodes(env: gym.Env, episodes: int) -> list:
    """The observations after each decision of the episodes that ran all 13 decisions."""
    kept = []
    for seed in range(episodes):
        env.reset(seed=seed)
        seen = []
        for _ in range(DECISIONS):
            obs, _, terminated, truncated, _ = env.step(SLOWER)
            seen.append(np.asarray(obs, dtype=np.float64))
            if terminated or (truncated and len(seen) < DECISIONS):
                break
        if len(seen) == DECISIONS:
            kept.append(seen)
    return kept


def canonical(obs: np.ndarray) -> tuple:
    """The ego's row, then the present vehicles by distance to the ego, then empty rows."""
    ego, others = obs[0], obs[1:]
    present = others[others[:, 0] > 0.5]
    present = present[np.argsort(np.hypot(present[:, 1] - ego[1], present[:, 2] - ego[2]))]
    rows = np.zeros_like(others)
    rows[: len(present)] = present
    return np.concatenate([ego[None], rows]).ravel(), len(present)


def held_out_fit(x: np.ndarray, y: np.ndarray, episode: np.ndarray) -> tuple:
    """R² and mean absolute error of a ridge fit scored on every third episode."""
    test = episode % 3 == 0
    a = np.hstack([x, np.ones((len(x), 1))])
    w = np.linalg.solve(
        a[~test].T @ a[~test] + 1e-2 * np.eye(a.shape[1]), a[~test].T @ y[~test]
    )
    error = y[test] - a[test] @ w
    r2 = 1 - np.sum(error**2) / np.sum((y[test] - y[test].mean()) ** 2)
    return r2, np.mean(np.abs(error)), np.mean(np.abs(y[test] - y[~test].mean()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim", choices=["cosim", "highway-env"], default="cosim")
    parser.add_argument("--episodes", type=int, default=300)
    args = parser.parse_args()
    episodes = waiting_episodes(make(args.sim), args.episodes)
    rows, counts = [], {k: [] for k in range(1, DECISIONS + 1)}
    for e, seen in enumerate(episodes):
        for k, obs in enumerate(seen, start=1):
            flat, present = canonical(obs)
            counts[k].append(present)
            if k >= FIRST:
                rows.append((flat, k, e))
    x = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows], dtype=float)
    episode = np.array([r[2] for r in rows])
    print(f"{args.sim}: {len(episodes)} episodes of 13 decisions, always SLOWER")
    shown = [1, 4, 7, 10, 13]
    print("vehicles in view at decision " + " / ".join(map(str, shown)) + ": "
          + " / ".join(f"{np.mean(counts[k]):.1f}" for k in shown))
    speed = np.max(np.hypot(x[:, 3], x[:, 4])) * 20
    print(f"ego speed from decision {FIRST} on: max {speed:.2f} m/s")
    for label, columns in [("the observation", slice(None)), ("the others' rows", slice(7, None))]:
        r2, error, guess = held_out_fit(x[:, columns], y, episode)
        print(f"decision index {FIRST}-{DECISIONS} from {label}: R² {r2:.2f}, mean error "
              f"{error:.2f} decisions (guessing the mean: {guess:.2f})")


if __name__ == "__main__":
    main()
