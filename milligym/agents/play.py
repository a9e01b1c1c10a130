"""Play policies on seeded v1 episodes (one episode per seed, every lane in one batch).

The same seeds give every policy the same robots, courses, missions and sensor noise
(common random numbers), so differences between policies are paired. Used by the tuner
(:mod:`milligym.agents.tune`), the best-fixed-drive search and the suite scores
(:mod:`milligym.agents.scores`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from milligym.envs.actions import ActionMap
from milligym.envs.task import TaskConfig
from milligym.envs.vector import MilliGaitVectorEnv


@dataclass(frozen=True)
class Episodes:
    """Per-episode results, one entry per seed (arrays)."""

    seeds: np.ndarray
    returns: np.ndarray
    success: np.ndarray
    energy_mj: np.ndarray
    steps: np.ndarray
    distance_mm: np.ndarray
    mission_mm: np.ndarray  # the mission distance D
    budget_s: np.ndarray  # the mission budget T

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))


def _env(env_kwargs: dict, n: int) -> MilliGaitVectorEnv:
    kwargs = {"version": "v1", "on_simulation_error": "truncate", **env_kwargs}
    return MilliGaitVectorEnv(num_envs=n, **kwargs)


def play(policy: Any, env_kwargs: dict, seeds, chunk: int = 64, record: Any = None) -> Episodes:
    """Play one episode per seed with ``policy`` (a :class:`~milligym.agents.Policy`).

    ``record(obs, actions, rewards, live)``, if given, is called after every step with
    the observations the actions were chosen on, the actions, the rewards and the mask
    of lanes whose episode was still running (lanes of one chunk in seed order)."""
    seeds = np.asarray(list(seeds), dtype=np.int64)
    parts = []
    for start in range(0, len(seeds), chunk):
        part = seeds[start : start + chunk]
        venv = _env(env_kwargs, len(part))
        obs, info = venv.reset(seed=[int(s) for s in part])
        policy.reset(seed=int(part[0]), n_envs=len(part))
        parts.append(_run(venv, lambda o, i: policy.act(o, i), obs, info, part, record))
    return _concat(parts)


def play_constant(
    drives: np.ndarray, env_kwargs: dict, seeds, chunk: int = 512
) -> dict[tuple[float, float], Episodes]:
    """Every constant drive ``(frequency Hz, voltage V)`` of ``drives`` on every seed, the
    lanes of all drives batched together."""
    drives = np.asarray(drives, dtype=float).reshape(-1, 2)
    seeds = np.asarray(list(seeds), dtype=np.int64)
    config = TaskConfig(**{"version": "v1", **env_kwargs}).resolved()
    action_map = ActionMap.of(config)
    lane_drive = np.repeat(np.arange(len(drives)), len(seeds))
    lane_seed = np.tile(seeds, len(drives))
    results: list[Episodes] = []
    for start in range(0, len(lane_seed), chunk):
        sl = slice(start, start + chunk)
        actions = action_map.encode(drives[lane_drive[sl], 0], drives[lane_drive[sl], 1])
        venv = _env(env_kwargs, len(lane_seed[sl]))
        obs, info = venv.reset(seed=[int(s) for s in lane_seed[sl]])
        results.append(_run(venv, lambda o, i, a=actions: a, obs, info, lane_seed[sl]))
    every = _concat(results)
    out = {}
    for k, (f, v) in enumerate(drives):
        mask = lane_drive == k
        out[(float(f), float(v))] = Episodes(
            *(getattr(every, name)[mask] for name in Episodes.__dataclass_fields__)
        )
    return out


def _run(venv, act, obs, info, seeds, record=None) -> Episodes:
    n = len(seeds)
    done = np.zeros(n, dtype=bool)
    ret = np.zeros(n)
    success = np.zeros(n, dtype=bool)
    energy = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    dist = np.zeros(n)
    mission = np.zeros(n)
    budget = np.zeros(n)
    while not done.all():
        actions = act(obs, info)
        chosen_on = None if record is None else np.array(obs, copy=True)
        obs, rewards, term, trunc, info = venv.step(actions)
        live = ~done
        if record is not None:
            record(chosen_on, actions, rewards, live)
        ret[live] += rewards[live]
        steps[live] += 1
        ended = live & (term | trunc)
        success[ended] = info["is_success"][ended]
        energy[ended] = info["episode_energy_j"][ended] * 1e3
        dist[ended] = info["distance_m"][ended] * 1e3
        mission[ended] = info["mission_distance_m"][ended] * 1e3
        budget[ended] = info["budget_s"][ended]
        done |= ended
    venv.close()
    return Episodes(np.asarray(seeds), ret, success, energy, steps, dist, mission, budget)


def _concat(parts: list[Episodes]) -> Episodes:
    return Episodes(
        *(
            np.concatenate([getattr(p, name) for p in parts])
            for name in Episodes.__dataclass_fields__
        )
    )
