"""Numba kernels of the hybrid lumped model: exact event-driven and RK4 propagation.

The model, its equations, events and conventions as implemented here: docs/model.md.

Everything jitted lives in this one module on purpose: numba's on-disk cache is keyed on
the source file of the function it compiles, so a kernel calling a helper in another file
would silently keep a stale compiled copy of that helper after an edit. Keeping kernel and
helpers together makes numba's own invalidation sound (a test checks that no jitted
function lives elsewhere).

State of one lane (float array ``x``, SI units; int array ``ix``):

====  ============================================================================
x     ``y, z`` CoM (m), ``vy, vz`` (m/s), ``q[4]`` modal coordinates (m), ``qd[4]``
      (m/s), ``u`` PZT voltage state (V), ``yf`` pinned foot y (m), ``t`` (s),
      ``theta`` square-wave phase in [0, 2 pi), ``vcmd`` commanded voltage level (V),
      per-cycle accumulators (CoM apex, foot clearance, impacts)
ix    contact ``mode`` (0 flight, 1 stick, 2 slip), ``slip`` sign, foot ``seg`` index,
      ``wall`` (+1 face ahead of a pinned foot, -1 behind, 0 none)
====  ============================================================================

Every contact phase is LTI with constant input between events, so the exact integrator
writes each phase in closed form (see ``tables.py``) and every event function as
``F(t) = c0 + c1 t + c2 t^2 + sum_j weight_j Re(C_j exp(lambda_j t))``; the first root
of ``F`` is found by rigorous safe steps from Taylor lower bounds whose remainder is
bounded by the envelope ``sum |C_j| |lambda_j|^k exp(Re(lambda_j) t)`` (all phases are
stable, so the envelope only decays), converging quadratically onto the root from the
left; no crossing is skipped. The RK4 reference integrates the same linear ODE with fixed
steps aligned to forcing switches and localises sign changes by bisection.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# ----------------------------------------------------------------------------- layout
NM = 4  # max leg modes (N_MODES_MAX in tables.py)
X_Y, X_Z, X_VY, X_VZ = 0, 1, 2, 3
X_Q = 4
X_QD = X_Q + NM
X_U = X_QD + NM
X_YF = X_U + 1
X_T = X_YF + 1
X_THETA = X_T + 1
X_VCMD = X_THETA + 1
X_CYC_APEX = X_VCMD + 1
X_CYC_FOOT = X_CYC_APEX + 1
X_CYC_IMPACTS = X_CYC_FOOT + 1
X_CYC_AIR = X_CYC_IMPACTS + 1
NX = X_CYC_AIR + 1

I_MODE, I_SLIP, I_SEG, I_WALL, I_HYST = 0, 1, 2, 3, 4
NI = 5
# a foot that passed over a boundary (no face) must move this far back to cross it
# again: boundaries between segments the foot flies over are bookkeeping, and a foot
# hovering at one must not ping-pong between the two segments (m)
BOUNDARY_HYSTERESIS_M = 1e-7

# packed robot tables (see tables.LaneTables): scalars (N, NSCALAR)
T_MASS, T_GRAVITY, T_V_STICK, T_CAPACITANCE, T_TAU, T_REST_COEF = 0, 1, 2, 3, 4, 5
T_W = 6  # W row-major at 6..9 (foot-impulse compliance, 1/kg)
T_WINV = 10  # W^-1 at 10..13 (kg)
NSCALAR = 14
# modes (N, NMODEROW, NM)
M_MASS, M_STIFF, M_DAMP, M_GAIN, M_EY, M_EZ = 0, 1, 2, 3, 4, 5
M_STANCE = 6  # stance mass matrix rows 6..6+NM-1
NMODEROW = M_STANCE + NM
# surfaces (N, 3, S)
SF_COR, SF_MU, SF_MU_IMP = 0, 1, 2
# phases (N, P = 3 + 2 S, 5 + D, D): vectors first, then the D rows of A
PH_B0, PH_B1, PH_WEQ0, PH_WEQ1, PH_WEIGHT = 0, 1, 2, 3, 4
PH_A = 5
# eigen (N, P, 1 + 2 D, D) complex: lambda, then vec rows (vec[r, j] at row 1 + r),
# then vinv rows (vinv[j, c] at row 1 + D + j)
EG_LAM = 0
EG_VEC = 1
# counts (N, 4 + 2 P) int64
C_NMODES, C_DIM, C_LITERAL, C_NSURF = 0, 1, 2, 3
C_NTERMS = 4  # n_terms[p] at 4 + p, phase_ok[p] at 4 + P + p
# ground: profile (N, 2, K) float, layout (N, 1 + K) int
G_START, G_HEIGHT = 0, 1
GL_NSEG = 0
GL_SURF = 1  # surface of segment k at 1 + k

FLIGHT, STICK, SLIP, WALL = 0, 1, 2, 3
PHASE_WALL = 2  # phase table of the foot pinned against a face
PHASE_SLIP0 = 3  # slip on surface s with sign +1 / -1: PHASE_SLIP0 + 2 s + {0, 1}

# event kinds
EV_NONE = -1
EV_TOUCHDOWN = 0
EV_AHEAD = 1
EV_BEHIND = 2
EV_LIFTOFF = 3
EV_CONE_POS = 4  # mu Fz - Fy reaches 0: stick force too far forward -> slip backward
EV_CONE_NEG = 5  # mu Fz + Fy reaches 0 -> slip forward
EV_SLIP_STOP = 6
EV_RELEASE = 7  # a foot pressed against a face: the face force turns tensile
EV_OVER = 8  # a foot pressed against a face reaches the top of the face
MAX_FN = 4  # event functions of one phase at most (flight: touchdown, ahead, behind)

# per-lane float workspace rows (N, NWORK, max(D, 4)); every row is a length-D vector
# unless noted. Vectors of one phase piece:
W_W0 = 0  # internal state w at the piece start
W_WEQ = W_W0 + 1  # equilibrium of the phase
W_W = W_WEQ + 1  # w at a phase time (scratch; the piece end)
W_WD = W_W + 1  # w' there
W_WD0 = W_WD + 1  # w' at the piece start
W_WDD0 = W_WD0 + 1  # w'' at the piece start
W_BUF = W_WDD0 + 1  # scratch (contact-force rates, RK4 bisection)
W_BUF2 = W_BUF + 1  # scratch
W_K1 = W_BUF2 + 1  # RK4 stages k1..k4
W_K2 = W_K1 + 1
W_K3 = W_K2 + 1
W_K4 = W_K3 + 1
W_TMP = W_K4 + 1  # scratch (RK4 stage argument, contact-force rates)
W_WNEW = W_TMP + 1  # RK4: w at the step end
W_BODY0 = W_WNEW + 1  # body (y, z, vy, vz) at the piece start (4 entries)
# event functions F_k = poly_k(t) + lw_k . w(t) + ld_k . w'(t), k < MAX_FN:
W_CPOLY = W_BODY0 + 1  # MAX_FN rows: polynomial coefficients c0, c1, c2 (3 entries)
W_LW = W_CPOLY + MAX_FN  # MAX_FN rows: weights of w
W_LD = W_LW + MAX_FN  # MAX_FN rows: weights of w'
W_PREV_VAL = W_LD + MAX_FN  # RK4: value of each event function at the last step end
W_VAL_TOL = W_PREV_VAL + 1  # RK4: round-off tolerance of each value
W_ROOT_MAG = W_VAL_TOL + 1  # root search: weight_j |C_j| (one entry per modal term)
W_ROOT_ABS_LAM = W_ROOT_MAG + 1  # root search: |lambda_j|
NWORK = W_ROOT_ABS_LAM + 1
# per-lane complex workspace rows (N, NCWORK, max(D, 4)), one entry per modal term j
WC_AMP = 0  # modal amplitudes a = vinv (w0 - weq)
WC_COEF = WC_AMP + 1  # MAX_FN rows: modal coefficients C_j of each event function
WC_CA = WC_COEF + MAX_FN  # energy integrals: coefficients of the first factor
WC_CB = WC_CA + 1  # energy integrals: coefficients of the second factor
NCWORK = WC_CB + 1

# status codes
OK = 0
ERR_EVENT_CAP = 1
ERR_ROOT = 2
ERR_NONFINITE = 3
ERR_CONSISTENCY = 4
ERR_PHASE = 5

# per-call statistics (columns of ``stats``)
S_PROGRESS = 0  # CoM y displacement (m)
S_DURATION = 1  # (s)
S_COM_MAX = 2  # max CoM height above the ground under the foot (m)
S_COM_MIN = 3
S_FOOT_MAX = 4  # max foot height above the ground under it (m)
S_AIRBORNE = 5  # time in flight (s)
S_SLIP_TIME = 6  # time slipping (s)
S_IMPACTS = 7  # touchdown impacts
S_LIFTOFFS = 8
S_FACE_HITS = 9  # impacts on obstacle faces
S_SWITCHES = 10  # drive switches
S_ENERGY = 11  # charging energy (J)
S_UP = 12  # square-wave up-switches
S_UP_REST = 13  # up-switches in stance with the leg at rest
S_CYCLES = 14  # forcing cycles closed (an up-switch closes one)
S_CYC_IMPACT = 15  # cycles with at least one impact
S_APEX_SUM = 16  # sum over cycles of the cycle's max CoM height (m)
S_APEX_SQ = 17
S_CLEAR_SUM = 18  # sum over cycles of the cycle's max foot clearance (m)
S_EVENTS = 19
S_KE_GAIN = 20  # impacts that increased kinetic energy (should stay 0)
S_CONE_FAIL = 21  # no-slip impacts whose sticking impulse would pull (should stay 0)
S_W_ACT = 22  # actuator work (J), exact integrator with diagnostics only
S_DAMP = 23  # damping dissipation (J)
S_IMPACT_LOSS = 24  # kinetic energy lost in impacts (J)
S_FRICTION_LOSS = 25  # work against sliding friction (J)
S_REC = 26  # dense samples written
S_MAX_EVENTS_HALF = 27  # largest event count inside one half period
S_FOOT_MIN = 28  # lowest foot height above ground seen at sample points (m)
S_DOWN = 29  # square-wave down-switches
S_DOWN_REST = 30  # down-switches in stance with the leg at rest
S_ROOT_ITERATIONS = 31  # function evaluations spent in event root searches
S_EVLOG = 32  # event-log rows written
NSTAT = 33

# recorded sample columns
R_T, R_Y, R_Z, R_VY, R_VZ, R_FOOT_Y, R_FOOT_Z, R_MODE, R_U, R_VCMD, R_Q1, R_Q2 = range(12)
NREC = 12

# per-cycle record columns
C_T, C_APEX, C_CLEAR, C_IMPACTS, C_AIR = range(5)
NCYC = 5

# event-log columns: time, kind (EV_*), contact mode after the event, foot y, foot z
L_T, L_KIND, L_MODE, L_FOOT_Y, L_FOOT_Z = range(5)
NLOG = 5

# options
O_INTEGRATOR = 0  # 0 exact, 1 rk4
O_RK4_STEP = 1  # (s)
O_MAX_EVENTS = 2  # per half period
O_DIAGNOSTICS = 3  # 1: energy bookkeeping (exact integrator)
O_REC_DT = 4  # dense sampling interval (s)
O_REC_T0 = 5  # time of the first sample (s)
NOPT = 6

_MAX_ROOT_IT = 20000
_ROOT_REL_TOL = 1e-12
_TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- helpers
@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _phase_index(tb, gr, i, mode, slip, seg):
    if mode == FLIGHT:
        return 0
    if mode == STICK:
        return 1
    if mode == WALL:
        return PHASE_WALL
    surf = gr.layout[i, GL_SURF + seg]
    return PHASE_SLIP0 + 2 * surf + (0 if slip > 0 else 1)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _boundary_y(gr, ix, i, seg, ahead):
    """y of the boundary ahead of (or behind) segment ``seg``, with the pass-over
    hysteresis: I_HYST = +1 after passing forward over start[seg], -1 after passing
    backward over start[seg + 1]."""
    if ahead:
        yb = gr.profile[i, G_START, seg + 1]
        return yb + BOUNDARY_HYSTERESIS_M if ix[i, I_HYST] == -1 else yb
    yb = gr.profile[i, G_START, seg]
    return yb - BOUNDARY_HYSTERESIS_M if ix[i, I_HYST] == 1 else yb


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _pack_w(x, i, n, d, w):
    for r in range(n):
        w[r] = x[i, X_Q + r]
        w[n + r] = x[i, X_QD + r]
    if d > 2 * n:
        w[2 * n] = x[i, X_U]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _unpack_w(x, i, n, d, w, vcmd):
    for r in range(n):
        x[i, X_Q + r] = w[r]
        x[i, X_QD + r] = w[n + r]
    if d > 2 * n:
        x[i, X_U] = w[2 * n]
    else:
        x[i, X_U] = vcmd


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _rhs(tb, i, p, d, w, vcmd, out):
    """out = A w + b0 + b1 vcmd for phase p."""
    for r in range(d):
        acc = tb.phases[i, p, PH_B0, r] + tb.phases[i, p, PH_B1, r] * vcmd
        for c in range(d):
            acc += tb.phases[i, p, PH_A + r, c] * w[c]
        out[r] = acc


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _amul(tb, i, p, d, v, out):
    """out = A v (no input term)."""
    for r in range(d):
        acc = 0.0
        for c in range(d):
            acc += tb.phases[i, p, PH_A + r, c] * v[c]
        out[r] = acc


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _dot_q(tb, row, x, i, n, base):
    """sum_r modes[row, r] * x[base + r] (e.g. ez . q)."""
    acc = 0.0
    for r in range(n):
        acc += tb.modes[i, row, r] * x[i, base + r]
    return acc


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _foot_velocity(tb, x, i, n):
    vfy = x[i, X_VY] - _dot_q(tb, M_EY, x, i, n, X_QD)
    vfz = x[i, X_VZ] - _dot_q(tb, M_EZ, x, i, n, X_QD)
    return vfy, vfz


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _kinetic_energy(tb, x, i, n):
    ke = 0.5 * tb.scalars[i, T_MASS] * (x[i, X_VY] ** 2 + x[i, X_VZ] ** 2)
    for r in range(n):
        ke += 0.5 * tb.modes[i, M_MASS, r] * x[i, X_QD + r] ** 2
    return ke


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _apply_impulse(tb, x, i, n, py, pz):
    """Apply an impulse (py, pz) (N s) on the foot: body +P, modes -e.P."""
    x[i, X_VY] += py / tb.scalars[i, T_MASS]
    x[i, X_VZ] += pz / tb.scalars[i, T_MASS]
    for r in range(n):
        x[i, X_QD + r] -= (tb.modes[i, M_EY, r] * py + tb.modes[i, M_EZ, r] * pz) / tb.modes[
            i, M_MASS, r
        ]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _pin_body_to_foot(tb, gr, x, ix, i, n):
    """Stick stance: body position and velocity follow the modes and the pinned foot."""
    h = gr.profile[i, G_HEIGHT, ix[i, I_SEG]]
    x[i, X_Y] = x[i, X_YF] + _dot_q(tb, M_EY, x, i, n, X_Q)
    x[i, X_Z] = h + _dot_q(tb, M_EZ, x, i, n, X_Q)
    x[i, X_VY] = _dot_q(tb, M_EY, x, i, n, X_QD)
    x[i, X_VZ] = _dot_q(tb, M_EZ, x, i, n, X_QD)


@njit(cache=True, error_model="numpy", _nrt=False)
def _signed_energy(tb, i, v_from, v_to, duration_to_next):
    """Charging energy (J) of one drive switch to v_to (V) from the capacitor voltage v_from.

    Bipolar (resistive charging of the PZT capacitance C): 1/2 C (dV)^2 with dV the jump
    between the capacitor's actual voltage and the new level; with a first-order drive
    of time constant tau the capacitor only gets part of the way in the time T to the
    next switch, and the resistor dissipates 1/2 C dV^2 (1 - e^-2T/tau).
    Literal (paper eq. 20): 1/2 C V^2 per switch.
    """
    c = tb.scalars[i, T_CAPACITANCE]
    if tb.counts[i, C_LITERAL] == 1:
        return 0.5 * c * v_to * v_to
    dv = v_to - v_from
    e = 0.5 * c * dv * dv
    tau = tb.scalars[i, T_TAU]
    if tau > 0.0 and duration_to_next < 50.0 * tau:
        e *= 1.0 - math.exp(-2.0 * duration_to_next / tau)
    return e


# ----------------------------------------------------------------------------- phases
@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _phase_setup(tb, i, p, d, w0, vcmd, weq, a):
    """Equilibrium and modal amplitudes a = vinv (w0 - weq) of phase p."""
    for r in range(d):
        weq[r] = tb.phases[i, p, PH_WEQ0, r] + tb.phases[i, p, PH_WEQ1, r] * vcmd
    nt = tb.counts[i, C_NTERMS + p]
    for j in range(nt):
        acc = 0.0 + 0.0j
        for c in range(d):
            acc += tb.eigen[i, p, EG_VEC + tb.eigen.shape[3] + j, c] * (w0[c] - weq[c])
        a[j] = acc
    return nt


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _w_at(tb, i, p, d, nt, weq, a, tau, w, wd):
    """w(tau) and w'(tau) of phase p from its modal amplitudes."""
    for r in range(d):
        w[r] = weq[r]
        wd[r] = 0.0
    for j in range(nt):
        lam = tb.eigen[i, p, EG_LAM, j]
        ex = math.exp(lam.real * tau)
        z = a[j] * complex(ex * math.cos(lam.imag * tau), ex * math.sin(lam.imag * tau))
        zl = z * lam
        wt = tb.phases[i, p, PH_WEIGHT, j]
        for r in range(d):
            v = tb.eigen[i, p, EG_VEC + r, j]
            w[r] += wt * (v * z).real
            wd[r] += wt * (v * zl).real


