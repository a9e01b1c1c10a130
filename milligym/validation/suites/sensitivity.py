"""Diagnostic what-ifs for table2 that show which modelling choice moves a missed number
(impact law, CoR, mode-vector normalisation); never used by any check."""

from __future__ import annotations

import math

import numpy as np

from milligym.physics import Robot, Surface, get_robot
from milligym.validation.checks import mean_sd
from milligym.validation.report import MM, Section
from milligym.validation.runner import Context


def sensitivity_section(ctx: Context, name: str) -> Section:
    """Diagnostic what-ifs that explain the misses; never used by any check."""
    base = get_robot(name)
    sec = Section(f"{name}: sensitivity of the missed numbers (diagnostic, not a fit)", name)
    variants: list[tuple[str, Robot]] = [
        ("as preset (no-slip impacts, paper mode vector)", base),
        (
            "frictionless impacts (mu_imp = 0)",
            base.replace(
                surface=Surface(cor=base.surface.cor, friction=math.inf, impact_friction=0.0),
                name=f"{name} frictionless impacts",
            ),
        ),
        (
            "CoR 0.3 (paper: CoR may be over-estimated)",
            base.replace(surface=Surface(cor=0.3), name=f"{name} CoR 0.3"),
        ),
    ]
    g = base.groups()
    variants.append(
        (
            "unit mode vector (sin phi, cos phi) (docs/model.md Sec. 11.5)",
            Robot.from_groups(
                phi_u=g.phi_u,
                phi_g=g.phi_g,
                zeta=g.zeta,
                mode_angle_deg=g.mode_angle_deg,
                natural_frequency_hz=g.natural_frequency_hz,
                mass_kg=base.mass_kg,
                at_voltage_v=g.voltage_v,
                cor=g.cor,
                decomposition="unit",
                name=f"{name} unit mode vector",
                max_voltage_v=base.max_voltage_v,
            ),
        )
    )
    rows = [
        "| variant | jump 2 Hz/160 V (mm) | speed 5 Hz/160 V (mm/s) | "
        "speed 200 Hz/100 V (mm/s) | speed 200 Hz/120 V (mm/s) |",
        "|---|---|---|---|---|",
    ]
    for label, robot in variants:
        cells = []
        pj = ctx.point(robot, 2.0, 160.0, f"sensitivity {label[:24]}")
        cells.append(f"{np.nanmean(pj.seeds(pj.jump_m)) * MM:.3f}")
        for f_hz, volts in ((5.0, 160.0), (200.0, 100.0), (200.0, 120.0)):
            p = ctx.point(robot, f_hz, volts, f"sensitivity {label[:24]}")
            mean, sd, _ = mean_sd(p.seeds(p.speed_mps) * MM)
            cells.append(f"{mean:.2f} ± {sd:.2f}")
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    sec.text = (
        "Mean ± sd over the seeded realisations. These variants only show which modelling "
        "choice moves a missed number; the checks above always use the preset as it is.\n\n"
        + "\n".join(rows)
    )
    return sec
