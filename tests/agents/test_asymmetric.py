"""The privileged-critic actor-critic: the actor reads the tracked prefix only."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch as th  # noqa: E402
from gymnasium import spaces  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

from milligym.agents.asymmetric import PrivilegedCriticExtractor, PrivilegedCriticPolicy  # noqa: E402

OBS = spaces.Box(-10.0, 10.0, (12,), np.float32)
ACTIONS = spaces.Discrete(5)


def _policy(actor_features=7):
    return PrivilegedCriticPolicy(
        OBS, ACTIONS, lambda _: 1e-3, net_arch=[16, 16], actor_features=actor_features
    )


def test_the_actor_reads_the_prefix_and_the_critic_reads_everything():
    policy = _policy()
    assert policy.mlp_extractor.policy_net[0].in_features == 7
    assert policy.mlp_extractor.value_net[0].in_features == 12
    obs = th.randn(9, 12)
    other = obs.clone()
    other[:, 7:] = th.randn(9, 5)
    with th.no_grad():
        assert th.equal(
            policy.get_distribution(obs).distribution.logits,
            policy.get_distribution(other).distribution.logits,
        )
        assert not th.equal(policy.predict_values(obs), policy.predict_values(other))
        other[:, 0] += 1.0  # a tracked feature does move the actor
        assert not th.equal(
            policy.get_distribution(obs).distribution.logits,
            policy.get_distribution(other).distribution.logits,
        )


def test_it_saves_and_loads_with_its_split(tmp_path):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    class Box(gym.Env):
        observation_space, action_space = OBS, ACTIONS

        def reset(self, seed=None, options=None):
            return np.zeros(12, np.float32), {}

        def step(self, action):
            return np.zeros(12, np.float32), 0.0, True, False, {}

    model = PPO(
        PrivilegedCriticPolicy,
        DummyVecEnv([Box]),
        n_steps=8,
        batch_size=8,
        policy_kwargs={"net_arch": [8], "actor_features": 4},
        device="cpu",
    )
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert type(loaded.policy) is PrivilegedCriticPolicy
    assert loaded.policy.mlp_extractor.policy_net[0].in_features == 4
    obs = th.randn(3, 12)
    with th.no_grad():
        assert th.allclose(model.policy.predict_values(obs), loaded.policy.predict_values(obs))


@pytest.mark.parametrize("actor_features", [0, 13])
def test_an_actor_wider_than_the_observation_is_refused(actor_features):
    with pytest.raises(ValueError, match=f"actor_features must be in 1..12.*got {actor_features}"):
        PrivilegedCriticExtractor(12, [8], th.nn.Tanh, actor_features)
