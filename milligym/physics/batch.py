"""N independent robots advanced together by one call of the batched kernel.

Each lane has its own robot (parameters), terrain, state, frequency, voltage and
duration. With ``parallel=True`` the lanes are spread over numba's threads (``prange``);
otherwise one thread runs them in order. Both run the same per-lane code, so a lane gives
bit-identical results either way and equals a one-lane run with the same inputs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from milligym import _checks as check
from milligym.physics import kernels as K
from milligym.physics.jit import first_call_notice
from milligym.physics.lane_state import LaneState, LaneStateCopies  # noqa: F401 (re-exported)
from milligym.physics.presets import get_robot
from milligym.physics.robot import Robot
from milligym.physics.status import (  # noqa: F401  (re-exported)
    MAX_DURATION_S,
    MAX_FREQUENCY_HZ,
    STATUS_TEXT,
    SimulationError,
    check_drive,
)
from milligym.physics.tables import (
    PHASE_STICK,
    GroundArrays,
    LaneTables,
    allocate_tables,
    allocate_work,
    fill_ground,
    fill_lane,
    ground_arrays,
    internal_dim,
)
from milligym.physics.terrain import Surface, Terrain

INTEGRATORS = ("exact", "rk4")
DEFAULT_MAX_EVENTS = 20000


def check_contact_model(robot: Robot, terrain: Terrain) -> None:
    """Refuse robot/terrain combinations whose contact problem is ill-posed."""
    if len(robot.modes) > 1:
        for surface in terrain.surfaces:
            if math.isinf(surface.friction):
                raise ValueError(
                    f"robot {robot.name!r} has {len(robot.modes)} leg modes and surface "
                    f"{surface.name!r} has friction=inf: with more than one mode the no-slip "
                    "stance can demand a tensile normal force at lift-off (Painleve-type "
                    "inconsistency). Allowed: a finite friction coefficient"
                )


def make_options(
    integrator: str = "exact",
    rk4_step_s: float | None = None,
    max_events: int = DEFAULT_MAX_EVENTS,
    diagnostics: bool = False,
    robots: Sequence[Robot] = (),
) -> np.ndarray:
    """The kernel's option vector (dense recording is set per call)."""
    check.choice("integrator", integrator, INTEGRATORS)
    opts = np.zeros(K.NOPT)
    opts[K.O_INTEGRATOR] = 1.0 if integrator == "rk4" else 0.0
    if rk4_step_s is None:
        f_max = max((m.natural_frequency_hz for r in robots for m in r.modes), default=1000.0)
        rk4_step_s = 1.0 / (f_max * 200.0)
    opts[K.O_RK4_STEP] = check.positive("rk4_step_s", rk4_step_s, "s")
    opts[K.O_MAX_EVENTS] = check.integer("max_events", max_events, 1, 10**9)
    opts[K.O_DIAGNOSTICS] = 1.0 if diagnostics else 0.0
    return opts


def lane_state(x: np.ndarray, ix: np.ndarray, lane: int) -> dict[str, object]:
    """Readable snapshot of one lane's state (SI units)."""
    return {
        "t_s": float(x[lane, K.X_T]),
        "y_m": float(x[lane, K.X_Y]),
        "z_m": float(x[lane, K.X_Z]),
        "vy_mps": float(x[lane, K.X_VY]),
        "vz_mps": float(x[lane, K.X_VZ]),
        "q_m": x[lane, K.X_Q : K.X_Q + K.NM].tolist(),
        "qd_mps": x[lane, K.X_QD : K.X_QD + K.NM].tolist(),
        "mode": ("flight", "stick", "slip", "wall")[int(ix[lane, K.I_MODE])],
        "slip_sign": int(ix[lane, K.I_SLIP]),
        "segment": int(ix[lane, K.I_SEG]),
        "drive_v": float(x[lane, K.X_VCMD]),
    }


