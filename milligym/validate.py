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
for them. Nothing is fitted: every model number comes from the presets as they are.

All sweeps go through :class:`~milligym.physics.BatchSimulator` (the same kernel as
:func:`~milligym.physics.simulate`; a lane is bit-identical to a ``simulate`` call with the
same robot, drive and duration). Each point is advanced for the transient of
:func:`~milligym.physics.simulator.averaging_window` and then for its window, as
``simulate`` does. Chaotic (high-frequency) numbers are mean +/- sd over seeded fabrication
realisations (``Robot.with_spread(seed)``: 5 % sd on stiffness and damping), never single
runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import math
import os
import platform
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from milligym._version import __version__
from milligym.backends import (
    Backend,
    LocalBackend,
    add_backend_arguments,
    backend_from_args,
    using_backend,
)
from milligym.physics import (
    GAITS,
    Robot,
    SimulationError,
    Surface,
    get_robot,
    robot_names,
    simulate,
)
from milligym.physics import kernels as K
from milligym.physics.gait import HOP, IRREGULAR, RUN, STAND, TUMBLE, WALK, classify
from milligym.physics.simulator import averaging_window, cost_of_transport
from milligym.physics.sweep import run_lanes as sweep_lanes
from milligym.physics.tables import stance_frequencies_hz

__all__ = [
    "REASONS",
    "VALIDATORS",
    "Check",
    "Context",
    "Ensemble",
    "Integrity",
    "Section",
    "Settings",
    "build_parser",
    "default_robots",
    "main",
    "run_lanes",
    "run_validation",
]

PROG = "python -m milligym.validate"
MM = 1e3  # m -> mm
UJ = 1e6  # J -> uJ
MW = 1e3  # W -> mW
GAIT_COLOURS = {
    STAND: "0.75",
    HOP: "tab:green",
    RUN: "tab:blue",
    IRREGULAR: "tab:orange",
    WALK: "tab:olive",
    TUMBLE: "0.2",
}

# ------------------------------------------------------------------------ tolerances
# Chosen a priori from the kind of number, never from the model's output:
TOL_SIM_REGULAR = 0.15  # a paper *simulation* value in a regular (hop) regime
TOL_SIM_CHAOTIC = 0.25  # a paper simulation value in a chaotic regime (one paper run)
TOL_EXP = 0.25  # a paper *experimental* value quoted without uncertainty
TOL_ENERGY = 0.02  # an energy/power number: arithmetic from C and V, no mechanics
TOL_ETA = 0.30  # cost of transport: inherits the speed error and the energy reading
TOL_RATIO = 0.25  # a trend ratio read from a paper figure

# ------------------------------------------------------------------------ reasons
#: Why the model misses a paper number (model.md Secs. 10-11). Checks cite them by key;
#: the report lists each cited reason once, numbered in order of first citation.
REASONS: dict[str, str] = {
    "jump-voltage": (
        "The experiment's voltage is not stated (Sec. 5.1: the amplifier reaches 160 V, "
        "tests ran up to 200 V). At 160 V the model reproduces the paper's own 1.3 mm "
        "simulation (Fig. 9); the model's hop height grows with voltage (~2.1 mm at 200 V). "
        "Rocking and the wire tethers are not modelled."
    ),
    "hop-progress": (
        "In the model the forward progress per hop is set by the lift-off direction of the "
        "paper's mode vector e = (sin phi, 1 - sin phi) (e_y/e_z = 0.21 at 10 deg) plus the "
        "stance leg bending; it barely changes with the impact law, the CoR or the "
        "mode-vector normalisation (sensitivity table). The paper's own eta = 0.027 at "
        "2 Hz/160 V under the literal energy reading implies 2.3 mm/s = 1.15 mm per hop, "
        "against 0.78 mm per hop in its 3.9 mm/s at 5 Hz, so the paper's low-frequency "
        "numbers disagree among themselves by ~30 %. The cause of the remaining gap is not "
        "identified; nothing was tuned to close it."
    ),
    "high-frequency": (
        "At 200 Hz the single-mode table2 model is far below its stance resonance "
        "(f_s = 502 Hz, Omega = 0.22), while the paper calls ~200 Hz 'resonant running' "
        "(model.md 11.1: f_n = 923 Hz is kept, the paper's Omega values carry a 2 pi slip). "
        "Higher leg modes are absent (assumption A2). The unstated tangential impact law "
        "matters most: with the paper-consistent no-slip impacts (mu_imp = inf, model.md "
        "11.7) every landing stops the foot; frictionless impacts give ~2.5x the speed "
        "(sensitivity table)."
    ),
    "two-pi": (
        "model.md 11.1: with f_n = 923 Hz the paper's Omega values (hop below Omega ~ 0.1 at "
        "~10-15 Hz) only fit if Omega was computed as 2 pi f / f_n[Hz] (a 2 pi slip: "
        "2 pi x 15 Hz / 923 = 0.10). The true Omega = f / f_n of the model's hop limit is "
        "~0.02. The paper also does not state the voltage of its transition; the model's "
        "hop limit falls with voltage (100/160/200 V values in the notes)."
    ),
    "region3": (
        "model.md 11.1: in this single-mode reading no uniform-bouncing region appears near "
        "resonance; with f_n = 923 Hz the paper's Omega > 0.5 means f > 462 Hz, where the "
        "no-slip model bounces irregularly."
    ),
    "high-jumps": (
        "Above a few hundred Hz the no-slip single-mode model bounces irregularly and "
        "sometimes very high (the paper's region 2 'can give rise to very large jumps'); "
        "the real robot has higher modes, rocking, tethers and rough ground that break up "
        "such resonant bouncing."
    ),
    "energy": (
        "model.md 11.3: eq. 20 says E1 = 1/2 C V^2 per switch ('literal'), but the quoted "
        "3.2 uJ at 20 V and 46 mW at 200 Hz/120 V are 1/2 C (2V)^2 per switch of the +/-V "
        "square wave ('bipolar'); 819 uJ per jump equals 4 bipolar switch energies (a "
        "period has 2), or the bipolar power 2 f 1/2 C (2V)^2 = 819 uW read 'per second'; "
        "the eta values fit the literal reading. No single reading reproduces all of them."
    ),
    "eta": (
        "eta = M g v / (2 n_PZT P) (eq. 21). The bipolar power is 4x the literal one, so "
        "under the bipolar reading eta is 4x smaller at the same speed; the literal reading "
        "fits eta at 2 Hz, while at 200 Hz eta inherits the model's speed deficit (see the "
        "200 Hz speed rows)."
    ),
    "proportional": (
        "The jump grows faster than proportionally with Phi_u/Phi_g: it is driven by the "
        "excess of the actuator force over the weight (Phi_u - 1 relative to Phi_g), not "
        "by the ratio alone."
    ),
    "mems": (
        "Psi_z,max depends only on the non-dimensional groups (Phi_u = 1.1, Phi_g = 0.018, "
        "zeta, alpha, phi, mu): the collective reading (model.md 11.6) gives a smaller jump "
        "than the paper's 28 (the per-leg reading gives ~24). The preset's f_n = 440 Hz was "
        "inferred assuming Psi = 28 <-> 2 mm (z_eq = 71 um), so the jump in mm inherits the "
        "Psi deficit."
    ),
}


# ------------------------------------------------------------------------ data types
@dataclass(frozen=True)
class Check:
    """One row of the validation table.

    Attributes:
        name: what is compared (with the paper's figure/section).
        paper_value: the paper's number, with units and its source (sim/exp).
        model_value: the model's number, with units (mean +/- sd over realisations where
            the motion is chaotic).
        tolerance: the acceptance band, in words.
        passed: ``True``/``False``; ``None`` for an informational (qualitative) row.
        note: how the number was computed; for a miss, by how much and why.
        robot: the preset the row belongs to.
        reasons: keys of :data:`REASONS` that explain a miss.
    """

    name: str
    paper_value: str
    model_value: str
    tolerance: str
    passed: bool | None
    note: str = ""
    robot: str = ""
    reasons: tuple[str, ...] = ()

    @property
    def verdict(self) -> str:
        return "info" if self.passed is None else ("PASS" if self.passed else "FAIL")


@dataclass(frozen=True)
class Figure:
    """A figure written under ``figures/`` with its caption."""

    filename: str
    caption: str


@dataclass
class Section:
    """Output of one section function: a titled group of checks and figures."""

    title: str
    robot: str
    checks: list[Check] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    text: str = ""


@dataclass(frozen=True)
class Settings:
    """Resolution of the sweeps.

    Attributes:
        quick: coarse grids and fewer seeds (a smoke run, < ~60 s).
        n_seeds: fabrication realisations for chaotic numbers (>= 8).
        transition_seeds: realisations for the hop->run 50 % point (model.md 10: 8).
        duration_s: minimum simulated time of every point (s); the window spans at least
            ``min_window_periods`` forcing periods after the transient.
        min_window_periods: whole periods in the averaging window at least.
        sweep_points_per_decade: log-frequency resolution of the Fig. 4 sweeps.
        transition_step_hz: grid step of the hop->run transition search (Hz).
        transition_max_hz: upper end of that grid (Hz), from 1 Hz.
        angle_step_deg: mode-angle step of Figs. 6-7 (deg, 0-40).
        ratios: Phi_u/Phi_g values of Figs. 6-7.
        band_points: frequencies of the running band (100-1000 Hz) in Fig. 7.
        band_seeds: realisations per point in Fig. 7.
        trajectory_seeds: realisations drawn in Fig. 11.
        parallel: run sweeps on numba's threads. Quick mode runs them serially so that a
            cold numba cache compiles one kernel (the one ``simulate`` needs anyway)
            instead of two (~40 s each).
    """

    quick: bool
    n_seeds: int
    transition_seeds: int
    duration_s: float
    min_window_periods: int
    sweep_points_per_decade: int
    transition_step_hz: float
    transition_max_hz: float
    angle_step_deg: float
    ratios: tuple[float, ...]
    band_points: int
    band_seeds: int
    trajectory_seeds: int
    parallel: bool = True

    @classmethod
    def full(cls) -> Settings:
        return cls(
            quick=False,
            n_seeds=16,
            transition_seeds=8,
            duration_s=3.0,
            min_window_periods=4,
            sweep_points_per_decade=40,
            transition_step_hz=0.25,
            transition_max_hz=40.0,
            angle_step_deg=2.0,
            ratios=(60.0, 80.0, 100.0, 120.0),
            band_points=12,
            band_seeds=8,
            trajectory_seeds=8,
        )

    @classmethod
    def fast(cls) -> Settings:
        return cls(
            quick=True,
            n_seeds=8,
            transition_seeds=8,
            duration_s=3.0,
            min_window_periods=4,
            sweep_points_per_decade=8,
            transition_step_hz=0.5,
            transition_max_hz=30.0,
            angle_step_deg=10.0,
            ratios=(60.0, 120.0),
            band_points=4,
            band_seeds=4,
            trajectory_seeds=4,
            parallel=False,
        )


