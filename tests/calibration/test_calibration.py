"""milligym.calibration: datasets (points, envelopes, relations), the objective, the fit."""

import json

import numpy as np
import pytest

from milligym.calibration import (
    Dataset,
    Envelope,
    Measurement,
    Relation,
    builtin_dataset,
    envelope_extreme,
    evaluate_points,
    fit,
    objective,
)
from milligym.calibration.dataset import grid_axis
from milligym.physics import get_robot
from milligym.physics.families import FAMILIES


def _table(values, hop=None, tumble=None):
    """A one-robot table over len(values) points for 'speed_mps'."""
    v = np.asarray(values, dtype=float)[None, :]
    zeros = np.zeros_like(v)
    table = {q: zeros.copy() for q in ("jump_m", "com_max_m", "clearance_m", "eta")}
    table["speed_mps"] = v
    table["hop_fraction"] = zeros if hop is None else np.asarray(hop, float)[None, :]
    table["tumble_fraction"] = zeros if tumble is None else np.asarray(tumble, float)[None, :]
    for key in list(table):
        table[key + "_sd"] = zeros.copy()
    return table


def _env(**kw):
    base = dict(
        name="top",
        quantity="speed_mps",
        frequencies_hz=(10.0, 100.0),
        voltages_v=(50.0, 100.0),
        value=0.04,
    )
    return Envelope(**{**base, **kw})


def test_an_upper_envelope_counts_only_its_worst_cell_and_ignores_tumbling_cells():
    env = _env()
    data = Dataset("d", [], envelopes=[env])
    idx = {pt: k for k, pt in enumerate(data.points)}
    # cells: (10, 50), (100, 50), (10, 100), (100, 100)
    inside, _ = objective(data, _table([0.01, 0.03, 0.02, 0.039]))
    assert inside[0] == 0.0
    outside, rows = objective(data, _table([0.01, 0.03, 0.02, 0.06]))
    assert outside[0] == pytest.approx(((0.06 - 0.04) / 0.04) ** 2)
    assert "100 Hz/100 V" in rows[0]["what"]
    # the same fast cell, but most realisations tumble there: "unless it tumbles"
    tumbled, _ = objective(data, _table([0.01, 0.03, 0.02, 0.06], tumble=[0, 0, 0, 0.75]))
    assert tumbled[0] == 0.0
    extreme, where = envelope_extreme(env, _table([0.01, 0.03, 0.02, 0.06]), idx)
    assert extreme[0] == 0.06 and where[0] == 3


def test_envelope_cells_select_a_regime_and_feed_relations():
    hop = _env(name="hop", quantity="speed_mps", kind="none", cells="hop")
    run = _env(name="run", quantity="speed_mps", kind="none", cells="non_hop")
    rel = Relation("run twice the fastest hop", ("envelope", "run"), ("envelope", "hop"), 2.0)
    data = Dataset("d", [], relations=[rel], envelopes=[hop, run])
    speeds, hops = [0.012, 0.035, 0.010, 0.030], [1.0, 0.0, 0.8, 0.1]
    j, rows = objective(data, _table(speeds, hop=hops))
    assert j[0] == 0.0 and rows[0]["pred"] == pytest.approx(0.035 / 0.012)
    j, _ = objective(data, _table([0.02, 0.035, 0.010, 0.030], hop=hops))
    assert j[0] == pytest.approx((1 - (0.035 / 0.02) / 2.0) ** 2)


def test_a_failed_cell_inside_an_envelope_is_penalised():
    data = Dataset("d", [], envelopes=[_env()])
    j, _ = objective(data, _table([0.01, np.nan, 0.02, 0.03]))
    assert j[0] == 1e3


def test_dataset_json_round_trip_with_grid_specs(tmp_path):
    path = tmp_path / "d.json"
    path.write_text(
        json.dumps(
            {
                "name": "d",
                "measurements": [
                    {"quantity": "jump_m", "frequency_hz": 2, "voltage_v": 160, "value": 0.0013}
                ],
                "envelopes": [
                    {
                        "name": "top",
                        "quantity": "speed_mps",
                        "frequencies_hz": {"geom": [1, 400, 5]},
                        "voltages_v": {"lin": [40, 200, 3]},
                        "value": 0.0425,
                    }
                ],
                "relations": [
                    {
                        "name": "r",
                        "lhs": ["envelope", "top"],
                        "rhs": ["jump_m", 2, 160],
                        "min_ratio": 1,
                    }
                ],
            }
        )
    )
    data = Dataset.load(path)
    assert len(data.envelopes[0].points) == 15 and len(data.points) == 16
    assert data.envelopes[0].frequencies_hz[-1] == pytest.approx(400.0)
    data.save(tmp_path / "again.json")
    again = Dataset.load(tmp_path / "again.json")
    assert again.envelopes == data.envelopes and again.relations == data.relations


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: _env(kind="sideways"), "kind must be one of"),
        (lambda: _env(cells="walk"), "cells must be one of"),
        (lambda: _env(frequencies_hz=()), "needs frequencies and voltages"),
        (lambda: _env(frequencies_hz=(-1.0,)), "envelope frequency must be > 0"),
        (lambda: Relation("r", ("envelope",), ("speed_mps", 1, 1), 1.0), "is \\[quantity"),
        (
            lambda: Dataset(
                "d", [], relations=[Relation("r", ("envelope", "x"), ("envelope", "x"), 1.0)]
            ),
            "names envelope 'x'",
        ),
        (lambda: grid_axis({"log": [1, 2, 3]}, "frequencies_hz"), "use a list or"),
        (lambda: Measurement("speed", 1.0, 1.0, 0.0), "quantity must be one of"),
    ],
)
def test_bad_dataset_entries_are_refused(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_evaluate_points_reports_every_quantity():
    table = evaluate_points(
        [get_robot("biped")], [(2.0, 160.0), (216.0, 60.0)], seeds=[0, 1], window_s=0.5
    )
    assert table["hop_fraction"][0, 0] == 1.0 and table["hop_fraction"][0, 1] == 0.0
    assert table["jump_m"][0, 0] > 1e-3 > table["jump_m"][0, 1]
    assert np.all(table["tumble_fraction"] == 0.0)  # the symmetric model cannot tumble
    assert table["com_max_m"].shape == (1, 2)


def test_a_tiny_fit_improves_on_its_start():
    family, params, _ = FAMILIES["biped"]
    data = Dataset(
        "tiny",
        [Measurement("speed_mps", 200.0, 100.0, 0.0334, sd=0.0045)],
        envelopes=[_env(frequencies_hz=(150.0, 250.0), voltages_v=(100.0,), value=0.0425)],
    )
    result = fit(
        family, params, data, generations=2, population=6, seeds=[0], window_s=0.3, progress=False
    )
    assert result.history[-1] <= result.history[0]
    assert len(result.breakdown) == 2 and np.isfinite(result.objective)


def test_shipped_datasets_load():
    for name in ("paper_biped", "paper_hexapod", "paper_quadruped"):
        assert builtin_dataset(name).points
