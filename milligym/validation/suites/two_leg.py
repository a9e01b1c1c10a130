"""Two-leg robots (table2, biped): gaits, jumps and speeds of Secs. 4, 5.2 and Figs. 4, 9-11.

The paper numbers are the table :func:`two_leg_rows`; the shares and bounds of the Fig. 4
sweeps (region 3, high-frequency jumps) are checks of their own.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from milligym.physics import GAITS, Robot, get_robot
from milligym.physics.gait import HOP, RUN
from milligym.validation import figures
from milligym.validation.checks import (
    CheckRow,
    Measured,
    RangeRow,
    ValueRow,
    ensemble_text,
    format_number,
    judge_rows,
    mean_sd,
)
from milligym.validation.report import (
    MM,
    TOL_EXP,
    TOL_SIM_CHAOTIC,
    TOL_SIM_REGULAR,
    Check,
    Measures,
    Section,
    Settings,
)
from milligym.validation.runner import Context, Ensemble
from milligym.validation.suites.common import fig4_frequencies, paper_voltages, robot_summary

#: the paper's voltage of the hop->run transition and of Figs. 9-10 (V)
TRANSITION_VOLTAGE_V = 160.0


def fig4_sweep(ctx: Context, name: str, robot: Robot) -> dict[float, Ensemble]:
    """Log-frequency sweeps 1-1000 Hz at 160 V and 100 V (nominal + n_seeds)."""
    s = ctx.settings
    freqs = fig4_frequencies(s)
    return {
        v: ctx.ensemble(robot, freqs, v, s.n_seeds, f"{name} Fig. 4 sweep {v:g} V")
        for v in paper_voltages(robot, (160.0, 100.0))
    }


def transition_sweep(ctx: Context, name: str, robot: Robot) -> dict[float, Ensemble]:
    """Linear grids from 1 Hz for the hop->non-hop transition (docs/model.md Sec. 10)."""
    s = ctx.settings
    freqs = np.arange(1.0, s.transition_max_hz + 1e-9, s.transition_step_hz)
    return {
        v: ctx.ensemble(robot, freqs, v, s.transition_seeds, f"{name} transition {v:g} V")
        for v in paper_voltages(robot, (160.0, 100.0, 200.0))
    }


def first_true(grid: np.ndarray, mask: np.ndarray) -> float:
    """The first grid value where ``mask`` holds (nan if none)."""
    hits = np.flatnonzero(mask)
    return float(grid[hits[0]]) if hits.size else math.nan


def transition_numbers(ens: Ensemble) -> tuple[float, float, float, float]:
    """(nominal lowest non-hop f, 50 % point over seeds, min, max of per-seed lowest), Hz."""
    codes = ens.gait
    f = ens.frequency_hz
    nominal = first_true(f, codes[:, 0] != HOP)
    seeds = codes[:, 1:]
    fraction = np.mean(seeds != HOP, axis=1)
    half = first_true(f, fraction >= 0.5)
    per_seed = [first_true(f, seeds[:, j] != HOP) for j in range(seeds.shape[1])]
    return nominal, half, float(np.nanmin(per_seed)), float(np.nanmax(per_seed))


class Transition(NamedTuple):
    """The hop->run transition at 160 V (Hz) and how it was found (report text)."""

    nominal_hz: float
    half_hz: float
    note: str


@dataclass
class TwoLegRuns:
    """The simulations the two-leg rows are measured from (ensembles: nominal + seeds)."""

    robot: Robot
    settings: Settings
    jump: Ensemble  # 2 Hz, 160 V (Fig. 9)
    transitions: dict[float, Ensemble]  # linear grids from 1 Hz, by voltage (V)
    hop: Ensemble  # 5 Hz, 160 V (Fig. 10)
    chaotic: Ensemble  # 200 Hz, 100 V (Fig. 11)

    @property
    def natural_frequency_hz(self) -> float:
        """f_n of the first leg mode (Hz)."""
        return self.robot.modes[0].natural_frequency_hz

    @cached_property
    def transition(self) -> Transition | None:
        """The 160 V transition; ``None`` if the robot cannot be driven at 160 V."""
        if TRANSITION_VOLTAGE_V not in self.transitions:
            return None
        s = self.settings
        t160 = self.transitions[TRANSITION_VOLTAGE_V]
        nominal, half, lo, hi = transition_numbers(t160)
        last_hop = first_true(t160.frequency_hz[::-1], t160.gait[::-1, 0] == HOP)
        others = "; ".join(
            f"{v:g} V: nominal {transition_numbers(e)[0]:g} Hz, 50 % point "
            f"{transition_numbers(e)[1]:g} Hz"
            for v, e in self.transitions.items()
            if v != TRANSITION_VOLTAGE_V
        )
        grid = f"{s.transition_step_hz:g} Hz grid"
        note = (
            f"Lowest frequency (1-{s.transition_max_hz:g} Hz, {grid}) whose gait is not "
            f"'hop'. Nominal: hop and non-hop interleave up to {last_hop:g} Hz (the highest "
            f"hop). Per-seed lowest: {lo:g}-{hi:g} Hz. Other voltages: {others}."
        )
        return Transition(nominal, half, note)


def fig9_jump(runs: TwoLegRuns) -> Measured:
    """Ensemble-mean CoM peak-to-peak height at 2 Hz, 160 V (mm)."""
    p2 = runs.jump
    z_eq = runs.robot.groups(160.0).z_eq_m
    return Measured(
        float(np.nanmean(p2.seeds(p2.jump_m)) * MM),
        ensemble_text(p2.seeds(p2.jump_m), "mm", MM),
        note=f"Nominal {p2.jump_m[0, 0] * MM:.3f} mm; Psi_z,max = "
        f"{p2.com_max_m[0, 0] / z_eq:.1f} (z_eq(160 V) = {z_eq * 1e6:.1f} um).",
    )


def low_frequency_max_jump(volts: float) -> Callable[[TwoLegRuns], Measured | None]:
    """Measure of the nominal robot's highest jump below 10 Hz at ``volts`` (V), in mm."""

    def measure(runs: TwoLegRuns) -> Measured | None:
        if volts not in runs.transitions:
            return None
        ens = runs.transitions[volts]
        low = ens.frequency_hz < 10.0
        per_real = np.nanmax(ens.jump_m[low], axis=0)
        nominal_max = float(per_real[0])
        f_at = float(ens.frequency_hz[low][np.nanargmax(ens.jump_m[low][:, 0])])
        return Measured(
            nominal_max * MM,
            f"{nominal_max * MM:.3f} mm",
            note=f"Max over the {runs.settings.transition_step_hz:g} Hz grid 1-10 Hz, nominal "
            f"robot (at {f_at:g} Hz); over seeds {ensemble_text(per_real[1:], 'mm', MM)}. "
            "The hop height is the same at every hop frequency.",
        )

    return measure


