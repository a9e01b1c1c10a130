"""physics.sweep: chunked lanes give the same result for any chunking; failures are isolated."""

import dataclasses

import numpy as np
import pytest

from milligym.backends import LocalBackend
from milligym.physics import kernels as K
from milligym.physics import metrics, sweep
from milligym.physics.batch import BatchSimulator, SimulationError
from milligym.physics.presets import get_robot


def _lanes(n=24):
    base = get_robot("biped")
    robots = [base.with_spread(k % 5) for k in range(n)]
    f = np.geomspace(3.0, 320.0, n)
    v = np.linspace(40.0, 180.0, n)
    transient, window = metrics.window_schedule(f, 0.3)
    return robots, f, v, transient, window


def test_result_does_not_depend_on_chunking_order_or_threads():
    robots, f, v, transient, window = _lanes()
    reference = sweep.run_lanes(robots, f, v, transient, window, chunk=512, shuffle=False)
    assert np.all(np.isfinite(reference.stats[:, K.S_PROGRESS]))
    assert reference.errors == {}
    for chunk, shuffle, parallel in ((5, True, True), (1, False, False), (7, True, False)):
        other = sweep.run_lanes(
            robots,
            f,
            v,
            transient,
            window,
            chunk=chunk,
            shuffle=shuffle,
            backend=LocalBackend(parallel=parallel),
        )
        np.testing.assert_array_equal(other.stats, reference.stats)
        np.testing.assert_array_equal(other.transient_stats, reference.transient_stats)


def test_a_lane_equals_its_own_batch_simulator_run():
    robots, f, v, transient, window = _lanes(6)
    result = sweep.run_lanes(robots, f, v, transient, window, chunk=4)
    sim = BatchSimulator([robots[3]], parallel=False)
    sim.advance(f[3:4], v[3:4], transient[3:4])
    np.testing.assert_array_equal(result.stats[3], sim.advance(f[3:4], v[3:4], window[3:4])[0])


def test_failed_lane_is_nan_with_its_message_and_others_survive(monkeypatch):
    robots, f, v, transient, window = _lanes(10)
    good = sweep.run_lanes(robots, f, v, transient, window, chunk=4, shuffle=False)
    robots[5] = dataclasses.replace(robots[5], name="bad")
    real = sweep.BatchSimulator

    class Failing(real):
        def __init__(self, lanes, *args, **kwargs):
            super().__init__(lanes, *args, **kwargs)
            self._bad = any(r.name == "bad" for r in lanes)

        def advance(self, *args, **kwargs):
            if self._bad:
                raise SimulationError("lane 0 (test): contact paradox", {"lane": 0})
            return super().advance(*args, **kwargs)

    monkeypatch.setattr(sweep, "BatchSimulator", Failing)
    result = sweep.run_lanes(robots, f, v, transient, window, chunk=4, shuffle=False)
    assert list(result.errors) == [5]
    assert result.errors[5].startswith("lane 5 (test): contact paradox")
    assert result.failed.tolist() == [k == 5 for k in range(10)]
    assert np.all(np.isnan(result.stats[5]))
    keep = np.arange(10) != 5
    np.testing.assert_array_equal(result.stats[keep], good.stats[keep])


def test_progress_counts_every_lane():
    robots, f, v, transient, window = _lanes(11)
    seen = []
    sweep.run_lanes(robots, f, v, transient, window, chunk=4, progress=seen.append)
    assert seen == [4, 4, 3]


@pytest.mark.parametrize("chunk", [0, -3, 2.5, True])
def test_bad_chunk_is_refused(chunk):
    robots, f, v, transient, window = _lanes(2)
    with pytest.raises(ValueError, match="chunk must be a positive integer"):
        sweep.run_lanes(robots, f, v, transient, window, chunk=chunk)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"f": 7, "value": -2.0}, r"frequency_hz\[7\] must be in \(0, "),
        ({"v": 3, "value": 500.0}, r"voltage_v\[3\] must be in \[0, 200\] V"),
        ({"window": 9, "value": 0.0}, r"duration_s\[9\] must be in \(0, "),
        ({"transient": 2, "value": np.nan}, r"transient_s\[2\] must be finite"),
    ],
)
def test_bad_lane_is_named_by_its_own_index_before_anything_runs(change, message, monkeypatch):
    robots, f, v, transient, window = _lanes(12)
    arrays = {"f": f, "v": v, "transient": transient, "window": window}
    (key, lane), value = next(iter(change.items())), change["value"]
    arrays[key] = arrays[key].copy()
    arrays[key][lane] = value
    ran = []
    monkeypatch.setattr(sweep, "simulate_chunk", lambda chunk: ran.append(chunk))
    with pytest.raises(ValueError, match=message):
        sweep.run_lanes(
            robots, arrays["f"], arrays["v"], arrays["transient"], arrays["window"], chunk=4
        )
    assert ran == []


def test_arrays_of_the_wrong_length_are_refused():
    robots, f, v, transient, window = _lanes(6)
    with pytest.raises(ValueError, match=r"voltage_v must be a scalar or one value per lane \(6\)"):
        sweep.run_lanes(robots, f, v[:4], transient, window)
