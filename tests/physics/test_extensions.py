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