class BatchSimulator(LaneStateCopies):
    """``N`` robots on ``N`` terrains, advanced period by period.

    Args:
        robots: one preset name or :class:`Robot` per lane.
        terrains: one :class:`Terrain` per lane, a single terrain for all, or ``None``
            (flat ground of each robot's own surface).
        integrator: ``"exact"`` or ``"rk4"``; ``rk4_step_s`` sets the RK4 step (s).
        max_events: events allowed in one half period before :class:`SimulationError`.
        diagnostics: keep the energy bookkeeping columns of the statistics.
        parallel: spread lanes over numba's threads.
        max_surfaces, max_segments: capacity for terrains set later with
            :meth:`set_lane` (defaults: what the initial terrains need).
    """

    def __new__(cls, robots: Sequence[str | Robot] | None = None, *args: object, **kwargs: object):
        # sagittal robots (leg modules, pitch) run on the sagittal kernel; a batch holds
        # one kind only (their state layouts and tables differ). Unpickling calls
        # __new__ without arguments.
        if cls is BatchSimulator and robots is not None:
            from milligym.physics.sagittal import SagittalRobot
            from milligym.physics.sagittal_batch import SagittalBatchSimulator

            kinds = {isinstance(get_robot(r), SagittalRobot) for r in robots}
            if len(kinds) > 1:
                raise ValueError(
                    "a batch holds either symmetric Robot lanes or SagittalRobot lanes, not "
                    "both; split the robots into one BatchSimulator per kind"
                )
            if kinds == {True}:
                sim = object.__new__(SagittalBatchSimulator)
                sim.__init__([get_robot(r) for r in robots], *args, **kwargs)
                return sim
        return super().__new__(cls)

    def __init__(
        self,
        robots: Sequence[str | Robot],
        terrains: Sequence[Terrain] | Terrain | None = None,
        *,
        integrator: str = "exact",
        rk4_step_s: float | None = None,
        max_events: int = DEFAULT_MAX_EVENTS,
        diagnostics: bool = False,
        parallel: bool = True,
        max_surfaces: int | None = None,
        max_segments: int | None = None,
        max_dim: int | None = None,
    ) -> None:
        resolved = [get_robot(r) for r in robots]
        if not resolved:
            raise ValueError("robots must hold at least one robot")
        n = len(resolved)
        if terrains is None:
            lane_terrains = [Terrain.flat(r.surface) for r in resolved]
        elif isinstance(terrains, Terrain):
            lane_terrains = [terrains] * n
        else:
            lane_terrains = list(terrains)
            if len(lane_terrains) != n or not all(isinstance(t, Terrain) for t in lane_terrains):
                raise ValueError(f"terrains must be one Terrain per robot ({n}), got {terrains!r}")
        for robot, terrain in zip(resolved, lane_terrains):
            check_contact_model(robot, terrain)
        self.integrator = check.choice("integrator", integrator, INTEGRATORS)
        self.parallel = bool(parallel)
        self.robots = resolved
        self.terrains = lane_terrains
        dim = max([internal_dim(r) for r in resolved] + [max_dim or 0])
        n_surf = max([len(t.surfaces) for t in lane_terrains] + [max_surfaces or 0])
        self._tables: LaneTables = allocate_tables(n, dim, n_surf)
        for lane, (robot, terrain) in enumerate(zip(resolved, lane_terrains)):
            fill_lane(self._tables, lane, robot, terrain.surfaces)
        self._ground: GroundArrays = ground_arrays(lane_terrains, max_segments)
        self._opts = make_options(integrator, rk4_step_s, max_events, diagnostics, resolved)
        self._work = allocate_work(n, self._tables)
        self.x = np.zeros((n, K.NX))
        self.ix = np.zeros((n, K.NI), np.int64)
        self.stats = np.zeros((n, K.NSTAT))
        self.status = np.zeros(n, np.int64)
        self._no_rec = np.zeros((0, K.NREC))
        self._no_cyc = np.zeros((0, K.NCYC))
        self._no_log = np.zeros((0, K.NLOG))
        self.reset()

    @property
    def n_lanes(self) -> int:
        return self.x.shape[0]

    def set_lane(
        self, lane: int, robot: str | Robot | None = None, terrain: Terrain | None = None
    ) -> None:
        """Replace a lane's robot and/or terrain (state is not reset)."""
        if robot is not None:
            self.robots[lane] = get_robot(robot)
        if terrain is not None:
            self.terrains[lane] = terrain
        check_contact_model(self.robots[lane], self.terrains[lane])
        fill_lane(self._tables, lane, self.robots[lane], self.terrains[lane].surfaces)
        fill_ground(self._ground, lane, self.terrains[lane])

    def reset(
        self, lanes: Sequence[int] | np.ndarray | None = None, foot_y_m: float | np.ndarray = 0.0
    ) -> None:
        """Put lanes (default all) at rest at the zero-voltage stance equilibrium."""
        idx = np.arange(self.n_lanes) if lanes is None else np.asarray(lanes, dtype=np.int64)
        foot = np.broadcast_to(np.asarray(foot_y_m, dtype=float), idx.shape)
        for lane, y_foot in zip(idx, foot):
            self._reset_lane(int(lane), float(y_foot))

    def _reset_lane(self, lane: int, foot_y_m: float) -> None:
        tables, ground, x, ix = self._tables, self._ground, self.x, self.ix
        n = int(tables.counts[lane, K.C_NMODES])
        d = int(tables.counts[lane, K.C_DIM])
        x[lane] = 0.0
        ix[lane] = 0
        weq = tables.phases[lane, PHASE_STICK, K.PH_WEQ0, :d]
        n_seg = int(ground.layout[lane, K.GL_NSEG])
        k_seg = int(
            np.searchsorted(ground.profile[lane, K.G_START, 1:n_seg], foot_y_m, side="right")
        )
        h = ground.profile[lane, K.G_HEIGHT, k_seg]
        x[lane, K.X_Q : K.X_Q + n] = weq[:n]
        x[lane, K.X_YF] = foot_y_m
        x[lane, K.X_Y] = foot_y_m + float(tables.modes[lane, K.M_EY, :n] @ weq[:n])
        x[lane, K.X_Z] = h + float(tables.modes[lane, K.M_EZ, :n] @ weq[:n])
        x[lane, K.X_CYC_APEX] = -1e300
        x[lane, K.X_CYC_FOOT] = -1e300
        ix[lane, K.I_MODE] = K.STICK
        ix[lane, K.I_SLIP] = 1
        ix[lane, K.I_SEG] = k_seg

    def copy_lane(self, source: int, lanes: Sequence[int] | np.ndarray) -> None:
        """Give ``lanes`` the robot and terrain of lane ``source`` (table rows copied, no
        recomputation); their states are not touched."""
        idx = np.atleast_1d(np.asarray(lanes, dtype=np.int64))
        for table in (*self._tables, *self._ground):
            table[idx] = table[source]
        for lane in idx:
            self.robots[int(lane)] = self.robots[source]
            self.terrains[int(lane)] = self.terrains[source]

    def check_drive(
        self, frequency_hz: np.ndarray, voltage_v: np.ndarray, duration_s: np.ndarray
    ) -> None:
        """Raise ``ValueError`` naming the first bad lane value."""
        check_drive(self.robots, frequency_hz, voltage_v, duration_s)

    def advance(
        self,
        frequency_hz,
        voltage_v,
        duration_s,
        *,
        check_inputs: bool = True,
        record: np.ndarray | None = None,
        record_dt_s: float = 0.0,
        record_t0_s: float = 0.0,
        cycles: np.ndarray | None = None,
        events: np.ndarray | None = None,
        check: bool = True,
    ) -> np.ndarray:
        """Advance every lane; returns the ``(N, NSTAT)`` statistics (a reused array).

        ``frequency_hz`` (Hz), ``voltage_v`` (V) and ``duration_s`` (s) are scalars or
        per-lane arrays. ``record``, ``cycles`` and ``events`` are optional lane-0 output
        buffers (dense samples every ``record_dt_s`` from ``record_t0_s``, per-cycle
        records, event log). ``check_inputs=False`` skips the drive checks
        (:func:`check_drive`) for callers that have done them. Raises
        :class:`SimulationError` if any lane fails, unless
        ``check=False``: then ``status`` (``kernels.OK`` or an error code per lane) tells
        which lanes failed; the others advanced normally.
        """
        n = self.n_lanes
        f = np.broadcast_to(np.asarray(frequency_hz, dtype=float), (n,)).copy()
        v = np.broadcast_to(np.asarray(voltage_v, dtype=float), (n,)).copy()
        dt = np.broadcast_to(np.asarray(duration_s, dtype=float), (n,)).copy()
        if check_inputs:
            self.check_drive(f, v, dt)
        opts = self._opts
        opts[K.O_REC_DT] = record_dt_s
        opts[K.O_REC_T0] = record_t0_s
        kernel = K.advance_batch if (self.parallel and n > 1) else K.advance_serial
        with first_call_notice(kernel.__name__):
            kernel(
                self._tables,
                self._ground,
                self.x,
                self.ix,
                f,
                v,
                dt,
                self.stats,
                self.status,
                self._no_rec if record is None else record,
                self._no_cyc if cycles is None else cycles,
                self._no_log if events is None else events,
                opts,
                *self._work,
            )
        if check:
            self.raise_for_status()
        return self.stats

    def raise_for_status(self) -> None:
        bad = np.flatnonzero(self.status != K.OK)
        if bad.size:
            lane = int(bad[0])
            raise SimulationError(self.error_message(lane), lane_state(self.x, self.ix, lane))

    def error_message(self, lane: int) -> str:
        text = STATUS_TEXT.get(int(self.status[lane]), "unknown error")
        return f"lane {lane} (robot {self.robots[lane].name!r}): {text}"

    record_width = K.NREC
    record_names = (
        "t_s",
        "y_m",
        "z_m",
        "vy_mps",
        "vz_mps",
        "foot_y_m",
        "foot_z_m",
        "mode",
        "pzt_v",
        "drive_v",
        "q1_m",
        "q2_m",
    )

    def lane_state(self, lane: int) -> dict[str, object]:
        """Readable snapshot of one lane's state (SI units)."""
        return lane_state(self.x, self.ix, lane)

    # ------------------------------------------------------------------ read-outs
    # The same read-outs on both batch simulators (this one and the sagittal one), so the
    # envs never read a kernel's state layout.
    def time_s(self) -> np.ndarray:
        """Simulated time of every lane (s; a copy)."""
        return self.x[:, K.X_T].copy()

    def com_y_m(self) -> np.ndarray:
        """CoM position along the course of every lane (m; a copy)."""
        return self.x[:, K.X_Y].copy()

    def com_position_m(self) -> np.ndarray:
        """(y, z) of every lane's centre of mass, ``(N, 2)`` (m; z absolute, a copy)."""
        return self.x[:, [K.X_Y, K.X_Z]].copy()

    def com_z_m(self) -> np.ndarray:
        """CoM height of every lane above the ground under its foot (m)."""
        h = self._ground.profile[np.arange(self.n_lanes), K.G_HEIGHT, self.ix[:, K.I_SEG]]
        return self.x[:, K.X_Z] - h

    def pitch_rad(self) -> np.ndarray:
        """Body pitch (rad): always 0 for the symmetric model."""
        return np.zeros(self.n_lanes)

    def tumbled(self) -> np.ndarray:
        """The symmetric model has no pitch and cannot tumble: all False."""
        return np.zeros(self.n_lanes, bool)

    def foot_position_m(self, lane: int) -> tuple[float, float]:
        """(y, z) of lane ``lane``'s foot (m): the CoM minus the leg's modal displacement."""
        n = int(self._tables.counts[lane, K.C_NMODES])
        x = self.x[lane]
        q = x[K.X_Q : K.X_Q + n]
        ey = self._tables.modes[lane, K.M_EY, :n]
        ez = self._tables.modes[lane, K.M_EZ, :n]
        return float(x[K.X_Y] - float(ey @ q)), float(x[K.X_Z] - float(ez @ q))

    def foot_positions_m(self) -> np.ndarray:
        """(N, 1, 2) foot position (y, z) of every lane (m; one collective foot)."""
        return np.array([[self.foot_position_m(lane)] for lane in range(self.n_lanes)])

    def surface_under_foot(self, lane: int) -> Surface:
        """The :class:`Surface` of the terrain segment lane ``lane``'s foot is over."""
        terrain = self.terrains[lane]
        return terrain.surfaces[terrain.surface_index[int(self.ix[lane, K.I_SEG])]]

    def surface_under_feet(self) -> list[Surface]:
        """The surface under every lane's foot."""
        return [self.surface_under_foot(lane) for lane in range(self.n_lanes)]

    def mechanical_energy_j(self) -> np.ndarray:
        """Kinetic + elastic + gravitational energy (J) of every lane."""
        t, x = self._tables, self.x
        vel = x[:, K.X_VY] ** 2 + x[:, K.X_VZ] ** 2
        mass = t.scalars[:, K.T_MASS]
        e = 0.5 * mass * vel + mass * t.scalars[:, K.T_GRAVITY] * x[:, K.X_Z]
        q = x[:, K.X_Q : K.X_Q + K.NM]
        qd = x[:, K.X_QD : K.X_QD + K.NM]
        e += np.sum(0.5 * t.modes[:, K.M_MASS] * qd**2 + 0.5 * t.modes[:, K.M_STIFF] * q**2, axis=1)
        return e
