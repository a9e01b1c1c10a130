"""A stable-baselines3 ``VecEnv`` over the batched kernel (no Python loop over envs).

SB3 cannot take a Gymnasium ``VectorEnv``; :class:`MilliGaitSB3VecEnv` implements SB3's
own contract on the same :class:`~milligym.envs.task.GaitTask`: same-step reset, the
final observation in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` for time-limit ends. Needs ``stable-baselines3``
(``pip install milligym[train]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields, replace
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as error:  # pragma: no cover - exercised without the extra
    raise ImportError(
        "milligym.envs.sb3 needs stable-baselines3: pip install 'milligym[train]'"
    ) from error

from milligym.envs.milli_gait import python_scalar
from milligym.envs.task import DEFAULT_HORIZON_STEPS, GaitTask, TaskConfig

TASK_FIELDS = tuple(f.name for f in fields(TaskConfig))
#: task-configuration fields that may change between steps (they enter only the reward
#: and the observation noise, not the simulator or the spaces)
RUNTIME_FIELDS = ("energy_weight", "progress_weight", "sensor_noise")


class MilliGaitSB3VecEnv(VecEnv):
    """``num_envs`` lanes of MilliGait-v0 for SB3 algorithms.

    Args:
        num_envs: lanes stepped together by one kernel call (in parallel threads).
        max_episode_steps: time limit in control periods (default
            ``DEFAULT_HORIZON_STEPS``, v0's 56 periods = 28 s).
        seed: base seed; lane i uses seed + i (episodes then continue each lane's
            generator, as a single env's resets without a seed do).
        reseed_on_reset: reseed every lane at each :meth:`reset` (so that repeated
            evaluations see the same episodes).
        **env_kwargs: any keyword argument of ``MilliGaitEnv``.
    """

    def __init__(
        self,
        num_envs: int = 8,
        max_episode_steps: int = DEFAULT_HORIZON_STEPS,
        seed: int | None = None,
        parallel: bool = True,
        reseed_on_reset: bool = False,
        **env_kwargs: Any,
    ):
        self.task = GaitTask(num_envs, TaskConfig(**env_kwargs), parallel=parallel)
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode = None
        low, high = self.task.action_bounds()
        super().__init__(
            num_envs,
            spaces.Box(self.task.obs_low, self.task.obs_high, dtype=np.float32),
            spaces.Box(low, high, dtype=np.float32),
        )
        self.env_kwargs = dict(env_kwargs)
        self._base_seed = seed
        self._reseed = bool(reseed_on_reset) and seed is not None
        self._rngs = [
            seeding.np_random(None if seed is None else seed + i)[0] for i in range(num_envs)
        ]
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(num_envs)

    # -------------------------------------------------------------- VecEnv API
    def reset(self) -> np.ndarray:
        seeds = self._seeds if any(s is not None for s in self._seeds) else [None] * self.num_envs
        if self._reseed:
            seeds = [self._base_seed + k for k in range(self.num_envs)]
        for lane, s in enumerate(seeds):
            if s is not None:
                self._rngs[lane], _ = seeding.np_random(int(s))
        self._reset_seeds()
        self.task.reset_lanes(np.arange(self.num_envs), self._rngs)
        self._returns[:] = 0.0
        return self.task.last_obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        out = self.task.step(self._actions, self._rngs)
        terminated, truncated = self.task.episode_end(out, self.max_episode_steps)
        dones = terminated | truncated
        rewards = out["reward"].astype(np.float32)
        self._returns += out["reward"]
        obs = self.task.last_obs.copy()
        infos: list[dict[str, Any]] = []
        for lane in range(self.num_envs):
            info = {
                k: python_scalar(v[lane])
                for k, v in out.items()
                if k not in ("obs", "reward", "terminated")
            }
            if dones[lane]:
                info["terminal_observation"] = obs[lane].copy()
                info["TimeLimit.truncated"] = bool(truncated[lane])
                info["episode"] = {
                    "r": float(self._returns[lane]),
                    "l": int(self.task.steps[lane]),
                    "t": 0.0,
                }
            infos.append(info)
        if np.any(dones):
            lanes = np.flatnonzero(dones)
            self.task.reset_lanes(lanes, [self._rngs[k] for k in lanes])
            self._returns[lanes] = 0.0
            obs[lanes] = self.task.last_obs[lanes]
        return obs, rewards, dones, infos

    def close(self) -> None:
        return None

    # The lanes share one task configuration and one batched simulator: attributes and
    # methods are batch-wide, so they are read, set or called once, for every lane.
    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """``attr_name`` of the task configuration (e.g. ``energy_weight``) or of this
        adapter, once per requested lane."""
        lanes = self._indices(indices)
        if attr_name in TASK_FIELDS:
            return [getattr(self.task.config, attr_name)] * len(lanes)
        return [getattr(self, attr_name)] * len(lanes)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        """Set an attribute for every lane: a task-configuration field that may change
        between steps (``RUNTIME_FIELDS``; checked like the constructor's) or an adapter
        attribute. A subset of lanes is refused: the lanes share one configuration."""
        self._whole_batch(indices, "set_attr")
        if attr_name in TASK_FIELDS:
            if attr_name not in RUNTIME_FIELDS:
                raise ValueError(
                    f"set_attr({attr_name!r}): this task field fixes the simulator and the "
                    f"spaces and cannot change after construction; fields that can: "
                    f"{', '.join(RUNTIME_FIELDS)} (build a new env for the others)"
                )
            self.task.config = replace(self.task.config, **{attr_name: value}).resolved()
            return
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        """Call a method of this adapter once (it acts on every lane) and return its result
        once per requested lane; a subset of lanes is refused."""
        lanes = self._indices(indices)
        self._whole_batch(indices, "env_method")
        result = getattr(self, method_name)(*method_args, **method_kwargs)
        return [result] * len(lanes)

    def _whole_batch(self, indices, what: str) -> None:
        lanes = self._indices(indices)
        if sorted(set(lanes)) != list(range(self.num_envs)):
            raise ValueError(
                f"{what}: indices {indices!r} select some lanes only; the lanes of "
                f"MilliGaitSB3VecEnv share one configuration, allowed: indices=None (all)"
            )

    # ------------------------------------------------------------ checkpoints
    def get_state(self) -> dict[str, Any]:
        """Everything that determines the next steps (task, simulator, generators), for an
        exact resume (picklable; restore with :meth:`set_state`)."""
        return {
            "task": self.task,
            "rngs": self._rngs,
            "returns": self._returns.copy(),
            "max_episode_steps": self.max_episode_steps,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` snapshot (taken from an adapter like this one)."""
        task = state["task"]
        if task.n_lanes != self.num_envs or task.config != self.task.config:
            raise ValueError(
                "the saved adapter state belongs to a different configuration "
                f"({task.n_lanes} lanes, {task.config!r}); expected {self.num_envs} lanes and "
                f"{self.task.config!r}"
            )
        self.task = task
        self._rngs = list(state["rngs"])
        self._returns = np.asarray(state["returns"], dtype=float).copy()
        self.max_episode_steps = int(state["max_episode_steps"])

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        from milligym.envs.render import Renderer

        renderer = Renderer()
        return [renderer.draw(self.task, lane, {}) for lane in range(self.num_envs)]

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
