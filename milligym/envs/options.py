"""Environment keyword arguments as the command-line tools take them: checked against the
task's fields, with the time limit (``max_episode_steps``) split off and, when not given,
derived from the registered time limit in seconds, so that a shorter control period keeps
the same episode duration."""

from __future__ import annotations

import math
from dataclasses import fields

from milligym.envs.task import TaskConfig
from milligym.registration import EPISODE_STEPS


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
    TaskConfig(**kwargs).resolved()  # every value checked, with a message naming it
    return kwargs, steps


def time_limit_s(env_id: str) -> float:
    """The registered episode duration of ``env_id`` (s): its time limit in control
    periods at the default control period."""
    if env_id not in EPISODE_STEPS:
        raise ValueError(f"{env_id!r} is not a MilliGait id; known: {', '.join(EPISODE_STEPS)}")
    return EPISODE_STEPS[env_id] * TaskConfig().control_period_s


def episode_steps(env_id: str, config: TaskConfig, explicit: int | None = None) -> int:
    """The time limit in control periods: ``explicit`` if given, else the registered
    duration (:func:`time_limit_s`) at ``config``'s control period, rounded up."""
    if explicit is not None:
        return int(explicit)
    return max(1, math.ceil(time_limit_s(env_id) / config.control_period_s - 1e-9))
