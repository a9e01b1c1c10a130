"""Analyses built on the physics core (gait maps).

Names are imported on first use, so that ``python -m milligym.analysis.gait_map`` runs the
module once (an eager import here would make runpy warn that it was imported twice).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["Excitation", "GaitMap", "optimal_excitations"]  # and the submodule gait_map


def __getattr__(name: str) -> Any:
    if name in __all__:
        module = importlib.import_module("milligym.analysis.gait_map")
        return getattr(module, name)
    raise AttributeError(f"module 'milligym.analysis' has no attribute {name!r}")
