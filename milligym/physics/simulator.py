"""Python API of the physics core: :class:`Simulator` (stateful) and :func:`simulate`.

Both run the batched kernel of :mod:`milligym.physics.kernels` with one lane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from milligym import _checks as check
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.batch import (
    DEFAULT_MAX_EVENTS,
    INTEGRATORS,
    MAX_DURATION_S,
    MAX_FREQUENCY_HZ,
    BatchSimulator,
    SimulationError,
)
from milligym.physics.metrics import averaging_window, cost_of_transport, window_metrics
from milligym.physics.presets import get_robot
from milligym.physics.robot import Robot
from milligym.physics.sagittal import SagittalRobot
from milligym.physics.terrain import Terrain

__all__ = [
    "INTEGRATORS",
    "PeriodStats",
    "SimulationError",
    "SimulationResult",
    "Simulator",
    "averaging_window",
    "cost_of_transport",
    "simulate",
]


@dataclass(frozen=True)
class PeriodStats:
    """Statistics of one :meth:`Simulator.advance` call (SI units)."""

    duration_s: float
    progress_m: float
    mean_speed_mps: float
    max_com_height_m: float
    min_com_height_m: float
    max_foot_height_m: float
    airborne_time_s: float
    slip_time_s: float
    n_impacts: int
    n_liftoffs: int
    n_face_hits: int
    n_switches: int
    n_cycles: int
    energy_j: float
    gait: str
    raw: np.ndarray = field(repr=False, compare=False)

    @property
    def contact_duty(self) -> float:
        """Fraction of the period with the foot on the ground."""
        return 1.0 - self.airborne_time_s / self.duration_s


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of :func:`simulate`; metrics over the averaging window (docs/model.md Sec. 10)."""

    robot: Robot
    frequency_hz: float
    voltage_v: float
    duration_s: float
    transient_s: float
    window_s: float
    mean_speed_mps: float
    max_speed_mps: float
    jump_height_m: float
    max_com_height_m: float
    max_foot_height_m: float
    mean_clearance_m: float
    energy_j: float
    window_energy_j: float
    power_w: float
    cost_of_transport: float
    gait: str
    n_impacts: int
    n_cycles: int
    airborne_fraction: float
    window_stats: np.ndarray = field(repr=False)
    cycles: np.ndarray = field(repr=False)
    trajectory: dict[str, np.ndarray] | None = field(default=None, repr=False)

    @property
    def psi_z_max(self) -> float:
        """Paper eq. 17: max CoM height over z_eq (at this voltage)."""
        return self.max_com_height_m / self.robot.groups(self.voltage_v).z_eq_m


def period_stats(row: np.ndarray) -> PeriodStats:
    duration = float(row[K.S_DURATION])
    return PeriodStats(
        duration_s=duration,
        progress_m=float(row[K.S_PROGRESS]),
        mean_speed_mps=float(row[K.S_PROGRESS]) / duration,
        max_com_height_m=float(row[K.S_COM_MAX]),
        min_com_height_m=float(row[K.S_COM_MIN]),
        max_foot_height_m=float(row[K.S_FOOT_MAX]),
        airborne_time_s=float(row[K.S_AIRBORNE]),
        slip_time_s=float(row[K.S_SLIP_TIME]),
        n_impacts=int(row[K.S_IMPACTS]),
        n_liftoffs=int(row[K.S_LIFTOFFS]),
        n_face_hits=int(row[K.S_FACE_HITS]),
        n_switches=int(row[K.S_SWITCHES]),
        n_cycles=int(row[K.S_CYCLES]),
        energy_j=float(row[K.S_ENERGY]),
        gait=gaits.gait_name(gaits.classify(row)[0]),
        raw=row.copy(),
    )