def fig10_speed(runs: TwoLegRuns) -> Measured:
    """Ensemble-mean speed at 5 Hz, 160 V (mm/s)."""
    p5 = runs.hop
    v5 = float(np.nanmean(p5.seeds(p5.speed_mps))) * MM
    return Measured(
        v5,
        ensemble_text(p5.seeds(p5.speed_mps), "mm/s", MM),
        note=f"Nominal {p5.speed_mps[0, 0] * MM:.2f} mm/s ({GAITS[p5.gait[0, 0]]}).",
        why=f"Model progress {v5 / 5.0:.2f} mm per hop, paper {3.9 / 5:.2f} mm.",
    )


def fig11_speed(runs: TwoLegRuns) -> Measured:
    """Ensemble-mean speed at 200 Hz, 100 V (mm/s; chaotic)."""
    p200 = runs.chaotic
    speeds = p200.seeds(p200.speed_mps)
    codes = p200.seeds(p200.gait)
    gaits = ", ".join(f"{GAITS[c]} {np.sum(codes == c)}" for c in range(len(GAITS)))
    return Measured(
        float(np.nanmean(speeds)) * MM,
        ensemble_text(speeds, "mm/s", MM),
        note=f"Chaotic: mean ± sd over realisations (gaits: {gaits}).",
    )


def transition_nominal(runs: TwoLegRuns) -> Measured | None:
    """The nominal robot's lowest non-hop frequency at 160 V (Hz)."""
    t = runs.transition
    return None if t is None else Measured(t.nominal_hz, f"{t.nominal_hz:g} Hz", t.note)


def transition_half(runs: TwoLegRuns) -> Measured | None:
    """The lowest frequency at 160 V where half the seeds do not hop (Hz)."""
    t = runs.transition
    return None if t is None else Measured(t.half_hz, f"{t.half_hz:g} Hz", t.note)


def hop_limit_omega(runs: TwoLegRuns) -> Measured | None:
    """The nominal transition frequency as Omega = f / f_n."""
    t = runs.transition
    if t is None:
        return None
    f_n = runs.natural_frequency_hz
    omega = t.nominal_hz / f_n
    return Measured(
        omega,
        f"{omega:.4f} ({t.nominal_hz:g} Hz / {f_n:g} Hz)",
        note=f"2 pi x {t.nominal_hz:g} Hz / {f_n:g} = {2 * math.pi * t.nominal_hz / f_n:.3f}.",
    )


