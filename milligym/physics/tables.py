"""Compile robots and terrains into the plain arrays the numba kernels read.

Every contact phase of the model is a linear time-invariant ODE ``w' = A w + b0 + b1 V``
in the internal state ``w = (q_1..q_n, q'_1..q'_n[, u])`` (modal coordinates, their
rates and, with actuator lag, the PZT voltage ``u``), with the body either ballistic
(flight) or tied to ``w`` by the contact constraint. This module precomputes, per robot
and phase, ``A``, ``b0``, ``b1``, the equilibrium ``w_eq = weq0 + weq1 V`` and an
eigen-decomposition ``A = V diag(lambda) V^-1`` reduced to one eigenvalue of each complex
pair (weight 2) and each real eigenvalue (weight 1), so that

    w(t) = w_eq + sum_j weight_j Re(vec[:, j] a_j exp(lambda_j t)),  a = vinv (w0 - w_eq).

Phases: 0 flight, 1 stick (foot pinned), 2 wall (foot pressed against a step face), and
``3 + 2 s_idx + {0, 1}`` (``kernels.PHASE_SLIP0 = 3``) slip on surface ``s_idx`` with slip
sign +1 / -1 (only for surfaces of finite friction). Parameter sets whose contact
dynamics are ill-posed are refused here with a ``ValueError`` (Painleve-type slip mass
matrix, unstable or defective phases), before any simulation starts.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from milligym.physics import kernels as K
from milligym.physics.robot import Robot
from milligym.physics.sagittal import SagittalRobot, is_sagittal
from milligym.physics.terrain import Surface, Terrain

N_MODES_MAX = K.NM

PHASE_FLIGHT = 0
PHASE_STICK = 1


PHASE_WALL = K.PHASE_WALL


def slip_phase(surface_index: int, slip_sign: int) -> int:
    """Phase index of slip on ``surface_index`` with slip sign ``+1`` or ``-1``."""
    return K.PHASE_SLIP0 + 2 * surface_index + (0 if slip_sign > 0 else 1)


class LaneTables(NamedTuple):
    """Per-lane robot data for the kernels, packed into six arrays (leading lane axis N).

    The row constants that index them live in :mod:`milligym.physics.kernels` (``T_*``,
    ``M_*``, ``SF_*``, ``PH_*``, ``EG_*``, ``C_*``). Few arrays keep the jitted calls
    cheap: every array passed to a jitted helper costs argument copies and, with NRT,
    reference counting. Shapes use ``NM = N_MODES_MAX``, ``S`` surfaces, ``P = 3 + 2 S``
    phases and ``D`` the largest internal dimension in the batch. SI units.
    """

    scalars: np.ndarray  # (N, NSCALAR): M, g, v_stick, C, tau, rest coef, W, W^-1
    modes: np.ndarray  # (N, NMODEROW, NM): m, k, b, kappa, e_y, e_z, stance mass rows
    surfaces: np.ndarray  # (N, 3, S): CoR, stance friction, impact friction
    phases: np.ndarray  # (N, P, 7 + D, D): b0, b1, weq0, weq1, weight, |lambda|, foot amp, A
    eigen: np.ndarray  # (N, P, 1 + 2 D, D) complex: lambda, vec rows, vinv rows
    counts: np.ndarray  # (N, 4 + 2 P) int64: n_modes, dim, literal, n_surf, n_terms, ok


class GroundArrays(NamedTuple):
    """Per-lane terrain: ``K`` segments (padded), SI units."""

    profile: np.ndarray  # (N, 2, K): segment start (start[0] = -inf), height
    layout: np.ndarray  # (N, 1 + K) int64: n_seg, surface index of each segment


def internal_dim(robot: Robot | SagittalRobot) -> int | None:
    """The state dimension of a robot's lane tables (the ``max_dim`` of a simulator that
    will hold it); ``None`` for a leg-module robot, whose sagittal tables size themselves."""
    if is_sagittal(robot):
        return None
    return 2 * len(robot.modes) + (1 if robot.actuator_tau_s > 0.0 else 0)


def allocate_tables(n_lanes: int, dim: int, n_surfaces: int) -> LaneTables:
    """Zeroed tables for ``n_lanes`` lanes of internal dimension <= ``dim``."""
    p = K.PHASE_SLIP0 + 2 * n_surfaces
    return LaneTables(
        scalars=np.zeros((n_lanes, K.NSCALAR)),
        modes=np.zeros((n_lanes, K.NMODEROW, N_MODES_MAX)),
        surfaces=np.zeros((n_lanes, 3, n_surfaces)),
        phases=np.zeros((n_lanes, p, K.PH_A + dim, dim)),
        eigen=np.zeros((n_lanes, p, K.EG_VEC + 2 * dim, dim), np.complex128),
        counts=np.zeros((n_lanes, K.C_NTERMS + 2 * p), np.int64),
    )


def allocate_work(n_lanes: int, tables: LaneTables) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scratch arrays (float, complex, int) the kernels use instead of allocating."""
    width = max(tables.phases.shape[3], 4)
    return (
        np.zeros((n_lanes, K.NWORK, width)),
        np.zeros((n_lanes, K.NCWORK, width), np.complex128),
        np.zeros((n_lanes, K.MAX_FN), np.int64),
    )


