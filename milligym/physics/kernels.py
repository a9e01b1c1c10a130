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
from typing import NamedTuple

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
# phases (N, P = 3 + 2 S, 7 + D, D): vectors first, then the D rows of A
PH_B0, PH_B1, PH_WEQ0, PH_WEQ1, PH_WEIGHT = 0, 1, 2, 3, 4
PH_ABS_LAM = 5  # |lambda_j| of each modal term (1/s)
PH_FOOT_AMP = 6  # sum_r |e_z,r| |vec_rj|: foot-height swing per unit modal amplitude
PH_A = 7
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
NWORK = W_ROOT_MAG + 1
# per-lane complex workspace rows (N, NCWORK, max(D, 4)), one entry per modal term j
WC_AMP = 0  # modal amplitudes a = vinv (w0 - weq)
WC_COEF = WC_AMP + 1  # MAX_FN rows: modal coefficients C_j of each event function
WC_CA = WC_COEF + MAX_FN  # energy integrals: coefficients of the first factor
WC_CB = WC_CA + 1  # energy integrals: coefficients of the second factor
WC_ROOT_EXP = WC_CB + 1  # root search: e^{lambda_j t} at its last evaluation point
WC_EVENT_EXP = WC_ROOT_EXP + 1  # e^{lambda_j t} at the piece's event (the accepted root)
NCWORK = WC_EVENT_EXP + 1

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
# columns written by the sagittal kernel only (zero for the symmetric one)
S_TUMBLED = 33  # 1: the lane has tumbled (now or earlier; further calls are no-ops)
S_TUMBLE_T = 34  # time of the tumble (s), -1 if none
S_NOFOOT_T = 35  # time with no foot on the ground (s)
S_FOOTUP_T = 36  # time with at least one foot off the ground (s)
S_PITCH_MAX = 37  # largest |pitch| at piece ends (rad)
S_MOD_IMPACTS = 38  # impacts of module k's foot at 38 + k (4 columns)
S_SENSE_RMS = 42  # RMS of module k's sensed charge kappa.q (C) at 42 + k
S_SENSE_AMP = 46  # lock-in amplitude of it at the drive frequency (C) at 46 + k
S_SENSE_PHASE = 50  # lock-in phase against sin(drive phase) (rad) at 50 + k
S_UNRESOLVED = 54  # instants without a consistent contact configuration (kept; should stay 0)
NSTAT = 55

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
    hysteresis: I_HYST = +1 after passing forward over start[seg] (or leaving the face
    there), -1 after passing backward over start[seg + 1] (or leaving the face there)."""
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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
def _w_add_term(tb, i, p, d, j, z, w, wd):
    """Add modal term j of phase p, z = a_j e^{lambda_j tau}, to w(tau) and w'(tau)."""
    zl = z * tb.eigen[i, p, EG_LAM, j]
    wt = tb.phases[i, p, PH_WEIGHT, j]
    for r in range(d):
        v = tb.eigen[i, p, EG_VEC + r, j]
        w[r] += wt * (v * z).real
        wd[r] += wt * (v * zl).real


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
        _w_add_term(tb, i, p, d, j, z, w, wd)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _w_from_exp(tb, i, p, d, nt, weq, a, ez, w, wd):
    """Same as :func:`_w_at` from the factors ez[j] = e^{lambda_j tau} (no exp/sin/cos)."""
    for r in range(d):
        w[r] = weq[r]
        wd[r] = 0.0
    for j in range(nt):
        _w_add_term(tb, i, p, d, j, a[j] * ez[j], w, wd)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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