def two_leg_rows(settings: Settings) -> tuple[CheckRow, ...]:
    """The paper numbers checked for a two-leg robot, in report order."""
    half = f"50 % point of {settings.transition_seeds} seeds"
    # what the rows measure (a calibration that fitted it makes the row in-sample)
    at_fig10 = Measures(("speed_mps",), (5.0, 5.0), (160.0,))
    at_fig11 = Measures(("speed_mps",), (200.0, 200.0), (100.0,))
    transition_scan = Measures(("hop_fraction",), (1.0, 40.0), (TRANSITION_VOLTAGE_V,))
    max_jump_label = "~2 mm exp ('half its body height'; voltage not stated)"
    return (
        ValueRow(
            "fig9-jump",
            "Jump height (CoM peak-to-peak) at 2 Hz, 160 V [Fig. 9]",
            1.3,
            "~1.3 mm (sim ≈ exp)",
            "mm",
            fig9_jump,
            tol_rel=TOL_SIM_REGULAR,
            measures=Measures(("jump_m", "com_max_m"), (2.0, 2.0), (160.0,)),
        ),
        ValueRow(
            "max-jump-160v",
            "Max jump height below 10 Hz at 160 V (the amplifier limit, Sec. 5.1) [Sec. 5.2]",
            2.0,
            max_jump_label,
            "mm",
            low_frequency_max_jump(160.0),
            tol_rel=TOL_EXP,
            reasons=("jump-voltage",),
            measures=Measures(("jump_m", "com_max_m"), (0.0, 10.0), (160.0,)),
        ),
        ValueRow(
            "max-jump-200v",
            "Max jump height below 10 Hz at 200 V (the highest tested) [Sec. 5.2]",
            2.0,
            max_jump_label,
            "mm",
            low_frequency_max_jump(200.0),
            tol_rel=TOL_EXP,
            reasons=("jump-voltage",),
            measures=Measures(("jump_m", "com_max_m"), (0.0, 10.0), (200.0,)),
        ),
        ValueRow(
            "fig10-speed-sim",
            "Mean speed at 5 Hz, 160 V vs paper sim [Fig. 10]",
            3.9,
            "3.9 mm/s sim",
            "mm/s",
            fig10_speed,
            tol_rel=TOL_SIM_REGULAR,
            reasons=("hop-progress",),
            measures=at_fig10,
        ),
        ValueRow(
            "fig10-speed-exp",
            "Mean speed at 5 Hz, 160 V vs paper exp [Fig. 10]",
            4.2,
            "4.2 mm/s exp",
            "mm/s",
            fig10_speed,
            tol_rel=TOL_EXP,
            reasons=("hop-progress",),
            measures=at_fig10,
        ),
        ValueRow(
            "fig11-speed-sim",
            "Mean speed at 200 Hz, 100 V vs paper sim [Fig. 11]",
            30.5,
            "30.5 mm/s sim",
            "mm/s",
            fig11_speed,
            tol_rel=TOL_SIM_CHAOTIC,
            reasons=("high-frequency",),
            measures=at_fig11,
        ),
        ValueRow(
            "fig11-speed-exp",
            "Mean speed at 200 Hz, 100 V vs paper exp [Fig. 11]",
            33.4,
            "33.4 ± 4.5 mm/s exp",
            "mm/s",
            fig11_speed,
            tol_abs=4.5,
            reasons=("high-frequency",),
            measures=at_fig11,
        ),
        RangeRow(
            "transition-nominal-sim",
            "Hop->run transition at 160 V, nominal vs paper sim [Sec. 5.2]",
            10.0,
            15.0,
            "10-15 Hz sim",
            "Hz",
            transition_nominal,
            reasons=("two-pi",),
            measures=transition_scan,
        ),
        RangeRow(
            "transition-half-sim",
            f"Hop->run transition at 160 V, {half} vs paper sim [Sec. 5.2]",
            10.0,
            15.0,
            "10-15 Hz sim",
            "Hz",
            transition_half,
            reasons=("two-pi",),
            measures=transition_scan,
        ),
        RangeRow(
            "transition-nominal-exp",
            "Hop->run transition at 160 V, nominal vs paper exp [Sec. 5.2]",
            15.0,
            20.0,
            "15-20 Hz exp",
            "Hz",
            transition_nominal,
            reasons=("two-pi",),
            measures=transition_scan,
        ),
        RangeRow(
            "transition-half-exp",
            f"Hop->run transition at 160 V, {half} vs paper exp [Sec. 5.2]",
            15.0,
            20.0,
            "15-20 Hz exp",
            "Hz",
            transition_half,
            reasons=("two-pi",),
            measures=transition_scan,
        ),
        ValueRow(
            "hop-limit-omega",
            "Upper end of the hop region in Omega = f/f_n [Fig. 4 region 1, Sec. 5.2]",
            0.1,
            "Omega ≈ 0.1 (hop below ~10 Hz)",
            "",
            hop_limit_omega,
            tol_rel=TOL_SIM_REGULAR,
            reasons=("two-pi",),
            measures=transition_scan,
        ),
    )


