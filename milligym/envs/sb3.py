"""A stable-baselines3 ``VecEnv`` over the batched kernel (no Python loop over envs).

SB3 cannot take a Gymnasium ``VectorEnv``; :class:`MilliGaitSB3VecEnv` implements SB3's
own contract on the same :class:`~milligym.envs.task.GaitTask`: same-step reset, the
final observation in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` for time-limit ends. Needs ``stable-baselines3``
(``pip install milligym[train]``).
"""

from __future__ import annotations

from collections.abc import Sequence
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

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        method = getattr(self, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._indices(indices)]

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
