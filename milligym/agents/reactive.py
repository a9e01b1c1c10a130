"""The tuned reactive switcher for ``MilliGait-v1`` (the paper's rule with tuned constants).

Run at one drive; when the progress signal over a window of readings falls below a
threshold, hop at one drive for a number of periods, then run again with a fresh window.
It does not look at the mission budget: it is the best *reflex*. Its constants (running
frequency and voltage, hop voltage, window, threshold, hop duration) are tuned per robot
and sensing mode on
training seeds by ``python -m milligym.agents.tune`` and shipped in
``milligym/data/tuned_v1.json``; :func:`milligym.agents.tuned.tuned_parameters` reads them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from milligym.agents.base import Policy
from milligym.agents.signals import Reader, flat_menu
from milligym.analysis.gait_map import optimal_excitations

#: parameter names and their (low, high) search ranges; integers are rounded
REACTIVE_SPACE = {
    "run_frequency_hz": (100.0, 400.0),
    "run_voltage_v": (20.0, 200.0),
    "hop_voltage_v": (80.0, 200.0),
    "window_steps": (1, 3),
    "threshold": (0.0, 0.9),
    "hop_steps": (1, 4),
}


def reactive_warm_starts(config: Any) -> list[dict]:
    """Starting candidates of the tuner: constant runs that never hop (threshold 0), at
    the robot's optimal running frequency and at every running local maximum of its gait
    map, 80-150 V - so the tuned switcher starts from the fixed drives' best and
    can only improve on them."""
    from milligym.analysis.gait_map import load_optimal

    robot = config.robot
    freqs = [optimal_excitations(robot.name, robot)["running"][0]]
    summary = load_optimal(robot.name) or {}
    for entry in (summary.get("local_maxima") or {}).get("running", []):
        freqs.append(float(entry["frequency_hz"]))
    lo, hi = REACTIVE_SPACE["run_frequency_hz"]
    freqs = sorted({round(f, 6) for f in freqs if lo <= f <= hi})
    return [
        {
            "run_frequency_hz": f,
            "run_voltage_v": v,
            "hop_voltage_v": 200.0,
            "window_steps": 1,
            "threshold": 0.0,
            "hop_steps": 1,
        }
        for f in freqs
        for v in (80.0, 100.0, 110.0, 120.0, 150.0)
    ]


class ReactiveSwitcher(Policy):
    """Run; hop for ``hop_steps`` periods when progress over ``window_steps`` readings is
    below ``threshold`` x expected (see module docstring). Frequencies: the gait map's
    hopping frequency; running frequency and the rest as given (default: tuned, else the
    gait map's optimal running drive)."""

    name = "reactive"

    def __init__(
        self,
        env: Any,
        run_frequency_hz: float | None = None,
        run_voltage_v: float | None = None,
        hop_voltage_v: float | None = None,
        window_steps: int | None = None,
        threshold: float | None = None,
        hop_steps: int | None = None,
        backward_reference: float = 0.3,
    ) -> None:
        super().__init__(env)
        from milligym.agents.tuned import tuned_parameters

        cfg = self.config
        best = optimal_excitations(cfg.robot.name, cfg.robot)
        tuned = tuned_parameters("reactive", cfg)
        defaults = {
            "run_frequency_hz": best["running"][0],
            "run_voltage_v": best["running"][1],
            "hop_voltage_v": best["hopping"][1],
            "window_steps": 1,
            "threshold": 0.3,
            "hop_steps": 1,
            **tuned,
        }
        given = {
            "run_frequency_hz": run_frequency_hz,
            "run_voltage_v": run_voltage_v,
            "hop_voltage_v": hop_voltage_v,
            "window_steps": window_steps,
            "threshold": threshold,
            "hop_steps": hop_steps,
        }
        params = {k: (defaults[k] if v is None else v) for k, v in given.items()}
        self.params = params
        self.run = (float(params["run_frequency_hz"]), float(params["run_voltage_v"]))
        self.hop = (best["hopping"][0], float(params["hop_voltage_v"]))
        self.window_steps = int(round(params["window_steps"]))
        self.threshold = float(params["threshold"])
        self.hop_steps = int(round(params["hop_steps"]))
        self.reader = Reader(cfg, backward_reference)
        menu = flat_menu(cfg.robot.name, [self.run])
        self.expected_mm = float(menu.speed_mps[0]) * cfg.control_period_s * 1e3
        self._run_action = self.action_for(*self.run)
        self._hop_action = self.action_for(*self.hop)
        # a reading refers to the drive chosen `lag` calls earlier
        self.lag = 2 if self.reader.has_camera else 1
        self.reset()

    def reset(self, seed: int | None = None, n_envs: int = 1) -> None:
        super().reset(seed, n_envs)
        self._calls = np.zeros(n_envs, dtype=np.int64)
        self._timer = np.zeros(n_envs, dtype=np.int64)
        self._window = np.zeros((n_envs, self.window_steps))
        self._filled = np.zeros(n_envs, dtype=np.int64)
        self._epoch = np.zeros(n_envs, dtype=np.int64)
        # drives chosen in the last calls: (was a run, epoch), most recent last
        self._chosen_run = np.zeros((n_envs, 2), dtype=bool)
        self._chosen_epoch = np.full((n_envs, 2), -1, dtype=np.int64)

    def _act(self, obs, info):
        n = obs.shape[0]
        if self._calls.shape[0] != n:
            self.reset(n_envs=n)
        new_episode = _episode_starts(self.reader, obs)
        self._start(new_episode)
        signal = self.reader.progress_fraction(obs, np.full(n, self.expected_mm))
        ref = 2 - self.lag  # column of the drive the reading refers to
        valid = (
            (self._calls >= self.lag)
            & self._chosen_run[:, ref]
            & (self._chosen_epoch[:, ref] == self._epoch)
        )
        self._window[valid, 1:] = self._window[valid, :-1]
        self._window[valid, 0] = signal[valid]
        self._filled[valid] = np.minimum(self._filled[valid] + 1, self.window_steps)
        hopping = self._timer > 0
        blocked = (
            ~hopping
            & (self._filled >= self.window_steps)
            & (self._window.mean(axis=1) < self.threshold)
        )
        self._timer[blocked] = self.hop_steps
        hop = self._timer > 0
        self._timer[hop] -= 1
        ended = hop & (self._timer == 0)
        self._epoch[ended] += 1  # readings of earlier runs no longer count
        self._filled[ended] = 0
        self._chosen_run[:, 0] = self._chosen_run[:, 1]
        self._chosen_epoch[:, 0] = self._chosen_epoch[:, 1]
        self._chosen_run[:, 1] = ~hop
        self._chosen_epoch[:, 1] = self._epoch
        self._calls += 1
        return np.where(hop[:, None], self._hop_action, self._run_action)

    def _start(self, lanes: np.ndarray) -> None:
        self._calls[lanes] = 0
        self._timer[lanes] = 0
        self._filled[lanes] = 0
        self._window[lanes] = 0.0
        self._chosen_run[lanes] = False
        self._chosen_epoch[lanes] = -1


def _episode_starts(reader: Reader, obs: np.ndarray) -> np.ndarray:
    """Lanes whose observation is the first of an episode (the clock reads 0)."""
    return reader(obs, "elapsed_s") <= 0.0
