"""Fit a robot's free parameters to measured points, bounds and envelopes.

A lab describes its robot by a *family* (a function from named parameters to a
:class:`~milligym.physics.Robot`, :mod:`milligym.physics.families`), the parameters'
bounds, and a dataset (:mod:`.dataset`): measured points, bounds, envelopes over regions
of drives and relations between them. :mod:`.objective` turns a candidate robot into the
dataset's quantities and an objective, :mod:`.fit` searches the parameters (cross-entropy
with common random numbers), :mod:`.report` writes the fit report;
``python -m milligym.calibrate`` runs it all.
"""

from milligym.calibration.dataset import (
    AGGREGATES,
    CELLS,
    KINDS,
    QUANTITIES,
    Dataset,
    Envelope,
    Measurement,
    Relation,
    builtin_dataset,
)
from milligym.calibration.fit import FitResult, fit
from milligym.calibration.objective import envelope_extreme, evaluate_points, objective

__all__ = [
    "AGGREGATES",
    "CELLS",
    "KINDS",
    "QUANTITIES",
    "Dataset",
    "Envelope",
    "FitResult",
    "Measurement",
    "Relation",
    "builtin_dataset",
    "envelope_extreme",
    "evaluate_points",
    "fit",
    "objective",
]
