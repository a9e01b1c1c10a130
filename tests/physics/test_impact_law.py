"""The ground impact law (docs/model.md Sec. 7.3), checked impact by impact.

The impulse of one touchdown is read from the body velocity change across
``kernels._touchdown`` (the body takes ``+P/M``); the sticking impulse ``P* = W^-1 dv`` is
recomputed here to know which branch of the law applies.
"""

import math

import numpy as np
import pytest

from milligym.physics import BatchSimulator, Robot, Surface
from milligym.physics import kernels as K

ALPHA = 0.588


def _tilted(angle_deg: float, surface: Surface) -> Robot:
    """Table 2's robot with another mode angle (pulls are frequent at 40 deg)."""
    return Robot.from_groups(
        phi_u=1.04,
        phi_g=0.012,
        zeta=0.12,
        mode_angle_deg=angle_deg,
        natural_frequency_hz=923.0,
        mass_kg=0.49e-3,
        at_voltage_v=120.0,
        cor=surface.cor,
        surface=surface,
        name=f"phi{angle_deg:g}",
    )


class Impact:
    """One touchdown of ``robot`` on flat ground with foot velocity (v_fy, v_fz) (m/s)."""

    def __init__(self, robot: Robot, v_fy: float, v_fz: float, qd: float = 0.0):
        sim = BatchSimulator([robot], None, parallel=False)
        self.tables, ground = sim._tables, sim._ground
        x, ix = sim.x, sim.ix
        ey, ez = robot.modes[0].direction
        self.mass = robot.mass_kg
        w = self.tables.scalars[0, K.T_W : K.T_W + 4].reshape(2, 2)
        self.w = w
        self.v_stick = self.tables.scalars[0, K.T_V_STICK]
        x[0, K.X_QD] = qd
        x[0, K.X_VY] = v_fy + ey * qd
        x[0, K.X_VZ] = v_fz + ez * qd
        ix[0, K.I_MODE] = K.FLIGHT
        self.before = x[0].copy()
        self.ke_before = self.kinetic(x[0], robot)
        stats = np.zeros((1, K.NSTAT))
        K._touchdown(self.tables, ground, x, ix, 0, 1, stats)
        self.after = x[0].copy()
        self.mode = int(ix[0, K.I_MODE])
        self.stats = stats[0]
        self.ke_after = self.kinetic(x[0], robot)
        self.impulse = self.mass * (
            self.after[K.X_VY : K.X_VZ + 1] - self.before[K.X_VY : K.X_VZ + 1]
        )
        self.v_after = (
            self.after[K.X_VY] - ey * self.after[K.X_QD],
            self.after[K.X_VZ] - ez * self.after[K.X_QD],
        )
        cor = robot.surface.cor
        self.plastic = v_fz >= 0.0 or cor * abs(v_fz) < self.v_stick
        self.dv = np.array([-v_fy, -v_fz if self.plastic else -(1.0 + cor) * v_fz])
        self.sticking = np.linalg.solve(w, self.dv)

    @staticmethod
    def kinetic(row, robot):
        m = robot.modes[0].modal_mass_kg
        return (
            0.5 * robot.mass_kg * (row[K.X_VY] ** 2 + row[K.X_VZ] ** 2) + 0.5 * m * row[K.X_QD] ** 2
        )


def _random_impacts(rng, n):
    """Shallow touchdowns with a fast foot sweep, both directions, rebound and plastic."""
    for _ in range(n):
        v_fz = -(10 ** rng.uniform(-5.5, -1.5))
        v_fy = rng.choice([-1.0, 1.0]) * abs(v_fz) * 10 ** rng.uniform(-1.0, 3.0)
        yield v_fy, v_fz, rng.normal(0.0, 0.02)


