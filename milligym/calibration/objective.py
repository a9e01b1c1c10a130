"""The calibration objective: ensemble quantities of candidate robots at the dataset's
drives, and how far they are from its points, bounds, envelopes and relations.

    J = sum_k w_k ((pred_k - value_k) / scale_k)^2  (+ the same for violated bounds)

with ``scale_k = max(|value_k|, sd_k)`` (1 for fractions); an envelope adds the same
term for its extreme; a relation adds ``w (1 - ratio / min_ratio)^2`` when violated.
A non-finite term (a failed lane) counts 1000.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from milligym.calibration.dataset import HOP_CELL_FRACTION, QUANTITIES, Dataset, Envelope
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.metrics import window_metrics, window_schedule
from milligym.physics.robot import Robot
from milligym.physics.sweep import run_lanes

FRACTIONS = ("hop_fraction", "tumble_fraction", "walk_fraction")
FAILED_TERM = 1e3


def evaluate_points(
    robots: Sequence[Robot],
    points: Sequence[tuple[float, float]],
    seeds: Sequence[int],
    window_s: float = 1.0,
    backend: Any = None,
) -> dict[str, np.ndarray]:
    """Ensemble quantities for every robot x point: arrays of shape (n_robots, n_points)
    (``<quantity>`` the mean over realisations, ``<quantity>_sd`` the spread).

    Each lane is a seeded realisation; a transient of max(2 periods, 0.2 s) is
    discarded, then ``window_s`` (rounded to whole periods, at least one) is measured.
    A lane whose simulation fails is left out of its point's mean; a point where more
    than half of the realisations fail is NaN (the candidate is then penalised);
    ``failed_fraction`` reports the share per point.
    ``backend``: where the lanes run (:mod:`milligym.backends`; default local).
    """
    lanes: list[Robot] = []
    freq: list[float] = []
    volt: list[float] = []
    for robot in robots:
        realisations = [robot.with_spread(int(s)) for s in seeds]
        for f, v in points:
            for realisation in realisations:
                lanes.append(realisation)
                freq.append(f)
                volt.append(v)
    f_arr = np.array(freq)
    transient, window = window_schedule(f_arr, window_s)
    sweep = run_lanes(lanes, f_arr, np.array(volt), transient, window, backend=backend)
    n_r, n_p, n_s = len(robots), len(points), len(seeds)
    measured = window_metrics(sweep.stats.reshape(n_r, n_p, n_s, K.NSTAT), robots)
    tumble_code = gaits.GAITS.index("tumble")
    walk_code = gaits.GAITS.index("walk")
    bad = sweep.failed.reshape(n_r, n_p, n_s)
    values = {
        "speed_mps": measured.speed_mps,
        "jump_m": measured.jump_m,
        "com_max_m": measured.com_max_m,
        "clearance_m": measured.clearance_m,
        "hop_fraction": (measured.gait == gaits.HOP).astype(float),
        "tumble_fraction": (measured.gait == tumble_code).astype(float),
        "walk_fraction": (measured.gait == walk_code).astype(float),
        "eta": measured.eta,
    }
    # a rare failed lane (SimulationError) leaves its point's mean to the other
    # realisations; a point where most of them fail is NaN (the candidate is penalised)
    failed = bad.mean(axis=2)
    out = {"failed_fraction": failed}
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for name in QUANTITIES:
            per_lane = np.where(bad, np.nan, values[name])
            mean = np.nanmean(per_lane, axis=2)
            out[name] = np.where(failed > 0.5, np.nan, mean)
            out[name + "_sd"] = np.nanstd(per_lane, axis=2)
    return out


def envelope_extreme(
    envelope: Envelope, table: dict[str, np.ndarray], index: dict[tuple[float, float], int]
) -> tuple[np.ndarray, np.ndarray]:
    """(extreme per robot, the point index where it is attained) of ``envelope``; NaN
    when no cell qualifies or a qualifying cell failed."""
    cols = np.array([index[pt] for pt in envelope.points])
    values = table[envelope.quantity][:, cols]
    keep = np.ones_like(values, dtype=bool)
    if envelope.cells == "hop":
        keep &= table["hop_fraction"][:, cols] >= HOP_CELL_FRACTION
    elif envelope.cells == "non_hop":
        keep &= table["hop_fraction"][:, cols] <= 1.0 - HOP_CELL_FRACTION
    if envelope.exclude_tumbled:
        keep &= ~(table["tumble_fraction"][:, cols] > 0.5)
    sign = 1.0 if envelope.aggregate == "max" else -1.0
    masked = np.where(keep, sign * values, -np.inf)
    masked = np.where(keep & ~np.isfinite(values), np.inf, masked)  # a failed cell dominates
    where = np.argmax(masked, axis=1)
    extreme = sign * masked[np.arange(values.shape[0]), where]
    none = ~np.any(keep, axis=1)
    extreme = np.where(none | ~np.isfinite(extreme), np.nan, extreme)
    return extreme, cols[where]


def objective(dataset: Dataset, table: dict[str, np.ndarray]) -> tuple[np.ndarray, list[dict]]:
    """Objective per robot (row of ``table``) and a per-term breakdown of robot 0."""
    points = dataset.points
    index = {pt: k for k, pt in enumerate(points)}
    n_r = next(iter(table.values())).shape[0]
    total = np.zeros(n_r)
    breakdown: list[dict] = []

    def bound_term(pred, value, sd, kind, quantity, weight):
        scale = 1.0 if quantity in FRACTIONS else max(abs(value), sd, 1e-12)
        err = (pred - value) / scale
        if kind == "upper":
            err = np.maximum(err, 0.0)
        elif kind == "lower":
            err = np.minimum(err, 0.0)
        return weight * err**2

    def add(term, row):
        nonlocal total
        total = total + np.where(np.isfinite(term), term, FAILED_TERM)
        breakdown.append({**row, "term": float(term[0])})

    for m in dataset.measurements:
        pred = table[m.quantity][:, index[m.point]]
        add(
            bound_term(pred, m.value, m.sd, m.kind, m.quantity, m.weight),
            {
                "what": f"{m.quantity} @ {m.frequency_hz:g} Hz/{m.voltage_v:g} V",
                "kind": m.kind,
                "value": m.value,
                "pred": float(pred[0]),
                "pred_sd": float(table[m.quantity + "_sd"][0, index[m.point]]),
                "source": m.source,
            },
        )
    extremes = {}
    for env in dataset.envelopes:
        extreme, where = envelope_extreme(env, table, index)
        extremes[env.name] = extreme
        if env.kind == "none":
            continue
        f_hz, v = points[int(where[0])]
        add(
            bound_term(extreme, env.value, 0.0, env.kind, env.quantity, env.weight),
            {
                "what": f"{env.name}: {env.aggregate} {env.quantity} (at {f_hz:.3g} Hz/{v:g} V)",
                "kind": env.kind,
                "value": env.value,
                "pred": float(extreme[0]),
                "pred_sd": 0.0,
                "source": env.source,
            },
        )
    for rel in dataset.relations:

        def side(spec):
            if spec[0] == "envelope":
                return extremes[spec[1]]
            return table[spec[0]][:, index[(float(spec[1]), float(spec[2]))]]

        lhs, rhs = side(rel.lhs), side(rel.rhs)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(rhs > 0, lhs / rhs, np.where(lhs > 0, np.inf, 0.0))
        viol = np.maximum(1.0 - ratio / rel.min_ratio, 0.0)
        add(
            rel.weight * viol**2,
            {
                "what": rel.name,
                "kind": f">= {rel.min_ratio:g}",
                "value": rel.min_ratio,
                "pred": float(ratio[0]),
                "pred_sd": 0.0,
                "source": rel.source,
            },
        )
    return total, breakdown