def build_tables(robots: Sequence[Robot], surfaces: Sequence[Sequence[Surface]]) -> LaneTables:
    """Tables for a batch: lane ``i`` is ``robots[i]`` on ``surfaces[i]``."""
    if len(robots) != len(surfaces):
        raise ValueError(f"need one surface list per robot, got {len(robots)} and {len(surfaces)}")
    dim = max(internal_dim(r) for r in robots)
    n_surf = max(len(s) for s in surfaces)
    tables = allocate_tables(len(robots), dim, n_surf)
    for lane, (robot, lane_surfaces) in enumerate(zip(robots, surfaces)):
        fill_lane(tables, lane, robot, lane_surfaces)
    return tables


def fill_lane(tables: LaneTables, lane: int, robot: Robot, surfaces: Sequence[Surface]) -> None:
    """Write ``robot`` on ``surfaces`` into lane ``lane`` of existing ``tables``.

    A lane's rows depend only on the robot, its surfaces and the table shape, so they are
    computed once per distinct combination (:func:`_lane_rows`) and copied in: every
    ``simulate`` call and every simulator of the same robot builds the same tables.
    """
    d = internal_dim(robot)
    dim = tables.phases.shape[3]
    n_surf = tables.surfaces.shape[2]
    if d > dim:
        raise ValueError(f"robot needs internal dimension {d}, tables hold {dim}")
    if len(surfaces) > n_surf:
        raise ValueError(f"{len(surfaces)} surfaces given, tables hold {n_surf}")
    rows = _lane_rows(robot, tuple(surfaces), dim, n_surf)
    for table, row in zip(tables, rows):
        table[lane] = row[0]


@functools.lru_cache(maxsize=512)
def _lane_rows(robot: Robot, surfaces: tuple[Surface, ...], dim: int, n_surf: int) -> LaneTables:
    """One-lane tables of ``robot`` on ``surfaces`` (cached: callers only read them)."""
    tables = allocate_tables(1, dim, n_surf)
    _compute_lane(tables, 0, robot, surfaces)
    return tables