@pytest.mark.parametrize("angle_deg", [10.0, 40.0])
def test_no_slip_impacts_never_pull_gain_energy_and_meet_the_normal_target(angle_deg):
    robot = _tilted(angle_deg, Surface(cor=ALPHA))
    rng = np.random.default_rng(int(angle_deg))
    seen = {"stick": 0, "limit": 0, "lift": 0, "held": 0}
    for v_fy, v_fz, qd in _random_impacts(rng, 400):
        imp = Impact(robot, v_fy, v_fz, qd)
        scale = imp.mass * (abs(v_fy) + abs(v_fz))
        # kinetic energy never increases, and the kernel's own counter agrees
        assert imp.ke_after <= imp.ke_before * (1.0 + 1e-12) + 1e-30
        assert imp.stats[K.S_KE_GAIN] == 0
        pulls = imp.sticking[1] < 0.0
        assert imp.stats[K.S_CONE_FAIL] == (1.0 if pulls else 0.0)
        if not pulls:
            seen["stick"] += 1
            np.testing.assert_allclose(imp.impulse, imp.sticking, rtol=1e-9, atol=1e-12 * scale)
            continue
        wyy, wzy = imp.w[0, 0], imp.w[1, 0]
        lift = (wzy * imp.dv[0] - wyy * imp.dv[1]) / wyy
        if not imp.plastic:
            # the finite-friction limit: no normal impulse, the rebound target met, the
            # slide slowed but not reversed
            seen["limit"] += 1
            assert imp.mode == K.FLIGHT
            assert abs(imp.impulse[1]) <= 1e-12 * scale
            assert imp.v_after[1] == pytest.approx(-ALPHA * v_fz, rel=1e-9)
            assert np.sign(imp.v_after[0]) == np.sign(v_fy)
            assert abs(imp.v_after[0]) < abs(v_fy)
        elif lift >= imp.v_stick:
            # plastic on a no-slip stance: stopped tangentially without pulling, lifted
            seen["lift"] += 1
            assert imp.mode == K.FLIGHT
            assert abs(imp.impulse[1]) <= 1e-12 * scale
            assert abs(imp.v_after[0]) <= 1e-9 * abs(v_fy)
            assert imp.v_after[1] == pytest.approx(lift, rel=1e-9)
        else:
            # a lift slower than the plastic threshold is no separation: the foot is held,
            # by a pull smaller than W_yy v_stick / det W
            seen["held"] += 1
            assert imp.mode == K.STICK
            bound = wyy * imp.v_stick / np.linalg.det(imp.w)
            assert -bound * (1.0 + 1e-9) <= imp.impulse[1] < 0.0
    # every branch was exercised
    assert min(seen.values()) > 0, seen


def test_no_slip_limit_is_the_large_friction_limit_of_the_coulomb_law():
    rng = np.random.default_rng(3)
    no_slip = _tilted(40.0, Surface(cor=ALPHA))
    rough = _tilted(40.0, Surface(cor=ALPHA, friction=math.inf, impact_friction=1e9))
    compared = 0
    for v_fy, v_fz, qd in _random_impacts(rng, 200):
        a = Impact(no_slip, v_fy, v_fz, qd)
        if not (a.sticking[1] < 0.0 and not a.plastic):
            continue
        b = Impact(rough, v_fy, v_fz, qd)
        np.testing.assert_allclose(a.impulse, b.impulse, rtol=1e-6, atol=1e-9 * abs(a.impulse[0]))
        compared += 1
    assert compared > 10


def test_plastic_pull_on_a_slipping_surface_lands_sliding():
    """Impact friction infinite, stance friction finite: the limit impulse leaves the foot
    on the ground (normal velocity exactly 0), sliding the way it came."""
    robot = _tilted(40.0, Surface(cor=ALPHA, friction=1.0, impact_friction=math.inf))
    rng = np.random.default_rng(5)
    landed = 0
    for v_fy, v_fz, qd in _random_impacts(rng, 300):
        imp = Impact(robot, v_fy, v_fz, qd)
        if not (imp.sticking[1] < 0.0 and imp.plastic and v_fz < 0.0):
            continue
        landed += 1
        assert imp.mode == K.SLIP
        assert imp.v_after[1] == 0.0
        assert np.sign(imp.v_after[0]) == np.sign(v_fy) and abs(imp.v_after[0]) < abs(v_fy)
        assert imp.impulse[1] == pytest.approx(0.0, abs=1e-12 * imp.mass * abs(v_fy))
        assert imp.ke_after <= imp.ke_before
    assert landed > 5


@pytest.mark.parametrize(
    ("frequency_hz", "voltage_v"), [(20.0, 200.0), (100.0, 100.0), (400.0, 180.0)]
)
def test_runs_with_many_pulling_impacts_balance_energy(frequency_hz, voltage_v):
    """A 40 deg mode angle makes pulling sticking impulses common (~1 in 40 impacts):
    the runs stay well-posed, never gain energy at an impact and balance energy."""
    robots = [_tilted(40.0, Surface(cor=ALPHA)).with_spread(seed) for seed in range(4)]
    sim = BatchSimulator(robots, None, parallel=False, diagnostics=True)
    e0 = sim.mechanical_energy_j()
    stats = sim.advance(frequency_hz, voltage_v, 0.5).copy()
    e1 = sim.mechanical_energy_j()
    assert np.sum(stats[:, K.S_CONE_FAIL]) > 0
    assert np.all(stats[:, K.S_KE_GAIN] == 0)
    budget = (
        stats[:, K.S_W_ACT]
        - stats[:, K.S_DAMP]
        - stats[:, K.S_IMPACT_LOSS]
        - stats[:, K.S_FRICTION_LOSS]
    )
    scale = np.abs(stats[:, K.S_W_ACT]) + stats[:, K.S_DAMP]
    assert np.all(np.abs(budget - (e1 - e0)) <= 1e-8 * scale)
