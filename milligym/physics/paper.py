"""The paper's own robots, taken at face value: Table 2's two-leg robot and Sec. 6.3's
MEMS-scale projection. Nothing here is fitted; the calibrated families
(:mod:`milligym.physics.families`) start from :func:`table2`.
"""

from __future__ import annotations

from milligym.physics.robot import Robot


def table2() -> Robot:
    """The two-leg robot of the paper's Table 2, taken at face value (docs/model.md).

    Source (Table 2): mass 0.49 g, height 3.2 mm, length 11 mm, PZT capacitance 4 nF,
    resonant frequency 923 Hz, damping ratio 0.12, CoR 0.588, mode angle 10 deg,
    Phi_u = 1.04 and Phi_g = 0.012 at 120 V. Implied (docs/model.md Sec. 9): mass ratio
    0.012 / 0.04 = 0.30, z_eq(120 V) = 24.3 um, u0(120 V) = 26 M g. Experiments ran up to
    200 V. Single leg mode, no-slip stance and impacts (the paper's model). Nothing fitted.
    """
    return Robot.from_groups(
        phi_u=1.04,
        phi_g=0.012,
        zeta=0.12,
        mode_angle_deg=10.0,
        natural_frequency_hz=923.0,
        mass_kg=0.49e-3,
        at_voltage_v=120.0,
        cor=0.588,
        name="table2",
        capacitance_f=4e-9,
        n_pzt=1,
        max_voltage_v=200.0,
        body_length_m=11e-3,
        body_height_m=3.2e-3,
        source="Qu, Zhang, Oldham 2018, Table 2 (paper-faithful, docs/model.md)",
    )


def mems() -> Robot:
    """Section 6.3's projection: the 2-leg robot scaled 10x down, thin-film PZT.

    Source (Sec. 6.3): 0.49 mg, Phi_u = 1.1, Phi_g = 0.018, Psi_z,max = 28, damping ratio
    0.12, CoR 0.588, mode angle 10 deg (the paper swaps the last two), simulated at 20 V
    where it "would remain capable of jumping about 2 mm" (Fig. 15).
    Assumed here: the natural frequency is not given; Psi_z,max = 28 with a ~2 mm jump
    implies z_eq = 71 um and, with Phi_g = 0.018, f_n = sqrt(g / (Phi_g z_eq)) / 2 pi
    = 440 Hz. Capacitance scales with area / thickness: 4 nF x 1/100 x (0.48 mm / 1 um)
    = 19.2 nF. Thin-film PZT limit 30 V. Body 1.1 x 0.32 mm.
    """
    return Robot.from_groups(
        phi_u=1.1,
        phi_g=0.018,
        zeta=0.12,
        mode_angle_deg=10.0,
        natural_frequency_hz=440.0,
        mass_kg=0.49e-6,
        at_voltage_v=20.0,
        cor=0.588,
        name="mems",
        capacitance_f=19.2e-9,
        n_pzt=1,
        max_voltage_v=30.0,
        body_length_m=1.1e-3,
        body_height_m=0.32e-3,
        source="Qu, Zhang, Oldham 2018, Sec. 6.3 / Fig. 15 (f_n and C inferred, see docstring)",
    )
