"""Regression cases found by the fuzz test, and the contact identities their fixes rest on."""

import numpy as np
import pytest

from milligym.physics import BatchSimulator, LegMode, Robot, Surface, Terrain, get_robot
from milligym.physics import kernels as K
from milligym.physics.sagittal import ContactPoint, LegModule, SagittalRobot, split_symmetric
from milligym.physics.tables import PHASE_STICK, slip_phase


def test_slip_stop_with_the_stick_force_on_the_far_cone_edge():
    """Fuzz case: at a slip stop the stick force sat on the other cone edge within 5e-7
    relative; the stick test called it violated, the old slip-start test (its own, looser
    tolerance) called slip impossible, and no contact mode was accepted (ERR_CONSISTENCY).
    docs/model.md Sec. 7.6: a slip starts exactly when the stick force violates the cone on
    its side."""
    robot = get_robot("table2").replace(surface=Surface(cor=0.0, friction=0.2))
    terrain = Terrain(
        start_m=(0.02406211053379433,),
        height_m=(0.0, 0.00020129552438969312),
        surface_index=(0, 0),
        surfaces=(robot.surface,),
    )
    sim = BatchSimulator([robot], terrain, parallel=False, max_events=20000, diagnostics=True)
    e0 = sim.mechanical_energy_j()[0]
    stats = sim.advance(223.15344676166654, 70.35846036081517, 2.0)[0]
    assert np.all(np.isfinite(sim.x))
    assert stats[K.S_SLIP_TIME] > 0 and stats[K.S_KE_GAIN] == 0
    budget = stats[K.S_W_ACT] - stats[K.S_DAMP] - stats[K.S_IMPACT_LOSS] - stats[K.S_FRICTION_LOSS]
    assert abs(budget - (sim.mechanical_energy_j()[0] - e0)) <= 1e-8 * (
        abs(stats[K.S_W_ACT]) + stats[K.S_DAMP]
    )


def test_touchdowns_late_in_a_long_half_period_keep_the_energy_balance():
    """Fuzz case: an undamped robot hopping with plastic landings inside one 1 s half
    period. The root search's zero tolerance grew with the square of the horizon, so each
    touchdown was declared up to ~1e-12 g H^2 / 2 above the ground and the snap onto it
    removed unaccounted potential energy (2e-13 J over 376 landings, 3e-4 of the net
    energy change). The tolerance now scales with F's terms where F is evaluated."""
    leg = LegMode(
        modal_mass_kg=0.0003136,
        stiffness_npm=4486.717991814322,
        damping_nspm=0.0,
        gain_npv=0.0006809775,
        direction=(0.0, 1.0),
    )
    robot = Robot(name="custom", mass_kg=0.00049, modes=(leg,), surface=Surface(cor=0.0))
    sim = BatchSimulator([robot], None, parallel=False, diagnostics=True)
    e0 = sim.mechanical_energy_j()[0]
    stats = sim.advance(0.5, 12.0, 1.0)[0]
    e1 = sim.mechanical_energy_j()[0]
    assert stats[K.S_IMPACTS] > 300
    work, damp = stats[K.S_W_ACT], stats[K.S_DAMP]
    loss = stats[K.S_IMPACT_LOSS] + stats[K.S_FRICTION_LOSS]
    residual = abs((work - damp - loss) - (e1 - e0))
    # the fuzz test's bound, and a much tighter one (round-off of the net flows)
    assert residual <= 1e-5 * (abs(work) + damp + loss + abs(e0) + abs(e1)) + 1e-15
    assert residual <= 1e-8 * abs(e1 - e0)


def _rates(tables, phase, w, volt_v):
    """Contact force per unit mass (Fy, Fz) of ``phase`` at internal state ``w``."""
    d = w.size
    n = d // 2
    a = tables.phases[0, phase, K.PH_A : K.PH_A + d, :d]
    rhs = (
        a @ w + tables.phases[0, phase, K.PH_B0, :d] + tables.phases[0, phase, K.PH_B1, :d] * volt_v
    )
    qdd = rhs[n : 2 * n]
    ey = tables.modes[0, K.M_EY, :n]
    ez = tables.modes[0, K.M_EZ, :n]
    g = tables.scalars[0, K.T_GRAVITY]
    return float(ey @ qdd), float(g + ez @ qdd)


