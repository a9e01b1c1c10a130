"""milligym: gait switching of elastic, piezoelectric milli-robots.

The physics core (:mod:`milligym.physics`) simulates the lumped hybrid model of Qu, Zhang
and Oldham (2018) exactly and fast; the Gymnasium environment ``MilliGait-v0`` is
registered on import.
"""

from milligym._version import __version__
from milligym.physics import (
    GAITS,
    BatchSimulator,
    LegMode,
    PeriodStats,
    Robot,
    SimulationError,
    SimulationResult,
    Simulator,
    Surface,
    Terrain,
    get_robot,
    robot_names,
    simulate,
    window_metrics,
)
from milligym.registration import register_envs

register_envs()

__all__ = [
    "GAITS",
    "BatchSimulator",
    "LegMode",
    "PeriodStats",
    "Robot",
    "SimulationError",
    "SimulationResult",
    "Simulator",
    "Surface",
    "Terrain",
    "__version__",
    "get_robot",
    "robot_names",
    "simulate",
    "window_metrics",
]
