"""Running the validation's simulations: lanes, ensembles of realisations, kernel health.

Every point is a lane of :func:`milligym.physics.sweep.run_lanes` (the same kernel as
:func:`~milligym.physics.simulate`; a lane is bit-identical to a ``simulate`` call with the
same robot, drive and duration), advanced through the transient and then the averaging
window of :func:`milligym.physics.metrics.averaging_window`. Window measurements come from
:func:`milligym.physics.metrics.window_metrics`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from milligym._progress import counter_bar
from milligym.backends import Backend, LocalBackend
from milligym.physics import Robot
from milligym.physics import kernels as K
from milligym.physics.metrics import (
    WindowMetrics,
    averaging_window,
    transient_s,
    window_metrics,
)
from milligym.physics.sweep import run_lanes as sweep_lanes
from milligym.validation.report import Settings

#: sweeps with fewer lanes than this run without a progress bar
PROGRESS_MIN_LANES = 200
#: lanes per chunk of the validation's sweeps
CHUNK_LANES = 768


def point_duration(frequency_hz: float, settings: Settings) -> float:
    """Simulated time (s) of one point at ``frequency_hz`` (Hz): at least
    ``settings.duration_s`` and at least the transient plus ``min_window_periods`` periods."""
    periods = transient_s(frequency_hz) + settings.min_window_periods / frequency_hz
    return max(settings.duration_s, periods)


def realisations(robot: Robot, n_seeds: int) -> list[Robot]:
    """``[nominal] + [robot.with_spread(s) for s in range(n_seeds)]``."""
    return [robot] + [robot.with_spread(seed) for seed in range(n_seeds)]


@dataclass
class Ensemble:
    """Window statistics of points x realisations (realisation 0 is the nominal robot).

    ``stats`` is ``(n_points, n_real, NSTAT)`` (rows of failed lanes are NaN), ``window_s``
    the averaging window of each point (s); ``robot`` (the nominal robot) gives eta its
    mass and gravity.
    """

    frequency_hz: np.ndarray
    voltage_v: np.ndarray
    stats: np.ndarray
    window_s: np.ndarray
    failures: int = 0
    robot: Robot | None = None

    def column(self, index: int) -> np.ndarray:
        """One ``kernels.S_*`` statistic, ``(n_points, n_real)``."""
        return self.stats[:, :, index]

    @cached_property
    def metrics(self) -> WindowMetrics:
        """Window metrics of every (point, realisation), ``(n_points, n_real)`` arrays."""
        return window_metrics(self.stats, self.robot)

    @property
    def speed_mps(self) -> np.ndarray:
        """Mean CoM speed in the window (m/s)."""
        return self.metrics.speed_mps

    @property
    def com_max_m(self) -> np.ndarray:
        """Highest CoM height in the window (m)."""
        return self.metrics.com_max_m

    @property
    def jump_m(self) -> np.ndarray:
        """CoM peak-to-peak height in the window (m)."""
        return self.metrics.jump_m

    @property
    def power_w(self) -> np.ndarray:
        """Charging power of all PZTs (W)."""
        return self.metrics.power_w

    @property
    def eta(self) -> np.ndarray:
        """Cost of transport (paper eq. 21) with the nominal robot's mass and gravity."""
        return self.metrics.eta

    @property
    def gait(self) -> np.ndarray:
        """Gait codes (index ``GAITS``); -1 for a failed lane."""
        return self.metrics.gait

    def seeds(self, values: np.ndarray) -> np.ndarray:
        """The seeded realisations only (drop the nominal column)."""
        return values[:, 1:]


@dataclass
class Integrity:
    """Kernel health counters summed over every lane a validation run simulated.

    ``ke_gain`` (impacts that increased kinetic energy) must stay 0; ``cone_fail`` counts
    no-slip impacts whose sticking impulse would pull, resolved by the limit law of
    docs/model.md Sec. 7.3.1 (kernels.S_KE_GAIN, S_CONE_FAIL); ``max_events_half`` is the largest
    event count inside one half period.
    ``failures`` counts failed lanes per "robot: error" and ``examples`` keeps the first
    full message of each.
    """

    lanes: int = 0
    failed: int = 0
    ke_gain: int = 0
    cone_fail: int = 0
    max_events_half: int = 0
    failures: dict[str, int] = field(default_factory=dict)
    examples: dict[str, str] = field(default_factory=dict)
    impacts_by: dict[str, int] = field(default_factory=dict)
    cone_by: dict[str, int] = field(default_factory=dict)

    def add(self, stats: np.ndarray, names: Sequence[str]) -> None:
        """Add the counters of one advance() call (``names``: robot name of each row)."""
        rows = np.atleast_2d(stats)
        self.ke_gain += int(np.sum(rows[:, K.S_KE_GAIN]))
        self.cone_fail += int(np.sum(rows[:, K.S_CONE_FAIL]))
        self.max_events_half = max(self.max_events_half, int(np.max(rows[:, K.S_MAX_EVENTS_HALF])))
        for name, row in zip(names, rows):
            key = robot_family(name)
            self.impacts_by[key] = self.impacts_by.get(key, 0) + int(row[K.S_IMPACTS])
            self.cone_by[key] = self.cone_by.get(key, 0) + int(row[K.S_CONE_FAIL])

    def fail(self, robot: str, where: str, error: Exception | str) -> None:
        """Count one failed lane of ``robot`` (``where``: the drive, for the example)."""
        self.failed += 1
        text = str(error)
        kind = text.split("): ", 1)[-1].split("; state", 1)[0]
        key = f"{robot_family(robot)}: {kind}"
        self.failures[key] = self.failures.get(key, 0) + 1
        self.examples.setdefault(key, f"{where}: {text}")