class Simulator:
    """One robot advanced period by period; the square wave keeps its phase.

    A one-lane :class:`~milligym.physics.batch.BatchSimulator` (the same kernel code) with
    dense recording, per-cycle records and an event log.

    Args:
        robot: preset name or :class:`Robot`.
        terrain: ground profile (default: flat, the robot's own surface).
        integrator: ``"exact"`` (event-driven closed form) or ``"rk4"`` (fixed step).
        rk4_step_s: RK4 step (s); default 1/200 of the fastest free-leg period.
        seed: draw a fabrication realisation (``robot.with_spread``); ``None`` = nominal.
        spread: relative sd of the realisation (default ``robot.spread_sd``; needs seed).
        diagnostics: keep the energy bookkeeping (actuator work, damping, impact and
            friction losses) in the raw statistics (exact integrator).
        record_dt_s: if given, keep dense samples every ``record_dt_s`` seconds.
        max_events: events allowed inside one half period before a
            :class:`SimulationError` (chattering guard).
        foot_y_m: initial foot position along y (m).
        log_events: keep a log of every event (time, kind, contact mode after it, foot
            position); see :meth:`events`.
    """

    def __init__(
        self,
        robot: str | Robot | SagittalRobot = "table2",
        terrain: Terrain | None = None,
        *,
        integrator: str = "exact",
        rk4_step_s: float | None = None,
        seed: int | None = None,
        spread: float | None = None,
        diagnostics: bool = False,
        record_dt_s: float | None = None,
        max_events: int = DEFAULT_MAX_EVENTS,
        foot_y_m: float = 0.0,
        log_events: bool = False,
    ) -> None:
        base = get_robot(robot)
        seed = check.seed("seed", seed)
        if seed is not None:
            base = base.with_spread(seed, sd=spread)
        elif spread is not None:
            raise ValueError(f"spread={spread!r} needs a seed (the realisation is drawn from it)")
        if terrain is not None and not isinstance(terrain, Terrain):
            raise TypeError(f"terrain must be a Terrain, got {terrain!r}")
        self._batch = BatchSimulator(
            [base],
            terrain,
            integrator=integrator,
            rk4_step_s=rk4_step_s,
            max_events=max_events,
            diagnostics=diagnostics,
            parallel=False,
        )
        self.robot = base
        self.terrain = self._batch.terrains[0]
        self.integrator = self._batch.integrator
        self._record_dt = (
            0.0 if record_dt_s is None else check.positive("record_dt_s", record_dt_s, "s")
        )
        self._foot_y = check.real_number("foot_y_m", foot_y_m)
        self._log_events = bool(log_events)
        self._samples: list[np.ndarray] = []
        self._cycles: list[np.ndarray] = []
        self._events: list[np.ndarray] = []
        self.event_log_truncated = False
        self.reset()

    def reset(self) -> None:
        """Back to rest at t = 0 (same realisation)."""
        self._batch.reset(foot_y_m=self._foot_y)
        self._samples.clear()
        self._cycles.clear()
        self._events.clear()
        self.event_log_truncated = False
        self._n_recorded = 0

    @property
    def time_s(self) -> float:
        return float(self._batch.time_s()[0])

    @property
    def position_m(self) -> float:
        """CoM y (m)."""
        return float(self._batch.com_y_m()[0])

    @property
    def pitch_rad(self) -> float:
        """Body pitch (rad); 0 for the symmetric model."""
        return float(self._batch.pitch_rad()[0])

    @property
    def tumbled(self) -> bool:
        """True once a sagittal robot has tumbled (it no longer moves)."""
        return bool(self._batch.tumbled()[0])

    @property
    def state(self) -> dict[str, object]:
        return self._batch.lane_state(0)

    def mechanical_energy_j(self) -> float:
        """Kinetic + elastic + gravitational energy (J) of the current state."""
        return float(self._batch.mechanical_energy_j()[0])

    def set_flight_state(
        self, *, z_m: float, vz_mps: float = 0.0, vy_mps: float = 0.0, y_m: float | None = None
    ) -> None:
        """Put the robot in flight with the given CoM height (m) and velocity (m/s).

        The leg keeps its current deflection and is set at rest; the foot must be above
        the ground. Used for drop tests.
        """
        z = check.real_number("z_m", z_m)
        if hasattr(self._batch, "set_flight_state"):
            self._batch.set_flight_state(0, z_m=z, vz_mps=vz_mps, vy_mps=vy_mps, y_m=y_m)
            return
        x = self._batch.x[0]
        n = len(self.robot.modes)
        ez = np.array([m.direction[1] for m in self.robot.modes])
        if y_m is not None:
            x[K.X_Y] = check.real_number("y_m", y_m)
        foot_z = z - float(ez @ x[K.X_Q : K.X_Q + n])
        ground = self.terrain.height_at(float(x[K.X_Y]))
        if foot_z <= ground:
            raise ValueError(
                f"z_m={z:g} puts the foot at {foot_z:g} m, at or below the ground "
                f"({ground:g} m); allowed: z_m > {z - foot_z + ground:g}"
            )
        x[K.X_Z] = z
        x[K.X_VZ] = check.real_number("vz_mps", vz_mps)
        x[K.X_VY] = check.real_number("vy_mps", vy_mps)
        x[K.X_QD : K.X_QD + K.NM] = 0.0
        self._batch.ix[0, K.I_MODE] = K.FLIGHT

    def advance(self, frequency_hz: float, voltage_v: float, duration_s: float) -> PeriodStats:
        """Drive at ``frequency_hz`` (Hz), amplitude ``voltage_v`` (V) for ``duration_s`` (s)."""
        f = check.in_range("frequency_hz", frequency_hz, 0.0, MAX_FREQUENCY_HZ, "Hz", low_open=True)
        v = check.in_range("voltage_v", voltage_v, 0.0, self.robot.max_voltage_v, "V")
        dt = check.in_range("duration_s", duration_s, 0.0, MAX_DURATION_S, "s", low_open=True)
        rec = None
        if self._record_dt > 0.0:
            rec = np.zeros((int(math.floor(dt / self._record_dt)) + 2, self._batch.record_width))
        cyc = np.zeros((int(math.ceil(dt * f)) + 2, K.NCYC))
        evlog = np.zeros((int(20000 * dt) + 2000, K.NLOG)) if self._log_events else None
        stats = self._batch.advance(
            f,
            v,
            dt,
            check_inputs=False,
            record=rec,
            record_dt_s=self._record_dt,
            record_t0_s=self._n_recorded * self._record_dt,
            cycles=cyc,
            events=evlog,
        )
        row = stats[0]
        n_written = int(row[K.S_REC])
        if n_written:
            self._samples.append(rec[:n_written].copy())
            self._n_recorded += n_written
        n_cyc = min(int(row[K.S_CYCLES]), cyc.shape[0])
        if n_cyc:
            self._cycles.append(cyc[:n_cyc].copy())
        if evlog is not None:
            n_logged = int(row[K.S_EVLOG])
            self._events.append(evlog[:n_logged].copy())
            self.event_log_truncated |= n_logged >= evlog.shape[0]
        return period_stats(row)

    def trajectory(self) -> dict[str, np.ndarray]:
        """Dense samples recorded so far (needs ``record_dt_s``), one array per field."""
        width = self._batch.record_width
        data = np.concatenate(self._samples) if self._samples else np.zeros((0, width))
        names = self._batch.record_names
        return {name: data[:, k].copy() for k, name in enumerate(names)}

    def events(self) -> np.ndarray:
        """Logged events (needs ``log_events``): columns t_s, kind, mode_after, foot_y_m,
        foot_z_m; kinds are ``kernels.EV_*`` (0 touchdown, 1 boundary ahead, 2 behind,
        3 lift-off, 4/5 friction cone, 6 slip stop, 7 release from a step face, 8 over
        the top of a step face); mode_after is 0 flight, 1 stick, 2 slip, 3 wall."""
        return np.concatenate(self._events) if self._events else np.zeros((0, K.NLOG))

    def cycles(self) -> np.ndarray:
        """Per-cycle records: columns t_s, apex_m, clearance_m, impacts, airborne_s."""
        return np.concatenate(self._cycles) if self._cycles else np.zeros((0, K.NCYC))


