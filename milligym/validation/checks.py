"""Judging a model number against a paper number.

:func:`number_check` (a paper value with a relative or absolute tolerance) and
:func:`range_check` (a stated range) build one :class:`~milligym.validation.report.Check`
with its verdict and, for a miss, by how much.

Checks that are alike are declared as data: a table of :class:`ValueRow` /
:class:`RangeRow` (id, description, paper value, tolerance, reasons and the function that
measures the model's number from a suite's runs), judged by :func:`judge_rows`. Checks
that are genuinely different (trends, shares, bounds) stay code in their suite.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from milligym.calibration.dataset import fitted_dataset
from milligym.validation.report import REASONS, Check, Measures

#: a suite's runs (whatever its measure functions read)
Runs = TypeVar("Runs")


def format_number(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` significant digits (no exponent); ``"nan"`` if not finite."""
    if not math.isfinite(value):
        return "nan"
    if value == 0.0:
        return "0"
    magnitude = math.floor(math.log10(abs(value)))
    decimals = max(0, digits - 1 - magnitude)
    return f"{value:.{decimals}f}"


def mean_sd(values: np.ndarray) -> tuple[float, float, int]:
    """Mean, sample sd and count of the finite entries."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return math.nan, math.nan, 0
    sd = float(np.std(finite, ddof=1)) if finite.size > 1 else 0.0
    return float(np.mean(finite)), sd, int(finite.size)


def ensemble_text(values: np.ndarray, unit: str, scale: float = 1.0, digits: int = 3) -> str:
    """``"mean ± sd unit (n seeds)"`` of the finite ``values * scale``."""
    mean, sd, n = mean_sd(np.asarray(values) * scale)
    unit_text = f" {unit}" if unit else ""
    return f"{format_number(mean, digits)} ± {format_number(sd, 2)}{unit_text} ({n} seeds)"


def miss_text(model: float, paper: float, unit: str) -> str:
    """'misses by ...' with difference, relative difference and ratio."""
    diff = model - paper
    u = f" {unit}" if unit else ""
    if not paper:
        return f"Misses by {diff:+.3g}{u}."
    return f"Misses by {diff:+.3g}{u} ({diff / paper:+.0%}; model/paper = {model / paper:.3g})."


#: fit-column labels (docs/validation.md)
IN_SAMPLE = "in-sample"
PREDICTION = "prediction"
NOT_FITTED = "—"


def fit_label(check: Check) -> str:
    """:data:`IN_SAMPLE` if the check's robot was calibrated to a dataset that targeted
    what the check measures (a point, an envelope cell or a relation side: agreement there
    is by construction), :data:`PREDICTION` if it was calibrated but not to that, and
    :data:`NOT_FITTED` for a robot nothing was fitted for (``table2``, ``mems``)."""
    dataset = fitted_dataset(check.robot)
    if dataset is None:
        return NOT_FITTED
    m = check.measures
    if m is not None and dataset.fitted_sources(m.quantities, m.frequencies_hz, m.voltages_v):
        return IN_SAMPLE
    return PREDICTION


def known_reasons(reasons: tuple[str, ...]) -> tuple[str, ...]:
    """``reasons`` unchanged; raises ``KeyError`` naming any key not in :data:`REASONS`."""
    unknown = [r for r in reasons if r not in REASONS]
    if unknown:
        raise KeyError(f"unknown reason keys {unknown}; known: {sorted(REASONS)}")
    return tuple(reasons)


def number_check(
    name: str,
    *,
    robot: str,
    paper: float,
    paper_label: str,
    model: float,
    model_label: str,
    unit: str,
    tol_rel: float | None = None,
    tol_abs: float | None = None,
    note: str = "",
    why: str = "",
    reasons: tuple[str, ...] = (),
    measures: Measures | None = None,
) -> Check:
    """PASS if ``|model - paper| <= tolerance`` (relative or absolute, in ``unit``).

    ``why`` (free text) and ``reasons`` (keys of :data:`REASONS`) are only shown on a miss.
    A non-finite model value fails.
    """
    u = f" {unit}" if unit else ""
    if tol_abs is None:
        if tol_rel is None:
            raise ValueError("number_check needs tol_rel or tol_abs")
        tol_abs = abs(paper) * tol_rel
        tol_text = f"±{tol_rel:.0%} (±{tol_abs:.3g}{u})"
    else:
        tol_text = f"±{tol_abs:.3g}{u}"
    passed = bool(math.isfinite(model) and abs(model - paper) <= tol_abs)
    cited = known_reasons(reasons)
    parts = [note] if note else []
    if not passed:
        parts.append(miss_text(model, paper, unit))
        if why:
            parts.append(why)
    return Check(
        name,
        paper_label,
        model_label,
        tol_text,
        passed,
        " ".join(parts),
        robot,
        () if passed else cited,
        measures,
    )


def range_check(
    name: str,
    *,
    robot: str,
    low: float,
    high: float,
    paper_label: str,
    model: float,
    model_label: str,
    unit: str,
    note: str = "",
    why: str = "",
    reasons: tuple[str, ...] = (),
    measures: Measures | None = None,
) -> Check:
    """PASS if ``low <= model <= high`` (in ``unit``); a non-finite model value fails."""
    passed = bool(math.isfinite(model) and low <= model <= high)
    cited = known_reasons(reasons)
    parts = [note] if note else []
    if not passed:
        if not math.isfinite(model):
            parts.append("No model value (no transition found on the grid).")
        else:
            edge = low if model < low else high
            parts.append(
                f"Misses the range by {model - edge:+.3g} {unit} (nearest end {edge:g} {unit})."
            )
        if why:
            parts.append(why)
    tol = f"inside [{low:g}, {high:g}] {unit}"
    return Check(
        name,
        paper_label,
        model_label,
        tol,
        passed,
        " ".join(parts),
        robot,
        () if passed else cited,
        measures,
    )


@dataclass(frozen=True)
class Measured:
    """The model's side of a row.

    Attributes:
        value: the number compared with the paper's, in the row's unit.
        label: the number as shown in the report (with unit, spread, where it was found).
        note: how it was computed (always shown).
        why: free text shown only on a miss.
    """

    value: float
    label: str
    note: str = ""
    why: str = ""


#: measures a row's model number from a suite's runs; ``None``: the row does not apply to
#: this robot (e.g. a voltage above its limit) and is left out
Measure = Callable[[Runs], Measured | None]


@dataclass(frozen=True)
class ValueRow(Generic[Runs]):
    """A paper value with a relative (``tol_rel``) or absolute (``tol_abs``, in ``unit``)
    tolerance; see :func:`number_check`.

    Attributes:
        id: short unique name of the row within its table.
        name: the description shown in the report (with the paper's figure/section).
        paper: the paper's number, in ``unit``.
        paper_label: the paper's number as quoted, with its source (sim/exp).
        unit: unit of ``paper`` and of the measured value (``""``: dimensionless).
        model: how the model's number is measured.
        reasons: keys of :data:`~milligym.validation.report.REASONS` cited on a miss.
        measures: what the row measures (decides whether it is in-sample; ``None``:
            nothing a calibration dataset holds).
    """

    id: str
    name: str
    paper: float
    paper_label: str
    unit: str
    model: Measure[Runs]
    tol_rel: float | None = None
    tol_abs: float | None = None
    reasons: tuple[str, ...] = ()
    measures: Measures | None = None

    def __post_init__(self) -> None:
        if (self.tol_rel is None) == (self.tol_abs is None):
            raise ValueError(f"row {self.id!r} needs exactly one of tol_rel and tol_abs")
        known_reasons(self.reasons)

    def judge(self, measured: Measured, robot: str) -> Check:
        """The check of ``measured`` against this row's paper value."""
        return number_check(
            self.name,
            robot=robot,
            paper=self.paper,
            paper_label=self.paper_label,
            model=measured.value,
            model_label=measured.label,
            unit=self.unit,
            tol_rel=self.tol_rel,
            tol_abs=self.tol_abs,
            note=measured.note,
            why=measured.why,
            reasons=self.reasons,
            measures=self.measures,
        )


@dataclass(frozen=True)
class RangeRow(Generic[Runs]):
    """A range stated by the paper, ``low``-``high`` in ``unit``; see :func:`range_check`.

    The attributes are those of :class:`ValueRow`, with the range in place of the paper
    value and its tolerance.
    """

    id: str
    name: str
    low: float
    high: float
    paper_label: str
    unit: str
    model: Measure[Runs]
    reasons: tuple[str, ...] = ()
    measures: Measures | None = None

    def __post_init__(self) -> None:
        if not self.low <= self.high:
            raise ValueError(f"row {self.id!r}: low = {self.low:g} > high = {self.high:g}")
        known_reasons(self.reasons)

    def judge(self, measured: Measured, robot: str) -> Check:
        """The check of ``measured`` against this row's range."""
        return range_check(
            self.name,
            robot=robot,
            low=self.low,
            high=self.high,
            paper_label=self.paper_label,
            model=measured.value,
            model_label=measured.label,
            unit=self.unit,
            note=measured.note,
            why=measured.why,
            reasons=self.reasons,
            measures=self.measures,
        )


CheckRow = ValueRow[Any] | RangeRow[Any]


def judge_rows(rows: Sequence[CheckRow], runs: Any, robot: str) -> list[Check]:
    """The checks of ``rows`` in table order, each measured from ``runs``.

    Rows whose measure returns ``None`` do not apply to ``robot`` and are left out. Raises
    ``ValueError`` if two rows share an id.
    """
    ids = [row.id for row in rows]
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        raise ValueError(f"check rows with the same id: {repeated}")
    checks = []
    for row in rows:
        measured = row.model(runs)
        if measured is not None:
            checks.append(row.judge(measured, robot))
    return checks
