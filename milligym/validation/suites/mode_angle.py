"""Figs. 6-7: non-dimensional jump height and running speed vs mode angle for several
Phi_u/Phi_g (table2's other values). Trend checks of Sec. 4; one paper number (the
jump-height ratio) is a table row."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from milligym.physics import Robot, SimulationError, get_robot, simulate
from milligym.physics.metrics import window_metrics
from milligym.validation import figures
from milligym.validation.checks import CheckRow, Measured, ValueRow, judge_rows
from milligym.validation.report import TOL_RATIO, Check, Section
from milligym.validation.runner import Context, realisations


def finite_mean(values: np.ndarray, axis: int) -> np.ndarray:
    """Mean over ``axis`` of the finite entries; NaN (no warning) where there are none."""
    finite = np.isfinite(values)
    count = np.sum(finite, axis=axis)
    total = np.sum(np.where(finite, values, 0.0), axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


@dataclass(frozen=True)
class ModeAngleStudy:
    """Non-dimensional results per (ratio R = Phi_u/Phi_g, mode angle): arrays
    ``(len(ratios), len(angles))``; ``table_index`` is the row of the preset's own R."""

    angles_deg: np.ndarray
    ratios: list[float]
    psi_z: np.ndarray  # max CoM height / z_eq, nominal robot at 2 Hz
    psi_y: np.ndarray  # band maximum of the ensemble-mean speed / (z_eq omega_n)
    psi_y_max: np.ndarray  # eq. 18: largest instantaneous forward speed / (z_eq omega_n)
    table_index: int

    @property
    def index_10deg(self) -> int:
        return int(np.argmin(np.abs(self.angles_deg - 10.0)))


def jump_ratio(study: ModeAngleStudy) -> Measured:
    """Psi_z,max of the largest R over that of the smallest, at 10 deg."""
    j10 = study.index_10deg
    ratio = study.psi_z[-1, j10] / study.psi_z[0, j10]
    return Measured(
        ratio,
        f"{ratio:.3g} ({study.psi_z[-1, j10]:.1f} / {study.psi_z[0, j10]:.1f})",
        note="Nominal robots, 2 Hz.",
    )


def mode_angle_rows(ratios: list[float]) -> tuple[CheckRow, ...]:
    """The paper number of Fig. 6 checked against the study (``ratios`` sorted)."""
    r_lo, r_hi = ratios[0], ratios[-1]
    return (
        ValueRow(
            "fig6-jump-ratio",
            f"Psi_z,max(R = {r_hi:g}) / Psi_z,max(R = {r_lo:g}) at 10° [Fig. 6]",
            r_hi / r_lo,
            f"'approximately proportional' -> {r_hi / r_lo:g}",
            "",
            jump_ratio,
            tol_rel=TOL_RATIO,
            reasons=("proportional",),
        ),
    )


def mode_angle_checks(study: ModeAngleStudy, name: str) -> list[Check]:
    """The trends stated in Sec. 4 and the Fig. 6 ratio row, in report order."""
    angles, ratios = study.angles_deg, study.ratios
    psi_z, psi_y, k_tab, j10 = study.psi_z, study.psi_y, study.table_index, study.index_10deg
    dz = np.diff(psi_z, axis=1)
    decreasing = Check(
        "Psi_z,max decreases with mode angle [Fig. 6]",
        "'decreases gradually with angle'",
        f"{psi_z[k_tab, 0]:.1f} at 0° -> {psi_z[k_tab, -1]:.1f} at {angles[-1]:g}° "
        f"(R = {ratios[k_tab]:g})",
        "monotone for every R",
        bool(np.all(dz <= 1e-3 * np.nanmax(psi_z))),
        f"Largest increase between neighbouring angles: {np.nanmax(dz):+.2g}.",
        name,
    )
    rising = [
        float(np.corrcoef(angles[1:], psi_y[i, 1:])[0, 1]) if angles.size > 2 else math.nan
        for i in range(len(ratios))
    ]
    up = bool(np.all(psi_y[:, -1] > psi_y[:, j10]) and np.all(psi_y[:, j10] > psi_y[:, 0]))
    increasing = Check(
        "Running speed Psi_y increases with mode angle [Fig. 7]",
        "'increases rapidly with mode angle'",
        f"{psi_y[k_tab, j10]:.3f} at 10° -> {psi_y[k_tab, -1]:.3f} at {angles[-1]:g}° "
        f"(R = {ratios[k_tab]:g})",
        "0° < 10° < 40° for every R",
        up,
        "Correlation of Psi_y with angle per R: "
        + ", ".join(f"{r:g}: {c:.2f}" for r, c in zip(ratios, rising))
        + ".",
        name,
    )
    spread_y = np.nanmax(psi_y[:, j10]) / np.nanmin(psi_y[:, j10])
    spread_z = np.nanmax(psi_z[:, j10]) / np.nanmin(psi_z[:, j10])
    separation = Check(
        "Speed less sensitive to Phi_u/Phi_g than jump height [Figs. 6-7]",
        "'little separation with varying' Phi_u/Phi_g",
        f"max/min over R at 10°: Psi_y {spread_y:.2f}, Psi_z {spread_z:.2f}",
        "Psi_y spread < Psi_z spread",
        bool(spread_y < spread_z),
        "Both non-dimensional (z_eq and omega_n scales).",
        name,
    )
    return [decreasing, *judge_rows(mode_angle_rows(ratios), study, name), increasing, separation]


