"""Simulator and simulate(): API behaviour, determinism, batch equality, bad input."""

import math

import numpy as np
import pytest

import milligym
from milligym.physics import BatchSimulator, Simulator, get_robot, simulate
from milligym.physics import kernels as K


def test_public_api_example():
    res = milligym.simulate("table2", frequency_hz=2.0, voltage_v=160.0, duration_s=3.0, seed=0)
    assert res.gait == "hop"
    assert 1.1e-3 < res.jump_height_m < 1.5e-3  # the paper's ~1.3 mm (Fig. 9)
    assert res.mean_speed_mps > 0
    assert res.max_foot_height_m > 1e-3
    assert res.energy_j > 0 and res.cost_of_transport > 0
    assert res.transient_s == pytest.approx(1.0) and res.window_s == pytest.approx(2.0)


def test_same_seed_same_result_bit_for_bit():
    a = simulate("table2", 200.0, 100.0, 0.5, seed=3)
    b = simulate("table2", 200.0, 100.0, 0.5, seed=3)
    c = simulate("table2", 200.0, 100.0, 0.5, seed=4)
    np.testing.assert_array_equal(a.window_stats, b.window_stats)
    assert a.mean_speed_mps != c.mean_speed_mps


def test_phase_continuity_across_periods():
    """Advancing in uneven pieces equals one long advance (square wave keeps its phase).

    Regular hopping, so that round-off at the piece boundaries is not amplified (at high
    frequency the motion is chaotic and any perturbation grows e-fold every ~8 ms).
    """
    one = Simulator("table2")
    one.advance(7.0, 120.0, 1.0)
    two = Simulator("table2")
    for piece in (0.13, 0.37, 0.05, 0.45):
        two.advance(7.0, 120.0, piece)
    for key in ("y_m", "z_m", "vy_mps", "vz_mps"):
        assert one.state[key] == pytest.approx(two.state[key], rel=1e-9, abs=1e-12)


def test_batched_lanes_equal_single_robot():
    robots = [get_robot("table2").with_spread(seed) for seed in range(6)]
    freqs = np.array([2.0, 20.0, 200.0, 90.0, 5.0, 400.0])
    volts = np.array([160.0, 120.0, 100.0, 150.0, 60.0, 200.0])
    batch = BatchSimulator(robots, parallel=True)
    serial = BatchSimulator(robots, parallel=False)
    for _ in range(3):
        stats_b = batch.advance(freqs, volts, 0.25).copy()
        stats_s = serial.advance(freqs, volts, 0.25).copy()
    np.testing.assert_array_equal(batch.x, serial.x)
    np.testing.assert_array_equal(stats_b, stats_s)
    for lane in range(len(robots)):
        single = Simulator(robots[lane])
        for _ in range(3):
            row = single.advance(freqs[lane], volts[lane], 0.25).raw
        np.testing.assert_array_equal(single._batch.x[0], batch.x[lane])
        np.testing.assert_array_equal(row, stats_b[lane])


def test_dense_trajectory_and_cycles():
    res = simulate("table2", 5.0, 160.0, 1.0, record=True)
    traj = res.trajectory
    dt = np.diff(traj["t_s"])
    assert np.allclose(dt, dt[0])
    assert traj["z_m"].max() == pytest.approx(res.max_com_height_m, rel=2e-2)
    assert res.cycles.shape[0] == res.n_cycles == 3


def test_transition_between_hop_and_run():
    assert simulate("table2", 10.0, 160.0, 2.0).gait == "hop"
    assert simulate("table2", 25.0, 160.0, 2.0).gait != "hop"
    assert simulate("table2", 2.0, 5.0, 2.0).gait in ("stand", "hop")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"frequency_hz": 0.0}, r"frequency_hz must be in \(0, 100000\] Hz, got 0.0"),
        ({"frequency_hz": -3.0}, r"frequency_hz must be in"),
        ({"frequency_hz": math.nan}, r"frequency_hz must be finite, got nan"),
        ({"voltage_v": 250.0}, r"voltage_v must be in \[0, 200\] V, got 250.0"),
        ({"voltage_v": -1.0}, r"voltage_v must be in \[0, 200\] V"),
        ({"voltage_v": math.inf}, r"voltage_v must be finite"),
        ({"duration_s": 0.0}, r"duration_s must be in \(0, 100000\] s"),
        ({"duration_s": 0.6}, r"duration_s=0.6 s is too short at 2 Hz"),
        ({"robot": "nope"}, r"unknown robot 'nope'"),
        ({"integrator": "euler"}, r"integrator must be one of 'exact', 'rk4'; got 'euler'"),
        ({"seed": -1}, r"seed must be an integer in \[0, inf\], got -1"),
        ({"spread": 0.05}, r"spread=0.05 needs a seed"),
        ({"rk4_step_s": -1.0, "integrator": "rk4"}, r"rk4_step_s must be > 0 s"),
    ],
)
def test_simulate_bad_input(kwargs, match):
    args = {"robot": "table2", "frequency_hz": 2.0, "voltage_v": 160.0, "duration_s": 3.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate(**args)


def test_simulate_wrong_types():
    with pytest.raises(TypeError, match="frequency_hz must be a real number, got '2'"):
        simulate("table2", "2", 160.0, 3.0)
    with pytest.raises(TypeError, match="robot must be a preset name or a Robot"):
        simulate(3, 2.0, 160.0, 3.0)


def test_batch_bad_input_names_lane():
    batch = BatchSimulator(["table2", "table2"])
    with pytest.raises(ValueError, match=r"voltage_v\[1\] must be in \[0, 200\] V"):
        batch.advance([2.0, 2.0], [100.0, 300.0], 0.5)
    with pytest.raises(ValueError, match=r"frequency_hz\[0\] must be in"):
        batch.advance([math.nan, 2.0], [100.0, 100.0], 0.5)


def test_stats_are_finite_over_a_sweep():
    robots = [get_robot("table2")] * 8
    batch = BatchSimulator(robots)
    freqs = np.geomspace(0.5, 2000.0, 8)
    stats = batch.advance(freqs, 200.0, 0.3)
    used = [K.S_PROGRESS, K.S_COM_MAX, K.S_FOOT_MAX, K.S_ENERGY, K.S_AIRBORNE]
    assert np.all(np.isfinite(stats[:, used]))
