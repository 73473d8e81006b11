"""Train stable-baselines3's PPO on cosim's roundabout, then test it with the study's protocol.

    .venv/bin/python examples/ppo_roundabout.py --timesteps 20000 --out results/sb3-ppo

writes OUT/model.zip, OUT/test/episodes.parquet (every test episode: outcome, reward,
surrogate-safety measures) and prints the study's table row; `cosim report OUT/test` draws
the tables and plots from it.
"""

import argparse
from pathlib import Path

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import cosim  # registers cosim/Roundabout-v0


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--timesteps", type=int, default=20_000, help="training decisions")
    parser.add_argument("--envs", type=int, default=2, help="environments trained on at once")
    parser.add_argument("--trials", type=int, default=1, help="test trials")
    parser.add_argument("--episodes", type=int, default=100, help="test episodes per trial")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--torch-threads",
        type=int,
        default=1,
        help="PyTorch's threads: a small MLP gains nothing from more, and on a small machine\n"
        "their busy-waiting takes the CPUs the simulations need (2 CPUs, 2 environments:\n"
        "≈ 180 steps/s with PyTorch's default of 2 threads, ≈ 370 with 1)",
    )
    parser.add_argument("--out", type=Path, default=Path("results/sb3-ppo-roundabout"))
    args = parser.parse_args()

    torch.set_num_threads(args.torch_threads)
    # Training: SB3's own vector of cosim environments (one SUMO each).
    env = make_vec_env("cosim/Roundabout-v0", n_envs=args.envs, seed=args.seed)
    model = PPO("MlpPolicy", env, seed=args.seed, device="cpu", verbose=1)
    model.learn(total_timesteps=args.timesteps, progress_bar=False)
    env.close()
    args.out.mkdir(parents=True, exist_ok=True)
    model.save(args.out / "model.zip")

    # Testing: the study's protocol on its fixed test seeds, as `cosim eval` runs it.
    result = cosim.evaluate(
        model,
        scenario="roundabout",
        trials=args.trials,
        episodes=args.episodes,
        seed=args.seed,
        out=args.out / "test",
        name="sb3-ppo",
    )
    print(result.summary)
    episodes = cosim.read_episodes(result.table)
    print(episodes.groupby("outcome").size().rename("episodes").to_string())


if __name__ == "__main__":
    main()