def simulate(
    robot: str | Robot | SagittalRobot = "table2",
    frequency_hz: float = 2.0,
    voltage_v: float = 160.0,
    duration_s: float = 3.0,
    *,
    seed: int | None = None,
    spread: float | None = None,
    terrain: Terrain | None = None,
    integrator: str = "exact",
    rk4_step_s: float | None = None,
    record: bool = False,
    record_dt_s: float | None = None,
    diagnostics: bool = False,
    max_events: int = DEFAULT_MAX_EVENTS,
) -> SimulationResult:
    """Simulate constant excitation from rest and summarise it.

    Metrics are over whole forcing periods after a transient of max(2 periods, 0.2 s)
    (docs/model.md Sec. 10); ``energy_j`` is the charging energy of the whole run. ``seed`` draws
    a fabrication realisation (5 % sd on stiffness and damping by default); ``None``
    simulates the nominal robot. ``record`` keeps a dense trajectory (every
    ``record_dt_s``, default 1/50 of the forcing period capped at 0.2 ms).
    """
    base = get_robot(robot)
    f = check.in_range("frequency_hz", frequency_hz, 0.0, MAX_FREQUENCY_HZ, "Hz", low_open=True)
    check.in_range("voltage_v", voltage_v, 0.0, base.max_voltage_v, "V")
    total = check.in_range("duration_s", duration_s, 0.0, MAX_DURATION_S, "s", low_open=True)
    transient, window = averaging_window(f, total)
    rec_dt = None
    if record:
        rec_dt = record_dt_s if record_dt_s is not None else min(1.0 / (50.0 * f), 2e-4)
    sim = Simulator(
        base,
        terrain,
        integrator=integrator,
        rk4_step_s=rk4_step_s,
        seed=seed,
        spread=spread,
        diagnostics=diagnostics,
        record_dt_s=rec_dt,
        max_events=max_events,
    )
    first = sim.advance(f, voltage_v, transient)
    n_cycles_before = sim.cycles().shape[0]
    win = sim.advance(f, voltage_v, window)
    rest = total - transient - window
    energy = first.energy_j + win.energy_j
    if rest > 1e-12:
        energy += sim.advance(f, voltage_v, rest).energy_j
    raw = win.raw
    measured = window_metrics(raw, sim.robot)
    speed = float(measured.speed_mps)
    power = float(measured.power_w)
    cycles = sim.cycles()[n_cycles_before : n_cycles_before + win.n_cycles]
    traj = sim.trajectory() if record else None
    max_speed = float("nan")
    if traj is not None and traj["t_s"].size:
        in_win = (traj["t_s"] >= transient) & (traj["t_s"] <= transient + window)
        if np.any(in_win):
            max_speed = float(np.max(traj["vy_mps"][in_win]))
    return SimulationResult(
        robot=sim.robot,
        frequency_hz=f,
        voltage_v=float(voltage_v),
        duration_s=total,
        transient_s=transient,
        window_s=window,
        mean_speed_mps=speed,
        max_speed_mps=max_speed,
        jump_height_m=float(measured.jump_m),
        max_com_height_m=win.max_com_height_m,
        max_foot_height_m=win.max_foot_height_m,
        mean_clearance_m=float(measured.clearance_m),
        energy_j=energy,
        window_energy_j=win.energy_j,
        power_w=power,
        cost_of_transport=float(measured.eta),
        gait=win.gait,
        n_impacts=win.n_impacts,
        n_cycles=win.n_cycles,
        airborne_fraction=win.airborne_time_s / window,
        window_stats=raw,
        cycles=cycles,
        trajectory=traj,
    )
