"""Robot parameters: presets, the non-dimensional identity, spread, bad input."""

import math

import pytest

from milligym.physics import LegMode, Robot, Surface, Terrain, get_robot, robot_names
from milligym.physics.tables import stance_frequencies_hz


def test_table2_implied_values():
    robot = get_robot("table2")
    groups = robot.groups(120.0)
    assert groups.mass_ratio == pytest.approx(0.30)
    assert groups.phi_u == pytest.approx(1.04)
    assert groups.phi_g == pytest.approx(0.012)
    assert groups.z_eq_m == pytest.approx(24.3e-6, rel=2e-3)
    mode = robot.modes[0]
    assert mode.gain_npv * 120.0 == pytest.approx(26.0 * robot.mass_kg * 9.81, rel=1e-3)
    assert mode.natural_frequency_hz == pytest.approx(923.0)
    # pinned-foot (stance) resonance f_s = 502 Hz (docs/model.md Sec. 3)
    assert stance_frequencies_hz(robot)[0] == pytest.approx(502.0, rel=0.01)
    # groups change with voltage (docs/model.md Sec. 9)
    assert robot.groups(160.0).phi_u == pytest.approx(1.0297, abs=2e-4)
    assert robot.groups(160.0).phi_g == pytest.approx(0.00891, abs=2e-5)


def test_groups_roundtrip_identity():
    robot = Robot.from_groups(
        phi_u=1.1,
        phi_g=0.018,
        zeta=0.1,
        mode_angle_deg=15,
        natural_frequency_hz=500.0,
        mass_kg=1e-3,
        at_voltage_v=50.0,
    )
    g = robot.groups(50.0)
    assert g.phi_u - 1 == pytest.approx(g.phi_g / g.mass_ratio)
    assert (g.phi_u, g.phi_g, g.zeta) == pytest.approx((1.1, 0.018, 0.1))


def test_inconsistent_groups_are_reported():
    with pytest.raises(ValueError, match=r"mass_ratio=0.5 contradicts .* imply mass_ratio=0.3"):
        Robot.from_groups(
            phi_u=1.04,
            phi_g=0.012,
            mass_ratio=0.5,
            zeta=0.12,
            mode_angle_deg=10,
            natural_frequency_hz=923,
            mass_kg=1e-3,
            at_voltage_v=120,
        )


def test_presets_and_unknown_name():
    assert {"table2", "mems"} <= set(robot_names())
    mems = get_robot("mems")
    assert mems.mass_kg == pytest.approx(0.49e-6)
    assert mems.groups(20.0).phi_u == pytest.approx(1.1)
    with pytest.raises(ValueError, match="unknown robot 'tabel2'; presets are"):
        get_robot("tabel2")


def test_spread_is_seeded():
    robot = get_robot("table2")
    a, b, c = robot.with_spread(1), robot.with_spread(1), robot.with_spread(2)
    assert a == b
    assert a != c
    assert a.modes[0].modal_mass_kg == robot.modes[0].modal_mass_kg
    ratio = a.modes[0].stiffness_npm / robot.modes[0].stiffness_npm
    assert 0.7 < ratio < 1.3
    named = robot.with_spread(3, parameters=("mass",))
    assert named.mass_kg != robot.mass_kg and named.modes == robot.modes


MODE = dict(
    modal_mass_kg=1e-4, stiffness_npm=3000.0, damping_nspm=0.1, gain_npv=1e-3, direction=(0.2, 0.8)
)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("modal_mass_kg", -1.0, r"modal_mass_kg must be > 0 kg, got -1.0"),
        ("stiffness_npm", 0.0, r"stiffness_npm must be > 0 N/m, got 0.0"),
        ("damping_nspm", -0.1, r"damping_nspm must be >= 0 N s/m"),
        ("damping_nspm", 100.0, r"damping ratio of .* allowed is < 0.999"),
        ("gain_npv", math.nan, r"gain_npv must be finite, got nan"),
        ("stiffness_npm", math.inf, r"stiffness_npm must be finite"),
        ("direction", (1.0,), r"direction must be a pair"),
    ],
)
def test_bad_leg_mode(field, value, match):
    with pytest.raises(ValueError, match=match):
        LegMode(**{**MODE, field: value})


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"mass_kg": 0.0}, r"mass_kg must be > 0 kg, got 0.0"),
        ({"mass_kg": math.nan}, r"mass_kg must be finite"),
        ({"capacitance_f": -1e-9}, r"capacitance_f must be > 0 F"),
        ({"max_voltage_v": 0.0}, r"max_voltage_v must be > 0 V"),
        ({"reference_voltage_v": 500.0}, r"reference_voltage_v must be in \(0, 200\] V"),
        ({"energy_convention": "fancy"}, r"energy_convention must be one of 'bipolar', 'literal'"),
        ({"n_pzt": 0}, r"n_pzt must be an integer in \[1, 1000\]"),
        ({"actuator_tau_s": -1.0}, r"actuator_tau_s must be >= 0 s"),
        ({"modes": ()}, r"modes must be a non-empty sequence of LegMode"),
    ],
)
def test_bad_robot(changes, match):
    with pytest.raises((ValueError, TypeError), match=match):
        get_robot("table2").replace(**changes)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cor": 1.5}, r"cor must be in \[0, 1\], got 1.5"),
        ({"cor": -0.1}, r"cor must be in \[0, 1\]"),
        ({"friction": -0.2}, r"friction must be >= 0 \(inf for no slip\), got -0.2"),
        ({"friction": math.nan}, r"friction must be >= 0"),
        ({"impact_friction": -1.0}, r"impact_friction must be >= 0"),
    ],
)
def test_bad_surface(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Surface(**kwargs)


def test_bad_terrain():
    with pytest.raises(ValueError, match="height_m needs one entry per segment"):
        Terrain(start_m=(0.01,), height_m=(0.0,), surface_index=(0,))
    with pytest.raises(ValueError, match="start_m must be strictly increasing"):
        Terrain(start_m=(0.02, 0.01), height_m=(0, 1e-3, 0), surface_index=(0, 0, 0))
    with pytest.raises(ValueError, match=r"surface_index\[1\] must be an integer in \[0, 0\]"):
        Terrain(start_m=(0.01,), height_m=(0.0, 1e-3), surface_index=(0, 1))


def test_painleve_slip_is_refused():
    # slip with a large forward-tilted second mode and high friction: det(mass) <= 0
    legs = (
        LegMode(1e-4, 3000.0, 0.1, 1e-3, (0.2, 0.8)),
        LegMode(1e-5, 3e4, 0.05, 1e-4, (1.0, 0.3)),
    )
    robot = Robot(name="bad", mass_kg=1e-3, modes=legs, surface=Surface(friction=50.0))
    from milligym.physics import Simulator

    with pytest.raises(ValueError, match="Painleve"):
        Simulator(robot)


def test_multimode_needs_finite_friction():
    legs = (
        LegMode(1e-4, 3000.0, 0.1, 1e-3, (0.2, 0.8)),
        LegMode(5e-5, 3e4, 0.05, 1e-4, (0.9, 0.1)),
    )
    robot = Robot(name="two", mass_kg=1e-3, modes=legs)
    from milligym.physics import Simulator

    with pytest.raises(ValueError, match="friction=inf"):
        Simulator(robot)
