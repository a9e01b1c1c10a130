"""A discrete palette of gaits for learning: "run at V" or "hop at V" (``action_palette``).

The drive grid (:func:`milligym.envs.actions.grid_values`) spreads 32 frequencies evenly
over 1-400 Hz on a log axis, so its nearest points to a robot's resonant running band
(biped: 216 Hz, band about 195-240 Hz) miss the optimum by 4-15 % in frequency, where the
running speed falls fast. The *gait palette* is the hybrid parameterisation instead: the
gait family picks the frequency - the robot's eta-optimal running or hopping excitation
of its gait map (:func:`~milligym.analysis.gait_map.optimal_excitations`), the frequencies
every hand-coded policy and the oracle drive - and the index picks the voltage:

* ``0 .. n_run - 1``: run at ``RUN_VOLTAGES`` (0 V first: stand still);
* ``n_run ..``: hop at ``HOP_VOLTAGES``.

Index -> drive -> env action goes through the task's own
:class:`~milligym.envs.actions.ActionMap`, the map the env decodes with.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.actions import ActionMap

#: palette names a hyperparameter file may give as ``"action_palette"``
PALETTES = ("gaits",)
#: running voltages (V), 0 V = stand still
RUN_VOLTAGES = tuple(float(v) for v in range(0, 201, 10))
#: hopping voltages (V)
HOP_VOLTAGES = tuple(float(v) for v in range(100, 201, 10))


@dataclass(frozen=True)
class GaitPalette:
    """The drives of one task configuration's palette (Hz, V), index order."""

    frequency_hz: np.ndarray
    voltage_v: np.ndarray
    n_run: int
    action_map: ActionMap

    @classmethod
    def of(cls, config: Any, name: str = "gaits") -> GaitPalette:
        """The palette ``name`` of a resolved :class:`~milligym.envs.TaskConfig`."""
        if name not in PALETTES:
            raise ValueError(f"action_palette must be one of {', '.join(PALETTES)}, got {name!r}")
        robot = config.robot
        best = optimal_excitations(robot.name, robot)
        f_run, f_hop = float(best["running"][0]), float(best["hopping"][0])
        v_lo, v_hi = (float(v) for v in config.voltage_range_v)
        run = [v for v in RUN_VOLTAGES if v_lo <= v <= v_hi]
        hop = [v for v in HOP_VOLTAGES if v_lo <= v <= v_hi]
        if not run:
            raise ValueError(
                f"the gait palette's running voltages {RUN_VOLTAGES[0]:g}-{RUN_VOLTAGES[-1]:g} V "
                f"lie outside voltage_range_v={config.voltage_range_v!r}"
            )
        freqs = np.array([f_run] * len(run) + [f_hop] * len(hop))
        volts = np.array(run + hop)
        return cls(freqs, volts, len(run), ActionMap.of(config))

    @property
    def size(self) -> int:
        return len(self.frequency_hz)

    def _indices(self, indices: Any) -> np.ndarray:
        idx = np.asarray(indices).reshape(-1)
        if idx.size and (idx.min() < 0 or idx.max() >= self.size):
            bad = idx[(idx < 0) | (idx >= self.size)][0]
            raise ValueError(f"palette index {bad} out of range 0..{self.size - 1}")
        return idx.astype(np.int64)

    def to_action(self, indices: Any) -> np.ndarray:
        """Palette indices -> env actions ``(n, 2)`` (float32)."""
        idx = self._indices(indices)
        return self.action_map.encode(self.frequency_hz[idx], self.voltage_v[idx])

    def nearest(self, actions: Any) -> np.ndarray:
        """Env actions ``(n, 2)`` -> the palette index of the nearest drive: the nearest
        gait family by log-frequency (a drive below the geometric mean of the running
        and hopping frequencies hops), then the nearest voltage within it (any drive at
        0 V stands)."""
        freq, volt = self.action_map.decode(np.asarray(actions, dtype=float).reshape(-1, 2))
        f_run, f_hop = self.frequency_hz[0], self.frequency_hz[-1]
        hops = np.log(freq) < 0.5 * (np.log(f_run) + np.log(f_hop))
        run_v, hop_v = self.voltage_v[: self.n_run], self.voltage_v[self.n_run :]
        run_idx = np.abs(volt[:, None] - run_v[None, :]).argmin(axis=1)
        if len(hop_v) == 0:
            return run_idx.astype(np.int64)
        hop_idx = self.n_run + np.abs(volt[:, None] - hop_v[None, :]).argmin(axis=1)
        stand = (run_idx == 0) & (run_v[0] == 0.0)  # nearer 0 V than any running voltage
        return np.where(hops & ~stand, hop_idx, run_idx).astype(np.int64)