# ------------------------------------------------------------------------ progress
class Progress:
    """Lane-count progress of a sweep: a tqdm bar on a terminal if tqdm is installed,
    else a printed line per chunk. Sweeps below ``min_lanes`` lanes stay silent."""

    def __init__(self, total: int, desc: str, enabled: bool = True, min_lanes: int = 200) -> None:
        self.total, self.desc, self.done = total, desc, 0
        self.enabled = enabled and total >= min_lanes
        self._bar = None
        self._start = time.perf_counter()
        if not self.enabled:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None and sys.stderr.isatty():
            self._bar = tqdm(total=total, desc=f"  {desc}", unit="lane", leave=False)
        else:
            print(f"  {desc}: {total} lanes ...", flush=True)

    def update(self, n: int) -> None:
        self.done += n
        if self._bar is not None:
            self._bar.update(n)
        elif self.enabled and self.done < self.total:
            print(f"    {self.done}/{self.total} lanes", flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        if self.enabled:
            elapsed = time.perf_counter() - self._start
            print(f"  {self.desc}: {self.total} lanes in {elapsed:.1f} s", flush=True)


# ------------------------------------------------------------------------ simulation
def point_duration(frequency_hz: float, settings: Settings) -> float:
    """Simulated time (s) of one point: >= duration_s and >= transient + N periods."""
    n_transient = max(2, math.ceil(0.2 * frequency_hz - 1e-9))
    periods = (n_transient + settings.min_window_periods) / frequency_hz
    return max(settings.duration_s, periods)


def realisations(robot: Robot, n_seeds: int) -> list[Robot]:
    """``[nominal] + [robot.with_spread(s) for s in range(n_seeds)]``."""
    return [robot] + [robot.with_spread(seed) for seed in range(n_seeds)]


@dataclass
class Ensemble:
    """Window statistics of points x realisations (realisation 0 is the nominal robot).

    ``stats`` is ``(n_points, n_real, NSTAT)`` (rows of failed lanes are NaN), ``window_s``
    the averaging window of each point (s).
    """

    frequency_hz: np.ndarray
    voltage_v: np.ndarray
    stats: np.ndarray
    window_s: np.ndarray
    failures: int = 0

    def column(self, index: int) -> np.ndarray:
        return self.stats[:, :, index]

    @property
    def speed_mps(self) -> np.ndarray:
        return self.column(K.S_PROGRESS) / self.column(K.S_DURATION)

    @property
    def com_max_m(self) -> np.ndarray:
        return self.column(K.S_COM_MAX)

    @property
    def jump_m(self) -> np.ndarray:
        """CoM peak-to-peak height in the window (m)."""
        return self.column(K.S_COM_MAX) - self.column(K.S_COM_MIN)

    @property
    def power_w(self) -> np.ndarray:
        return self.column(K.S_ENERGY) / self.column(K.S_DURATION)

    @property
    def gait(self) -> np.ndarray:
        """Gait codes (index ``GAITS``); -1 for a failed lane."""
        flat = self.stats.reshape(-1, K.NSTAT)
        codes = np.full(flat.shape[0], -1, dtype=np.int64)
        ok = np.all(np.isfinite(flat), axis=1)
        if np.any(ok):
            codes[ok] = classify(flat[ok])
        return codes.reshape(self.stats.shape[:2])

    def seeds(self, values: np.ndarray) -> np.ndarray:
        """The seeded realisations only (drop the nominal column)."""
        return values[:, 1:]


@dataclass
class Integrity:
    """Kernel health counters summed over every lane a validation run simulated.

    ``ke_gain`` (impacts that increased kinetic energy) and ``cone_fail`` (no-slip impacts
    whose sticking impulse would pull) should stay 0 (kernels.S_KE_GAIN, S_CONE_FAIL;
    model.md 7); ``max_events_half`` is the largest event count inside one half period.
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


def _family_order(item: tuple[str, int]) -> tuple[str, float]:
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
    chunk: int = 768,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every lane through transient then window; returns (window stats, window_s).

    The lanes run through :func:`milligym.physics.sweep.run_lanes` on ``backend`` (default:
    this process, threaded unless ``settings.parallel`` is off). Lanes that fail get NaN
    statistics and are counted in ``integrity``.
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
    bar = Progress(n, desc, progress)
    sweep = sweep_lanes(
        robots,
        f,
        v,
        transient,
        window,
        backend=backend if backend is not None else LocalBackend(parallel=settings.parallel),
        chunk=chunk,
        progress=bar.update,
    )
    bar.close()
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

    def ensemble(
        self,
        robot: Robot,
        frequency_hz: Sequence[float] | np.ndarray,
        voltage_v: Sequence[float] | np.ndarray | float,
        n_seeds: int,
        desc: str,
    ) -> Ensemble:
        """Nominal + ``n_seeds`` realisations of ``robot`` at every (f, V) point."""
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        v = np.broadcast_to(np.asarray(voltage_v, dtype=float), f.shape).copy()
        key = (repr(robot), f.tobytes(), v.tobytes(), n_seeds)
        if key in self._cache:
            return self._cache[key]
        reals = realisations(robot, n_seeds)
        n_real = len(reals)
        lanes = [r for _ in range(f.size) for r in reals]
        before = self.integrity.failed
        stats, window = run_lanes(
            lanes,
            np.repeat(f, n_real),
            np.repeat(v, n_real),
            self.settings,
            desc,
            self.progress,
            self.integrity,
            self.backend,
        )
        result = Ensemble(
            frequency_hz=f,
            voltage_v=v,
            stats=stats.reshape(f.size, n_real, K.NSTAT),
            window_s=window.reshape(f.size, n_real)[:, 0],
            failures=self.integrity.failed - before,
        )
        self._cache[key] = result
        return result

    def point(self, robot: Robot, frequency_hz: float, voltage_v: float, desc: str) -> Ensemble:
        """One drive point with ``n_seeds`` realisations."""
        return self.ensemble(robot, [frequency_hz], voltage_v, self.settings.n_seeds, desc)

    def figure_path(self, filename: str) -> Path:
        self.figure_dir.mkdir(parents=True, exist_ok=True)
        return self.figure_dir / filename


# ------------------------------------------------------------------------ check helpers
def _fmt(value: float, digits: int = 3) -> str:
    if not math.isfinite(value):
        return "nan"
    if value == 0.0:
        return "0"
    magnitude = math.floor(math.log10(abs(value)))
    decimals = max(0, digits - 1 - magnitude)
    return f"{value:.{decimals}f}"


def finite_mean(values: np.ndarray, axis: int) -> np.ndarray:
    """Mean over ``axis`` of the finite entries; NaN (no warning) where there are none."""
    finite = np.isfinite(values)
    count = np.sum(finite, axis=axis)
    total = np.sum(np.where(finite, values, 0.0), axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def mean_sd(values: np.ndarray) -> tuple[float, float, int]:
    """Mean, sample sd and count of the finite entries."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return math.nan, math.nan, 0
    sd = float(np.std(finite, ddof=1)) if finite.size > 1 else 0.0
    return float(np.mean(finite)), sd, int(finite.size)


def ensemble_text(values: np.ndarray, unit: str, scale: float = 1.0, digits: int = 3) -> str:
    mean, sd, n = mean_sd(np.asarray(values) * scale)
    unit_text = f" {unit}" if unit else ""
    return f"{_fmt(mean, digits)} ± {_fmt(sd, 2)}{unit_text} ({n} seeds)"


def miss_text(model: float, paper: float, unit: str) -> str:
    """'misses by ...' with difference, relative difference and ratio."""
    diff = model - paper
    u = f" {unit}" if unit else ""
    if not paper:
        return f"Misses by {diff:+.3g}{u}."
    return f"Misses by {diff:+.3g}{u} ({diff / paper:+.0%}; model/paper = {model / paper:.3g})."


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
) -> Check:
    """PASS if ``|model - paper| <= tolerance`` (relative or absolute).

    ``why`` (free text) and ``reasons`` (keys of :data:`REASONS`) are only shown on a miss.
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
    cited = _known(reasons)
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
) -> Check:
    """PASS if ``low <= model <= high``."""
    passed = bool(math.isfinite(model) and low <= model <= high)
    cited = _known(reasons)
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
    )


def _known(reasons: tuple[str, ...]) -> tuple[str, ...]:
    unknown = [r for r in reasons if r not in REASONS]
    if unknown:
        raise KeyError(f"unknown reason keys {unknown}; known: {sorted(REASONS)}")
    return tuple(reasons)


def first_true(grid: np.ndarray, mask: np.ndarray) -> float:
    """The first grid value where ``mask`` holds (nan if none)."""
    hits = np.flatnonzero(mask)
    return float(grid[hits[0]]) if hits.size else math.nan


# ------------------------------------------------------------------------ plotting
def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _gait_spans(ax, freqs: np.ndarray, codes: np.ndarray) -> None:
    """Shade each frequency cell by the majority gait over realisations."""
    edges = np.sqrt(freqs[1:] * freqs[:-1])
    lo = np.concatenate([[freqs[0] ** 2 / edges[0]], edges]) if freqs.size > 1 else freqs * 0.9
    hi = np.concatenate([edges, [freqs[-1] ** 2 / edges[-1]]]) if freqs.size > 1 else freqs * 1.1
    for k in range(freqs.size):
        valid = codes[k][codes[k] >= 0]
        if valid.size == 0:
            continue
        major = int(np.bincount(valid, minlength=len(GAITS)).argmax())
        ax.axvspan(lo[k], hi[k], color=GAIT_COLOURS[major], alpha=0.18, lw=0, zorder=0)


def _gait_legend_handles():
    from matplotlib.patches import Patch

    return [Patch(color=GAIT_COLOURS[c], alpha=0.35, label=GAITS[c]) for c in range(len(GAITS))]


# ------------------------------------------------------------------------ two-leg robot
def paper_voltages(robot: Robot, wanted: Sequence[float]) -> list[float]:
    return [v for v in wanted if v <= robot.max_voltage_v]


def fig4_sweep(ctx: Context, name: str, robot: Robot) -> dict[float, Ensemble]:
    """Log-frequency sweeps 1-1000 Hz at 160 V and 100 V (nominal + n_seeds)."""
    s = ctx.settings
    freqs = np.geomspace(1.0, 1000.0, 3 * s.sweep_points_per_decade + 1)
    return {
        v: ctx.ensemble(robot, freqs, v, s.n_seeds, f"{name} Fig. 4 sweep {v:g} V")
        for v in paper_voltages(robot, (160.0, 100.0))
    }


def transition_sweep(ctx: Context, name: str, robot: Robot) -> dict[float, Ensemble]:
    """Linear grids from 1 Hz for the hop->non-hop transition (model.md 10)."""
    s = ctx.settings
    freqs = np.arange(1.0, s.transition_max_hz + 1e-9, s.transition_step_hz)
    return {
        v: ctx.ensemble(robot, freqs, v, s.transition_seeds, f"{name} transition {v:g} V")
        for v in paper_voltages(robot, (160.0, 100.0, 200.0))
    }


def transition_numbers(ens: Ensemble) -> tuple[float, float, float, float]:
    """(nominal lowest non-hop f, 50 % point over seeds, min, max of per-seed lowest)."""
    codes = ens.gait
    f = ens.frequency_hz
    nominal = first_true(f, codes[:, 0] != HOP)
    seeds = codes[:, 1:]
    fraction = np.mean(seeds != HOP, axis=1)
    half = first_true(f, fraction >= 0.5)
    per_seed = [first_true(f, seeds[:, j] != HOP) for j in range(seeds.shape[1])]
    return nominal, half, float(np.nanmin(per_seed)), float(np.nanmax(per_seed))


def robot_summary(robot: Robot) -> str:
    """The preset as simulated: ``Robot.describe()`` plus the derived scales per voltage."""
    mode = robot.modes[0]
    m_s = mode.modal_mass_kg + robot.mass_kg * (mode.direction[0] ** 2 + mode.direction[1] ** 2)
    f_s = math.sqrt(mode.stiffness_npm / m_s) / (2.0 * math.pi)
    volts = [v for v in (20.0, 100.0, 120.0, 160.0, 200.0) if v <= robot.max_voltage_v]
    scales = "; ".join(
        f"{v:g} V: z_eq = {robot.groups(v).z_eq_m * 1e6:.1f} um, Phi_u = "
        f"{robot.groups(v).phi_u:.4g}, Phi_g = {robot.groups(v).phi_g:.4g}"
        for v in volts
        if robot.groups(v).z_eq_m > 0
    )
    return (
        f"Preset as simulated (source: {robot.source or 'n/a'}):\n\n"
        f"```\n{robot.describe()}\n```\n\n"
        f"Stance (pinned-foot) natural frequency f_s = {f_s:.0f} Hz. Scales: {scales}."
    )


def two_leg_checks(ctx: Context, name: str) -> Section:
    """Figs. 4, 9-11 and the Sec. 5.2 numbers of the 2-leg robot."""
    robot = get_robot(name)
    s = ctx.settings
    sec = Section(f"{name}: gaits, jumps and speeds (Secs. 4, 5.2; Figs. 4, 9-11)", name)
    f_n = robot.modes[0].natural_frequency_hz
    sec.text = robot_summary(robot)

    # Fig. 9: jump at 2 Hz, 160 V
    p2 = ctx.point(robot, 2.0, 160.0, f"{name} 2 Hz/160 V")
    jump = p2.jump_m[0]
    sec.checks.append(
        number_check(
            "Jump height (CoM peak-to-peak) at 2 Hz, 160 V [Fig. 9]",
            robot=name,
            paper=1.3,
            paper_label="~1.3 mm (sim ≈ exp)",
            model=float(np.nanmean(p2.seeds(p2.jump_m)) * MM),
            model_label=ensemble_text(p2.seeds(p2.jump_m), "mm", MM),
            unit="mm",
            tol_rel=TOL_SIM_REGULAR,
            note=f"Nominal {jump[0] * MM:.3f} mm; Psi_z,max = "
            f"{p2.com_max_m[0, 0] / robot.groups(160.0).z_eq_m:.1f} (z_eq(160 V) = "
            f"{robot.groups(160.0).z_eq_m * 1e6:.1f} um).",
        )
    )

    # max jump below 10 Hz (Sec. 5.2, experiment)
    trans = transition_sweep(ctx, name, robot)
    for volts, label in ((160.0, "the amplifier limit, Sec. 5.1"), (200.0, "the highest tested")):
        if volts not in trans:
            continue
        ens = trans[volts]
        low = ens.frequency_hz < 10.0
        per_real = np.nanmax(ens.jump_m[low], axis=0)
        nominal_max = float(per_real[0])
        f_at = float(ens.frequency_hz[low][np.nanargmax(ens.jump_m[low][:, 0])])
        sec.checks.append(
            number_check(
                f"Max jump height below 10 Hz at {volts:g} V ({label}) [Sec. 5.2]",
                robot=name,
                paper=2.0,
                paper_label="~2 mm exp ('half its body height'; voltage not stated)",
                model=nominal_max * MM,
                model_label=f"{nominal_max * MM:.3f} mm",
                unit="mm",
                tol_rel=TOL_EXP,
                note=f"Max over the {s.transition_step_hz:g} Hz grid 1-10 Hz, nominal robot "
                f"(at {f_at:g} Hz); over seeds {ensemble_text(per_real[1:], 'mm', MM)}. The "
                "hop height is the same at every hop frequency.",
                reasons=("jump-voltage",),
            )
        )

    # Fig. 10: speed at 5 Hz, 160 V
    p5 = ctx.point(robot, 5.0, 160.0, f"{name} 5 Hz/160 V")
    v5 = float(np.nanmean(p5.seeds(p5.speed_mps))) * MM
    hop_progress = v5 / 5.0
    why5 = f"Model progress {hop_progress:.2f} mm per hop, paper {3.9 / 5:.2f} mm."
    for paper, label, tol in (
        (3.9, "3.9 mm/s sim", TOL_SIM_REGULAR),
        (4.2, "4.2 mm/s exp", TOL_EXP),
    ):
        sec.checks.append(
            number_check(
                f"Mean speed at 5 Hz, 160 V vs paper {label.split()[-1]} [Fig. 10]",
                robot=name,
                paper=paper,
                paper_label=label,
                model=v5,
                model_label=ensemble_text(p5.seeds(p5.speed_mps), "mm/s", MM),
                unit="mm/s",
                tol_rel=tol,
                note=f"Nominal {p5.speed_mps[0, 0] * MM:.2f} mm/s ({GAITS[p5.gait[0, 0]]}).",
                why=why5,
                reasons=("hop-progress",),
            )
        )

    # Fig. 11: speed at 200 Hz, 100 V (chaotic)
    p200 = ctx.point(robot, 200.0, 100.0, f"{name} 200 Hz/100 V")
    sp200 = p200.seeds(p200.speed_mps)
    v200 = float(np.nanmean(sp200)) * MM
    gaits200 = ", ".join(
        f"{GAITS[c]} {np.sum(p200.seeds(p200.gait) == c)}" for c in range(len(GAITS))
    )
    for paper, label, tol_rel, tol_abs in (
        (30.5, "30.5 mm/s sim", TOL_SIM_CHAOTIC, None),
        (33.4, "33.4 ± 4.5 mm/s exp", None, 4.5),
    ):
        sec.checks.append(
            number_check(
                f"Mean speed at 200 Hz, 100 V vs paper {label.split()[-1]} [Fig. 11]",
                robot=name,
                paper=paper,
                paper_label=label,
                model=v200,
                model_label=ensemble_text(sp200, "mm/s", MM),
                unit="mm/s",
                tol_rel=tol_rel,
                tol_abs=tol_abs,
                note=f"Chaotic: mean ± sd over realisations (gaits: {gaits200}).",
                reasons=("high-frequency",),
            )
        )

    # hop -> run transition (model.md 10)
    if 160.0 in trans:
        nominal, half, lo, hi = transition_numbers(trans[160.0])
        t160 = trans[160.0]
        last_hop = first_true(t160.frequency_hz[::-1], t160.gait[::-1, 0] == HOP)
        others = "; ".join(
            f"{v:g} V: nominal {transition_numbers(e)[0]:g} Hz, 50 % point "
            f"{transition_numbers(e)[1]:g} Hz"
            for v, e in trans.items()
            if v != 160.0
        )
        grid = f"{s.transition_step_hz:g} Hz grid"
        common = (
            f"Lowest frequency (1-{s.transition_max_hz:g} Hz, {grid}) whose gait is not "
            f"'hop'. Nominal: hop and non-hop interleave up to {last_hop:g} Hz (the highest "
            f"hop). Per-seed lowest: {lo:g}-{hi:g} Hz. Other voltages: {others}."
        )
        for label_kind, low_hz, high_hz in (("sim", 10.0, 15.0), ("exp", 15.0, 20.0)):
            for what, value in (
                ("nominal", nominal),
                (f"50 % point of {s.transition_seeds} seeds", half),
            ):
                sec.checks.append(
                    range_check(
                        f"Hop->run transition at 160 V, {what} vs paper {label_kind} [Sec. 5.2]",
                        robot=name,
                        low=low_hz,
                        high=high_hz,
                        paper_label=f"{low_hz:g}-{high_hz:g} Hz {label_kind}",
                        model=value,
                        model_label=f"{value:g} Hz",
                        unit="Hz",
                        note=common,
                        reasons=("two-pi",),
                    )
                )
        omega = nominal / f_n
        sec.checks.append(
            number_check(
                "Upper end of the hop region in Omega = f/f_n [Fig. 4 region 1, Sec. 5.2]",
                robot=name,
                paper=0.1,
                paper_label="Omega ≈ 0.1 (hop below ~10 Hz)",
                model=omega,
                model_label=f"{omega:.4f} ({nominal:g} Hz / {f_n:g} Hz)",
                unit="",
                tol_rel=TOL_SIM_REGULAR,
                note=f"2 pi x {nominal:g} Hz / {f_n:g} = {2 * math.pi * nominal / f_n:.3f}.",
                reasons=("two-pi",),
            )
        )

    # Fig. 4 sweeps: region 3 and high-frequency jumps
    sweeps = fig4_sweep(ctx, name, robot)
    sec.figures.append(plot_fig4(ctx, name, robot, sweeps))
    region3 = []
    big = []
    for volts, ens in sweeps.items():
        hi_f = ens.frequency_hz > 0.5 * f_n
        codes = ens.seeds(ens.gait)[hi_f]
        region3.append((volts, np.mean(codes == RUN) if codes.size else math.nan, codes.size))
        few_hundred = ens.frequency_hz >= 300.0
        big.append((volts, np.nanmax(ens.seeds(ens.com_max_m)[few_hundred], axis=0)))
    run_share = np.nanmean([r[1] for r in region3])
    sec.checks.append(
        Check(
            "Gait for Omega > 0.5 [Fig. 4 region 3]",
            "uniform bouncing ('run')",
            f"{run_share:.0%} of points 'run' (rest irregular)",
            "majority 'run'",
            bool(run_share > 0.5),
            "Share of (frequency, seed) points classed 'run' for f > 0.5 f_n = "
            f"{0.5 * f_n:.0f} Hz: "
            + ", ".join(f"{v:g} V {share:.0%} of {n}" for v, share, n in region3)
            + ".",
            name,
            () if run_share > 0.5 else ("region3",),
        )
    )
    for volts, per_seed in big:
        mean, sd, n = mean_sd(per_seed * MM)
        passed = bool(mean <= 1.0 * (1.0 + TOL_EXP))
        sec.checks.append(
            Check(
                f"Largest CoM height at 300-1000 Hz, {volts:g} V [Sec. 5.2]",
                "'small probability of jumping, up to at most 1 mm' (exp, 'similar to sim')",
                f"{_fmt(mean)} ± {_fmt(sd, 2)} mm ({n} seeds)",
                f"≤ 1 mm +{TOL_EXP:.0%}",
                passed,
                "Per seed, the highest window CoM height over the Fig. 4 grid points at "
                ">= 300 Hz." + ("" if passed else f" Misses by {mean - 1.0:+.2g} mm."),
                name,
                () if passed else ("high-jumps",),
            )
        )

    sec.figures.extend(plot_trajectories(ctx, name, robot))
    return sec


def energy_checks(ctx: Context, name: str) -> Section:
    """Sec. 6.1/6.2 and Table 1 energy numbers under both energy conventions."""
    base = get_robot(name)
    sec = Section(f"{name}: energy and cost of transport (Secs. 6.1-6.2, Table 1)", name)
    sec.text = REASONS["energy"]
    for convention in ("bipolar", "literal"):
        robot = base.replace(energy_convention=convention, name=f"{name}[{convention}]")
        tag = f"[{convention}]"
        # 3.2 uJ per switch at 20 V
        p = ctx.point(robot, 2.0, 20.0, f"{name} 2 Hz/20 V {convention}")
        per_switch = p.column(K.S_ENERGY)[0, 0] / p.column(K.S_SWITCHES)[0, 0]
        helper = robot.switch_energy_j(-20.0, 20.0)
        sec.checks.append(
            number_check(
                f"Charging energy per switch, +/-20 V square wave {tag} [Sec. 6.1]",
                robot=name,
                paper=3.2,
                paper_label="3.2 uJ calculated (7 uJ measured)",
                model=per_switch * UJ,
                model_label=f"{per_switch * UJ:.3g} uJ",
                unit="uJ",
                tol_rel=TOL_ENERGY,
                note=f"Window energy / switches of a 2 Hz, 20 V run "
                f"(Robot.switch_energy_j(-20, 20) = {helper * UJ:.3g} uJ).",
                reasons=("energy",),
            )
        )
        # 46 mW at 200 Hz, 120 V
        p = ctx.point(robot, 200.0, 120.0, f"{name} 200 Hz/120 V {convention}")
        power = p.seeds(p.power_w)
        sec.checks.append(
            number_check(
                f"Drive power at 200 Hz, 120 V {tag} [Table 1 'run']",
                robot=name,
                paper=46.0,
                paper_label="46 mW (run)",
                model=float(np.nanmean(power)) * MW,
                model_label=ensemble_text(power, "mW", MW),
                unit="mW",
                tol_rel=TOL_ENERGY,
                note="Window energy / window length; the drive energy does not depend on "
                "the motion (no electromechanical back-coupling), hence sd 0.",
                reasons=("energy",),
            )
        )
        # 819 uJ per jump at 2 Hz, 160 V
        p = ctx.point(robot, 2.0, 160.0, f"{name} 2 Hz/160 V {convention}")
        per_period = p.column(K.S_ENERGY)[0, 0] / (p.window_s[0] * 2.0)
        power2 = p.power_w[0, 0]
        sec.checks.append(
            number_check(
                f"Energy per jump (one forcing period) at 2 Hz, 160 V {tag} [Sec. 6.1]",
                robot=name,
                paper=819.0,
                paper_label="819 uJ per jump (820 uJ/jump, Table 1)",
                model=per_period * UJ,
                model_label=f"{per_period * UJ:.4g} uJ",
                unit="uJ",
                tol_rel=TOL_ENERGY,
                note="Two switches per period (one jump per period).",
                reasons=("energy",),
            )
        )
        sec.checks.append(
            number_check(
                f"'819 uJ' read as power at 2 Hz, 160 V (uW) {tag} [Sec. 6.1]",
                robot=name,
                paper=819.0,
                paper_label="819 (uJ/s = uW)",
                model=power2 * UJ,
                model_label=f"{power2 * UJ:.4g} uW",
                unit="uW",
                tol_rel=TOL_ENERGY,
                note="P = 2 f E1 (eq. 19).",
                reasons=("energy",),
            )
        )
        # eta at 2 Hz / 160 V and 200 Hz / 120 V
        for f_hz, volts, paper in ((2.0, 160.0, 0.027), (200.0, 120.0, 0.004)):
            p = ctx.point(robot, f_hz, volts, f"{name} {f_hz:g} Hz/{volts:g} V {convention}")
            eta = np.array(
                [
                    cost_of_transport(robot.mass_kg, robot.gravity_mps2, sp, pw)
                    for sp, pw in zip(p.speed_mps[0], p.power_w[0])
                ]
            )
            speed = float(np.nanmean(p.seeds(p.speed_mps))) * MM
            needed = (
                paper
                * 2.0
                * float(np.nanmean(p.seeds(p.power_w)))
                / (robot.mass_kg * robot.gravity_mps2)
            )
            why = (
                f"eta = M g v / (2 P) (eq. 21) with the model's mean speed {speed:.3g} mm/s; "
                f"this convention needs {needed * MM:.3g} mm/s to give {paper:g}. "
            )
            if convention == "bipolar":
                why += "The bipolar power is 4x the literal one (model.md 11.3)."
            elif f_hz > 50:
                why += (
                    "The literal reading fits eta at 2 Hz; at 200 Hz eta inherits the "
                    "model's speed deficit (see the 200 Hz speed rows)."
                )
            sec.checks.append(
                number_check(
                    f"Cost of transport eta at {f_hz:g} Hz, {volts:g} V {tag} [Sec. 6.2]",
                    robot=name,
                    paper=paper,
                    paper_label=f"{paper:g}",
                    model=float(np.nanmean(eta[1:])),
                    model_label=ensemble_text(eta[1:], "", digits=2),
                    unit="",
                    tol_rel=TOL_ETA,
                    note=f"M = {robot.mass_kg * 1e3:g} g, n_PZT = {robot.n_pzt}.",
                    why=why,
                    reasons=("eta",),
                )
            )
    return sec


def parametric_study(ctx: Context, name: str) -> Section:
    """Figs. 6-7: jump height and running speed vs mode angle for several Phi_u/Phi_g."""
    base = get_robot(name)
    s = ctx.settings
    g = base.groups()
    mu = g.mass_ratio
    volts = g.voltage_v
    f_n = g.natural_frequency_hz
    sec = Section(f"{name}: non-dimensional trends (Figs. 6-7)", name)
    angles = np.arange(0.0, 40.0 + 1e-9, s.angle_step_deg)
    ratios = sorted(set(s.ratios) | {round(g.phi_u / g.phi_g, 2)})
    band = np.geomspace(100.0, 1000.0, s.band_points)
    sec.text = (
        f"Built with Robot.from_groups at {name}'s other values (zeta = {g.zeta:.3g}, "
        f"alpha = {g.cor:g}, f_n = {f_n:g} Hz, M = {base.mass_kg * 1e3:g} g) with the mass "
        f"ratio held at {name}'s implied mu = {mu:.3g}: the identity Phi_u - 1 = Phi_g / mu "
        "(model.md 9) then fixes Phi_g = 1 / (R - 1/mu) and Phi_u = R Phi_g for a ratio "
        "R = Phi_u/Phi_g (equivalently, R = u0 / (m g) is the drive voltage in disguise). "
        f"Jump: nominal robot at 2 Hz, {volts:g} V. Running speed: for each angle and "
        f"ratio, the ensemble-mean speed ({s.band_seeds} seeds) at {s.band_points} "
        f"frequencies 100-1000 Hz; its maximum over the band is Psi_y (mean), and eq. 18's "
        "Psi_y,max is the largest instantaneous CoM forward speed of the nominal robot at "
        "that frequency (dense samples every <= 0.1 ms)."
    )
    psi_z = np.full((len(ratios), angles.size), np.nan)
    psi_y = np.full_like(psi_z, np.nan)
    psi_y_max = np.full_like(psi_z, np.nan)
    robots: dict[tuple[int, int], Robot] = {}
    for i, ratio in enumerate(ratios):
        phi_g = 1.0 / (ratio - 1.0 / mu)
        for j, angle in enumerate(angles):
            robots[i, j] = Robot.from_groups(
                phi_u=ratio * phi_g,
                phi_g=phi_g,
                zeta=g.zeta,
                mode_angle_deg=float(angle),
                natural_frequency_hz=f_n,
                mass_kg=base.mass_kg,
                at_voltage_v=volts,
                cor=g.cor,
                name=f"fig6-7 phi={angle:g} R{ratio:g}",
                max_voltage_v=base.max_voltage_v,
                capacitance_f=base.capacitance_f,
            )
    keys = list(robots)
    # jump heights: one lane per (ratio, angle), nominal only
    lanes = [robots[k] for k in keys]
    stats, _ = run_lanes(
        lanes,
        np.full(len(lanes), 2.0),
        np.full(len(lanes), volts),
        s,
        "Fig. 6 jumps",
        ctx.progress,
        ctx.integrity,
        ctx.backend,
    )
    for (i, j), row in zip(keys, stats):
        psi_z[i, j] = row[K.S_COM_MAX] / robots[i, j].groups(volts).z_eq_m
    # running speed: (ratio, angle, frequency, seed)
    reals = {k: realisations(robots[k], s.band_seeds)[1:] for k in keys}
    lanes, freqs = [], []
    for k in keys:
        for f_hz in band:
            lanes.extend(reals[k])
            freqs.extend([f_hz] * s.band_seeds)
    stats, _ = run_lanes(
        lanes,
        np.array(freqs),
        np.full(len(lanes), volts),
        s,
        "Fig. 7 speeds",
        ctx.progress,
        ctx.integrity,
        ctx.backend,
    )
    speed = (stats[:, K.S_PROGRESS] / stats[:, K.S_DURATION]).reshape(
        len(keys), band.size, s.band_seeds
    )
    mean_speed = finite_mean(speed, axis=2)
    for n, (i, j) in enumerate(keys):
        grp = robots[i, j].groups(volts)
        scale = grp.z_eq_m * 2.0 * math.pi * f_n
        if not np.any(np.isfinite(mean_speed[n])):
            continue  # every lane of this robot failed (counted in the kernel health)
        best = int(np.nanargmax(mean_speed[n]))
        psi_y[i, j] = mean_speed[n, best] / scale
        if angles[j] == 0.0:
            psi_y_max[i, j] = 0.0  # e_y = 0: no forward force at all
            continue
        try:
            res = simulate(robots[i, j], float(band[best]), volts, s.duration_s, record=True)
        except SimulationError as error:
            ctx.integrity.fail(robots[i, j].name, f"{band[best]:g} Hz (eq. 18)", error)
            continue
        psi_y_max[i, j] = res.max_speed_mps / scale
    sec.figures.append(plot_fig6_7(ctx, name, angles, ratios, psi_z, psi_y, psi_y_max, g))

    # trend checks (qualitative statements of Sec. 4)
    k_tab = ratios.index(round(g.phi_u / g.phi_g, 2))
    j10 = int(np.argmin(np.abs(angles - 10.0)))
    dz = np.diff(psi_z, axis=1)
    decreasing = bool(np.all(dz <= 1e-3 * np.nanmax(psi_z)))
    sec.checks.append(
        Check(
            "Psi_z,max decreases with mode angle [Fig. 6]",
            "'decreases gradually with angle'",
            f"{psi_z[k_tab, 0]:.1f} at 0° -> {psi_z[k_tab, -1]:.1f} at {angles[-1]:g}° "
            f"(R = {ratios[k_tab]:g})",
            "monotone for every R",
            decreasing,
            f"Largest increase between neighbouring angles: {np.nanmax(dz):+.2g}.",
            name,
        )
    )
    r_lo, r_hi = ratios[0], ratios[-1]
    model_ratio = psi_z[-1, j10] / psi_z[0, j10]
    sec.checks.append(
        number_check(
            f"Psi_z,max(R = {r_hi:g}) / Psi_z,max(R = {r_lo:g}) at 10° [Fig. 6]",
            robot=name,
            paper=r_hi / r_lo,
            paper_label=f"'approximately proportional' -> {r_hi / r_lo:g}",
            model=model_ratio,
            model_label=f"{model_ratio:.3g} ({psi_z[-1, j10]:.1f} / {psi_z[0, j10]:.1f})",
            unit="",
            tol_rel=TOL_RATIO,
            note="Nominal robots, 2 Hz.",
            reasons=("proportional",),
        )
    )
    rising = [
        float(np.corrcoef(angles[1:], psi_y[i, 1:])[0, 1]) if angles.size > 2 else math.nan
        for i in range(len(ratios))
    ]
    up = bool(np.all(psi_y[:, -1] > psi_y[:, j10]) and np.all(psi_y[:, j10] > psi_y[:, 0]))
    sec.checks.append(
        Check(
            "Running speed Psi_y increases with mode angle [Fig. 7]",
            "'increases rapidly with mode angle'",
            f"{psi_y[k_tab, j10]:.3f} at 10° -> {psi_y[k_tab, -1]:.3f} at {angles[-1]:g}° "
            f"(R = {ratios[k_tab]:g})",
            "0° < 10° < 40° for every R",
            up,
            "Correlation of Psi_y with angle per R: "
            + ", ".join(f"{r:g}: {c:.2f}" for r, c in zip(ratios, rising))
            + ".",
            name,
        )
    )
    spread_y = np.nanmax(psi_y[:, j10]) / np.nanmin(psi_y[:, j10])
    spread_z = np.nanmax(psi_z[:, j10]) / np.nanmin(psi_z[:, j10])
    sec.checks.append(
        Check(
            "Speed less sensitive to Phi_u/Phi_g than jump height [Figs. 6-7]",
            "'little separation with varying' Phi_u/Phi_g",
            f"max/min over R at 10°: Psi_y {spread_y:.2f}, Psi_z {spread_z:.2f}",
            "Psi_y spread < Psi_z spread",
            bool(spread_y < spread_z),
            "Both non-dimensional (z_eq and omega_n scales).",
            name,
        )
    )
    return sec


def sensitivity_section(ctx: Context, name: str) -> Section:
    """Diagnostic what-ifs that explain the misses; never used by any check."""
    base = get_robot(name)
    sec = Section(f"{name}: sensitivity of the missed numbers (diagnostic, not a fit)", name)
    variants: list[tuple[str, Robot]] = [
        ("as preset (no-slip impacts, paper mode vector)", base),
        (
            "frictionless impacts (mu_imp = 0)",
            base.replace(
                surface=Surface(cor=base.surface.cor, friction=math.inf, impact_friction=0.0),
                name=f"{name} frictionless impacts",
            ),
        ),
        (
            "CoR 0.3 (paper: CoR may be over-estimated)",
            base.replace(surface=Surface(cor=0.3), name=f"{name} CoR 0.3"),
        ),
    ]
    g = base.groups()
    variants.append(
        (
            "unit mode vector (sin phi, cos phi) (model.md 11.5)",
            Robot.from_groups(
                phi_u=g.phi_u,
                phi_g=g.phi_g,
                zeta=g.zeta,
                mode_angle_deg=g.mode_angle_deg,
                natural_frequency_hz=g.natural_frequency_hz,
                mass_kg=base.mass_kg,
                at_voltage_v=g.voltage_v,
                cor=g.cor,
                decomposition="unit",
                name=f"{name} unit mode vector",
                max_voltage_v=base.max_voltage_v,
            ),
        )
    )
    rows = [
        "| variant | jump 2 Hz/160 V (mm) | speed 5 Hz/160 V (mm/s) | "
        "speed 200 Hz/100 V (mm/s) | speed 200 Hz/120 V (mm/s) |",
        "|---|---|---|---|---|",
    ]
    for label, robot in variants:
        cells = []
        pj = ctx.point(robot, 2.0, 160.0, f"sensitivity {label[:24]}")
        cells.append(f"{np.nanmean(pj.seeds(pj.jump_m)) * MM:.3f}")
        for f_hz, volts in ((5.0, 160.0), (200.0, 100.0), (200.0, 120.0)):
            p = ctx.point(robot, f_hz, volts, f"sensitivity {label[:24]}")
            mean, sd, _ = mean_sd(p.seeds(p.speed_mps) * MM)
            cells.append(f"{mean:.2f} ± {sd:.2f}")
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    sec.text = (
        "Mean ± sd over the seeded realisations. These variants only show which modelling "
        "choice moves a missed number; the checks above always use the preset as it is.\n\n"
        + "\n".join(rows)
    )
    return sec


# ------------------------------------------------------------------------ MEMS robot
def mems_checks(ctx: Context, name: str) -> Section:
    """Sec. 6.3 / Fig. 15: the 10x scaled-down thin-film robot at 20 V."""
    robot = get_robot(name)
    s = ctx.settings
    volts = 20.0
    sec = Section(f"{name}: scaled-down MEMS robot at 20 V (Sec. 6.3, Fig. 15)", name)
    sec.text = robot_summary(robot)
    freqs = np.arange(1.0, 10.0 + 1e-9, max(0.5, s.transition_step_hz))
    ens = ctx.ensemble(robot, freqs, volts, s.n_seeds, f"{name} 1-10 Hz/20 V")
    hop = ens.gait[:, 0] == HOP
    jumps = np.where(hop, ens.jump_m[:, 0], np.nan)
    best = int(np.nanargmax(jumps)) if np.any(hop) else 0
    jump = float(jumps[best])
    z_eq = robot.groups(volts).z_eq_m
    psi = float(ens.com_max_m[best, 0] / z_eq)
    where = f"max over the hopping points of the 1-10 Hz grid (at {freqs[best]:g} Hz), nominal"
    sec.checks.append(
        number_check(
            "Low-frequency jump height at 20 V [Sec. 6.3, Fig. 15]",
            robot=name,
            paper=2.0,
            paper_label="'about 2 mm' (sim)",
            model=jump * MM,
            model_label=f"{jump * MM:.3f} mm",
            unit="mm",
            tol_rel=TOL_EXP,
            note=f"CoM peak-to-peak, {where}; seeds at that frequency "
            f"{ensemble_text(ens.jump_m[best, 1:], 'mm', MM)}.",
            reasons=("mems",),
        )
    )
    sec.checks.append(
        number_check(
            "Psi_z,max at 20 V [Sec. 6.3]",
            robot=name,
            paper=28.0,
            paper_label="28 (sim)",
            model=psi,
            model_label=f"{psi:.1f}",
            unit="",
            tol_rel=TOL_SIM_REGULAR,
            note=f"max CoM height / z_eq(20 V) = {z_eq * 1e6:.1f} um; {where}.",
            reasons=("mems",),
        )
    )
    res = simulate(robot, 2.0, volts, s.duration_s, record=True)
    traj = res.trajectory
    y = traj["y_m"]
    backward = float(np.max(np.maximum.accumulate(y) - y))
    sec.checks.append(
        Check(
            "Backward motion just after some jumps [Sec. 6.3, Fig. 15]",
            "observed in simulation",
            f"largest backward excursion {backward * 1e6:.2f} um",
            "qualitative",
            None,
            "Largest drop of the CoM y below its running maximum, 2 Hz, 20 V, nominal: the "
            "leg's recoil after landing. Tiny next to the "
            f"{res.mean_speed_mps / 2.0 * MM:.2f} mm forward progress per hop.",
            name,
        )
    )
    sec.figures.append(plot_fig15(ctx, name, robot, volts))
    return sec


# ------------------------------------------------------------------------ future presets
#: the voltage of the paper's multi-leg speed curve (Fig. 12)
FIG12_VOLTAGE_V = 100.0


def multi_leg_checks(ctx: Context, name: str) -> Section:
    """Table 1 / Sec. 5.2 / 6.2 numbers of the 4- and 6-leg robots.

    Uses the same sweeps as the 2-leg robot: jumps below 10 Hz, and the best speed and
    cost of transport over a (frequency, voltage) grid.
    """
    robot = get_robot(name)
    s = ctx.settings
    sec = Section(f"{name}: multi-leg robot (Table 1, Secs. 5.2, 6.2)", name)
    volts = paper_voltages(robot, (100.0, 160.0, 200.0)) or [robot.max_voltage_v]
    low = np.arange(1.0, 10.0 - 1e-9, max(0.5, s.transition_step_hz))
    jumps = []
    for v in volts:
        ens = ctx.ensemble(robot, low, v, s.n_seeds, f"{name} 1-10 Hz/{v:g} V")
        jumps.append(float(np.nanmax(ens.jump_m[:, 0])))
    best_jump = max(jumps)
    v_jump = volts[int(np.argmax(jumps))]
    sec.checks.append(
        number_check(
            "Max jump height below 10 Hz [Sec. 6.2, Table 1]",
            robot=name,
            paper=1.0,
            paper_label="~1 mm (~1/3 body height, exp)",
            model=best_jump * MM,
            model_label=f"{best_jump * MM:.3f} mm (at {v_jump:g} V)",
            unit="mm",
            tol_rel=TOL_EXP,
            note="Nominal robot, max over the 1-10 Hz grid and "
            + ", ".join(f"{v:g}" for v in volts)
            + " V.",
        )
    )
    freqs = np.geomspace(1.0, 1000.0, 3 * s.sweep_points_per_decade + 1)
    best_speed, best_eta, where_speed, where_eta = -math.inf, -math.inf, "", ""
    best_eta_drive = (freqs[0], volts[0])
    best_any = (-math.inf, "")
    # low voltages too: the paper's most efficient 6-leg gait is a slow run (17 mm/s)
    for v in sorted({*paper_voltages(robot, (20.0, 50.0)), *volts}):
        ens = ctx.ensemble(robot, freqs, v, s.n_seeds, f"{name} sweep {v:g} V")
        speed = np.nanmean(ens.seeds(ens.speed_mps), axis=1)
        power = np.nanmean(ens.seeds(ens.power_w), axis=1)
        eta = np.array(
            [
                cost_of_transport(robot.mass_kg, robot.gravity_mps2, sp, pw)
                for sp, pw in zip(speed, power)
            ]
        )
        k = int(np.nanargmax(speed))
        if speed[k] > best_any[0]:
            best_any = (float(speed[k]), f"{freqs[k]:.3g} Hz, {v:g} V")
        if v <= FIG12_VOLTAGE_V and speed[k] > best_speed:
            best_speed, where_speed = float(speed[k]), f"{freqs[k]:.3g} Hz, {v:g} V"
        k = int(np.nanargmax(eta))
        if eta[k] > best_eta:
            best_eta, best_eta_drive = float(eta[k]), (float(freqs[k]), float(v))
            where_eta = f"{freqs[k]:.3g} Hz, {v:g} V, {speed[k] * MM:.3g} mm/s"
    sec.checks.append(
        number_check(
            "Top mean speed [Table 1, Sec. 7]",
            robot=name,
            paper=170.0,
            paper_label="up to 170 mm/s (exp, 4- or 6-leg)",
            model=best_speed * MM,
            model_label=f"{best_speed * MM:.3g} mm/s (at {where_speed})",
            unit="mm/s",
            tol_rel=TOL_EXP,
            note=f"Best ensemble-mean ({s.n_seeds} seeds) speed over the Fig. 4 grid at "
            f"up to {FIG12_VOLTAGE_V:g} V, the voltage of the paper's speed curve (Fig. 12). "
            f"Over all voltages the model's best is {best_any[0] * MM:.3g} mm/s (at "
            f"{best_any[1]}); there the real robots tumble (Sec. 6.2), which this planar "
            "model cannot show.",
            why=f"The fit (data/paper_{name}.json) bounds the 100 V speed at 170 mm/s at "
            "280-700 Hz and targets 170 mm/s at 350 Hz; its speed peak sits near the second "
            "standing resonance (~400 Hz, not the paper's 350 Hz), where this longer, "
            "16-seed ensemble lands above the bound."
            if name in ("hexapod", "quadruped")
            else "",
        )
    )
    # eta under both energy readings at the best-eta drive (the paper's 0.117 fits the
    # literal one; model.md 11.3); the quadruped is assumed to match the hexapod
    f_eta, v_eta = best_eta_drive
    for convention in ("bipolar", "literal"):
        variant = robot.replace(energy_convention=convention, name=f"{name}[{convention}]")
        p = ctx.point(variant, f_eta, v_eta, f"{name} {f_eta:.3g} Hz/{v_eta:g} V {convention}")
        speed = float(np.nanmean(p.seeds(p.speed_mps)))
        power = float(np.nanmean(p.seeds(p.power_w)))
        eta = cost_of_transport(robot.mass_kg, robot.gravity_mps2, speed, power)
        sec.checks.append(
            number_check(
                f"Best cost of transport [{convention}] [Sec. 6.2]",
                robot=name,
                paper=0.117,
                paper_label="0.117 at 17 mm/s (running, 6-leg)",
                model=eta,
                model_label=f"{eta:.3g} (at {where_eta})",
                unit="",
                tol_rel=TOL_ETA,
                note="Drive of the sweep's best ensemble-mean eta (eq. 21).",
                why=""
                if convention == "literal"
                else "The bipolar power is 4x the literal one (model.md 11.3); the fit "
                "targets 0.117 / 4 in this reading.",
                reasons=("eta",),
            )
        )
    if len(robot.modes) >= 2:
        f1, f2 = sorted(stance_frequencies_hz(robot))[:2]
        for k, (model, paper) in enumerate(((f1, 230.0), (f2, 350.0)), 1):
            sec.checks.append(
                number_check(
                    f"Natural frequency {k} of the standing robot [Sec. 5.2]",
                    robot=name,
                    paper=paper,
                    paper_label=f"~{paper:g} Hz (6-leg)",
                    model=model,
                    model_label=f"{model:.4g} Hz",
                    unit="Hz",
                    tol_rel=TOL_EXP,
                    note="Damped frequencies of the pinned-foot (stick) dynamics, modes "
                    "coupled through the stance constraint.",
                )
            )
    return sec


SectionFn = Callable[[Context, str], Section]

#: Sections run for each preset name, in order (only for presets that exist).
VALIDATORS: dict[str, tuple[SectionFn, ...]] = {
    "table2": (two_leg_checks, energy_checks, parametric_study, sensitivity_section),
    "biped": (two_leg_checks, energy_checks),
    "mems": (mems_checks,),
    "quadruped": (multi_leg_checks,),
    "hexapod": (multi_leg_checks,),
}


def default_robots() -> list[str]:
    """Presets that have validators and exist in this install."""
    return [name for name in VALIDATORS if name in robot_names()]


# ------------------------------------------------------------------------ figures
def plot_fig4(ctx: Context, name: str, robot: Robot, sweeps: dict[float, Ensemble]) -> Figure:
    plt = _pyplot()
    f_n = robot.modes[0].natural_frequency_hz
    volts = list(sweeps)
    fig, axes = plt.subplots(2, len(volts), figsize=(6.0 * len(volts), 7.2), sharex=True)
    axes = np.atleast_2d(axes).reshape(2, len(volts))
    # the paper's numbers: (frequency, value, error, kind); one annotation per panel
    paper_points = {
        (160.0, "height"): ([(2.0, 1.3, 0.0, "sim")], "Fig. 9 (2 Hz): 1.3 mm", (6, 14)),
        (160.0, "speed"): (
            [(5.0, 3.9, 0.0, "sim"), (5.0, 4.2, 0.0, "exp")],
            "Fig. 10 (5 Hz): sim 3.9, exp 4.2 mm/s",
            (6, -22),
        ),
        (100.0, "speed"): (
            [(200.0, 30.5, 0.0, "sim"), (200.0, 33.4, 4.5, "exp")],
            "Fig. 11 (200 Hz): sim 30.5,\nexp 33.4 ± 4.5 mm/s",
            (-10, 4),
        ),
    }
    for col, v in enumerate(volts):
        ens = sweeps[v]
        f = ens.frequency_hz
        grp = robot.groups(v)
        omega_scale = grp.z_eq_m * 2.0 * math.pi * f_n
        for row, (values, scale, unit, label) in enumerate(
            (
                (ens.com_max_m, MM, "mm", "max CoM height"),
                (ens.speed_mps, MM, "mm/s", "mean speed"),
            )
        ):
            ax = axes[row, col]
            _gait_spans(ax, f, ens.seeds(ens.gait))
            seeds = ens.seeds(values) * scale
            mean = np.nanmean(seeds, axis=1)
            sd = np.nanstd(seeds, axis=1, ddof=1)
            ax.plot(
                np.repeat(f, seeds.shape[1]),
                seeds.ravel(),
                ".",
                ms=1.8,
                color="0.55",
                alpha=0.5,
                label="realisations",
            )
            ax.fill_between(f, mean - sd, mean + sd, color="k", alpha=0.12, lw=0)
            ax.plot(f, mean, "k-", lw=1.2, label=f"mean ± sd ({seeds.shape[1]} seeds)")
            ax.plot(f, values[:, 0] * scale, "--", color="tab:purple", lw=0.8, label="nominal")
            points, text, offset = paper_points.get(
                (v, "height" if row == 0 else "speed"), ([], "", (0, 0))
            )
            for fx, yx, err, kind in points:
                ax.errorbar(
                    fx,
                    yx,
                    yerr=err or None,
                    fmt="s" if kind == "sim" else "D",
                    color="tab:red",
                    ms=5,
                    mfc="tab:red" if kind == "sim" else "none",
                    capsize=3,
                    label=f"paper {kind}",
                    zorder=5,
                )
            if points:
                ax.annotate(
                    text,
                    (points[-1][0], points[-1][1]),
                    xytext=offset,
                    textcoords="offset points",
                    fontsize=7,
                    color="tab:red",
                    ha="left" if offset[0] > 0 else "right",
                    bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.0},
                )
            ax.set_xscale("log")
            ax.set_xlim(1.0, 1000.0)
            ax.grid(alpha=0.3, which="both", lw=0.4)
            ax.set_ylabel(f"{label} ({unit})")
            if row == 0:
                ax.set_ylim(bottom=0.0)
                ax.set_title(f"{name}, {v:g} V  (z_eq = {grp.z_eq_m * 1e6:.1f} µm)")
                ax.secondary_yaxis(
                    "right",
                    functions=(
                        lambda y, z=grp.z_eq_m: y / (z * MM),
                        lambda p, z=grp.z_eq_m: p * z * MM,
                    ),
                ).set_ylabel("Ψ_z = z / z_eq")
                top = ax.secondary_xaxis("top", functions=(lambda x: x / f_n, lambda o: o * f_n))
                top.set_xlabel("Ω = f / f_n")
            else:
                ax.axhline(0.0, color="k", lw=0.5)
                ax.set_xlabel("drive frequency (Hz)")
                ax.secondary_yaxis(
                    "right",
                    functions=(
                        lambda y, s=omega_scale: y / (s * MM),
                        lambda p, s=omega_scale: p * s * MM,
                    ),
                ).set_ylabel("Ψ_y = v / (z_eq ω_n)")
            if row == 1 and col == 0:
                handles, labels = ax.get_legend_handles_labels()
                ax.legend(
                    handles + _gait_legend_handles(),
                    labels + list(GAITS),
                    fontsize=7,
                    loc="lower left",
                    ncol=2,
                )
    fig.suptitle(
        "Fig. 4 analogue: window max height and mean speed vs frequency "
        "(shading: majority gait of the realisations)",
        fontsize=10,
    )
    fig.tight_layout()
    filename = f"fig04_sweep_{name}.png"
    fig.savefig(ctx.figure_path(filename), dpi=130)
    plt.close(fig)
    return Figure(
        filename,
        f"Fig. 4 analogue for {name}: maximum CoM height in the averaging window (top) and "
        "mean speed (bottom) vs drive frequency at "
        + " and ".join(f"{v:g} V" for v in volts)
        + f"; grey dots are the {ctx.settings.n_seeds} fabrication realisations, the black "
        "line their mean ± sd, the dashed line the nominal robot; background colour is "
        "the majority gait (model.md 10); red markers are the paper's numbers.",
    )


def plot_trajectories(ctx: Context, name: str, robot: Robot) -> list[Figure]:
    """Figs. 9-11: z(t) at 2 Hz/160 V, y(t) at 5 Hz/160 V, y(t) at 200 Hz/100 V."""
    plt = _pyplot()
    figures = []
    # Fig. 9
    res = simulate(robot, 2.0, 160.0, 3.0, record=True)
    t = res.trajectory
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(t["t_s"], t["z_m"] * MM, lw=1.0, label="CoM height z")
    ax.plot(t["t_s"], t["foot_z_m"] * MM, lw=0.8, alpha=0.8, label="foot height")
    ax.axhline(1.3, color="tab:red", ls="--", lw=0.8, label="paper: 1.3 mm jumps")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("height (mm)")
    ax.set_title(f"Fig. 9 analogue: {name}, 2 Hz, 160 V (jump {res.jump_height_m * MM:.2f} mm)")
    ax.set_ylim(top=1.3 * max(1.3, float(np.max(t["z_m"])) * MM))
    ax.legend(fontsize=8, loc="upper center", ncol=3, framealpha=0.95)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.figure_path(f"fig09_z_2Hz_160V_{name}.png"), dpi=130)
    plt.close(fig)
    figures.append(
        Figure(
            f"fig09_z_2Hz_160V_{name}.png",
            f"Fig. 9 analogue: {name} CoM and foot height at 2 Hz, 160 V (nominal robot).",
        )
    )
    # Fig. 10
    res = simulate(robot, 5.0, 160.0, 2.0, record=True)
    t = res.trajectory
    y0 = t["y_m"][0]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(
        t["t_s"],
        (t["y_m"] - y0) * MM,
        lw=1.0,
        label=f"model ({res.mean_speed_mps * MM:.2f} mm/s in the window)",
    )
    for speed, style, text in ((3.9, "--", "paper sim 3.9 mm/s"), (4.2, ":", "paper exp 4.2 mm/s")):
        ax.plot(t["t_s"], speed * t["t_s"], style, color="tab:red", lw=0.9, label=text)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("forward position (mm)")
    ax.set_title(f"Fig. 10 analogue: {name}, 5 Hz, 160 V")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.figure_path(f"fig10_y_5Hz_160V_{name}.png"), dpi=130)
    plt.close(fig)
    figures.append(
        Figure(
            f"fig10_y_5Hz_160V_{name}.png",
            f"Fig. 10 analogue: {name} forward position at 5 Hz, 160 V (nominal "
            "robot) with the paper's speeds as slopes.",
        )
    )
    # Fig. 11
    n = ctx.settings.trajectory_seeds
    fig, ax = plt.subplots(figsize=(8, 4.0))
    speeds = []
    cmap = plt.get_cmap("viridis")
    for k in range(n):
        res = simulate(robot, 200.0, 100.0, 2.0, seed=k, record=True, record_dt_s=1e-3)
        t = res.trajectory
        speeds.append(res.mean_speed_mps * MM)
        ax.plot(
            t["t_s"],
            (t["y_m"] - t["y_m"][0]) * MM,
            lw=0.9,
            color=cmap(k / max(1, n - 1)),
            label=f"seed {k}: {speeds[-1]:.1f} mm/s",
        )
    tt = np.array([0.0, 2.0])
    ax.plot(tt, 30.5 * tt, "--", color="tab:red", lw=1.0, label="paper sim 30.5 mm/s")
    ax.fill_between(
        tt, 28.9 * tt, 37.9 * tt, color="tab:red", alpha=0.10, label="paper exp 33.4 ± 4.5 mm/s"
    )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("forward position (mm)")
    ax.set_title(
        f"Fig. 11 analogue: {name}, 200 Hz, 100 V, {n} fabrication realisations "
        f"(mean {np.mean(speeds):.1f} ± {np.std(speeds, ddof=1):.1f} mm/s)"
    )
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.figure_path(f"fig11_y_200Hz_100V_{name}.png"), dpi=130)
    plt.close(fig)
    figures.append(
        Figure(
            f"fig11_y_200Hz_100V_{name}.png",
            f"Fig. 11 analogue: {name} forward position at 200 Hz, 100 V for {n} "
            "seeded realisations (window mean speeds in the legend); red: the "
            "paper's simulated slope and the experimental band.",
        )
    )
    return figures


def plot_fig6_7(ctx, name, angles, ratios, psi_z, psi_y, psi_y_max, g) -> Figure:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    cmap = plt.get_cmap("plasma")
    table_ratio = round(g.phi_u / g.phi_g, 2)
    for i, ratio in enumerate(ratios):
        colour = cmap(0.1 + 0.75 * i / max(1, len(ratios) - 1))
        style = "--" if ratio == table_ratio else "-"
        label = f"Φu/Φg = {ratio:g}" + (" (table2)" if ratio == table_ratio else "")
        for ax, data in zip(axes, (psi_z, psi_y, psi_y_max)):
            ax.plot(angles, data[i], style, marker="o", ms=3, color=colour, label=label)
    titles = (
        "Fig. 6 analogue: jump height Ψ_z,max (2 Hz)",
        "Fig. 7 analogue: mean running speed Ψ_y",
        "eq. 18: max running speed Ψ_y,max",
    )
    ylabels = (
        "Ψ_z,max = max z / z_eq",
        "max over 100-1000 Hz of mean v / (z_eq ω_n)",
        "max instantaneous v / (z_eq ω_n)",
    )
    for ax, title, ylabel in zip(axes, titles, ylabels):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("mode angle φ (deg)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.axvline(g.mode_angle_deg, color="0.6", lw=0.7, ls=":")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    filename = f"fig06_07_mode_angle_{name}.png"
    fig.savefig(ctx.figure_path(filename), dpi=130)
    plt.close(fig)
    return Figure(
        filename,
        "Figs. 6-7 analogue: non-dimensional jump height (left), band-maximum mean running "
        "speed (middle) and eq. 18's maximum instantaneous speed (right) vs mode angle for "
        f"several Φu/Φg at {name}'s other values (μ held at {g.mass_ratio:.2f}; dotted line: "
        f"{name}'s angle).",
    )


def plot_fig15(ctx: Context, name: str, robot: Robot, volts: float) -> Figure:
    plt = _pyplot()
    fig, (ax_z, ax_y) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    n = min(4, ctx.settings.trajectory_seeds)
    for k, seed in enumerate([None, *range(n - 1)]):
        res = simulate(robot, 2.0, volts, 3.0, seed=seed, record=True)
        t = res.trajectory
        label = "nominal" if seed is None else f"seed {seed}"
        lw, alpha = (1.1, 1.0) if seed is None else (0.7, 0.6)
        ax_z.plot(t["t_s"], t["z_m"] * MM, lw=lw, alpha=alpha, label=label)
        ax_y.plot(t["t_s"], (t["y_m"] - t["y_m"][0]) * MM, lw=lw, alpha=alpha, label=label)
        if k == 0:
            psi = res.psi_z_max
            jump = res.jump_height_m
    ax_z.axhline(2.0, color="tab:red", ls="--", lw=0.8, label="paper: ~2 mm (Ψ_z,max = 28)")
    ax_z.set_ylim(top=2.6)
    ax_z.set_ylabel("CoM height (mm)")
    ax_z.set_title(
        f"Fig. 15 analogue: {name}, 2 Hz, {volts:g} V "
        f"(jump {jump * MM:.2f} mm, Ψ_z,max = {psi:.1f})"
    )
    ax_z.legend(fontsize=7, loc="upper center", ncol=5, framealpha=0.95)
    ax_y.set_ylabel("forward position (mm)")
    ax_y.set_xlabel("time (s)")
    for ax in (ax_z, ax_y):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    filename = f"fig15_{name}_{volts:g}V.png"
    fig.savefig(ctx.figure_path(filename), dpi=130)
    plt.close(fig)
    return Figure(
        filename,
        f"Fig. 15 analogue: {name} height and forward motion at 2 Hz, "
        f"{volts:g} V (nominal and {n - 1} seeded realisations).",
    )


# ------------------------------------------------------------------------ report
def reason_numbers(checks: Sequence[Check]) -> dict[str, int]:
    """Reason keys cited by the checks, numbered 1.. in order of first citation."""
    numbers: dict[str, int] = {}
    for check in checks:
        for key in check.reasons:
            numbers.setdefault(key, len(numbers) + 1)
    return numbers


def note_with_reasons(check: Check, numbers: dict[str, int] | None = None) -> str:
    if not check.reasons:
        return check.note
    numbers = numbers or {}
    refs = ", ".join(f"R{numbers[k]}" if k in numbers else k for k in check.reasons)
    return f"{check.note} Why: {refs}.".strip()


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _git_commit() -> str:
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + (" (with uncommitted changes)" if dirty else "")


def render_markdown(
    sections: list[Section],
    command: str,
    settings: Settings,
    wall_s: float,
    integrity: Integrity,
    started: dt.datetime,
) -> str:
    checks = [c for sec in sections for c in sec.checks]
    n_pass = sum(c.passed is True for c in checks)
    n_fail = sum(c.passed is False for c in checks)
    n_info = sum(c.passed is None for c in checks)
    import numba

    lines = [
        "# Validation against Qu, Zhang & Oldham (2018)",
        "",
        f"- Command: `{command}`",
        f"- Date: {started.strftime('%Y-%m-%d %H:%M:%S UTC')}",
        f"- milligym version: {__version__} (git {_git_commit()})",
        f"- Wall time: {wall_s:.1f} s ({'quick' if settings.quick else 'full'} mode; "
        f"{os.cpu_count()} CPUs, Python {platform.python_version()}, numpy {np.__version__}, "
        f"numba {numba.__version__})",
        f"- Result: **{n_pass} PASS, {n_fail} FAIL**, {n_info} informational",
        f"- Kernel health over {integrity.lanes} simulated lanes: {integrity.failed} failed "
        f"(SimulationError), {integrity.ke_gain} impacts that gained kinetic energy, "
        f"{integrity.cone_fail} no-slip impacts whose sticking impulse would pull (model.md "
        f"7 says both stay 0), at most {integrity.max_events_half} events in one half "
        "period (details under 'Kernel health')",
        "",
        "Generated by `milligym/validate.py`; do not edit by hand. Nothing in the model is "
        "fitted to these numbers: every row uses the presets as they are.",
        "",
        "## Method",
        "",
        "- Each point is simulated from rest for max(3 s, transient + "
        f"{settings.min_window_periods} periods); metrics are taken over whole forcing "
        "periods after a transient of max(2 periods, 0.2 s), exactly as "
        "`milligym.physics.simulate` does (model.md 10). Sweeps run through `BatchSimulator`.",
        f"- 'seeds': fabrication realisations `Robot.with_spread(k)`, k = 0..{settings.n_seeds - 1}"
        " (5 % sd on stiffness and damping). Chaotic numbers are mean ± sd over them; "
        "'nominal' is the unperturbed preset.",
        "- Gaits (model.md 10): hop = at rest in stance at every up-switch; run = uniform "
        "(impact every cycle, apex CV < 0.25); irregular = anything else.",
        "- Jump height = CoM peak-to-peak in the window; Psi_z,max = max CoM height / z_eq(V).",
        f"- Tolerances, fixed by the kind of number: paper simulation in a regular regime "
        f"±{TOL_SIM_REGULAR:.0%}; paper simulation in a chaotic regime ±{TOL_SIM_CHAOTIC:.0%}; "
        f"experiment without stated error ±{TOL_EXP:.0%}; experiment with stated error: that "
        f"error; energies ±{TOL_ENERGY:.0%}; cost of transport ±{TOL_ETA:.0%}; trend ratios "
        f"±{TOL_RATIO:.0%}; stated ranges: inside the range.",
        "- Energy conventions (model.md 11.3): 'bipolar' charges 1/2 C (dV)^2 per switch of "
        "the ±V square wave (dV = 2V); 'literal' is eq. 20, 1/2 C V^2 per switch.",
    ]
    if settings.quick:
        lines += [
            "",
            "> **Quick mode**: coarse grids and fewer seeds (a smoke test); run without "
            "`--quick` for the reference numbers.",
        ]
    numbers = reason_numbers(checks)

    def why(check: Check) -> str:
        return ", ".join(f"R{numbers[key]}" for key in check.reasons)

    lines += [
        "",
        "## Summary",
        "",
        "The notes in the per-section tables below say how each number was computed and, "
        "for a miss, by how much; R-numbers point to the reasons listed after this table.",
        "",
        "| robot | check | paper | model | tolerance | result | why |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in checks:
        lines.append(
            f"| {c.robot} | {_cell(c.name)} | {_cell(c.paper_value)} | {_cell(c.model_value)} "
            f"| {_cell(c.tolerance)} | **{c.verdict}** | {why(c)} |"
        )
    if numbers:
        lines += ["", "## Reasons for the misses", ""]
        for key, k in numbers.items():
            lines.append(f"- **R{k}** ({key}): {REASONS[key]}")
    for sec in sections:
        lines += ["", f"## {sec.title}", ""]
        if sec.text:
            lines += [sec.text, ""]
        if sec.checks:
            lines += [
                "| check | paper | model | tolerance | result | note |",
                "|---|---|---|---|---|---|",
            ]
            for c in sec.checks:
                note = _cell(note_with_reasons(c, numbers))
                lines.append(
                    f"| {_cell(c.name)} | {_cell(c.paper_value)} | {_cell(c.model_value)} | "
                    f"{_cell(c.tolerance)} | **{c.verdict}** | {note} |"
                )
            lines.append("")
        for figure in sec.figures:
            lines += [
                f"![{figure.caption}](figures/{figure.filename})",
                "",
                f"*{figure.caption}*",
                "",
            ]
    lines += ["", "## Kernel health", ""]
    lines.append(
        "Counters summed over every simulated lane (transient and window). Failed lanes "
        "(`SimulationError`) get NaN statistics and are left out of every mean, maximum and "
        "gait share above. A no-slip impact whose sticking impulse would need a negative "
        "normal component (`S_CONE_FAIL`) is resolved by the kernel with a frictionless "
        "impulse."
    )
    if integrity.impacts_by:
        lines += [
            "",
            "| robot (group) | impacts | no-slip impacts whose sticking impulse would pull |",
            "|---|---|---|",
        ]
        for key, impacts in sorted(integrity.impacts_by.items(), key=_family_order):
            cone = integrity.cone_by.get(key, 0)
            rate = f" (1 in {impacts / cone:.0f})" if cone else ""
            lines.append(f"| {_cell(key)} | {impacts} | {cone}{rate} |")
    if integrity.failures:
        lines += ["", "| robot: error | failed lanes | first example |", "|---|---|---|"]
        for key, count in sorted(integrity.failures.items(), key=lambda kv: -kv[1]):
            example = _cell(integrity.examples[key])[:500]
            lines.append(f"| {_cell(key)} | {count} | `{example}` |")
    return "\n".join(lines).rstrip() + "\n"


def run_validation(
    robots: Sequence[str],
    out_dir: Path,
    settings: Settings,
    progress: bool = True,
    backend: Backend | str | None = None,
) -> tuple[list[Section], Context]:
    """Run every registered section of every robot; returns the sections and the context.

    ``backend``: where the sweeps' lanes run (:mod:`milligym.backends`; default local; a
    name starts one backend for the whole run).
    """
    if backend is None:
        return _run_validation(robots, out_dir, settings, progress, None)
    with using_backend(backend) as runner:
        return _run_validation(robots, out_dir, settings, progress, runner)


def _run_validation(
    robots: Sequence[str],
    out_dir: Path,
    settings: Settings,
    progress: bool,
    backend: Backend | None,
) -> tuple[list[Section], Context]:
    ctx = Context(settings, out_dir, progress, backend)
    sections: list[Section] = []
    for name in robots:
        for fn in VALIDATORS.get(name, ()):
            start = time.perf_counter()
            print(f"[{name}] {fn.__name__} ...", flush=True)
            with warnings.catch_warnings():
                # failed lanes are NaN by design (counted in ctx.integrity); nan-reductions
                # over them may be empty
                warnings.filterwarnings("ignore", category=RuntimeWarning, module="numpy")
                warnings.filterwarnings("ignore", "Mean of empty slice", RuntimeWarning)
                warnings.filterwarnings("ignore", "Degrees of freedom", RuntimeWarning)
                try:
                    sections.append(fn(ctx, name))
                except SimulationError as error:
                    # a single simulate() call (a trajectory figure) failed: report, go on
                    ctx.integrity.fail(name, fn.__name__, error)
                    sections.append(
                        Section(
                            f"{name}: {fn.__name__} could not run",
                            name,
                            text=f"SimulationError: `{_cell(str(error))[:600]}`",
                        )
                    )
            print(f"[{name}] {fn.__name__} done in {time.perf_counter() - start:.1f} s", flush=True)
    return sections, ctx


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Compare the paper's numbers with the model's; write validation.md, "
        "validation.json and figures/*.png.",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("docs"), help="output directory (default: docs)"
    )
    parser.add_argument(
        "--quick", action="store_true", help="coarse grids and fewer seeds (smoke test, < ~60 s)"
    )
    parser.add_argument(
        "--robots",
        nargs="+",
        default=None,
        metavar="NAME",
        help="presets to validate (default: every preset with validators: "
        f"{', '.join(default_robots())})",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress output")
    add_backend_arguments(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(args_list)
    available = default_robots()
    robots = args.robots or available
    unknown = [r for r in robots if r not in available]
    if unknown:
        print(
            f"error: no validation for {', '.join(unknown)}; available: {', '.join(available)}",
            file=sys.stderr,
        )
        return 2
    settings = Settings.fast() if args.quick else Settings.full()
    started = dt.datetime.now(dt.UTC)
    t0 = time.perf_counter()
    out_dir: Path = args.out
    out_dir.mkdir(parents=True, exist_ok=True)
    with backend_from_args(args, parser) as backend:
        sections, ctx = run_validation(
            robots, out_dir, settings, progress=not args.no_progress, backend=backend
        )
    wall = time.perf_counter() - t0
    command = " ".join([PROG, *args_list])
    text = render_markdown(sections, command, settings, wall, ctx.integrity, started)
    (out_dir / "validation.md").write_text(text, encoding="utf-8")
    payload = {
        "command": command,
        "date": started.isoformat(timespec="seconds"),
        "version": __version__,
        "wall_time_s": round(wall, 2),
        "settings": dataclasses.asdict(settings),
        "failed_lanes": ctx.integrity.failed,
        "integrity": dataclasses.asdict(ctx.integrity),
        "reasons": REASONS,
        "checks": [
            dataclasses.asdict(c) | {"verdict": c.verdict} for sec in sections for c in sec.checks
        ],
    }
    (out_dir / "validation.json").write_text(json.dumps(payload, indent=2), encoding="utf-8")
    checks = payload["checks"]
    n_pass = sum(c["verdict"] == "PASS" for c in checks)
    n_fail = sum(c["verdict"] == "FAIL" for c in checks)
    print(f"{n_pass} PASS, {n_fail} FAIL; wrote {out_dir / 'validation.md'} in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
