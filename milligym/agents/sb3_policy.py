"""A trained stable-baselines3 model as a :class:`~agents.base.Policy`."""

from __future__ import annotations

import json
import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from milligym._io import stats_path
from milligym.agents.base import Policy
from milligym.agents.palette import GaitPalette
from milligym.envs.actions import grid_to_action
from milligym.envs.sensing import N_PRIVILEGED_FEATURES, hidden_features
from milligym.envs.task import TaskConfig
from milligym.registration import EPISODE_STEPS, registered_kwargs

ALGORITHMS = ("ppo", "sac", "td3", "a2c", "recurrentppo")


def algorithm_class(name: str):
    """The stable-baselines3 (or sb3-contrib) class of an algorithm name."""
    key = name.lower().replace("_", "").replace("-", "")
    if key in ("recurrentppo", "ppolstm"):
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    import stable_baselines3 as sb3

    classes = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "a2c": sb3.A2C}
    if key not in classes:
        raise ValueError(f"unknown algorithm {name!r}; allowed: {', '.join(ALGORITHMS)}")
    return classes[key]


def privileged_critic(config: dict) -> bool:
    """Whether a run's configuration trains a value network on the privileged observation
    (``train.py --critic privileged``, :mod:`milligym.agents.asymmetric`)."""
    return config.get("critic", "own") == "privileged"


@dataclass(frozen=True)
class SavedModel:
    """A saved model and what it needs to act as it was trained, wherever it sits.

    Attributes:
        model: the ``.zip``.
        config: the training configuration (``config.json`` of a train.py run; empty if
            none was found).
        stats: its observation-normalisation statistics, or ``None``.
        layout: where it was found: ``"run"`` (a train.py run folder), ``"checkpoint"``
            (its ``checkpoints/`` or ``best/``), ``"rl-zoo3"`` or ``"model"`` (a bare zip).
    """

    model: Path
    config: dict
    stats: Path | None
    layout: str


def locate_model(path: str | Path) -> SavedModel:
    """Find a model's configuration and normalisation statistics: a train.py run folder
    (``best_model.zip``, else ``model.zip``), any zip inside one (``checkpoints/``,
    ``best/``), an rl-zoo3 experiment folder or model (statistics in
    ``<folder>/<env id>/vecnormalize.pkl``), or a bare zip."""
    p = Path(path)
    if p.is_dir():
        for candidate in ("best_model.zip", "model.zip"):
            if (p / candidate).is_file():
                return locate_model(p / candidate)
        zips = sorted(p.glob("*.zip"))
        if len(zips) == 1:
            return locate_model(zips[0])
        raise ValueError(
            f"folder {str(p)!r} holds no best_model.zip or model.zip"
            + (f" and {len(zips)} other zips; name one" if zips else "")
        )
    if not p.is_file():
        raise ValueError(f"model file {str(p)!r} does not exist")
    if not zipfile.is_zipfile(p):
        raise ValueError(f"model file {str(p)!r} is not a stable-baselines3 zip archive")
    folder = p.parent
    nested = folder.name in ("checkpoints", "best")
    run_dir = folder.parent if nested else folder
    config_path = run_dir / "config.json"
    if config_path.is_file():
        try:
            config = json.loads(config_path.read_text())
        except json.JSONDecodeError as error:
            raise ValueError(f"{config_path} is not valid JSON: {error}") from error
        stats = stats_path(p) if stats_path(p).is_file() else None
        if config.get("normalize") and stats is None:
            raise ValueError(
                f"{p} was trained with observation normalisation but its statistics "
                f"{stats_path(p).name} are missing"
            )
        return SavedModel(p, config, stats, "checkpoint" if nested else "run")
    if stats_path(p).is_file():
        return SavedModel(p, {}, stats_path(p), "model")
    zoo_stats = sorted(folder.glob("*/vecnormalize.pkl"))
    zoo_configs = sorted(folder.glob("*/config.yml"))
    if zoo_configs:
        if len(zoo_stats) > 1:
            raise ValueError(f"{folder} holds several rl-zoo3 statistics {zoo_stats}; name one")
        normalize = _zoo_normalize(zoo_configs[0])
        if normalize and not zoo_stats:
            raise ValueError(
                f"{p} was trained by rl-zoo3 with normalisation ({zoo_configs[0]}) but "
                f"{zoo_configs[0].parent / 'vecnormalize.pkl'} is missing"
            )
        return SavedModel(p, {}, zoo_stats[0] if zoo_stats else None, "rl-zoo3")
    return SavedModel(p, {}, None, "model")


def _zoo_normalize(config_yml: Path) -> bool:
    """Whether an rl-zoo3 ``config.yml`` (pairs of [key, value]) turns normalisation on."""
    try:
        import yaml
    except ImportError:  # rl-zoo3 installs PyYAML; without it, trust the statistics file
        return False

    class ZooLoader(yaml.SafeLoader):
        """Safe YAML plus the one Python tag rl-zoo3 writes (an OrderedDict of pairs)."""

    def ordered_pairs(loader, node):
        return loader.construct_sequence(node.value[0], deep=True)

    ZooLoader.add_constructor(
        "tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered_pairs
    )
    try:
        data = yaml.load(config_yml.read_text(), Loader=ZooLoader) or []  # noqa: S506
    except yaml.YAMLError as error:
        raise ValueError(f"{config_yml} is not readable YAML: {error}") from error
    pairs = dict(data) if isinstance(data, list) else dict(data or {})
    value = pairs.get("normalize", False)
    return bool(value) and value not in ("False", "false")


