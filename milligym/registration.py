"""Gymnasium registration of the MilliGait envs: ids, entry points and time limits.

The one source of each version's episode length (``EPISODE_STEPS``); the envs, the
training and the evaluation read it from here. Importing this module imports nothing
from the envs (entry points are strings, resolved by ``gymnasium.make``).

``MilliGait-v1`` ends its episodes itself (goal reached, mission budget spent, or a
tumble); its registered limit is only a safety net, longer than any budget a v1 task
row can draw (a test checks this against ``milligym.envs.robot_tasks``).
"""

from __future__ import annotations

#: time limit of each registered id, in control periods (v0: 56 x 0.5 s = 28 s)
EPISODE_STEPS = {"MilliGait-v0": 56, "MilliGait-v1": 100}

#: (single-env entry point, registration kwargs) of each id
_ENTRY_POINTS = {
    "MilliGait-v0": ("milligym.envs.milli_gait:MilliGaitEnv", {}),
    "MilliGait-v1": ("milligym.envs.milli_gait_v1:MilliGaitV1Env", {"version": "v1"}),
}


def registered_kwargs(env_id: str) -> dict:
    """The keyword arguments ``gymnasium.make(env_id)`` passes to the env (e.g. the v1
    version tag); ``ValueError`` for an id that is not a MilliGait id."""
    if env_id not in _ENTRY_POINTS:
        raise ValueError(f"{env_id!r} is not a MilliGait id; known: {', '.join(_ENTRY_POINTS)}")
    return dict(_ENTRY_POINTS[env_id][1])


def register_envs() -> None:
    """Register every MilliGait id with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, steps in EPISODE_STEPS.items():
        if env_id not in registry:
            entry_point, kwargs = _ENTRY_POINTS[env_id]
            register(
                id=env_id,
                entry_point=entry_point,
                vector_entry_point="milligym.envs.vector:MilliGaitVectorEnv",
                max_episode_steps=steps,
                kwargs=dict(kwargs),
            )