@njit(cache=True, error_model="numpy", _nrt=False)
def _body_at(tb, gr, x, ix, i, n, mode, slip, body0, w0, w, wd, tau, mu):
    """Write the body (y, z, vy, vz) at phase time tau into x, modes from w/wd."""
    g = tb.scalars[i, T_GRAVITY]
    if mode == FLIGHT or mode == WALL:
        x[i, X_Z] = body0[1] + body0[3] * tau - 0.5 * g * tau * tau
        x[i, X_VZ] = body0[3] - g * tau
        if mode == FLIGHT:
            x[i, X_Y] = body0[0] + body0[2] * tau
            x[i, X_VY] = body0[2]
        else:
            # foot pinned at the face y_f: y = y_f + ey.q (frictionless face, z free)
            ey_q = 0.0
            ey_qd = 0.0
            for r in range(n):
                ey_q += tb.modes[i, M_EY, r] * w[r]
                ey_qd += tb.modes[i, M_EY, r] * w[n + r]
            x[i, X_Y] = x[i, X_YF] + ey_q
            x[i, X_VY] = ey_qd
        return
    h = gr.profile[i, G_HEIGHT, ix[i, I_SEG]]
    ez_q = 0.0
    ez_qd = 0.0
    ey_q = 0.0
    ey_qd = 0.0
    for r in range(n):
        ez_q += tb.modes[i, M_EZ, r] * w[r]
        ez_qd += tb.modes[i, M_EZ, r] * w[n + r]
        ey_q += tb.modes[i, M_EY, r] * w[r]
        ey_qd += tb.modes[i, M_EY, r] * w[n + r]
    x[i, X_Z] = h + ez_q
    x[i, X_VZ] = ez_qd
    if mode == STICK:
        x[i, X_Y] = x[i, X_YF] + ey_q
        x[i, X_VY] = ey_qd
        return
    smu = slip * mu
    ez_q0 = 0.0
    ez_qd0 = 0.0
    for r in range(n):
        ez_q0 += tb.modes[i, M_EZ, r] * w0[r]
        ez_qd0 += tb.modes[i, M_EZ, r] * w0[n + r]
    x[i, X_Y] = (
        body0[0]
        + smu * ez_q0
        + (body0[2] + smu * ez_qd0) * tau
        - 0.5 * smu * g * tau * tau
        - smu * ez_q
    )
    x[i, X_VY] = body0[2] + smu * ez_qd0 - smu * g * tau - smu * ez_qd


