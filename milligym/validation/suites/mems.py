"""The 10x scaled-down thin-film MEMS robot at 20 V (Sec. 6.3, Fig. 15)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from milligym.physics import Robot, get_robot, simulate
from milligym.physics.gait import HOP
from milligym.validation import figures
from milligym.validation.checks import CheckRow, Measured, ValueRow, ensemble_text, judge_rows
from milligym.validation.report import MM, TOL_EXP, TOL_SIM_REGULAR, Check, Section
from milligym.validation.runner import Context, Ensemble
from milligym.validation.suites.common import robot_summary

#: the paper's drive voltage of the MEMS robot (V)
MEMS_VOLTAGE_V = 20.0


@dataclass(frozen=True)
class MemsRuns:
    """The 1-10 Hz sweep at 20 V and its highest hop (nominal robot)."""

    robot: Robot
    sweep: Ensemble

    @property
    def best_index(self) -> int:
        """Grid index of the nominal robot's highest hop (0 if it never hops)."""
        hop = self.sweep.gait[:, 0] == HOP
        return int(np.nanargmax(self.hop_jumps_m)) if np.any(hop) else 0

    @property
    def hop_jumps_m(self) -> np.ndarray:
        """Nominal CoM peak-to-peak height of each hopping grid point (m; NaN elsewhere)."""
        hop = self.sweep.gait[:, 0] == HOP
        return np.where(hop, self.sweep.jump_m[:, 0], np.nan)

    @property
    def where(self) -> str:
        """Where the highest hop was found (report text)."""
        f_best = self.sweep.frequency_hz[self.best_index]
        return f"max over the hopping points of the 1-10 Hz grid (at {f_best:g} Hz), nominal"


def mems_jump(runs: MemsRuns) -> Measured:
    """The nominal robot's highest hop at 20 V (mm)."""
    best = runs.best_index
    jump = float(runs.hop_jumps_m[best])
    return Measured(
        jump * MM,
        f"{jump * MM:.3f} mm",
        note=f"CoM peak-to-peak, {runs.where}; seeds at that frequency "
        f"{ensemble_text(runs.sweep.jump_m[best, 1:], 'mm', MM)}.",
    )


def mems_psi(runs: MemsRuns) -> Measured:
    """Psi_z,max = max CoM height / z_eq(20 V) at the highest hop."""
    z_eq = runs.robot.groups(MEMS_VOLTAGE_V).z_eq_m
    psi = float(runs.sweep.com_max_m[runs.best_index, 0] / z_eq)
    return Measured(
        psi,
        f"{psi:.1f}",
        note=f"max CoM height / z_eq(20 V) = {z_eq * 1e6:.1f} um; {runs.where}.",
    )


#: the paper numbers of Sec. 6.3, in report order
MEMS_ROWS: tuple[CheckRow, ...] = (
    ValueRow(
        "mems-jump",
        "Low-frequency jump height at 20 V [Sec. 6.3, Fig. 15]",
        2.0,
        "'about 2 mm' (sim)",
        "mm",
        mems_jump,
        tol_rel=TOL_EXP,
        reasons=("mems",),
    ),
    ValueRow(
        "mems-psi",
        "Psi_z,max at 20 V [Sec. 6.3]",
        28.0,
        "28 (sim)",
        "",
        mems_psi,
        tol_rel=TOL_SIM_REGULAR,
        reasons=("mems",),
    ),
)


def backward_motion_check(robot: Robot, duration_s: float, name: str) -> Check:
    """Informational: the largest backward CoM excursion at 2 Hz, 20 V (Fig. 15)."""
    res = simulate(robot, 2.0, MEMS_VOLTAGE_V, duration_s, record=True)
    y = res.trajectory["y_m"]
    backward = float(np.max(np.maximum.accumulate(y) - y))
    return Check(
        "Backward motion just after some jumps [Sec. 6.3, Fig. 15]",
        "observed in simulation",
        f"largest backward excursion {backward * 1e6:.2f} um",
        "qualitative",
        None,
        "Largest drop of the CoM y below its running maximum, 2 Hz, 20 V, nominal: the "
        "leg's recoil after landing. Tiny next to the "
        f"{res.mean_speed_mps / 2.0 * MM:.2f} mm forward progress per hop.",
        name,
    )


def mems_checks(ctx: Context, name: str) -> Section:
    """Sec. 6.3 / Fig. 15: the 10x scaled-down thin-film robot at 20 V."""
    robot = get_robot(name)
    s = ctx.settings
    volts = MEMS_VOLTAGE_V
    sec = Section(f"{name}: scaled-down MEMS robot at 20 V (Sec. 6.3, Fig. 15)", name)
    sec.text = robot_summary(robot)
    freqs = np.arange(1.0, 10.0 + 1e-9, max(0.5, s.transition_step_hz))
    runs = MemsRuns(robot, ctx.ensemble(robot, freqs, volts, s.n_seeds, f"{name} 1-10 Hz/20 V"))
    sec.checks.extend(judge_rows(MEMS_ROWS, runs, name))
    sec.checks.append(backward_motion_check(robot, s.duration_s, name))
    sec.figures.append(figures.plot_fig15(ctx, name, robot, volts))
    return sec
