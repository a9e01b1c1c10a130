"""Physics core: the lumped hybrid model, its compiled kernels and the Python API."""

from milligym.physics.batch import BatchSimulator
from milligym.physics.gait import GAITS
from milligym.physics.metrics import WindowMetrics, window_metrics
from milligym.physics.presets import get_robot, robot_names
from milligym.physics.robot import LegMode, NondimGroups, Robot, mode_direction
from milligym.physics.simulator import (
    PeriodStats,
    SimulationError,
    SimulationResult,
    Simulator,
    simulate,
)
from milligym.physics.terrain import Surface, Terrain

__all__ = [
    "BatchSimulator",
    "GAITS",
    "LegMode",
    "NondimGroups",
    "PeriodStats",
    "Robot",
    "SimulationError",
    "SimulationResult",
    "Simulator",
    "Surface",
    "Terrain",
    "WindowMetrics",
    "get_robot",
    "mode_direction",
    "robot_names",
    "simulate",
    "window_metrics",
]
