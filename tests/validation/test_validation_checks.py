"""Judging model numbers (``milligym.validation.checks``) and the suites' check tables."""

from __future__ import annotations

import math

import numpy as np
import pytest

from milligym.physics import get_robot
from milligym.physics import kernels as K
from milligym.validation import checks
from milligym.validation.checks import (
    IN_SAMPLE,
    NOT_FITTED,
    PREDICTION,
    Measured,
    RangeRow,
    ValueRow,
    fit_label,
    judge_rows,
)
from milligym.validation.report import REASONS, TOL_ENERGY, Check, Measures, Settings
from milligym.validation.runner import Ensemble
from milligym.validation.suites import energy, mems, mode_angle, multi_leg, two_leg


def test_check_helpers_report_misses():
    miss = checks.number_check(
        "x",
        robot="r",
        paper=10.0,
        paper_label="10",
        model=5.0,
        model_label="5",
        unit="mm",
        tol_rel=0.1,
        reasons=("two-pi",),
    )
    assert miss.passed is False and "Misses by -5 mm (-50%" in miss.note
    assert miss.reasons == ("two-pi",)
    hit = checks.number_check(
        "x",
        robot="r",
        paper=10.0,
        paper_label="10",
        model=10.5,
        model_label="10.5",
        unit="mm",
        tol_rel=0.1,
        reasons=("two-pi",),
    )
    assert hit.passed is True and hit.reasons == ()
    rng = checks.range_check(
        "y",
        robot="r",
        low=10,
        high=15,
        paper_label="10-15",
        model=16.5,
        model_label="16.5",
        unit="Hz",
    )
    assert rng.passed is False and "+1.5 Hz" in rng.note
    with pytest.raises(KeyError):
        checks.number_check(
            "x",
            robot="r",
            paper=1.0,
            paper_label="1",
            model=2.0,
            model_label="2",
            unit="",
            tol_rel=0.1,
            reasons=("not-a-reason",),
        )


def _value_row(**changes) -> ValueRow:
    fields = {
        "id": "jump",
        "name": "Jump [Fig. 9]",
        "paper": 10.0,
        "paper_label": "10 mm",
        "unit": "mm",
        "model": lambda runs: Measured(runs, f"{runs:g} mm", note="How.", why="Why."),
        "tol_rel": 0.1,
        "reasons": ("two-pi",),
    }
    return ValueRow(**(fields | changes))


def _range_row(**changes) -> RangeRow:
    fields = {
        "id": "transition",
        "name": "Transition [Sec. 5.2]",
        "low": 10.0,
        "high": 15.0,
        "paper_label": "10-15 Hz",
        "unit": "Hz",
        "model": lambda runs: Measured(runs, f"{runs:g} Hz", note="How."),
        "reasons": ("two-pi",),
    }
    return RangeRow(**(fields | changes))


def test_value_row_inside_the_tolerance_passes():
    (check,) = judge_rows([_value_row()], 10.9, "r")
    assert check.verdict == "PASS" and check.robot == "r" and check.name == "Jump [Fig. 9]"
    assert check.paper_value == "10 mm" and check.model_value == "10.9 mm"
    assert check.tolerance == "±10% (±1 mm)"
    assert check.note == "How." and check.reasons == ()


def test_value_row_outside_the_tolerance_fails_with_its_reasons():
    (check,) = judge_rows([_value_row()], 11.5, "r")
    assert check.verdict == "FAIL" and check.reasons == ("two-pi",)
    assert check.note == "How. Misses by +1.5 mm (+15%; model/paper = 1.15). Why."


def test_value_row_absolute_tolerance():
    row = _value_row(tol_rel=None, tol_abs=4.5)
    (inside,) = judge_rows([row], 14.5, "r")
    (outside,) = judge_rows([row], 5.4, "r")
    assert inside.passed and inside.tolerance == "±4.5 mm"
    assert not outside.passed and "Misses by -4.6 mm" in outside.note


def test_nan_model_value_fails_with_a_reason():
    (value,) = judge_rows([_value_row()], math.nan, "r")
    assert value.verdict == "FAIL" and value.reasons == ("two-pi",) and value.note
    (ranged,) = judge_rows([_range_row()], math.nan, "r")
    assert ranged.verdict == "FAIL" and ranged.reasons == ("two-pi",)
    assert "No model value" in ranged.note


def test_range_row_verdicts():
    row = _range_row()
    (inside,) = judge_rows([row], 15.0, "r")
    (below,) = judge_rows([row], 8.0, "r")
    assert inside.passed and inside.tolerance == "inside [10, 15] Hz" and inside.reasons == ()
    assert not below.passed and "Misses the range by -2 Hz (nearest end 10 Hz)." in below.note