def _compute_lane(tables: LaneTables, lane: int, robot: Robot, surfaces: Sequence[Surface]) -> None:
    """Compute lane ``lane`` of ``tables`` (sized for the robot) for ``robot`` on ``surfaces``."""
    n = len(robot.modes)
    d = internal_dim(robot)
    dim = tables.phases.shape[3]
    n_phases = tables.phases.shape[1]
    big_m = robot.mass_kg
    g = robot.gravity_mps2
    m = np.array([mode.modal_mass_kg for mode in robot.modes])
    k = np.array([mode.stiffness_npm for mode in robot.modes])
    b = np.array([mode.damping_nspm for mode in robot.modes])
    kappa = np.array([mode.gain_npv for mode in robot.modes])
    ey = np.array([mode.direction[0] for mode in robot.modes])
    ez = np.array([mode.direction[1] for mode in robot.modes])
    tau = robot.actuator_tau_s
    stance = np.diag(m) + big_m * (np.outer(ey, ey) + np.outer(ez, ez))
    w_mat = np.eye(2) / big_m + sum(
        np.outer((ey[i], ez[i]), (ey[i], ez[i])) / m[i] for i in range(n)
    )

    t = tables
    t.scalars[lane] = 0.0
    t.scalars[lane, K.T_MASS] = big_m
    t.scalars[lane, K.T_GRAVITY] = g
    t.scalars[lane, K.T_V_STICK] = robot.resolved_plastic_speed_mps
    t.scalars[lane, K.T_CAPACITANCE] = robot.total_capacitance_f * robot.parasitic_factor
    t.scalars[lane, K.T_TAU] = tau
    t.scalars[lane, K.T_REST_COEF] = 0.5 * float(np.sum((2.0 * kappa) ** 2 / k))
    t.scalars[lane, K.T_W : K.T_W + 4] = w_mat.ravel()
    t.scalars[lane, K.T_WINV : K.T_WINV + 4] = np.linalg.inv(w_mat).ravel()
    t.modes[lane] = 0.0
    for row, values in (
        (K.M_MASS, m),
        (K.M_STIFF, k),
        (K.M_DAMP, b),
        (K.M_GAIN, kappa),
        (K.M_EY, ey),
        (K.M_EZ, ez),
    ):
        t.modes[lane, row, :n] = values
    t.modes[lane, K.M_STANCE : K.M_STANCE + n, :n] = stance
    t.surfaces[lane] = 0.0
    for s_idx, surface in enumerate(surfaces):
        t.surfaces[lane, K.SF_COR, s_idx] = surface.cor
        t.surfaces[lane, K.SF_MU, s_idx] = surface.friction
        t.surfaces[lane, K.SF_MU_IMP, s_idx] = surface.effective_impact_friction
    t.phases[lane] = 0.0
    t.eigen[lane] = 0.0
    t.counts[lane] = 0
    t.counts[lane, K.C_NMODES] = n
    t.counts[lane, K.C_DIM] = d
    t.counts[lane, K.C_LITERAL] = 1 if robot.energy_convention == "literal" else 0
    t.counts[lane, K.C_NSURF] = len(surfaces)

    # Mass matrix and the load vector c (gravity enters as -M g c) of every phase.
    phases: list[tuple[int, np.ndarray, np.ndarray, str]] = [
        (PHASE_FLIGHT, np.diag(m), np.zeros(n), "flight"),
        (PHASE_STICK, stance, ez.copy(), "stick stance"),
        # foot pressed against a vertical frictionless face: y_foot fixed, z free
        (PHASE_WALL, np.diag(m) + big_m * np.outer(ey, ey), np.zeros(n), "wall contact"),
    ]
    for s_idx, surface in enumerate(surfaces):
        mu = surface.friction
        if math.isinf(mu):
            continue
        for sign in (1, -1):
            a_vec = ez - sign * mu * ey
            slip_mass = np.diag(m) + big_m * np.outer(a_vec, ez)
            det_ratio = 1.0 + big_m * float(np.sum(a_vec * ez / m))
            if det_ratio <= 1e-9:
                raise ValueError(
                    f"robot {robot.name!r} on surface {surface.name!r} (friction={mu:g}): slip "
                    f"with sign {sign:+d} has a non-positive mass matrix determinant "
                    f"(1 + M sum a_i e_iz / m_i = {det_ratio:.3g}); this Painleve-type contact "
                    "is ill-posed. Allowed: friction below "
                    f"{_painleve_limit(big_m, m, ey, ez, sign):.3g} for this robot"
                )
            phases.append(
                (slip_phase(s_idx, sign), slip_mass, a_vec, f"slip{sign:+d} on {surface.name}")
            )

    # Every phase's state matrix first: the linear algebra then runs once over the stack of
    # phases (numpy's stacked inv / eig / cond apply the same LAPACK routine to each matrix,
    # so the tables are the same bits as phase by phase, at a fraction of the call cost).
    mass_inv = np.linalg.inv(np.stack([mass_matrix for _, mass_matrix, _, _ in phases]))
    a_all = np.zeros((len(phases), d, d))
    b0_all = np.zeros((len(phases), d))
    b1_all = np.zeros((len(phases), d))
    for (_, _, load, _), minv, a_mat, b0, b1 in zip(phases, mass_inv, a_all, b0_all, b1_all):
        a_mat[:n, n : 2 * n] = np.eye(n)
        a_mat[n : 2 * n, :n] = -minv @ np.diag(k)
        a_mat[n : 2 * n, n : 2 * n] = -minv @ np.diag(b)
        b0[n : 2 * n] = -minv @ (big_m * g * load)
        if tau > 0.0:
            a_mat[n : 2 * n, 2 * n] = minv @ kappa
            a_mat[2 * n, 2 * n] = -1.0 / tau
            b1[2 * n] = 1.0 / tau
        else:
            b1[n : 2 * n] = minv @ kappa
    lam_all, vec_all = np.linalg.eig(a_all)
    cond_all = np.linalg.cond(vec_all)
    keep_all = []
    for (p, _, _, label), lam, cond in zip(phases, lam_all, cond_all):
        # flight and stick are passive (damped) systems; slip may flutter (friction can
        # feed energy into the modes), which the kernels handle, so only those two
        # must be stable
        if p in (PHASE_FLIGHT, PHASE_STICK, PHASE_WALL) and np.max(lam.real) > 1e-9 * np.max(
            np.abs(lam)
        ):
            raise ValueError(
                f"robot {robot.name!r}: {label} dynamics are unstable (eigenvalue "
                f"{lam[np.argmax(lam.real)]:.4g} 1/s); check damping and friction"
            )
        if not np.isfinite(cond) or cond > 1e9:
            raise ValueError(
                f"robot {robot.name!r}: {label} dynamics are (nearly) defective "
                f"(eigenvector condition number {cond:.3g}); a damping ratio or actuator "
                "time constant coincides with a critical value, perturb it slightly"
            )
        keep = [j for j in range(d) if lam[j].imag >= 0.0]
        n_pairs = sum(1 for j in keep if lam[j].imag > 0.0)
        if n_pairs != sum(1 for j in range(d) if lam[j].imag < 0.0):
            raise ValueError(
                f"robot {robot.name!r}: {label} eigenvalues are not in conjugate pairs"
            )
        keep_all.append(keep)
    a_inv_all = np.linalg.inv(a_all)
    vinv_all = np.linalg.inv(vec_all)
    for (p, _, _, _), a_mat, b0, b1, a_inv, lam, vec, vinv, keep in zip(
        phases, a_all, b0_all, b1_all, a_inv_all, lam_all, vec_all, vinv_all, keep_all
    ):
        ph = t.phases[lane, p]
        ph[K.PH_A : K.PH_A + d, :d] = a_mat
        ph[K.PH_B0, :d] = b0
        ph[K.PH_B1, :d] = b1
        ph[K.PH_WEQ0, :d] = -a_inv @ b0
        ph[K.PH_WEQ1, :d] = -a_inv @ b1
        eg = t.eigen[lane, p]
        for slot, j in enumerate(keep):
            ph[K.PH_WEIGHT, slot] = 2.0 if lam[j].imag > 0.0 else 1.0
            # scalar abs: the same hypot as the kernel's abs() (np.abs of an array can
            # differ in the last bit)
            ph[K.PH_ABS_LAM, slot] = abs(lam[j])
            amp = 0.0
            for r in range(n):
                amp += abs(ez[r]) * abs(vec[r, j])
            ph[K.PH_FOOT_AMP, slot] = amp
            eg[K.EG_LAM, slot] = lam[j]
            eg[K.EG_VEC : K.EG_VEC + d, slot] = vec[:, j]
            eg[K.EG_VEC + dim + slot, :d] = vinv[j, :]
        t.counts[lane, K.C_NTERMS + p] = len(keep)
        t.counts[lane, K.C_NTERMS + n_phases + p] = 1


