"""The policy interface and the simple baselines (constant, fixed gait, random).

A policy is built from a :class:`~milligym.envs.TaskConfig` or anything that holds one
(any MilliGait env flavour, wrapped or not, or its :class:`~milligym.envs.GaitTask`): it
needs the configuration only (robot, action map, observation layout), never a live env.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.actions import ActionMap
from milligym.envs.task import GaitTask, TaskConfig


def task_config(source: Any) -> TaskConfig:
    """The resolved :class:`TaskConfig` of ``source``: a TaskConfig, a GaitTask, or any
    MilliGait env flavour (wrapped or not)."""
    if isinstance(source, TaskConfig):
        return source.resolved()
    if isinstance(source, GaitTask):
        return source.config
    for candidate in (source, getattr(source, "unwrapped", None)):
        task = getattr(candidate, "task", None)
        if isinstance(task, GaitTask):
            return task.config
    raise TypeError(
        f"cannot find a MilliGait task configuration in {source!r}; pass a TaskConfig or "
        "a MilliGait env"
    )


class Policy:
    """Base class: batched ``act``; subclasses override :meth:`_act`."""

    name = "policy"

    def __init__(self, env: Any) -> None:
        self.config = task_config(env)
        self.actions = ActionMap.of(self.config)
        self.n_envs = 1
        self._rng = np.random.default_rng(None)

    def reset(self, seed: int | None = None, n_envs: int = 1) -> None:
        self.n_envs = int(n_envs)
        self._rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray, info: dict | None = None) -> np.ndarray:
        obs = np.asarray(obs)
        single = obs.ndim == 1
        batch = obs[None, :] if single else obs
        actions = np.asarray(self._act(batch, info or {}), dtype=np.float32)
        return actions[0] if single else actions

    def _act(self, obs: np.ndarray, info: dict) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def action_for(self, frequency_hz: float, voltage_v: float) -> np.ndarray:
        """The env action of the drive (frequency Hz, voltage V)."""
        return self.actions.encode(frequency_hz, voltage_v)

    def feature(self, name: str) -> int:
        names = self.config.obs_names
        if name not in names:
            raise ValueError(
                f"{self.name} needs observation {name!r}; this env observes "
                f"{', '.join(names)} (use obs_mode='privileged' for obstacles)"
            )
        return names.index(name)


class ConstantPolicy(Policy):
    """The same (frequency, voltage) drive forever."""

    name = "constant"

    def __init__(self, env: Any, frequency_hz: float, voltage_v: float) -> None:
        super().__init__(env)
        self.frequency_hz, self.voltage_v = float(frequency_hz), float(voltage_v)
        self._action = self.action_for(self.frequency_hz, self.voltage_v)

    def _act(self, obs, info):
        return np.tile(self._action, (obs.shape[0], 1))


class FixedGait(ConstantPolicy):
    """``FixedGait(env, "run")`` or ``"hop"``: the gait map's optimal excitation."""

    def __init__(self, env: Any, gait: str) -> None:
        if gait not in ("run", "hop"):
            raise ValueError(f"gait must be 'run' or 'hop', got {gait!r}")
        cfg = task_config(env)
        best = optimal_excitations(cfg.robot.name, cfg.robot)
        f, v = best["running" if gait == "run" else "hopping"]
        super().__init__(env, f, v)
        self.name = gait


class RandomPolicy(Policy):
    """Uniformly random actions over the action space (seeded by :meth:`reset`)."""

    name = "random"

    def _act(self, obs, info):
        low, high = self.actions.bounds()
        return self._rng.uniform(low.astype(float), high.astype(float), (obs.shape[0], 2))
