"""The sagittal model (leg modules, pitch): reductions, exact vs RK4, energy, tumbling.

docs/model_sagittal.md states the model and what each check here pins down.
"""

import dataclasses
import math

import numpy as np
import pytest

from milligym.physics import BatchSimulator, Simulator, Surface, Terrain, get_robot, simulate
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.presets import biped, hexapod
from milligym.physics.sagittal import ContactPoint, LegModule, SagittalRobot, split_symmetric

# columns both kernels define the same way (the sagittal kernel finds the CoM's and the
# feet's extrema inside stance pieces exactly; the symmetric one samples them at piece
# ends, so S_COM_MIN, S_FOOT_MAX and the per-cycle clearance are compared separately)
SHARED = [
    K.S_PROGRESS,
    K.S_COM_MAX,
    K.S_AIRBORNE,
    K.S_SLIP_TIME,
    K.S_IMPACTS,
    K.S_LIFTOFFS,
    K.S_ENERGY,
    K.S_UP,
    K.S_UP_REST,
    K.S_DOWN_REST,
    K.S_CYCLES,
    K.S_APEX_SUM,
]


def _rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1e-300)))


def _detuned(robot, module, factor):
    mod = robot.modules[module]
    modes = tuple(dataclasses.replace(m, stiffness_npm=m.stiffness_npm * factor) for m in mod.modes)
    mods = list(robot.modules)
    mods[module] = dataclasses.replace(mod, modes=modes)
    return robot.replace(modules=tuple(mods))


# ------------------------------------------------------------------ reductions
@pytest.mark.parametrize("drive", [(2.0, 160.0, 1.0), (5.0, 160.0, 1.0), (10.0, 160.0, 0.5)])
def test_one_module_under_the_com_with_locked_pitch_is_the_symmetric_biped_hopping(drive):
    """K = 1 at l = 0, pitch locked, no flanges: today's two-mode biped. Same events (kinds
    and count); metrics to 1e-9 relative (the two kernels' root searches converge each
    event time to 1e-12 of the event function's scale, not to the last bit)."""
    f, v, t = drive
    sym = BatchSimulator([biped()], parallel=False)
    sag = BatchSimulator([split_symmetric(biped(), 1, pitch_locked=True)], parallel=False)
    full1 = sym.advance(f, v, t)[0].copy()
    full2 = sag.advance(f, v, t)[0].copy()
    s1, s2 = full1[SHARED], full2[SHARED]
    assert s1[SHARED.index(K.S_IMPACTS)] == s2[SHARED.index(K.S_IMPACTS)]
    assert _rel(s1, s2) < 1e-9
    assert abs(sag.pitch_rad()[0]) == 0.0
    # stance extrema: the exact search finds at least what the piece ends show
    assert full2[K.S_COM_MIN] <= full1[K.S_COM_MIN] + 1e-12
    assert full2[K.S_FOOT_MAX] >= full1[K.S_FOOT_MAX] - 1e-12


@pytest.mark.parametrize("drive", [(216.0, 100.0), (216.0, 60.0), (400.0, 100.0)])
def test_one_module_reduction_running_over_the_predictable_horizon(drive):
    """Running drives are chaotic in the symmetric model itself (a 1e-14 change of one
    stiffness moves its 216 Hz / 100 V metrics by ~5e-5 after 0.2 s): compared over 50 ms."""
    f, v = drive
    sym = BatchSimulator([biped()], parallel=False)
    sag = BatchSimulator([split_symmetric(biped(), 1, pitch_locked=True)], parallel=False)
    s1 = sym.advance(f, v, 0.05)[0, SHARED].copy()
    s2 = sag.advance(f, v, 0.05)[0, SHARED].copy()
    assert _rel(s1, s2) < 1e-7


@pytest.mark.parametrize("drive", [(2.0, 160.0, 1.0), (20.0, 160.0, 0.5)])
def test_identical_modules_in_a_symmetric_layout_equal_the_collective_model(drive):
    """Three identical modules at -7, 0, +7 mm, no spread, no flanges, pitch locked: the
    modules move in phase, every module lands at every collective impact and the robot is
    the collective hexapod (1/K of its parameters each)."""
    f, v, t = drive
    collective = hexapod()
    split = split_symmetric(collective, 3, pitch_locked=True)
    sym = BatchSimulator([collective], parallel=False)
    sag = BatchSimulator([split], parallel=False)
    s1 = sym.advance(f, v, t)[0].copy()
    s2 = sag.advance(f, v, t)[0].copy()
    q = sag.x[0, K.XS_Q + 3 : K.XS_Q + 9].reshape(3, 2)
    assert np.max(np.abs(q - q[1])) < 1e-10 * np.max(np.abs(q))
    assert s1[K.S_IMPACTS] > 0
    assert np.all(s2[K.S_MOD_IMPACTS : K.S_MOD_IMPACTS + 3] == s1[K.S_IMPACTS])
    cols = [c for c in SHARED if c not in (K.S_IMPACTS, K.S_LIFTOFFS)]
    assert _rel(s1[cols], s2[cols]) < 1e-8