@pytest.mark.parametrize(
    "robot",
    [
        get_robot("table2").replace(surface=Surface(cor=0.5, friction=0.2)),
        get_robot("biped"),
        get_robot("hexapod"),
    ],
    ids=["table2-mu0.2", "biped", "hexapod"],
)
def test_slip_start_condition_is_the_stick_cone_violation(robot):
    """For a foot at rest, slip with sign s accelerates in its direction exactly when the
    stick force F* violates the cone on side s:
    s dv_s/dt = -det(W) (mu Fz* + s Fy*) / (W_zz - s mu W_zy) (forces in N, W in 1/kg)."""
    sim = BatchSimulator([robot], None, parallel=False)
    tables = sim._tables
    n = len(robot.modes)
    mu = robot.surface.friction
    w_mat = tables.scalars[0, K.T_W : K.T_W + 4].reshape(2, 2)
    det = float(np.linalg.det(w_mat))
    big_m = robot.mass_kg
    rng = np.random.default_rng(0)
    scale_q = abs(tables.phases[0, PHASE_STICK, K.PH_WEQ1, 0]) * robot.max_voltage_v
    for _ in range(200):
        w = np.concatenate([rng.normal(0.0, scale_q, n), rng.normal(0.0, 3000.0 * scale_q, n)])
        volt = rng.uniform(-robot.max_voltage_v, robot.max_voltage_v)
        fy_s, fz_s = _rates(tables, PHASE_STICK, w, volt)
        for sign in (1, -1):
            fy, fz = _rates(tables, slip_phase(0, sign), w, volt)
            # slip: Fy = -s mu Fz, so s dv_s/dt = -mu Fz/M - s ey.q''
            slip_acc = -mu * fz - sign * fy
            den = big_m * (w_mat[1, 1] - sign * mu * w_mat[1, 0])
            assert den > 0
            predicted = -(big_m**2) * det * (mu * fz_s + sign * fy_s) / den
            assert slip_acc == pytest.approx(predicted, rel=1e-9, abs=1e-9 * abs(fz_s) + 1e-12)
            # the slip's normal force: Fz = -a_free,z / (W_zz - s mu W_zy) with a_free the
            # free foot's acceleration -W F* (it presses exactly when the free foot falls)
            a_free_z = -big_m * (w_mat[1, 0] * fy_s + w_mat[1, 1] * fz_s)
            assert fz == pytest.approx(-a_free_z / den, rel=1e-9, abs=1e-9 * abs(fz_s) + 1e-12)


def test_frictionless_floor_at_rest_does_not_chatter():
    """Fuzz case: the biped at ~0 V on a frictionless floor. The foot's slip velocity is
    round-off that reverses with the modes' oscillation; each reversal was a slip stop,
    the pinned foot slipped again at once (a cone of zero width), and the event cap was
    reached. With mu = 0 the slip sign only labels the phase: no slip-stop events."""
    robot = get_robot("biped").replace(surface=Surface(cor=0.0, friction=0.0))
    sim = BatchSimulator([robot], None, parallel=False, max_events=20000, diagnostics=True)
    stats = sim.advance(1.0, 1.92e-08, 1.0)[0]
    assert stats[K.S_EVENTS] < 10


@pytest.mark.parametrize(("frequency_hz", "voltage_v"), [(5.0, 160.0), (220.0, 80.0)])
def test_frictionless_floor_slides_and_balances_energy(frequency_hz, voltage_v):
    robot = get_robot("biped").replace(surface=Surface(cor=0.588, friction=0.0))
    sim = BatchSimulator([robot], None, parallel=False, diagnostics=True)
    e0 = sim.mechanical_energy_j()[0]
    stats = sim.advance(frequency_hz, voltage_v, 0.6)[0]
    e1 = sim.mechanical_energy_j()[0]
    assert stats[K.S_SLIP_TIME] > 0 and stats[K.S_FRICTION_LOSS] == 0.0
    budget = stats[K.S_W_ACT] - stats[K.S_DAMP] - stats[K.S_IMPACT_LOSS]
    assert abs(budget - (e1 - e0)) <= 1e-8 * (abs(stats[K.S_W_ACT]) + stats[K.S_DAMP])


