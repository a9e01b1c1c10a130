"""Pieces shared by the check suites: the paper's drive voltages, the Fig. 4 frequency
grid and the preset summary printed above a robot's checks."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from milligym.physics import Robot
from milligym.validation.report import Settings


def paper_voltages(robot: Robot, wanted: Sequence[float]) -> list[float]:
    """The voltages of ``wanted`` (V) that ``robot`` may be driven at."""
    return [v for v in wanted if v <= robot.max_voltage_v]


def fig4_frequencies(settings: Settings) -> np.ndarray:
    """The log-frequency grid 1-1000 Hz of the Fig. 4 sweeps (Hz)."""
    return np.geomspace(1.0, 1000.0, 3 * settings.sweep_points_per_decade + 1)


def robot_summary(robot: Robot) -> str:
    """The preset as simulated: ``Robot.describe()`` plus the derived scales per voltage."""
    mode = robot.modes[0]
    m_s = mode.modal_mass_kg + robot.mass_kg * (mode.direction[0] ** 2 + mode.direction[1] ** 2)
    f_s = math.sqrt(mode.stiffness_npm / m_s) / (2.0 * math.pi)
    volts = [v for v in (20.0, 100.0, 120.0, 160.0, 200.0) if v <= robot.max_voltage_v]
    scales = "; ".join(
        f"{v:g} V: z_eq = {robot.groups(v).z_eq_m * 1e6:.1f} um, Phi_u = "
        f"{robot.groups(v).phi_u:.4g}, Phi_g = {robot.groups(v).phi_g:.4g}"
        for v in volts
        if robot.groups(v).z_eq_m > 0
    )
    return (
        f"Preset as simulated (source: {robot.source or 'n/a'}):\n\n"
        f"```\n{robot.describe()}\n```\n\n"
        f"Stance (pinned-foot) natural frequency f_s = {f_s:.0f} Hz. Scales: {scales}."
    )