@njit(cache=True, error_model="numpy", _nrt=False)
def _setup_events(tb, gr, x, ix, i, n, d, mode, slip, mu, kinds, cpoly, lw, ld):
    """Event functions of the current phase: F = poly(t) + lw.w(t) + ld.w'(t)."""
    nfn = 0
    seg = ix[i, I_SEG]
    nseg = gr.layout[i, GL_NSEG]
    g = tb.scalars[i, T_GRAVITY]
    for k in range(MAX_FN):
        cpoly[k, 0] = 0.0
        cpoly[k, 1] = 0.0
        cpoly[k, 2] = 0.0
        for r in range(d):
            lw[k, r] = 0.0
            ld[k, r] = 0.0
    y0 = x[i, X_Y]
    vy0 = x[i, X_VY]
    if mode == FLIGHT:
        kinds[nfn] = EV_TOUCHDOWN
        cpoly[nfn, 0] = x[i, X_Z] - gr.profile[i, G_HEIGHT, seg]
        cpoly[nfn, 1] = x[i, X_VZ]
        cpoly[nfn, 2] = -0.5 * g
        for r in range(n):
            lw[nfn, r] = -tb.modes[i, M_EZ, r]
        nfn += 1
        if seg + 1 < nseg:
            kinds[nfn] = EV_AHEAD
            cpoly[nfn, 0] = _boundary_y(gr, ix, i, seg, True) - y0
            cpoly[nfn, 1] = -vy0
            for r in range(n):
                lw[nfn, r] = tb.modes[i, M_EY, r]
            nfn += 1
        if seg > 0:
            kinds[nfn] = EV_BEHIND
            cpoly[nfn, 0] = y0 - _boundary_y(gr, ix, i, seg, False)
            cpoly[nfn, 1] = vy0
            for r in range(n):
                lw[nfn, r] = -tb.modes[i, M_EY, r]
            nfn += 1
        return nfn
    if mode == WALL:
        side = ix[i, I_WALL]
        h_here = gr.profile[i, G_HEIGHT, seg]
        nxt = seg + 1 if side > 0 else seg - 1
        kinds[nfn] = EV_TOUCHDOWN
        cpoly[nfn, 0] = x[i, X_Z] - h_here
        cpoly[nfn, 1] = x[i, X_VZ]
        cpoly[nfn, 2] = -0.5 * g
        for r in range(n):
            lw[nfn, r] = -tb.modes[i, M_EZ, r]
        nfn += 1
        # the face pushes the foot away from it: Fy/M = ey.q'' has the sign -side; it is
        # released when side * ey.q'' reaches 0 from below
        kinds[nfn] = EV_RELEASE
        for r in range(n):
            ld[nfn, n + r] = -side * tb.modes[i, M_EY, r]
        nfn += 1
        # the foot slides up the face and reaches its top h_next
        kinds[nfn] = EV_OVER
        cpoly[nfn, 0] = gr.profile[i, G_HEIGHT, nxt] - x[i, X_Z]
        cpoly[nfn, 1] = -x[i, X_VZ]
        cpoly[nfn, 2] = 0.5 * g
        for r in range(n):
            lw[nfn, r] = tb.modes[i, M_EZ, r]
        nfn += 1
        return nfn
    # stance: lift-off when the normal force per unit mass g + ez.q'' reaches 0
    kinds[nfn] = EV_LIFTOFF
    cpoly[nfn, 0] = g
    for r in range(n):
        ld[nfn, n + r] = tb.modes[i, M_EZ, r]
    nfn += 1
    if mode == STICK:
        if not math.isinf(mu):
            wall = ix[i, I_WALL]
            if wall != -1:
                kinds[nfn] = EV_CONE_POS
                cpoly[nfn, 0] = mu * g
                for r in range(n):
                    ld[nfn, n + r] = mu * tb.modes[i, M_EZ, r] - tb.modes[i, M_EY, r]
                nfn += 1
            if wall != 1:
                kinds[nfn] = EV_CONE_NEG
                cpoly[nfn, 0] = mu * g
                for r in range(n):
                    ld[nfn, n + r] = mu * tb.modes[i, M_EZ, r] + tb.modes[i, M_EY, r]
                nfn += 1
        return nfn
    # slip with sign s: foot slides with v_s = vy - ey.qd, friction -s mu Fz
    smu = slip * mu
    ez_q0 = _dot_q(tb, M_EZ, x, i, n, X_Q)
    ez_qd0 = _dot_q(tb, M_EZ, x, i, n, X_QD)
    if mu > 0.0:
        # on a frictionless surface the slip sign only labels the phase (no friction force
        # either way): a reversal of the slip velocity is no event, and stopping at every
        # one would chatter on the round-off of a robot at rest
        kinds[nfn] = EV_SLIP_STOP
        cpoly[nfn, 0] = slip * vy0 + mu * ez_qd0
        cpoly[nfn, 1] = -mu * g
        for r in range(n):
            lw[nfn, n + r] = -(mu * tb.modes[i, M_EZ, r] + slip * tb.modes[i, M_EY, r])
        nfn += 1
    if seg + 1 < nseg:
        kinds[nfn] = EV_AHEAD
        cpoly[nfn, 0] = _boundary_y(gr, ix, i, seg, True) - y0 - smu * ez_q0
        cpoly[nfn, 1] = -(vy0 + smu * ez_qd0)
        cpoly[nfn, 2] = 0.5 * smu * g
        for r in range(n):
            lw[nfn, r] = smu * tb.modes[i, M_EZ, r] + tb.modes[i, M_EY, r]
        nfn += 1
    if seg > 0:
        kinds[nfn] = EV_BEHIND
        cpoly[nfn, 0] = y0 + smu * ez_q0 - _boundary_y(gr, ix, i, seg, False)
        cpoly[nfn, 1] = vy0 + smu * ez_qd0
        cpoly[nfn, 2] = -0.5 * smu * g
        for r in range(n):
            lw[nfn, r] = -(smu * tb.modes[i, M_EZ, r] + tb.modes[i, M_EY, r])
        nfn += 1
    return nfn


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _event_value(k, cpoly, lw, ld, d, tau, w, wd):
    """Direct value of event function k at phase time tau with state w, rate wd."""
    acc = cpoly[k, 0] + (cpoly[k, 1] + cpoly[k, 2] * tau) * tau
    for r in range(d):
        acc += lw[k, r] * w[r] + ld[k, r] * wd[r]
    return acc


@njit(cache=True, error_model="numpy", _nrt=False)
def _event_coefficients(tb, i, p, d, nt, nfn, cpoly, lw, ld, weq, a, w0, wd0, wdd0, coef):
    """Modal coefficients C_j of every event function, with F(0), F'(0) made exact."""
    for k in range(nfn):
        val0 = 0.0
        der0 = 0.0
        for j in range(nt):
            lam = tb.eigen[i, p, EG_LAM, j]
            proj = 0.0 + 0.0j
            for r in range(d):
                v = tb.eigen[i, p, EG_VEC + r, j]
                proj += (lw[k, r] + lam * ld[k, r]) * v
            cj = proj * a[j]
            coef[k, j] = cj
            wt = tb.phases[i, p, PH_WEIGHT, j]
            val0 += wt * cj.real
            der0 += wt * (cj * lam).real
        const = 0.0
        for r in range(d):
            const += lw[k, r] * weq[r]
        direct0 = cpoly[k, 0]
        direct1 = cpoly[k, 1]
        for r in range(d):
            direct0 += lw[k, r] * w0[r] + ld[k, r] * wd0[r]
            direct1 += lw[k, r] * wd0[r] + ld[k, r] * wdd0[r]
        # poly part = c0 + c1 t + c2 t^2 with c0 absorbing lw.weq; correct round-off so
        # that the closed form starts exactly at the directly computed value and slope.
        cpoly[k, 0] = direct0 - val0
        cpoly[k, 1] = direct1 - der0


@njit(cache=True, error_model="numpy", _nrt=False)
def _first_root(c0, c1, c2, coef, k, lam_row, wt_row, nt, horizon, mag_row, abs_lam, t_begin):
    """First t in [0, horizon] where F reaches 0 from above, or -1 (none), -2 (failed).

    ``F(t) = c0 + c1 t + c2 t^2 + sum_j w_j Re(C_j e^{lambda_j t})`` with ``C = coef[k]``.
    Safe steps come from Taylor lower bounds of orders 0-4 whose remainders are bounded by
    the envelope ``e_m = sum_j w_j |C_j| |lambda_j|^m e^{Re(lambda_j) t}``. Decaying terms'
    envelopes only shrink later; growing terms (slip flutter) are bounded over windows
    of one e-folding time, so every conclusion holds up to the window end ``h_loc``.
    The search starts at ``t_begin`` (0, or a picosecond to step past an instant at
    which round-off keeps re-triggering events). Values within ``_ROOT_REL_TOL`` of the
    size of F's terms at the current t count as zero: the round-off of evaluating F(t)
    scales with those terms where F is evaluated, not at the horizon (a horizon-wide
    scale would let a touchdown at the end of a long half period be declared up to
    1e-12 g H^2 / 2 above the ground). Returns (t, evaluations).
    """
    scale_exp = 0.0
    lam_max = 0.0
    growth = 0.0
    for j in range(nt):
        mag_row[j] = wt_row[j] * abs(coef[k, j])
        abs_lam[j] = abs(lam_row[j])
        scale_exp += mag_row[j]
        lam_max = max(lam_max, abs_lam[j])
        growth = max(growth, lam_row[j].real)
    if c0 == 0.0 and c1 == 0.0 and c2 == 0.0 and scale_exp == 0.0:
        return -1.0, 0
    s_min = 1e-9 / lam_max if lam_max > 0.0 else 1e-12 * horizon
    window = 1.0 / growth if growth > 0.0 else horizon
    t = min(t_begin, horizon)
    h_loc = min(horizon, t + window)
    for it in range(_MAX_ROOT_IT):
        tol = _ROOT_REL_TOL * (abs(c0) + (abs(c1) + abs(c2) * t) * t + scale_exp)
        f0 = c0 + (c1 + c2 * t) * t
        f1 = c1 + 2.0 * c2 * t
        f2 = 2.0 * c2
        f3 = 0.0
        e0 = 0.0
        e1 = 0.0
        e2 = 0.0
        e3 = 0.0
        e4 = 0.0
        for j in range(nt):
            lam = lam_row[j]
            ex = math.exp(lam.real * t)
            z = coef[k, j] * complex(ex * math.cos(lam.imag * t), ex * math.sin(lam.imag * t))
            wt = wt_row[j]
            zl = z * lam
            zl2 = zl * lam
            f0 += wt * z.real
            f1 += wt * zl.real
            f2 += wt * zl2.real
            f3 += wt * (zl2 * lam).real
            al = abs_lam[j]
            mag = mag_row[j] * (ex if lam.real <= 0.0 else math.exp(lam.real * h_loc))
            e0 += mag
            e1 += mag * al
            e2 += mag * al * al
            e3 += mag * al * al * al
            e4 += mag * al * al * al * al
        tol1 = _ROOT_REL_TOL * (abs(c1) + 2.0 * abs(c2) * t + e1)
        tol2 = _ROOT_REL_TOL * (2.0 * abs(c2) + e2)
        if f0 <= tol:
            # At (or numerically at) zero: a root unless the function is provably leaving.
            # A dip that the next derivative reverses within s_min (e.g. a foot whose
            # acceleration is -1e-10 m/s^2 at a lift-off decided within round-off) is
            # not a contact.
            if f0 < -tol:
                return t, it + 1
            if f1 < -tol1:
                if not (f2 > 0.0 and -2.0 * f1 < f2 * s_min):
                    return t, it + 1
            elif f1 <= tol1:
                if f2 < -tol2:
                    if not (f3 > 0.0 and -3.0 * f2 < f3 * s_min):
                        return t, it + 1
                elif f2 <= tol2 and f3 < -_ROOT_REL_TOL * e3:
                    return t, it + 1
        fp = max(f0, 0.0)
        no_root = False
        # order 0: the polynomial part stays above the oscillation envelope on [t, h_loc]
        pmin = min(c0 + (c1 + c2 * t) * t, c0 + (c1 + c2 * h_loc) * h_loc)
        if c2 > 0.0:
            tv = -c1 / (2.0 * c2)
            if t < tv < h_loc:
                pmin = min(pmin, c0 + (c1 + c2 * tv) * tv)
        if pmin - e0 > tol:
            no_root = True
        s = 0.0
        if not no_root:
            # order 1: |F'| <= |c1 + 2 c2 t| + 2|c2| s + e1 on [t, t + s]
            dd = abs(c1 + 2.0 * c2 * t) + e1
            ac2 = abs(c2)
            if dd > 0.0 or ac2 > 0.0:
                s = 2.0 * fp / (dd + math.sqrt(dd * dd + 4.0 * ac2 * fp))
            else:
                no_root = True
        if not no_root:
            # order 2: F'' >= 2 c2 - e2 =: -kk
            kk = e2 - 2.0 * c2
            if kk <= 0.0:
                if f1 >= 0.0:
                    no_root = True
                else:
                    s = max(s, fp / (-f1))
            else:
                s = max(s, (f1 + math.sqrt(f1 * f1 + 2.0 * kk * fp)) / kk)
        if not no_root:
            # orders 3 and 4 (the polynomial part has no third derivative): for starts
            # at a contact with zero slope, e.g. right after a lift-off
            if f1 >= -tol1:
                if f2 > 0.0 and e3 > 0.0:
                    s = max(s, 3.0 * f2 / e3 * (1.0 - 1e-9))
                if f2 >= -tol2 and f3 > 0.0 and e4 > 0.0:
                    s = max(s, 4.0 * f3 / e4 * (1.0 - 1e-9))
            if s < s_min:
                s = s_min
        if no_root or t + s > h_loc:
            # no root up to the window end
            if h_loc >= horizon:
                return -1.0, it + 1
            t = h_loc
            h_loc = min(horizon, t + window)
        else:
            t += s
    return -2.0, _MAX_ROOT_IT


