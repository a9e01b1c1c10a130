"""Policies by name, for evaluate.py and user code."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from milligym.agents.base import FixedGait, Policy, RandomPolicy
from milligym.agents.naive import NaiveSwitcher
from milligym.agents.oracle import OracleSwitcher
from milligym.agents.sb3_policy import SB3Policy

POLICY_NAMES = ("naive", "run", "hop", "random", "oracle")


def needs_privileged(name: str) -> bool:
    return name == "oracle"


def make_policy(name: str, env: Any) -> Policy:
    """``naive``, ``run``, ``hop``, ``random``, ``oracle``, or a path to a saved SB3 model
    (``.zip`` or a run folder)."""
    if name == "naive":
        return NaiveSwitcher(env)
    if name in ("run", "hop"):
        return FixedGait(env, name)
    if name == "random":
        return RandomPolicy(env)
    if name == "oracle":
        return OracleSwitcher(env)
    if name.endswith(".zip") or Path(name).exists():
        return SB3Policy(env, name)
    raise ValueError(
        f"unknown policy {name!r}; allowed: {', '.join(POLICY_NAMES)} or a path "
        "to a saved model (.zip or run folder)"
    )
