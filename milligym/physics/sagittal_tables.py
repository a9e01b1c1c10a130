"""Compile sagittal robots into the plain arrays of the sagittal kernel (kernels.py, SG_*).

One *table* belongs to a (robot, surface) pair and is shared by every lane that runs that
pair. It holds the robot's static data (masses, stiffnesses, contact Jacobians) and a
growing set of *configuration slots*: for every contact configuration a lane has visited,
the reduced LTI system of docs/model_sagittal.md Sec. 3 in closed form (null-space
basis, reduced matrix A, its nilpotent projector and Drazin inverse, eigen-decomposition
of the rest, force maps). Slots are built lazily: the kernel reports the configuration it
needs (``SG_NEED_CONFIG``) and :meth:`SagittalTables.ensure` builds it. Parameter sets
whose contact dynamics are ill-posed (Painleve-type slip) are refused when the table is
created, before any simulation runs. SI units throughout.
"""

from __future__ import annotations

import functools
import itertools
import math
from typing import NamedTuple

import numpy as np

from milligym.physics import kernels as K
from milligym.physics.jit import first_call_notice
from milligym.physics.sagittal import SagittalRobot
from milligym.physics.terrain import Surface

NQ = K.SG_NQ
NC = K.SG_NC
DM = K.SG_DM
NR = K.SG_NR


class SagArrays(NamedTuple):
    """Arrays read by the sagittal kernel (leading axis: table index R; slots S)."""

    sf: np.ndarray  # (R, SG_NSF) scalars
    si: np.ndarray  # (R, SG_NSI) int64
    sv: np.ndarray  # (R, SG_NSV, NQ) per-coordinate vectors
    svi: np.ndarray  # (R, NQ) int64: module of each coordinate (-1 body)
    cg: np.ndarray  # (R, NC, SG_NCG) contact anchors and linear Jacobian rows
    cgi: np.ndarray  # (R, NC, 2) int64: module (-1 rigid point), role
    ccode: np.ndarray  # (R, S) int64 configuration code of each slot
    cn: np.ndarray  # (R,) int64 slots filled
    cint: np.ndarray  # (R, S, SG_NCI) int64
    cU: np.ndarray  # (R, S, NQ, NQ)
    cA: np.ndarray  # (R, S, DM, DM)
    cAD: np.ndarray  # (R, S, DM, DM)
    cPN: np.ndarray  # (R, S, DM, DM)
    cB: np.ndarray  # (R, S, 2 + NQ, DM)
    cL: np.ndarray  # (R, S, NR, SG_NCL)
    clam: np.ndarray  # (R, S, DM) complex
    cvec: np.ndarray  # (R, S, DM, DM) complex
    cvinv: np.ndarray  # (R, S, DM, DM) complex
    cwt: np.ndarray  # (R, S, DM)
    cevr: np.ndarray  # (R, S, NFN, DM) event function k's row over z (the slot's event list)
    cevp: np.ndarray  # (R, S, NFN, DM) complex: its modal projections row . vec_j
    cabsl: np.ndarray  # (R, S, DM) |lambda_j|


_SLOT_ARRAYS = (  # per-slot arrays, zeroed before a slot is built
    "cU",
    "cA",
    "cAD",
    "cPN",
    "cB",
    "cL",
    "clam",
    "cvec",
    "cvinv",
    "cwt",
    "cevr",
    "cevp",
    "cabsl",
)


def _allocate(n_tables: int, n_slots: int) -> SagArrays:
    r, s = n_tables, n_slots
    return SagArrays(
        sf=np.zeros((r, K.SG_NSF)),
        si=np.zeros((r, K.SG_NSI), np.int64),
        sv=np.zeros((r, K.SG_NSV, NQ)),
        svi=np.full((r, NQ), -1, np.int64),
        cg=np.zeros((r, NC, K.SG_NCG)),
        cgi=np.full((r, NC, 2), -1, np.int64),
        ccode=np.full((r, s), -1, np.int64),
        cn=np.zeros(r, np.int64),
        cint=np.zeros((r, s, K.SG_NCI), np.int64),
        cU=np.zeros((r, s, NQ, NQ)),
        cA=np.zeros((r, s, DM, DM)),
        cAD=np.zeros((r, s, DM, DM)),
        cPN=np.zeros((r, s, DM, DM)),
        cB=np.zeros((r, s, 2 + NQ, DM)),
        cL=np.zeros((r, s, NR, K.SG_NCL)),
        clam=np.zeros((r, s, DM), np.complex128),
        cvec=np.zeros((r, s, DM, DM), np.complex128),
        cvinv=np.zeros((r, s, DM, DM), np.complex128),
        cwt=np.zeros((r, s, DM)),
        cevr=np.zeros((r, s, K.SG_NFN, DM)),
        cevp=np.zeros((r, s, K.SG_NFN, DM), np.complex128),
        cabsl=np.zeros((r, s, DM)),
    )


