"""A discrete grid of drives for training (``"action_grid"`` in a hyperparameter file).

The resonant running gait exists only in a narrow band of frequencies (about 195-240 Hz
for the biped, 3 % of the log-frequency axis) while hopping works at any low frequency
and high voltage. A Gaussian policy exploring around one mean therefore almost never
*samples* running even when its mean is there, and on-policy learning drifts to the
noise-robust hop. On a grid of drives, categorical exploration visits every frequency
equally often, so the running band is found. The grid maps onto the env's own
continuous action (the environment is unchanged); ``SB3Policy`` applies the same map.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces


def grid_values(config, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (log-spaced) and voltages (linear) over the env's action ranges."""
    n_f, n_v = int(shape[0]), int(shape[1])
    if n_f < 2 or n_v < 2:
        raise ValueError(f"action_grid needs at least 2 x 2 values, got {shape!r}")
    f_lo, f_hi = config.frequency_range_hz
    v_lo, v_hi = config.voltage_range_v
    return np.geomspace(f_lo, f_hi, n_f), np.linspace(v_lo, v_hi, n_v)


def grid_to_action(config, shape, indices: np.ndarray) -> np.ndarray:
    """Map (frequency index, voltage index) pairs to the env's action space."""
    freqs, volts = grid_values(config, shape)
    idx = np.asarray(indices, dtype=np.int64).reshape(-1, 2)
    f = freqs[np.clip(idx[:, 0], 0, len(freqs) - 1)]
    v = volts[np.clip(idx[:, 1], 0, len(volts) - 1)]
    if config.action_mode == "physical":
        return np.stack([f, v], axis=1).astype(np.float32)
    f_lo, f_hi = config.frequency_range_hz
    v_lo, v_hi = config.voltage_range_v
    a0 = 2.0 * np.log(f / f_lo) / np.log(f_hi / f_lo) - 1.0
    a1 = 2.0 * (v - v_lo) / (v_hi - v_lo) - 1.0
    return np.clip(np.stack([a0, a1], axis=1), -1.0, 1.0).astype(np.float32)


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
