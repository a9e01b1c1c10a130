"""Exact event-driven propagation against the fixed-step RK4 reference."""

import numpy as np
import pytest

from milligym.physics import Simulator, simulate

T_N = 1.0 / 923.0


def _run(integrator, frequency_hz, voltage_v, duration_s, step=None):
    sim = Simulator("table2", integrator=integrator, rk4_step_s=step, log_events=True)
    stats = sim.advance(frequency_hz, voltage_v, duration_s)
    return sim.events(), stats


@pytest.mark.parametrize(("frequency_hz", "voltage_v"), [(2.0, 160.0), (5.0, 160.0), (8.0, 120.0)])
def test_regular_hopping_same_event_sequence(frequency_hz, voltage_v):
    events_exact, stats_exact = _run("exact", frequency_hz, voltage_v, 1.0)
    events_rk4, stats_rk4 = _run("rk4", frequency_hz, voltage_v, 1.0, step=T_N / 800)
    assert stats_exact.gait == "hop"
    assert len(events_exact) > 20
    assert events_exact.shape == events_rk4.shape
    np.testing.assert_array_equal(events_exact[:, 1], events_rk4[:, 1])  # kinds
    np.testing.assert_array_equal(events_exact[:, 2], events_rk4[:, 2])  # modes after
    assert np.max(np.abs(events_exact[:, 0] - events_rk4[:, 0])) < 1e-7


@pytest.mark.parametrize(("frequency_hz", "voltage_v"), [(2.0, 160.0), (5.0, 160.0)])
def test_regular_hopping_metrics_agree(frequency_hz, voltage_v):
    exact = simulate("table2", frequency_hz, voltage_v, 2.0)
    rk4 = simulate("table2", frequency_hz, voltage_v, 2.0, integrator="rk4", rk4_step_s=T_N / 800)
    for name in ("mean_speed_mps", "jump_height_m", "max_foot_height_m", "energy_j"):
        a, b = getattr(exact, name), getattr(rk4, name)
        assert abs(a - b) <= 1e-4 * abs(a), (name, a, b)
    assert exact.n_impacts == rk4.n_impacts


def test_rk4_converges_to_exact():
    """Halving the RK4 step shrinks the event-time error (4th order until round-off)."""
    events_exact, _ = _run("exact", 2.0, 160.0, 0.6)
    errors = []
    for k in (100, 200):
        events, _ = _run("rk4", 2.0, 160.0, 0.6, step=T_N / k)
        assert events.shape == events_exact.shape
        errors.append(np.max(np.abs(events[:, 0] - events_exact[:, 0])))
    assert errors[1] < errors[0] or errors[1] < 1e-9