def resolve_model_path(path: str | Path) -> Path:
    """The model zip that :func:`locate_model` finds for ``path``."""
    return locate_model(path).model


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
        saved = locate_model(path)
        model_path = saved.model
        config = saved.config
        algo = algo or config.get("algo") or "ppo"
        try:
            self.model = algorithm_class(algo).load(str(model_path), device=device)
        except (zipfile.BadZipFile, KeyError, ValueError, RuntimeError, EOFError) as error:
            raise ValueError(
                f"cannot load {str(model_path)!r} as a {algo} model: {error}"
            ) from error
        self.name = f"sb3:{algo}:{_run_label(saved)}"
        self.recurrent = algorithm_class(algo).__name__ == "RecurrentPPO"
        self._norm = None
        if saved.stats is not None:
            try:
                with saved.stats.open("rb") as handle:
                    self._norm = pickle.load(handle)
            except (pickle.UnpicklingError, EOFError, AttributeError) as error:
                raise ValueError(
                    f"{saved.stats} is not readable normalisation data: {error}"
                ) from error
        trained_on = config.get("env_id")
        if trained_on in EPISODE_STEPS:
            version = TaskConfig(**registered_kwargs(trained_on)).version
            if version != self.config.version:
                raise ValueError(
                    f"model {str(model_path)!r} was trained on {trained_on} (task version "
                    f"{version!r}) and this env is version {self.config.version!r}: "
                    f"evaluate it with --env {trained_on} (evaluate(..., "
                    f"env_id={trained_on!r}))"
                )
        expected = self.model.observation_space.shape
        given = len(self.config.obs_names)
        #: zeros appended to each observation: a privileged critic's features, which the
        #: actor does not read (milligym/agents/asymmetric.py), for a tracked env
        self._unread = N_PRIVILEGED_FEATURES * (
            privileged_critic(config) and self.config.obs_mode == "tracked"
        )
        if expected != (given + self._unread,):
            raise ValueError(
                f"model {str(model_path)!r} expects observations of shape "
                f"{expected}, this env gives ({given},)"
            )
        #: columns zeroed in each observation: the privileged features the run was
        #: trained without (its ``hide_privileged``), so it sees what it learned on
        self._hidden = _hidden_columns(config, self.config, model_path)
        self._state = None
        self._episode_start = None
        #: the discrete action set the model acts on: a drive grid's shape, a palette's
        #: name, or None (the env's continuous actions)
        self.action_set, self._to_env_action = _discrete_actions(
            self.model, config, model_path, self.config
        )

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
        if self._hidden.size:
            obs = obs.copy()
            obs[:, self._hidden] = 0.0
        if self._unread:
            obs = np.concatenate([obs, np.zeros((obs.shape[0], self._unread), obs.dtype)], axis=1)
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
        if self._to_env_action is None:
            return action
        return self._to_env_action(action)


def _hidden_columns(config: dict, task_config: TaskConfig, model_path: Path) -> np.ndarray:
    """Where the privileged features that a run hid lie in this env's observation."""
    trained = tuple(config.get("env_kwargs", {}).get("hide_privileged") or ())
    here = tuple(task_config.hide_privileged or ())
    if not trained and not here:
        return np.zeros(0, dtype=np.int64)
    shown = set(here) - set(trained)
    if shown:
        raise ValueError(
            f"model {str(model_path)!r} was trained seeing the privileged groups "
            f"{sorted(shown)} that this env hides (hide_privileged={here!r}): evaluate it "
            f"with hide_privileged={trained!r} or without hiding"
        )
    names = task_config.obs_names
    hidden = set(hidden_features(trained))
    return np.array([k for k, name in enumerate(names) if name in hidden], dtype=np.int64)


def _run_label(saved: SavedModel) -> str:
    folder = saved.model.parent
    if saved.layout == "checkpoint":
        return f"{folder.parent.name}/{saved.model.stem}"
    return folder.name


def _discrete_actions(model, config: dict, model_path: Path, task_config):
    """(action set, indices -> env actions) of a model on discrete actions (``(None,
    None)``: continuous): a drive
    grid (``MultiDiscrete`` (frequencies, voltages)) or the gait palette (``Discrete``),
    read from the model's own action space and checked against its configuration."""
    from gymnasium import spaces

    space = model.action_space
    saved_grid, saved_palette = config.get("action_grid"), config.get("action_palette")
    if isinstance(space, spaces.Discrete):
        palette_name = saved_palette or "gaits"
        palette = GaitPalette.of(task_config, palette_name)
        if saved_grid is not None or palette.size != int(space.n):
            raise ValueError(
                f"model {str(model_path)!r} acts on {space} but the gait palette of this env "
                f"has {palette.size} drives"
                + (f" (its configuration names the action grid {saved_grid})" if saved_grid else "")
            )
        return palette_name, palette.to_action
    if saved_palette is not None:
        raise ValueError(
            f"model {str(model_path)!r}: its configuration names the action palette "
            f"{saved_palette!r} but the model's action space is {space}"
        )
    grid = None
    if isinstance(space, spaces.MultiDiscrete):
        if space.nvec.shape != (2,):
            raise ValueError(
                f"model {str(model_path)!r} acts on MultiDiscrete{space.nvec.tolist()}; a drive "
                "grid has two axes (frequencies, voltages)"
            )
        grid = (int(space.nvec[0]), int(space.nvec[1]))
    if saved_grid is not None and (grid is None or tuple(saved_grid) != grid):
        raise ValueError(
            f"model {str(model_path)!r}: its configuration names the action grid {saved_grid} "
            f"but the model's action space is {space}"
        )
    if grid is None:
        return None, None
    return grid, lambda action: grid_to_action(task_config, grid, action)
