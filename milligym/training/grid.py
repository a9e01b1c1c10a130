"""A discrete grid of drives for training (``"action_grid"`` in a hyperparameter file).

The resonant running gait exists only in a narrow band of frequencies (about 195-240 Hz
for the biped, 3 % of the log-frequency axis) while hopping works at any low frequency
and high voltage. A Gaussian policy exploring around one mean therefore almost never
*samples* running even when its mean is there, and on-policy learning drifts to the
noise-robust hop. On a grid of drives, categorical exploration visits every frequency
equally often, so the running band is found. The grid maps onto the env's own
continuous action (the environment is unchanged) through
:func:`milligym.envs.actions.grid_to_action`, which ``SB3Policy`` applies too.
"""

from __future__ import annotations

from gymnasium import spaces

from milligym.envs.actions import grid_to_action


def wrap(venv, config, shape):
    """An SB3 VecEnv wrapper exposing ``MultiDiscrete(shape)`` actions."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class GridActions(VecEnvWrapper):
        def __init__(self, inner):
            super().__init__(inner, action_space=spaces.MultiDiscrete(list(shape)))

        def step_async(self, actions):
            self.venv.step_async(grid_to_action(config, shape, actions))

        def step_wait(self):
            return self.venv.step_wait()

        def reset(self):
            return self.venv.reset()

    return GridActions(venv)
