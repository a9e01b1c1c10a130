"""Environment keyword arguments as the command-line tools take them: checked against the
task's fields, with the time limit (``max_episode_steps``) split off and, when not given,
derived from the registered time limit in seconds, so that a shorter control period keeps
the same episode duration."""

from __future__ import annotations

import math
from dataclasses import fields

from milligym.envs.task import TaskConfig
from milligym.registration import EPISODE_STEPS, registered_kwargs


def task_config_for(env_id: str, env_kwargs: dict) -> TaskConfig:
    """The resolved task configuration ``gymnasium.make(env_id, **env_kwargs)`` builds
    (the id's registered keyword arguments, e.g. ``version="v1"``, under ``env_kwargs``)."""
    return TaskConfig(**{**registered_kwargs(env_id), **env_kwargs}).resolved()


def split_env_kwargs(env_id: str, env_kwargs: dict) -> tuple[dict, int | None]:
    """(task keyword arguments, explicit time limit in control periods or ``None``) of
    ``env_kwargs``; unknown keys and bad values raise ``ValueError`` naming them."""
    kwargs = dict(env_kwargs)
    steps = kwargs.pop("max_episode_steps", None)
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise ValueError(f"max_episode_steps must be a positive integer, got {steps!r}")
    allowed = [f.name for f in fields(TaskConfig)]
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ValueError(
            f"unknown env argument(s) {', '.join(unknown)} for {env_id}; allowed: "
            f"{', '.join(allowed + ['max_episode_steps'])}"
        )
    task_config_for(env_id, kwargs)  # every value checked, with a message naming it
    return kwargs, steps


def time_limit_s(env_id: str) -> float:
    """The registered episode duration of ``env_id`` (s): its time limit in control
    periods at the default control period."""
    if env_id not in EPISODE_STEPS:
        raise ValueError(f"{env_id!r} is not a MilliGait id; known: {', '.join(EPISODE_STEPS)}")
    return EPISODE_STEPS[env_id] * task_config_for(env_id, {}).control_period_s


def episode_steps(env_id: str, env_kwargs: dict, explicit: int | None = None) -> int:
    """The time limit in control periods: ``explicit`` if given, else the registered
    duration (:func:`time_limit_s`) at the control period of ``env_id`` made with
    ``env_kwargs``, rounded up."""
    if explicit is not None:
        return int(explicit)
    period = task_config_for(env_id, env_kwargs).control_period_s
    return max(1, math.ceil(time_limit_s(env_id) / period - 1e-9))
