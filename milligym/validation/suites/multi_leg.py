"""The 4- and 6-leg robots (quadruped, hexapod): Table 1 and Secs. 5.2, 6.2.

The same sweeps as the 2-leg robot: jumps below 10 Hz, and the best speed and cost of
transport over a (frequency, voltage) grid; every check is a row of :data:`MULTI_LEG_ROWS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from milligym.physics import Robot, get_robot
from milligym.physics.metrics import cost_of_transport
from milligym.physics.tables import stance_frequencies_hz
from milligym.validation.checks import CheckRow, Measured, ValueRow, judge_rows
from milligym.validation.report import MM, TOL_ETA, TOL_EXP, Measures, Section, Settings
from milligym.validation.runner import Context, Ensemble
from milligym.validation.suites.common import fig4_frequencies, paper_voltages
from milligym.validation.suites.energy import CONVENTIONS

#: the voltage of the paper's multi-leg speed curve (Fig. 12)
FIG12_VOLTAGE_V = 100.0
#: the presets whose fit (data/paper_<name>.json) bounds the 100 V speed
FITTED_SPEED_PRESETS = ("hexapod", "quadruped")


@dataclass(frozen=True)
class SweepBest:
    """The best drives of the Fig. 4 grid over the voltages swept (ensemble means)."""

    speed_mps: float  # best mean speed at up to FIG12_VOLTAGE_V
    speed_where: str
    any_speed_mps: float  # best mean speed at any voltage
    any_speed_where: str
    eta_drive: tuple[float, float]  # (Hz, V) of the best mean eta
    eta_where: str


@dataclass(frozen=True)
class MultiLegRuns:
    """The simulations the multi-leg rows are measured from."""

    name: str
    robot: Robot
    settings: Settings
    jump_voltages_v: list[float]
    max_jumps_m: list[float]  # nominal max over 1-10 Hz, per jump voltage
    best: SweepBest
    eta_points: dict[str, Ensemble]  # per energy convention, at best.eta_drive


def sweep_best(ctx: Context, name: str, robot: Robot, volts: list[float]) -> SweepBest:
    """Sweep the Fig. 4 grid at ``volts`` and the low voltages; the best drives."""
    s = ctx.settings
    freqs = fig4_frequencies(s)
    best_speed, best_eta, where_speed, where_eta = -math.inf, -math.inf, "", ""
    best_eta_drive = (freqs[0], volts[0])
    best_any = (-math.inf, "")
    # low voltages too: the paper's most efficient 6-leg gait is a slow run (17 mm/s)
    for v in sorted({*paper_voltages(robot, (20.0, 50.0)), *volts}):
        ens = ctx.ensemble(robot, freqs, v, s.n_seeds, f"{name} sweep {v:g} V")
        speed = np.nanmean(ens.seeds(ens.speed_mps), axis=1)
        power = np.nanmean(ens.seeds(ens.power_w), axis=1)
        eta = cost_of_transport(robot.mass_kg, robot.gravity_mps2, speed, power)
        k = int(np.nanargmax(speed))
        if speed[k] > best_any[0]:
            best_any = (float(speed[k]), f"{freqs[k]:.3g} Hz, {v:g} V")
        if v <= FIG12_VOLTAGE_V and speed[k] > best_speed:
            best_speed, where_speed = float(speed[k]), f"{freqs[k]:.3g} Hz, {v:g} V"
        k = int(np.nanargmax(eta))
        if eta[k] > best_eta:
            best_eta, best_eta_drive = float(eta[k]), (float(freqs[k]), float(v))
            where_eta = f"{freqs[k]:.3g} Hz, {v:g} V, {speed[k] * MM:.3g} mm/s"
    return SweepBest(best_speed, where_speed, *best_any, best_eta_drive, where_eta)


def max_jump(runs: MultiLegRuns) -> Measured:
    """The nominal robot's highest jump below 10 Hz over the jump voltages (mm)."""
    best_jump = max(runs.max_jumps_m)
    v_jump = runs.jump_voltages_v[int(np.argmax(runs.max_jumps_m))]
    return Measured(
        best_jump * MM,
        f"{best_jump * MM:.3f} mm (at {v_jump:g} V)",
        note="Nominal robot, max over the 1-10 Hz grid and "
        + ", ".join(f"{v:g}" for v in runs.jump_voltages_v)
        + " V.",
    )


def top_speed(runs: MultiLegRuns) -> Measured:
    """The best ensemble-mean speed at up to the Fig. 12 voltage (mm/s)."""
    best = runs.best
    return Measured(
        best.speed_mps * MM,
        f"{best.speed_mps * MM:.3g} mm/s (at {best.speed_where})",
        note=f"Best ensemble-mean ({runs.settings.n_seeds} seeds) speed over the Fig. 4 grid "
        f"at up to {FIG12_VOLTAGE_V:g} V, the voltage of the paper's speed curve (Fig. 12). "
        f"Over all voltages the model's best is {best.any_speed_mps * MM:.3g} mm/s (at "
        f"{best.any_speed_where}); there the real robots tumble (Sec. 6.2), which this "
        "planar model cannot show.",
        why=f"The fit (data/paper_{runs.name}.json) bounds the 100 V speed at 170 mm/s at "
        "280-700 Hz and targets 170 mm/s at 350 Hz; its speed peak sits near the second "
        "standing resonance (~400 Hz, not the paper's 350 Hz), where this longer, "
        "16-seed ensemble lands above the bound."
        if runs.name in FITTED_SPEED_PRESETS
        else "",
    )