class _Static(NamedTuple):
    """A robot's static model in numpy form (see :func:`static_model`)."""

    nq: int
    mass: np.ndarray  # (nq,) M diag (J for theta)
    minv: np.ndarray  # (nq,) inverse (0 for a locked pitch)
    stiff: np.ndarray
    damp: np.ndarray
    gain: np.ndarray
    f0: np.ndarray  # gravity generalised force
    module_of: np.ndarray  # (nq,) module index, -1 body
    ey: np.ndarray
    ez: np.ndarray
    anchors: np.ndarray  # (C, 2)
    gy: np.ndarray  # (C, nq)
    gz: np.ndarray  # (C, nq)
    contact_module: np.ndarray  # (C,)
    roles: np.ndarray  # (C,) RO_*
    locked: bool


def static_model(robot: SagittalRobot) -> _Static:
    """Masses, stiffnesses, gains and linearised contact Jacobians of ``robot`` (SI)."""
    nq = robot.n_coordinates
    mass = np.zeros(nq)
    stiff = np.zeros(nq)
    damp = np.zeros(nq)
    gain = np.zeros(nq)
    ey = np.zeros(nq)
    ez = np.zeros(nq)
    module_of = np.full(nq, -1, np.int64)
    big_m = robot.mass_kg
    mass[0] = mass[1] = big_m
    mass[2] = robot.resolved_pitch_inertia_kgm2
    damp[2] = robot.pitch_damping_nmsprad
    col = 3
    cols: list[list[int]] = []
    for k, module in enumerate(robot.modules):
        own = []
        for mode in module.modes:
            mass[col] = mode.modal_mass_kg
            stiff[col] = mode.stiffness_npm
            damp[col] = mode.damping_nspm
            gain[col] = mode.gain_npv
            ey[col], ez[col] = mode.direction
            module_of[col] = k
            own.append(col)
            col += 1
        cols.append(own)
    minv = 1.0 / mass
    if robot.pitch_locked:
        minv[2] = 0.0
    f0 = np.zeros(nq)
    f0[1] = -big_m * robot.gravity_mps2
    anchors = []
    roles = []
    contact_module = []
    for k, module in enumerate(robot.modules):
        anchors.append((module.position_m, -module.depth_m))
        roles.append(K.RO_FOOT)
        contact_module.append(k)
    for point in robot.points:
        anchors.append(point.position_m)
        roles.append(K.RO_FLANGE if point.role == "flange" else K.RO_CORNER)
        contact_module.append(-1)
    n_c = len(anchors)
    gy = np.zeros((n_c, nq))
    gz = np.zeros((n_c, nq))
    for c, (ay, az) in enumerate(anchors):
        gy[c, 0] = 1.0
        gz[c, 1] = 1.0
        gy[c, 2] = -az
        gz[c, 2] = ay
        k = contact_module[c]
        if k >= 0:
            for j in cols[k]:
                gy[c, j] = -ey[j]
                gz[c, j] = -ez[j]
    return _Static(
        nq=nq,
        mass=mass,
        minv=minv,
        stiff=stiff,
        damp=damp,
        gain=gain,
        f0=f0,
        module_of=module_of,
        ey=ey,
        ez=ez,
        anchors=np.array(anchors, dtype=float),
        gy=gy,
        gz=gz,
        contact_module=np.array(contact_module, np.int64),
        roles=np.array(roles, np.int64),
        locked=robot.pitch_locked,
    )


