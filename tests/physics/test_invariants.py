"""Physical invariants of the hybrid model: equilibrium, rebounds, energy balance."""

import math

import numpy as np
import pytest

from milligym.physics import LegMode, Robot, Simulator, Surface, get_robot
from milligym.physics import kernels as K


def _vertical_table2(**changes) -> Robot:
    """table2 with a vertical mode (phi = 0): the paper's z_eq applies exactly."""
    base = Robot.from_groups(
        phi_u=1.04,
        phi_g=0.012,
        zeta=0.12,
        mode_angle_deg=0.0,
        natural_frequency_hz=923.0,
        mass_kg=0.49e-3,
        at_voltage_v=120.0,
    )
    return base.replace(**changes) if changes else base


def test_static_equilibrium_equals_paper_z_eq():
    robot = _vertical_table2()
    sim = Simulator(robot)
    # a 0.01 Hz square wave holds +V for 50 s: settle for 1 s at 120 V
    sim.advance(0.01, 120.0, 1.0)
    mode = robot.modes[0]
    z_eq = (mode.gain_npv * 120.0 - robot.mass_kg * robot.gravity_mps2) / mode.stiffness_npm
    assert z_eq == pytest.approx(robot.groups(120.0).z_eq_m, rel=1e-12)
    assert sim.state["z_m"] == pytest.approx(z_eq, rel=1e-9)
    assert sim.state["mode"] == "stick"


def test_static_equilibrium_tilted_mode():
    robot = get_robot("table2")
    sim = Simulator(robot)
    sim.advance(0.01, 100.0, 1.0)
    mode = robot.modes[0]
    ey, ez = mode.direction
    q = (mode.gain_npv * 100.0 - robot.mass_kg * robot.gravity_mps2 * ez) / mode.stiffness_npm
    assert sim.state["q_m"][0] == pytest.approx(q, rel=1e-9)
    assert sim.state["z_m"] == pytest.approx(ez * q, rel=1e-9)


def test_free_drop_rebound_heights_shrink_by_cor_squared():
    cor = 0.6
    leg = LegMode(
        modal_mass_kg=1e-4,
        stiffness_npm=3000.0,
        damping_nspm=0.1,
        gain_npv=1e-3,
        direction=(0.0, 0.0),
    )
    robot = Robot(
        name="point", mass_kg=1e-3, modes=(leg,), surface=Surface(cor=cor), plastic_speed_mps=1e-6
    )
    sim = Simulator(robot, log_events=True, record_dt_s=1e-5)
    h0 = 2e-3
    sim.set_flight_state(z_m=h0)
    sim.advance(1e-3, 0.0, 0.12)
    traj = sim.trajectory()
    events = sim.events()
    touchdowns = events[events[:, 1] == K.EV_TOUCHDOWN][:, 0]
    assert len(touchdowns) >= 3
    apexes = []
    for t0, t1 in zip(touchdowns[:3], touchdowns[1:4]):
        inside = (traj["t_s"] > t0) & (traj["t_s"] < t1)
        apexes.append(traj["z_m"][inside].max())
    ratios = np.array(apexes[1:3]) / np.array(apexes[0:2])
    # point mass: exact ratio alpha^2 (apex sampled at 10 us: relative error ~1e-4)
    np.testing.assert_allclose(ratios, cor**2, rtol=2e-3)
    assert apexes[0] == pytest.approx(cor**2 * h0, rel=2e-3)


def test_landing_cascade_ends_in_stance():
    """The geometric (Zeno-like) rebound cascade ends after finitely many bounces."""
    sim = Simulator("table2", log_events=True)
    sim.advance(2.0, 160.0, 0.5)
    stats = sim.advance(2.0, 160.0, 0.5)
    assert stats.n_impacts < 80  # two landings per cycle, ~15 bounces each
    assert sim.state["mode"] == "stick"


def _conservative_robot() -> Robot:
    base = get_robot("table2")
    mode = base.modes[0]
    elastic = LegMode(mode.modal_mass_kg, mode.stiffness_npm, 0.0, mode.gain_npv, mode.direction)
    return base.replace(
        modes=(elastic,), surface=Surface(cor=1.0, impact_friction=0.0), plastic_speed_mps=0.0
    )


