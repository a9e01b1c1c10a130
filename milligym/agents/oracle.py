"""An oracle that sees the obstacles (``obs_mode="privileged"``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from milligym.agents.base import Policy
from milligym.analysis.gait_map import optimal_excitations


class OracleSwitcher(Policy):
    """Hop exactly when an obstacle is just ahead, run otherwise.

    A reference for what good switching can reach; needs the privileged observation.

    Args:
        env: a MilliGait env with ``obs_mode="privileged"``.
        run, hop: (frequency Hz, voltage V); defaults from the robot's gait map.
        trigger_mm: start hopping when the next obstacle face is closer than this.
        min_height_mm: obstacles lower than this are run over.
    """

    name = "oracle"

    def __init__(
        self,
        env: Any,
        run: tuple[float, float] | None = None,
        hop: tuple[float, float] | None = None,
        trigger_mm: float = 4.0,
        min_height_mm: float = 0.15,
    ) -> None:
        super().__init__(env)
        cfg = self.config
        best = optimal_excitations(cfg.robot.name, cfg.robot)
        self._run_action = self.action_for(*(run or best["running"]))
        self._hop_action = self.action_for(*(hop or best["hopping"]))
        self._dist = self.feature("obstacle_distance_mm")
        self._height = self.feature("obstacle_height_mm")
        self.trigger_mm, self.min_height_mm = float(trigger_mm), float(min_height_mm)

    def _act(self, obs, info):
        near = (obs[:, self._dist] < self.trigger_mm) & (obs[:, self._height] > self.min_height_mm)
        return np.where(near[:, None], self._hop_action, self._run_action)
