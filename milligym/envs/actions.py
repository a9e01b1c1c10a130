"""The map between drives (frequency Hz, voltage V) and the env's action space.

One frozen :class:`ActionMap` per task configuration; the task, the baselines and the
training action grid all use it, so a drive always lands on the same action.

In ``action_mode="normalized"`` an action is a point of ``[-1, 1]^2``: the frequency is
log-scaled, ``f = f_lo (f_hi / f_lo)^((a0 + 1) / 2)``, the voltage linear,
``V = V_lo + (a1 + 1) / 2 (V_hi - V_lo)``. In ``action_mode="physical"`` an action is
``(f, V)`` itself, within the configured ranges.

An *action grid* (``action_grid`` in a training hyperparameter file) is a discrete set of
drives, log-spaced in frequency and linear in voltage over the same ranges; an index pair
maps onto the continuous action through the same :class:`ActionMap`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

ACTION_MODES = ("normalized", "physical")


@dataclass(frozen=True)
class ActionMap:
    """Drive <-> action for one task configuration (ranges in Hz and V)."""

    action_mode: str
    frequency_range_hz: tuple[float, float]
    voltage_range_v: tuple[float, float]

    def __post_init__(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise ValueError(
                f"action_mode must be one of {', '.join(ACTION_MODES)}, got {self.action_mode!r}"
            )
        f_lo, f_hi = self.frequency_range_hz
        v_lo, v_hi = self.voltage_range_v
        if not (0.0 < f_lo < f_hi):
            raise ValueError(f"frequency_range_hz must satisfy 0 < low < high, got {(f_lo, f_hi)}")
        if not (v_lo < v_hi):
            raise ValueError(f"voltage_range_v must satisfy low < high, got {(v_lo, v_hi)}")

    @classmethod
    def of(cls, config: Any) -> ActionMap:
        """The map of a :class:`~milligym.envs.TaskConfig` (or anything with the three
        fields ``action_mode``, ``frequency_range_hz``, ``voltage_range_v``)."""
        return cls(
            action_mode=config.action_mode,
            frequency_range_hz=tuple(float(x) for x in config.frequency_range_hz),
            voltage_range_v=tuple(float(x) for x in config.voltage_range_v),
        )

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of the action space (float32)."""
        if self.action_mode == "physical":
            return (
                np.array([self.frequency_range_hz[0], self.voltage_range_v[0]], np.float32),
                np.array([self.frequency_range_hz[1], self.voltage_range_v[1]], np.float32),
            )
        return np.full(2, -1.0, np.float32), np.full(2, 1.0, np.float32)

    def to_physical(self, normalized: Any) -> tuple[np.ndarray, np.ndarray]:
        """Normalised coordinates ``(..., 2)`` in [-1, 1] -> (frequency Hz, voltage V)."""
        a = np.asarray(normalized, dtype=float)
        f_lo, f_hi = self.frequency_range_hz
        v_lo, v_hi = self.voltage_range_v
        freq = f_lo * (f_hi / f_lo) ** ((a[..., 0] + 1.0) / 2.0)
        volt = v_lo + (a[..., 1] + 1.0) / 2.0 * (v_hi - v_lo)
        return freq, volt

    def to_normalized(self, frequency_hz: Any, voltage_v: Any) -> np.ndarray:
        """(frequency Hz, voltage V) -> normalised coordinates ``(..., 2)`` (float64, not
        clipped: drives outside the ranges map outside [-1, 1])."""
        f_lo, f_hi = self.frequency_range_hz
        v_lo, v_hi = self.voltage_range_v
        a0 = 2.0 * np.log(np.asarray(frequency_hz) / f_lo) / math.log(f_hi / f_lo) - 1.0
        a1 = 2.0 * (np.asarray(voltage_v) - v_lo) / (v_hi - v_lo) - 1.0
        return np.stack([a0, a1], axis=-1)

    def encode(self, frequency_hz: Any, voltage_v: Any) -> np.ndarray:
        """(frequency Hz, voltage V) -> an action of the env's space (float32, clipped
        to the space's bounds)."""
        if self.action_mode == "physical":
            action = np.stack(
                [np.asarray(frequency_hz, dtype=float), np.asarray(voltage_v, dtype=float)],
                axis=-1,
            )
            low, high = self.bounds()
            return np.clip(action, low, high).astype(np.float32)
        return np.clip(self.to_normalized(frequency_hz, voltage_v), -1.0, 1.0).astype(np.float32)

    def decode(self, action: Any) -> tuple[np.ndarray, np.ndarray]:
        """An action of the env's space -> (frequency Hz, voltage V)."""
        a = np.asarray(action, dtype=float)
        if self.action_mode == "physical":
            return a[..., 0].copy(), a[..., 1].copy()
        return self.to_physical(a)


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
    return ActionMap.of(config).encode(f, v)
