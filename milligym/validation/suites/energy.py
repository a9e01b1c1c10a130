"""Energy and cost of transport of the two-leg robots (Secs. 6.1-6.2, Table 1), under both
energy conventions (docs/model.md Sec. 11.3): the table :func:`energy_rows`, judged per
convention."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from milligym.physics import Robot, get_robot
from milligym.physics import kernels as K
from milligym.validation.checks import CheckRow, Measured, ValueRow, ensemble_text, judge_rows
from milligym.validation.report import (
    MM,
    MW,
    REASONS,
    TOL_ENERGY,
    TOL_ETA,
    UJ,
    Measures,
    Section,
)
from milligym.validation.runner import Context, Ensemble

#: the energy conventions compared (``Robot.energy_convention``)
CONVENTIONS = ("bipolar", "literal")
#: drive points (Hz, V) of the energy rows, in simulation order
DRIVES = ((2.0, 20.0), (200.0, 120.0), (2.0, 160.0))
#: (frequency Hz, voltage V, paper eta) of the Sec. 6.2 cost-of-transport numbers
ETA_POINTS = ((2.0, 160.0, 0.027), (200.0, 120.0, 0.004))


@dataclass(frozen=True)
class EnergyRuns:
    """One convention's robot and its ensembles at each of :data:`DRIVES`."""

    robot: Robot
    convention: str
    points: dict[tuple[float, float], Ensemble]


def switch_energy(runs: EnergyRuns) -> Measured:
    """Charging energy per switch of the +/-20 V square wave (uJ)."""
    p = runs.points[2.0, 20.0]
    per_switch = p.column(K.S_ENERGY)[0, 0] / p.column(K.S_SWITCHES)[0, 0]
    helper = runs.robot.switch_energy_j(-20.0, 20.0)
    return Measured(
        per_switch * UJ,
        f"{per_switch * UJ:.3g} uJ",
        note=f"Window energy / switches of a 2 Hz, 20 V run "
        f"(Robot.switch_energy_j(-20, 20) = {helper * UJ:.3g} uJ).",
    )


def running_power(runs: EnergyRuns) -> Measured:
    """Ensemble-mean drive power at 200 Hz, 120 V (mW)."""
    p = runs.points[200.0, 120.0]
    power = p.seeds(p.power_w)
    return Measured(
        float(np.nanmean(power)) * MW,
        ensemble_text(power, "mW", MW),
        note="Window energy / window length; the drive energy does not depend on "
        "the motion (no electromechanical back-coupling), hence sd 0.",
    )


def energy_per_jump(runs: EnergyRuns) -> Measured:
    """Drive energy of one forcing period at 2 Hz, 160 V (uJ)."""
    p = runs.points[2.0, 160.0]
    per_period = p.column(K.S_ENERGY)[0, 0] / (p.window_s[0] * 2.0)
    return Measured(
        per_period * UJ,
        f"{per_period * UJ:.4g} uJ",
        note="Two switches per period (one jump per period).",
    )


def hopping_power(runs: EnergyRuns) -> Measured:
    """Drive power at 2 Hz, 160 V (uW)."""
    p = runs.points[2.0, 160.0]
    power = p.power_w[0, 0]
    return Measured(power * UJ, f"{power * UJ:.4g} uW", note="P = 2 f E1 (eq. 19).")


def cost_of_transport_at(
    frequency_hz: float, voltage_v: float, paper: float
) -> Callable[[EnergyRuns], Measured]:
    """Measure of the ensemble-mean eta (eq. 21) at one drive; ``paper`` (the paper's eta)
    gives the speed this convention would need, for the note on a miss."""

    def measure(runs: EnergyRuns) -> Measured:
        robot = runs.robot
        p = runs.points[frequency_hz, voltage_v]
        eta = p.eta[0]
        speed = float(np.nanmean(p.seeds(p.speed_mps))) * MM
        needed = (
            paper
            * 2.0
            * float(np.nanmean(p.seeds(p.power_w)))
            / (robot.mass_kg * robot.gravity_mps2)
        )
        why = (
            f"eta = M g v / (2 P) (eq. 21) with the model's mean speed {speed:.3g} mm/s; "
            f"this convention needs {needed * MM:.3g} mm/s to give {paper:g}. "
        )
        if runs.convention == "bipolar":
            why += "The bipolar power is 4x the literal one (docs/model.md Sec. 11.3)."
        elif frequency_hz > 50:
            why += (
                "The literal reading fits eta at 2 Hz; at 200 Hz eta inherits the "
                "model's speed deficit (see the 200 Hz speed rows)."
            )
        return Measured(
            float(np.nanmean(eta[1:])),
            ensemble_text(eta[1:], "", digits=2),
            note=f"M = {robot.mass_kg * 1e3:g} g, n_PZT = {robot.n_pzt}.",
            why=why,
        )

    return measure


def energy_rows(convention: str) -> tuple[CheckRow, ...]:
    """The energy numbers checked under ``convention``, in report order."""
    tag = f"[{convention}]"
    return (
        ValueRow(
            "switch-energy",
            f"Charging energy per switch, +/-20 V square wave {tag} [Sec. 6.1]",
            3.2,
            "3.2 uJ calculated (7 uJ measured)",
            "uJ",
            switch_energy,
            tol_rel=TOL_ENERGY,
            reasons=("energy",),
        ),
        ValueRow(
            "running-power",
            f"Drive power at 200 Hz, 120 V {tag} [Table 1 'run']",
            46.0,
            "46 mW (run)",
            "mW",
            running_power,
            tol_rel=TOL_ENERGY,
            reasons=("energy",),
        ),
        ValueRow(
            "energy-per-jump",
            f"Energy per jump (one forcing period) at 2 Hz, 160 V {tag} [Sec. 6.1]",
            819.0,
            "819 uJ per jump (820 uJ/jump, Table 1)",
            "uJ",
            energy_per_jump,
            tol_rel=TOL_ENERGY,
            reasons=("energy",),
        ),
        ValueRow(
            "energy-per-jump-as-power",
            f"'819 uJ' read as power at 2 Hz, 160 V (uW) {tag} [Sec. 6.1]",
            819.0,
            "819 (uJ/s = uW)",
            "uW",
            hopping_power,
            tol_rel=TOL_ENERGY,
            reasons=("energy",),
        ),
        *(
            ValueRow(
                f"eta-{f_hz:g}hz-{volts:g}v",
                f"Cost of transport eta at {f_hz:g} Hz, {volts:g} V {tag} [Sec. 6.2]",
                paper,
                f"{paper:g}",
                "",
                cost_of_transport_at(f_hz, volts, paper),
                tol_rel=TOL_ETA,
                reasons=("eta",),
                measures=Measures(("eta",), (f_hz, f_hz), (volts,)),
            )
            for f_hz, volts, paper in ETA_POINTS
        ),
    )


def energy_checks(ctx: Context, name: str) -> Section:
    """Sec. 6.1/6.2 and Table 1 energy numbers under both energy conventions."""
    base = get_robot(name)
    sec = Section(f"{name}: energy and cost of transport (Secs. 6.1-6.2, Table 1)", name)
    sec.text = REASONS["energy"]
    for convention in CONVENTIONS:
        robot = base.replace(energy_convention=convention, name=f"{name}[{convention}]")
        points = {
            (f_hz, volts): ctx.point(
                robot, f_hz, volts, f"{name} {f_hz:g} Hz/{volts:g} V {convention}"
            )
            for f_hz, volts in DRIVES
        }
        runs = EnergyRuns(robot, convention, points)
        sec.checks.extend(judge_rows(energy_rows(convention), runs, name))
    return sec
