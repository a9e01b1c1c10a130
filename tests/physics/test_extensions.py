"""Model extensions (two leg modes, Coulomb slip, actuator lag) tested like the core."""

import numpy as np
import pytest

from milligym.physics import Simulator, get_robot, simulate
from milligym.physics import kernels as K
from milligym.physics.families import two_mode_biped
from milligym.physics.tables import stance_frequencies_hz


def test_biped_stance_resonances_near_200_and_500_hz():
    f1, f2 = stance_frequencies_hz(get_robot("biped"))
    assert 190 < f1 < 250 and 450 < f2 < 550


@pytest.mark.parametrize("robot", [get_robot("biped"), two_mode_biped(actuator_tau_s=2e-4)])
def test_exact_matches_rk4_with_extensions_in_regular_hopping(robot):
    a = simulate(robot, 5.0, 160.0, 1.5)
    b = simulate(robot, 5.0, 160.0, 1.5, integrator="rk4", rk4_step_s=1 / 923 / 800)
    assert a.gait == "hop"
    for name in ("mean_speed_mps", "jump_height_m", "energy_j"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-4), name
    # the tail of each landing cascade (sub-micrometre bounces near the plastic threshold)
    # is resolved slightly differently by the fixed-step integrator
    assert abs(a.n_impacts - b.n_impacts) <= 0.1 * a.n_impacts


@pytest.mark.parametrize("robot", [get_robot("biped"), two_mode_biped(actuator_tau_s=2e-4)])
@pytest.mark.parametrize(("f", "v"), [(5.0, 160.0), (220.0, 80.0)])
def test_energy_balance_with_friction_work(robot, f, v):
    sim = Simulator(robot, diagnostics=True)
    e0 = sim.mechanical_energy_j()
    s = sim.advance(f, v, 0.6).raw
    e1 = sim.mechanical_energy_j()
    budget = s[K.S_W_ACT] - s[K.S_DAMP] - s[K.S_IMPACT_LOSS] - s[K.S_FRICTION_LOSS]
    assert abs(budget - (e1 - e0)) <= 1e-8 * (abs(s[K.S_W_ACT]) + s[K.S_DAMP])
    assert s[K.S_FRICTION_LOSS] >= 0.0


def test_actuator_lag_lowers_charging_energy_and_keeps_statics():
    ideal = two_mode_biped()
    lagged = two_mode_biped(actuator_tau_s=1e-3)
    # at 400 Hz the capacitor (tau = 1 ms) cannot follow the 1.25 ms half periods
    e_ideal = Simulator(ideal).advance(400.0, 100.0, 0.2).energy_j
    e_lag = Simulator(lagged).advance(400.0, 100.0, 0.2).energy_j
    assert e_lag < 0.9 * e_ideal
    # with a slow drive the lag does not matter for the static stance
    a, b = Simulator(ideal), Simulator(lagged)
    a.advance(0.01, 120.0, 1.0)
    b.advance(0.01, 120.0, 1.0)
    np.testing.assert_allclose(a.state["q_m"], b.state["q_m"], rtol=1e-6, atol=1e-12)


def test_extensions_deterministic():
    a = simulate("biped", 220.0, 80.0, 0.6, seed=2)
    b = simulate("biped", 220.0, 80.0, 0.6, seed=2)
    np.testing.assert_array_equal(a.window_stats, b.window_stats)


def test_extension_bad_input():
    with pytest.raises(ValueError, match="actuator_tau_s must be >= 0 s"):
        two_mode_biped(actuator_tau_s=-1.0)
    with pytest.raises(ValueError, match="friction must be >= 0"):
        two_mode_biped(friction=-0.5)


# --------------------------------------------------------------- calibrated multi-leg robots
@pytest.mark.parametrize(("name", "mass_g", "n_pzt"), [("hexapod", 1.2, 3), ("quadruped", 0.8, 2)])
def test_multi_leg_presets_are_their_shipped_fits(name, mass_g, n_pzt):
    import json
    from pathlib import Path

    from milligym.physics.families import FAMILIES

    robot = get_robot(name)
    assert robot.mass_kg == pytest.approx(mass_g * 1e-3) and robot.n_pzt == n_pzt
    fit = json.loads(
        (
            Path(__file__).resolve().parents[2] / "docs" / "calibration" / f"fit_{name}.json"
        ).read_text()
    )
    family = FAMILIES[name][0]
    refit = family(**fit["parameters"])
    for mine, theirs in zip(robot.modes, refit.modes):
        assert mine.natural_frequency_hz == pytest.approx(theirs.natural_frequency_hz, rel=1e-5)
    f1, f2 = stance_frequencies_hz(robot)[:2]
    # the paper's six-leg robot: ~230 and ~350 Hz (the fit leaves the second one higher)
    assert 230 * 0.75 < f1 < 230 * 1.25 and 350 * 0.75 < f2 < 350 * 1.25


@pytest.mark.parametrize("name", ["hexapod", "quadruped"])
def test_multi_leg_presets_hit_the_papers_numbers(name):
    from milligym.calibrate import evaluate_points

    table = evaluate_points([get_robot(name)], [(2.0, 200.0), (350.0, 100.0)], range(4), 1.0)
    jump_mm = table["jump_m"][0, 0] * 1e3
    speed_mms = table["speed_mps"][0, 1] * 1e3
    assert 0.75 < jump_mm < 1.25, jump_mm  # hops of ~1 mm (Sec. 6.2)
    assert 170 * 0.75 < speed_mms < 170 * 1.25, speed_mms  # 170 mm/s (Table 1, Fig. 12)


def test_hexapod_exact_matches_rk4_in_hopping_and_balances_energy():
    robot = get_robot("hexapod")
    a = simulate(robot, 2.0, 200.0, 1.5)
    b = simulate(robot, 2.0, 200.0, 1.5, integrator="rk4", rk4_step_s=1 / 1400 / 400)
    assert a.gait == "hop"
    for name in ("mean_speed_mps", "jump_height_m", "energy_j"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-3), name
    sim = Simulator(robot, diagnostics=True)
    e0 = sim.mechanical_energy_j()
    s = sim.advance(350.0, 100.0, 0.3).raw
    budget = s[K.S_W_ACT] - s[K.S_DAMP] - s[K.S_IMPACT_LOSS] - s[K.S_FRICTION_LOSS]
    assert abs(budget - (sim.mechanical_energy_j() - e0)) <= 1e-8 * (
        abs(s[K.S_W_ACT]) + s[K.S_DAMP]
    )
