"""``python -m milligym.validate``: compare the paper's numbers with the model's.

Writes ``<out>/validation.md`` (a table of checks: paper value, model value, tolerance,
PASS/FAIL, and a note saying by how much and why a number is missed), ``<out>/validation.json``
(the same checks, machine-readable) and PNG figures in ``<out>/figures/`` drawn in the manner
of the paper's Figs. 4, 6-7, 9-11 and 15.

Usage::

    python -m milligym.validate [--out docs] [--quick] [--robots table2 mems]

Design: every robot preset has a list of *sections* (functions ``(ctx, robot_name) ->
Section``); a section returns :class:`Check` rows and figures. Sections are registered in
:data:`VALIDATORS` by preset name and run only for presets that exist
(``name in robot_names()``), so rows for future presets are added by registering sections
for them. Every model number comes from the presets as they are; rows of a calibrated
preset that its calibration targeted are marked in-sample (:func:`.checks.fit_label`).

All sweeps go through :class:`~milligym.physics.BatchSimulator` (the same kernel as
:func:`~milligym.physics.simulate`; a lane is bit-identical to a ``simulate`` call with the
same robot, drive and duration). Each point is advanced for the transient of
:func:`~milligym.physics.simulator.averaging_window` and then for its window, as
``simulate`` does. Chaotic (high-frequency) numbers are mean +/- sd over seeded fabrication
realisations (``Robot.with_spread(seed)``: 5 % sd on stiffness and damping), never single
runs.

Layout: :mod:`~milligym.validation.report` (check rows, sections, settings, tolerances,
reasons), :mod:`~milligym.validation.checks` (judging a number; the check-row tables),
:mod:`~milligym.validation.runner` (lanes, ensembles, kernel health), one module per
suite under :mod:`milligym.validation.suites`, :mod:`~milligym.validation.figures`,
:mod:`~milligym.validation.markdown` and the command line in ``__main__``.
"""

from milligym.validation.checks import (
    Measured,
    RangeRow,
    ValueRow,
    judge_rows,
    number_check,
    range_check,
)
from milligym.validation.report import REASONS, Check, Figure, Section, Settings
from milligym.validation.runner import Context, Ensemble, Integrity, point_duration, run_lanes
from milligym.validation.suites import VALIDATORS, default_robots, run_validation

__all__ = [
    "REASONS",
    "VALIDATORS",
    "Check",
    "Context",
    "Ensemble",
    "Figure",
    "Integrity",
    "Measured",
    "RangeRow",
    "Section",
    "Settings",
    "ValueRow",
    "default_robots",
    "judge_rows",
    "number_check",
    "point_duration",
    "range_check",
    "run_lanes",
    "run_validation",
]
