"""stable-baselines3 learns on cosim's environments (a short run: it runs, and the episodes it
saw have outcomes)."""

import gymnasium
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure


class Outcomes(BaseCallback):
    """Collects each finished episode's outcome from the env's info."""

    def __init__(self):
        super().__init__()
        self.outcomes = []

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"]):
            if done:
                self.outcomes.append(info.get("outcome"))
        return True


def quiet(model, folder):
    """The model logging nowhere but `folder` (without a logger of its own, SB3 makes a
    folder in the system's temp directory at every learn())."""
    model.set_logger(configure(str(folder), []))
    return model


def test_ppo_learns_on_the_roundabout(tmp_path):
    env = gymnasium.make("cosim/Roundabout-v0")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=2, seed=0, device="cpu")
    quiet(model, tmp_path)
    seen = Outcomes()
    model.learn(total_timesteps=192, callback=seen)
    env.close()
    assert model.num_timesteps >= 192
    assert seen.outcomes and all(
        o in {"collision", "success", "frozen", "blocked", "sim_error"} for o in seen.outcomes
    ), seen.outcomes


def test_dqn_learns_on_the_intersection(tmp_path):
    env = gymnasium.make("cosim/Intersection-v0")
    model = DQN("MlpPolicy", env, learning_starts=50, buffer_size=1000, seed=0, device="cpu")
    quiet(model, tmp_path)
    seen = Outcomes()
    model.learn(total_timesteps=150, callback=seen)
    env.close()
    assert model.num_timesteps >= 150
    assert seen.outcomes and None not in seen.outcomes, seen.outcomes
