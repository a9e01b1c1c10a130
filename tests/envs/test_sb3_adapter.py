"""The SB3 VecEnv adapter: same-step reset, terminal observations, lane equality."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import milligym  # noqa: E402,F401
from milligym.envs.sb3 import MilliGaitSB3VecEnv  # noqa: E402


def test_same_step_reset_and_terminal_observation():
    venv = MilliGaitSB3VecEnv(num_envs=2, max_episode_steps=3, seed=7)
    venv.reset()
    actions = np.zeros((2, 2), np.float32)
    for _ in range(3):
        obs, rewards, dones, infos = venv.step(actions)
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert "terminal_observation" in info and "episode" in info
    # the returned obs is the first observation of the next episode
    assert np.all(obs[:, 0] == 0.0)


def test_lanes_match_single_env():
    venv = MilliGaitSB3VecEnv(num_envs=2, max_episode_steps=56, seed=3)
    obs = venv.reset()
    env = gym.make("MilliGait-v0")
    single, _ = env.reset(seed=4)
    np.testing.assert_array_equal(obs[1], single)
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
        obs, rewards, dones, _ = venv.step(a)
        single, r, *_ = env.step(a[1])
        np.testing.assert_array_equal(obs[1], single)
        assert rewards[1] == np.float32(r)


def test_sb3_learns_a_few_steps():
    from stable_baselines3 import PPO

    venv = MilliGaitSB3VecEnv(num_envs=4, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=16, n_epochs=1, verbose=0)
    model.learn(64)
