"""Baseline policies for the MilliGait envs with one small interface (:class:`Policy`).

``reset(seed, n_envs)`` starts episodes on ``n_envs`` lanes; ``act(obs, info)`` maps a
batch of observations ``(n_envs, obs_dim)`` (or one ``(obs_dim,)``) to actions in the
env's action space. Build them from a task configuration (or an env) with
:func:`make_policy` by name. For ``MilliGait-v1``: the paper's ``naive`` switcher, the
tuned ``reactive`` switcher, the budget ``planner`` and the planning ``oracle``;
:mod:`milligym.agents.scores` holds the normalised score, the headroom and the suite
measurement.
"""

from milligym.agents.base import ConstantPolicy, FixedGait, Policy, RandomPolicy, task_config
from milligym.agents.budget import BudgetPlanner
from milligym.agents.naive import NaiveSwitcher
from milligym.agents.oracle import OracleSwitcher
from milligym.agents.planning_oracle import PlanningOracle
from milligym.agents.reactive import ReactiveSwitcher
from milligym.agents.registry import POLICY_NAMES, V1_POLICY_NAMES, make_policy
from milligym.agents.sb3_policy import SB3Policy

__all__ = [
    "POLICY_NAMES",
    "V1_POLICY_NAMES",
    "BudgetPlanner",
    "ConstantPolicy",
    "FixedGait",
    "NaiveSwitcher",
    "OracleSwitcher",
    "PlanningOracle",
    "Policy",
    "RandomPolicy",
    "ReactiveSwitcher",
    "SB3Policy",
    "make_policy",
    "task_config",
]