def test_foot_reaching_the_top_of_a_face_keeps_rising():
    """Fuzz case (long profile, seed 23): the biped climbs a 1.5 mm barrier. The foot
    pressed against the face reached its top (EV_OVER) within the root tolerance below
    it, so on the upper segment it counted as touching down while still rising: the
    touchdown stopped its upward velocity (and, with the grazing rule of the time, pinned
    it without accounting: 4.8e-7 J missing). The foot is now snapped onto the top."""
    surface = Surface(cor=0.2761044384860834, friction=0.6)
    robot = get_robot("biped").replace(surface=surface)
    terrain = Terrain(
        start_m=(0.005943437803232287, 0.03125, 0.046875),
        height_m=(0.0, 0.0015, 0.0, 0.0),
        surface_index=(0, 0, 0, 0),
        surfaces=(surface,),
    )
    sim = BatchSimulator([robot], terrain, parallel=False, diagnostics=True)
    e0 = sim.mechanical_energy_j()[0]
    work = damp = loss = 0.0
    for f, v, d in (
        (0.5, 183.39895243717578, 1.526705590083144),
        (142.3458428362329, 170.87590536034725, 2.0),
    ):
        stats = sim.advance(f, v, d)[0]
        work += stats[K.S_W_ACT]
        damp += stats[K.S_DAMP]
        loss += stats[K.S_IMPACT_LOSS] + stats[K.S_FRICTION_LOSS]
    e1 = sim.mechanical_energy_j()[0]
    assert stats[K.S_FACE_HITS] > 0
    assert abs((work - damp - loss) - (e1 - e0)) <= 1e-9 * (abs(work) + damp + loss)


def test_foot_leaving_a_face_does_not_hit_it_again_at_once():
    """Env case (v0 vector env, seeds 0-15, a constant 296 Hz / 60 V, lane 12 at step 39):
    the flying foot held plastically by a barrier's face was released (face force
    turning tensile) at an instant where its normal speed and free acceleration were zero,
    and the flight's boundary function, a double root at that instant, was negative by
    round-off: the foot hit the face again at the same instant, then every picosecond,
    until the event cap (20,000 in a half period) raised SimulationError. A foot leaving a
    face now gets the pass-over hysteresis (docs/model.md Sec. 7.5)."""
    from milligym.envs.vector import MilliGaitVectorEnv

    env = MilliGaitVectorEnv(num_envs=16)
    env.reset(seed=list(range(16)))
    sim = env.task.sim
    action = np.tile([0.9, -0.4], (16, 1))
    face_hits = 0.0
    for _ in range(45):
        env.step(action)
        face_hits += sim.stats[12, K.S_FACE_HITS]
    assert face_hits > 0  # the case still reaches the face it chattered on
    assert np.all(sim.status == K.OK)
    assert sim.stats[12, K.S_MAX_EVENTS_HALF] < 1000
    env.close()


@pytest.mark.parametrize("cor, seed", [(0.0, 3), (0.125, 4)])
def test_coupled_sliding_impacts_without_a_newton_coulomb_solution_do_not_gain_energy(cor, seed):
    """Long-fuzz case: the calibrated hexapod's modules on low-friction ground (mu 0.05),
    5 Hz / 100 V. A foot touching down beside two sliding feet had no complementary
    Newton-Coulomb impulse; the old fallback kept the sliding rows, one of which then
    pulled, so its friction pushed along the slip and the impact gained kinetic energy (4
    and 1 such impacts in the first 0.5 s of the two cases). The fallback is now the frictionless
    complementarity impact (docs/model_sagittal.md Sec. 4), which cannot gain energy."""
    robot = (
        get_robot("hexapod_modules")
        .replace(surface=Surface(cor=cor, friction=0.05))
        .with_spread(seed)
    )
    terrain = Terrain(height_m=(0.0,), surfaces=(robot.surface,))
    sim = BatchSimulator([robot], terrain, parallel=False, diagnostics=True)
    e0 = sim.mechanical_energy_j()[0]
    stats = sim.advance(5.0, 100.0, 0.5)[0]
    assert sim.status[0] == K.OK and not stats[K.S_TUMBLED]
    assert stats[K.S_CONE_FAIL] > 0  # the case still reaches the fallback
    assert stats[K.S_KE_GAIN] == 0
    budget = stats[K.S_W_ACT] - stats[K.S_DAMP] - stats[K.S_IMPACT_LOSS] - stats[K.S_FRICTION_LOSS]
    assert abs(budget - (sim.mechanical_energy_j()[0] - e0)) <= 1e-9 * abs(stats[K.S_W_ACT])


