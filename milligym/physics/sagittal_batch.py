"""N sagittal robots (leg modules and pitch) advanced together by the sagittal kernel.

Same API and statistics as :class:`~milligym.physics.batch.BatchSimulator` (which returns
an instance of this class when given :class:`~milligym.physics.sagittal.SagittalRobot`
lanes): ``advance()`` fills the shared ``S_*`` columns with the same meaning (progress =
CoM y displacement, COM_MAX above the standing height, FOOT_MAX = highest foot, AIRBORNE
= time with every contact off, energy over all modules' PZTs, cycles, apex statistics,
the hop criterion's UP_REST/DOWN_REST) plus the sagittal columns (``S_TUMBLED``,
``S_TUMBLE_T``, ``S_NOFOOT_T``, ``S_FOOTUP_T``, ``S_PITCH_MAX``, per-module impacts and
lock-in sensing). A lane that tumbles stops: status stays OK, ``tumbled()`` is True and
every later call is a no-op for it (zero progress and energy).

Configuration tables are built lazily (only the contact configurations a lane visits)
and shared by lanes running the same (robot, surface) pair. Only flat terrain (one
segment, any height) is supported for sagittal robots.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from milligym import _checks as check
from milligym.physics import kernels as K
from milligym.physics.jit import first_call_notice
from milligym.physics.lane_state import LaneStateCopies
from milligym.physics.sagittal import SagittalRobot
from milligym.physics.sagittal_tables import SagittalTables, config_code
from milligym.physics.status import STATUS_TEXT, SimulationError, check_drive
from milligym.physics.terrain import Surface, Terrain

SAG_INTEGRATORS = ("exact", "rk4", "rk4_exact")
RECORD_NAMES = (
    "t_s",
    "y_m",
    "z_m",
    "pitch_rad",
    "vy_mps",
    "vz_mps",
    "pitch_rate_radps",
    "drive_v",
    "config",
) + tuple(f"foot{k + 1}_{axis}_m" for k in range(4) for axis in ("y", "z"))


def _flat_surface(robot: SagittalRobot, terrain: Terrain) -> tuple[Surface, float]:
    if not terrain.is_level:
        raise ValueError(
            f"robot {robot.name!r} is a SagittalRobot: only flat terrain (one segment) is "
            f"supported for leg-module robots, got a terrain with {terrain.n_segments} segments"
        )
    return terrain.surfaces[terrain.surface_index[0]], float(terrain.height_m[0])


class SagittalBatchSimulator(LaneStateCopies):
    """``N`` sagittal robots on flat ground, advanced period by period.

    Args: as :class:`~milligym.physics.batch.BatchSimulator`; ``integrator`` is
    ``"exact"`` (event-driven closed form, linearised pitch kinematics), ``"rk4"`` (fixed
    steps, same linearised model) or ``"rk4_exact"`` (fixed steps with the exact rotation
    R(theta): the reference that measures the linearisation error). ``sensing`` fills the
    per-module lock-in columns (``S_SENSE_*``; exact piece integrals, costly: off by
    default); ``diagnostics`` the energy columns.
    """

    def __init__(
        self,
        robots: Sequence[SagittalRobot],
        terrains: Sequence[Terrain] | Terrain | None = None,
        *,
        integrator: str = "exact",
        rk4_step_s: float | None = None,
        max_events: int = 20000,
        diagnostics: bool = False,
        parallel: bool = True,
        max_surfaces: int | None = None,
        max_segments: int | None = None,
        max_dim: int | None = None,
        sensing: bool = False,
    ) -> None:
        resolved = list(robots)
        if not resolved or not all(isinstance(r, SagittalRobot) for r in resolved):
            raise TypeError("robots must be a non-empty sequence of SagittalRobot")
        n = len(resolved)
        if terrains is None:
            lane_terrains = [Terrain.flat(r.surface) for r in resolved]
        elif isinstance(terrains, Terrain):
            lane_terrains = [terrains] * n
        else:
            lane_terrains = list(terrains)
            if len(lane_terrains) != n or not all(isinstance(t, Terrain) for t in lane_terrains):
                raise ValueError(f"terrains must be one Terrain per robot ({n}), got {terrains!r}")
        self.integrator = check.choice("integrator", integrator, SAG_INTEGRATORS)
        self.parallel = bool(parallel)
        self.robots = resolved
        self.terrains = lane_terrains
        self._pair_index: dict[tuple[SagittalRobot, Surface], int] = {}
        self._free_pairs: list[int] = []
        pairs = []
        lane_pair = []
        self._ground = np.zeros(n)
        for lane, (robot, terrain) in enumerate(zip(resolved, lane_terrains)):
            surface, height = _flat_surface(robot, terrain)
            self._ground[lane] = height
            key = (robot, surface)
            if key not in self._pair_index:
                self._pair_index[key] = len(pairs)
                pairs.append(key)
            lane_pair.append(self._pair_index[key])
        self._tables = SagittalTables(pairs)
        self._lane_pair = np.array(lane_pair, np.int64)
        opts = np.zeros(K.NOPT)
        opts[K.O_INTEGRATOR] = float(SAG_INTEGRATORS.index(self.integrator))
        if rk4_step_s is None:
            rk4_step_s = 1.0 / (max(r.max_frequency_hz for r in resolved) * 200.0)
        opts[K.O_RK4_STEP] = check.positive("rk4_step_s", rk4_step_s, "s")
        opts[K.O_MAX_EVENTS] = check.integer("max_events", max_events, 1, 10**9)
        # bit 0: energy bookkeeping, bit 1: per-module lock-in sensing columns
        opts[K.O_DIAGNOSTICS] = (1.0 if diagnostics else 0.0) + (2.0 if sensing else 0.0)
        self._opts = opts
        self.x = np.zeros((n, K.SG_NX))
        self.ix = np.zeros((n, K.SG_NI), np.int64)
        self.stats = np.zeros((n, K.NSTAT))
        self.status = np.zeros(n, np.int64)
        self._ws = np.zeros((n, K.SG_NWS, K.SG_W))
        self._wm = np.zeros((n, K.SG_NWM, K.SG_NR, K.SG_W))
        self._we = np.zeros((n, K.SG_NFN, K.SG_W))
        self._wc = np.zeros((n, K.SG_NWC, K.SG_W), np.complex128)
        self._wi = np.zeros((n, K.SG_NWI, K.SG_W), np.int64)
        self._no_rec = np.zeros((0, K.SG_NREC))
        self._no_cyc = np.zeros((0, K.NCYC))
        self._no_log = np.zeros((0, K.NLOG))
        self.reset()

    record_width = K.SG_NREC
    record_names = RECORD_NAMES
    lane_kind = "sagittal"

    @property
    def n_lanes(self) -> int:
        return self.x.shape[0]

    @property
    def n_configurations_built(self) -> int:
        """Configuration tables built so far (all pairs)."""
        return self._tables.n_built

    def _pair_for(self, lane: int, robot: SagittalRobot, terrain: Terrain) -> tuple[int, float]:
        """The table of (robot, surface) for ``lane``: an existing one, else a free table
        rebuilt in place (the lane's own when no other lane uses it), else a new one. An
        env draws a new realisation every episode: tables must not pile up."""
        surface, height = _flat_surface(robot, terrain)
        key = (robot, surface)
        old = int(self._lane_pair[lane])
        sole_user = np.count_nonzero(self._lane_pair == old) == 1
        if key in self._pair_index:
            pair = self._pair_index[key]
            if pair != old and sole_user:
                self._free_pair(old)
            return pair, height
        if sole_user:
            self._free_pair(old)
        if self._free_pairs:
            pair = self._free_pairs.pop()
            self._tables.replace_pair(pair, robot, surface)
        else:
            pair = self._tables.add_pair(robot, surface)
        self._pair_index[key] = pair
        return pair, height

    def _free_pair(self, pair: int) -> None:
        """Table ``pair`` is used by no lane any more: it is rebuilt for the next new pair."""
        del self._pair_index[self._tables.pairs[pair]]
        self._free_pairs.append(pair)

    def set_lane(
        self, lane: int, robot: SagittalRobot | None = None, terrain: Terrain | None = None
    ) -> None:
        """Replace a lane's robot and/or terrain (state is not reset)."""
        if robot is not None:
            if not isinstance(robot, SagittalRobot):
                raise TypeError(
                    f"lane {lane} holds sagittal robots; got {robot!r}: a batch holds either "
                    "symmetric Robot lanes or SagittalRobot lanes"
                )
            self.robots[lane] = robot
        if terrain is not None:
            self.terrains[lane] = terrain
        pair, height = self._pair_for(lane, self.robots[lane], self.terrains[lane])
        self._lane_pair[lane] = pair
        self._ground[lane] = height
        self.ix[lane, K.IS_ROBOT] = pair
        self.x[lane, K.XS_GROUND] = height

    def reset(
        self, lanes: Sequence[int] | np.ndarray | None = None, foot_y_m: float | np.ndarray = 0.0
    ) -> None:
        """Put lanes (default all) at rest, level, every foot on the ground, at the
        zero-voltage equilibrium; the foot of the module nearest the CoM at ``foot_y_m``."""
        idx = np.arange(self.n_lanes) if lanes is None else np.asarray(lanes, dtype=np.int64)
        foot = np.broadcast_to(np.asarray(foot_y_m, dtype=float), idx.shape)
        for lane, y_foot in zip(idx, foot):
            self._reset_lane(int(lane), float(y_foot))

    def _reset_lane(self, lane: int, foot_y_m: float) -> None:
        robot = self.robots[lane]
        pair = int(self._lane_pair[lane])
        ground = float(self._ground[lane])
        n_c = len(robot.modules) + len(robot.points)
        modes = [K.CM_STICK if c < robot.n_modules else K.CM_OFF for c in range(n_c)]
        code = config_code(modes)
        self._tables.ensure(pair, code)
        arrays = self._tables.arrays
        s = int(np.flatnonzero(arrays.ccode[pair, : arrays.cn[pair]] == code)[0])
        nq = robot.n_coordinates
        nearest = min(range(robot.n_modules), key=lambda k: abs(robot.modules[k].position_m))
        q = np.zeros(nq)
        q[0] = foot_y_m - robot.modules[nearest].position_m
        q[1] = ground + robot.standing_height_m
        rr = int(arrays.cint[pair, s, K.CI_R])
        dd = 2 * rr
        u = arrays.cU[pair, s, :nq, :nq]
        rho = u[:, rr:].T @ q
        z0 = np.concatenate([u[:, :rr].T @ q, np.zeros(rr)])
        b = arrays.cB[pair, s, 0, :dd] + arrays.cB[pair, s, 2 : 2 + nq - rr, :dd].T @ rho
        weq = -arrays.cAD[pair, s, :dd, :dd] @ b
        z_eq = arrays.cPN[pair, s, :dd, :dd] @ z0 + weq
        q_eq = u[:, :rr] @ z_eq[:rr] + u[:, rr:] @ rho
        x, ix = self.x, self.ix
        x[lane] = 0.0
        ix[lane] = 0
        x[lane, K.XS_Q : K.XS_Q + nq] = q_eq
        x[lane, K.XS_GROUND] = ground
        x[lane, K.XS_CYC_APEX] = -1e300
        x[lane, K.XS_CYC_FOOT] = -1e300
        x[lane, K.XS_TUMBLE_T] = -1.0
        ix[lane, K.IS_ROBOT] = pair
        ix[lane, K.IS_CODE] = code
        ix[lane, K.IS_NEED] = -1

    # ------------------------------------------------------------------ state copies
    def _keep_lane_fields(self, lanes: np.ndarray) -> None:
        """A copied state names the table and ground of the lane it came from (another
        simulator's numbering, for a snapshot): lanes keep their own."""
        self.ix[lanes, K.IS_ROBOT] = self._lane_pair[lanes]
        self.x[lanes, K.XS_GROUND] = self._ground[lanes]

    def copy_lane(self, source: int, lanes: Sequence[int] | np.ndarray) -> None:
        """Give ``lanes`` the robot and terrain of lane ``source`` (the same shared
        table); their states are not touched."""
        idx = np.atleast_1d(np.asarray(lanes, dtype=np.int64))
        left = set(self._lane_pair[idx].tolist()) - {int(self._lane_pair[source])}
        self._lane_pair[idx] = self._lane_pair[source]
        for pair in left:
            if not np.any(self._lane_pair == pair):
                self._free_pair(pair)
        self._ground[idx] = self._ground[source]
        self._keep_lane_fields(idx)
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

        Same arguments as :meth:`BatchSimulator.advance`; ``record`` has
        ``record_width`` columns named by ``record_names``.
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
        kernel = K.sag_advance_batch if (self.parallel and n > 1) else K.sag_advance_serial
        run = np.ones(n, np.int64)
        self.ix[:, K.IS_STARTED] = 0
        while True:
            with first_call_notice(kernel.__name__):
                kernel(
                    self._tables.arrays,
                    self.x,
                    self.ix,
                    run,
                    f,
                    v,
                    dt,
                    self.stats,
                    self.status,
                    self._no_rec if record is None else record,
                    self._no_cyc if cycles is None else cycles,
                    self._no_log if events is None else events,
                    opts,
                    self._ws,
                    self._wm,
                    self._we,
                    self._wc,
                    self._wi,
                )
            need = self.status == K.SG_NEED_CONFIG
            if not np.any(need):
                break
            for lane in np.flatnonzero(need):
                self._tables.ensure(int(self.ix[lane, K.IS_ROBOT]), int(self.ix[lane, K.IS_NEED]))
            # built: the request is no part of the lane's state (snapshots compare equal
            # whether or not a run had to wait for a table)
            self.ix[need, K.IS_NEED] = -1
            run = need.astype(np.int64)
            self.status[need] = K.OK
        if check:
            self.raise_for_status()
        return self.stats

    def raise_for_status(self) -> None:
        bad = np.flatnonzero(self.status != K.OK)
        if bad.size:
            lane = int(bad[0])
            raise SimulationError(self.error_message(lane), self.lane_state(lane))

    def error_message(self, lane: int) -> str:
        text = STATUS_TEXT.get(int(self.status[lane]), "unknown error")
        return f"lane {lane} (robot {self.robots[lane].name!r}): {text}"

    # ---------------------------------------------------------------- accessors
    def lane_state(self, lane: int) -> dict[str, object]:
        """Readable snapshot of one lane's state (SI units)."""
        nq = self.robots[lane].n_coordinates
        x = self.x[lane]
        return {
            "t_s": float(x[K.XS_T]),
            "y_m": float(x[K.XS_Q]),
            "z_m": float(x[K.XS_Q + 1]),
            "pitch_rad": float(x[K.XS_Q + 2]),
            "vy_mps": float(x[K.XS_QD]),
            "vz_mps": float(x[K.XS_QD + 1]),
            "q_m": x[K.XS_Q + 3 : K.XS_Q + nq].tolist(),
            "qd_mps": x[K.XS_QD + 3 : K.XS_QD + nq].tolist(),
            "config": int(self.ix[lane, K.IS_CODE]),
            "tumbled": bool(self.ix[lane, K.IS_TUMBLED]),
            "drive_v": float(x[K.XS_VCMD]),
        }

    def time_s(self) -> np.ndarray:
        """Simulated time of every lane (s)."""
        return self.x[:, K.XS_T].copy()

    def com_y_m(self) -> np.ndarray:
        """CoM y of every lane (m)."""
        return self.x[:, K.XS_Q].copy()

    def com_position_m(self) -> np.ndarray:
        """(y, z) of every lane's centre of mass, ``(N, 2)`` (m; z absolute, a copy)."""
        return self.x[:, [K.XS_Q, K.XS_Q + 1]].copy()

    def foot_position_m(self, lane: int) -> tuple[float, float]:
        """(y, z) of lane ``lane``'s foremost foot (m), the one that meets an obstacle."""
        feet = self.foot_positions_m()[lane, : self.robots[lane].n_modules]
        front = int(np.argmax(feet[:, 0]))
        return float(feet[front, 0]), float(feet[front, 1])

    def surface_under_foot(self, lane: int) -> Surface:
        """The surface lane ``lane`` stands on (flat terrain: one surface)."""
        return self.surface_under_feet()[lane]

    def com_z_m(self) -> np.ndarray:
        """CoM height of every lane above its ground (m)."""
        return self.x[:, K.XS_Q + 1] - self._ground

    def pitch_rad(self) -> np.ndarray:
        """Body pitch of every lane (rad, nose up positive)."""
        return self.x[:, K.XS_Q + 2].copy()

    def tumbled(self) -> np.ndarray:
        """True for lanes that have tumbled (they no longer move)."""
        return self.ix[:, K.IS_TUMBLED] == 1

    def contact_positions_m(self) -> np.ndarray:
        """(N, SG_NC, 2) positions (y, z) of every contact point (feet first) (m)."""
        out = np.zeros((self.n_lanes, K.SG_NC, 2))
        exact = self.integrator == "rk4_exact"
        K.sag_contact_positions(self._tables.arrays, self.x, self.ix, exact, out, self._ws[0])
        return out

    def foot_positions_m(self) -> np.ndarray:
        """(N, K_max, 2) foot positions (y, z) per module (m); NaN past a lane's modules."""
        k_max = max(r.n_modules for r in self.robots)
        pos = self.contact_positions_m()[:, :k_max]
        for lane, robot in enumerate(self.robots):
            pos[lane, robot.n_modules :] = np.nan
        return pos

    def surface_under_feet(self) -> list[Surface]:
        """The surface each lane stands on (flat terrain: one per lane)."""
        return [_flat_surface(r, t)[0] for r, t in zip(self.robots, self.terrains)]

    def mechanical_energy_j(self) -> np.ndarray:
        """Kinetic + elastic + gravitational energy (J) of every lane (gravity from z = 0)."""
        out = np.zeros(self.n_lanes)
        K.sag_mechanical_energy(self._tables.arrays, self.x, self.ix, out)
        return out

    def set_flight_state(
        self,
        lane: int,
        *,
        z_m: float,
        vz_mps: float = 0.0,
        vy_mps: float = 0.0,
        y_m: float | None = None,
        pitch_rad: float = 0.0,
        pitch_rate_radps: float = 0.0,
    ) -> None:
        """Put a lane in flight: CoM height z_m (m) above its ground, velocities (m/s,
        rad/s), leg deflections kept and at rest. Every contact must be above the ground."""
        x = self.x[lane]
        nq = self.robots[lane].n_coordinates
        if y_m is not None:
            x[K.XS_Q] = check.real_number("y_m", y_m)
        x[K.XS_Q + 1] = self._ground[lane] + check.real_number("z_m", z_m)
        x[K.XS_Q + 2] = check.real_number("pitch_rad", pitch_rad)
        x[K.XS_QD : K.XS_QD + nq] = 0.0
        x[K.XS_QD] = check.real_number("vy_mps", vy_mps)
        x[K.XS_QD + 1] = check.real_number("vz_mps", vz_mps)
        x[K.XS_QD + 2] = check.real_number("pitch_rate_radps", pitch_rate_radps)
        if self.robots[lane].pitch_locked:
            x[K.XS_Q + 2] = 0.0
            x[K.XS_QD + 2] = 0.0
        self.ix[lane, K.IS_CODE] = 0
        low = np.nanmin(self.contact_positions_m()[lane, : self._n_contacts(lane), 1])
        if low <= self._ground[lane]:
            raise ValueError(
                f"z_m={z_m:g} puts a contact point at {low - self._ground[lane]:g} m, at or "
                "below the ground; allowed: every contact above it"
            )

    def _n_contacts(self, lane: int) -> int:
        robot = self.robots[lane]
        return robot.n_modules + len(robot.points)
