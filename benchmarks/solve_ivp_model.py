"""The lumped hybrid model written "the way a researcher would", with scipy's solve_ivp.

This is an independent reference for milligym's exact integrator (and the baseline of the
speed comparison in ``bench_physics.py``). It uses nothing from milligym but the robot's
parameters, and follows docs/model.md for a single leg mode:

* flight (Sec. 5): ``M y'' = 0, M z'' = -M g, m q'' + b q' + k q = u``; state
  ``(y, z, vy, vz, q, qd)``;
* stance (Sec. 6): foot pinned at ``(y_f, 0)``, ``m_s q'' + b q' + k q = u - M g e_z`` with
  ``m_s = m + M |e|^2``, ``y = y_f + e_y q``, ``z = e_z q``; state ``(q, qd)``;
* forcing (Sec. 4): ``u = +u0`` on ``(t_k, t_k+1)`` for even ``k``, ``-u0`` for odd ``k``,
  ``t_k = k / (2 f)``; every half period is integrated separately;
* touchdown (Sec. 7): terminal event ``z - e_z q = 0`` falling, in flight (evaluated as
  ``(z - e_z q) / (t - t0)``: a flight that starts on the ground, after a rebound, would
  otherwise have its next bounce located at its own start ``t0`` whenever the bounce is
  shorter than solve_ivp's first step, ending the rebound sequence early; with the naive
  event the impact count fell by up to 40 % and the speed was off by 1-2 %);
* impact map: foot impulse ``Pi`` with ``W^-1 = M (I - c e e^T)``, ``c = M / m_s``; plastic
  (``Pi = -W^-1 v_f``, then stance) if ``alpha |v_fz| < v_stick``, otherwise the no-slip
  rebound ``Pi = W^-1 (-v_fy, -(1 + alpha) v_fz)`` and flight continues;
* lift-off: terminal event ``g + e_z q'' = 0`` falling, in stance, and the immediate
  lift-off test ``g + e_z q''(0+) < 0`` at a forcing switch or after a plastic impact;
* initial condition: at rest in stance at the zero-voltage equilibrium ``q = -M g e_z / k``
  at ``t = 0``; the first half period is at ``+u0``.

Metrics follow milligym's averaging window (docs/model.md Sec. 10): whole periods after
``max(2 periods, 0.2 s)``; jump height = max - min CoM height over the window (the maximum
from a flight apex event ``vz = 0``, extrema in stance from ``qd = 0`` events, plus every
piece end point), mean speed = CoM y progress / window length.

Run ``python benchmarks/solve_ivp_model.py`` for a side-by-side with milligym.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

FLIGHT, STANCE = 0, 1


@dataclass(frozen=True)
class Params:
    """Dimensional parameters of a single-mode robot (SI)."""

    M: float  # total mass (kg)
    m: float  # modal mass (kg)
    k: float  # modal stiffness (N/m)
    b: float  # modal damping (N s/m)
    kappa: float  # actuator force per volt (N/V)
    ey: float
    ez: float
    cor: float  # coefficient of restitution alpha
    v_stick: float  # plastic-impact threshold (m/s)
    g: float = 9.81

    @classmethod
    def from_robot(cls, robot) -> Params:
        """Read the parameters of a ``milligym.physics.Robot`` (nothing else is used)."""
        mode = robot.modes[0]
        return cls(
            M=robot.mass_kg,
            m=mode.modal_mass_kg,
            k=mode.stiffness_npm,
            b=mode.damping_nspm,
            kappa=mode.gain_npv,
            ey=mode.direction[0],
            ez=mode.direction[1],
            cor=robot.surface.cor,
            v_stick=robot.resolved_plastic_speed_mps,
            g=robot.gravity_mps2,
        )

    @property
    def m_s(self) -> float:
        return self.m + self.M * (self.ey**2 + self.ez**2)

    @property
    def omega_n(self) -> float:
        return math.sqrt(self.k / self.m)

    def w_inv(self) -> np.ndarray:
        """Inverse foot compliance W^-1 = M (I - c e e^T), c = M / m_s (kg)."""
        e = np.array([self.ey, self.ez])
        return self.M * (np.eye(2) - (self.M / self.m_s) * np.outer(e, e))


def window(frequency_hz: float, duration_s: float) -> tuple[float, float]:
    """(transient, window) lengths (s): whole periods after max(2 periods, 0.2 s)."""
    n_transient = max(2, math.ceil(0.2 * frequency_hz - 1e-9))
    transient = n_transient / frequency_hz
    n_window = math.floor((duration_s - transient) * frequency_hz + 1e-9)
    if n_window < 1:
        raise ValueError(f"duration_s={duration_s} too short at {frequency_hz} Hz")
    return transient, n_window / frequency_hz


class SolveIvpModel:
    """Hybrid simulation of one robot with ``scipy.integrate.solve_ivp``.

    Args:
        params: the robot's :class:`Params`.
        rtol: relative tolerance passed to solve_ivp.
        atol: absolute tolerance; ``None`` uses ``rtol`` times a per-component scale
            (lengths: the static leg deflection ``u0 / k`` at the drive voltage,
            velocities: that length times ``omega_n``).
        method: solve_ivp method.
        max_step: largest solver step (s); ``None`` leaves the step to solve_ivp's error
            control alone (its default). A quarter of the free-leg period is a safe cap
            against stepping over a touchdown, but it is not needed once the tolerances
            give 1 % accuracy (and it makes loose tolerances pointlessly slow).
        max_pieces: events allowed in one half period before ``RuntimeError``.
    """

    def __init__(
        self,
        params: Params,
        rtol: float = 1e-8,
        atol: float | None = None,
        method: str = "RK45",
        max_step: float | None = None,
        max_pieces: int = 5000,
    ) -> None:
        self.p = params
        self.max_pieces = max_pieces
        self.rtol = rtol
        self.atol = atol
        self.method = method
        self.max_step = math.inf if max_step is None else max_step
        self.n_rhs_pieces = 0  # solve_ivp calls
        self.n_nfev = 0  # right-hand side evaluations

    # ------------------------------------------------------------------ ODEs and events
    def _flight_rhs(self, t, s, u, t0):
        p = self.p
        return [s[2], s[3], 0.0, -p.g, s[5], (u - p.b * s[5] - p.k * s[4]) / p.m]

    def _stance_rhs(self, t, s, u, t0):
        p = self.p
        return [s[1], (u - p.M * p.g * p.ez - p.b * s[1] - p.k * s[0]) / p.m_s]

    def _stance_qdd(self, q, qd, u):
        p = self.p
        return (u - p.M * p.g * p.ez - p.b * qd - p.k * q) / p.m_s

    def _liftoff_value(self, q, qd, u):
        """Normal force per unit mass F_z / M = g + e_z q''."""
        return self.p.g + self.p.ez * self._stance_qdd(q, qd, u)

    def _make_events(self):
        """Event functions (called as ``event(t, s, u, t0)``), built once per model."""
        p = self.p

        def touchdown(t, s, u, t0):
            # foot height z - e_z q, divided by the time since the piece started: a flight
            # that starts on the ground (after a rebound or a lift-off) would otherwise
            # start with a root at t0, and a bounce shorter than the solver's first step
            # would be located at t0 itself (brentq returns a bracket end that is a root).
            # The quotient has the same roots for t > t0 and starts at the foot's normal
            # velocity, which is >= 0 there.
            height = s[1] - p.ez * s[4]
            if t > t0:
                return height / (t - t0)
            if height != 0.0:
                return height * 1e30
            return s[3] - p.ez * s[5]

        touchdown.terminal = True
        touchdown.direction = -1.0

        def apex(t, s, u, t0):
            return s[3]  # vz: CoM apex

        apex.terminal = False
        apex.direction = -1.0

        def liftoff(t, s, u, t0):
            return self._liftoff_value(s[0], s[1], u)

        liftoff.terminal = True
        liftoff.direction = -1.0

        def q_extremum(t, s, u, t0):
            return s[1]  # qd: CoM extrema in stance (z = e_z q)

        q_extremum.terminal = False
        q_extremum.direction = 0.0
        return [touchdown, apex], [liftoff, q_extremum]

    # ------------------------------------------------------------------ discrete maps
    def _impact(self, s):
        """Impact map on a flight state at touchdown; returns (new mode, new state)."""
        p = self.p
        y, z, vy, vz, q, qd = s
        z = p.ez * q  # foot exactly on the ground
        vfy, vfz = vy - p.ey * qd, vz - p.ez * qd
        plastic = vfz >= 0.0 or p.cor * abs(vfz) < p.v_stick
        dv = np.array([-vfy, -vfz if plastic else -(1.0 + p.cor) * vfz])
        py, pz = self._winv @ dv
        if not plastic and pz < 0.0:
            self.n_cone_fail += 1
        vy += py / p.M
        vz += pz / p.M
        qd -= (p.ey * py + p.ez * pz) / p.m
        self.n_impacts += 1
        if self._in_window:
            self.n_impacts_window += 1
        if plastic:
            self.yf = y - p.ey * q
            return STANCE, np.array([q, qd])
        return FLIGHT, np.array([y, z, vy, vz, q, qd])

    def _to_flight(self, s):
        p = self.p
        q, qd = s
        return np.array([self.yf + p.ey * q, p.ez * q, p.ey * qd, p.ez * qd, q, qd])

    def _maybe_lift_off(self, mode, s, u):
        """Immediate lift-off test (at a switch, after a plastic impact)."""
        if mode == STANCE and self._liftoff_value(s[0], s[1], u) < 0.0:
            self.n_liftoffs += 1
            return FLIGHT, self._to_flight(s)
        return mode, s

    def _body(self, mode, s):
        """(y, z) of the CoM."""
        if mode == FLIGHT:
            return s[0], s[1]
        return self.yf + self.p.ey * s[0], self.p.ez * s[0]

    # ------------------------------------------------------------------ driver
    def run(self, frequency_hz: float, voltage_v: float, duration_s: float) -> dict:
        """Simulate from rest for ``duration_s``; metrics over the averaging window."""
        p = self.p
        u0 = p.kappa * voltage_v
        scale_len = u0 / p.k
        scale_vel = scale_len * p.omega_n
        if self.atol is None:
            scales = [scale_len, scale_len, scale_vel, scale_vel, scale_len, scale_vel]
            atol_f = self.rtol * np.array(scales)
            atol_s = self.rtol * np.array([scale_len, scale_vel])
        else:
            atol_f = atol_s = self.atol
        self._winv = p.w_inv()
        flight_events, stance_events = self._make_events()
        self.n_impacts = self.n_liftoffs = self.n_cone_fail = self.n_impacts_window = 0
        self.n_rhs_pieces = self.n_nfev = 0
        transient, win = window(frequency_hz, duration_s)
        half = 0.5 / frequency_hz
        n_half = round(duration_s / half)
        k_win0 = round(transient / half)
        k_win1 = round((transient + win) / half)
        # initial condition: rest in stance at the u = 0 equilibrium
        self.yf = 0.0
        mode, s = STANCE, np.array([-p.M * p.g * p.ez / p.k, 0.0])
        z_max, z_min = -math.inf, math.inf
        z_min_points = math.inf  # min over piece end points only (no stance extrema)
        y_win0 = y_win1 = 0.0
        cpu0 = time.process_time()
        for kh in range(n_half):
            t, t_end = kh * half, (kh + 1) * half
            u = u0 if kh % 2 == 0 else -u0
            in_window = k_win0 <= kh < k_win1
            self._in_window = in_window
            if kh == k_win0:
                y_win0 = self._body(mode, s)[0]
            mode, s = self._maybe_lift_off(mode, s, u)
            pieces = 0
            while t < t_end:
                pieces += 1
                if pieces > self.max_pieces:
                    raise RuntimeError(
                        f"more than {self.max_pieces} events in the half period at t={t:.6g} s "
                        "(chattering: tolerances too loose?)"
                    )
                if in_window:
                    zc = self._body(mode, s)[1]
                    z_max, z_min = max(z_max, zc), min(z_min, zc)
                    z_min_points = min(z_min_points, zc)
                rhs = self._flight_rhs if mode == FLIGHT else self._stance_rhs
                sol = solve_ivp(
                    rhs,
                    (t, t_end),
                    s,
                    method=self.method,
                    args=(u, t),
                    events=flight_events if mode == FLIGHT else stance_events,
                    rtol=self.rtol,
                    atol=atol_f if mode == FLIGHT else atol_s,
                    max_step=self.max_step,
                )
                if sol.status < 0:
                    raise RuntimeError(f"solve_ivp failed at t={t}: {sol.message}")
                self.n_rhs_pieces += 1
                self.n_nfev += sol.nfev
                # non-terminal extremum events (flight apex, stance q extrema)
                if in_window:
                    for ys in sol.y_events[1]:
                        zc = ys[1] if mode == FLIGHT else p.ez * ys[0]
                        z_max, z_min = max(z_max, zc), min(z_min, zc)
                if sol.status == 1 and sol.t_events[0].size:  # terminal event
                    t = float(sol.t_events[0][-1])
                    s = np.array(sol.y_events[0][-1], dtype=float)
                    if in_window:
                        zc = self._body(mode, s)[1]
                        z_max, z_min = max(z_max, zc), min(z_min, zc)
                        z_min_points = min(z_min_points, zc)
                    if mode == FLIGHT:
                        mode, s = self._impact(s)
                        mode, s = self._maybe_lift_off(mode, s, u)
                    else:
                        self.n_liftoffs += 1
                        mode, s = FLIGHT, self._to_flight(s)
                else:
                    t = t_end
                    s = sol.y[:, -1].copy()
            if in_window:
                zc = self._body(mode, s)[1]
                z_max, z_min = max(z_max, zc), min(z_min, zc)
                z_min_points = min(z_min_points, zc)
            if kh + 1 == k_win1:
                y_win1 = self._body(mode, s)[0]
        cpu = time.process_time() - cpu0
        return {
            "jump_height_m": z_max - z_min,
            "max_com_height_m": z_max,
            "min_com_height_m": z_min,
            "jump_height_points_m": z_max - z_min_points,
            "mean_speed_mps": (y_win1 - y_win0) / win,
            "transient_s": transient,
            "window_s": win,
            "n_impacts": self.n_impacts,
            "n_impacts_window": self.n_impacts_window,
            "n_liftoffs": self.n_liftoffs,
            "n_cone_fail": self.n_cone_fail,
            "n_pieces": self.n_rhs_pieces,
            "nfev": self.n_nfev,
            "cpu_s": cpu,
        }


def simulate(
    robot,
    frequency_hz: float,
    voltage_v: float,
    duration_s: float,
    *,
    rtol: float = 1e-8,
    atol: float | None = None,
    method: str = "RK45",
    max_step: float | None = None,
) -> dict:
    """Run the solve_ivp model of ``robot`` (a milligym Robot) from rest."""
    model = SolveIvpModel(Params.from_robot(robot), rtol, atol, method, max_step)
    return model.run(frequency_hz, voltage_v, duration_s)


def _main() -> None:
    from milligym.physics import get_robot
    from milligym.physics import simulate as mg_simulate

    robot = get_robot("table2")
    f, v, dur = 2.0, 160.0, 3.0
    ref = mg_simulate(robot, f, v, dur)
    print(
        f"milligym exact: jump {ref.jump_height_m * 1e3:.6f} mm, "
        f"speed {ref.mean_speed_mps * 1e3:.6f} mm/s, impacts in window {ref.n_impacts}"
    )
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-8, 1e-10):
        res = simulate(robot, f, v, dur, rtol=rtol)
        dj = res["jump_height_m"] / ref.jump_height_m - 1.0
        ds = res["mean_speed_mps"] / ref.mean_speed_mps - 1.0
        print(
            f"rtol {rtol:.0e}: jump {res['jump_height_m'] * 1e3:.6f} mm ({dj:+.2e}), "
            f"speed {res['mean_speed_mps'] * 1e3:.6f} mm/s ({ds:+.2e}), "
            f"impacts in window {res['n_impacts_window']}, pieces {res['n_pieces']}, "
            f"cpu {res['cpu_s'] / dur * 1e3:.1f} ms per simulated s"
        )


if __name__ == "__main__":
    _main()
