"""Many independent constant-drive lanes, in chunks of the batched kernel, on a backend.

The one lane runner behind the gait maps, the calibration and the validation sweeps: each
lane is a robot driven at a constant (frequency, voltage), advanced through a transient
and then through a measuring window; the window's per-period statistics (``kernels.S_*``)
come back. Lanes are independent and a lane's result does not depend on which chunk it is
in, so the result is the same for any chunk size, order or backend.

A chunk that raises :class:`SimulationError` is re-run lane by lane; a lane that still
fails gets NaN statistics and its error message in :attr:`SweepResult.errors`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator, SimulationError, check_drive
from milligym.physics.robot import Robot

#: lanes per chunk: ~0.1-1 s of kernel work, well above a Ray task's ~1 ms overhead
DEFAULT_CHUNK = 512


@dataclass(frozen=True)
class LaneChunk:
    """One chunk's work (picklable; arrays in SI units, one entry per lane)."""

    robots: tuple[Robot, ...]
    frequency_hz: np.ndarray
    voltage_v: np.ndarray
    transient_s: np.ndarray
    window_s: np.ndarray
    parallel: bool = True


@dataclass(frozen=True)
class ChunkResult:
    """Statistics of the transient and of the window, failed lanes (chunk indices) and the
    chunk's compute time where it ran (s)."""

    transient_stats: np.ndarray
    window_stats: np.ndarray
    errors: dict[int, str]
    seconds: float = 0.0


def simulate_chunk(chunk: LaneChunk) -> ChunkResult:
    """Advance every lane of ``chunk`` (pure: the result depends only on ``chunk``)."""
    started = time.perf_counter()
    n = len(chunk.robots)
    transient = np.full((n, K.NSTAT), np.nan)
    window = np.full((n, K.NSTAT), np.nan)
    errors: dict[int, str] = {}
    try:
        sim = BatchSimulator(list(chunk.robots), parallel=chunk.parallel)
        transient[:] = sim.advance(chunk.frequency_hz, chunk.voltage_v, chunk.transient_s)
        window[:] = sim.advance(chunk.frequency_hz, chunk.voltage_v, chunk.window_s)
    except SimulationError:
        for lane in range(n):
            f, v = chunk.frequency_hz[lane : lane + 1], chunk.voltage_v[lane : lane + 1]
            try:
                sim = BatchSimulator([chunk.robots[lane]], parallel=False)
                transient[lane] = sim.advance(f, v, chunk.transient_s[lane : lane + 1])[0]
                window[lane] = sim.advance(f, v, chunk.window_s[lane : lane + 1])[0]
            except SimulationError as error:
                transient[lane] = np.nan
                window[lane] = np.nan
                errors[lane] = str(error)
    return ChunkResult(transient, window, errors, time.perf_counter() - started)


@dataclass
class SweepResult:
    """Per-lane statistics (NaN rows for failed lanes), the failures' messages and each
    chunk's compute time (s, measured where it ran)."""

    stats: np.ndarray
    transient_stats: np.ndarray
    errors: dict[int, str] = field(default_factory=dict)
    chunk_seconds: list[float] = field(default_factory=list)

    @property
    def failed(self) -> np.ndarray:
        mask = np.zeros(self.stats.shape[0], dtype=bool)
        mask[list(self.errors)] = True
        return mask


def run_lanes(
    robots: Sequence[Robot],
    frequency_hz: Any,
    voltage_v: Any,
    transient_s: Any,
    window_s: Any,
    *,
    backend: Any = None,
    chunk: int = DEFAULT_CHUNK,
    progress: Callable[[int], None] | None = None,
    shuffle: bool = True,
) -> SweepResult:
    """Every lane through ``transient_s`` then ``window_s`` (arrays, one entry per lane).

    ``backend`` is a :mod:`milligym.backends` backend or name (default local). With
    ``shuffle`` the lanes are dealt to chunks in a fixed random order, so that every chunk
    mixes cheap and expensive drives (numba's threads and Ray's workers stay busy); the
    result is returned in lane order either way. ``progress`` is called with the number
    of lanes of each finished chunk.
    """
    from milligym.backends import using_backend

    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    n = len(robots)
    columns = {}
    for name, values in (
        ("frequency_hz", frequency_hz),
        ("voltage_v", voltage_v),
        ("transient_s", transient_s),
        ("window_s", window_s),
    ):
        arr = np.asarray(values, dtype=float)
        if arr.ndim > 1 or (arr.ndim == 1 and arr.size != n):
            raise ValueError(
                f"{name} must be a scalar or one value per lane ({n}), got shape {arr.shape}"
            )
        columns[name] = np.broadcast_to(arr, (n,))
    # every lane checked here, named by its index in the caller's arrays, before any runs
    check_drive(robots, columns["frequency_hz"], columns["voltage_v"], columns["window_s"])
    bad = ~np.isfinite(columns["transient_s"]) | (columns["transient_s"] < 0.0)
    if np.any(bad):
        lane = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"transient_s[{lane}] must be finite and >= 0 s, got {columns['transient_s'][lane]!r}"
        )
    order = np.random.default_rng(12345).permutation(n) if shuffle else np.arange(n)
    pieces = [order[lo : lo + chunk] for lo in range(0, n, chunk)]
    with using_backend(backend) as runner:
        payloads = [
            LaneChunk(
                robots=tuple(robots[i] for i in idx),
                frequency_hz=columns["frequency_hz"][idx].copy(),
                voltage_v=columns["voltage_v"][idx].copy(),
                transient_s=columns["transient_s"][idx].copy(),
                window_s=columns["window_s"][idx].copy(),
                parallel=runner.parallel_chunks,
            )
            for idx in pieces
        ]
        results = runner.map(simulate_chunk, payloads, [len(i) for i in pieces], progress)
    stats = np.full((n, K.NSTAT), np.nan)
    transient = np.full((n, K.NSTAT), np.nan)
    errors: dict[int, str] = {}
    for idx, res in zip(pieces, results):
        stats[idx] = res.window_stats
        transient[idx] = res.transient_stats
        for local, message in res.errors.items():
            lane = int(idx[local])
            # the message names the lane of its one-lane rerun ("lane 0 ..."): renumber
            if message.startswith("lane 0 "):
                message = f"lane {lane} " + message[len("lane 0 ") :]
            errors[lane] = message
    return SweepResult(
        stats=stats,
        transient_stats=transient,
        errors=dict(sorted(errors.items())),
        chunk_seconds=[res.seconds for res in results],
    )