def test_a_symmetric_robot_pitches_through_the_depth_of_its_feet():
    """Pitch free, identical modules, symmetric layout: with the feet level with the CoM
    (depth 1e-9 m) theta stays at the 1e-9 level through take-off (the torque is h sum F_y);
    with the feet 1.5 mm below the CoM the same forces pitch the body by > 1e-3 rad."""
    flat = split_symmetric(hexapod(), 3, depth_m=1e-9)
    deep = split_symmetric(hexapod(), 3)
    s_flat = BatchSimulator([flat], parallel=False).advance(20.0, 160.0, 0.005)[0]
    s_deep = BatchSimulator([deep], parallel=False).advance(20.0, 160.0, 0.005)[0]
    assert s_flat[K.S_PITCH_MAX] < 1e-8
    assert s_deep[K.S_PITCH_MAX] > 1e-3


# ------------------------------------------------------------------ exact vs RK4
def _events(sim, f, v, t):
    log = np.zeros((20000, K.NLOG))
    stats = sim.advance(f, v, t, events=log)
    return log[: int(stats[0, K.S_EVLOG])].copy(), stats[0].copy()


@pytest.mark.parametrize("detune", [1.0, 1.05])
def test_exact_and_rk4_agree_in_regular_hopping(detune):
    """Same event sequence (kinds, contacts, configurations) and window metrics within
    1e-4, nominal modules and with module 2 detuned by 5 % in stiffness."""
    robot = _detuned(get_robot("hexapod_modules"), 1, detune)
    exact = BatchSimulator([robot], parallel=False)
    rk4 = BatchSimulator([robot], parallel=False, integrator="rk4", rk4_step_s=2e-6)
    # the detuned robot lands two feet within 1e-8 s of each other at 27 ms: the order of
    # such near-simultaneous touchdowns is round-off, so it is compared up to there
    horizon = 0.2 if detune == 1.0 else 0.026
    log_e, s_e = _events(exact, 2.0, 160.0, horizon)
    log_r, s_r = _events(rk4, 2.0, 160.0, horizon)
    n = min(len(log_e), len(log_r), 40)
    assert n >= 20
    assert np.array_equal(
        log_e[:n, [K.L_KIND, K.L_MODE, K.L_FOOT_Y]], log_r[:n, [K.L_KIND, K.L_MODE, K.L_FOOT_Y]]
    )
    assert np.max(np.abs(log_e[:n, K.L_T] - log_r[:n, K.L_T])) < 1e-7
    for col in (K.S_PROGRESS, K.S_COM_MAX, K.S_AIRBORNE, K.S_ENERGY):
        assert abs(s_e[col] - s_r[col]) <= 1e-4 * abs(s_e[col])


def _drop(integrator, deg):
    robot = get_robot("hexapod_modules").replace(tumble_angle_deg=60.0)
    sim = BatchSimulator([robot], parallel=False, integrator=integrator, rk4_step_s=2e-6)
    th = math.radians(deg)
    z = robot.standing_height_m + 0.3e-3 + 0.5 * robot.body_length_m * math.sin(th)
    sim.set_flight_state(0, z_m=z, pitch_rad=th)
    rec = np.zeros((1100, K.SG_NREC))
    s = sim.advance(1.0, 0.0, 0.02, record=rec, record_dt_s=2e-5)[0]
    return rec[: int(s[K.S_REC])], z


@pytest.mark.parametrize("deg, within", [(2.0, True), (8.0, False)])
def test_linearised_kinematics_against_the_exact_rotation(deg, within):
    """Drop tests (pitched robot landing on its feet, 20 ms, several impacts): the pitch and
    CoM trajectories of the linearised model stay within 1 % of the exact-R(theta)
    reference at 2 deg and leave it at 8 deg (the bound, ~4 deg, docs/model_sagittal.md)."""
    lin, z0 = _drop("rk4", deg)
    ex, _ = _drop("rk4_exact", deg)
    m = min(len(lin), len(ex))
    th_err = np.max(np.abs(lin[:m, K.SR_TH] - ex[:m, K.SR_TH])) / np.max(np.abs(ex[:m, K.SR_TH]))
    z_err = np.max(np.abs(lin[:m, K.SR_Z] - ex[:m, K.SR_Z])) / (z0 - np.min(ex[:m, K.SR_Z]))
    assert (max(th_err, z_err) < 0.01) == within


