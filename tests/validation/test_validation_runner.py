"""The validation's lanes (``milligym.validation.runner``): same numbers as ``simulate``,
measurements from ``physics.metrics``, the transient rule of ``point_duration``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from milligym.physics import get_robot, simulate
from milligym.physics import kernels as K
from milligym.physics.gait import classify
from milligym.physics.metrics import averaging_window, cost_of_transport
from milligym.validation import runner
from milligym.validation.report import Settings
from milligym.validation.runner import Context, point_duration, run_lanes


def test_sweep_lanes_equal_simulate():
    """A BatchSimulator lane of the sweeps is bit-identical to the matching simulate() call."""
    settings = Settings.fast()
    robot = get_robot("table2").with_spread(3)
    freqs = np.array([2.0, 200.0])
    stats, window = run_lanes(
        [robot, robot], freqs, np.array([160.0, 100.0]), settings, "test", progress=False
    )
    for lane, (f_hz, volts) in enumerate(zip(freqs, (160.0, 100.0))):
        ref = simulate(robot, f_hz, volts, point_duration(f_hz, settings))
        assert window[lane] == ref.window_s
        assert stats[lane, K.S_PROGRESS] == ref.window_stats[K.S_PROGRESS]
        assert stats[lane, K.S_COM_MAX] == ref.max_com_height_m


def _old_point_duration(frequency_hz: float, settings: Settings) -> float:
    """validate.py's own transient rule before physics/metrics.py (kept here as the pin)."""
    n_transient = max(2, math.ceil(0.2 * frequency_hz - 1e-9))
    return max(settings.duration_s, (n_transient + settings.min_window_periods) / frequency_hz)


@pytest.mark.parametrize("settings", [Settings.fast(), Settings.full()], ids=["quick", "full"])
def test_point_duration_gives_the_same_windows_as_before(settings):
    grids = [
        np.geomspace(1.0, 1000.0, 3 * settings.sweep_points_per_decade + 1),
        np.arange(1.0, settings.transition_max_hz + 1e-9, settings.transition_step_hz),
        np.geomspace(100.0, 1000.0, settings.band_points),
        np.array([2.0, 5.0, 7.5, 200.0, 350.0]),
    ]
    for f_hz in np.concatenate(grids):
        new = point_duration(float(f_hz), settings)
        old = _old_point_duration(float(f_hz), settings)
        assert new == pytest.approx(old, rel=1e-12)
        assert averaging_window(float(f_hz), new) == averaging_window(float(f_hz), old)


def test_ensemble_measures_as_the_inline_formulas_did(tmp_path):
    """Ensemble speed/jump/power/gait/eta (now physics.metrics) equal validate's old inline
    formulas bit for bit."""
    robot = get_robot("table2")
    ctx = Context(Settings.fast(), tmp_path, progress=False)
    ens = ctx.ensemble(robot, [2.0, 200.0], 120.0, 2, "test")
    s = ens.stats
    np.testing.assert_array_equal(ens.speed_mps, s[..., K.S_PROGRESS] / s[..., K.S_DURATION])
    np.testing.assert_array_equal(ens.jump_m, s[..., K.S_COM_MAX] - s[..., K.S_COM_MIN])
    np.testing.assert_array_equal(ens.com_max_m, s[..., K.S_COM_MAX])
    np.testing.assert_array_equal(ens.power_w, s[..., K.S_ENERGY] / s[..., K.S_DURATION])
    np.testing.assert_array_equal(ens.gait, classify(s.reshape(-1, K.NSTAT)).reshape(2, 3))
    eta = [
        [
            cost_of_transport(robot.mass_kg, robot.gravity_mps2, sp, pw)
            for sp, pw in zip(speeds, powers)
        ]
        for speeds, powers in zip(ens.speed_mps, ens.power_w)
    ]
    np.testing.assert_array_equal(ens.eta, np.array(eta))
    assert ctx.ensemble(robot, [2.0, 200.0], 120.0, 2, "cached") is ens


def test_progress_bar_does_not_change_the_numbers(monkeypatch, capsys):
    settings = Settings.fast()
    robot = get_robot("table2")
    lanes = [robot, robot.with_spread(0)]
    f, v = np.array([2.0, 30.0]), np.array([160.0, 160.0])
    quiet = run_lanes(lanes, f, v, settings, "quiet", progress=False)
    monkeypatch.setattr(runner, "PROGRESS_MIN_LANES", 1)
    shown = run_lanes(lanes, f, v, settings, "shown", progress=True)
    np.testing.assert_array_equal(quiet[0], shown[0])
    np.testing.assert_array_equal(quiet[1], shown[1])
    assert "shown" in capsys.readouterr().err