def config_modes(code: int, n_contacts: int) -> list[int]:
    """Per-contact modes (``kernels.CM_*``) of a configuration code."""
    return [(code >> (2 * c)) & 3 for c in range(n_contacts)]


def config_code(modes: list[int]) -> int:
    return sum(int(m) << (2 * c) for c, m in enumerate(modes))


def _candidate_rows(st: _Static, mu: float) -> np.ndarray:
    """Every row a configuration can take, ``(4 n_c, nq)``: contact c's G_y (4c), G_z
    (4c + 1) and slip force rows G_z - mu G_y (4c + 2, slip +) and G_z + mu G_y (4c + 3,
    slip -); the slip rows are zero on a surface without slip (infinite friction)."""
    rows = []
    for c in range(len(st.roles)):
        slip = st.gy[c] * mu if math.isfinite(mu) else np.zeros_like(st.gy[c])
        rows += [st.gy[c], st.gz[c], st.gz[c] - slip, st.gz[c] + slip]
    return np.array(rows).reshape(-1, st.nq)


def _row_indices(modes) -> tuple[list[int], list[int], list[int], list[int]]:
    """A mode combination's constraint rows, force rows (indices into
    :func:`_candidate_rows`) and each row's contact and direction (0 y, 1 z): a stuck
    contact gives its y and z rows, a slipping one its z row with the slip force row."""
    g_idx, h_idx, row_c, row_d = [], [], [], []
    for c, m in enumerate(modes):
        if m == K.CM_STICK:
            g_idx += [4 * c, 4 * c + 1]
            h_idx += [4 * c, 4 * c + 1]
            row_c += [c, c]
            row_d += [0, 1]
        elif m != K.CM_OFF:
            g_idx.append(4 * c + 1)
            h_idx.append(4 * c + (2 if m == K.CM_SLIP_P else 3))
            row_c.append(c)
            row_d.append(1)
    return g_idx, h_idx, row_c, row_d


def _rows(st: _Static, modes: list[int], mu: float):
    g_idx, h_idx, row_c, row_d = _row_indices(modes)
    candidates = _candidate_rows(st, mu)
    return candidates[g_idx], candidates[h_idx], row_c, row_d


def _delassus(st: _Static, g: np.ndarray, h: np.ndarray) -> np.ndarray:
    d = g @ (st.minv[:, None] * h.T)
    if d.size and np.linalg.cond(d) > 1e10:
        # statically indeterminate stance (redundant rows): the kernel's regularisation
        d = d + 1e-10 * np.max(np.abs(np.diag(d))) * np.eye(d.shape[0])
    return d


