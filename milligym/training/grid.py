"""Discrete actions for training: a drive grid (``"action_grid"``) or the gait palette
(``"action_palette"``) of a hyperparameter file.

The resonant running gait exists only in a narrow band of frequencies (about 195-240 Hz
for the biped, 3 % of the log-frequency axis) while hopping works at any low frequency
and high voltage. A Gaussian policy exploring around one mean therefore almost never
*samples* running even when its mean is there, and on-policy learning drifts to the
noise-robust hop. On a grid of drives, categorical exploration visits every frequency
equally often, so the running band is found; the gait palette
(:class:`milligym.agents.palette.GaitPalette`) goes further and puts every choice on the
robot's own running or hopping frequency. Both map onto the env's own continuous action
(the environment is unchanged), through the same functions ``SB3Policy`` applies:
:func:`milligym.envs.actions.grid_to_action` and ``GaitPalette.to_action``.
"""

from __future__ import annotations

from gymnasium import spaces

from milligym.agents.palette import GaitPalette
from milligym.envs.actions import grid_to_action


def discrete_actions(config: dict, task_config):
    """(action space, indices -> env actions) of a run configuration, or ``None`` when it
    trains on the env's continuous actions."""
    grid, palette = config.get("action_grid"), config.get("action_palette")
    if grid is not None and palette is not None:
        raise ValueError(
            f"a run takes an action_grid or an action_palette, not both (got {grid!r} and "
            f"{palette!r})"
        )
    if palette is not None:
        gaits = GaitPalette.of(task_config, palette)
        return spaces.Discrete(gaits.size), gaits.to_action
    if grid is not None:
        shape = tuple(grid)
        return spaces.MultiDiscrete(list(shape)), (
            lambda actions: grid_to_action(task_config, shape, actions)
        )
    return None


def wrap(venv, space, to_action):
    """An SB3 VecEnv wrapper exposing ``space`` actions, mapped by ``to_action``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class DiscreteActions(VecEnvWrapper):
        def __init__(self, inner):
            super().__init__(inner, action_space=space)

        def step_async(self, actions):
            self.venv.step_async(to_action(actions))

        def step_wait(self):
            return self.venv.step_wait()

        def reset(self):
            return self.venv.reset()

    return DiscreteActions(venv)
