"""A trained stable-baselines3 model as a :class:`~agents.base.Policy`."""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from milligym._io import stats_path
from milligym.agents.base import Policy
from milligym.envs.actions import grid_to_action

ALGORITHMS = ("ppo", "sac", "td3", "a2c", "recurrentppo")


def _algo_class(name: str):
    name = name.lower().replace("_", "").replace("-", "")
    if name in ("recurrentppo", "ppolstm"):
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    import stable_baselines3 as sb3

    classes = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "a2c": sb3.A2C}
    if name not in classes:
        raise ValueError(f"unknown algorithm {name!r}; allowed: {', '.join(ALGORITHMS)}")
    return classes[name]


def resolve_model_path(path: str | Path) -> Path:
    """A model zip, or a run folder holding ``best_model.zip`` / ``model.zip``."""
    p = Path(path)
    if p.is_dir():
        for candidate in ("best_model.zip", "model.zip"):
            if (p / candidate).is_file():
                return p / candidate
        raise ValueError(f"run folder {str(p)!r} holds no best_model.zip or model.zip")
    if not p.is_file():
        raise ValueError(f"model file {str(p)!r} does not exist")
    if not zipfile.is_zipfile(p):
        raise ValueError(f"model file {str(p)!r} is not a stable-baselines3 zip archive")
    return p


class SB3Policy(Policy):
    """Load a saved SB3 model (and the run's normalisation statistics); act deterministically.

    Args:
        env: the env it will drive (its observation layout must match training's).
        path: ``model.zip`` / ``best_model.zip`` or the run folder written by train.py.
        algo: algorithm name; default read from the run's ``config.json``.
        device: torch device.
    """

    name = "sb3"

    def __init__(
        self, env: Any, path: str | Path, algo: str | None = None, device: str = "cpu"
    ) -> None:
        super().__init__(env)
        model_path = resolve_model_path(path)
        run_dir = model_path.parent
        config = {}
        if (run_dir / "config.json").is_file():
            try:
                config = json.loads((run_dir / "config.json").read_text())
            except json.JSONDecodeError as error:
                raise ValueError(f"{run_dir / 'config.json'} is not valid JSON: {error}") from error
        algo = algo or config.get("algo") or "ppo"
        try:
            self.model = _algo_class(algo).load(str(model_path), device=device)
        except (zipfile.BadZipFile, KeyError, ValueError, RuntimeError, EOFError) as error:
            raise ValueError(
                f"cannot load {str(model_path)!r} as a {algo} model: {error}"
            ) from error
        self.name = f"sb3:{algo}:{model_path.parent.name}"
        self.recurrent = _algo_class(algo).__name__ == "RecurrentPPO"
        self._norm = None
        stats = stats_path(model_path)
        if config.get("normalize") and not stats.is_file():
            raise ValueError(
                f"{model_path} was trained with observation normalisation but "
                f"its statistics {stats.name} are missing"
            )
        if stats.is_file():
            try:
                with stats.open("rb") as handle:
                    self._norm = pickle.load(handle)
            except (pickle.UnpicklingError, EOFError, AttributeError) as error:
                raise ValueError(f"{stats} is not readable normalisation data: {error}") from error
        expected = self.model.observation_space.shape
        if expected != (len(self.config.obs_names),):
            raise ValueError(
                f"model {str(model_path)!r} expects observations of shape "
                f"{expected}, this env gives ({len(self.config.obs_names)},)"
            )
        self._state = None
        self._episode_start = None
        self._grid = config.get("action_grid")

    def reset(self, seed: int | None = None, n_envs: int = 1) -> None:
        super().reset(seed, n_envs)
        self._state = None
        self._episode_start = np.ones(n_envs, dtype=bool)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self._norm is None or not getattr(self._norm, "norm_obs", True):
            return obs
        rms = self._norm.obs_rms
        clip = getattr(self._norm, "clip_obs", 10.0)
        eps = getattr(self._norm, "epsilon", 1e-8)
        return np.clip((obs - rms.mean) / np.sqrt(rms.var + eps), -clip, clip).astype(np.float32)

    def _act(self, obs, info):
        obs = self.normalize(obs)
        if self.recurrent:
            if self._episode_start is None or self._episode_start.shape[0] != obs.shape[0]:
                self._episode_start = np.ones(obs.shape[0], dtype=bool)
            action, self._state = self.model.predict(
                obs, state=self._state, episode_start=self._episode_start, deterministic=True
            )
            self._episode_start = np.zeros(obs.shape[0], dtype=bool)
            return self._to_env(action)
        action, _ = self.model.predict(obs, deterministic=True)
        return self._to_env(action)

    def _to_env(self, action):
        if self._grid is None:
            return action
        return grid_to_action(self.config, self._grid, action)