def _null_space(g: np.ndarray, nq: int, locked: bool) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases (N, Rc) of null(G) and its complement; a locked pitch is a
    permanent constraint, with theta exactly outside N."""
    keep = [j for j in range(nq) if not (locked and j == 2)]
    sub = g[:, keep] if g.size else np.zeros((0, len(keep)))
    if sub.shape[0]:
        _, sv, vt = np.linalg.svd(sub, full_matrices=True)
        rank = int(np.sum(sv > 1e-10 * max(sv[0], 1e-300)))
    else:
        vt = np.eye(len(keep))
        rank = 0
    n_sub = vt[rank:].T
    r_sub = vt[:rank].T
    n_mat = np.zeros((nq, n_sub.shape[1]))
    r_mat = np.zeros((nq, r_sub.shape[1]))
    n_mat[keep] = n_sub
    r_mat[keep] = r_sub
    if locked:
        e_theta = np.zeros((nq, 1))
        e_theta[2, 0] = 1.0
        r_mat = np.hstack([r_mat, e_theta])
    return n_mat, r_mat


def build_configuration(robot: SagittalRobot, st: _Static, mu: float, code: int) -> dict:
    """The closed-form data of one configuration (docs/model_sagittal.md Sec. 3).

    Raises ``ValueError`` for a configuration the exact propagator cannot represent
    (rigid directions with a nilpotency index above 2, or defective elastic modes).
    """
    nq = st.nq
    n_c = len(st.roles)
    modes = config_modes(code, n_c)
    g, h, row_c, row_d = _rows(st, modes, mu)
    nrow = g.shape[0]
    eye = np.eye(nq)
    if nrow:
        d = _delassus(st, g, h)
        t_lam = -np.linalg.solve(d, g)
        t_acc = eye + (st.minv[:, None] * h.T) @ t_lam
    else:
        t_lam = np.zeros((0, nq))
        t_acc = eye
    n_mat, r_mat = _null_space(g, nq, st.locked)
    rr = n_mat.shape[1]
    dd = 2 * rr
    mi = st.minv
    tm = t_acc * mi[None, :]  # T_acc M^-1
    red = n_mat.T @ tm  # (rr, nq)
    a_mat = np.zeros((dd, dd))
    a_mat[:rr, rr:] = np.eye(rr)
    a_mat[rr:, :rr] = -red @ (st.stiff[:, None] * n_mat)
    a_mat[rr:, rr:] = -red @ (st.damp[:, None] * n_mat)
    b0 = np.zeros(dd)
    b1 = np.zeros(dd)
    b_rho = np.zeros((dd, r_mat.shape[1]))
    b0[rr:] = red @ st.f0
    b1[rr:] = red @ st.gain
    b_rho[rr:] = -red @ (st.stiff[:, None] * r_mat)
    tl = t_lam * mi[None, :]
    lz = np.zeros((nrow, dd))
    lz[:, :rr] = -tl @ (st.stiff[:, None] * n_mat)
    lz[:, rr:] = -tl @ (st.damp[:, None] * n_mat)
    l_rho = -tl @ (st.stiff[:, None] * r_mat)
    l0 = tl @ st.f0
    l1 = tl @ st.gain
    lam_keep = np.zeros(0, complex)
    vec_keep = np.zeros((dd, 0), complex)
    vinv_keep = np.zeros((0, dd), complex)
    weights = np.zeros(0)
    a_drazin = np.zeros((dd, dd))
    p_nil = np.zeros((dd, dd))
    if dd:
        # decide ranks on the similar, O(1)-scaled matrix A_hat = S A S^-1 / w with
        # S = diag(I, I / w): positions and velocities / w share one scale
        omega_ref = math.sqrt(max(float(np.max(st.stiff * mi)), 1.0))
        scale = np.concatenate([np.ones(rr), np.full(rr, 1.0 / omega_ref)])
        a_hat = (scale[:, None] * a_mat / scale[None, :]) / omega_ref
        a2 = a_hat @ a_hat
        u2, s2, vt2 = np.linalg.svd(a2)
        tol = 1e-10 * max(1.0, s2[0])
        n_rng = int(np.sum(s2 > tol))
        # index <= 2: the algebraic multiplicity of the zero eigenvalue (eigenvalues of
        # A_hat within 1e-5: a defective zero splits by ~eps^(1/m)) equals dim null(A^2)
        n_zero = int(np.sum(np.abs(np.linalg.eigvals(a_hat)) <= 1e-5))
        if n_zero > dd - n_rng:
            raise ValueError(
                f"robot {robot.name!r}: configuration {modes} has rigid directions with a "
                "nilpotency index above 2 (damping coupled to a free direction); the exact "
                "propagator needs index <= 2. Allowed: zero pitch damping or a locked pitch"
            )
        nb = vt2[n_rng:].T  # null(A_hat^2)
        rb = u2[:, :n_rng]  # range(A_hat^2), A_hat-invariant
        if n_rng:
            lam_hat, w = np.linalg.eig(rb.T @ a_hat @ rb)
            v_hat = rb @ w
        else:
            lam_hat = np.zeros(0, complex)
            v_hat = np.zeros((dd, 0), complex)
        basis = np.hstack([v_hat, nb.astype(complex)])
        cond = np.linalg.cond(basis)
        if not np.isfinite(cond) or cond > 1e10:
            raise ValueError(
                f"robot {robot.name!r}: configuration {modes} is (nearly) defective "
                f"(eigenvector condition number {cond:.3g}); a damping ratio coincides with "
                "a critical value, perturb it slightly"
            )
        binv = np.linalg.inv(basis)
        # back to the unscaled z: v = S^-1 v_hat, vinv = vinv_hat S, lambda = w lambda_hat
        lam = omega_ref * lam_hat
        v_r = v_hat / scale[:, None]
        vinv_r = binv[:n_rng] * scale[None, :]
        p_nil = ((nb / scale[:, None]) @ (binv[n_rng:] * scale[None, :])).real
        if n_rng:
            a_drazin = (v_r @ np.diag(1.0 / lam) @ vinv_r).real
        keep = [j for j in range(n_rng) if lam[j].imag >= 0.0]
        n_pos = sum(1 for j in keep if lam[j].imag > 0.0)
        if n_pos != sum(1 for j in range(n_rng) if lam[j].imag < 0):
            raise ValueError(
                f"robot {robot.name!r}: configuration {modes} eigenvalues are not in "
                "conjugate pairs"
            )
        lam_keep = lam[keep]
        vec_keep = v_r[:, keep]
        vinv_keep = vinv_r[keep]
        weights = np.array([2.0 if lam[j].imag > 0.0 else 1.0 for j in keep])
    return dict(
        code=code,
        rr=rr,
        dd=dd,
        nrow=nrow,
        row_c=row_c,
        row_d=row_d,
        u=np.hstack([n_mat, r_mat]),
        a=a_mat,
        ad=a_drazin,
        pn=p_nil,
        b0=b0,
        b1=b1,
        b_rho=b_rho,
        lz=lz,
        l_rho=l_rho,
        l0=l0,
        l1=l1,
        lam=lam_keep,
        vec=vec_keep,
        vinv=vinv_keep,
        wt=weights,
    )


def _slip_combinations(n_c: int) -> np.ndarray:
    """The contact-mode combinations :func:`check_well_posed` examines, ``(n, n_c)``:
    every one with a slipping contact for up to 5 contacts, else every single slipping
    contact and every pair of active contacts with one of them slipping."""
    if n_c <= 5:
        combos = np.array(list(itertools.product(range(4), repeat=n_c)), dtype=np.int64)
    else:
        singles = [[m if c == k else 0 for c in range(n_c)] for k in range(n_c) for m in (2, 3)]
        pairs = [
            [(ma if c == ka else mb if c == kb else 0) for c in range(n_c)]
            for ka in range(n_c)
            for kb in range(ka + 1, n_c)
            for ma in (1, 2, 3)
            for mb in (1, 2, 3)
        ]
        combos = np.array(singles + pairs, dtype=np.int64)
    slipping = (combos == K.CM_SLIP_P) | (combos == K.CM_SLIP_N)
    return combos[slipping.any(axis=1)]


@functools.lru_cache(maxsize=None)
def _combination_rows(n_c: int) -> tuple[np.ndarray, list[tuple[np.ndarray, ...]]]:
    """The combinations of :func:`_slip_combinations` and, per number of rows, their
    indices and stacked row indices ``(members, g_idx, h_idx)`` (built once per contact
    count; read only)."""
    combos = _slip_combinations(n_c)
    rows = [_row_indices(modes)[:2] for modes in combos]
    n_rows = np.array([len(g_idx) for g_idx, _ in rows])
    groups = []
    for n in np.unique(n_rows):
        members = np.flatnonzero(n_rows == n)
        g_idx = np.array([rows[k][0] for k in members])
        h_idx = np.array([rows[k][1] for k in members])
        groups.append((members, g_idx, h_idx))
    return combos, groups


def check_well_posed(robot: SagittalRobot, st: _Static, surface: Surface) -> None:
    """Refuse Painleve-type slip: every configuration's D = G M^-1 H^T must have a
    positive determinant (all configurations for up to 5 contacts, else every single and
    pair of slipping contacts).

    Every D is a block of one product matrix of the candidate rows (each contact's G_y,
    G_z and slip force rows), and the determinants of the configurations with the same
    number of rows are taken in one batched call: a new fabrication realisation (every
    randomised episode) is checked in about a millisecond, not a loop of a thousand small
    products (``tests/physics/test_sagittal_tables.py``)."""
    mu = surface.friction
    if math.isinf(mu):
        return
    candidates = _candidate_rows(st, mu)
    products = candidates @ (st.minv[:, None] * candidates.T)
    combos, groups = _combination_rows(len(st.roles))
    ratios = np.full(len(combos), np.inf)  # det(D) / |det(G M^-1 G^T)|, inf: not examined
    for members, g_idx, h_idx in groups:
        det = np.linalg.det(products[g_idx[:, :, None], h_idx[:, None, :]])
        ref = products[g_idx[:, :, None], g_idx[:, None, :]]
        det_ref = np.abs(np.linalg.det(ref)) + 1e-300
        diagonal = np.prod(np.abs(np.diagonal(ref, axis1=1, axis2=2)) + 1e-300, axis=1)
        # a statically indeterminate stance is handled by the kernel's regularisation
        determinate = det_ref >= 1e-12 * diagonal
        ratios[members[determinate]] = det[determinate] / det_ref[determinate]
    bad = np.flatnonzero(ratios <= 1e-9)
    if bad.size:
        k = int(bad[0])  # the first in the combinations' order
        raise ValueError(
            f"robot {robot.name!r} on surface {surface.name!r} (friction={mu:g}): the "
            f"contact configuration {combos[k].tolist()} (0 off, 1 stick, 2/3 slip +/-) "
            f"has a non-positive Delassus determinant ratio ({ratios[k]:.3g}); this "
            "Painleve-type slip is ill-posed. Allowed: a smaller friction coefficient"
        )


class SagittalTables:
    """The kernel arrays of a set of (robot, surface) pairs, with lazily built slots."""

    def __init__(self, pairs: list[tuple[SagittalRobot, Surface]], n_slots: int = 16) -> None:
        self.pairs = list(pairs)
        self._static = []
        self.arrays = _allocate(len(pairs), n_slots)
        for index, (robot, surface) in enumerate(pairs):
            st = static_model(robot)
            check_well_posed(robot, st, surface)
            self._static.append(st)
            self._fill_static(index, robot, surface, st)
        self.n_built = 0

    @property
    def n_slots(self) -> int:
        return self.arrays.ccode.shape[1]

    def _fill_static(self, r: int, robot: SagittalRobot, surface: Surface, st: _Static) -> None:
        a = self.arrays
        nq = st.nq
        n_c = len(st.roles)
        a.sf[r, K.SS_M] = robot.mass_kg
        a.sf[r, K.SS_J] = robot.resolved_pitch_inertia_kgm2
        a.sf[r, K.SS_G] = robot.gravity_mps2
        a.sf[r, K.SS_VSTICK] = robot.resolved_plastic_speed_mps
        a.sf[r, K.SS_CAP] = robot.total_capacitance_f * robot.parasitic_factor
        modal = st.stiff > 0.0
        a.sf[r, K.SS_RESTCOEF] = 0.5 * float(np.sum((2.0 * st.gain[modal]) ** 2 / st.stiff[modal]))
        a.sf[r, K.SS_COR] = surface.cor
        a.sf[r, K.SS_MU] = surface.friction
        a.sf[r, K.SS_MUIMP] = surface.effective_impact_friction
        a.sf[r, K.SS_HREF] = robot.standing_height_m
        a.sf[r, K.SS_TUMBLE] = math.radians(robot.resolved_tumble_angle_deg)
        a.sf[r, K.SS_LSCALE] = robot.body_height_m
        a.si[r, K.SI_NQ] = nq
        a.si[r, K.SI_K] = robot.n_modules
        a.si[r, K.SI_C] = n_c
        a.si[r, K.SI_LOCKED] = 1 if robot.pitch_locked else 0
        a.si[r, K.SI_LITERAL] = 1 if robot.energy_convention == "literal" else 0
        for row, values in (
            (K.SV_MASS, st.mass),
            (K.SV_MINV, st.minv),
            (K.SV_K, st.stiff),
            (K.SV_B, st.damp),
            (K.SV_GAIN, st.gain),
            (K.SV_F0, st.f0),
            (K.SV_EY, st.ey),
            (K.SV_EZ, st.ez),
        ):
            a.sv[r, row, :nq] = values
        a.svi[r, :nq] = st.module_of
        for c in range(n_c):
            a.cg[r, c, K.CG_AY], a.cg[r, c, K.CG_AZ] = st.anchors[c]
            a.cg[r, c, K.CG_GY : K.CG_GY + nq] = st.gy[c]
            a.cg[r, c, K.CG_GZ : K.CG_GZ + nq] = st.gz[c]
            a.cgi[r, c, 0] = st.contact_module[c]
            a.cgi[r, c, 1] = st.roles[c]

    def _grow(self) -> None:
        old = self.arrays
        new = _allocate(old.sf.shape[0], 2 * self.n_slots)
        for name, arr in old._asdict().items():
            target = getattr(new, name)
            if arr.ndim >= 2 and name.startswith("c") and name not in ("cg", "cgi", "cn"):
                target[:, : arr.shape[1]] = arr
            else:
                target[...] = arr
        self.arrays = new

    def add_pair(self, robot: SagittalRobot, surface: Surface) -> int:
        """Append a (robot, surface) pair; returns its table index."""
        st = static_model(robot)
        check_well_posed(robot, st, surface)
        old = self.arrays
        new = _allocate(old.sf.shape[0] + 1, self.n_slots)
        for name, arr in old._asdict().items():
            getattr(new, name)[: arr.shape[0]] = arr
        self.arrays = new
        self.pairs.append((robot, surface))
        self._static.append(st)
        index = len(self.pairs) - 1
        self._fill_static(index, robot, surface, st)
        return index

    def replace_pair(self, r: int, robot: SagittalRobot, surface: Surface) -> None:
        """Make table ``r`` the (robot, surface) pair given; its slots are dropped (built
        again as the new pair visits its configurations)."""
        st = static_model(robot)
        check_well_posed(robot, st, surface)
        self.pairs[r] = (robot, surface)
        self._static[r] = st
        a = self.arrays
        for name in ("sf", "si", "sv", "svi", "cg", "cgi"):
            getattr(a, name)[r] = 0
        a.cn[r] = 0
        self._fill_static(r, robot, surface, st)

    def ensure(self, r: int, code: int) -> None:
        """Build the slot of configuration ``code`` of table ``r`` unless it exists."""
        a = self.arrays
        n = int(a.cn[r])
        if code in a.ccode[r, :n]:
            return
        if n >= self.n_slots:
            self._grow()
            a = self.arrays
        robot, surface = self.pairs[r]
        cfg = build_configuration(robot, self._static[r], surface.friction, code)
        s = n
        rr, dd, nrow, nt = cfg["rr"], cfg["dd"], cfg["nrow"], len(cfg["lam"])
        nq = self._static[r].nq
        a.ccode[r, s] = code
        a.cint[r, s] = 0
        a.cint[r, s, K.CI_R] = rr
        a.cint[r, s, K.CI_D] = dd
        a.cint[r, s, K.CI_NT] = nt
        a.cint[r, s, K.CI_NROW] = nrow
        a.cint[r, s, K.CI_ROWC : K.CI_ROWC + nrow] = cfg["row_c"]
        a.cint[r, s, K.CI_ROWD : K.CI_ROWD + nrow] = cfg["row_d"]
        for name in _SLOT_ARRAYS:
            getattr(a, name)[r, s] = 0
        a.cU[r, s, :nq, :nq] = cfg["u"]
        a.cA[r, s, :dd, :dd] = cfg["a"]
        a.cAD[r, s, :dd, :dd] = cfg["ad"]
        a.cPN[r, s, :dd, :dd] = cfg["pn"]
        a.cB[r, s, 0, :dd] = cfg["b0"]
        a.cB[r, s, 1, :dd] = cfg["b1"]
        nrho = cfg["b_rho"].shape[1]
        a.cB[r, s, 2 : 2 + nrho, :dd] = cfg["b_rho"].T
        a.cL[r, s, :nrow, :dd] = cfg["lz"]
        a.cL[r, s, :nrow, K.CL_RHO : K.CL_RHO + nrho] = cfg["l_rho"]
        a.cL[r, s, :nrow, K.CL_L0] = cfg["l0"]
        a.cL[r, s, :nrow, K.CL_L1] = cfg["l1"]
        a.clam[r, s, :nt] = cfg["lam"]
        a.cvec[r, s, :dd, :nt] = cfg["vec"]
        a.cvinv[r, s, :nt, :dd] = cfg["vinv"]
        a.cwt[r, s, :nt] = cfg["wt"]
        with first_call_notice("sag_fill_slot_events"):
            K.sag_fill_slot_events(a, r, s)
        a.cn[r] = n + 1
        self.n_built += 1