@njit(cache=True, error_model="numpy", _nrt=False)
def _product_integral(p0, p1, ca, cb, r0, r1, lam_row, wt_row, nt, length):
    """Integral over [0, length] of (p0 + p1 t + A(t)) (r0 + r1 t + B(t)).

    A(t) = sum_j w_j Re(ca_j e^{lam_j t}), B likewise with cb; exact closed forms.
    """
    tt = length
    total = p0 * r0 * tt + 0.5 * (p0 * r1 + p1 * r0) * tt * tt + p1 * r1 * tt * tt * tt / 3.0
    for j in range(nt):
        lam = lam_row[j]
        i0 = _int_exp(lam, tt, 0)
        i1 = _int_exp(lam, tt, 1)
        wt = wt_row[j]
        total += wt * (cb[j] * (p0 * i0 + p1 * i1)).real
        total += wt * (ca[j] * (r0 * i0 + r1 * i1)).real
    for j in range(nt):
        for m in range(nt):
            lam_sum = lam_row[j] + lam_row[m]
            lam_cross = lam_row[j] + lam_row[m].conjugate()
            prod = 0.5 * (
                ca[j] * cb[m] * _int_exp(lam_sum, tt, 0)
                + ca[j] * cb[m].conjugate() * _int_exp(lam_cross, tt, 0)
            )
            total += wt_row[j] * wt_row[m] * prod.real
    return total


@njit(cache=True, error_model="numpy", _nrt=False)
def _int_exp(lam, length, power):
    """Integral over [0, length] of t^power e^{lam t} (power 0 or 1), complex lam."""
    z = lam * length
    if abs(z) < 1e-4:
        if power == 0:
            return length * (1.0 + z / 2.0 + z * z / 6.0 + z * z * z / 24.0)
        return length * length * (0.5 + z / 3.0 + z * z / 8.0 + z * z * z / 30.0)
    ez = np.exp(z)
    if power == 0:
        return (ez - 1.0) / lam
    return (ez * (z - 1.0) + 1.0) / (lam * lam)


# ----------------------------------------------------------------------------- contact
@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _goes_negative(f0, f1, f2, s0, s1, s2):
    """Does a function with value f0 and derivatives f1, f2 turn negative right now?

    Each comparison allows round-off relative to the absolute-sum scale s_k of the
    quantity, so that a value that is zero by construction (a force exactly on the
    friction cone, a slip velocity just set to zero) is decided by its next derivative.
    """
    tol = 1e-11
    if f0 < -tol * s0:
        return True
    if f0 > tol * s0:
        return False
    if f1 < -tol * s1:
        return True
    if f1 > tol * s1:
        return False
    return f2 < -tol * s2


@njit(cache=True, error_model="numpy", _nrt=False)
def _contact_force(tb, i, p, n, d, w, vcmd, buf, buf2, buf3):
    """Contact force per unit mass in stance phase p and its first two rates.

    Returns (Fz/M, d/dt, d2/dt2, their absolute-sum scales, ey.q'', d/dt, d2/dt2 and
    scales): Fz/M = g + ez.q'' and Fy/M = ey.q'' (stick), from w' = A w + b.
    """
    _rhs(tb, i, p, d, w, vcmd, buf)
    _amul(tb, i, p, d, buf, buf2)
    _amul(tb, i, p, d, buf2, buf3)
    g = tb.scalars[i, T_GRAVITY]
    fz0 = g
    fz1 = 0.0
    fz2 = 0.0
    sz0 = g
    sz1 = 0.0
    sz2 = 0.0
    fy0 = 0.0
    fy1 = 0.0
    fy2 = 0.0
    sy0 = 0.0
    sy1 = 0.0
    sy2 = 0.0
    for r in range(n):
        ez = tb.modes[i, M_EZ, r]
        ey = tb.modes[i, M_EY, r]
        fz0 += ez * buf[n + r]
        fz1 += ez * buf2[n + r]
        fz2 += ez * buf3[n + r]
        sz0 += abs(ez * buf[n + r])
        sz1 += abs(ez * buf2[n + r])
        sz2 += abs(ez * buf3[n + r])
        fy0 += ey * buf[n + r]
        fy1 += ey * buf2[n + r]
        fy2 += ey * buf3[n + r]
        sy0 += abs(ey * buf[n + r])
        sy1 += abs(ey * buf2[n + r])
        sy2 += abs(ey * buf3[n + r])
    return fz0, fz1, fz2, sz0, sz1, sz2, fy0, fy1, fy2, sy0, sy1, sy2


@njit(cache=True, error_model="numpy", _nrt=False)
def _stop_foot_tangentially(tb, gr, x, ix, i, n, stats):
    """Plastic tangential impulse that stops a sliding foot (its z velocity stays 0)."""
    vfy, vfz = _foot_velocity(tb, x, i, n)
    ke0 = _kinetic_energy(tb, x, i, n)
    py = tb.scalars[i, T_WINV + 0] * (-vfy) + tb.scalars[i, T_WINV + 1] * (-vfz)
    pz = tb.scalars[i, T_WINV + 2] * (-vfy) + tb.scalars[i, T_WINV + 3] * (-vfz)
    _apply_impulse(tb, x, i, n, py, pz)
    stats[i, S_IMPACT_LOSS] += ke0 - _kinetic_energy(tb, x, i, n)


@njit(cache=True, error_model="numpy", _nrt=False)
def _enter_stick(tb, gr, x, ix, i, n):
    ix[i, I_MODE] = STICK
    x[i, X_YF] = x[i, X_Y] - _dot_q(tb, M_EY, x, i, n, X_Q)
    _pin_body_to_foot(tb, gr, x, ix, i, n)


@njit(cache=True, error_model="numpy", _nrt=False)
def _touchdown(tb, gr, x, ix, i, n, stats):
    """Impact map (docs/model.md Sec. 7.3) at a touchdown on segment seg.

    A foot pressed against a face (wall contact) that touches down lands in the corner: the
    face takes the tangential impulse and the impact is plastic, the foot stays pinned
    there (stick with the face flag), instead of a free-foot rebound whose tangential
    coupling would drive it back into the face at once.
    """
    seg = ix[i, I_SEG]
    in_corner = ix[i, I_MODE] == WALL
    surf = gr.layout[i, GL_SURF + seg]
    cor = tb.surfaces[i, SF_COR, surf]
    mu_imp = tb.surfaces[i, SF_MU_IMP, surf]
    h = gr.profile[i, G_HEIGHT, seg]
    x[i, X_Z] = h + _dot_q(tb, M_EZ, x, i, n, X_Q)  # snap the foot onto the ground
    vfy, vfz = _foot_velocity(tb, x, i, n)
    ke0 = _kinetic_energy(tb, x, i, n)
    plastic = in_corner or vfz >= 0.0 or cor * abs(vfz) < tb.scalars[i, T_V_STICK]
    dvy = -vfy
    dvz = -vfz if plastic else -(1.0 + cor) * vfz
    py = tb.scalars[i, T_WINV + 0] * dvy + tb.scalars[i, T_WINV + 1] * dvz
    pz = tb.scalars[i, T_WINV + 2] * dvy + tb.scalars[i, T_WINV + 3] * dvz
    sliding = False
    lifted = False
    wzy = tb.scalars[i, T_W + 2]
    wzz = tb.scalars[i, T_W + 3]
    if in_corner:
        pass  # the face supplies whatever tangential impulse stops the foot
    elif math.isinf(mu_imp):
        if pz < 0.0:
            # No-slip impact whose sticking impulse would pull: stopping the foot's
            # sweep would lift it (leg coupling W_zy) by more than the normal target.
            # docs/model.md Sec. 7.3.1: the mu_imp -> inf limit of the Coulomb sliding
            # impulse below, P_z -> 0+, P_y -> dv_z / W_zy, meets the normal target and
            # slows the slide without reversing it. A plastic landing would then slide
            # on; a no-slip stance cannot hold a sliding foot, and stopping it without
            # pulling, P = (dv_y / W_yy, 0), lifts the foot at v_lift (flight), unless
            # v_lift is below the plastic threshold: then, as for a rebound below it,
            # the foot stays (sticking impulse, a pull below W_yy v_stick / det W).
            stats[i, S_CONE_FAIL] += 1.0
            sliding = True
            if plastic and math.isinf(tb.surfaces[i, SF_MU, surf]):
                wyy = tb.scalars[i, T_W + 0]
                if wzy * dvy - wyy * dvz >= wyy * tb.scalars[i, T_V_STICK]:
                    py = dvy / wyy
                    pz = 0.0
                    lifted = True
                else:
                    sliding = False
            elif dvz > 0.0 and wzy * dvy > 0.0:
                py = dvz / wzy
                pz = 0.0
            else:
                # no approach speed (a grazing touchdown decided within round-off):
                # frictionless, stopping the round-off normal velocity (W_zy dv_y <= 0
                # cannot go with a pulling sticking impulse)
                py = 0.0
                pz = dvz / wzz
    elif not (pz >= 0.0 and abs(py) <= mu_imp * pz):
        if vfy != 0.0:
            sg = 1.0 if vfy > 0.0 else -1.0
        else:
            sg = -1.0 if py > 0.0 else 1.0
        den = wzz - sg * mu_imp * tb.scalars[i, T_W + 1]
        if den <= 0.0 or mu_imp == 0.0:
            py = 0.0
            pz = dvz / wzz
        else:
            pz = dvz / den
            py = -sg * mu_imp * pz
        sliding = True
    _apply_impulse(tb, x, i, n, py, pz)
    ke1 = _kinetic_energy(tb, x, i, n)
    stats[i, S_IMPACT_LOSS] += ke0 - ke1
    if ke1 > ke0 * (1.0 + 1e-9) + 1e-30:
        stats[i, S_KE_GAIN] += 1.0
    stats[i, S_IMPACTS] += 1.0
    x[i, X_CYC_IMPACTS] += 1.0
    if lifted or not plastic:
        ix[i, I_MODE] = FLIGHT
        ix[i, I_WALL] = 0
        return
    vfy, vfz = _foot_velocity(tb, x, i, n)
    if not sliding or abs(vfy) <= 1e-12 * (abs(x[i, X_VY]) + abs(x[i, X_VZ]) + 1e-9):
        _enter_stick(tb, gr, x, ix, i, n)
    else:
        ix[i, I_MODE] = SLIP
        ix[i, I_SLIP] = 1 if vfy > 0.0 else -1
        x[i, X_VZ] = _dot_q(tb, M_EZ, x, i, n, X_QD)  # foot normal velocity exactly 0


