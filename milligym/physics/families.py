"""Parameterised robot families: the free parameters that calibration fits.

A family is a function of named, physically meaningful parameters returning a
:class:`Robot`; ``FAMILIES`` pairs it with the bounds of each parameter and the shipped
dataset it is fitted to. The calibrated presets (``presets.py``) are family members at
the fitted values, so a refit only changes numbers, never code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from milligym.physics.paper import table2
from milligym.physics.robot import LegMode, Robot
from milligym.physics.terrain import Surface


@dataclass(frozen=True)
class Parameter:
    """A free parameter of a family: bounds, log scaling, and a default (start)."""

    name: str
    low: float
    high: float
    default: float
    log: bool = False

    def __post_init__(self) -> None:
        if not (self.low < self.high):
            raise ValueError(f"parameter {self.name}: low={self.low} must be < high={self.high}")
        if not (self.low <= self.default <= self.high):
            raise ValueError(
                f"parameter {self.name}: default {self.default} outside [{self.low}, {self.high}]"
            )
        if self.log and self.low <= 0:
            raise ValueError(f"parameter {self.name}: log scaling needs low > 0")

    def to_unit(self, value: float) -> float:
        if self.log:
            return (math.log(value) - math.log(self.low)) / (
                math.log(self.high) - math.log(self.low)
            )
        return (value - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        u = min(max(u, 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)


def _mode_from_pinned(
    mass_kg: float,
    mass_ratio: float,
    pinned_hz: float,
    zeta: float,
    gain_npv: float,
    angle_deg: float,
) -> LegMode:
    """A leg mode whose pinned-foot frequency alone would be ``pinned_hz``.

    ``angle_deg`` is the foot direction measured from horizontal: e = (cos a, sin a),
    so 90 deg is the vertical mode of docs/model.md and -10 deg points 10 deg below
    horizontal. Stiffness k = (m + M |e|^2) (2 pi f_pinned)^2, damping ratio of the
    free (flight) mode ``zeta``.
    """
    a = math.radians(angle_deg)
    m = mass_ratio * mass_kg
    k = (m + mass_kg) * (2.0 * math.pi * pinned_hz) ** 2
    return LegMode(m, k, 2.0 * zeta * math.sqrt(k * m), gain_npv, (math.cos(a), math.sin(a)))


def two_mode_biped(
    *,
    mode2_mass_ratio: float = 0.08,
    mode2_pinned_hz: float = 200.0,
    mode2_zeta: float = 0.05,
    mode2_gain_ratio: float = 0.2,
    mode2_angle_deg: float = -10.0,
    friction: float = 0.5,
    mode1_gain_scale: float = 1.0,
    actuator_tau_s: float = 0.0,
) -> Robot:
    """Table 2's robot plus a second, mostly horizontal leg mode and Coulomb friction.

    Mode 1 is Table 2's (923 Hz, zeta 0.12, 10 deg, mass ratio 0.30), its gain scaled by
    ``mode1_gain_scale`` to refit the jump. Mode 2 has modal mass ``mode2_mass_ratio`` M,
    pinned frequency ``mode2_pinned_hz``, damping ratio ``mode2_zeta``, gain
    ``mode2_gain_ratio`` times mode 1's (a negative ratio drives it in antiphase) and
    foot direction ``mode2_angle_deg`` from horizontal. Friction ``friction`` acts in
    stance and at impacts.
    """
    base = table2()
    m1 = base.modes[0]
    mode1 = LegMode(
        m1.modal_mass_kg,
        m1.stiffness_npm,
        m1.damping_nspm,
        m1.gain_npv * mode1_gain_scale,
        m1.direction,
    )
    mode2 = _mode_from_pinned(
        base.mass_kg,
        mode2_mass_ratio,
        mode2_pinned_hz,
        mode2_zeta,
        m1.gain_npv * mode2_gain_ratio,
        mode2_angle_deg,
    )
    return base.replace(
        name="biped",
        modes=(mode1, mode2),
        surface=Surface(cor=base.surface.cor, friction=friction, name="wood"),
        actuator_tau_s=actuator_tau_s,
        source="two_mode_biped family (milligym.physics.families)",
    )


BIPED_PARAMETERS = (
    Parameter("mode2_mass_ratio", 0.02, 0.3, 0.08, log=True),
    Parameter("mode2_pinned_hz", 120.0, 400.0, 200.0, log=True),
    Parameter("mode2_zeta", 0.02, 0.3, 0.05, log=True),
    Parameter("mode2_gain_ratio", -0.6, 0.6, 0.2),
    Parameter("mode2_angle_deg", -35.0, 35.0, -10.0),
    Parameter("friction", 0.2, 1.2, 0.5, log=True),
    Parameter("mode1_gain_scale", 0.7, 1.3, 1.0),
)


def multi_leg(
    *,
    mass_kg: float = 1.2e-3,
    n_pzt: int = 3,
    mode1_mass_ratio: float = 0.3,
    mode1_pinned_hz: float = 230.0,
    mode1_zeta: float = 0.08,
    mode1_gain_mnpv: float = 2.0,
    mode1_angle_deg: float = 80.0,
    mode2_mass_ratio: float = 0.1,
    mode2_pinned_hz: float = 350.0,
    mode2_zeta: float = 0.05,
    mode2_gain_ratio: float = 0.3,
    mode2_angle_deg: float = -5.0,
    friction: float = 0.5,
    body_length_m: float = 21e-3,
    name: str = "hexapod",
) -> Robot:
    """Cascaded leg modules (the paper's 4- and 6-leg robots, Sec. 2 and 6.2).

    Two collective leg modes given by their pinned-foot frequencies (the paper's "first and
    second natural frequency ~230 Hz, 350 Hz" of the six-leg robot), modal mass ratios,
    damping ratios, foot directions from horizontal, mode 1's actuation gain (mN/V, all PZTs
    together) and mode 2's gain relative to it; ``n_pzt`` elements of Table 2's 4 nF.
    """
    mode1 = _mode_from_pinned(
        mass_kg,
        mode1_mass_ratio,
        mode1_pinned_hz,
        mode1_zeta,
        mode1_gain_mnpv * 1e-3,
        mode1_angle_deg,
    )
    mode2 = _mode_from_pinned(
        mass_kg,
        mode2_mass_ratio,
        mode2_pinned_hz,
        mode2_zeta,
        mode1_gain_mnpv * 1e-3 * mode2_gain_ratio,
        mode2_angle_deg,
    )
    return Robot(
        name=name,
        mass_kg=mass_kg,
        modes=(mode1, mode2),
        capacitance_f=4e-9,
        n_pzt=n_pzt,
        max_voltage_v=200.0,
        reference_voltage_v=100.0,
        surface=Surface(cor=0.588, friction=friction, name="wood"),
        body_length_m=body_length_m,
        body_height_m=3.0e-3,
        source="multi_leg family (milligym.physics.families)",
    )


HEXAPOD_PARAMETERS = (
    Parameter("mode1_mass_ratio", 0.05, 0.6, 0.3, log=True),
    Parameter("mode1_pinned_hz", 180.0, 290.0, 230.0),
    Parameter("mode1_zeta", 0.02, 0.3, 0.08, log=True),
    Parameter("mode1_gain_mnpv", 0.3, 6.0, 2.0, log=True),
    Parameter("mode1_angle_deg", 50.0, 89.0, 80.0),
    Parameter("mode2_mass_ratio", 0.02, 0.4, 0.1, log=True),
    Parameter("mode2_pinned_hz", 290.0, 420.0, 350.0),
    Parameter("mode2_zeta", 0.02, 0.3, 0.05, log=True),
    Parameter("mode2_gain_ratio", -1.0, 1.0, 0.3),
    Parameter("mode2_angle_deg", -35.0, 35.0, -5.0),
    Parameter("friction", 0.2, 1.2, 0.5, log=True),
)


def multi_leg_hexapod(**params: float) -> Robot:
    """The six-leg robot: 1.2 g, 3 PZTs, 21 mm long (170 mm/s = 8.1 body lengths/s)."""
    return multi_leg(**params)


def multi_leg_quadruped(**params: float) -> Robot:
    """The four-leg robot: two of the hexapod's three leg modules (Sec. 2, Fig. 2b).

    The paper gives no numbers of its own for it beyond "very similar behavior" to the
    hexapod (Sec. 6.2) and the shared 170 mm/s top speed (Conclusion). Assumed here: mass
    2/3 of the hexapod's (0.8 g), 2 PZTs, length 2/3 (14 mm); the modal parameters are
    fitted separately to the hexapod's numbers (``data/paper_quadruped.json``).
    """
    return multi_leg(mass_kg=0.8e-3, n_pzt=2, body_length_m=14e-3, name="quadruped", **params)


FAMILIES = {
    "biped": (two_mode_biped, BIPED_PARAMETERS, "paper_biped"),
    "hexapod": (multi_leg_hexapod, HEXAPOD_PARAMETERS, "paper_hexapod"),
    "quadruped": (multi_leg_quadruped, HEXAPOD_PARAMETERS, "paper_quadruped"),
}


# The shipped fits of the collective robots (presets ``biped``, ``hexapod``,
# ``quadruped``; commands and reports in their docstrings and docs/calibration/). The
# sagittal robots of :mod:`milligym.physics.module_families` start from the same modes.
BIPED_COLLECTIVE_FIT = dict(
    mode2_mass_ratio=0.126077,
    mode2_pinned_hz=222.737,
    mode2_zeta=0.0202653,
    mode2_gain_ratio=0.0561121,
    mode2_angle_deg=-2.72827,
    friction=0.237577,
    mode1_gain_scale=0.89004,
)
HEXAPOD_COLLECTIVE_FIT = dict(
    mode1_mass_ratio=0.6,
    mode1_pinned_hz=241.642,
    mode1_zeta=0.152516,
    mode1_gain_mnpv=1.40014,
    mode1_angle_deg=53.7606,
    mode2_mass_ratio=0.0686063,
    mode2_pinned_hz=339.88,
    mode2_zeta=0.0366424,
    mode2_gain_ratio=0.41693,
    mode2_angle_deg=-4.64367,
    friction=0.677023,
)
QUADRUPED_COLLECTIVE_FIT = dict(
    mode1_mass_ratio=0.597746,
    mode1_pinned_hz=236.304,
    mode1_zeta=0.144901,
    mode1_gain_mnpv=0.880088,
    mode1_angle_deg=50.1873,
    mode2_mass_ratio=0.0785565,
    mode2_pinned_hz=363.63,
    mode2_zeta=0.0227568,
    mode2_gain_ratio=0.461541,
    mode2_angle_deg=-5.08592,
    friction=0.475958,
)