def _painleve_limit(
    big_m: float, m: np.ndarray, ey: np.ndarray, ez: np.ndarray, sign: int
) -> float:
    """Largest friction coefficient for which slip with ``sign`` stays well posed."""
    base = 1.0 + big_m * float(np.sum(ez * ez / m))
    slope = big_m * float(np.sum(sign * ey * ez / m))
    return math.inf if slope <= 0.0 else base / slope


def ground_arrays(terrains: Sequence[Terrain], n_segments: int | None = None) -> GroundArrays:
    """Stack terrains into padded arrays (``n_segments`` columns at least)."""
    width = max([t.n_segments for t in terrains] + [n_segments or 0])
    n = len(terrains)
    ground = GroundArrays(
        profile=np.zeros((n, 2, width)),
        layout=np.zeros((n, 1 + width), np.int64),
    )
    for lane, terrain in enumerate(terrains):
        fill_ground(ground, lane, terrain)
    return ground


def fill_ground(ground: GroundArrays, lane: int, terrain: Terrain) -> None:
    """Write ``terrain`` into lane ``lane`` of existing ground arrays."""
    k = terrain.n_segments
    width = ground.profile.shape[2]
    if k > width:
        raise ValueError(f"terrain has {k} segments, arrays hold {width}")
    start = ground.profile[lane, K.G_START]
    start[:] = np.inf
    start[0] = -np.inf
    start[1:k] = terrain.start_m
    ground.profile[lane, K.G_HEIGHT] = 0.0
    ground.profile[lane, K.G_HEIGHT, :k] = terrain.height_m
    ground.layout[lane] = 0
    ground.layout[lane, K.GL_NSEG] = k
    ground.layout[lane, K.GL_SURF : K.GL_SURF + k] = terrain.surface_index


def stance_frequencies_hz(robot: Robot) -> np.ndarray:
    """Damped natural frequencies (Hz) of the pinned-foot (stick stance) dynamics."""
    tables = build_tables([robot], [(robot.surface,)])
    nt = int(tables.counts[0, K.C_NTERMS + PHASE_STICK])
    lam = tables.eigen[0, PHASE_STICK, K.EG_LAM, :nt]
    return np.sort(lam.imag[lam.imag > 0] / (2.0 * math.pi))