@njit(cache=True, error_model="numpy", _nrt=False)
def _cross_boundary(tb, gr, x, ix, i, n, ahead, stats):
    """The foot reached the boundary ahead (or behind): pass over it, fall, or hit a face."""
    seg = ix[i, I_SEG]
    nxt = seg + 1 if ahead else seg - 1
    yb = _boundary_y(gr, ix, i, seg, ahead)
    h_here = gr.profile[i, G_HEIGHT, seg]
    h_next = gr.profile[i, G_HEIGHT, nxt]
    mode = ix[i, I_MODE]
    # snap the foot onto the boundary
    x[i, X_Y] = yb + _dot_q(tb, M_EY, x, i, n, X_Q)
    if mode == FLIGHT:
        foot_z = x[i, X_Z] - _dot_q(tb, M_EZ, x, i, n, X_Q)
        if foot_z > h_next:
            ix[i, I_SEG] = nxt
            ix[i, I_HYST] = 1 if ahead else -1
            return
        # face impact: horizontal impulse on a frictionless vertical face
        vfy, vfz = _foot_velocity(tb, x, i, n)
        cor = tb.surfaces[i, SF_COR, gr.layout[i, GL_SURF + nxt]]
        ke0 = _kinetic_energy(tb, x, i, n)
        # a foot that reaches the face without normal speed (the root search saw it
        # accelerating into the face) is held by it: a plastic contact
        into_face = vfy > 0.0 if ahead else vfy < 0.0
        plastic = (not into_face) or cor * abs(vfy) < tb.scalars[i, T_V_STICK]
        factor = 1.0 if plastic else 1.0 + cor
        py = -factor * vfy / tb.scalars[i, T_W + 0]
        _apply_impulse(tb, x, i, n, py, 0.0)
        stats[i, S_IMPACT_LOSS] += ke0 - _kinetic_energy(tb, x, i, n)
        stats[i, S_FACE_HITS] += 1.0
        if plastic:
            # the rebound cascade against the face has ended: the foot stays on the face
            ix[i, I_MODE] = WALL
            ix[i, I_WALL] = 1 if ahead else -1
            x[i, X_YF] = yb
            x[i, X_VY] = _dot_q(tb, M_EY, x, i, n, X_QD)  # foot y velocity exactly 0
        return
    # slipping foot
    if h_next < h_here:
        ix[i, I_SEG] = nxt
        ix[i, I_HYST] = 1 if ahead else -1
        ix[i, I_MODE] = FLIGHT
        stats[i, S_LIFTOFFS] += 1.0
        return
    if h_next == h_here:
        ix[i, I_SEG] = nxt
        ix[i, I_HYST] = 1 if ahead else -1
        if math.isinf(tb.surfaces[i, SF_MU, gr.layout[i, GL_SURF + nxt]]):
            _stop_foot_tangentially(tb, gr, x, ix, i, n, stats)
            _enter_stick(tb, gr, x, ix, i, n)
        return
    _stop_foot_tangentially(tb, gr, x, ix, i, n, stats)
    stats[i, S_FACE_HITS] += 1.0
    _enter_stick(tb, gr, x, ix, i, n)
    ix[i, I_WALL] = 1 if ahead else -1


@njit(cache=True, error_model="numpy", _nrt=False)
def _slip_compressive(tb, gr, i, n, d, seg, sign, mu, vcmd, w, buf, buf2, buf3):
    """Would slip with ``sign`` started from rest (v_s = 0) press on the ground (Fz >= 0)?

    The other slip condition, that the foot accelerates in the slip direction, needs no
    test of its own: with the foot-force compliance W (kernels T_W) the slip acceleration
    from rest is ``s dv_s/dt = -det(W) (mu Fz* + s Fy*) / (W_zz - s mu W_zy)`` in terms of
    the stick force F*, whose denominator the phase tables keep positive (no Painleve
    paradox); it is positive exactly when the stick force violates the cone on side s,
    which the caller has decided (docs/model.md Sec. 7.6). Deciding it once keeps the stick
    and slip tests from disagreeing when both are zero within round-off.
    """
    p = PHASE_SLIP0 + 2 * gr.layout[i, GL_SURF + seg] + (0 if sign > 0 else 1)
    fz0, fz1, fz2, sz0, sz1, sz2, fy0, fy1, fy2, sy0, sy1, sy2 = _contact_force(
        tb, i, p, n, d, w, vcmd, buf, buf2, buf3
    )
    return not _goes_negative(fz0, fz1, fz2, sz0, sz1, sz2)


@njit(cache=True, error_model="numpy", _nrt=False)
def _resolve_contact(tb, gr, x, ix, i, n, d, vcmd, w, buf, buf2, buf3, stats, event):
    """Pick the consistent contact mode at an instant (the contact complementarity).

    A pinned foot (stick, foot velocity zero) stays pinned if the normal force stays
    compressive and inside the friction cone (faces of steps push without limit). Else
    the first consistent candidate is taken: flight if the free foot does not accelerate
    into the ground, slip on a side whose cone the stick force violates (the side the
    violation calls for first) if its normal force is compressive (the violation is the
    slip acceleration's sign, see :func:`_slip_compressive`), and flight as the last
    resort. A sliding foot lifts off when its normal
    force turns tensile and is pinned when its slip velocity reaches zero. Every sign
    test allows round-off and is decided by the next derivative when the value is zero
    by construction (:func:`_goes_negative`). With one leg mode flight is always
    consistent when stick needs tension (docs/model.md Sec. 7.6); with several, slip can
    be the answer. No consistent mode (a Painleve paradox) is ``ERR_CONSISTENCY``.
    ``event`` is the kind of event that just fired (or ``EV_NONE``): a stick lift-off or
    cone event found by the root search counts as the corresponding violation, so that
    the decision here cannot disagree with the root search's tolerance.
    """
    for _ in range(8):
        mode = ix[i, I_MODE]
        if mode == FLIGHT:
            ix[i, I_WALL] = 0
            return OK
        if mode == WALL:
            side = ix[i, I_WALL]
            _pack_w(x, i, n, d, w)
            fz0, fz1, fz2, sz0, sz1, sz2, fy0, fy1, fy2, sy0, sy1, sy2 = _contact_force(
                tb, i, PHASE_WALL, n, d, w, vcmd, buf, buf2, buf3
            )
            # face force Fy/M = ey.q'' must have the sign -side (push the foot away)
            if event == EV_RELEASE or _goes_negative(
                -side * fy0, -side * fy1, -side * fy2, sy0, sy1, sy2
            ):
                ix[i, I_MODE] = FLIGHT
                ix[i, I_WALL] = 0
                return OK
            return OK
        seg = ix[i, I_SEG]
        mu = tb.surfaces[i, SF_MU, gr.layout[i, GL_SURF + seg]]
        _pack_w(x, i, n, d, w)
        if mode == SLIP:
            slip = ix[i, I_SLIP]
            p = _phase_index(tb, gr, i, mode, slip, seg)
            if tb.counts[i, C_NTERMS + tb.phases.shape[1] + p] == 0:
                # slid onto a no-slip surface
                _stop_foot_tangentially(tb, gr, x, ix, i, n, stats)
                _enter_stick(tb, gr, x, ix, i, n)
                continue
            ey_qd = _dot_q(tb, M_EY, x, i, n, X_QD)
            sv0 = slip * (x[i, X_VY] - ey_qd)
            if mu == 0.0 and sv0 < 0.0:
                # frictionless: no slip-stop events, the sign follows the motion
                slip = -slip
                ix[i, I_SLIP] = slip
                p = _phase_index(tb, gr, i, mode, slip, seg)
                sv0 = -sv0
            if sv0 <= 1e-12 * (abs(x[i, X_VY]) + abs(ey_qd) + 1e-300):
                _enter_stick(tb, gr, x, ix, i, n)  # slip stopped: re-decide from rest
                continue
            fz0, fz1, fz2, sz0, sz1, sz2, fy0, fy1, fy2, sy0, sy1, sy2 = _contact_force(
                tb, i, p, n, d, w, vcmd, buf, buf2, buf3
            )
            if _goes_negative(fz0, fz1, fz2, sz0, sz1, sz2):
                ix[i, I_MODE] = FLIGHT
                stats[i, S_LIFTOFFS] += 1.0
                continue
            return OK
        # stick: foot pinned at rest
        fz0, fz1, fz2, sz0, sz1, sz2, fy0, fy1, fy2, sy0, sy1, sy2 = _contact_force(
            tb, i, 1, n, d, w, vcmd, buf, buf2, buf3
        )
        at_liftoff = event == EV_LIFTOFF
        tensile = at_liftoff or _goes_negative(fz0, fz1, fz2, sz0, sz1, sz2)
        wall = ix[i, I_WALL]
        slide_back = event == EV_CONE_POS
        slide_fwd = event == EV_CONE_NEG
        event = EV_NONE
        if not math.isinf(mu):
            ms0 = mu * sz0 + sy0
            ms1 = mu * sz1 + sy1
            ms2 = mu * sz2 + sy2
            # mu Fz - Fy < 0: the pinned foot needs more forward force than friction gives
            slide_back = slide_back or (
                wall != -1
                and _goes_negative(mu * fz0 - fy0, mu * fz1 - fy1, mu * fz2 - fy2, ms0, ms1, ms2)
            )
            slide_fwd = slide_fwd or (
                wall != 1
                and _goes_negative(mu * fz0 + fy0, mu * fz1 + fy1, mu * fz2 + fy2, ms0, ms1, ms2)
            )
        if not (tensile or slide_back or slide_fwd):
            return OK
        # Free foot: height 0, velocity 0 and acceleration a_free = -W F_stick (the stick
        # force is what holds the foot still, a_free + W F = 0). At a lift-off found by
        # the root search the normal force is zero up to the search's residual, which
        # must not decide the sign: it is set to zero then (docs/model.md Sec. 7.6 gives
        # a_free_z = M g e_y^2 / m > 0 for one mode; for e_y = 0 the jerk decides).
        wzy = tb.scalars[i, T_W + 2]
        wzz = tb.scalars[i, T_W + 3]
        big_m = tb.scalars[i, T_MASS]
        fz_res = 0.0 if at_liftoff else fz0
        fl0 = -big_m * (wzy * fy0 + wzz * fz_res)
        fl1 = -big_m * (wzy * fy1 + wzz * fz1)
        fl2 = -big_m * (wzy * fy2 + wzz * fz2)
        fs0 = big_m * (abs(wzy) * sy0 + wzz * sz0)
        fs1 = big_m * (abs(wzy) * sy1 + wzz * sz1)
        fs2 = big_m * (abs(wzy) * sy2 + wzz * sz2)
        flight_ok = not _goes_negative(fl0, fl1, fl2, fs0, fs1, fs2)
        if tensile and flight_ok:
            ix[i, I_MODE] = FLIGHT
            ix[i, I_WALL] = 0
            stats[i, S_LIFTOFFS] += 1.0
            return OK
        if tensile and wall != 0:
            # a foot in the corner of a step: the ground lets go but the face can keep
            # pushing it (frictionless, z free). Needs the face force pointing away from
            # the face and the foot not accelerating into the ground.
            wz0, wz1, wz2, wzs0, wzs1, wzs2, wy0, wy1, wy2, wys0, wys1, wys2 = _contact_force(
                tb, i, PHASE_WALL, n, d, w, vcmd, buf, buf2, buf3
            )
            pushes = not _goes_negative(-wall * wy0, -wall * wy1, -wall * wy2, wys0, wys1, wys2)
            rises = not _goes_negative(0.0 if at_liftoff else -wz0, -wz1, -wz2, wzs0, wzs1, wzs2)
            if pushes and rises:
                ix[i, I_MODE] = WALL
                x[i, X_YF] = x[i, X_Y] - _dot_q(tb, M_EY, x, i, n, X_Q)
                stats[i, S_LIFTOFFS] += 1.0
                return OK
        if not math.isinf(mu):
            first = -1 if slide_back else 1
            for attempt in range(2):
                sign = first if attempt == 0 else -first
                if (sign == -1 and wall == -1) or (sign == 1 and wall == 1):
                    continue
                # the foot accelerates in the slip direction exactly when the stick force
                # violates the cone on that side (see _slip_compressive)
                if not (slide_back if sign == -1 else slide_fwd):
                    continue
                if _slip_compressive(tb, gr, i, n, d, seg, sign, mu, vcmd, w, buf, buf2, buf3):
                    ix[i, I_MODE] = SLIP
                    ix[i, I_SLIP] = sign
                    ix[i, I_WALL] = 0
                    return OK
        if flight_ok:
            # no slip can start (it would need tension): the foot leaves the ground
            ix[i, I_MODE] = FLIGHT
            ix[i, I_WALL] = 0
            stats[i, S_LIFTOFFS] += 1.0
            return OK
        return ERR_CONSISTENCY
    return ERR_CONSISTENCY