def test_energy_conserved_in_conservative_limit():
    """zeta = 0, alpha = 1, frictionless impacts, constant forcing: E - W_act is constant."""
    robot = _conservative_robot()
    sim = Simulator(robot, diagnostics=True)
    e0 = sim.mechanical_energy_j()
    work = 0.0
    for _ in range(5):
        # 0.01 Hz: the drive stays at +150 V for the whole test (constant forcing)
        stats = sim.advance(0.01, 150.0, 0.02)
        work += stats.raw[K.S_W_ACT]
        assert stats.raw[K.S_DAMP] == 0.0
    e1 = sim.mechanical_energy_j()
    assert stats.n_impacts + stats.n_liftoffs > 0
    # actuator work counted from the first instant (incl. the 0 -> V step)
    assert abs((e1 - e0) - work) <= 1e-9 * abs(work)


@pytest.mark.parametrize(
    ("frequency_hz", "voltage_v"), [(2.0, 160.0), (30.0, 120.0), (200.0, 100.0)]
)
def test_energy_balance(frequency_hz, voltage_v):
    """Actuator work - damping - impact losses - friction = change of mechanical energy."""
    sim = Simulator("table2", diagnostics=True)
    e0 = sim.mechanical_energy_j()
    stats = sim.advance(frequency_hz, voltage_v, 0.6).raw
    e1 = sim.mechanical_energy_j()
    budget = stats[K.S_W_ACT] - stats[K.S_DAMP] - stats[K.S_IMPACT_LOSS] - stats[K.S_FRICTION_LOSS]
    scale = abs(stats[K.S_W_ACT]) + stats[K.S_DAMP]
    assert abs(budget - (e1 - e0)) <= 1e-8 * scale
    assert stats[K.S_DAMP] > 0 and stats[K.S_IMPACT_LOSS] >= 0
    assert stats[K.S_KE_GAIN] == 0 and stats[K.S_CONE_FAIL] == 0


def test_energy_balance_with_slip():
    """Finite friction: slip phases and friction work enter the balance."""
    surface = Surface(cor=0.588, friction=0.3)
    robot = get_robot("table2").replace(surface=surface)
    sim = Simulator(robot, diagnostics=True)
    e0 = sim.mechanical_energy_j()
    stats = sim.advance(150.0, 120.0, 0.6).raw
    e1 = sim.mechanical_energy_j()
    assert stats[K.S_SLIP_TIME] > 0
    assert stats[K.S_FRICTION_LOSS] > 0
    budget = stats[K.S_W_ACT] - stats[K.S_DAMP] - stats[K.S_IMPACT_LOSS] - stats[K.S_FRICTION_LOSS]
    scale = abs(stats[K.S_W_ACT]) + stats[K.S_DAMP]
    assert abs(budget - (e1 - e0)) <= 1e-8 * scale


def test_charging_energy_conventions():
    robot = get_robot("table2")
    # 3.2 uJ: a +/-20 V square wave swings 40 V on 4 nF (docs/model.md Sec. 4.3, 11.3)
    assert robot.switch_energy_j(-20.0, 20.0) == pytest.approx(3.2e-6)
    literal = robot.replace(energy_convention="literal")
    assert literal.switch_energy_j(-20.0, 20.0) == pytest.approx(0.8e-6)
    sim = Simulator(robot)
    stats = sim.advance(2.0, 160.0, 3.0)
    # 12 switches: the first 0 -> 160 V, then 11 full swings
    assert stats.n_switches == 12
    assert stats.energy_j == pytest.approx(
        robot.switch_energy_j(0, 160) + 11 * robot.switch_energy_j(-160, 160)
    )
    # P = 2 f E1 at 2 Hz / 160 V is 819 uW (the paper's "819 uJ")
    assert 2 * 2.0 * robot.switch_energy_j(-160, 160) == pytest.approx(819.2e-6)


def test_never_nan_and_foot_above_ground():
    sim = Simulator("table2", record_dt_s=2e-5)
    for f in (1.0, 37.0, 230.0, 923.0, 1800.0):
        sim.advance(f, 200.0, 0.05)
    traj = sim.trajectory()
    for values in traj.values():
        assert np.all(np.isfinite(values))
    assert traj["foot_z_m"].min() > -1e-12


def test_event_cap_is_an_error_with_state():
    from milligym.physics import SimulationError

    sim = Simulator("table2", max_events=3)
    with pytest.raises(SimulationError, match="event cap") as info:
        sim.advance(2.0, 160.0, 0.5)
    assert "z_m" in info.value.state and math.isfinite(info.value.state["z_m"])