def test_two_coupled_feet_landing_in_turn_do_not_chatter():
    """Long-fuzz case: the biped split into two modules 7.8 mm apart, pitch locked, 10 %
    module asymmetry, CoR 0.5, mu 0.6, 1 Hz / 46 V. Each foot's plastic landing lifted the
    other (which would have pulled) at ~1e-7 m/s; it landed again 4 ns later and lifted the
    first, the velocities shrinking to round-off and then not at all: 20,001 impacts in one
    half period (event cap). An active contact whose pull would change its own normal
    velocity by less than v_stick now stays, as a rebound slower than v_stick is plastic
    (docs/model_sagittal.md Sec. 4)."""
    robot = split_symmetric(
        get_robot("biped"),
        2,
        positions_m=[-0.00390625, 0.00390625],
        depth_m=0.001953125,
        flanges=False,
        pitch_locked=True,
    )
    robot = robot.replace(
        surface=Surface(cor=0.5, friction=0.6), tumble_angle_deg=None, module_asymmetry_sd=0.1
    ).with_spread(62)
    terrain = Terrain(height_m=(0.0,), surfaces=(robot.surface,))
    sim = BatchSimulator([robot], terrain, parallel=False, diagnostics=True)
    e0 = sim.mechanical_energy_j()[0]
    stats = sim.advance(1.0, 46.0, 0.125, check=False)[0]
    assert sim.status[0] == K.OK, sim.error_message(0)
    assert stats[K.S_IMPACTS] > 10  # the feet still land
    assert stats[K.S_MAX_EVENTS_HALF] < 1000 and stats[K.S_KE_GAIN] == 0
    budget = stats[K.S_W_ACT] - stats[K.S_DAMP] - stats[K.S_IMPACT_LOSS] - stats[K.S_FRICTION_LOSS]
    assert abs(budget - (sim.mechanical_energy_j()[0] - e0)) <= 1e-9 * abs(stats[K.S_W_ACT])


def test_calibrated_biped_modules_hopping_at_2_2_hz_does_not_chatter():
    """The calibrated two-module biped, realisation 12, at 2.2 Hz / 100 V hit the event cap
    1.9-2.0 s in (one of 32 realisations over 10 s) before the sub-threshold pull rule
    (docs/model_sagittal.md Sec. 4); now every one of the 32 runs its 10 s."""
    robot = get_robot("biped_modules").with_spread(12)
    terrain = Terrain(height_m=(0.0,), surfaces=(robot.surface,))
    sim = BatchSimulator([robot], terrain, parallel=False)
    stats = sim.advance(2.2, 100.0, 2.5, check=False)[0]
    assert sim.status[0] == K.OK, sim.error_message(0)
    assert stats[K.S_MAX_EVENTS_HALF] < 1000 and stats[K.S_IMPACTS] > 0