# ------------------------------------------------------------------ energy
@pytest.mark.parametrize(
    "name, drive",
    [
        ("hexapod_modules", (2.0, 160.0)),  # stick, slip, flight, multi-contact impacts
        ("hexapod_modules", (216.0, 100.0)),
        ("quadruped_modules", (50.0, 120.0)),
        ("biped_modules", (10.0, 120.0)),  # pitching onto the flanges
    ],
)
def test_energy_balance_closes(name, drive):
    robot = get_robot(name).with_spread(7)
    sim = BatchSimulator([robot], parallel=False, diagnostics=True)
    e0 = sim.mechanical_energy_j()[0]
    s = sim.advance(drive[0], drive[1], 0.3)[0]
    if s[K.S_TUMBLED]:
        pytest.skip("tumbled: the stopped lane's kinetic energy is dropped")
    de = sim.mechanical_energy_j()[0] - e0
    losses = s[K.S_DAMP] + s[K.S_IMPACT_LOSS] + s[K.S_FRICTION_LOSS]
    scale = abs(s[K.S_W_ACT]) + abs(de) + losses
    assert abs(s[K.S_W_ACT] - de - losses) <= 1e-7 * scale
    assert s[K.S_KE_GAIN] == 0 and s[K.S_UNRESOLVED] == 0
    assert s[K.S_IMPACTS] > 0


def test_flanges_carry_the_pitching_biped():
    """The biped module under the CoM pitches onto its flanges (they land and carry load)."""
    robot = get_robot("biped_modules")
    sim = Simulator(robot, log_events=True)
    sim.advance(10.0, 120.0, 0.5)
    log = sim.events()
    flange_touch = (log[:, K.L_KIND] == K.SE_TOUCH) & (log[:, K.L_FOOT_Y] >= robot.n_modules)
    assert np.any(flange_touch)


# ------------------------------------------------------------------ tumbling
def test_high_drive_tumbles_and_stops_the_lane():
    robot = get_robot("hexapod_modules")
    sim = BatchSimulator([robot, robot], parallel=False)
    s = sim.advance([350.0, 2.0], [200.0, 60.0], 1.0)
    assert s[0, K.S_TUMBLED] == 1.0 and 0.0 < s[0, K.S_TUMBLE_T] < 1.0
    assert s[1, K.S_TUMBLED] == 0.0 and s[1, K.S_TUMBLE_T] == -1.0
    assert list(sim.tumbled()) == [True, False]
    assert gaits.gait_name(gaits.classify(s)[0]) == "tumble"
    assert gaits.gait_name(gaits.classify(s)[1]) != "tumble"
    y = sim.com_y_m()[0]
    again = sim.advance([350.0, 2.0], [200.0, 60.0], 0.2)
    assert sim.status[0] == K.OK
    assert again[0, K.S_PROGRESS] == 0.0 and again[0, K.S_ENERGY] == 0.0
    assert again[0, K.S_TUMBLED] == 1.0
    assert sim.com_y_m()[0] == y
    sim.reset([0])
    assert not sim.tumbled()[0]


def test_tumble_angle_is_an_exact_event():
    robot = get_robot("hexapod_modules").replace(tumble_angle_deg=3.0)
    sim = BatchSimulator([robot], parallel=False)
    s = sim.advance(350.0, 200.0, 0.5)[0]
    assert s[K.S_TUMBLED] == 1.0
    assert abs(abs(sim.pitch_rad()[0]) - math.radians(3.0)) < 1e-9


# ------------------------------------------------------------------ gait labels
def test_gait_codes_keep_their_meaning_and_walk_is_appended():
    assert gaits.GAITS[:4] == ("stand", "hop", "run", "irregular")
    assert gaits.GAITS[4:] == ("walk", "tumble")
    row = np.zeros((1, K.NSTAT))
    row[0, K.S_FOOTUP_T] = 0.1  # a foot lifted, never all airborne, some foot always down
    row[0, K.S_UP] = 4
    assert gaits.gait_name(gaits.classify(row)[0]) == "walk"
    row[0, K.S_NOFOOT_T] = 0.01  # all feet off (on a flange, not airborne): not a walk
    assert gaits.gait_name(gaits.classify(row)[0]) == "stand"
    sym = simulate("biped", 216.0, 100.0, 0.5)
    assert sym.window_stats[K.S_FOOTUP_T] == 0.0 and sym.gait in gaits.GAITS[:4]