def test_rows_that_do_not_apply_are_left_out_in_table_order():
    rows = [
        _value_row(id="a", name="A"),
        _value_row(id="skipped", name="S", model=lambda runs: None),
        _range_row(id="b", name="B"),
    ]
    assert [c.name for c in judge_rows(rows, 12.0, "r")] == ["A", "B"]


def test_bad_rows_are_refused():
    with pytest.raises(ValueError, match="same id"):
        judge_rows([_value_row(), _value_row()], 10.0, "r")
    with pytest.raises(ValueError, match="exactly one of tol_rel and tol_abs"):
        _value_row(tol_abs=1.0)
    with pytest.raises(ValueError, match="exactly one of tol_rel and tol_abs"):
        _value_row(tol_rel=None)
    with pytest.raises(KeyError, match="unknown reason keys"):
        _value_row(reasons=("not-a-reason",))
    with pytest.raises(ValueError, match="low = 15 > high = 10"):
        _range_row(low=15.0, high=10.0)


def _tables():
    return {
        "two_leg quick": two_leg.two_leg_rows(Settings.fast()),
        "two_leg full": two_leg.two_leg_rows(Settings.full()),
        **{f"energy {c}": energy.energy_rows(c) for c in energy.CONVENTIONS},
        "mems": mems.MEMS_ROWS,
        "multi_leg": multi_leg.MULTI_LEG_ROWS,
        "mode_angle": mode_angle.mode_angle_rows([60.0, 86.67, 120.0]),
    }


def test_suite_tables_are_well_formed():
    tables = _tables()
    sizes = {name: len(rows) for name, rows in tables.items()}
    assert sizes == {
        "two_leg quick": 12,
        "two_leg full": 12,
        "energy bipolar": 6,
        "energy literal": 6,
        "mems": 2,
        "multi_leg": 6,
        "mode_angle": 1,
    }
    for name, rows in tables.items():
        ids = [row.id for row in rows]
        assert len(set(ids)) == len(ids), name
        assert len({row.name for row in rows}) == len(rows), name
        for row in rows:
            assert set(row.reasons) <= set(REASONS), (name, row.id)
            assert callable(row.model), (name, row.id)


def _ensemble(robot, energy_j, switches, window_s, duration_s):
    stats = np.zeros((1, 3, K.NSTAT))
    stats[..., K.S_ENERGY] = energy_j
    stats[..., K.S_SWITCHES] = switches
    stats[..., K.S_DURATION] = duration_s
    return Ensemble(
        frequency_hz=np.array([2.0]),
        voltage_v=np.array([20.0]),
        stats=stats,
        window_s=np.array([window_s]),
        robot=robot,
    )


def test_energy_rows_measure_from_the_window_statistics():
    """The energy table on synthetic statistics: per switch, per period and as power."""
    robot = get_robot("table2")
    # 3.2 uJ per switch (the paper's number), 4 switches in a 1 s window
    at_paper = _ensemble(robot, 12.8e-6, 4.0, 1.0, 1.0)
    twice = _ensemble(robot, 25.6e-6, 4.0, 1.0, 1.0)
    for points, verdict in ((at_paper, "PASS"), (twice, "FAIL")):
        runs = energy.EnergyRuns(robot, "bipolar", {drive: points for drive in energy.DRIVES})
        by_id = {
            row.id: row.judge(row.model(runs), "table2")
            for row in energy.energy_rows("bipolar")
            if row.id == "switch-energy"
        }
        check = by_id["switch-energy"]
        assert check.verdict == verdict, check
        assert check.tolerance == f"±{TOL_ENERGY:.0%} (±0.064 uJ)"
    per_jump = energy.energy_per_jump(energy.EnergyRuns(robot, "literal", {(2.0, 160.0): twice}))
    assert per_jump.value == pytest.approx(25.6e-6 / 2.0 * 1e6)


def test_rows_a_calibration_targeted_are_in_sample():
    def row(robot, measures):
        return Check("r", "p", "m", "t", True, robot=robot, measures=measures)

    heights = ("jump_m", "com_max_m")
    # a point of paper_biped.json, and a relation side (eta at 2 Hz / 160 V)
    assert fit_label(row("biped", Measures(heights, (2.0, 2.0), (160.0,)))) == IN_SAMPLE
    assert fit_label(row("biped", Measures(("eta",), (2.0, 2.0), (160.0,)))) == IN_SAMPLE
    # the fit bounded jumps above 300 Hz at 100 V only
    assert fit_label(row("biped", Measures(heights, (300.0, 1000.0), (100.0,)))) == IN_SAMPLE
    assert fit_label(row("biped", Measures(heights, (300.0, 1000.0), (160.0,)))) == PREDICTION
    assert fit_label(row("hexapod", None)) == PREDICTION  # e.g. a standing frequency
    # the paper's own robots: nothing fitted, whatever the row measures
    assert fit_label(row("table2", Measures(heights, (2.0, 2.0), (160.0,)))) == NOT_FITTED
    assert fit_label(row("mems", None)) == NOT_FITTED