def _first_root(
    c0,
    c1,
    c2,
    coef,
    k,
    lam_row,
    wt_row,
    nt,
    horizon,
    mag_row,
    abs_lam,
    t_begin,
    ez_row,
    shallow_dips,
):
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
    1e-12 g H^2 / 2 above the ground). Returns (t, evaluations). ``abs_lam`` holds the
    |lambda_j| (1/s, given), ``mag_row`` is scratch. A non-empty ``ez_row`` receives the
    factors e^{lambda_j t} of the last evaluation, i.e. of the root returned, so that the
    caller can propagate to it without transcendental calls. With ``shallow_dips`` a dip
    whose lowest point stays within the zero tolerance is no root either (the sagittal
    event search; the symmetric kernel keeps its event sequences bit for bit, docs/model.md
    Sec. 8.3).
    """
    scale_exp = 0.0
    lam_max = 0.0
    growth = 0.0
    for j in range(nt):
        mag_row[j] = wt_row[j] * abs(coef[k, j])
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
            if t == 0.0:
                # the search start (most searches begin there): e^0 = 1 without the
                # transcendental calls, bit for bit (exp(+-0) = cos(+-0) = 1, sin(x) = x
                # for x = +-0)
                ex = 1.0
                e_lt = complex(1.0, lam.imag * t)
            else:
                ex = math.exp(lam.real * t)
                e_lt = complex(ex * math.cos(lam.imag * t), ex * math.sin(lam.imag * t))
            if ez_row.shape[0] > 0:
                ez_row[j] = e_lt
            z = coef[k, j] * e_lt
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
            # A dip that the next derivative reverses within s_min, or so shallow that F
            # stays within tol of zero until it reverses (e.g. a foot whose acceleration
            # is -1e-10 m/s^2 at a lift-off decided within round-off: its lowest point,
            # 2 |f2|^3 / (3 f3^2) below, is far below round-off), is not a contact.
            if f0 < -tol:
                return t, it + 1
            if f1 < -tol1:
                if not (
                    f2 > 0.0
                    and (
                        -2.0 * f1 < f2 * s_min
                        or (shallow_dips and f1 * f1 <= 2.0 * f2 * (tol + f0))
                    )
                ):
                    return t, it + 1
            elif f1 <= tol1:
                if f2 < -tol2:
                    if not (
                        f3 > 0.0
                        and (
                            -3.0 * f2 < f3 * s_min
                            or (shallow_dips and -2.0 * f2 * f2 * f2 <= 3.0 * f3 * f3 * (tol + f0))
                        )
                    ):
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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
    # a face is where the segment ends, without the pass-over hysteresis (a foot that
    # left the face must move past it by the hysteresis before it hits it again)
    y_face = gr.profile[i, G_START, seg + 1] if ahead else gr.profile[i, G_START, seg]
    if mode == FLIGHT:
        foot_z = x[i, X_Z] - _dot_q(tb, M_EZ, x, i, n, X_Q)
        if foot_z > h_next:
            ix[i, I_SEG] = nxt
            ix[i, I_HYST] = 1 if ahead else -1
            return
        x[i, X_Y] = y_face + _dot_q(tb, M_EY, x, i, n, X_Q)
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
            x[i, X_YF] = y_face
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
    x[i, X_Y] = y_face + _dot_q(tb, M_EY, x, i, n, X_Q)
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
                _leave_face(ix, i, side)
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
            _leave_face(ix, i, wall)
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
            _leave_face(ix, i, wall)
            stats[i, S_LIFTOFFS] += 1.0
            return OK
        return ERR_CONSISTENCY
    return ERR_CONSISTENCY


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _leave_face(ix, i, wall):
    """The foot flies off (``wall``: the face it touched, +1 ahead, -1 behind, 0 none).

    A face it leaves gets the pass-over hysteresis: the foot must move
    ``BOUNDARY_HYSTERESIS_M`` into it before it hits it again. At a release the face
    force, the foot's normal speed and its free acceleration into the face are all zero,
    so the flight's boundary function starts at a double root that round-off can put on
    either side; without the hysteresis the foot re-hit the face at the same instant
    (then every picosecond) until the event cap stopped the run."""
    ix[i, I_MODE] = FLIGHT
    if wall != 0:
        ix[i, I_HYST] = -wall
    ix[i, I_WALL] = 0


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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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
        bound += tb.phases[i, p, PH_WEIGHT, j] * tb.phases[i, p, PH_FOOT_AMP, j] * abs(a[j])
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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
    abs_lam = tb.phases[i, p, PH_ABS_LAM]
    ez_search = wc[WC_ROOT_EXP]
    ez_event = wc[WC_EVENT_EXP]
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
            ez_search,
            False,
        )
        stats[i, S_ROOT_ITERATIONS] += n_eval
        if root == -2.0:
            return t_event, kind, ERR_ROOT
        if root >= 0.0 and (kind == EV_NONE or root < t_event):
            t_event = root
            kind = kinds[k]
            for j in range(nt):
                ez_event[j] = ez_search[j]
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
    if kind == EV_NONE:
        _w_at(tb, i, p, d, nt, weq, a, t_event, w, wd)
    else:
        _w_from_exp(tb, i, p, d, nt, weq, a, ez_event, w, wd)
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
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


# =============================================================================================
# SAGITTAL KERNEL: leg modules and body pitch (docs/model_sagittal.md)
# =============================================================================================
# The robot of milligym.physics.sagittal in generalised coordinates
#     Q = (y, z, theta, q_1 .. q_n)          (modes of every module, module by module)
# with M diag(M, M, J, m..) (J -> infinity when pitch is locked: its inverse is 0), K and B
# diagonal, generalised drive/gravity force f = f0 + gain V. A contact c is a point with
#     p_c = anchor_c + G_c Q            (linearised kinematics, constant 2 x n Jacobian)
#     p_c = r + R(theta) (a_c - E_c q_c)  (exact kinematics, RK4 reference only)
# A configuration gives every contact a mode (off, stick, slip +/-; 2 bits per contact in
# an int64 code). Stick rows: G_cy, G_cz (force F_y, F_z); slip rows: G_cz with the force
# row H = G_cz - s mu G_cy (F_y = -s mu F_z). Multipliers: D lam = -(G a_free + gamma),
# D = G M^-1 H^T, a_free = M^-1 (f - B Q' - K Q), Q'' = a_free + M^-1 H^T lam (gamma: the
# exact kinematics' velocity-product terms, 0 when linearised).
#
# Exact propagation (tables built in milligym.physics.sagittal_tables, lazily: a lane that
# enters a configuration without a table returns SG_NEED_CONFIG at the start of that
# piece, Python builds it and the call resumes): Q = Rc rho + N xi with N an orthonormal
# basis of null(G) and rho = Rc^T Q frozen in the piece, z = (xi, xi') obeys z' = A z + b,
# b = b0 + b1 V + B_rho rho. A is split into its nilpotent part (rigid directions, index
# <= 2, projector PN) and the rest (eigen-decomposed, Drazin inverse AD):
#     z(t) = p0 + p1 t + p2 t^2 + sum_j w_j Re(v_j a_j e^{lambda_j t})
#     p0 = PN z0 - AD b,  p1 = A PN z0 + PN b,  p2 = A PN b / 2,  a = vinv (z0 + AD b)
# so every state component and every event function (contact gaps, normal forces, cone
# margins, slip velocities, pitch margins) keeps the form the rigorous _first_root
# search handles.

SG_NQ = 11  # generalised coordinates: y, z, theta + 4 modules x 2 modes
SG_NC = 8  # contacts: 4 feet + 4 rigid points
SG_DM = 2 * SG_NQ  # reduced state dimension
SG_NR = 2 * SG_NC  # constraint rows
SG_NFN = 3 * SG_NC + 2  # event functions
SG_W = 32  # workspace row width (>= SG_DM + 4, >= SG_NR + 2)
# complex workspace rows (wc): 0 modal amplitudes, 1 .. SG_NFN event-function coefficients,
# SG_NFN + 1, + 2 energy-integral factors, then e^{lambda_j t} at the root search's last
# evaluation and at the piece's event (the accepted root)
SWC_ROOT_EXP = SG_NFN + 3
SWC_EVENT_EXP = SG_NFN + 4
SG_NWC = SG_NFN + 5

CM_OFF, CM_STICK, CM_SLIP_P, CM_SLIP_N = 0, 1, 2, 3
RO_FOOT, RO_FLANGE, RO_CORNER = 0, 1, 2

# robot scalars sf (R, SG_NSF)
SS_M, SS_J, SS_G, SS_VSTICK, SS_CAP, SS_RESTCOEF = 0, 1, 2, 3, 4, 5
SS_COR, SS_MU, SS_MUIMP, SS_HREF, SS_TUMBLE, SS_LSCALE = 6, 7, 8, 9, 10, 11
SG_NSF = 12
# robot ints si (R, SG_NSI)
SI_NQ, SI_K, SI_C, SI_LOCKED, SI_LITERAL = 0, 1, 2, 3, 4
SG_NSI = 5
# robot vectors sv (R, SG_NSV, SG_NQ)
SV_MASS, SV_MINV, SV_K, SV_B, SV_GAIN, SV_F0, SV_EY, SV_EZ = 0, 1, 2, 3, 4, 5, 6, 7
SG_NSV = 8
# contact geometry cg (R, SG_NC, SG_NCG): body-frame anchor, linear Jacobian rows
CG_AY, CG_AZ = 0, 1
CG_GY = 2
CG_GZ = 2 + SG_NQ
SG_NCG = 2 + 2 * SG_NQ
# configuration ints cint (R, S, SG_NCI)
CI_R, CI_D, CI_NT, CI_NROW = 0, 1, 2, 3
CI_ROWC = 4
CI_ROWD = 4 + SG_NR
SG_NCI = 4 + 2 * SG_NR
# force maps cL (R, S, SG_NR, SG_NCL): Lz (SG_DM), Lrho (SG_NQ), l0, l1
CL_RHO = SG_DM
CL_L0 = SG_DM + SG_NQ
CL_L1 = CL_L0 + 1
SG_NCL = CL_L1 + 1

# lane state x (N, SG_NX)
XS_Q = 0
XS_QD = SG_NQ
XS_T = 2 * SG_NQ
XS_PH = XS_T + 1  # square-wave phase at time XS_PHT, in [0, 2 pi)
XS_PHT = XS_PH + 1
XS_VCMD = XS_PHT + 1
XS_TEND = XS_VCMD + 1
XS_YSTART = XS_TEND + 1
XS_GROUND = XS_YSTART + 1
XS_CYC_APEX = XS_GROUND + 1
XS_CYC_FOOT = XS_CYC_APEX + 1
XS_CYC_IMPACTS = XS_CYC_FOOT + 1
XS_CYC_AIR = XS_CYC_IMPACTS + 1
XS_TUMBLE_T = XS_CYC_AIR + 1
SG_NX = XS_TUMBLE_T + 1
# lane ints ix (N, SG_NI)
IS_ROBOT, IS_CODE, IS_NEED, IS_TUMBLED, IS_STARTED = 0, 1, 2, 3, 4
SG_NI = 5

SG_NEED_CONFIG = 6  # status: a configuration table is missing (Python fills it, resumes)
# a stalled event sequence: this many events, each within _SG_BURST_S (s) of the burst's first
_SG_BURST_EVENTS = 200
_SG_BURST_S = 1e-9
_SG_TUMBLE = -7  # internal: the lane tumbled during this piece
_SG_UNRESOLVED = -8  # internal: no consistent configuration at an instant (kept, counted)

# event kinds
SE_TOUCH, SE_LIFT, SE_CONE_POS, SE_CONE_NEG, SE_SLIPSTOP, SE_TUMBLE = 0, 1, 2, 3, 4, 5
SE_NONE = -1

# options: O_INTEGRATOR 0 exact, 1 RK4 (linearised kinematics), 2 RK4 (exact R(theta))
SG_RK4_EXACT = 2

# sagittal dense samples
SR_T, SR_Y, SR_Z, SR_TH, SR_VY, SR_VZ, SR_THD, SR_VCMD, SR_CODE = range(9)
SR_FEET = 9  # foot k: y at 9 + 2k, z at 10 + 2k
SG_NREC = 9 + 2 * 4

# workspace rows ws (NWS, SG_W)
SW_Q0, SW_QD0, SW_Z0, SW_B, SW_WEQ, SW_P0, SW_P1, SW_P2, SW_Z, SW_ZD = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
SW_RHO, SW_AF, SW_ACC, SW_LAM, SW_ACCD, SW_LAMD, SW_T1, SW_T2, SW_MAG = (
    10,
    11,
    12,
    13,
    14,
    15,
    16,
    17,
    18,
)  # row 19 is free (|lambda_j| moved into the slot tables, tb.cabsl)
SW_ZD0, SW_K1, SW_K2, SW_K3, SW_K4, SW_ST, SW_SN, SW_S0, SW_EVP, SW_EVT = (
    20,
    21,
    22,
    23,
    24,
    25,
    26,
    27,
    28,
    29,
)
SW_EVV, SW_DRIFT, SW_T3, SW_QS, SW_QDS, SW_T4 = 30, 31, 32, 33, 34, 35
SG_NWS = 36
# matrices wm (SG_NWM, SG_NR, SG_W): constraint rows, force rows, D | rhs
WM_G, WM_H, WM_D, WM_G2 = 0, 1, 2, 3
SG_NWM = 4
# event coefficients we (SG_NFN, SG_W): c0/c1/c2 of each event function in the last columns
# (the functional's row over z is the slot's, tb.cevr; columns [0, D) are unused)
WE_C0, WE_C1, WE_C2 = SG_W - 3, SG_W - 2, SG_W - 1
# ints wi (SG_NWI, SG_W): event kinds, event contacts, pivots, row contacts, row dirs, misc
WI_KIND, WI_CON, WI_PIV, WI_ROWC, WI_ROWD, WI_MISC, WI_SUGG = 0, 1, 2, 3, 4, 5, 6
SG_NWI = 7


class SagStatic(NamedTuple):
    """The static arrays of a sagittal table (``SagArrays`` in sagittal_tables.py: its
    scalars, per-coordinate vectors and contact geometry), without the per-slot ones.

    The contact decisions, impacts, RK4 steps and statistics read only these and take
    them as this tuple (``tbs``) instead of the whole table: numba passes every array of
    an argument unpacked (pointer, shape, strides), so a call with the table's 22 arrays
    pushed about 250 words, with these six about 60 (docs/performance.md). The fields are
    the table's own arrays (no copy) under the same names, so a function reads ``tb.sf``
    alike from either."""

    sf: np.ndarray
    si: np.ndarray
    sv: np.ndarray
    svi: np.ndarray
    cg: np.ndarray
    cgi: np.ndarray


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_static(tb):
    return SagStatic(tb.sf, tb.si, tb.sv, tb.svi, tb.cg, tb.cgi)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_cmode(code, c):
    return (code >> (2 * c)) & 3


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_with(code, c, m):
    return (code & ~(3 << (2 * c))) | (m << (2 * c))


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_point(tb, r, c, q, qd, exact, gy, gz):
    """Contact c: position, velocity and drift (p_y, p_z, v_y, v_z, gamma_y, gamma_z) in SI;
    its Jacobian rows into gy, gz. Exact kinematics: p = r + R(theta) b, b = a - E q, so
    dp/dtheta = S R b, dp/dq_i = -R e_i and p'' = G Q'' - theta'^2 R b + 2 theta' S R b'."""
    nq = tb.si[r, SI_NQ]
    if not exact:
        py = tb.cg[r, c, CG_AY]
        pz = tb.cg[r, c, CG_AZ]
        vy = 0.0
        vz = 0.0
        for j in range(nq):
            a = tb.cg[r, c, CG_GY + j]
            b = tb.cg[r, c, CG_GZ + j]
            gy[j] = a
            gz[j] = b
            py += a * q[j]
            pz += b * q[j]
            vy += a * qd[j]
            vz += b * qd[j]
        return py, pz, vy, vz, 0.0, 0.0
    th = q[2]
    cs = math.cos(th)
    sn = math.sin(th)
    k = tb.cgi[r, c, 0]
    by = tb.cg[r, c, CG_AY]
    bz = tb.cg[r, c, CG_AZ]
    bdy = 0.0
    bdz = 0.0
    for j in range(nq):
        gy[j] = 0.0
        gz[j] = 0.0
    if k >= 0:
        for j in range(3, nq):
            if tb.svi[r, j] == k:
                ey = tb.sv[r, SV_EY, j]
                ez = tb.sv[r, SV_EZ, j]
                by -= ey * q[j]
                bz -= ez * q[j]
                bdy -= ey * qd[j]
                bdz -= ez * qd[j]
                gy[j] = -(cs * ey - sn * ez)
                gz[j] = -(sn * ey + cs * ez)
    rby = cs * by - sn * bz
    rbz = sn * by + cs * bz
    rbdy = cs * bdy - sn * bdz
    rbdz = sn * bdy + cs * bdz
    gy[0] = 1.0
    gz[1] = 1.0
    gy[2] = -rbz
    gz[2] = rby
    thd = qd[2]
    py = q[0] + rby
    pz = q[1] + rbz
    vy = qd[0] - thd * rbz + rbdy
    vz = qd[1] + thd * rby + rbdz
    gam_y = -thd * thd * rby - 2.0 * thd * rbdz
    gam_z = -thd * thd * rbz + 2.0 * thd * rbdy
    return py, pz, vy, vz, gam_y, gam_z


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_rows(tb, r, code, q, qd, exact, mu, wm, wi, drift):
    """Constraint rows G, force rows H, drifts and row maps of configuration ``code``."""
    nq = tb.si[r, SI_NQ]
    nc = tb.si[r, SI_C]
    g_rows = wm[WM_G]
    h_rows = wm[WM_H]
    nrow = 0
    for c in range(nc):
        m = _sg_cmode(code, c)
        if m == CM_OFF:
            continue
        if m == CM_STICK:
            _, _, _, _, gmy, gmz = _sg_point(tb, r, c, q, qd, exact, g_rows[nrow], g_rows[nrow + 1])
            for j in range(nq):
                h_rows[nrow, j] = g_rows[nrow, j]
                h_rows[nrow + 1, j] = g_rows[nrow + 1, j]
            drift[nrow] = gmy
            drift[nrow + 1] = gmz
            wi[WI_ROWC, nrow] = c
            wi[WI_ROWD, nrow] = 0
            wi[WI_ROWC, nrow + 1] = c
            wi[WI_ROWD, nrow + 1] = 1
            nrow += 2
        else:
            s = 1.0 if m == CM_SLIP_P else -1.0
            _, _, _, _, gmy, gmz = _sg_point(tb, r, c, q, qd, exact, h_rows[nrow], g_rows[nrow])
            for j in range(nq):
                h_rows[nrow, j] = g_rows[nrow, j] - s * mu * h_rows[nrow, j]
            drift[nrow] = gmz
            wi[WI_ROWC, nrow] = c
            wi[WI_ROWD, nrow] = 1
            nrow += 1
    return nrow


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_build_d(tb, r, nq, nrow, g_rows, h_rows, dmat, eps):
    """dmat[:nrow, :nrow] = G M^-1 H^T (+ eps max|diag| I)."""
    big = 0.0
    for a in range(nrow):
        for b in range(nrow):
            acc = 0.0
            for j in range(nq):
                acc += g_rows[a, j] * tb.sv[r, SV_MINV, j] * h_rows[b, j]
            dmat[a, b] = acc
        big = max(big, abs(dmat[a, a]))
    if eps > 0.0:
        for a in range(nrow):
            dmat[a, a] += eps * big
    return big


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_lu(dmat, n, piv, big):
    """In-place LU with partial pivoting; False if a pivot is below 1e-10 of ``big``."""
    for k in range(n):
        p = k
        best = abs(dmat[k, k])
        for rr in range(k + 1, n):
            if abs(dmat[rr, k]) > best:
                best = abs(dmat[rr, k])
                p = rr
        piv[k] = p
        if best <= 1e-10 * big:
            return False
        if p != k:
            for cc in range(n):
                tmp = dmat[k, cc]
                dmat[k, cc] = dmat[p, cc]
                dmat[p, cc] = tmp
        inv = 1.0 / dmat[k, k]
        for rr in range(k + 1, n):
            f = dmat[rr, k] * inv
            dmat[rr, k] = f
            if f != 0.0:
                for cc in range(k + 1, n):
                    dmat[rr, cc] -= f * dmat[k, cc]
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_lu_solve(dmat, n, piv, rhs):
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = rhs[k]
            rhs[k] = rhs[p]
            rhs[p] = tmp
    for k in range(n):
        acc = rhs[k]
        for cc in range(k):
            acc -= dmat[k, cc] * rhs[cc]
        rhs[k] = acc
    for k in range(n - 1, -1, -1):
        acc = rhs[k]
        for cc in range(k + 1, n):
            acc -= dmat[k, cc] * rhs[cc]
        rhs[k] = acc / dmat[k, k]


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_factor(tb, r, nq, nrow, wm, wi):
    """Factor D = G M^-1 H^T (regularised by 1e-10 if singular: indeterminate stance)."""
    big = _sg_build_d(tb, r, nq, nrow, wm[WM_G], wm[WM_H], wm[WM_D], 0.0)
    if not _sg_lu(wm[WM_D], nrow, wi[WI_PIV], big):
        big = _sg_build_d(tb, r, nq, nrow, wm[WM_G], wm[WM_H], wm[WM_D], 1e-10)
        if not _sg_lu(wm[WM_D], nrow, wi[WI_PIV], 0.0):
            return False
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_dynamics(tb, r, code, q, qd, vcmd, exact, mu, ws, wm, wi, rates):
    """Constrained accelerations ws[SW_ACC], multipliers ws[SW_LAM] (N) of configuration
    ``code`` and, with ``rates``, their time derivatives (SW_ACCD, SW_LAMD). Returns the
    number of rows, or -1 if D is singular."""
    nq = tb.si[r, SI_NQ]
    af = ws[SW_AF]
    acc = ws[SW_ACC]
    lam = ws[SW_LAM]
    drift = ws[SW_DRIFT]
    for j in range(nq):
        af[j] = tb.sv[r, SV_MINV, j] * (
            tb.sv[r, SV_F0, j]
            + tb.sv[r, SV_GAIN, j] * vcmd
            - tb.sv[r, SV_K, j] * q[j]
            - tb.sv[r, SV_B, j] * qd[j]
        )
    nrow = _sg_rows(tb, r, code, q, qd, exact, mu, wm, wi, drift)
    g_rows = wm[WM_G]
    h_rows = wm[WM_H]
    if nrow > 0:
        if not _sg_factor(tb, r, nq, nrow, wm, wi):
            return -1
        for a in range(nrow):
            acc_a = drift[a]
            for j in range(nq):
                acc_a += g_rows[a, j] * af[j]
            lam[a] = -acc_a
        _sg_lu_solve(wm[WM_D], nrow, wi[WI_PIV], lam)
    for j in range(nq):
        extra = 0.0
        for a in range(nrow):
            extra += h_rows[a, j] * lam[a]
        acc[j] = af[j] + tb.sv[r, SV_MINV, j] * extra
    if rates:
        accd = ws[SW_ACCD]
        lamd = ws[SW_LAMD]
        for j in range(nq):
            accd[j] = tb.sv[r, SV_MINV, j] * (
                -tb.sv[r, SV_K, j] * qd[j] - tb.sv[r, SV_B, j] * acc[j]
            )
        if nrow > 0:
            for a in range(nrow):
                acc_a = 0.0
                for j in range(nq):
                    acc_a += g_rows[a, j] * accd[j]
                lamd[a] = -acc_a
            _sg_lu_solve(wm[WM_D], nrow, wi[WI_PIV], lamd)
            for j in range(nq):
                extra = 0.0
                for a in range(nrow):
                    extra += h_rows[a, j] * lamd[a]
                accd[j] += tb.sv[r, SV_MINV, j] * extra
    return nrow


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_kinetic(tb, r, qd):
    ke = 0.0
    for j in range(tb.si[r, SI_NQ]):
        ke += 0.5 * tb.sv[r, SV_MASS, j] * qd[j] * qd[j]
    return ke


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_mech_energy(tb, r, q, qd):
    """Kinetic + elastic + gravitational energy (J)."""
    e = _sg_kinetic(tb, r, qd)
    for j in range(tb.si[r, SI_NQ]):
        e += 0.5 * tb.sv[r, SV_K, j] * q[j] * q[j] - tb.sv[r, SV_F0, j] * q[j]
    return e


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_apply_impulse(tb, r, nq, nrow, h_rows, pi_row, qd):
    """Q' += M^-1 H^T Pi."""
    for j in range(nq):
        extra = 0.0
        for a in range(nrow):
            extra += h_rows[a, j] * pi_row[a]
        qd[j] += tb.sv[r, SV_MINV, j] * extra


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_project(tb, r, code, q, qd, exact, mu, ws, wm, wi, stats, i):
    """Make the active constraint velocities exactly zero with the M-orthogonal (ideal,
    frictionless) impulse; its tiny kinetic-energy loss goes to S_IMPACT_LOSS."""
    nq = tb.si[r, SI_NQ]
    nrow = _sg_rows(tb, r, code, q, qd, exact, 0.0, wm, wi, ws[SW_DRIFT])
    if nrow == 0:
        return True
    g_rows = wm[WM_G]
    rhs = ws[SW_T1]
    any_v = False
    for a in range(nrow):
        v = 0.0
        for j in range(nq):
            v += g_rows[a, j] * qd[j]
        rhs[a] = -v
        if v != 0.0:
            any_v = True
    if not any_v:
        return True
    if not _sg_factor(tb, r, nq, nrow, wm, wi):
        return False
    _sg_lu_solve(wm[WM_D], nrow, wi[WI_PIV], rhs)
    ke0 = _sg_kinetic(tb, r, qd)
    _sg_apply_impulse(tb, r, nq, nrow, wm[WM_H], rhs, qd)
    stats[i, S_IMPACT_LOSS] += ke0 - _sg_kinetic(tb, r, qd)
    return True


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_neg(f0, f1, s0, s1):
    return _goes_negative(f0, f1, 0.0, s0, s1, 1.0)


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_check(tb, r, code, code0, tmask, q, qd, vcmd, exact, mu, ws, wm, wi, ev_kind, ev_mask):
    """Is configuration ``code`` consistent at the state? 0 if yes, else 1 + 4 c + m: the
    first contact c that violates it and the mode m it should take instead; every
    violating contact's suggested mode is in wi[WI_SUGG] (-1 for the others).

    Stick: F_z >= 0 and |F_y| <= mu F_z, foot at rest tangentially; slip s: F_z >= 0 and,
    starting from rest, accelerating in direction s; off (a touching contact at rest
    normally): its normal acceleration >= 0. Values that are zero by construction are
    decided by their rates (_goes_negative). The event that just fired forbids the mode it
    ends for every contact in ``ev_mask`` (the contacts whose event of that kind fired at
    this instant: a lift-off or cone event found by the root search is the violation).
    """
    nq = tb.si[r, SI_NQ]
    nc = tb.si[r, SI_C]
    nrow = _sg_dynamics(tb, r, code, q, qd, vcmd, exact, mu, ws, wm, wi, True)
    if nrow < 0:
        return -1
    sugg = wi[WI_SUGG]
    first = 0
    for c in range(nc):
        sugg[c] = -1
    lam = ws[SW_LAM]
    lamd = ws[SW_LAMD]
    acc = ws[SW_ACC]
    accd = ws[SW_ACCD]
    fscale = tb.sf[r, SS_M] * tb.sf[r, SS_G]
    dscale = 0.0
    for a in range(nrow):
        fscale += abs(lam[a])
        dscale += abs(lamd[a])
    gy = ws[SW_T2]
    gz = ws[SW_T3]
    row = 0
    for c in range(nc):
        m = _sg_cmode(code, c)
        m0 = _sg_cmode(code0, c)
        _, _, vy, vz, gmy, gmz = _sg_point(tb, r, c, q, qd, exact, gy, gz)
        vscale = 1e-300
        ay = gmy
        az = gmz
        ayd = 0.0
        azd = 0.0
        for j in range(nq):
            vscale += abs(gy[j] * qd[j]) + abs(gz[j] * qd[j])
            ay += gy[j] * acc[j]
            az += gz[j] * acc[j]
            ayd += gy[j] * accd[j]
            azd += gz[j] * accd[j]
        in_ev = (ev_mask >> c) & 1 == 1
        at_rest_t = abs(vy) <= 1e-9 * vscale or (ev_kind == SE_SLIPSTOP and in_ev)
        if m == CM_STICK:
            fy = lam[row]
            fz = lam[row + 1]
            fyd = lamd[row]
            fzd = lamd[row + 1]
            row += 2
            forced = in_ev and m0 == CM_STICK
            if forced and ev_kind == SE_LIFT:
                sugg[c] = CM_OFF
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
            if forced and ev_kind == SE_CONE_POS:
                sugg[c] = CM_SLIP_N
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
            if forced and ev_kind == SE_CONE_NEG:
                sugg[c] = CM_SLIP_P
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
            if not at_rest_t:
                sugg[c] = CM_SLIP_P if vy > 0.0 else CM_SLIP_N
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
            if _sg_neg(fz, fzd, fscale, dscale + 1e-300):
                sugg[c] = CM_OFF
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
            if not math.isinf(mu):
                if _sg_neg(mu * fz - fy, mu * fzd - fyd, (1.0 + mu) * fscale, dscale + 1e-300):
                    sugg[c] = CM_SLIP_N
                    first = 1 + 4 * c + sugg[c] if first == 0 else first
                    continue
                if _sg_neg(mu * fz + fy, mu * fzd + fyd, (1.0 + mu) * fscale, dscale + 1e-300):
                    sugg[c] = CM_SLIP_P
                    first = 1 + 4 * c + sugg[c] if first == 0 else first
                    continue
        elif m != CM_OFF:
            s = 1.0 if m == CM_SLIP_P else -1.0
            fz = lam[row]
            fzd = lamd[row]
            row += 1
            if ev_kind == SE_LIFT and in_ev and m0 == m:
                sugg[c] = CM_OFF
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
            if _sg_neg(fz, fzd, fscale, dscale + 1e-300):
                sugg[c] = CM_OFF
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
            if at_rest_t:
                # slip from rest: the contact must accelerate in the slip direction; the
                # acceleration is zero up to the cone residual at a stick -> slip switch,
                # so a relative 1e-6 decides by the jerk (as the symmetric kernel does)
                ascale = 0.0
                for j in range(nq):
                    ascale += abs(gy[j] * acc[j])
                if _sg_neg(s * ay, s * ayd, 1e5 * ascale + 1e-300, abs(ayd) + 1e-300):
                    sugg[c] = CM_SLIP_N if s > 0.0 else CM_SLIP_P
                    first = 1 + 4 * c + sugg[c] if first == 0 else first
                    continue
            elif s * vy < 0.0:
                sugg[c] = CM_SLIP_P if vy > 0.0 else CM_SLIP_N
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
        elif (tmask >> c) & 1:
            if vz > 1e-9 * vscale:
                continue  # separating
            if ev_kind == SE_LIFT and in_ev:
                # the root search found its normal force reaching zero: the contact leaves
                # (its free normal acceleration is zero up to the search's residual, which
                # must not decide; model.md 7)
                continue
            ascale = abs(gmz)
            for j in range(nq):
                ascale += abs(gz[j] * acc[j])
            if _sg_neg(az, azd, ascale + 1e-300, abs(azd) + 1e-300):
                if at_rest_t:
                    sugg[c] = CM_STICK
                    first = 1 + 4 * c + sugg[c] if first == 0 else first
                    continue
                sugg[c] = CM_SLIP_P if vy > 0.0 else CM_SLIP_N
                first = 1 + 4 * c + sugg[c] if first == 0 else first
                continue
    return first


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_resolve(tb, r, code0, tmask, q, qd, vcmd, exact, mu, ws, wm, wi, ev_kind, ev_mask):
    """The consistent configuration at an instant (contact complementarity): greedy repair
    of the first violation, then, if that cycles, every assignment of the touching
    contacts by increasing distance from ``code0``. Returns (code, status)."""
    nc = tb.si[r, SI_C]
    seen = wi[WI_MISC]
    # all violating contacts repaired at once first: contacts that are alike (symmetric
    # modules) then change together, so a symmetric robot keeps its symmetry
    code = code0
    n_seen = 0
    for _ in range(8):
        res = _sg_check(
            tb, r, code, code0, tmask, q, qd, vcmd, exact, mu, ws, wm, wi, ev_kind, ev_mask
        )
        if res == 0:
            return code, OK
        if res < 0:
            break
        for c in range(nc):
            m = wi[WI_SUGG, c]
            if m >= 0:
                code = _sg_with(code, c, m)
        repeated = code == code0
        for k in range(n_seen):
            if seen[k] == code:
                repeated = True
        if repeated:
            break
        seen[n_seen] = code
        n_seen += 1
    code = code0
    n_seen = 0
    for _ in range(16):
        res = _sg_check(
            tb, r, code, code0, tmask, q, qd, vcmd, exact, mu, ws, wm, wi, ev_kind, ev_mask
        )
        if res == 0:
            return code, OK
        if res < 0:
            break
        c = (res - 1) // 4
        m = (res - 1) % 4
        if math.isinf(mu) and (m == CM_SLIP_P or m == CM_SLIP_N):
            break
        code = _sg_with(code, c, m)
        repeated = False
        for k in range(n_seen):
            if seen[k] == code:
                repeated = True
        if repeated or code == code0:
            break
        if n_seen < seen.shape[0]:
            seen[n_seen] = code
            n_seen += 1
    # exhaustive search over the touching contacts
    members = wi[WI_MISC]
    nmem = 0
    for c in range(nc):
        if (tmask >> c) & 1 or _sg_cmode(code0, c) != CM_OFF:
            members[nmem] = c
            nmem += 1
    if nmem > 6:
        return code0, ERR_CONSISTENCY
    n_modes = 2 if math.isinf(mu) else 4
    total = 1
    for _ in range(nmem):
        total *= n_modes
    for dist in range(nmem + 1):
        for combo in range(total):
            cand = code0
            rest = combo
            changes = 0
            for k in range(nmem):
                m = rest % n_modes
                rest //= n_modes
                c = members[k]
                cand = _sg_with(cand, c, m)
                if m != _sg_cmode(code0, c):
                    changes += 1
            if changes != dist:
                continue
            if (
                _sg_check(
                    tb, r, cand, code0, tmask, q, qd, vcmd, exact, mu, ws, wm, wi, ev_kind, ev_mask
                )
                == 0
            ):
                return cand, OK
    # no consistent configuration (a Painleve-type instant the tolerances cannot decide):
    # keep the configuration the event asked for (the lifting contacts off, the others as
    # they were); counted in S_UNRESOLVED
    keep = code0
    if ev_kind == SE_LIFT:
        for c in range(nc):
            if (ev_mask >> c) & 1:
                keep = _sg_with(keep, c, CM_OFF)
    return keep, _SG_UNRESOLVED


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_impact_rows(tb, r, nq, nc, q, qd, exact, mu_eff, im, tgt, v0y, v0z, wm, wi, pi_row):
    """Rows and right-hand sides of the impact system for the impact modes ``im``."""
    g_rows = wm[WM_G]
    h_rows = wm[WM_H]
    nrow = 0
    for c in range(nc):
        mi = im[c]
        if mi == 0 or mi == 5:
            continue
        if mi == 1:
            _sg_point(tb, r, c, q, qd, exact, g_rows[nrow], g_rows[nrow + 1])
            for j in range(nq):
                h_rows[nrow, j] = g_rows[nrow, j]
                h_rows[nrow + 1, j] = g_rows[nrow + 1, j]
            pi_row[nrow] = -v0y[c]
            pi_row[nrow + 1] = tgt[c] - v0z[c]
            wi[WI_ROWC, nrow] = c
            wi[WI_ROWC, nrow + 1] = c
            nrow += 2
        else:
            smu = 0.0
            if mi == 2:
                smu = mu_eff
            elif mi == 3:
                smu = -mu_eff
            _sg_point(tb, r, c, q, qd, exact, h_rows[nrow], g_rows[nrow])
            for j in range(nq):
                h_rows[nrow, j] = g_rows[nrow, j] - smu * h_rows[nrow, j]
            pi_row[nrow] = tgt[c] - v0z[c]
            wi[WI_ROWC, nrow] = c
            nrow += 1
    return nrow


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_impact_search(
    tb, r, nq, nc, q, qd, exact, mu_eff, mu_imp, imask, strict, vscale, ke0, ws, wm, wi
):
    """Complementary impact solution for the base modes ``wi[WI_KIND]``: subsets of the
    candidate contacts (those with a base mode that are not touching down; with
    ``strict`` the touching ones too) are made free (mode 5), by increasing size, until the
    impulses compress (within 1e-9 of their scale), sticking rows stay in the impact cone
    (else they slide), free contacts do not approach the ground (touching free ones: not
    slower than their restitution target) and the kinetic energy does not grow above
    ``ke0`` (J). An active contact's pull that would change its own normal velocity by
    less than v_stick is accepted. ``strict`` (the frictionless fallback) accepts no pull,
    on touching contacts either, and skips the energy test (its solution cannot gain).
    Leaves the modes in ``wi[WI_MISC]`` and the impulses in ``ws[SW_T1]``; returns the
    row count, -1 if no subset is complementary."""
    im = wi[WI_MISC]
    base = wi[WI_KIND]
    g_rows = wm[WM_G]
    v_stick = tb.sf[r, SS_VSTICK]
    cand = wi[WI_CON]
    tgt = ws[SW_T4]
    v0y = ws[SW_EVV]
    v0z = ws[SW_EVP]
    gy = ws[SW_T2]
    gz = ws[SW_T3]
    pi_row = ws[SW_T1]
    qd_try = ws[SW_QDS]
    n_cand = 0
    for c in range(nc):
        if base[c] != 0 and (strict or not (imask >> c) & 1):
            cand[n_cand] = c
            n_cand += 1
    n_sub = 1 << n_cand
    for size in range(n_cand + 1):
        for sub in range(n_sub):
            pop = 0
            for k in range(n_cand):
                pop += (sub >> k) & 1
            if pop != size:
                continue
            for c in range(nc):
                im[c] = base[c]
            for k in range(n_cand):
                if (sub >> k) & 1:
                    im[cand[k]] = 5
            ok = True
            nrow = 0
            for _ in range(10):
                nrow = _sg_impact_rows(
                    tb, r, nq, nc, q, qd, exact, mu_eff, im, tgt, v0y, v0z, wm, wi, pi_row
                )
                if nrow == 0:
                    break
                if not _sg_factor(tb, r, nq, nrow, wm, wi):
                    ok = False
                    break
                _sg_lu_solve(wm[WM_D], nrow, wi[WI_PIV], pi_row)
                changed = False
                ok = True
                # impulse scale: a pull smaller than 1e-9 of it is round-off, not a pull
                ptol = 0.0
                for a in range(nrow):
                    ptol = max(ptol, abs(pi_row[a]))
                ptol = 1e-9 * max(ptol, tb.sf[r, SS_M] * vscale) + 1e-300
                a = 0
                while a < nrow:
                    c = wi[WI_ROWC, a]
                    mi = im[c]
                    touching = (imask >> c) & 1
                    if mi == 1:
                        py = pi_row[a]
                        pz = pi_row[a + 1]
                        a += 2
                    else:
                        py = 0.0
                        pz = pi_row[a]
                        a += 1
                    if pz < -ptol and (strict or not touching):
                        # an active contact whose pull would change its own normal
                        # velocity by less than v_stick stays (the rule that makes a
                        # rebound slower than v_stick plastic: it collapses the
                        # nanosecond landing-and-lifting sequence of two coupled feet)
                        w_zz = 0.0
                        for j in range(nq):
                            w_zz += g_rows[a - 1, j] * tb.sv[r, SV_MINV, j] * wm[WM_H, a - 1, j]
                        if strict or -pz * w_zz > v_stick:
                            ok = False  # this contact would pull: another subset
                            break
                    if mi == 1 and not (
                        pz >= 0.0 and (math.isinf(mu_imp) or abs(py) <= mu_imp * pz)
                    ):
                        if strict:
                            continue  # a sticking contact of the configuration stays
                        if touching:
                            if v0y[c] != 0.0:
                                sg = 1.0 if v0y[c] > 0.0 else -1.0
                            else:
                                sg = -1.0 if py > 0.0 else 1.0
                        else:
                            sg = -1.0 if py > 0.0 else 1.0
                        im[c] = 4 if mu_eff == 0.0 else (2 if sg > 0.0 else 3)
                        changed = True
                        break
                    if mi != 1 and pz < 0.0 and touching and mi != 4:
                        im[c] = 4  # sliding impulse would pull: frictionless (counted)
                        changed = True
                        break
                if not ok or not changed:
                    break
            if not ok:
                continue
            # free contacts must not approach the ground faster than their target
            for j in range(nq):
                qd_try[j] = qd[j]
            if nrow > 0:
                _sg_apply_impulse(tb, r, nq, nrow, wm[WM_H], pi_row, qd_try)
            for k in range(n_cand):
                if (sub >> k) & 1:
                    c = cand[k]
                    _, _, _, vz, _, _ = _sg_point(tb, r, c, q, qd_try, exact, gy, gz)
                    if vz < tgt[c] - 1e-9 * vscale:
                        ok = False
            # nor may the impact create kinetic energy (restitution and friction on coupled
            # contacts can; the frictionless complementarity impact cannot)
            if not strict and _sg_kinetic(tb, r, qd_try) > ke0 * (1.0 + 1e-9) + 1e-30:
                ok = False
            if ok:
                return nrow
    return -1


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_impact(tb, r, code, imask, q, qd, exact, ground, ws, wm, wi, stats, i):
    """Multi-contact impact (docs/model_sagittal.md Sec. 4). Contacts in ``imask`` touch
    down: restitution alpha on their normal velocity (plastic below v_stick), tangential
    velocity stopped if the impulse stays in the impact cone, else sliding on the cone
    opposing the pre-impact tangential velocity. Sticking contacts of ``code`` keep zero
    velocity, slipping ones zero normal velocity with friction on the cone. Impulses
    solve the Delassus system (G M^-1 H^T) Pi = v_target - G Q'. Complementarity for the
    active contacts: each either takes a compressive impulse and keeps zero normal
    velocity, or takes none and separates (normal velocity >= 0); the subsets of
    separating contacts are tried by increasing size. Where no subset is complementary, or
    the solution would gain kinetic energy, the frictionless complementarity impact over
    every touching and active contact (sticking ones keep their tangential row) is used
    instead. Returns the configuration
    after, -1 if not even that has a solution.
    """
    nq = tb.si[r, SI_NQ]
    nc = tb.si[r, SI_C]
    cor = tb.sf[r, SS_COR]
    mu_imp = tb.sf[r, SS_MUIMP]
    mu_st = tb.sf[r, SS_MU]
    mu_eff = mu_imp if not math.isinf(mu_imp) else (mu_st if not math.isinf(mu_st) else 0.0)
    v_stick = tb.sf[r, SS_VSTICK]
    h_rows = wm[WM_H]
    im = wi[WI_MISC]  # per contact: 0 none, 1 stick, 2 slide+, 3 slide-, 4 frictionless, 5 free
    base = wi[WI_KIND]  # impact mode before the cone iteration
    tgt = ws[SW_T4]
    v0y = ws[SW_EVV]
    v0z = ws[SW_EVP]
    gy = ws[SW_T2]
    gz = ws[SW_T3]
    pi_row = ws[SW_T1]
    # snap the body so that the first touching contact is exactly on the ground
    for c in range(nc):
        if (imask >> c) & 1:
            _, pz, _, _, _, _ = _sg_point(tb, r, c, q, qd, exact, gy, gz)
            q[1] -= pz - ground
            # the snap (round-off: < 1e-9 of the body height) moves the CoM; its potential
            # energy goes to the impact loss so that the energy balance stays closed
            stats[i, S_IMPACT_LOSS] += tb.sf[r, SS_M] * tb.sf[r, SS_G] * (pz - ground)
            break
    ke0 = _sg_kinetic(tb, r, qd)
    vscale = 1e-300
    for c in range(nc):
        m = _sg_cmode(code, c)
        _, _, vy, vz, _, _ = _sg_point(tb, r, c, q, qd, exact, gy, gz)
        v0y[c] = vy
        v0z[c] = vz
        vscale = max(vscale, abs(vz))
        base[c] = 0
        tgt[c] = 0.0
        if (imask >> c) & 1:
            plastic = vz >= 0.0 or cor * abs(vz) < v_stick
            tgt[c] = 0.0 if plastic else -cor * vz
            base[c] = 4 if mu_imp == 0.0 else 1
            stats[i, S_IMPACTS] += 1.0
            k = tb.cgi[r, c, 0]
            if k >= 0:
                stats[i, S_MOD_IMPACTS + k] += 1.0
        elif m != CM_OFF:
            base[c] = 1 if m == CM_STICK else (2 if m == CM_SLIP_P else 3)
    nrow = _sg_impact_search(
        tb, r, nq, nc, q, qd, exact, mu_eff, mu_imp, imask, False, vscale, ke0, ws, wm, wi
    )
    if nrow < 0:
        # no Newton-Coulomb solution (the sliding rows of coupled contacts admit none), or
        # one that would create kinetic energy (restitution and friction on coupled
        # contacts): the frictionless complementarity impact over every touching and
        # active contact, which always has a solution (symmetric positive definite
        # Delassus matrix) and cannot gain kinetic energy (docs/model_sagittal.md
        # Sec. 4); counted
        stats[i, S_CONE_FAIL] += 1.0
        for c in range(nc):
            if (imask >> c) & 1 or base[c] != 0:
                base[c] = 1 if base[c] == 1 and not (imask >> c) & 1 else 4
        nrow = _sg_impact_search(
            tb, r, nq, nc, q, qd, exact, 0.0, mu_imp, imask, True, vscale, ke0, ws, wm, wi
        )
        if nrow < 0:
            # tolerances undecided even that: every contact kept, frictionless (a pull
            # that gains energy is then counted in S_KE_GAIN)
            for c in range(nc):
                im[c] = base[c]
            nrow = _sg_impact_rows(
                tb, r, nq, nc, q, qd, exact, 0.0, im, tgt, v0y, v0z, wm, wi, pi_row
            )
            if nrow > 0:
                if not _sg_factor(tb, r, nq, nrow, wm, wi):
                    return -1
                _sg_lu_solve(wm[WM_D], nrow, wi[WI_PIV], pi_row)
    for c in range(nc):
        if im[c] == 4 and (imask >> c) & 1 and mu_eff != 0.0:
            stats[i, S_CONE_FAIL] += 1.0
    if nrow > 0:
        _sg_apply_impulse(tb, r, nq, nrow, h_rows, pi_row, qd)
    ke1 = _sg_kinetic(tb, r, qd)
    stats[i, S_IMPACT_LOSS] += ke0 - ke1
    if ke1 > ke0 * (1.0 + 1e-9) + 1e-30:
        stats[i, S_KE_GAIN] += 1.0
    new = code
    for c in range(nc):
        mi = im[c]
        touching = (imask >> c) & 1
        if touching:
            if tgt[c] > 0.0 or mi == 5:  # bounced, or left free by the fallback
                new = _sg_with(new, c, CM_OFF)
                continue
            _, _, vy, vz, _, _ = _sg_point(tb, r, c, q, qd, exact, gy, gz)
            vs = 1e-300
            for j in range(nq):
                vs += abs(gy[j] * qd[j])
            if mi == 1 or abs(vy) <= 1e-12 * vs:
                new = _sg_with(new, c, CM_STICK)
            else:
                new = _sg_with(new, c, CM_SLIP_P if vy > 0.0 else CM_SLIP_N)
        elif mi == 5:
            new = _sg_with(new, c, CM_OFF)
            stats[i, S_LIFTOFFS] += 1.0
        elif mi == 2 or mi == 3 or mi == 4:
            _, _, vy, vz, _, _ = _sg_point(tb, r, c, q, qd, exact, gy, gz)
            if vy != 0.0:
                new = _sg_with(new, c, CM_SLIP_P if vy > 0.0 else CM_SLIP_N)
    return new


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_slot(tb, r, code):
    for s in range(tb.cn[r]):
        if tb.ccode[r, s] == code:
            return s
    return -1


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_piece_setup(tb, r, s, q, qd, vcmd, ws, wc):
    """Reduced initial state z0, input b, polynomial part p0/p1/p2 and modal amplitudes."""
    nq = tb.si[r, SI_NQ]
    rr = tb.cint[r, s, CI_R]
    dd = tb.cint[r, s, CI_D]
    nt = tb.cint[r, s, CI_NT]
    u_mat = tb.cU[r, s]
    rho = ws[SW_RHO]
    z0 = ws[SW_Z0]
    b = ws[SW_B]
    weq = ws[SW_WEQ]
    zn = ws[SW_T1]
    bn = ws[SW_T2]
    for jj in range(nq - rr):
        acc = 0.0
        for k in range(nq):
            acc += u_mat[k, rr + jj] * q[k]
        rho[jj] = acc
    for kk in range(rr):
        acc = 0.0
        accd = 0.0
        for k in range(nq):
            acc += u_mat[k, kk] * q[k]
            accd += u_mat[k, kk] * qd[k]
        z0[kk] = acc
        z0[rr + kk] = accd
    for d in range(dd):
        acc = tb.cB[r, s, 0, d] + tb.cB[r, s, 1, d] * vcmd
        for jj in range(nq - rr):
            acc += tb.cB[r, s, 2 + jj, d] * rho[jj]
        b[d] = acc
    for d in range(dd):
        acc_w = 0.0
        acc_z = 0.0
        acc_b = 0.0
        for e in range(dd):
            acc_w -= tb.cAD[r, s, d, e] * b[e]
            acc_z += tb.cPN[r, s, d, e] * z0[e]
            acc_b += tb.cPN[r, s, d, e] * b[e]
        weq[d] = acc_w
        zn[d] = acc_z
        bn[d] = acc_b
    p0 = ws[SW_P0]
    p1 = ws[SW_P1]
    p2 = ws[SW_P2]
    zd0 = ws[SW_ZD0]
    for d in range(dd):
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for e in range(dd):
            a1 += tb.cA[r, s, d, e] * zn[e]
            a2 += tb.cA[r, s, d, e] * bn[e]
            a3 += tb.cA[r, s, d, e] * z0[e]
        p0[d] = zn[d] + weq[d]
        p1[d] = a1 + bn[d]
        p2[d] = 0.5 * a2
        zd0[d] = a3 + b[d]
    amp = wc[0]
    for j in range(nt):
        acc = 0.0 + 0.0j
        for e in range(dd):
            acc += tb.cvinv[r, s, j, e] * (z0[e] - weq[e])
        amp[j] = acc
    return rr, dd, nt


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_z_at(tb, r, s, dd, nt, ws, wc, tau, z, zd):
    """Reduced state z and its rate at piece time tau."""
    ez = wc[SWC_ROOT_EXP]
    for j in range(nt):
        lam = tb.clam[r, s, j]
        ex = math.exp(lam.real * tau)
        ez[j] = complex(ex * math.cos(lam.imag * tau), ex * math.sin(lam.imag * tau))
    _sg_z_from_exp(tb, r, s, dd, nt, ws, wc, tau, ez, z, zd)


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_z_from_exp(tb, r, s, dd, nt, ws, wc, tau, ez, z, zd):
    """z and its rate at piece time tau from the factors ez[j] = e^{lambda_j tau} (the root
    search's, at an event: no transcendental calls, the same values bit for bit)."""
    p0 = ws[SW_P0]
    p1 = ws[SW_P1]
    p2 = ws[SW_P2]
    for d in range(dd):
        z[d] = p0[d] + (p1[d] + p2[d] * tau) * tau
        zd[d] = p1[d] + 2.0 * p2[d] * tau
    amp = wc[0]
    for j in range(nt):
        lam = tb.clam[r, s, j]
        e = amp[j] * ez[j]
        el = e * lam
        wt = tb.cwt[r, s, j]
        for d in range(dd):
            v = tb.cvec[r, s, d, j]
            z[d] += wt * (v * e).real
            zd[d] += wt * (v * el).real


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_q_from_z(tb, r, s, rr, nq, z, zd, rho, q, qd):
    u_mat = tb.cU[r, s]
    for k in range(nq):
        acc = 0.0
        accd = 0.0
        for kk in range(rr):
            acc += u_mat[k, kk] * z[kk]
            accd += u_mat[k, kk] * z[rr + kk]
        for jj in range(nq - rr):
            acc += u_mat[k, rr + jj] * rho[jj]
        q[k] = acc
        qd[k] = accd


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_event_list(tb, r, code, mu, wi):
    """Event functions of configuration ``code``: kinds and contacts into wi."""
    nfn = 0
    for c in range(tb.si[r, SI_C]):
        m = _sg_cmode(code, c)
        if m == CM_OFF:
            wi[WI_KIND, nfn] = SE_TOUCH
            wi[WI_CON, nfn] = c
            nfn += 1
        elif m == CM_STICK:
            wi[WI_KIND, nfn] = SE_LIFT
            wi[WI_CON, nfn] = c
            nfn += 1
            if not math.isinf(mu):
                wi[WI_KIND, nfn] = SE_CONE_POS
                wi[WI_CON, nfn] = c
                wi[WI_KIND, nfn + 1] = SE_CONE_NEG
                wi[WI_CON, nfn + 1] = c
                nfn += 2
        else:
            wi[WI_KIND, nfn] = SE_LIFT
            wi[WI_CON, nfn] = c
            wi[WI_KIND, nfn + 1] = SE_SLIPSTOP
            wi[WI_CON, nfn + 1] = c
            nfn += 2
    if tb.si[r, SI_LOCKED] == 0:
        wi[WI_KIND, nfn] = SE_TUMBLE
        wi[WI_CON, nfn] = 1
        wi[WI_KIND, nfn + 1] = SE_TUMBLE
        wi[WI_CON, nfn + 1] = -1
        nfn += 2
    return nfn


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_force_row(tb, r, s, c, direction):
    """Row of the configuration's force map for contact c (direction 0 y, 1 z), or -1."""
    for a in range(tb.cint[r, s, CI_NROW]):
        if tb.cint[r, s, CI_ROWC + a] == c and tb.cint[r, s, CI_ROWD + a] == direction:
            return a
    return -1


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_force_constant(tb, r, s, row, rr, nq, vcmd, rho):
    """Constant of force row ``row``: Lrho . rho + l0 + l1 V (N)."""
    const = tb.cL[r, s, row, CL_L0] + tb.cL[r, s, row, CL_L1] * vcmd
    for jj in range(nq - rr):
        const += tb.cL[r, s, row, CL_RHO + jj] * rho[jj]
    return const


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_force_functional(tb, r, s, row, rr, dd, nq, vcmd, rho, scale, out, add):
    """out[:dd] (+)= scale * Lz[row]; returns scale * (Lrho . rho + l0 + l1 V)."""
    for d in range(dd):
        v = scale * tb.cL[r, s, row, d]
        out[d] = out[d] + v if add else v
    return scale * _sg_force_constant(tb, r, s, row, rr, nq, vcmd, rho)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_coord_constant(tb, r, s, rr, nq, weights, rho):
    """Constant of the functional of sum_k weights[k] Q_k: its part in the frozen rho."""
    u_mat = tb.cU[r, s]
    const = 0.0
    for k in range(nq):
        wk = weights[k]
        if wk == 0.0:
            continue
        for jj in range(nq - rr):
            const += wk * u_mat[k, rr + jj] * rho[jj]
    return const


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_coord_functional(tb, r, s, rr, dd, nq, weights, rho, rate, out):
    """out[:dd] = functional of sum_k weights[k] Q_k (or of its rate); returns the constant."""
    u_mat = tb.cU[r, s]
    for d in range(dd):
        out[d] = 0.0
    for k in range(nq):
        wk = weights[k]
        if wk == 0.0:
            continue
        for kk in range(rr):
            out[(rr + kk) if rate else kk] += wk * u_mat[k, kk]
    if rate:
        return 0.0
    return _sg_coord_constant(tb, r, s, rr, nq, weights, rho)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_event_weights(tb, r, s, kind, c, nq, wrow):
    """wrow[:nq] = the coordinate weights of a geometric event function (touchdown: the
    contact's height, slip stop: its signed slip velocity, tumble: -c theta)."""
    if kind == SE_TOUCH:
        for j in range(nq):
            wrow[j] = tb.cg[r, c, CG_GZ + j]
    elif kind == SE_SLIPSTOP:
        sg = 1.0 if _sg_cmode(tb.ccode[r, s], c) == CM_SLIP_P else -1.0
        for j in range(nq):
            wrow[j] = sg * tb.cg[r, c, CG_GY + j]
    else:
        for j in range(nq):
            wrow[j] = 0.0
        wrow[2] = -float(c)


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_event_rows(tb, r, s, nfn, mu, ws, wi, rows):
    """rows[k, :dd] = event function k of slot s as a functional l . z(t) (its part that
    does not depend on the state: built once per slot, sag_fill_slot_events)."""
    nq = tb.si[r, SI_NQ]
    rr = tb.cint[r, s, CI_R]
    dd = tb.cint[r, s, CI_D]
    rho = ws[SW_RHO]
    wrow = ws[SW_T3]
    for k in range(nfn):
        kind = wi[WI_KIND, k]
        c = wi[WI_CON, k]
        row = rows[k]
        if kind == SE_TOUCH or kind == SE_SLIPSTOP or kind == SE_TUMBLE:
            _sg_event_weights(tb, r, s, kind, c, nq, wrow)
            _sg_coord_functional(tb, r, s, rr, dd, nq, wrow, rho, kind == SE_SLIPSTOP, row)
        else:
            rz = _sg_force_row(tb, r, s, c, 1)
            _sg_force_functional(tb, r, s, rz, rr, dd, nq, 0.0, rho, 1.0, row, False)
            if kind == SE_CONE_POS or kind == SE_CONE_NEG:
                ry = _sg_force_row(tb, r, s, c, 0)
                for d in range(dd):
                    row[d] *= mu
                sg = -1.0 if kind == SE_CONE_POS else 1.0
                _sg_force_functional(tb, r, s, ry, rr, dd, nq, 0.0, rho, sg, row, True)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_event_constants(tb, r, s, rr, nfn, mu, ground, vcmd, ws, we, wi):
    """Every event function's constant (its part in the frozen rho, the command and the
    ground height) into WE_C0; the rows over z are the slot's (tb.cevr)."""
    nq = tb.si[r, SI_NQ]
    rho = ws[SW_RHO]
    wrow = ws[SW_T3]
    for k in range(nfn):
        kind = wi[WI_KIND, k]
        c = wi[WI_CON, k]
        const = 0.0
        if kind == SE_TOUCH:
            _sg_event_weights(tb, r, s, kind, c, nq, wrow)
            const = tb.cg[r, c, CG_AZ] - ground + _sg_coord_constant(tb, r, s, rr, nq, wrow, rho)
        elif kind == SE_TUMBLE:
            _sg_event_weights(tb, r, s, kind, c, nq, wrow)
            const = tb.sf[r, SS_TUMBLE] + _sg_coord_constant(tb, r, s, rr, nq, wrow, rho)
        elif kind != SE_SLIPSTOP:
            rz = _sg_force_row(tb, r, s, c, 1)
            const = _sg_force_constant(tb, r, s, rz, rr, nq, vcmd, rho)
            if kind == SE_CONE_POS or kind == SE_CONE_NEG:
                ry = _sg_force_row(tb, r, s, c, 0)
                const *= mu
                sg = -1.0 if kind == SE_CONE_POS else 1.0
                const += sg * _sg_force_constant(tb, r, s, ry, rr, nq, vcmd, rho)
        we[k, WE_C0] = const


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_poly_coefs(dd, row, const, ws):
    """Polynomial part (c0, c1, c2) of const + row . z(t)."""
    p0 = ws[SW_P0]
    p1 = ws[SW_P1]
    p2 = ws[SW_P2]
    c0 = const
    c1 = 0.0
    c2 = 0.0
    for d in range(dd):
        c0 += row[d] * p0[d]
        c1 += row[d] * p1[d]
        c2 += row[d] * p2[d]
    return c0, c1, c2


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_modal_projection(tb, r, s, dd, nt, row, out):
    """out[j] = row . vec_j: the functional's weight on modal term j of slot s."""
    for j in range(nt):
        proj = 0.0 + 0.0j
        for d in range(dd):
            proj += row[d] * tb.cvec[r, s, d, j]
        out[j] = proj


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_functional_coefs(tb, r, s, dd, nt, row, const, ws, wc, out):
    """Exponential-polynomial form (c0, c1, c2; out = C_j) of const + row . z(t)."""
    c0, c1, c2 = _sg_poly_coefs(dd, row, const, ws)
    _sg_modal_projection(tb, r, s, dd, nt, row, out)
    amp = wc[0]
    for j in range(nt):
        out[j] = out[j] * amp[j]
    return c0, c1, c2