def region3_check(sweeps: dict[float, Ensemble], f_n: float, name: str) -> Check:
    """Fig. 4 region 3: the majority of (frequency, seed) points above 0.5 f_n 'run'."""
    region3 = []
    for volts, ens in sweeps.items():
        codes = ens.seeds(ens.gait)[ens.frequency_hz > 0.5 * f_n]
        region3.append((volts, np.mean(codes == RUN) if codes.size else math.nan, codes.size))
    run_share = np.nanmean([r[1] for r in region3])
    return Check(
        "Gait for Omega > 0.5 [Fig. 4 region 3]",
        "uniform bouncing ('run')",
        f"{run_share:.0%} of points 'run' (rest irregular)",
        "majority 'run'",
        bool(run_share > 0.5),
        "Share of (frequency, seed) points classed 'run' for f > 0.5 f_n = "
        f"{0.5 * f_n:.0f} Hz: "
        + ", ".join(f"{v:g} V {share:.0%} of {n}" for v, share, n in region3)
        + ".",
        name,
        () if run_share > 0.5 else ("region3",),
    )


def high_frequency_height_checks(sweeps: dict[float, Ensemble], name: str) -> list[Check]:
    """Sec. 5.2: jumps of at most ~1 mm at 300-1000 Hz (one check per sweep voltage)."""
    checks = []
    for volts, ens in sweeps.items():
        per_seed = np.nanmax(ens.seeds(ens.com_max_m)[ens.frequency_hz >= 300.0], axis=0)
        mean, sd, n = mean_sd(per_seed * MM)
        passed = bool(mean <= 1.0 * (1.0 + TOL_EXP))
        checks.append(
            Check(
                f"Largest CoM height at 300-1000 Hz, {volts:g} V [Sec. 5.2]",
                "'small probability of jumping, up to at most 1 mm' (exp, 'similar to sim')",
                f"{format_number(mean)} ± {format_number(sd, 2)} mm ({n} seeds)",
                f"≤ 1 mm +{TOL_EXP:.0%}",
                passed,
                "Per seed, the highest window CoM height over the Fig. 4 grid points at "
                ">= 300 Hz." + ("" if passed else f" Misses by {mean - 1.0:+.2g} mm."),
                name,
                () if passed else ("high-jumps",),
                Measures(("jump_m", "com_max_m"), (300.0, 1000.0), (volts,)),
            )
        )
    return checks


def two_leg_checks(ctx: Context, name: str) -> Section:
    """Figs. 4, 9-11 and the Sec. 5.2 numbers of the 2-leg robot."""
    robot = get_robot(name)
    sec = Section(f"{name}: gaits, jumps and speeds (Secs. 4, 5.2; Figs. 4, 9-11)", name)
    sec.text = robot_summary(robot)
    runs = TwoLegRuns(
        robot=robot,
        settings=ctx.settings,
        jump=ctx.point(robot, 2.0, 160.0, f"{name} 2 Hz/160 V"),
        transitions=transition_sweep(ctx, name, robot),
        hop=ctx.point(robot, 5.0, 160.0, f"{name} 5 Hz/160 V"),
        chaotic=ctx.point(robot, 200.0, 100.0, f"{name} 200 Hz/100 V"),
    )
    sec.checks.extend(judge_rows(two_leg_rows(ctx.settings), runs, name))
    sweeps = fig4_sweep(ctx, name, robot)
    sec.figures.append(figures.plot_fig4(ctx, name, robot, sweeps))
    sec.checks.append(region3_check(sweeps, runs.natural_frequency_hz, name))
    sec.checks.extend(high_frequency_height_checks(sweeps, name))
    sec.figures.extend(figures.plot_trajectories(ctx, name, robot))
    return sec
