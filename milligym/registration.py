"""Gymnasium registration of the MilliGait envs: ids, entry points and time limits.

The one source of each version's episode length (``EPISODE_STEPS``); the envs, the
training and the evaluation read it from here. Importing this module imports nothing
from the envs (entry points are strings, resolved by ``gymnasium.make``).
"""

from __future__ import annotations

#: time limit of each registered id, in control periods (v0: 56 x 0.5 s = 28 s)
EPISODE_STEPS = {"MilliGait-v0": 56}


def register_envs() -> None:
    """Register every MilliGait id with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, steps in EPISODE_STEPS.items():
        if env_id not in registry:
            register(
                id=env_id,
                entry_point="milligym.envs.milli_gait:MilliGaitEnv",
                vector_entry_point="milligym.envs.vector:MilliGaitVectorEnv",
                max_episode_steps=steps,
            )