def robot_family(name: str) -> str:
    """Group label of a robot name in the kernel-health tables."""
    if name.startswith("fig6-7 "):
        return name.rsplit(" R", 1)[0]
    return name


def family_order(item: tuple[str, int]) -> tuple[str, float]:
    """Sort key for (family, value) items: by name, the Figs. 6-7 groups by angle."""
    key = item[0]
    if key.startswith("fig6-7 phi="):
        return ("~", float(key.split("=", 1)[1]))
    return (key, 0.0)


def run_lanes(
    robots: Sequence[Robot],
    frequency_hz: np.ndarray,
    voltage_v: np.ndarray,
    settings: Settings,
    desc: str,
    progress: bool = True,
    integrity: Integrity | None = None,
    backend: Backend | None = None,
    chunk: int = CHUNK_LANES,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every lane through transient then window; returns (window stats, window_s).

    ``frequency_hz`` (Hz) and ``voltage_v`` (V) hold one drive per lane; each lane runs
    for :func:`point_duration`. The lanes run through
    :func:`milligym.physics.sweep.run_lanes` on ``backend`` (default: this process,
    threaded unless ``settings.parallel`` is off). Lanes that fail get NaN statistics and
    are counted in ``integrity``.
    """
    health = Integrity() if integrity is None else integrity
    n = len(robots)
    f = np.asarray(frequency_hz, dtype=float)
    v = np.asarray(voltage_v, dtype=float)
    transient = np.empty(n)
    window = np.empty(n)
    for lane in range(n):
        transient[lane], window[lane] = averaging_window(
            float(f[lane]), point_duration(float(f[lane]), settings)
        )
    bar = counter_bar(
        n, f"  {desc}", "lane", enabled=progress and n >= PROGRESS_MIN_LANES, plain_every=chunk
    )
    sweep = sweep_lanes(
        robots,
        f,
        v,
        transient,
        window,
        backend=backend if backend is not None else LocalBackend(parallel=settings.parallel),
        chunk=chunk,
        progress=bar,
    )
    bar(0, close=True)
    ok = ~sweep.failed
    names = [robot.name for robot, good in zip(robots, ok) if good]
    if names:
        health.add(sweep.transient_stats[ok], names)
        health.add(sweep.stats[ok], names)
    for lane, message in sweep.errors.items():
        where = f"{f[lane]:g} Hz, {v[lane]:g} V"
        health.fail(robots[lane].name, where, message)
        print(f"    lane failed ({robots[lane].name}, {where}): {message}", flush=True)
    health.lanes += n
    return sweep.stats, window


class Context:
    """Shared state of one validation run: settings, caches, output paths, kernel health."""

    def __init__(
        self,
        settings: Settings,
        out_dir: Path,
        progress: bool = True,
        backend: Backend | None = None,
    ) -> None:
        self.settings = settings
        self.backend = backend
        self.out_dir = out_dir
        self.figure_dir = out_dir / "figures"
        self.progress = progress
        self.integrity = Integrity()
        self._cache: dict[object, Ensemble] = {}

    def lanes(
        self,
        robots: Sequence[Robot],
        frequency_hz: np.ndarray,
        voltage_v: np.ndarray,
        desc: str,
    ) -> tuple[np.ndarray, np.ndarray]:
        """:func:`run_lanes` with this run's settings, progress, kernel health and backend."""
        return run_lanes(
            robots,
            frequency_hz,
            voltage_v,
            self.settings,
            desc,
            self.progress,
            self.integrity,
            self.backend,
        )

    def ensemble(
        self,
        robot: Robot,
        frequency_hz: Sequence[float] | np.ndarray,
        voltage_v: Sequence[float] | np.ndarray | float,
        n_seeds: int,
        desc: str,
    ) -> Ensemble:
        """Nominal + ``n_seeds`` realisations of ``robot`` at every (f [Hz], V [V]) point."""
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        v = np.broadcast_to(np.asarray(voltage_v, dtype=float), f.shape).copy()
        key = (repr(robot), f.tobytes(), v.tobytes(), n_seeds)
        if key in self._cache:
            return self._cache[key]
        reals = realisations(robot, n_seeds)
        n_real = len(reals)
        lanes = [r for _ in range(f.size) for r in reals]
        before = self.integrity.failed
        stats, window = self.lanes(lanes, np.repeat(f, n_real), np.repeat(v, n_real), desc)
        result = Ensemble(
            frequency_hz=f,
            voltage_v=v,
            stats=stats.reshape(f.size, n_real, K.NSTAT),
            window_s=window.reshape(f.size, n_real)[:, 0],
            failures=self.integrity.failed - before,
            robot=robot,
        )
        self._cache[key] = result
        return result

    def point(self, robot: Robot, frequency_hz: float, voltage_v: float, desc: str) -> Ensemble:
        """One drive point (Hz, V) with ``n_seeds`` realisations."""
        return self.ensemble(robot, [frequency_hz], voltage_v, self.settings.n_seeds, desc)

    def figure_path(self, filename: str) -> Path:
        """Path of a figure under ``<out>/figures/`` (the folder is created)."""
        self.figure_dir.mkdir(parents=True, exist_ok=True)
        return self.figure_dir / filename