@njit(cache=True, error_model="numpy")
def sag_fill_slot_events(tb, r, s):
    """Fill slot s of table r's event rows (tb.cevr), their modal projections (tb.cevp)
    and |lambda_j| (tb.cabsl, the scalar abs the searches used to take per piece): what
    the piece loop needs of its event functions that does not depend on the state."""
    tbs = _sg_static(tb)
    ws = np.zeros((SG_NWS, SG_W))
    wi = np.zeros((SG_NWI, SG_W), np.int64)
    nfn = _sg_event_list(tbs, r, tb.ccode[r, s], tb.sf[r, SS_MU], wi)
    _sg_event_rows(tb, r, s, nfn, tb.sf[r, SS_MU], ws, wi, tb.cevr[r, s])
    dd = tb.cint[r, s, CI_D]
    nt = tb.cint[r, s, CI_NT]
    for k in range(nfn):
        _sg_modal_projection(tb, r, s, dd, nt, tb.cevr[r, s, k], tb.cevp[r, s, k])
    for j in range(nt):
        tb.cabsl[r, s, j] = abs(tb.clam[r, s, j])


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_event_coefs(tb, r, s, dd, nt, nfn, ws, we, wc, wi):
    """Event coefficients with F(0) and F'(0) made exactly the directly computed values.

    A contact gap within 1e-9 of the standing height of zero, or a slip velocity within
    1e-12 of its terms' scale, starts at exactly 0 (the symmetric kernel's "c0 = -A" rule):
    the root search then decides by the derivatives, so round-off left by a rebound, a
    lift-off or a slip start cannot fire a spurious event. The rows and their modal
    projections are the slot's (tb.cevr, tb.cevp); the constants are in WE_C0."""
    z0 = ws[SW_Z0]
    zd0 = ws[SW_ZD0]
    amp = wc[0]
    for k in range(nfn):
        row = tb.cevr[r, s, k]
        const = we[k, WE_C0]
        _, _, c2 = _sg_poly_coefs(dd, row, const, ws)
        proj = tb.cevp[r, s, k]
        coef = wc[1 + k]
        for j in range(nt):
            coef[j] = proj[j] * amp[j]
        direct0 = const
        direct1 = 0.0
        mag = 0.0
        for d in range(dd):
            direct0 += row[d] * z0[d]
            direct1 += row[d] * zd0[d]
            mag += abs(row[d] * z0[d])
        kind = wi[WI_KIND, k]
        if kind == SE_TOUCH and abs(direct0) <= 1e-9 * tb.sf[r, SS_LSCALE]:
            direct0 = 0.0
        elif kind == SE_SLIPSTOP and abs(direct0) <= 1e-12 * mag:
            direct0 = 0.0
        val0 = 0.0
        der0 = 0.0
        for j in range(nt):
            cj = coef[j]
            wt = tb.cwt[r, s, j]
            val0 += wt * cj.real
            der0 += wt * (cj * tb.clam[r, s, j]).real
        we[k, WE_C0] = direct0 - val0
        we[k, WE_C1] = direct1 - der0
        we[k, WE_C2] = c2


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_int_texp(lam, length, p):
    """Integral over [0, length] of t^p e^{lam t}, p = 0, 1, 2, complex lam."""
    z = lam * length
    if abs(z) < 1.0:
        acc = 0.0 + 0.0j
        term = 1.0 + 0.0j
        for n in range(40):
            acc += term / (n + p + 1)
            term *= z / (n + 1)
        return length ** (p + 1) * acc
    ez = np.exp(z)
    if p == 0:
        return (ez - 1.0) / lam
    if p == 1:
        return (ez * (z - 1.0) + 1.0) / (lam * lam)
    return (ez * (z * z - 2.0 * z + 2.0) - 2.0) / (lam * lam * lam)


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_prod_int(a0, a1, a2, ca, b0, b1, b2, cb, lam_row, wt_row, nt, length):
    """Integral over [0, length] of (a0 + a1 t + a2 t^2 + A(t)) (b0 + b1 t + b2 t^2 + B(t)),
    A = sum_j w_j Re(ca_j e^{lam_j t}), B likewise (exact closed forms)."""
    pa = (a0, a1, a2)
    pb = (b0, b1, b2)
    total = 0.0
    for m in range(3):
        for n in range(3):
            e = m + n + 1
            total += pa[m] * pb[n] * length**e / e
    for j in range(nt):
        lam = lam_row[j]
        i0 = _sg_int_texp(lam, length, 0)
        i1 = _sg_int_texp(lam, length, 1)
        i2 = _sg_int_texp(lam, length, 2)
        wt = wt_row[j]
        total += wt * (cb[j] * (a0 * i0 + a1 * i1 + a2 * i2)).real
        total += wt * (ca[j] * (b0 * i0 + b1 * i1 + b2 * i2)).real
    for j in range(nt):
        for m in range(nt):
            prod = 0.5 * (
                ca[j] * cb[m] * _sg_int_texp(lam_row[j] + lam_row[m], length, 0)
                + ca[j]
                * cb[m].conjugate()
                * _sg_int_texp(lam_row[j] + lam_row[m].conjugate(), length, 0)
            )
            total += wt_row[j] * wt_row[m] * prod.real
    return total


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_piece_energy(tb, r, s, code, rr, dd, nt, nq, mu, vcmd, length, ws, wc, stats, i):
    """Exact damping and sliding-friction losses over one piece (diagnostics)."""
    wrow = ws[SW_T4]
    frow = ws[SW_T3]
    rho = ws[SW_RHO]
    ca = wc[1 + SG_NFN]
    cb = wc[2 + SG_NFN]
    lam_row = tb.clam[r, s]
    wt_row = tb.cwt[r, s]
    damp = 0.0
    for k in range(nq):
        bk = tb.sv[r, SV_B, k]
        if bk == 0.0:
            continue
        for j in range(nq):
            wrow[j] = 0.0
        wrow[k] = 1.0
        const = _sg_coord_functional(tb, r, s, rr, dd, nq, wrow, rho, True, frow)
        c0, c1, c2 = _sg_functional_coefs(tb, r, s, dd, nt, frow, const, ws, wc, ca)
        damp += bk * _sg_prod_int(c0, c1, c2, ca, c0, c1, c2, ca, lam_row, wt_row, nt, length)
    stats[i, S_DAMP] += damp
    friction = 0.0
    for c in range(tb.si[r, SI_C]):
        m = _sg_cmode(code, c)
        if m != CM_SLIP_P and m != CM_SLIP_N:
            continue
        sg = 1.0 if m == CM_SLIP_P else -1.0
        rz = _sg_force_row(tb, r, s, c, 1)
        const_f = _sg_force_functional(tb, r, s, rz, rr, dd, nq, vcmd, rho, 1.0, frow, False)
        f0, f1, f2 = _sg_functional_coefs(tb, r, s, dd, nt, frow, const_f, ws, wc, ca)
        for j in range(nq):
            wrow[j] = sg * tb.cg[r, c, CG_GY + j]
        const_v = _sg_coord_functional(tb, r, s, rr, dd, nq, wrow, rho, True, frow)
        v0, v1, v2 = _sg_functional_coefs(tb, r, s, dd, nt, frow, const_v, ws, wc, cb)
        friction += mu * _sg_prod_int(f0, f1, f2, ca, v0, v1, v2, cb, lam_row, wt_row, nt, length)
    stats[i, S_FRICTION_LOSS] += friction


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_piece_sensing(tb, r, s, rr, dd, nt, nq, omega, psi0, length, ws, wc, stats, i):
    """Per module k: integral of s_k^2 and of s_k e^{i psi(t)} over the piece, with the
    sensed charge s_k = sum kappa_j q_j of its modes and psi the square-wave phase."""
    wrow = ws[SW_T4]
    frow = ws[SW_T3]
    rho = ws[SW_RHO]
    ca = wc[1 + SG_NFN]
    lam_row = tb.clam[r, s]
    wt_row = tb.cwt[r, s]
    rot = complex(math.cos(psi0), math.sin(psi0))
    iw = complex(0.0, omega)
    for k in range(tb.si[r, SI_K]):
        for j in range(nq):
            wrow[j] = tb.sv[r, SV_GAIN, j] if tb.svi[r, j] == k else 0.0
        const = _sg_coord_functional(tb, r, s, rr, dd, nq, wrow, rho, False, frow)
        c0, c1, c2 = _sg_functional_coefs(tb, r, s, dd, nt, frow, const, ws, wc, ca)
        stats[i, S_SENSE_RMS + k] += _sg_prod_int(
            c0, c1, c2, ca, c0, c1, c2, ca, lam_row, wt_row, nt, length
        )
        acc = (
            c0 * _sg_int_texp(iw, length, 0)
            + c1 * _sg_int_texp(iw, length, 1)
            + c2 * _sg_int_texp(iw, length, 2)
        )
        for j in range(nt):
            lam = lam_row[j]
            acc += (
                wt_row[j]
                * 0.5
                * (
                    ca[j] * _sg_int_texp(lam + iw, length, 0)
                    + ca[j].conjugate() * _sg_int_texp(lam.conjugate() + iw, length, 0)
                )
            )
        acc *= rot
        stats[i, S_SENSE_AMP + k] += acc.real
        stats[i, S_SENSE_PHASE + k] += acc.imag


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_note_heights(tb, r, code, q, qd, exact, ground, x, i, stats, ws):
    """CoM height (above the standing height), highest foot and |pitch| at a state."""
    com = q[1] - tb.sf[r, SS_HREF] - ground
    if com > stats[i, S_COM_MAX]:
        stats[i, S_COM_MAX] = com
    if com < stats[i, S_COM_MIN]:
        stats[i, S_COM_MIN] = com
    if com > x[i, XS_CYC_APEX]:
        x[i, XS_CYC_APEX] = com
    foot = -1e300
    for c in range(tb.si[r, SI_C]):
        if tb.cgi[r, c, 1] != RO_FOOT:
            continue
        _, pz, _, _, _, _ = _sg_point(tb, r, c, q, qd, exact, ws[SW_T2], ws[SW_T3])
        foot = max(foot, pz - ground)
    if foot > stats[i, S_FOOT_MAX]:
        stats[i, S_FOOT_MAX] = foot
    if foot > x[i, XS_CYC_FOOT]:
        x[i, XS_CYC_FOOT] = foot
    if abs(q[2]) > stats[i, S_PITCH_MAX]:
        stats[i, S_PITCH_MAX] = abs(q[2])


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_flight_extrema(tb, r, s, rr, dd, nt, nq, ground, z0_com, vz0, length, ws, wc, x, i, stats):
    """Flight piece: exact CoM apex, and each foot's highest point (Newton from the apex)."""
    g = tb.sf[r, SS_G]
    t_apex = vz0 / g if g > 0.0 else 0.0
    if t_apex <= 0.0 or t_apex >= length:
        return
    com = z0_com + vz0 * t_apex - 0.5 * g * t_apex * t_apex - tb.sf[r, SS_HREF] - ground
    if com > stats[i, S_COM_MAX]:
        stats[i, S_COM_MAX] = com
    if com > x[i, XS_CYC_APEX]:
        x[i, XS_CYC_APEX] = com
    z = ws[SW_Z]
    zd = ws[SW_ZD]
    qq = ws[SW_QS]
    qqd = ws[SW_QDS]
    u_mat = tb.cU[r, s]
    best = -1e300
    for c in range(tb.si[r, SI_C]):
        if tb.cgi[r, c, 1] != RO_FOOT:
            continue
        t = t_apex
        for _ in range(6):
            _sg_z_at(tb, r, s, dd, nt, ws, wc, t, z, zd)
            _sg_q_from_z(tb, r, s, rr, nq, z, zd, ws[SW_RHO], qq, qqd)
            f = tb.cg[r, c, CG_AZ] - ground
            f1 = 0.0
            f2 = 0.0
            for k in range(nq):
                gzk = tb.cg[r, c, CG_GZ + k]
                f += gzk * qq[k]
                f1 += gzk * qqd[k]
                if gzk != 0.0:
                    acc = 0.0
                    for kk in range(rr):
                        acc += u_mat[k, kk] * zd[rr + kk]
                    f2 += gzk * acc
            if f > best:
                best = f
            if f2 >= 0.0:
                break
            t_new = min(max(t - f1 / f2, 0.0), length)
            if abs(t_new - t) < 1e-12:
                break
            t = t_new
    if best > stats[i, S_FOOT_MAX]:
        stats[i, S_FOOT_MAX] = best
    if best > x[i, XS_CYC_FOOT]:
        x[i, XS_CYC_FOOT] = best


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_exp_value(c0, c1, c2, coef, k, lam_row, wt_row, nt, t):
    """c0 + c1 t + c2 t^2 + sum_j w_j Re(coef[k, j] e^{lambda_j t})."""
    val = c0 + (c1 + c2 * t) * t
    for j in range(nt):
        lam = lam_row[j]
        ex = math.exp(lam.real * t)
        val += (
            wt_row[j]
            * (coef[k, j] * complex(ex * math.cos(lam.imag * t), ex * math.sin(lam.imag * t))).real
        )
    return val


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_sup(tb, r, s, dd, nt, row, const, sign, length, best, ws, wc):
    """Largest value of sign * (const + row . z(t)) on (0, length), or ``best`` if it
    cannot exceed it: an envelope bound first, then every local maximum from the roots
    of the derivative (rigorous first-root searches, alternating rising and falling)."""
    k0 = 1 + SG_NFN
    coef = wc[k0 : k0 + 2]
    c0, c1, c2 = _sg_functional_coefs(tb, r, s, dd, nt, row, const, ws, wc, wc[k0])
    lam_row = tb.clam[r, s]
    wt_row = tb.cwt[r, s]
    c0 *= sign
    c1 *= sign
    c2 *= sign
    env = 0.0
    for j in range(nt):
        wc[k0, j] *= sign
        growth = math.exp(lam_row[j].real * length) if lam_row[j].real > 0.0 else 1.0
        env += wt_row[j] * abs(wc[k0, j]) * growth
    pmax = max(c0, c0 + (c1 + c2 * length) * length)
    if c2 < 0.0:
        tv = -c1 / (2.0 * c2)
        if 0.0 < tv < length:
            pmax = max(pmax, c0 + (c1 + c2 * tv) * tv)
    if pmax + env <= best:
        return best
    # derivative coefficients (row k0 + 1): G' = c1 + 2 c2 t + sum w Re(C lambda e^{lambda t})
    for j in range(nt):
        wc[k0 + 1, j] = wc[k0, j] * lam_row[j]
    d0 = c1
    for j in range(nt):
        d0 += wt_row[j] * wc[k0 + 1, j].real
    t = 0.0
    rising = d0 > 0.0
    for _ in range(32):
        sg = 1.0 if rising else -1.0
        if not rising:
            for j in range(nt):
                wc[k0 + 1, j] = -wc[k0 + 1, j]
        root, _n = _first_root(
            sg * c1,
            sg * 2.0 * c2,
            0.0,
            coef,
            1,
            lam_row,
            wt_row,
            nt,
            length,
            ws[SW_MAG],
            tb.cabsl[r, s],
            t,
            lam_row[:0],
            False,
        )
        if not rising:
            for j in range(nt):
                wc[k0 + 1, j] = -wc[k0 + 1, j]
        if root < 0.0:
            break
        if rising:
            val = _sg_exp_value(c0, c1, c2, coef, 0, lam_row, wt_row, nt, root)
            if val > best:
                best = val
        t = root + 1e-12 * length + 1e-18
        if t >= length:
            break
        rising = not rising
    return best


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_piece_extrema(tb, r, s, code, rr, dd, nt, nq, ground, length, ws, wc, x, i, stats):
    """CoM highest and lowest point and every airborne foot's highest point inside a
    non-flight piece (flight pieces: _sg_flight_extrema)."""
    wrow = ws[SW_T4]
    frow = ws[SW_T3]
    rho = ws[SW_RHO]
    for j in range(nq):
        wrow[j] = 0.0
    wrow[1] = 1.0
    const = _sg_coord_functional(tb, r, s, rr, dd, nq, wrow, rho, False, frow)
    const -= tb.sf[r, SS_HREF] + ground
    best = max(stats[i, S_COM_MAX], x[i, XS_CYC_APEX])
    top = _sg_sup(tb, r, s, dd, nt, frow, const, 1.0, length, best, ws, wc)
    if top > best:
        if top > stats[i, S_COM_MAX]:
            stats[i, S_COM_MAX] = top
        if top > x[i, XS_CYC_APEX]:
            x[i, XS_CYC_APEX] = top
    low = -_sg_sup(tb, r, s, dd, nt, frow, const, -1.0, length, -stats[i, S_COM_MIN], ws, wc)
    if low < stats[i, S_COM_MIN]:
        stats[i, S_COM_MIN] = low
    for c in range(tb.si[r, SI_C]):
        if tb.cgi[r, c, 1] != RO_FOOT or _sg_cmode(code, c) != CM_OFF:
            continue
        for j in range(nq):
            wrow[j] = tb.cg[r, c, CG_GZ + j]
        const = _sg_coord_functional(tb, r, s, rr, dd, nq, wrow, rho, False, frow)
        const += tb.cg[r, c, CG_AZ] - ground
        best = max(stats[i, S_FOOT_MAX], x[i, XS_CYC_FOOT])
        top = _sg_sup(tb, r, s, dd, nt, frow, const, 1.0, length, best, ws, wc)
        if top > best:
            if top > stats[i, S_FOOT_MAX]:
                stats[i, S_FOOT_MAX] = top
            if top > x[i, XS_CYC_FOOT]:
                x[i, XS_CYC_FOOT] = top


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_record(tb, r, code, q, qd, exact, t, vcmd, rec, stats, i, ws):
    k = int(stats[i, S_REC])
    if k >= rec.shape[0]:
        return
    rec[k, SR_T] = t
    rec[k, SR_Y] = q[0]
    rec[k, SR_Z] = q[1]
    rec[k, SR_TH] = q[2]
    rec[k, SR_VY] = qd[0]
    rec[k, SR_VZ] = qd[1]
    rec[k, SR_THD] = qd[2]
    rec[k, SR_VCMD] = vcmd
    rec[k, SR_CODE] = code
    nf = 0
    for c in range(tb.si[r, SI_C]):
        if tb.cgi[r, c, 1] != RO_FOOT or nf >= 4:
            continue
        py, pz, _, _, _, _ = _sg_point(tb, r, c, q, qd, exact, ws[SW_T2], ws[SW_T3])
        rec[k, SR_FEET + 2 * nf] = py
        rec[k, SR_FEET + 2 * nf + 1] = pz
        nf += 1
    stats[i, S_REC] = k + 1


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_deriv(tb, r, code, sv, vcmd, exact, mu, ws, wm, wi, out):
    """out = d/dt (Q, Q') for configuration ``code``; False if D is singular."""
    nq = tb.si[r, SI_NQ]
    nrow = _sg_dynamics(tb, r, code, sv[:nq], sv[nq : 2 * nq], vcmd, exact, mu, ws, wm, wi, False)
    for j in range(nq):
        out[j] = sv[nq + j]
        out[nq + j] = ws[SW_ACC, j]
    return nrow >= 0


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_rk4_step(tb, r, code, sv, vcmd, exact, mu, h, out, ws, wm, wi):
    n2 = 2 * tb.si[r, SI_NQ]
    k1 = ws[SW_K1]
    k2 = ws[SW_K2]
    k3 = ws[SW_K3]
    k4 = ws[SW_K4]
    tmp = ws[SW_ST]
    _sg_deriv(tb, r, code, sv, vcmd, exact, mu, ws, wm, wi, k1)
    for j in range(n2):
        tmp[j] = sv[j] + 0.5 * h * k1[j]
    _sg_deriv(tb, r, code, tmp, vcmd, exact, mu, ws, wm, wi, k2)
    for j in range(n2):
        tmp[j] = sv[j] + 0.5 * h * k2[j]
    _sg_deriv(tb, r, code, tmp, vcmd, exact, mu, ws, wm, wi, k3)
    for j in range(n2):
        tmp[j] = sv[j] + h * k3[j]
    _sg_deriv(tb, r, code, tmp, vcmd, exact, mu, ws, wm, wi, k4)
    for j in range(n2):
        out[j] = sv[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_event_values(tb, r, code, sv, vcmd, exact, mu, ground, nfn, ws, wm, wi, out):
    """Direct values of the configuration's event functions at state sv (RK4 path)."""
    nq = tb.si[r, SI_NQ]
    q = sv[:nq]
    qd = sv[nq : 2 * nq]
    need_forces = False
    for k in range(nfn):
        kind = wi[WI_KIND, k]
        if kind == SE_LIFT or kind == SE_CONE_POS or kind == SE_CONE_NEG:
            need_forces = True
    nrow = 0
    if need_forces:
        nrow = _sg_dynamics(tb, r, code, q, qd, vcmd, exact, mu, ws, wm, wi, False)
    lam = ws[SW_LAM]
    for k in range(nfn):
        kind = wi[WI_KIND, k]
        c = wi[WI_CON, k]
        if kind == SE_TUMBLE:
            out[k] = tb.sf[r, SS_TUMBLE] - c * q[2]
            continue
        if kind == SE_TOUCH or kind == SE_SLIPSTOP:
            _, pz, vy, _, _, _ = _sg_point(tb, r, c, q, qd, exact, ws[SW_T2], ws[SW_T3])
            if kind == SE_TOUCH:
                out[k] = pz - ground
            else:
                out[k] = vy if _sg_cmode(code, c) == CM_SLIP_P else -vy
            continue
        fy = 0.0
        fz = 0.0
        for a in range(nrow):
            if wi[WI_ROWC, a] == c:
                if wi[WI_ROWD, a] == 0:
                    fy = lam[a]
                else:
                    fz = lam[a]
        if kind == SE_LIFT:
            out[k] = fz
        elif kind == SE_CONE_POS:
            out[k] = mu * fz - fy
        else:
            out[k] = mu * fz + fy


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_event_scale(tb, r, kind):
    if kind == SE_TOUCH:
        return tb.sf[r, SS_LSCALE]
    if kind == SE_SLIPSTOP:
        return 1e-3
    if kind == SE_TUMBLE:
        return 1.0
    return tb.sf[r, SS_M] * tb.sf[r, SS_G]


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_energy_switch(tb, r, v_from, v_to):
    """Charging energy (J) of one switch of every module's PZT (bipolar or literal)."""
    c = tb.sf[r, SS_CAP]
    if tb.si[r, SI_LITERAL] == 1:
        return 0.5 * c * v_to * v_to
    dv = v_to - v_from
    return 0.5 * c * dv * dv


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_active_mask(tb, r, code):
    mask = 0
    for c in range(tb.si[r, SI_C]):
        if _sg_cmode(code, c) != CM_OFF:
            mask |= 1 << c
    return mask


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_settle(tb, r, x, ix, i, code_old, tmask, vcmd, exact, ws, wm, wi, stats, ev_kind, ev_mask):
    """Resolve the configuration at an instant and enter it (velocity projection)."""
    nq = tb.si[r, SI_NQ]
    q = x[i, XS_Q : XS_Q + nq]
    qd = x[i, XS_QD : XS_QD + nq]
    mu = tb.sf[r, SS_MU]
    new, st = _sg_resolve(
        tb, r, code_old, tmask, q, qd, vcmd, exact, mu, ws, wm, wi, ev_kind, ev_mask
    )
    if st == _SG_UNRESOLVED:
        stats[i, S_UNRESOLVED] += 1.0
    elif st != OK:
        return st
    for c in range(tb.si[r, SI_C]):
        if _sg_cmode(code_old, c) != CM_OFF and _sg_cmode(new, c) == CM_OFF:
            stats[i, S_LIFTOFFS] += 1.0
        if tb.cgi[r, c, 1] == RO_CORNER and _sg_cmode(new, c) != CM_OFF:
            ix[i, IS_CODE] = new
            return _SG_TUMBLE
    ix[i, IS_CODE] = new
    if not _sg_project(tb, r, new, q, qd, exact, mu, ws, wm, wi, stats, i):
        return ERR_CONSISTENCY
    return OK


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sg_touching(tb, r, c, q, qd, exact, ground, ws):
    """(Whether contact c touches: its gap within 1e-9 of the standing height; its
    normal velocity, m/s)."""
    _, pz, _, vz, _, _ = _sg_point(tb, r, c, q, qd, exact, ws[SW_T2], ws[SW_T3])
    return pz - ground <= 1e-9 * tb.sf[r, SS_LSCALE], vz


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_apply_event(tb, x, ix, i, kind, c, ev_mask, vcmd, exact, ws, wm, wi, stats, stalled):
    """Apply an event at the current instant; returns a status (or _SG_TUMBLE). With
    ``stalled`` (the event sequence has stalled, see _sg_run_interval) a slip stop's resolve
    also takes the open contacts that touch (gap within 1e-9 of the standing height): a
    foot grazing beside a sticking one then closes with it instead of re-landing on it at
    round-off speed after every slip stop (docs/model_sagittal.md Sec. 11)."""
    r = ix[i, IS_ROBOT]
    nq = tb.si[r, SI_NQ]
    q = x[i, XS_Q : XS_Q + nq]
    qd = x[i, XS_QD : XS_QD + nq]
    code = ix[i, IS_CODE]
    ground = x[i, XS_GROUND]
    mu = tb.sf[r, SS_MU]
    if kind == SE_TUMBLE or (kind == SE_TOUCH and tb.cgi[r, c, 1] == RO_CORNER):
        return _SG_TUMBLE
    if kind == SE_TOUCH:
        # every contact that touches at this instant (its touchdown function is zero to
        # the root search's tolerance, or its gap below 1e-9 of the standing height) and
        # approaches takes part in one simultaneous impact
        imask = 1 << c
        for cc in range(tb.si[r, SI_C]):
            if cc == c or _sg_cmode(code, cc) != CM_OFF or tb.cgi[r, cc, 1] == RO_CORNER:
                continue
            touching, vz = _sg_touching(tb, r, cc, q, qd, exact, ground, ws)
            if (touching or (ev_mask >> cc) & 1) and vz < 0.0:
                imask |= 1 << cc
        before = stats[i, S_IMPACTS]
        new = _sg_impact(tb, r, code, imask, q, qd, exact, ground, ws, wm, wi, stats, i)
        if new < 0:
            return ERR_CONSISTENCY
        x[i, XS_CYC_IMPACTS] += stats[i, S_IMPACTS] - before
        ix[i, IS_CODE] = new
        tmask = _sg_active_mask(tb, r, new) | _sg_active_mask(tb, r, code) | imask
        return _sg_settle(tb, r, x, ix, i, new, tmask, vcmd, exact, ws, wm, wi, stats, SE_NONE, 0)
    if kind == SE_SLIPSTOP:
        for cc in range(tb.si[r, SI_C]):
            if (ev_mask >> cc) & 1:
                code = _sg_with(code, cc, CM_STICK)
        ix[i, IS_CODE] = code
        if not _sg_project(tb, r, code, q, qd, exact, mu, ws, wm, wi, stats, i):
            return ERR_CONSISTENCY
    tmask = _sg_active_mask(tb, r, code)
    if kind == SE_SLIPSTOP and stalled:
        for cc in range(tb.si[r, SI_C]):
            if _sg_cmode(code, cc) != CM_OFF or tb.cgi[r, cc, 1] == RO_CORNER:
                continue
            if _sg_touching(tb, r, cc, q, qd, exact, ground, ws)[0]:
                tmask |= 1 << cc
    return _sg_settle(
        tb,
        r,
        x,
        ix,
        i,
        code,
        tmask,
        vcmd,
        exact,
        ws,
        wm,
        wi,
        stats,
        kind,
        ev_mask,
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_time_split(tb, r, code, length, x, i, stats):
    """Airborne / foot / slip time bookkeeping of a piece of ``length`` s."""
    all_off = True
    any_foot_down = False
    any_foot_up = False
    any_slip = False
    for c in range(tb.si[r, SI_C]):
        m = _sg_cmode(code, c)
        if m != CM_OFF:
            all_off = False
        if tb.cgi[r, c, 1] == RO_FOOT:
            if m == CM_OFF:
                any_foot_up = True
            else:
                any_foot_down = True
                if m != CM_STICK:
                    any_slip = True
    if all_off:
        stats[i, S_AIRBORNE] += length
        x[i, XS_CYC_AIR] += length
    if not any_foot_down:
        stats[i, S_NOFOOT_T] += length
    if any_foot_up:
        stats[i, S_FOOTUP_T] += length
    if any_slip:
        stats[i, S_SLIP_TIME] += length


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_run_interval(tb, x, ix, i, t_stop, stats, rec, evlog, opts, ws, wm, we, wc, wi, omega):
    """Advance lane i to t_stop under the constant command XS_VCMD; returns a status,
    SG_NEED_CONFIG (state untouched at the start of the piece) or _SG_TUMBLE."""
    tbs = _sg_static(tb)
    r = ix[i, IS_ROBOT]
    nq = tb.si[r, SI_NQ]
    vcmd = x[i, XS_VCMD]
    integrator = int(opts[O_INTEGRATOR])
    exact_kin = integrator == SG_RK4_EXACT
    max_events = int(opts[O_MAX_EVENTS])
    # O_DIAGNOSTICS bit 0: energy bookkeeping, bit 1: per-module lock-in sensing
    flags = int(opts[O_DIAGNOSTICS] + 0.5)
    diag = (flags & 1) == 1
    sensing = (flags & 2) == 2
    rec_dt = opts[O_REC_DT]
    recording = rec.shape[0] > 0 and rec_dt > 0.0
    mu = tb.sf[r, SS_MU]
    ground = x[i, XS_GROUND]
    q = x[i, XS_Q : XS_Q + nq]
    qd = x[i, XS_QD : XS_QD + nq]
    n_events = 0
    last_event_t = -1.0
    same_instant = 0
    burst_t0 = -1.0
    burst_n = 0
    while True:
        t_now = x[i, XS_T]
        horizon = t_stop - t_now
        if horizon <= 0.0:
            x[i, XS_T] = t_stop
            return OK
        code = ix[i, IS_CODE]
        nfn = _sg_event_list(tbs, r, code, mu, wi)
        t_event = horizon
        kind = SE_NONE
        ev_c = -1
        ev_mask = 0
        t_begin = 1e-12 if same_instant >= 3 else 0.0
        z0_com = q[1]
        vz0 = qd[1]
        if integrator == 0:
            s = _sg_slot(tb, r, code)
            if s < 0:
                ix[i, IS_NEED] = code
                return SG_NEED_CONFIG
            rr, dd, nt = _sg_piece_setup(tb, r, s, q, qd, vcmd, ws, wc)
            _sg_event_constants(tb, r, s, rr, nfn, mu, ground, vcmd, ws, we, wi)
            _sg_event_coefs(tb, r, s, dd, nt, nfn, ws, we, wc, wi)
            ez_search = wc[SWC_ROOT_EXP]
            ez_event = wc[SWC_EVENT_EXP]
            for k in range(nfn):
                root, n_eval = _first_root(
                    we[k, WE_C0],
                    we[k, WE_C1],
                    we[k, WE_C2],
                    wc[1:],
                    k,
                    tb.clam[r, s],
                    tb.cwt[r, s],
                    nt,
                    t_event,
                    ws[SW_MAG],
                    tb.cabsl[r, s],
                    t_begin,
                    ez_search,
                    True,
                )
                stats[i, S_ROOT_ITERATIONS] += n_eval
                if root == -2.0:
                    return ERR_ROOT
                if root >= 0.0 and (kind == SE_NONE or root < t_event):
                    t_event = root
                    kind = wi[WI_KIND, k]
                    ev_c = wi[WI_CON, k]
                    for j in range(nt):
                        ez_event[j] = ez_search[j]
            if kind != SE_NONE and kind != SE_TUMBLE:
                # events of the same kind that reach zero at the same instant (symmetric
                # contacts) fire together
                ev_mask = 0
                for k in range(nfn):
                    if wi[WI_KIND, k] != kind:
                        continue
                    val = we[k, WE_C0] + (we[k, WE_C1] + we[k, WE_C2] * t_event) * t_event
                    mag = (
                        abs(we[k, WE_C0])
                        + (abs(we[k, WE_C1]) + abs(we[k, WE_C2]) * t_event) * t_event
                    )
                    for j in range(nt):
                        term = wc[1 + k, j] * ez_event[j]
                        val += tb.cwt[r, s, j] * term.real
                        mag += tb.cwt[r, s, j] * abs(term)
                    if abs(val) <= 1e-9 * mag:
                        ev_mask |= 1 << wi[WI_CON, k]
                ev_mask |= 1 << ev_c
            z = ws[SW_Z]
            zd = ws[SW_ZD]
            if recording:
                t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
                while t_s <= t_now + t_event and stats[i, S_REC] < rec.shape[0]:
                    tau = max(t_s - t_now, 0.0)
                    _sg_z_at(tb, r, s, dd, nt, ws, wc, tau, z, zd)
                    _sg_q_from_z(tb, r, s, rr, nq, z, zd, ws[SW_RHO], ws[SW_QS], ws[SW_QDS])
                    _sg_record(
                        tbs,
                        r,
                        code,
                        ws[SW_QS],
                        ws[SW_QDS],
                        False,
                        t_now + tau,
                        vcmd,
                        rec,
                        stats,
                        i,
                        ws,
                    )
                    t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
            if code == 0:
                _sg_flight_extrema(
                    tb, r, s, rr, dd, nt, nq, ground, z0_com, vz0, t_event, ws, wc, x, i, stats
                )
            if code != 0:
                _sg_piece_extrema(
                    tb, r, s, code, rr, dd, nt, nq, ground, t_event, ws, wc, x, i, stats
                )
            if diag:
                _sg_piece_energy(
                    tb, r, s, code, rr, dd, nt, nq, mu, vcmd, t_event, ws, wc, stats, i
                )
                for k in range(nq):
                    ws[SW_Q0, k] = q[k]
            if sensing:
                psi0 = x[i, XS_PH] + omega * (t_now - x[i, XS_PHT])
                _sg_piece_sensing(tb, r, s, rr, dd, nt, nq, omega, psi0, t_event, ws, wc, stats, i)
            if kind != SE_NONE:
                _sg_z_from_exp(tb, r, s, dd, nt, ws, wc, t_event, ez_event, z, zd)
            else:
                _sg_z_at(tb, r, s, dd, nt, ws, wc, t_event, z, zd)
            _sg_q_from_z(tb, r, s, rr, nq, z, zd, ws[SW_RHO], q, qd)
            if diag:
                work = 0.0
                for k in range(nq):
                    work += tb.sv[r, SV_GAIN, k] * vcmd * (q[k] - ws[SW_Q0, k])
                stats[i, S_W_ACT] += work
        else:
            hstep = opts[O_RK4_STEP]
            s0 = ws[SW_S0]
            snew = ws[SW_SN]
            prev = ws[SW_EVP]
            tol = ws[SW_EVT]
            vals = ws[SW_EVV]
            for k in range(nq):
                s0[k] = q[k]
                s0[nq + k] = qd[k]
            _sg_event_values(tbs, r, code, s0, vcmd, exact_kin, mu, ground, nfn, ws, wm, wi, prev)
            for k in range(nfn):
                tol[k] = 1e-12 * (abs(prev[k]) + _sg_event_scale(tbs, r, wi[WI_KIND, k]))
                if t_begin == 0.0 and prev[k] < -1e3 * tol[k] and kind == SE_NONE:
                    kind = wi[WI_KIND, k]
                    ev_c = wi[WI_CON, k]
                    t_event = 0.0
            tau = 0.0
            while kind == SE_NONE and tau < horizon:
                hs = min(hstep, horizon - tau)
                if horizon - tau - hs < 1e-3 * hstep:
                    hs = horizon - tau
                _sg_rk4_step(tbs, r, code, s0, vcmd, exact_kin, mu, hs, snew, ws, wm, wi)
                _sg_event_values(
                    tbs, r, code, snew, vcmd, exact_kin, mu, ground, nfn, ws, wm, wi, vals
                )
                best = hs
                for k in range(nfn):
                    if vals[k] <= 0.0 and prev[k] >= -tol[k]:
                        lo = 0.0
                        hi = hs
                        for _ in range(60):
                            mid = 0.5 * (lo + hi)
                            _sg_rk4_step(
                                tbs, r, code, s0, vcmd, exact_kin, mu, mid, ws[SW_QS], ws, wm, wi
                            )
                            _sg_event_values(
                                tbs,
                                r,
                                code,
                                ws[SW_QS],
                                vcmd,
                                exact_kin,
                                mu,
                                ground,
                                nfn,
                                ws,
                                wm,
                                wi,
                                ws[SW_QDS],
                            )
                            if ws[SW_QDS, k] <= 0.0:
                                hi = mid
                            else:
                                lo = mid
                        if kind == SE_NONE or hi < best:
                            best = hi
                            kind = wi[WI_KIND, k]
                            ev_c = wi[WI_CON, k]
                    prev[k] = vals[k]
                if kind != SE_NONE:
                    _sg_rk4_step(tbs, r, code, s0, vcmd, exact_kin, mu, best, snew, ws, wm, wi)
                    hs = best
                # sensing by the trapezoid rule over the step
                psi_a = x[i, XS_PH] + omega * (t_now + tau - x[i, XS_PHT])
                psi_b = psi_a + omega * hs
                for mk in range(tb.si[r, SI_K] if sensing else 0):
                    sa = 0.0
                    sb = 0.0
                    for k in range(nq):
                        if tb.svi[r, k] == mk:
                            sa += tb.sv[r, SV_GAIN, k] * s0[k]
                            sb += tb.sv[r, SV_GAIN, k] * snew[k]
                    stats[i, S_SENSE_RMS + mk] += 0.5 * hs * (sa * sa + sb * sb)
                    stats[i, S_SENSE_AMP + mk] += (
                        0.5 * hs * (sa * math.cos(psi_a) + sb * math.cos(psi_b))
                    )
                    stats[i, S_SENSE_PHASE + mk] += (
                        0.5 * hs * (sa * math.sin(psi_a) + sb * math.sin(psi_b))
                    )
                if recording:
                    t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
                    while t_s <= t_now + tau + hs and stats[i, S_REC] < rec.shape[0]:
                        sub = max(t_s - t_now - tau, 0.0)
                        _sg_rk4_step(
                            tbs, r, code, s0, vcmd, exact_kin, mu, sub, ws[SW_QS], ws, wm, wi
                        )
                        _sg_record(
                            tbs,
                            r,
                            code,
                            ws[SW_QS][:nq],
                            ws[SW_QS][nq : 2 * nq],
                            exact_kin,
                            t_now + tau + sub,
                            vcmd,
                            rec,
                            stats,
                            i,
                            ws,
                        )
                        t_s = opts[O_REC_T0] + stats[i, S_REC] * rec_dt
                tau += hs
                for k in range(2 * nq):
                    s0[k] = snew[k]
                _sg_note_heights(
                    tbs, r, code, s0[:nq], s0[nq : 2 * nq], exact_kin, ground, x, i, stats, ws
                )
            if kind != SE_NONE:
                t_event = tau
            if kind != SE_NONE and kind != SE_TUMBLE:
                ev_mask = 1 << ev_c
                _sg_event_values(
                    tbs, r, code, s0, vcmd, exact_kin, mu, ground, nfn, ws, wm, wi, vals
                )
                for k in range(nfn):
                    if wi[WI_KIND, k] == kind and abs(vals[k]) <= 1e-9 * _sg_event_scale(
                        tbs, r, kind
                    ):
                        ev_mask |= 1 << wi[WI_CON, k]
            if kind == SE_NONE:
                t_event = horizon
            for k in range(nq):
                q[k] = s0[k]
                qd[k] = s0[nq + k]
            if code == 0:
                g = tb.sf[r, SS_G]
                t_apex = vz0 / g if g > 0.0 else 0.0
                if 0.0 < t_apex < t_event:
                    com = z0_com + vz0 * t_apex - 0.5 * g * t_apex * t_apex
                    com -= tb.sf[r, SS_HREF] + ground
                    if com > stats[i, S_COM_MAX]:
                        stats[i, S_COM_MAX] = com
                    if com > x[i, XS_CYC_APEX]:
                        x[i, XS_CYC_APEX] = com
        _sg_time_split(tbs, r, code, t_event, x, i, stats)
        if kind == SE_NONE:
            x[i, XS_T] = t_stop
        else:
            x[i, XS_T] = t_now + t_event
        _sg_note_heights(tbs, r, code, q, qd, exact_kin, ground, x, i, stats, ws)
        finite = True
        for k in range(nq):
            if not (math.isfinite(q[k]) and math.isfinite(qd[k])):
                finite = False
        if not finite:
            return ERR_NONFINITE
        if kind == SE_NONE:
            return OK
        t_abs = x[i, XS_T]
        same_instant = same_instant + 1 if t_abs == last_event_t else 0
        last_event_t = t_abs
        n_events += 1
        stats[i, S_EVENTS] += 1.0
        if n_events > stats[i, S_MAX_EVENTS_HALF]:
            stats[i, S_MAX_EVENTS_HALF] = n_events
        if n_events > max_events:
            return ERR_EVENT_CAP
        # a stalled event sequence (Zeno-like chatter: _SG_BURST_EVENTS events within
        # _SG_BURST_S) resolves its slip stops with the touching feet included
        if t_abs - burst_t0 <= _SG_BURST_S:
            burst_n += 1
        else:
            burst_t0 = t_abs
            burst_n = 0
        status = _sg_apply_event(
            tbs,
            x,
            ix,
            i,
            kind,
            ev_c,
            ev_mask,
            vcmd,
            exact_kin,
            ws,
            wm,
            wi,
            stats,
            burst_n >= _SG_BURST_EVENTS,
        )
        row = int(stats[i, S_EVLOG])
        if row < evlog.shape[0]:
            evlog[row, L_T] = x[i, XS_T]
            evlog[row, L_KIND] = kind
            evlog[row, L_MODE] = ix[i, IS_CODE]
            evlog[row, L_FOOT_Y] = ev_c
            evlog[row, L_FOOT_Z] = 0.0
            stats[i, S_EVLOG] = row + 1
        if status != OK:
            return status


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_at_rest(tb, x, ix, i, vcmd_before, ws, wc):
    """Hop criterion (model.md 10) for modules: every foot on the ground and the deviation
    energy (kinetic + elastic, from the configuration's equilibrium at the old drive level)
    below 0.05^2 of 1/2 sum (2 kappa V)^2 / k. Returns 1 at rest, 0 not, -1 table missing."""
    tbs = _sg_static(tb)
    r = ix[i, IS_ROBOT]
    code = ix[i, IS_CODE]
    for c in range(tb.si[r, SI_C]):
        if tb.cgi[r, c, 1] == RO_FOOT and _sg_cmode(code, c) == CM_OFF:
            return 0
    s = _sg_slot(tb, r, code)
    if s < 0:
        return -1
    nq = tb.si[r, SI_NQ]
    q = x[i, XS_Q : XS_Q + nq]
    qd = x[i, XS_QD : XS_QD + nq]
    rr, dd, nt = _sg_piece_setup(tb, r, s, q, qd, vcmd_before, ws, wc)
    # elastic deviation: the oscillating (non-nilpotent) part z0 - PN z0 - weq, mapped to Q
    z0 = ws[SW_Z0]
    zn = ws[SW_T1]
    weq = ws[SW_WEQ]
    dev_z = ws[SW_T3]
    for d in range(dd):
        dev_z[d] = z0[d] - zn[d] - weq[d]
    u_mat = tb.cU[r, s]
    dev = _sg_kinetic(tbs, r, qd)
    for k in range(nq):
        kk_stiff = tb.sv[r, SV_K, k]
        if kk_stiff == 0.0:
            continue
        dq = 0.0
        for kk in range(rr):
            dq += u_mat[k, kk] * dev_z[kk]
        dev += 0.5 * kk_stiff * dq * dq
    ref = tb.sf[r, SS_RESTCOEF] * vcmd_before * vcmd_before
    return 1 if dev < 0.0025 * ref else 0


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_close_cycle(x, i, stats, cyc):
    k = int(stats[i, S_CYCLES])
    apex = x[i, XS_CYC_APEX]
    clear = x[i, XS_CYC_FOOT]
    if k < cyc.shape[0]:
        cyc[k, C_T] = x[i, XS_T]
        cyc[k, C_APEX] = apex
        cyc[k, C_CLEAR] = clear
        cyc[k, C_IMPACTS] = x[i, XS_CYC_IMPACTS]
        cyc[k, C_AIR] = x[i, XS_CYC_AIR]
    stats[i, S_CYCLES] += 1.0
    if x[i, XS_CYC_IMPACTS] > 0.0:
        stats[i, S_CYC_IMPACT] += 1.0
    stats[i, S_APEX_SUM] += apex
    stats[i, S_APEX_SQ] += apex * apex
    stats[i, S_CLEAR_SUM] += clear
    x[i, XS_CYC_APEX] = -1e300
    x[i, XS_CYC_FOOT] = -1e300
    x[i, XS_CYC_IMPACTS] = 0.0
    x[i, XS_CYC_AIR] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_finish(tb, x, ix, i, stats):
    """End of a call: progress, lock-in readings, done flag."""
    r = ix[i, IS_ROBOT]
    stats[i, S_PROGRESS] = x[i, XS_Q] - x[i, XS_YSTART]
    dur = stats[i, S_DURATION]
    for k in range(tb.si[r, SI_K]):
        sq = stats[i, S_SENSE_RMS + k]
        re = stats[i, S_SENSE_AMP + k]
        im = stats[i, S_SENSE_PHASE + k]
        stats[i, S_SENSE_RMS + k] = math.sqrt(max(sq, 0.0) / dur) if dur > 0.0 else 0.0
        stats[i, S_SENSE_AMP + k] = 2.0 * math.sqrt(re * re + im * im) / dur if dur > 0.0 else 0.0
        stats[i, S_SENSE_PHASE + k] = math.atan2(re, im)
    if ix[i, IS_TUMBLED] == 1:
        stats[i, S_TUMBLED] = 1.0
        stats[i, S_TUMBLE_T] = x[i, XS_TUMBLE_T]
    ix[i, IS_STARTED] = 0


@njit(cache=True, error_model="numpy", _nrt=False)
def _sg_advance_lane(
    tb,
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
    wm,
    we,
    wc,
    wi,
):
    """Advance lane i by duration_s under a square wave (freq_hz, volt_v), resumable after
    SG_NEED_CONFIG: a fresh call (IS_STARTED == 0) resets the statistics."""
    tbs = _sg_static(tb)
    r = ix[i, IS_ROBOT]
    exact_kin = int(opts[O_INTEGRATOR]) == SG_RK4_EXACT
    omega = _TWO_PI * freq_hz
    status[i] = OK
    if ix[i, IS_STARTED] == 0:
        for c in range(NSTAT):
            stats[i, c] = 0.0
        stats[i, S_COM_MAX] = -1e300
        stats[i, S_COM_MIN] = 1e300
        stats[i, S_FOOT_MAX] = -1e300
        stats[i, S_FOOT_MIN] = 1e300
        stats[i, S_TUMBLE_T] = -1.0
        stats[i, S_DURATION] = duration_s
        x[i, XS_TEND] = x[i, XS_T] + duration_s
        x[i, XS_YSTART] = x[i, XS_Q]
        x[i, XS_PHT] = x[i, XS_T]
        ix[i, IS_STARTED] = 1
        if ix[i, IS_TUMBLED] == 1:
            ph = x[i, XS_PH] + omega * duration_s
            x[i, XS_PH] = ph - _TWO_PI * math.floor(ph / _TWO_PI)
            x[i, XS_T] = x[i, XS_TEND]
            x[i, XS_PHT] = x[i, XS_T]
            for c in range(NSTAT):
                stats[i, c] = 0.0
            stats[i, S_DURATION] = duration_s
            _sg_finish(tbs, x, ix, i, stats)
            return
        nq = tb.si[r, SI_NQ]
        _sg_note_heights(
            tbs,
            r,
            ix[i, IS_CODE],
            x[i, XS_Q : XS_Q + nq],
            x[i, XS_QD : XS_QD + nq],
            exact_kin,
            x[i, XS_GROUND],
            x,
            i,
            stats,
            ws,
        )
        theta = x[i, XS_PH]
        level = volt_v if theta < math.pi else -volt_v
        if level != x[i, XS_VCMD]:
            stats[i, S_ENERGY] += _sg_energy_switch(tbs, r, x[i, XS_VCMD], level)
            stats[i, S_SWITCHES] += 1.0
            x[i, XS_VCMD] = level
            code = ix[i, IS_CODE]
            st = _sg_settle(
                tbs,
                r,
                x,
                ix,
                i,
                code,
                _sg_active_mask(tbs, r, code),
                level,
                exact_kin,
                ws,
                wm,
                wi,
                stats,
                SE_NONE,
                0,
            )
            if st == _SG_TUMBLE:
                ix[i, IS_TUMBLED] = 1
                x[i, XS_TUMBLE_T] = x[i, XS_T]
            elif st != OK:
                status[i] = st
                ix[i, IS_STARTED] = 0
                return
        if rec.shape[0] > 0 and opts[O_REC_DT] > 0.0 and stats[i, S_REC] == 0.0:
            if x[i, XS_T] >= opts[O_REC_T0]:
                _sg_record(
                    tbs,
                    r,
                    ix[i, IS_CODE],
                    x[i, XS_Q : XS_Q + nq],
                    x[i, XS_QD : XS_QD + nq],
                    exact_kin,
                    x[i, XS_T],
                    x[i, XS_VCMD],
                    rec,
                    stats,
                    i,
                    ws,
                )
    t_end = x[i, XS_TEND]
    while ix[i, IS_TUMBLED] == 0:
        theta = x[i, XS_PH]
        t_ph = x[i, XS_PHT]
        dtheta = (math.pi - theta) if theta < math.pi else (_TWO_PI - theta)
        t_switch = t_ph + dtheta / omega
        last = t_switch >= t_end - 1e-12 * max(1.0, abs(t_end))
        st = _sg_run_interval(
            tb,
            x,
            ix,
            i,
            t_end if last else t_switch,
            stats,
            rec,
            evlog,
            opts,
            ws,
            wm,
            we,
            wc,
            wi,
            omega,
        )
        if st == SG_NEED_CONFIG:
            status[i] = st
            return
        if st == _SG_TUMBLE:
            ix[i, IS_TUMBLED] = 1
            x[i, XS_TUMBLE_T] = x[i, XS_T]
            break
        if st != OK:
            status[i] = st
            ix[i, IS_STARTED] = 0
            return
        if last:
            theta = theta + omega * (t_end - t_ph)
            if theta >= _TWO_PI:
                theta -= _TWO_PI
            if theta >= _TWO_PI or theta < 0.0:
                theta = 0.0
            x[i, XS_PH] = theta
            x[i, XS_PHT] = t_end
            break
        up = theta >= math.pi
        old = x[i, XS_VCMD]
        new = volt_v if up else -volt_v
        rest = _sg_at_rest(tb, x, ix, i, old, ws, wc)
        if rest < 0:
            ix[i, IS_NEED] = ix[i, IS_CODE]
            status[i] = SG_NEED_CONFIG
            return
        if up:
            stats[i, S_UP] += 1.0
            if rest == 1:
                stats[i, S_UP_REST] += 1.0
            _sg_close_cycle(x, i, stats, cyc)
        else:
            stats[i, S_DOWN] += 1.0
            if rest == 1:
                stats[i, S_DOWN_REST] += 1.0
        stats[i, S_ENERGY] += _sg_energy_switch(tbs, r, old, new)
        stats[i, S_SWITCHES] += 1.0
        x[i, XS_VCMD] = new
        x[i, XS_PH] = 0.0 if up else math.pi
        x[i, XS_PHT] = x[i, XS_T]
        code = ix[i, IS_CODE]
        st = _sg_settle(
            tbs,
            r,
            x,
            ix,
            i,
            code,
            _sg_active_mask(tbs, r, code),
            new,
            exact_kin,
            ws,
            wm,
            wi,
            stats,
            SE_NONE,
            0,
        )
        if st == _SG_TUMBLE:
            ix[i, IS_TUMBLED] = 1
            x[i, XS_TUMBLE_T] = x[i, XS_T]
            break
        if st != OK:
            status[i] = st
            ix[i, IS_STARTED] = 0
            return
    if ix[i, IS_TUMBLED] == 1:
        # the lane stops: the clock runs on to the end of the call, nothing moves
        t_ph = x[i, XS_PHT]
        ph = x[i, XS_PH] + omega * (t_end - t_ph)
        x[i, XS_PH] = ph - _TWO_PI * math.floor(ph / _TWO_PI)
        x[i, XS_PHT] = t_end
        nq = tb.si[r, SI_NQ]
        for k in range(nq):
            x[i, XS_QD + k] = 0.0
    x[i, XS_T] = t_end
    _sg_finish(tbs, x, ix, i, stats)


@njit(cache=True, parallel=True, error_model="numpy")
def sag_advance_batch(
    tb,
    x,
    ix,
    run,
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
    wm,
    we,
    wc,
    wi,
):
    """Advance the lanes with ``run[i] == 1`` (parallel lanes); sagittal robots.

    Shapes: x (N, SG_NX), ix (N, SG_NI) int64, run (N,) int64, freq_hz/volt_v/duration_s
    (N,), stats (N, NSTAT), status (N,) int64 (OK, an ERR_* code or SG_NEED_CONFIG: the
    lane waits at the start of a piece for the table of configuration ix[i, IS_NEED]);
    rec (R, SG_NREC), cyc (C, NCYC), evlog (E, NLOG) lane-0 buffers; opts (NOPT,);
    scratch ws (N, SG_NWS, SG_W), wm (N, SG_NWM, SG_NR, SG_W), we (N, SG_NFN, SG_W),
    wc (N, SG_NWC, SG_W) complex, wi (N, SG_NWI, SG_W) int64.
    """
    for i in prange(x.shape[0]):
        if run[i] == 1:
            _sg_advance_lane(
                tb,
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
                ws[i],
                wm[i],
                we[i],
                wc[i],
                wi[i],
            )


@njit(cache=True, error_model="numpy")
def sag_advance_serial(
    tb,
    x,
    ix,
    run,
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
    wm,
    we,
    wc,
    wi,
):
    """Same as :func:`sag_advance_batch` on one thread."""
    for i in range(x.shape[0]):
        if run[i] == 1:
            _sg_advance_lane(
                tb,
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
                ws[i],
                wm[i],
                we[i],
                wc[i],
                wi[i],
            )


@njit(cache=True, error_model="numpy")
def sag_mechanical_energy(tb, x, ix, out):
    """Kinetic + elastic + gravitational energy (J) of every lane into out (N,)."""
    tbs = _sg_static(tb)
    for i in range(x.shape[0]):
        r = ix[i, IS_ROBOT]
        nq = tb.si[r, SI_NQ]
        out[i] = _sg_mech_energy(tbs, r, x[i, XS_Q : XS_Q + nq], x[i, XS_QD : XS_QD + nq])


@njit(cache=True, error_model="numpy")
def sag_contact_positions(tb, x, ix, exact, out, ws):
    """Positions (y, z) of every contact of every lane into out (N, SG_NC, 2) (m)."""
    tbs = _sg_static(tb)
    for i in range(x.shape[0]):
        r = ix[i, IS_ROBOT]
        nq = tb.si[r, SI_NQ]
        for c in range(tb.si[r, SI_C]):
            py, pz, _, _, _, _ = _sg_point(
                tbs, r, c, x[i, XS_Q : XS_Q + nq], x[i, XS_QD : XS_QD + nq], exact, ws[0], ws[1]
            )
            out[i, c, 0] = py
            out[i, c, 1] = pz
