"""The one place that turns kernel statistics into measurements (docs/model.md Sec. 10).

Every consumer - :func:`~milligym.physics.simulate`, the gait maps, the calibration, the
validation report, the env's ``info``, :func:`milligym.evaluation.evaluate` and the
benchmarks - measures a constant drive the same way:

* **transient**: the first ``max(2 periods, 0.2 s)`` from rest are discarded
  (:func:`transient_s`);
* **window**: whole forcing periods after it, either the rest of a run of given length
  (:func:`averaging_window`) or a requested length rounded to whole periods, at least one
  (:func:`window_schedule`);
* **window metrics** of a statistics row (:func:`window_metrics`): mean speed, CoM
  peak-to-peak height ("jump"), mean per-cycle foot clearance, charging power, the
  paper's cost of transport eta (eq. 21, each robot's own gravity) and the gait code.

All quantities are SI (s, m, m/s, W); eta is dimensionless.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.robot import Robot

#: the transient discarded before measuring: at least this many forcing periods ...
TRANSIENT_MIN_PERIODS = 2
#: ... and at least this long (s)
TRANSIENT_MIN_S = 0.2


def transient_s(frequency_hz):
    """Length (s) of the discarded transient at ``frequency_hz`` (Hz): whole periods,
    ``max(2 periods, 0.2 s)``. Scalars give a float, arrays an array."""
    f = np.asarray(frequency_hz, dtype=float)
    n = np.maximum(float(TRANSIENT_MIN_PERIODS), np.ceil(TRANSIENT_MIN_S * f - 1e-9))
    out = n / f
    return float(out) if out.ndim == 0 else out


def averaging_window(frequency_hz: float, duration_s: float) -> tuple[float, float]:
    """(transient, window) lengths (s) of a run of ``duration_s`` from rest: the window is
    every whole period after the transient. Raises ``ValueError`` if none fits."""
    transient = transient_s(frequency_hz)
    n_window = math.floor((duration_s - transient) * frequency_hz + 1e-9)
    if n_window < 1:
        raise ValueError(
            f"duration_s={duration_s:g} s is too short at {frequency_hz:g} Hz: the averaging "
            f"window starts after a {transient:g} s transient and needs at least one whole "
            f"period; allowed: duration_s >= {transient + 1.0 / frequency_hz:g} s"
        )
    return transient, n_window / frequency_hz


def window_schedule(frequency_hz, window_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(transient, window) per lane (s): the transient, then ``window_s`` rounded to whole
    periods (at least one) - the gait map's and the calibration's convention."""
    f = np.asarray(frequency_hz, dtype=float)
    window = np.maximum(1.0, np.floor(window_s * f + 1e-9)) / f
    return np.asarray(transient_s(f)), window


def cost_of_transport(mass_kg, gravity, speed_mps, power_w):
    """Paper eq. 21: eta = M g v / (2 n_PZT P), with ``power_w`` = n_PZT P (all PZTs).

    The factor 2 is the paper's; see docs for how the energy convention changes eta.
    Works on scalars and arrays; zero power gives eta = 0.
    """
    power = np.asarray(power_w, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(power > 0.0, mass_kg * gravity * np.asarray(speed_mps) / (2.0 * power), 0.0)
    return float(eta) if eta.ndim == 0 else eta


class WindowMetrics(NamedTuple):
    """Measurements of statistics rows (arrays of the rows' leading shape; SI units)."""

    duration_s: np.ndarray
    speed_mps: np.ndarray  # mean CoM speed
    jump_m: np.ndarray  # CoM peak-to-peak height
    com_max_m: np.ndarray  # highest CoM above the ground under the foot
    clearance_m: np.ndarray  # mean over closed cycles of the cycle's largest foot height
    power_w: np.ndarray  # charging power of all PZTs
    eta: np.ndarray  # paper eq. 21 (0 at zero power)
    gait: np.ndarray  # gait code (index milligym.physics.GAITS); -1 for a NaN row


def _per_row(values, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    return np.broadcast_to(arr.reshape(arr.shape + (1,) * (len(shape) - arr.ndim)), shape)


def window_metrics(
    stats: np.ndarray, robots: Robot | Sequence[Robot] | None = None
) -> WindowMetrics:
    """Window metrics of ``stats`` (``(..., NSTAT)``, one row per lane, NaN rows allowed).

    ``robots``: one robot for every row or one per leading index of ``stats`` (for eta:
    each robot's own mass and gravity); ``None`` leaves eta NaN.
    """
    s = np.asarray(stats, dtype=float)
    shape = s.shape[:-1]
    dur = s[..., K.S_DURATION]
    speed = s[..., K.S_PROGRESS] / dur
    power = s[..., K.S_ENERGY] / dur
    flat = s.reshape(-1, K.NSTAT)
    finite = np.all(np.isfinite(flat), axis=1)
    codes = np.full(flat.shape[0], -1, dtype=np.int64)
    if np.any(finite):
        codes[finite] = gaits.classify(flat[finite])
    if robots is None:
        eta = np.full(shape, np.nan)
    else:
        group = [robots] if hasattr(robots, "mass_kg") else list(robots)
        mass = _per_row([r.mass_kg for r in group] if len(group) > 1 else group[0].mass_kg, shape)
        g = _per_row(
            [r.gravity_mps2 for r in group] if len(group) > 1 else group[0].gravity_mps2, shape
        )
        eta = cost_of_transport(mass, g, speed, power)
    return WindowMetrics(
        duration_s=dur,
        speed_mps=speed,
        jump_m=s[..., K.S_COM_MAX] - s[..., K.S_COM_MIN],
        com_max_m=s[..., K.S_COM_MAX],
        clearance_m=s[..., K.S_CLEAR_SUM] / np.maximum(s[..., K.S_CYCLES], 1.0),
        power_w=power,
        eta=np.asarray(eta),
        gait=codes.reshape(shape),
    )