# ------------------------------------------------------------------ batch behaviour
def test_lanes_are_bit_identical_serial_and_parallel_and_tables_are_shared():
    robot = get_robot("hexapod_modules")
    robots = [robot.with_spread(k % 2) for k in range(4)]
    drive = ([2.0, 50.0, 216.0, 350.0], [160.0, 100.0, 100.0, 100.0], 0.3)
    a = BatchSimulator(robots, parallel=True)
    b = BatchSimulator(robots, parallel=False)
    sa = a.advance(*drive).copy()
    sb = b.advance(*drive).copy()
    assert np.array_equal(sa, sb)
    assert np.array_equal(a.x, b.x)
    one = BatchSimulator([robots[2]], parallel=False)
    assert np.array_equal(one.advance(216.0, 100.0, 0.3)[0], sa[2])
    assert len(a._tables.pairs) == 2  # two distinct realisations


def test_mixed_batches_are_refused():
    with pytest.raises(ValueError, match="either symmetric Robot lanes or SagittalRobot"):
        BatchSimulator(["biped", "hexapod_modules"])


def test_public_accessors():
    sim = BatchSimulator(["hexapod_modules"], parallel=False)
    feet = sim.foot_positions_m()
    assert feet.shape == (1, 3, 2)
    assert np.allclose(feet[0, :, 1], 0.0, atol=1e-9)
    assert np.allclose(feet[0, :, 0], [-7e-3, 0.0, 7e-3], atol=1e-5)
    assert sim.surface_under_feet()[0] == get_robot("hexapod_modules").surface
    assert abs(sim.pitch_rad()[0]) < 1e-15 and not sim.tumbled()[0]
    sym = BatchSimulator(["biped"], parallel=False)
    assert sym.foot_positions_m().shape == (1, 1, 2) and not sym.tumbled()[0]


def test_sensing_columns_exact_against_rk4():
    robot = get_robot("hexapod_modules").with_spread(2)
    exact = BatchSimulator([robot], parallel=False, sensing=True)
    rk4 = BatchSimulator([robot], parallel=False, integrator="rk4", rk4_step_s=2e-6, sensing=True)
    s_e = exact.advance(216.0, 100.0, 0.1)[0]
    s_r = rk4.advance(216.0, 100.0, 0.1)[0]
    for base in (K.S_SENSE_RMS, K.S_SENSE_AMP):
        e = s_e[base : base + 3]
        r = s_r[base : base + 3]
        assert np.all(e > 0.0)
        assert np.max(np.abs(e - r) / e) < 2e-3
    assert np.all(s_e[K.S_MOD_IMPACTS : K.S_MOD_IMPACTS + 3] > 0)


# ------------------------------------------------------------------ bad parameters
def test_bad_parameters_are_refused_with_the_allowed_values():
    mode = biped().modes[0]
    with pytest.raises(ValueError, match="depth_m"):
        SagittalRobot("x", 1e-3, (LegModule(0.0, 1e-3, (mode,)), LegModule(1e-3, 2e-3, (mode,))))
    with pytest.raises(ValueError, match="not above the feet"):
        SagittalRobot(
            "x", 1e-3, (LegModule(0.0, 1e-3, (mode,)),), points=(ContactPoint((1e-3, -2e-3)),)
        )
    with pytest.raises(ValueError, match="at most"):
        SagittalRobot("x", 1e-3, tuple(LegModule(0.0, 1e-3, (mode,)) for _ in range(5)))
    with pytest.raises(ValueError, match="role"):
        ContactPoint((0.0, 0.0), role="wheel")
    with pytest.raises(ValueError, match="flat terrain"):
        BatchSimulator(["hexapod_modules"], Terrain((0.01,), (0.0, 1e-4), (0, 0)))
    steep = dataclasses.replace(mode, direction=(1.0, 0.05))
    robot = SagittalRobot(
        "painleve", 1e-3, (LegModule(0.0, 1e-3, (steep,)),), surface=Surface(friction=50.0)
    )
    with pytest.raises(ValueError, match="Painleve"):
        BatchSimulator([robot])


