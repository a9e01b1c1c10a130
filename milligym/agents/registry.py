"""Policies by name, for evaluate.py and user code.

Every name resolves from a task configuration (a :class:`~milligym.envs.TaskConfig` or
anything holding one), never from a live env:

=============  ====================================================================
``naive``      the paper's switcher (Sec. 6.2, Fig. 14): 2 s window, 2 s blind hop
``reactive``   (v1) the tuned reactive switcher (:mod:`milligym.agents.reactive`)
``planner``    (v1) the budget-aware rule-based planner (:mod:`milligym.agents.budget`)
``oracle``     v0: hop when an obstacle is near; v1: the planning oracle
               (:mod:`milligym.agents.planning_oracle`); needs ``obs_mode="privileged"``
``run``/``hop`` the gait map's optimal running / hopping excitation, held
``constant:F:V`` the constant drive F Hz, V V
``random``     uniformly random actions
=============  ====================================================================
or a path to a saved SB3 model (``.zip`` or a run folder).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from milligym.agents.base import ConstantPolicy, FixedGait, Policy, RandomPolicy, task_config
from milligym.agents.naive import NaiveSwitcher
from milligym.agents.oracle import OracleSwitcher
from milligym.agents.sb3_policy import SB3Policy

POLICY_NAMES = ("naive", "run", "hop", "random", "oracle")
#: the v1 baselines every robot resolves (the suite's hand-coded set plus the oracle)
V1_POLICY_NAMES = ("naive", "reactive", "planner", "oracle")
V1_ONLY = ("reactive", "planner")


def needs_privileged(name: str) -> bool:
    return name == "oracle"


def make_policy(name: str, env: Any) -> Policy:
    """A policy by name (see the module docstring), built for ``env``'s configuration."""
    if not isinstance(name, str):
        raise TypeError(f"policy name must be a str, got {name!r}")
    if name in V1_ONLY:
        config = task_config(env)
        if config.version != "v1":
            raise ValueError(
                f"policy {name!r} is a MilliGait-v1 baseline; this config is version "
                f"{config.version!r} (allowed for v0: {', '.join(POLICY_NAMES)})"
            )
        if name == "reactive":
            from milligym.agents.reactive import ReactiveSwitcher

            return ReactiveSwitcher(config)
        from milligym.agents.budget import BudgetPlanner

        return BudgetPlanner(config)
    if name == "naive":
        return NaiveSwitcher(env)
    if name in ("run", "hop"):
        return FixedGait(env, name)
    if name == "random":
        return RandomPolicy(env)
    if name == "oracle":
        if task_config(env).version == "v1":
            from milligym.agents.planning_oracle import PlanningOracle

            return PlanningOracle(env)
        return OracleSwitcher(env)
    if name.startswith("constant:"):
        parts = name.split(":")
        try:
            f, v = float(parts[1]), float(parts[2])
            if len(parts) != 3:
                raise ValueError
        except (IndexError, ValueError):
            raise ValueError(
                f"constant policy must be named 'constant:<frequency Hz>:<voltage V>', got {name!r}"
            ) from None
        policy = ConstantPolicy(env, f, v)
        policy.name = name
        return policy
    if name.endswith(".zip") or Path(name).exists():
        return SB3Policy(env, name)
    raise ValueError(
        f"unknown policy {name!r}; allowed: {', '.join(POLICY_NAMES + V1_ONLY)}, "
        "'constant:<F>:<V>' or a path to a saved model (.zip or run folder)"
    )