# ----------------------------------------------------------------------------- stats
@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _note_heights(tb, gr, x, ix, i, n, stats):
    """Track CoM height and foot clearance at a state point."""
    h = gr.profile[i, G_HEIGHT, ix[i, I_SEG]]
    com = x[i, X_Z] - h
    foot = x[i, X_Z] - _dot_q(tb, M_EZ, x, i, n, X_Q) - h
    if com > stats[i, S_COM_MAX]:
        stats[i, S_COM_MAX] = com
    if com < stats[i, S_COM_MIN]:
        stats[i, S_COM_MIN] = com
    if com > x[i, X_CYC_APEX]:
        x[i, X_CYC_APEX] = com
    if foot > stats[i, S_FOOT_MAX]:
        stats[i, S_FOOT_MAX] = foot
    if foot > x[i, X_CYC_FOOT]:
        x[i, X_CYC_FOOT] = foot


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _flight_apex(tb, gr, ix, i, body0, length, x, stats):
    """CoM apex of the ballistic parabola inside a flight piece of ``length`` (s), noted in
    the statistics; returns (apex inside the piece, apex time, apex height above the
    ground under the foot)."""
    g = tb.scalars[i, T_GRAVITY]
    h = gr.profile[i, G_HEIGHT, ix[i, I_SEG]]
    vz0 = body0[3]
    t_apex = vz0 / g if g > 0.0 else 0.0
    if t_apex <= 0.0 or t_apex >= length:
        return False, t_apex, 0.0
    com = body0[1] + vz0 * t_apex - 0.5 * g * t_apex * t_apex - h
    if com > stats[i, S_COM_MAX]:
        stats[i, S_COM_MAX] = com
    if com > x[i, X_CYC_APEX]:
        x[i, X_CYC_APEX] = com
    return True, t_apex, com


@njit(cache=True, error_model="numpy", _nrt=False)
def _flight_extrema(tb, gr, ix, i, n, p, d, nt, weq, a, body0, length, w, wd, x, stats):
    """CoM apex (exact) and foot clearance (Newton from the apex) inside a flight piece."""
    inside, t_apex, com = _flight_apex(tb, gr, ix, i, body0, length, x, stats)
    if not inside:
        return
    g = tb.scalars[i, T_GRAVITY]
    h = gr.profile[i, G_HEIGHT, ix[i, I_SEG]]
    vz0 = body0[3]
    # foot height f(t) = z(t) - h - ez.q(t); Newton on f'(t) = 0 from the CoM apex, unless
    # an upper bound (apex - ez.q_eq + oscillation envelope) cannot beat the cycle maximum
    bound = com
    for r in range(n):
        bound -= tb.modes[i, M_EZ, r] * weq[r]
    for j in range(nt):
        amp = 0.0
        for r in range(n):
            amp += abs(tb.modes[i, M_EZ, r]) * abs(tb.eigen[i, p, EG_VEC + r, j])
        bound += tb.phases[i, p, PH_WEIGHT, j] * amp * abs(a[j])
    if bound <= x[i, X_CYC_FOOT] and bound <= stats[i, S_FOOT_MAX]:
        return
    t = t_apex
    best = -1e300
    for _ in range(6):
        _w_at(tb, i, p, d, nt, weq, a, t, w, wd)
        ez_q = 0.0
        ez_qd = 0.0
        ez_qdd = 0.0
        for r in range(n):
            ez_q += tb.modes[i, M_EZ, r] * w[r]
            ez_qd += tb.modes[i, M_EZ, r] * w[n + r]
            ez_qdd += tb.modes[i, M_EZ, r] * wd[n + r]
        f = body0[1] + vz0 * t - 0.5 * g * t * t - h - ez_q
        if f > best:
            best = f
        f1 = vz0 - g * t - ez_qd
        f2 = -g - ez_qdd
        if f2 >= 0.0:
            break
        step = -f1 / f2
        t_new = min(max(t + step, 0.0), length)
        if abs(t_new - t) < 1e-12:
            break
        t = t_new
    if best > stats[i, S_FOOT_MAX]:
        stats[i, S_FOOT_MAX] = best
    if best > x[i, X_CYC_FOOT]:
        x[i, X_CYC_FOOT] = best


@njit(cache=True, error_model="numpy", _nrt=False)
def _record_sample(tb, gr, x, ix, i, n, rec, stats):
    k = int(stats[i, S_REC])
    if k >= rec.shape[0]:
        return
    h = gr.profile[i, G_HEIGHT, ix[i, I_SEG]]
    rec[k, R_T] = x[i, X_T]
    rec[k, R_Y] = x[i, X_Y]
    rec[k, R_Z] = x[i, X_Z]
    rec[k, R_VY] = x[i, X_VY]
    rec[k, R_VZ] = x[i, X_VZ]
    rec[k, R_FOOT_Y] = x[i, X_Y] - _dot_q(tb, M_EY, x, i, n, X_Q)
    foot_z = x[i, X_Z] - _dot_q(tb, M_EZ, x, i, n, X_Q)
    rec[k, R_FOOT_Z] = foot_z
    rec[k, R_MODE] = ix[i, I_MODE]
    rec[k, R_U] = x[i, X_U]
    rec[k, R_VCMD] = x[i, X_VCMD]
    rec[k, R_Q1] = x[i, X_Q]
    rec[k, R_Q2] = x[i, X_Q + 1] if n > 1 else 0.0
    if foot_z - h < stats[i, S_FOOT_MIN]:
        stats[i, S_FOOT_MIN] = foot_z - h
    stats[i, S_REC] = k + 1


# ----------------------------------------------------------------------------- RK4
@njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_step(tb, i, p, d, w, vcmd, hstep, out, k1, k2, k3, k4, tmp):
    _rhs(tb, i, p, d, w, vcmd, k1)
    for r in range(d):
        tmp[r] = w[r] + 0.5 * hstep * k1[r]
    _rhs(tb, i, p, d, tmp, vcmd, k2)
    for r in range(d):
        tmp[r] = w[r] + 0.5 * hstep * k2[r]
    _rhs(tb, i, p, d, tmp, vcmd, k3)
    for r in range(d):
        tmp[r] = w[r] + hstep * k3[r]
    _rhs(tb, i, p, d, tmp, vcmd, k4)
    for r in range(d):
        out[r] = w[r] + hstep / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r])


