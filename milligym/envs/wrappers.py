"""Gymnasium wrappers for tools that drive single envs (rl-zoo3, user code)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from milligym.envs.actions import grid_to_action, grid_values


class DriveGridActions(gym.ActionWrapper):
    """A MilliGait env acting on a discrete grid of drives: ``MultiDiscrete(shape)``
    (frequency index, voltage index), log-spaced in frequency and linear in voltage over
    the env's ranges (:func:`milligym.envs.actions.grid_to_action`), the same map
    ``train.py``'s action grid and :class:`~milligym.agents.SB3Policy` use.

    Args:
        env: a MilliGait env (wrapped or not).
        shape: (frequencies, voltages), each at least 2.
    """

    def __init__(self, env: gym.Env, shape: Any = (32, 11)) -> None:
        super().__init__(env)
        if not isinstance(shape, list | tuple) or len(shape) != 2:
            raise ValueError(f"shape must be (frequencies, voltages), got {shape!r}")
        self.shape = (int(shape[0]), int(shape[1]))
        self.config = env.unwrapped.config
        grid_values(self.config, self.shape)  # checks the shape
        self.action_space = spaces.MultiDiscrete(list(self.shape))

    def action(self, action: Any) -> np.ndarray:
        return grid_to_action(self.config, self.shape, np.asarray(action))[0]