def test_calibrated_biped_is_bounded_by_the_papers_envelopes():
    """biped_modules (BIPED_MODULES_FIT), 1 s window: under the paper's 42.5 mm/s top
    speed at resonance, tumbling when driven hard there, hopping untumbled at the paper's
    drives. The resonant speed is the mean of 16 realisations: the calibration's 4 give
    45.7 mm/s on one machine and under 42.5 on another (the impacts carry last-bit
    differences of the compiled kernel into other outcomes); 16 give 24.1 mm/s with 7 of
    16 tumbling on the first."""
    from milligym.calibration.objective import evaluate_points

    drives = [(216.0, 100.0), (216.0, 200.0), (11.7, 170.0), (2.0, 160.0)]
    table = evaluate_points([get_robot("biped_modules")], drives, range(4), window_s=1.0)
    tumble = table["tumble_fraction"][0]
    resonant = evaluate_points([get_robot("biped_modules")], drives[:1], range(16), window_s=1.0)
    assert 0.015 < resonant["speed_mps"][0, 0] < 0.0425
    assert resonant["tumble_fraction"][0, 0] < 0.5
    assert tumble[1] == 1.0
    assert tumble[2] == 0.0 and tumble[3] == 0.0 and table["jump_m"][0, 3] > 0.8e-3


def test_calibrated_quadruped_runs_under_the_top_speed_and_tumbles_at_the_corner():
    """quadruped_modules (QUADRUPED_MODULES_FIT), measured as its calibration measured it:
    a run under the paper's top-speed envelope, hops at low frequency, tumbling at the
    high-voltage, high-frequency corner and not at the paper's drives."""
    from milligym.calibration.objective import evaluate_points

    drives = [(350.0, 100.0), (400.0, 200.0), (2.0, 200.0)]
    table = evaluate_points([get_robot("quadruped_modules")], drives, range(4), window_s=1.0)
    speed, tumble = table["speed_mps"][0], table["tumble_fraction"][0]
    assert 0.10 < speed[0] < 0.2125 and tumble[0] == 0.0
    assert tumble[1] == 1.0
    assert tumble[2] == 0.0 and table["hop_fraction"][0, 2] == 1.0


def test_calibrated_hexapod_runs_under_the_top_speed_hops_near_1_mm_and_tumbles_at_the_corner():
    """hexapod_modules (HEXAPOD_MODULES_FIT), measured as its calibration measured it:
    151 mm/s at 350 Hz / 100 V (paper 170, envelope 212.5), 0.87 mm hops at 2 Hz / 200 V
    (paper ~1), tumbling at 400 Hz / 200 V and not at the paper's drives."""
    from milligym.calibration.objective import evaluate_points

    drives = [(350.0, 100.0), (400.0, 200.0), (2.0, 200.0)]
    table = evaluate_points([get_robot("hexapod_modules")], drives, range(4), window_s=1.0)
    speed, tumble = table["speed_mps"][0], table["tumble_fraction"][0]
    assert 0.1275 < speed[0] < 0.2125 and tumble[0] == 0.0
    assert tumble[1] == 1.0
    assert tumble[2] == 0.0 and table["hop_fraction"][0, 2] == 1.0
    assert 0.7e-3 < table["jump_m"][0, 2] < 1.3e-3


def test_calibrated_quadruped_walks_at_low_voltage_between_hopping_and_running():
    """quadruped_modules at 117 Hz / 10 V (benchmarks/walk_search.py's grid, realisations
    1 and 2, 0.5 s transient, 1 s window): feet leave the ground, some foot is always on
    it, never airborne - the paper's walk (Fig. 13a, "1-2 legs on ground at all times"),
    if a weak one: a foot is up for 65 and 46 ms of the second."""
    robot = get_robot("quadruped_modules")
    f = float(np.geomspace(10.0, 400.0, 16)[10])  # 117.0 Hz
    sim = BatchSimulator([robot.with_spread(1), robot.with_spread(2)], parallel=False)
    sim.advance(f, 10.0, 0.5)
    stats = sim.advance(f, 10.0, 1.0)
    assert [gaits.gait_name(c) for c in gaits.classify(stats)] == ["walk", "walk"]
    assert np.all(stats[:, K.S_FOOTUP_T] > 0.02)


def test_the_first_call_of_the_sagittal_kernels_says_it_is_compiling(monkeypatch):
    import contextlib

    from milligym.physics import sagittal_batch, sagittal_tables

    names = []

    @contextlib.contextmanager
    def noted(name, *args, **kwargs):
        names.append(name)
        yield

    monkeypatch.setattr(sagittal_batch, "first_call_notice", noted)
    monkeypatch.setattr(sagittal_tables, "first_call_notice", noted)
    BatchSimulator([get_robot("biped_modules")], parallel=False).advance(20.0, 100.0, 0.05)
    assert "sag_advance_serial" in names and "sag_fill_slot_events" in names