def best_cost_of_transport(convention: str) -> Callable[[MultiLegRuns], Measured]:
    """Measure of eta (eq. 21) under ``convention`` at the sweep's best-eta drive."""

    def measure(runs: MultiLegRuns) -> Measured:
        p = runs.eta_points[convention]
        speed = float(np.nanmean(p.seeds(p.speed_mps)))
        power = float(np.nanmean(p.seeds(p.power_w)))
        eta = cost_of_transport(runs.robot.mass_kg, runs.robot.gravity_mps2, speed, power)
        return Measured(
            eta,
            f"{eta:.3g} (at {runs.best.eta_where})",
            note="Drive of the sweep's best ensemble-mean eta (eq. 21).",
            why=""
            if convention == "literal"
            else "The bipolar power is 4x the literal one (docs/model.md Sec. 11.3); the fit "
            "targets 0.117 / 4 in this reading.",
        )

    return measure


def standing_frequency(k: int) -> Callable[[MultiLegRuns], Measured | None]:
    """Measure of the ``k``-th (1-based) damped frequency of the standing robot (Hz);
    ``None`` for a robot with fewer than two leg modes."""

    def measure(runs: MultiLegRuns) -> Measured | None:
        if len(runs.robot.modes) < 2:
            return None
        model = sorted(stance_frequencies_hz(runs.robot))[:2][k - 1]
        return Measured(
            model,
            f"{model:.4g} Hz",
            note="Damped frequencies of the pinned-foot (stick) dynamics, modes "
            "coupled through the stance constraint.",
        )

    return measure


#: the paper numbers of the multi-leg robots, in report order
MULTI_LEG_ROWS: tuple[CheckRow, ...] = (
    ValueRow(
        "max-jump",
        "Max jump height below 10 Hz [Sec. 6.2, Table 1]",
        1.0,
        "~1 mm (~1/3 body height, exp)",
        "mm",
        max_jump,
        tol_rel=TOL_EXP,
        measures=Measures(("jump_m", "com_max_m"), (0.0, 10.0)),
    ),
    ValueRow(
        "top-speed",
        "Top mean speed [Table 1, Sec. 7]",
        170.0,
        "up to 170 mm/s (exp, 4- or 6-leg)",
        "mm/s",
        top_speed,
        tol_rel=TOL_EXP,
        measures=Measures(("speed_mps",), (0.0, math.inf)),
    ),
    # the paper's 0.117 fits the literal reading (docs/model.md Sec. 11.3); the quadruped is assumed
    # to match the hexapod
    *(
        ValueRow(
            f"best-eta-{convention}",
            f"Best cost of transport [{convention}] [Sec. 6.2]",
            0.117,
            "0.117 at 17 mm/s (running, 6-leg)",
            "",
            best_cost_of_transport(convention),
            tol_rel=TOL_ETA,
            reasons=("eta",),
            measures=Measures(("eta",), (0.0, math.inf)),
        )
        for convention in CONVENTIONS
    ),
    *(
        ValueRow(
            f"standing-frequency-{k}",
            f"Natural frequency {k} of the standing robot [Sec. 5.2]",
            paper,
            f"~{paper:g} Hz (6-leg)",
            "Hz",
            standing_frequency(k),
            tol_rel=TOL_EXP,
        )
        for k, paper in ((1, 230.0), (2, 350.0))
    ),
)


def multi_leg_checks(ctx: Context, name: str) -> Section:
    """Table 1 / Sec. 5.2 / 6.2 numbers of the 4- and 6-leg robots.

    Uses the same sweeps as the 2-leg robot: jumps below 10 Hz, and the best speed and
    cost of transport over a (frequency, voltage) grid.
    """
    robot = get_robot(name)
    s = ctx.settings
    sec = Section(f"{name}: multi-leg robot (Table 1, Secs. 5.2, 6.2)", name)
    volts = paper_voltages(robot, (100.0, 160.0, 200.0)) or [robot.max_voltage_v]
    low = np.arange(1.0, 10.0 - 1e-9, max(0.5, s.transition_step_hz))
    jumps = []
    for v in volts:
        ens = ctx.ensemble(robot, low, v, s.n_seeds, f"{name} 1-10 Hz/{v:g} V")
        jumps.append(float(np.nanmax(ens.jump_m[:, 0])))
    best = sweep_best(ctx, name, robot, volts)
    f_eta, v_eta = best.eta_drive
    eta_points = {}
    for convention in CONVENTIONS:
        variant = robot.replace(energy_convention=convention, name=f"{name}[{convention}]")
        eta_points[convention] = ctx.point(
            variant, f_eta, v_eta, f"{name} {f_eta:.3g} Hz/{v_eta:g} V {convention}"
        )
    runs = MultiLegRuns(name, robot, s, volts, jumps, best, eta_points)
    sec.checks.extend(judge_rows(MULTI_LEG_ROWS, runs, name))
    return sec
