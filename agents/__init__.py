"""The baseline policies, for scripts run from a clone: a re-export of
:mod:`milligym.agents` (their one home; this folder is not installed)."""

from milligym.agents import *  # noqa: F403
from milligym.agents import __all__  # noqa: F401