@pytest.mark.parametrize(("name", "calls"), [("hexapod_modules", 10), ("quadruped_modules", 1)])
def test_a_foot_lifting_at_a_grazing_instant_does_not_touch_down_again_at_once(name, calls):
    """The calibrated hexapod and quadruped at 20 Hz / 160 V hit the event cap 9 s in (in
    1 s calls) and 10 s in (one call): a slipping foot lifted where the root search put
    its normal force at zero (1.4e-12 N); in flight its acceleration was that residual's
    image, -5.7e-9 m/s^2, reversed by a jerk of 3,100 m/s^3 within 2 ps, and the touchdown
    search called the dip a touchdown at once; the landing (no impulse) put the foot back
    into slip with the same residual: 10,000 events in 20 ns. A dip whose lowest point
    stays within the zero tolerance is no touchdown (_first_root's shallow_dips). Over
    10 s at 16 constant drives x 4 realisations, 12 of 160 hexapod and 7 of 160 quadruped
    lanes failed before, none after."""
    robot = get_robot(name)
    sim = BatchSimulator([robot], parallel=False)
    for _ in range(calls):
        stats = sim.advance(20.0, 160.0, 10.0 / calls, check=False)[0]
        assert sim.status[0] == K.OK, sim.error_message(0)
        assert stats[K.S_MAX_EVENTS_HALF] < 1000 and stats[K.S_KE_GAIN] == 0


def test_a_flange_at_rest_on_low_friction_ground_does_not_chatter():
    """Long-fuzz case (hypothesis seed 1): a one-module biped with flanges on mu = 0.05
    ground at 1 Hz / 46 V hit the event cap (20,001 slip-stop / cone events in one half
    period) - taken then for a Painleve-type indeterminacy of foot and flange; it was the
    round-off dip of docs/model.md Sec. 8.3 (a contact whose event function sits at zero
    re-triggered at once), and the shallow-dip rule ends it: 158 events in 0.125 s."""
    robot = SagittalRobot(
        name="fuzz seed 1",
        mass_kg=0.00049,
        modules=(
            LegModule(
                position_m=-0.000375048618483056,
                depth_m=0.003,
                modes=(
                    LegMode(
                        modal_mass_kg=0.0001469999999999999,
                        stiffness_npm=4975.103552799647,
                        damping_nspm=0.20325068095338675,
                        gain_npv=0.0009269722097999994,
                        direction=(0.17364817766693033, 0.8263518223330697),
                    ),
                    LegMode(
                        modal_mass_kg=6.177773e-05,
                        stiffness_npm=1115.3141885009325,
                        damping_nspm=0.010527499964077,
                        gain_npv=5.844047158949996e-05,
                        direction=(0.9988665108354989, -0.04759930179441897),
                    ),
                ),
            ),
        ),
        points=(
            ContactPoint(position_m=(0.0055, -0.00268), role="flange"),
            ContactPoint(position_m=(-0.0055, -0.00268), role="flange"),
        ),
        surface=Surface(cor=0.75, friction=0.05),
        plastic_speed_mps=0.0001248430010087637,
    )
    terrain = Terrain(height_m=(0.0,), surfaces=(robot.surface,))
    sim = BatchSimulator([robot], terrain, parallel=False, diagnostics=True)
    stats = sim.advance(1.0, 46.0, 0.125, check=False)[0]
    assert sim.status[0] == K.OK, sim.error_message(0)
    assert stats[K.S_MAX_EVENTS_HALF] < 1000 and stats[K.S_KE_GAIN] == 0
    assert stats[K.S_UNRESOLVED] == 0


@pytest.mark.parametrize(
    ("frequency_hz", "voltage_v", "duration_s"), [(20.0, 160.0, 15.0), (11.7, 200.0, 20.0)]
)
def test_a_foot_grazing_beside_a_sticking_foot_does_not_stall_the_hexapod(
    frequency_hz, voltage_v, duration_s
):
    """The two lanes of `benchmarks/sagittal_robustness.py --duration 30` that still failed
    (hexapod_modules, realisation 6, event cap at 11.7 s and 19.0 s): a foot grazing at
    5.8e-13 m/s beside a sticking foot, whose plastic landing moved the sticking foot into
    a slip that stopped 1e-13 s later, after which stick again gave the grazing foot the
    same approach speed - a fixed point. Once the event sequence stalls (200 events within
    1 ns), a slip stop's resolve takes the touching foot too, and it closes."""
    sim = BatchSimulator([get_robot("hexapod_modules").with_spread(6)], parallel=False)
    for _ in range(int(duration_s / 5.0)):
        stats = sim.advance(frequency_hz, voltage_v, 5.0, check=False)[0]
        assert sim.status[0] == K.OK, sim.error_message(0)
    assert stats[K.S_KE_GAIN] == 0
