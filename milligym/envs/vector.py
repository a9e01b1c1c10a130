"""Natively batched ``MilliGait-v0``: one kernel call steps every lane.

``gymnasium.make_vec("MilliGait-v0", num_envs=N)`` returns :class:`MilliGaitVectorEnv`
(``metadata["autoreset_mode"]`` is ``NEXT_STEP``: the step after a lane ends resets it
and ignores its action). Lane ``i`` of ``reset(seed=s)`` is seeded with ``s + i`` and
gives, bit for bit, the trajectory of a single env reset with seed ``s + i``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from milligym.envs.milli_gait import _render_fps
from milligym.envs.task import GaitTask, TaskConfig
from milligym.registration import EPISODE_STEPS

#: ``max_episode_steps`` default: the registered time limit of the config's version
VERSION_LIMIT = "version"


def lane_seeds(seed: int | list[int | None] | None, n: int) -> list[int | None]:
    """Gymnasium's convention: an int seeds lane i with seed + i."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed list must have one entry per env ({n}), got {len(seeds)}")
    return seeds


class MilliGaitVectorEnv(VectorEnv):
    """``num_envs`` lanes of :class:`~milligym.envs.MilliGaitEnv` in one batched kernel.

    Accepts every keyword argument of the single env, plus ``num_envs`` and
    ``max_episode_steps`` (the time limit in control periods; default: the registered
    limit of the ``version``, v0's 56). ``infos`` are dict-of-arrays with ``_key`` masks,
    as Gymnasium vector envs return them; v1 with ``obs_mode="privileged"`` adds
    ``infos["privileged_state"]`` (one :class:`~milligym.envs.task.LaneSnapshot` per lane,
    after this step's resets) for planning oracles.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_fps": 2,
    }

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None | str = VERSION_LIMIT,
        render_mode: str | None = None,
        parallel: bool = True,
        **env_kwargs: Any,
    ):
        config = TaskConfig(**env_kwargs)
        self.task = GaitTask(num_envs, config, parallel=parallel)
        self.num_envs = self.task.n_lanes
        if max_episode_steps == VERSION_LIMIT:
            max_episode_steps = EPISODE_STEPS[f"MilliGait-{self.task.config.version}"]
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or int(max_episode_steps) != max_episode_steps
            or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps must be a positive integer or None, got {max_episode_steps!r}"
            )
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be 'rgb_array' or None, got {render_mode!r}")
        self.render_mode = render_mode
        low, high = self.task.action_bounds()
        self.single_action_space = spaces.Box(low, high, dtype=np.float32)
        self.single_observation_space = spaces.Box(
            self.task.obs_low, self.task.obs_high, dtype=np.float32
        )
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.metadata = {
            **self.metadata,
            "render_fps": _render_fps(self.task.config.control_period_s),
        }
        self._rngs: list[np.random.Generator] = [
            seeding.np_random(None)[0] for _ in range(self.num_envs)
        ]
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._renderer = None
        self._last_infos: dict[str, Any] = {}
        cfg = self.task.config
        self._exposes_state = cfg.version == "v1" and cfg.obs_mode == "privileged"

    @property
    def config(self) -> TaskConfig:
        return self.task.config

    def to_physical(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.task.to_physical(np.asarray(actions, dtype=float))

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        seeds = lane_seeds(seed, self.num_envs)
        for lane, s in enumerate(seeds):
            if s is not None:
                self._rngs[lane], _ = seeding.np_random(s)
        lanes = np.arange(self.num_envs)
        self.task.reset_lanes(lanes, self._rngs)
        self._autoreset[:] = False
        infos: dict[str, Any] = {}
        if self._exposes_state:
            infos["privileged_state"] = self.task.privileged_states()
            infos["_privileged_state"] = np.ones(self.num_envs, dtype=bool)
        return self.task.last_obs.copy(), infos

    def step(self, actions):
        resetting = self._autoreset.copy()
        out = self.task.step(np.asarray(actions), self._rngs, active=~resetting)
        terminated, truncated = self.task.episode_end(out, self.max_episode_steps, ~resetting)
        rewards = np.where(resetting, 0.0, out["reward"])
        if np.any(resetting):
            lanes = np.flatnonzero(resetting)
            self.task.reset_lanes(lanes, [self._rngs[k] for k in lanes])
        obs = self.task.last_obs.copy()
        infos: dict[str, Any] = {}
        stepped = ~resetting
        for key, values in out.items():
            if key in ("obs", "reward", "terminated"):
                continue
            infos[key] = values
            infos["_" + key] = stepped.copy()
        if self._exposes_state:
            infos["privileged_state"] = self.task.privileged_states()
            infos["_privileged_state"] = np.ones(self.num_envs, dtype=bool)
        self._last_infos = infos
        self._autoreset = terminated | truncated
        return obs, rewards, terminated, truncated, infos

    def render(self):
        if self.render_mode is None:
            return None
        from milligym.envs.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer()
        info0 = {k: v[0] for k, v in self._last_infos.items() if not k.startswith("_")}
        return self._renderer.draw(self.task, 0, info0)

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