def parametric_study(ctx: Context, name: str) -> Section:
    """Figs. 6-7: jump height and running speed vs mode angle for several Phi_u/Phi_g."""
    base = get_robot(name)
    s = ctx.settings
    g = base.groups()
    mu = g.mass_ratio
    volts = g.voltage_v
    f_n = g.natural_frequency_hz
    sec = Section(f"{name}: non-dimensional trends (Figs. 6-7)", name)
    angles = np.arange(0.0, 40.0 + 1e-9, s.angle_step_deg)
    ratios = sorted(set(s.ratios) | {round(g.phi_u / g.phi_g, 2)})
    band = np.geomspace(100.0, 1000.0, s.band_points)
    sec.text = (
        f"Built with Robot.from_groups at {name}'s other values (zeta = {g.zeta:.3g}, "
        f"alpha = {g.cor:g}, f_n = {f_n:g} Hz, M = {base.mass_kg * 1e3:g} g) with the mass "
        f"ratio held at {name}'s implied mu = {mu:.3g}: the identity Phi_u - 1 = Phi_g / mu "
        "(docs/model.md Sec. 9) then fixes Phi_g = 1 / (R - 1/mu) and Phi_u = R Phi_g for a ratio "
        "R = Phi_u/Phi_g (equivalently, R = u0 / (m g) is the drive voltage in disguise). "
        f"Jump: nominal robot at 2 Hz, {volts:g} V. Running speed: for each angle and "
        f"ratio, the ensemble-mean speed ({s.band_seeds} seeds) at {s.band_points} "
        f"frequencies 100-1000 Hz; its maximum over the band is Psi_y (mean), and eq. 18's "
        "Psi_y,max is the largest instantaneous CoM forward speed of the nominal robot at "
        "that frequency (dense samples every <= 0.1 ms)."
    )
    psi_z = np.full((len(ratios), angles.size), np.nan)
    psi_y = np.full_like(psi_z, np.nan)
    psi_y_max = np.full_like(psi_z, np.nan)
    robots: dict[tuple[int, int], Robot] = {}
    for i, ratio in enumerate(ratios):
        phi_g = 1.0 / (ratio - 1.0 / mu)
        for j, angle in enumerate(angles):
            robots[i, j] = Robot.from_groups(
                phi_u=ratio * phi_g,
                phi_g=phi_g,
                zeta=g.zeta,
                mode_angle_deg=float(angle),
                natural_frequency_hz=f_n,
                mass_kg=base.mass_kg,
                at_voltage_v=volts,
                cor=g.cor,
                name=f"fig6-7 phi={angle:g} R{ratio:g}",
                max_voltage_v=base.max_voltage_v,
                capacitance_f=base.capacitance_f,
            )
    keys = list(robots)
    # jump heights: one lane per (ratio, angle), nominal only
    lanes = [robots[k] for k in keys]
    stats, _ = ctx.lanes(
        lanes, np.full(len(lanes), 2.0), np.full(len(lanes), volts), "Fig. 6 jumps"
    )
    for (i, j), com_max in zip(keys, window_metrics(stats).com_max_m):
        psi_z[i, j] = com_max / robots[i, j].groups(volts).z_eq_m
    # running speed: (ratio, angle, frequency, seed)
    reals = {k: realisations(robots[k], s.band_seeds)[1:] for k in keys}
    lanes, freqs = [], []
    for k in keys:
        for f_hz in band:
            lanes.extend(reals[k])
            freqs.extend([f_hz] * s.band_seeds)
    stats, _ = ctx.lanes(lanes, np.array(freqs), np.full(len(lanes), volts), "Fig. 7 speeds")
    speed = window_metrics(stats).speed_mps.reshape(len(keys), band.size, s.band_seeds)
    mean_speed = finite_mean(speed, axis=2)
    for n, (i, j) in enumerate(keys):
        grp = robots[i, j].groups(volts)
        scale = grp.z_eq_m * 2.0 * math.pi * f_n
        if not np.any(np.isfinite(mean_speed[n])):
            continue  # every lane of this robot failed (counted in the kernel health)
        best = int(np.nanargmax(mean_speed[n]))
        psi_y[i, j] = mean_speed[n, best] / scale
        if angles[j] == 0.0:
            psi_y_max[i, j] = 0.0  # e_y = 0: no forward force at all
            continue
        try:
            res = simulate(robots[i, j], float(band[best]), volts, s.duration_s, record=True)
        except SimulationError as error:
            ctx.integrity.fail(robots[i, j].name, f"{band[best]:g} Hz (eq. 18)", error)
            continue
        psi_y_max[i, j] = res.max_speed_mps / scale
    sec.figures.append(figures.plot_fig6_7(ctx, name, angles, ratios, psi_z, psi_y, psi_y_max, g))
    study = ModeAngleStudy(
        angles_deg=angles,
        ratios=ratios,
        psi_z=psi_z,
        psi_y=psi_y,
        psi_y_max=psi_y_max,
        table_index=ratios.index(round(g.phi_u / g.phi_g, 2)),
    )
    sec.checks.extend(mode_angle_checks(study, name))
    return sec
