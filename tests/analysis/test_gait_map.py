"""analysis.gait_map: the regime rules that pick the baselines' optimal drives."""

import dataclasses

import numpy as np
import pytest

from milligym.analysis.gait_map import REGULAR_HOP_FRACTION, GaitMap
from milligym.physics import gait as gaits


def _map(hop_fraction, speed_mps, jump_m, eta, gait):
    shape = (1, len(speed_mps))
    arrays = {
        name: np.asarray(values, dtype=float).reshape(shape)
        for name, values in (
            ("hop_fraction", hop_fraction),
            ("speed_mps", speed_mps),
            ("jump_m", jump_m),
            ("eta", eta),
        )
    }
    zeros = np.zeros(shape)
    result = GaitMap(
        robot="test",
        frequencies_hz=np.array([5.0, 14.0, 200.0, 220.0]),
        voltages_v=np.array([160.0]),
        seeds=[0, 1, 2, 3],
        speed_sd_mps=zeros,
        clearance_m=zeros,
        clearance_p95_m=zeros,
        power_w=zeros,
        gait=np.asarray(gait, dtype=np.int64).reshape(shape),
        **arrays,
    )
    result.find_local_maxima()
    return result


def test_a_cell_where_half_the_seeds_hop_is_not_a_regular_hop():
    """14 Hz: 2 of 4 realisations hop (dominant 'hop' by a tie) at 20 mm/s. Counted as a
    hop it would raise the running threshold to 40 mm/s and exclude the 34 mm/s run."""
    hop, irregular = gaits.HOP, gaits.IRREGULAR
    result = _map(
        hop_fraction=[1.0, 0.5, 0.0, 0.0],
        speed_mps=[0.012, 0.020, 0.034, 0.030],
        jump_m=[1.2e-3, 1.3e-3, 0.3e-3, 0.3e-3],
        eta=[0.005, 0.004, 0.006, 0.005],
        gait=[hop, hop, irregular, irregular],
    )
    masks = result.regime_masks()
    assert masks["hopping"].tolist() == [[True, False, False, False]]
    assert masks["running"].tolist() == [[False, False, True, True]]
    assert result.optimal_running.frequency_hz == 200.0
    assert result.optimal_hopping.frequency_hz == 5.0
    assert REGULAR_HOP_FRACTION == 0.75


def test_a_crawling_hop_is_no_optimum_however_cheap():
    """Below the hop resonance every cycle is the same quasi-static hop, so eta is nearly
    flat in frequency: a 5 Hz hop at 2 mm/s may edge out a 14 Hz hop at 12 mm/s on eta.
    A hop slower than half the fastest hop is no hopping candidate (the leg-module biped's
    1.2 Hz / 2 mm/s optimum before the rule); the running regime does not move."""
    hop, irregular = gaits.HOP, gaits.IRREGULAR
    args = dict(
        hop_fraction=[1.0, 1.0, 0.0, 0.0],
        jump_m=[1.2e-3, 1.1e-3, 0.3e-3, 0.3e-3],
        eta=[0.0066, 0.0062, 0.006, 0.005],
        gait=[hop, hop, irregular, irregular],
    )
    result = _map(speed_mps=[0.002, 0.012, 0.034, 0.030], **args)
    assert result.regime_masks()["hopping"].tolist() == [[False, True, False, False]]
    assert result.regime_masks()["running"].tolist() == [[False, False, True, True]]
    assert result.optimal_hopping.frequency_hz == 14.0
    # exactly half the fastest hop's speed still counts, and then wins on eta
    assert _map(speed_mps=[0.006, 0.012, 0.034, 0.030], **args).optimal_hopping.frequency_hz == 5.0


def test_a_failed_lane_leaves_its_cell_out_and_the_regimes_intact(monkeypatch):
    """One failed realisation (NaN) must not turn the map's means or regimes into NaN."""
    from milligym.analysis.gait_map import gait_map
    from milligym.physics import get_robot, sweep
    from milligym.physics.batch import SimulationError

    grid = ([3.0, 8.0, 200.0, 230.0], [60.0, 160.0])
    clean = gait_map("biped", *grid, seeds=4, window_s=0.5, progress=False)
    doomed = get_robot("biped").with_spread(0)
    real = sweep.BatchSimulator

    class FailsAt8Hz(real):
        def __init__(self, lanes, *args, **kwargs):
            super().__init__(lanes, *args, **kwargs)
            self._doomed = [r == doomed for r in lanes]

        def advance(self, frequency_hz, *args, **kwargs):
            f = np.broadcast_to(frequency_hz, (len(self._doomed),))
            if any(d and fk == 8.0 for d, fk in zip(self._doomed, f)):
                raise SimulationError("lane 0 (test): contact paradox", {})
            return super().advance(frequency_hz, *args, **kwargs)

    monkeypatch.setattr(sweep, "BatchSimulator", FailsAt8Hz)
    hurt = gait_map("biped", *grid, seeds=4, window_s=0.5, progress=False)
    assert hurt.failed_lanes == 2  # seed 0 at 8 Hz, at both voltages
    assert hurt.failed_seeds[:, 1].tolist() == [1, 1]
    assert [(x["frequency_hz"], x["seed"]) for x in hurt.failures] == [(8.0, 0), (8.0, 0)]
    assert "contact paradox" in hurt.failures[0]["error"]
    assert hurt.summary()["failures"] == hurt.failures
    assert np.all(np.isfinite(hurt.speed_mps)) and np.all(np.isfinite(hurt.jump_m))
    masks = hurt.regime_masks()
    assert not masks["hopping"][:, 1].any() and not masks["running"][:, 1].any()
    keep = np.ones(4, dtype=bool)
    keep[1] = False
    # the other cells' lanes are untouched, and their regimes are the clean map's with the
    # failed cells left out (the regime thresholds - half the largest hop, twice the
    # fastest hop - are taken over the usable cells, so they may move with the failure)
    np.testing.assert_array_equal(hurt.speed_mps[:, keep], clean.speed_mps[:, keep])
    np.testing.assert_array_equal(hurt.jump_m[:, keep], clean.jump_m[:, keep])
    clean_without = dataclasses.replace(clean, failed_seeds=hurt.failed_seeds)
    for name, mask in clean_without.regime_masks().items():
        np.testing.assert_array_equal(masks[name], mask)
    assert hurt.optimal_hopping is not None and hurt.optimal_hopping.frequency_hz == 3.0


def test_a_sagittal_robot_maps_with_its_tumbling_cells_out_of_the_regimes():
    """hexapod_modules tumbles at the high-voltage, high-frequency corner (the paper's
    Sec. 6.2); such a cell is labelled 'tumble' and is no candidate for an optimum."""
    from milligym.analysis.gait_map import gait_map, main

    result = gait_map(
        "hexapod_modules", [5.0, 400.0], [20.0, 200.0], seeds=2, window_s=1.0, progress=False
    )
    assert result.tumbled_seeds[1, 1] == 2 and result.gait[1, 1] == gaits.TUMBLE
    assert result.tumbled_seeds[0].tolist() == [0, 0]
    masks = result.regime_masks()
    assert not masks["hopping"][1, 1] and not masks["running"][1, 1]
    assert (
        result.optimal_running is None
        or result.optimal_running.voltage_v != 200.0
        or (result.optimal_running.frequency_hz != 400.0)
    )
    with pytest.raises(SystemExit):  # an unknown robot is refused, sagittal ones are listed
        main(["--robot", "hexapod_legs"])