# ----------------------------------------------------------------------------- interval
# One call of _run_interval advances a lane to the next forcing switch (or the end of the
# call) as a sequence of phase pieces: each piece starts in a known contact mode, runs
# to its first event (or the stop time) and ends with the event applied. The piece
# start, the move to the piece end and the event are shared; the propagation in between
# is _exact_piece (closed form, rigorous first roots) or _rk4_piece (fixed-step RK4).
# Inside a piece neither the contact mode nor the drive level changes, so every helper
# reads them from the lane (_lane_context).
@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _lane_context(tb, gr, x, ix, i):
    """(modes n, internal dimension d, contact mode, slip sign, segment, stance friction
    of the segment, drive level in V) of lane i."""
    seg = ix[i, I_SEG]
    return (
        tb.counts[i, C_NMODES],
        tb.counts[i, C_DIM],
        ix[i, I_MODE],
        ix[i, I_SLIP],
        seg,
        tb.surfaces[i, SF_MU, gr.layout[i, GL_SURF + seg]],
        x[i, X_VCMD],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def _start_piece(tb, gr, x, ix, i, p, ws, wc, kinds):
    """Rates, body, event functions and modal amplitudes at the start of a piece in
    phase p; returns (number of event functions, number of modal terms)."""
    n, d, mode, slip, seg, mu, vcmd = _lane_context(tb, gr, x, ix, i)
    w0 = ws[W_W0]
    wd0 = ws[W_WD0]
    body0 = ws[W_BODY0]
    cpoly = ws[W_CPOLY : W_CPOLY + MAX_FN, :3]
    lw = ws[W_LW : W_LW + MAX_FN]
    ld = ws[W_LD : W_LD + MAX_FN]
    _pack_w(x, i, n, d, w0)
    _rhs(tb, i, p, d, w0, vcmd, wd0)
    _amul(tb, i, p, d, wd0, ws[W_WDD0])
    body0[0] = x[i, X_Y]
    body0[1] = x[i, X_Z]
    body0[2] = x[i, X_VY]
    body0[3] = x[i, X_VZ]
    nfn = _setup_events(tb, gr, x, ix, i, n, d, mode, slip, mu, kinds, cpoly, lw, ld)
    nt = _phase_setup(tb, i, p, d, w0, vcmd, ws[W_WEQ], wc[WC_AMP])
    return nfn, nt


@njit(cache=True, error_model="numpy", _nrt=False)
def _sample_at(tb, gr, x, ix, i, ws, w, wd, tau, t_abs, rec, stats):
    """Write the dense sample at phase time tau (s) of the current piece, internal state
    w and rate wd there, absolute time t_abs (s)."""
    n, d, mode, slip, seg, mu, vcmd = _lane_context(tb, gr, x, ix, i)
    _unpack_w(x, i, n, d, w, vcmd)
    _body_at(tb, gr, x, ix, i, n, mode, slip, ws[W_BODY0], ws[W_W0], w, wd, tau, mu)
    x[i, X_T] = t_abs
    _record_sample(tb, gr, x, ix, i, n, rec, stats)


@njit(cache=True, error_model="numpy", _nrt=False)
def _exact_piece(tb, gr, x, ix, i, p, nfn, nt, horizon, t_begin, stats, rec, opts, ws, wc, kinds):
    """Closed-form piece of at most ``horizon`` (s) in phase p: first root of every event
    function, dense samples, flight extrema and (diagnostics) the energy integrals.
    Leaves w, w' at the piece end in ws[W_W], ws[W_WD]; returns (piece length (s), event
    kind or EV_NONE, status)."""
    n, d, mode, slip, seg, mu, vcmd = _lane_context(tb, gr, x, ix, i)
    t_now = x[i, X_T]
    w0 = ws[W_W0]
    weq = ws[W_WEQ]
    w = ws[W_W]
    wd = ws[W_WD]
    body0 = ws[W_BODY0]
    cpoly = ws[W_CPOLY : W_CPOLY + MAX_FN, :3]
    lw = ws[W_LW : W_LW + MAX_FN]
    ld = ws[W_LD : W_LD + MAX_FN]
    a = wc[WC_AMP]
    coef = wc[WC_COEF : WC_COEF + MAX_FN]
    t_event = horizon
    kind = EV_NONE
    _event_coefficients(
        tb, i, p, d, nt, nfn, cpoly, lw, ld, weq, a, w0, ws[W_WD0], ws[W_WDD0], coef
    )
    lam_row = tb.eigen[i, p, EG_LAM]
    wt_row = tb.phases[i, p, PH_WEIGHT]
    mag_row = ws[W_ROOT_MAG]
    abs_lam = ws[W_ROOT_ABS_LAM]
    for k in range(nfn):
        root, n_eval = _first_root(
            cpoly[k, 0],
            cpoly[k, 1],
            cpoly[k, 2],
            coef,
            k,
            lam_row,
            wt_row,
            nt,
            t_event,
            mag_row,
            abs_lam,
            t_begin,
        )
        stats[i, S_ROOT_ITERATIONS] += n_eval
        if root == -2.0:
            return t_event, kind, ERR_ROOT
        if root >= 0.0 and (kind == EV_NONE or root < t_event):
            t_event = root
            kind = kinds[k]
    # dense samples inside the piece
    rec_dt = opts[O_REC_DT]
    if rec.shape[0] > 0 and rec_dt > 0.0:
        t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
        while t_s <= t_now + t_event and stats[i, S_REC] < rec.shape[0]:
            tau = max(t_s - t_now, 0.0)
            _w_at(tb, i, p, d, nt, weq, a, tau, w, wd)
            _sample_at(tb, gr, x, ix, i, ws, w, wd, tau, t_now + tau, rec, stats)
            t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
    if mode == FLIGHT:
        _flight_extrema(tb, gr, ix, i, n, p, d, nt, weq, a, body0, t_event, w, wd, x, stats)
    if opts[O_DIAGNOSTICS] > 0.5:
        ca = wc[WC_CA]
        cb = wc[WC_CB]
        _piece_energy(
            tb, i, p, n, d, nt, mode, slip, mu, weq, a, w0, vcmd, body0, t_event, ca, cb, stats, x
        )
    _w_at(tb, i, p, d, nt, weq, a, t_event, w, wd)
    return t_event, kind, OK


@njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_piece(tb, gr, x, ix, i, p, nfn, horizon, t_begin, stats, rec, opts, ws, kinds):
    """Fixed-step RK4 piece of at most ``horizon`` (s) in phase p, steps aligned to the
    horizon, the first sign change of any event function located by bisection. Leaves
    w, w' at the piece end in ws[W_W], ws[W_WD]; returns (piece length (s), event kind
    or EV_NONE)."""
    n, d, mode, slip, seg, mu, vcmd = _lane_context(tb, gr, x, ix, i)
    t_now = x[i, X_T]
    w0 = ws[W_W0]
    w = ws[W_W]
    wd = ws[W_WD]
    wd0 = ws[W_WD0]
    wdd0 = ws[W_WDD0]
    buf = ws[W_BUF]
    buf2 = ws[W_BUF2]
    k1 = ws[W_K1]
    k2 = ws[W_K2]
    k3 = ws[W_K3]
    k4 = ws[W_K4]
    tmp = ws[W_TMP]
    wnew = ws[W_WNEW]
    body0 = ws[W_BODY0]
    cpoly = ws[W_CPOLY : W_CPOLY + MAX_FN, :3]
    lw = ws[W_LW : W_LW + MAX_FN]
    ld = ws[W_LD : W_LD + MAX_FN]
    prev_val = ws[W_PREV_VAL]
    val_tol = ws[W_VAL_TOL]
    rec_dt = opts[O_REC_DT]
    recording = rec.shape[0] > 0 and rec_dt > 0.0
    hstep = opts[O_RK4_STEP]
    t_event = horizon
    kind = EV_NONE
    for r in range(d):
        w[r] = w0[r]
    tau = 0.0
    # an event function already at or below zero and falling fires at once
    for k in range(nfn):
        prev_val[k] = _event_value(k, cpoly, lw, ld, d, 0.0, w0, wd0)
        mag = abs(cpoly[k, 0])
        for r in range(d):
            mag += abs(lw[k, r] * w0[r]) + abs(ld[k, r] * wd0[r])
        val_tol[k] = 1e-12 * mag
        der = cpoly[k, 1]
        for r in range(d):
            der += lw[k, r] * wd0[r] + ld[k, r] * wdd0[r]
        tol0 = 1e-12 * (abs(cpoly[k, 0]) + 1e-30)
        if t_begin == 0.0 and (prev_val[k] < -tol0 or (prev_val[k] <= tol0 and der < 0.0)):
            if kind == EV_NONE:
                kind = kinds[k]
                t_event = 0.0
    while kind == EV_NONE and tau < horizon:
        hs = min(hstep, horizon - tau)
        if horizon - tau - hs < 1e-3 * hstep:
            hs = horizon - tau
        _rk4_step(tb, i, p, d, w, vcmd, hs, wnew, k1, k2, k3, k4, tmp)
        _rhs(tb, i, p, d, wnew, vcmd, wd)
        best_theta = hs
        for k in range(nfn):
            val = _event_value(k, cpoly, lw, ld, d, tau + hs, wnew, wd)
            if val <= 0.0 and prev_val[k] >= -val_tol[k]:
                lo = 0.0
                hi = hs
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    _rk4_step(tb, i, p, d, w, vcmd, mid, tmp, k1, k2, k3, k4, buf)
                    _rhs(tb, i, p, d, tmp, vcmd, buf2)
                    if _event_value(k, cpoly, lw, ld, d, tau + mid, tmp, buf2) <= 0.0:
                        hi = mid
                    else:
                        lo = mid
                if hi < best_theta or kind == EV_NONE:
                    best_theta = hi
                    kind = kinds[k]
            prev_val[k] = val
        if recording:
            t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
            while t_s <= t_now + tau + best_theta and stats[i, S_REC] < rec.shape[0]:
                sub = max(t_s - t_now - tau, 0.0)
                _rk4_step(tb, i, p, d, w, vcmd, sub, tmp, k1, k2, k3, k4, buf)
                _rhs(tb, i, p, d, tmp, vcmd, buf2)
                _sample_at(
                    tb, gr, x, ix, i, ws, tmp, buf2, tau + sub, t_now + tau + sub, rec, stats
                )
                t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
        if kind != EV_NONE:
            _rk4_step(tb, i, p, d, w, vcmd, best_theta, wnew, k1, k2, k3, k4, tmp)
            tau += best_theta
            for r in range(d):
                w[r] = wnew[r]
            t_event = tau
            break
        tau += hs
        for r in range(d):
            w[r] = wnew[r]
        if mode == FLIGHT:
            _unpack_w(x, i, n, d, w, vcmd)
            _body_at(tb, gr, x, ix, i, n, mode, slip, body0, w0, w, wd, tau, mu)
            _note_heights(tb, gr, x, ix, i, n, stats)
    if kind == EV_NONE:
        t_event = horizon
    if mode == FLIGHT:
        _flight_apex(tb, gr, ix, i, body0, t_event, x, stats)
    _rhs(tb, i, p, d, w, vcmd, wd)
    return t_event, kind


@njit(cache=True, error_model="numpy", _nrt=False)
def _end_piece(tb, gr, x, ix, i, t_now, t_event, t_stop, kind, stats, ws):
    """Move the lane to the end of a piece that started at t_now (s) and lasted t_event
    (s) (w, w' there in ws[W_W], ws[W_WD]); account the piece's airborne or slip time and
    heights. Returns OK or ERR_NONFINITE."""
    n, d, mode, slip, seg, mu, vcmd = _lane_context(tb, gr, x, ix, i)
    _unpack_w(x, i, n, d, ws[W_W], vcmd)
    _body_at(tb, gr, x, ix, i, n, mode, slip, ws[W_BODY0], ws[W_W0], ws[W_W], ws[W_WD], t_event, mu)
    if mode == FLIGHT or mode == WALL:
        stats[i, S_AIRBORNE] += t_event
        x[i, X_CYC_AIR] += t_event
    elif mode == SLIP:
        stats[i, S_SLIP_TIME] += t_event
    if kind == EV_NONE:
        x[i, X_T] = t_stop
    else:
        x[i, X_T] = t_now + t_event
    _note_heights(tb, gr, x, ix, i, n, stats)
    if not (
        math.isfinite(x[i, X_Y])
        and math.isfinite(x[i, X_Z])
        and math.isfinite(x[i, X_VY])
        and math.isfinite(x[i, X_VZ])
        and math.isfinite(x[i, X_QD])
    ):
        return ERR_NONFINITE
    return OK


@njit(cache=True, error_model="numpy", _nrt=False)
def _apply_event(tb, gr, x, ix, i, kind, stats, evlog, ws):
    """Apply the event ``kind`` that ended a piece (the event's own map first, then the
    contact consistency step, docs/model.md Sec. 7.2) and log it; returns a status."""
    n, d, mode, slip, seg, mu, vcmd = _lane_context(tb, gr, x, ix, i)
    if kind == EV_TOUCHDOWN:
        _touchdown(tb, gr, x, ix, i, n, stats)
    elif kind == EV_AHEAD:
        _cross_boundary(tb, gr, x, ix, i, n, True, stats)
    elif kind == EV_BEHIND:
        _cross_boundary(tb, gr, x, ix, i, n, False, stats)
    elif kind == EV_LIFTOFF and mode == SLIP:
        ix[i, I_MODE] = FLIGHT
        stats[i, S_LIFTOFFS] += 1.0
    elif kind == EV_OVER:
        # the foot pressed against the face reached its top: it is over the next segment.
        # Snap it onto the top (the root is within tolerance of it): a foot found a hair
        # below would count as touching down while it still rises
        ix[i, I_SEG] = seg + 1 if ix[i, I_WALL] > 0 else seg - 1
        x[i, X_Z] = gr.profile[i, G_HEIGHT, ix[i, I_SEG]] + _dot_q(tb, M_EZ, x, i, n, X_Q)
        ix[i, I_MODE] = FLIGHT
        ix[i, I_WALL] = 0
    elif kind == EV_SLIP_STOP:
        _enter_stick(tb, gr, x, ix, i, n)
    # stick lift-off and cone events: the consistency step picks flight or slip
    status = _resolve_contact(
        tb, gr, x, ix, i, n, d, vcmd, ws[W_W], ws[W_BUF], ws[W_BUF2], ws[W_TMP], stats, kind
    )
    row = int(stats[i, S_EVLOG])
    if row < evlog.shape[0]:
        evlog[row, L_T] = x[i, X_T]
        evlog[row, L_KIND] = kind
        evlog[row, L_MODE] = ix[i, I_MODE]
        evlog[row, L_FOOT_Y] = x[i, X_Y] - _dot_q(tb, M_EY, x, i, n, X_Q)
        evlog[row, L_FOOT_Z] = x[i, X_Z] - _dot_q(tb, M_EZ, x, i, n, X_Q)
        stats[i, S_EVLOG] = row + 1
    return status


@njit(cache=True, error_model="numpy", _nrt=False)
def _run_interval(tb, gr, x, ix, i, t_stop, stats, rec, cyc, evlog, opts, ws, wc, kinds):
    """Advance lane i to t_stop under the constant command x[VCMD]; returns status."""
    use_rk4 = opts[O_INTEGRATOR] > 0.5
    max_events = int(opts[O_MAX_EVENTS])
    n_events = 0
    # events at one and the same instant: after a few, searches start 1 ps later so
    # that the dynamics, not round-off, decide an ambiguous contact (a foot touching a
    # face or the ground with zero relative velocity and acceleration)
    last_event_t = -1.0
    same_instant = 0
    while True:
        t_now = x[i, X_T]
        horizon = t_stop - t_now
        if horizon <= 0.0:
            x[i, X_T] = t_stop
            return OK
        p = _phase_index(tb, gr, i, ix[i, I_MODE], ix[i, I_SLIP], ix[i, I_SEG])
        if tb.counts[i, C_NTERMS + tb.phases.shape[1] + p] == 0:
            return ERR_PHASE
        nfn, nt = _start_piece(tb, gr, x, ix, i, p, ws, wc, kinds)
        t_begin = 1e-12 if same_instant >= 3 else 0.0
        if use_rk4:
            t_event, kind = _rk4_piece(
                tb, gr, x, ix, i, p, nfn, horizon, t_begin, stats, rec, opts, ws, kinds
            )
        else:
            t_event, kind, status = _exact_piece(
                tb, gr, x, ix, i, p, nfn, nt, horizon, t_begin, stats, rec, opts, ws, wc, kinds
            )
            if status != OK:
                return status
        status = _end_piece(tb, gr, x, ix, i, t_now, t_event, t_stop, kind, stats, ws)
        if status != OK:
            return status
        if kind == EV_NONE:
            return OK
        t_abs = x[i, X_T]
        same_instant = same_instant + 1 if t_abs == last_event_t else 0
        last_event_t = t_abs
        n_events += 1
        stats[i, S_EVENTS] += 1.0
        if n_events > stats[i, S_MAX_EVENTS_HALF]:
            stats[i, S_MAX_EVENTS_HALF] = n_events
        if n_events > max_events:
            return ERR_EVENT_CAP
        status = _apply_event(tb, gr, x, ix, i, kind, stats, evlog, ws)
        if status != OK:
            return status


@njit(cache=True, error_model="numpy", _nrt=False)
def _piece_energy(
    tb, i, p, n, d, nt, mode, slip, mu, weq, a, w0, vcmd, body0, length, ca, cb, stats, x
):
    """Exact actuator work, damping and friction losses over one phase piece."""
    lam_row = tb.eigen[i, p, EG_LAM]
    wt_row = tb.phases[i, p, PH_WEIGHT]
    # damping: sum_r b_r int qd_r^2
    damp = 0.0
    for r in range(n):
        for j in range(nt):
            ca[j] = tb.eigen[i, p, EG_VEC + n + r, j] * a[j]
        damp += tb.modes[i, M_DAMP, r] * _product_integral(
            0.0, 0.0, ca, ca, 0.0, 0.0, lam_row, wt_row, nt, length
        )
    stats[i, S_DAMP] += damp
    # actuator work: int u kappa.qd
    work = 0.0
    if d > 2 * n:
        for j in range(nt):
            cb[j] = tb.eigen[i, p, EG_VEC + 2 * n, j] * a[j]
        for r in range(n):
            for j in range(nt):
                ca[j] = tb.eigen[i, p, EG_VEC + n + r, j] * a[j]
            work += tb.modes[i, M_GAIN, r] * _product_integral(
                0.0, 0.0, ca, cb, weq[2 * n], 0.0, lam_row, wt_row, nt, length
            )
    else:
        for r in range(n):
            q_end = weq[r]
            ex_sum = 0.0
            for j in range(nt):
                lam = lam_row[j]
                ex = np.exp(lam * length)
                ex_sum += wt_row[j] * (tb.eigen[i, p, EG_VEC + r, j] * a[j] * ex).real
            q_end += ex_sum
            work += tb.modes[i, M_GAIN, r] * vcmd * (q_end - w0[r])
    stats[i, S_W_ACT] += work
    if mode != SLIP:
        return
    # friction: mu M int (Fz/M) (s v_s) dt; Fz/M = g + ez.q'', s v_s = c0 + c1 t - (mu ez + s ey).qd
    for j in range(nt):
        lam = lam_row[j]
        acc_a = 0.0 + 0.0j
        acc_b = 0.0 + 0.0j
        for r in range(n):
            v_qd = tb.eigen[i, p, EG_VEC + n + r, j]
            acc_a += tb.modes[i, M_EZ, r] * v_qd * lam
            acc_b -= (mu * tb.modes[i, M_EZ, r] + slip * tb.modes[i, M_EY, r]) * v_qd
        ca[j] = acc_a * a[j]
        cb[j] = acc_b * a[j]
    ez_qd0 = 0.0
    for r in range(n):
        ez_qd0 += tb.modes[i, M_EZ, r] * w0[n + r]
    r0 = slip * body0[2] + mu * ez_qd0
    r1 = -mu * tb.scalars[i, T_GRAVITY]
    stats[i, S_FRICTION_LOSS] += (
        mu
        * tb.scalars[i, T_MASS]
        * _product_integral(
            tb.scalars[i, T_GRAVITY], 0.0, ca, cb, r0, r1, lam_row, wt_row, nt, length
        )
    )


# ----------------------------------------------------------------------------- forcing
@njit(cache=True, error_model="numpy", _nrt=False)
def _close_cycle(x, i, stats, cyc):
    k = int(stats[i, S_CYCLES])
    apex = x[i, X_CYC_APEX]
    clear = x[i, X_CYC_FOOT]
    if k < cyc.shape[0]:
        cyc[k, C_T] = x[i, X_T]
        cyc[k, C_APEX] = apex
        cyc[k, C_CLEAR] = clear
        cyc[k, C_IMPACTS] = x[i, X_CYC_IMPACTS]
        cyc[k, C_AIR] = x[i, X_CYC_AIR]
    stats[i, S_CYCLES] += 1.0
    if x[i, X_CYC_IMPACTS] > 0.0:
        stats[i, S_CYC_IMPACT] += 1.0
    stats[i, S_APEX_SUM] += apex
    stats[i, S_APEX_SQ] += apex * apex
    stats[i, S_CLEAR_SUM] += clear
    x[i, X_CYC_APEX] = -1e300
    x[i, X_CYC_FOOT] = -1e300
    x[i, X_CYC_IMPACTS] = 0.0
    x[i, X_CYC_AIR] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _leg_at_rest(tb, gr, x, ix, i, n, d, vcmd_before, w, buf):
    """docs/model.md Sec. 10.3: in stance and the leg's deviation energy below 0.05^2 of
    reference."""
    if ix[i, I_MODE] != STICK and ix[i, I_MODE] != SLIP:
        return False
    _pack_w(x, i, n, d, w)
    for r in range(d):
        buf[r] = tb.phases[i, 1, PH_WEQ0, r] + tb.phases[i, 1, PH_WEQ1, r] * vcmd_before
    dev = 0.0
    for r in range(n):
        dq = w[r] - buf[r]
        dev += 0.5 * tb.modes[i, M_STIFF, r] * dq * dq
        for c in range(n):
            dev += 0.5 * w[n + r] * tb.modes[i, M_STANCE + r, c] * w[n + c]
    ref = tb.scalars[i, T_REST_COEF] * vcmd_before * vcmd_before
    return dev < 0.0025 * ref


@njit(cache=True, error_model="numpy", _nrt=False)
def _advance_lane(
    tb,
    gr,
    x,
    ix,
    i,
    freq_hz,
    volt_v,
    duration_s,
    stats,
    status,
    rec,
    cyc,
    evlog,
    opts,
    ws,
    wc,
    kinds,
):
    """Advance lane i by duration_s under a square wave of freq_hz, amplitude volt_v."""
    n = tb.counts[i, C_NMODES]
    d = tb.counts[i, C_DIM]
    for c in range(NSTAT):
        stats[i, c] = 0.0
    stats[i, S_COM_MAX] = -1e300
    stats[i, S_COM_MIN] = 1e300
    stats[i, S_FOOT_MAX] = -1e300
    stats[i, S_FOOT_MIN] = 1e300
    stats[i, S_DURATION] = duration_s
    status[i] = OK
    y_start = x[i, X_Y]
    _note_heights(tb, gr, x, ix, i, n, stats)
    t_end = x[i, X_T] + duration_s
    omega = _TWO_PI * freq_hz
    theta = x[i, X_THETA]
    positive_half = theta < math.pi
    level = volt_v if positive_half else -volt_v
    if level != x[i, X_VCMD]:
        to_next = ((math.pi - theta) if positive_half else (_TWO_PI - theta)) / omega
        stats[i, S_ENERGY] += _signed_energy(tb, i, x[i, X_U], level, to_next)
        stats[i, S_SWITCHES] += 1.0
        x[i, X_VCMD] = level
        st = _resolve_contact(
            tb, gr, x, ix, i, n, d, level, ws[W_W], ws[W_BUF], ws[W_BUF2], ws[W_TMP], stats, EV_NONE
        )
        if st != OK:
            status[i] = st
            return
    if rec.shape[0] > 0 and opts[O_REC_DT] > 0.0 and stats[i, S_REC] == 0.0:
        if x[i, X_T] >= opts[O_REC_T0]:
            _record_sample(tb, gr, x, ix, i, n, rec, stats)
    while True:
        t_now = x[i, X_T]
        dtheta = (math.pi - theta) if theta < math.pi else (_TWO_PI - theta)
        t_switch = t_now + dtheta / omega
        if t_switch >= t_end - 1e-12 * max(1.0, abs(t_end)):
            st = _run_interval(tb, gr, x, ix, i, t_end, stats, rec, cyc, evlog, opts, ws, wc, kinds)
            if st != OK:
                status[i] = st
                return
            theta = theta + omega * (t_end - t_now)
            if theta >= _TWO_PI:
                theta -= _TWO_PI
            if theta >= _TWO_PI or theta < 0.0:
                theta = 0.0
            break
        st = _run_interval(tb, gr, x, ix, i, t_switch, stats, rec, cyc, evlog, opts, ws, wc, kinds)
        if st != OK:
            status[i] = st
            return
        up = theta >= math.pi
        theta = 0.0 if up else math.pi
        old = x[i, X_VCMD]
        new = volt_v if up else -volt_v
        at_rest = _leg_at_rest(tb, gr, x, ix, i, n, d, old, ws[W_W], ws[W_BUF])
        if up:
            stats[i, S_UP] += 1.0
            if at_rest:
                stats[i, S_UP_REST] += 1.0
            _close_cycle(x, i, stats, cyc)
        else:
            stats[i, S_DOWN] += 1.0
            if at_rest:
                stats[i, S_DOWN_REST] += 1.0
        stats[i, S_ENERGY] += _signed_energy(tb, i, x[i, X_U], new, math.pi / omega)
        stats[i, S_SWITCHES] += 1.0
        x[i, X_VCMD] = new
        st = _resolve_contact(
            tb, gr, x, ix, i, n, d, new, ws[W_W], ws[W_BUF], ws[W_BUF2], ws[W_TMP], stats, EV_NONE
        )
        if st != OK:
            status[i] = st
            return
    x[i, X_THETA] = theta
    x[i, X_T] = t_end
    stats[i, S_PROGRESS] = x[i, X_Y] - y_start


@njit(cache=True, parallel=True, error_model="numpy")
def advance_batch(
    tb,
    gr,
    x,
    ix,
    freq_hz,
    volt_v,
    duration_s,
    stats,
    status,
    rec,
    cyc,
    evlog,
    opts,
    work,
    cwork,
    iwork,
):
    """Advance every lane by its own duration, frequency and voltage (parallel lanes).

    Shapes: x (N, NX), ix (N, NI), freq_hz/volt_v/duration_s (N,), stats (N, NSTAT),
    status (N,) int64; rec (R, NREC), cyc (C, NCYC) and evlog (E, NLOG) are dense-sample,
    per-cycle and event-log buffers filled for lane 0 only (pass zero-row arrays in
    batched use); opts (NOPT,); work (N, NWORK, max(D, 4)), cwork (N, NCWORK, max(D, 4))
    complex and iwork (N, MAX_FN) int64 are scratch.
    """
    for i in prange(x.shape[0]):
        _advance_lane(
            tb,
            gr,
            x,
            ix,
            i,
            freq_hz[i],
            volt_v[i],
            duration_s[i],
            stats,
            status,
            rec if i == 0 else rec[:0],
            cyc if i == 0 else cyc[:0],
            evlog if i == 0 else evlog[:0],
            opts,
            work[i],
            cwork[i],
            iwork[i],
        )


@njit(cache=True, error_model="numpy")
def advance_serial(
    tb,
    gr,
    x,
    ix,
    freq_hz,
    volt_v,
    duration_s,
    stats,
    status,
    rec,
    cyc,
    evlog,
    opts,
    work,
    cwork,
    iwork,
):
    """Same as :func:`advance_batch` on one thread (used for one lane)."""
    for i in range(x.shape[0]):
        _advance_lane(
            tb,
            gr,
            x,
            ix,
            i,
            freq_hz[i],
            volt_v[i],
            duration_s[i],
            stats,
            status,
            rec if i == 0 else rec[:0],
            cyc if i == 0 else cyc[:0],
            evlog if i == 0 else evlog[:0],
            opts,
            work[i],
            cwork[i],
            iwork[i],
        )
