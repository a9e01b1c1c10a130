"""The paper's naive switcher (Sec. 6.2, Fig. 14)."""

from __future__ import annotations

from typing import Any

import numpy as np

from milligym.agents.base import Policy
from milligym.analysis.gait_map import optimal_excitations


class NaiveSwitcher(Policy):
    """Run at the optimal running excitation; when blocked, hop blindly, then run again.

    "Operated near its optimal running conditions until forward progress becomes low
    (in this case blocked). After a given period, the robot tests its hopping gait as a
    blind attempt to proceed" (Sec. 6.2; Fig. 14: "after lack of forward progress for a
    period of several seconds").

    Args:
        env: the task it will drive: a TaskConfig or a MilliGait env (for the action
            mapping and the robot's gait map).
        run, hop: (frequency Hz, voltage V); defaults: the gait map's eta-optimal running
            and hopping excitations.
        window_s: W, the period over which progress is judged (default 2 s).
        threshold: blocked if progress over W is below ``threshold`` x the progress the
            running gait makes in W on flat ground (default 0.25).
        hop_s: H, how long a blind hopping attempt lasts (default 2 s).
        run_speed_mps: expected running speed (default: the gait map's).
    """

    name = "naive"

    def __init__(
        self,
        env: Any,
        run: tuple[float, float] | None = None,
        hop: tuple[float, float] | None = None,
        window_s: float = 2.0,
        threshold: float = 0.25,
        hop_s: float = 2.0,
        run_speed_mps: float | None = None,
    ) -> None:
        super().__init__(env)
        cfg = self.config
        best = optimal_excitations(cfg.robot.name, cfg.robot)
        self.run = run or best["running"]
        self.hop = hop or best["hopping"]
        if run_speed_mps is None:
            from milligym.analysis.gait_map import load_optimal

            summary = load_optimal(cfg.robot.name) or {}
            run_speed_mps = (summary.get("optimal_running") or {}).get("speed_mps", 0.02)
        period = cfg.control_period_s
        self.window_steps = max(1, int(round(window_s / period)))
        self.hop_steps = max(1, int(round(hop_s / period)))
        self.threshold_mm = threshold * run_speed_mps * 1e3 * self.window_steps * period
        self._run_action = self.action_for(*self.run)
        self._hop_action = self.action_for(*self.hop)
        if cfg.version == "v1":
            # v1: the progress the robot can sense (camera displacement, or onboard the
            # self-sensed share of unblocked impacts times the expected progress)
            from milligym.agents.signals import Reader

            self._reader = Reader(cfg)
            self._expected_mm = run_speed_mps * 1e3 * period
        else:
            self._reader = None
            self._progress_index = self.feature("progress_mm")
        self.reset()

    def reset(self, seed: int | None = None, n_envs: int = 1) -> None:
        super().reset(seed, n_envs)
        self._hopping = np.zeros(n_envs, dtype=bool)
        self._timer = np.zeros(n_envs, dtype=np.int64)
        self._window = np.zeros((n_envs, self.window_steps))
        self._filled = np.zeros(n_envs, dtype=np.int64)
        self._started = np.zeros(n_envs, dtype=bool)

    def _act(self, obs, info):
        n = obs.shape[0]
        if self._hopping.shape[0] != n:
            self.reset(n_envs=n)
        if self._reader is None:
            progress = obs[:, self._progress_index]
        else:
            expected = np.full(n, self._expected_mm)
            progress = self._reader.progress_fraction(obs, expected) * expected
        # the first observation of an episode carries no progress: do not count it
        measured = self._started.copy()
        self._started[:] = True
        running = ~self._hopping
        upd = running & measured
        self._window[upd, 1:] = self._window[upd, :-1]
        self._window[upd, 0] = progress[upd]
        self._filled[upd] = np.minimum(self._filled[upd] + 1, self.window_steps)
        blocked = (
            running
            & (self._filled >= self.window_steps)
            & (self._window.sum(axis=1) < self.threshold_mm)
        )
        self._hopping |= blocked
        self._timer[blocked] = 0
        self._timer[self._hopping] += 1
        done_hopping = self._hopping & (self._timer > self.hop_steps)
        self._hopping &= ~done_hopping
        self._filled[done_hopping] = 0
        actions = np.where(self._hopping[:, None], self._hop_action, self._run_action)
        return actions
