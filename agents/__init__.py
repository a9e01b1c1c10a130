"""Baseline policies for MilliGait-v0 with one small interface (:class:`Policy`).

``reset(seed, n_envs)`` starts episodes on ``n_envs`` lanes; ``act(obs, info)`` maps a
batch of observations ``(n_envs, obs_dim)`` (or one ``(obs_dim,)``) to actions in the
env's action space. Build them with :func:`make_policy` by name.
"""

from agents.base import ConstantPolicy, FixedGait, Policy, RandomPolicy, optimal_excitations
from agents.naive import NaiveSwitcher
from agents.oracle import OracleSwitcher
from agents.registry import POLICY_NAMES, make_policy
from agents.sb3_policy import SB3Policy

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
    "optimal_excitations",
]
