"""Baseline policies for the MilliGait envs with one small interface (:class:`Policy`).

``reset(seed, n_envs)`` starts episodes on ``n_envs`` lanes; ``act(obs, info)`` maps a
batch of observations ``(n_envs, obs_dim)`` (or one ``(obs_dim,)``) to actions in the
env's action space. Build them from a task configuration (or an env) with
:func:`make_policy` by name.
"""

from milligym.agents.base import ConstantPolicy, FixedGait, Policy, RandomPolicy, task_config
from milligym.agents.naive import NaiveSwitcher
from milligym.agents.oracle import OracleSwitcher
from milligym.agents.registry import POLICY_NAMES, make_policy
from milligym.agents.sb3_policy import SB3Policy

__all__ = [
    "POLICY_NAMES",
    "ConstantPolicy",
    "FixedGait",
    "NaiveSwitcher",
    "OracleSwitcher",
    "Policy",
    "RandomPolicy",
    "SB3Policy",
    "make_policy",
    "task_config",
]
