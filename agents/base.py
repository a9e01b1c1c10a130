"""The policy interface and the simple baselines (constant, fixed gait, random)."""

from __future__ import annotations

from typing import Any

import numpy as np

from milligym.analysis.gait_map import gait_map, load_optimal
from milligym.envs.task import TaskConfig


def task_config(env: Any) -> TaskConfig:
    """The :class:`TaskConfig` of any MilliGait env flavour (wrapped or not)."""
    for candidate in (env, getattr(env, "unwrapped", None)):
        task = getattr(candidate, "task", None)
        if task is not None:
            return task.config
    if isinstance(env, TaskConfig):
        return env.validated()
    raise TypeError(f"cannot find a MilliGait task in {env!r}; pass a MilliGait env")


def optimal_excitations(robot_name: str, robot=None) -> dict[str, tuple[float, float]]:
    """Optimal running and hopping (frequency Hz, voltage V) from the robot's gait map.

    Shipped presets read ``milligym/data/gaitmap_<robot>.json`` (written by
    ``python -m milligym.analysis.gait_map --package-data``); other robots get a coarse
    map computed on the spot (24 x 10 cells x 4 seeds, a few seconds).
    """
    summary = load_optimal(robot_name)
    if summary is None:
        result = gait_map(
            robot or robot_name,
            np.geomspace(1.0, 400.0, 24),
            None if robot is None else np.linspace(10.0, robot.max_voltage_v, 10),
            seeds=4,
            progress=False,
        )
        summary = result.summary()
    out = {}
    for key in ("running", "hopping"):
        best = summary.get(f"optimal_{key}")
        if best is not None:
            out[key] = (float(best["frequency_hz"]), float(best["voltage_v"]))
    if "hopping" not in out:
        raise ValueError(f"robot {robot_name!r} has no hopping regime in its gait map")
    if "running" not in out:
        # no fast resonant gait (e.g. table2): 'running' is the fastest non-hop cell
        out["running"] = (200.0, 100.0)
    return out


class Policy:
    """Base class: batched ``act``; subclasses override :meth:`_act`."""

    name = "policy"

    def __init__(self, env: Any) -> None:
        self.config = task_config(env)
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

    # mapping between (Hz, V) and the env's action space
    def action_for(self, frequency_hz: float, voltage_v: float) -> np.ndarray:
        cfg = self.config
        if cfg.action_mode == "physical":
            return np.array([frequency_hz, voltage_v], dtype=np.float32)
        f_lo, f_hi = cfg.frequency_range_hz
        v_lo, v_hi = cfg.voltage_range_v
        a0 = 2.0 * np.log(frequency_hz / f_lo) / np.log(f_hi / f_lo) - 1.0
        a1 = 2.0 * (voltage_v - v_lo) / (v_hi - v_lo) - 1.0
        return np.clip(np.array([a0, a1], dtype=np.float32), -1.0, 1.0)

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
        cfg = self.config
        if cfg.action_mode == "physical":
            low = np.array([cfg.frequency_range_hz[0], cfg.voltage_range_v[0]])
            high = np.array([cfg.frequency_range_hz[1], cfg.voltage_range_v[1]])
        else:
            low, high = -np.ones(2), np.ones(2)
        return self._rng.uniform(low, high, (obs.shape[0], 2))
