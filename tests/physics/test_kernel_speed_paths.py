"""The shortcuts of the faster exact kernel (docs/performance.md) compute what they replace."""

from __future__ import annotations

import cmath

import numpy as np

from milligym.physics import BatchSimulator, get_robot
from milligym.physics import kernels as K
from milligym.physics.tables import build_tables


def test_cached_lane_tables_are_copies():
    robot = get_robot("biped")
    first = build_tables([robot], [(robot.surface,)])
    for array in first:
        array[...] = 0  # a caller writing into its tables must not reach the cache
    again = build_tables([robot], [(robot.surface,)])
    sim = BatchSimulator([robot], parallel=False)
    for a, b in zip(again, sim._tables):
        np.testing.assert_array_equal(a, b)
    assert np.any(again.phases != 0.0)


def test_phase_rows_match_the_eigen_decomposition():
    for name in ("table2", "biped"):
        robot = get_robot(name)
        tables = build_tables([robot], [(robot.surface,)])
        n = len(robot.modes)
        ez = np.array([mode.direction[1] for mode in robot.modes])
        for p in range(tables.phases.shape[1]):
            nt = int(tables.counts[0, K.C_NTERMS + p])
            lam = tables.eigen[0, p, K.EG_LAM, :nt]
            got = tables.phases[0, p, K.PH_ABS_LAM, :nt]
            np.testing.assert_allclose(got, np.abs(lam), rtol=1e-15)
            vec = tables.eigen[0, p, K.EG_VEC : K.EG_VEC + n, :nt]
            amp = np.abs(ez) @ np.abs(vec)
            np.testing.assert_allclose(tables.phases[0, p, K.PH_FOOT_AMP, :nt], amp, rtol=1e-14)


def test_root_search_returns_the_exponentials_at_its_root():
    lam = np.array([complex(-300.0, 6000.0)])
    coef = np.array([[complex(1e-3, 2e-4)]])
    abs_lam = np.abs(lam)
    ez = np.zeros(1, complex)
    # F(t) = 1 - 10 t + 2 Re(C e^{lambda t}): a root near t = 0.1 s
    root, n_eval = K._first_root(
        1.0, -10.0, 0.0, coef, 0, lam, np.array([2.0]), 1, 1.0, np.zeros(1), abs_lam, 0.0, ez, False
    )
    assert 0.09 < root < 0.11 and n_eval > 1
    exact = cmath.exp(lam[0] * root)
    assert abs(ez[0] - exact) <= 1e-14 * abs(exact)
    # the start t = 0 skips the transcendental calls: e^0 = 1
    root0, _ = K._first_root(
        -1.0, 0.0, 0.0, coef, 0, lam, np.array([2.0]), 1, 1.0, np.zeros(1), abs_lam, 0.0, ez, False
    )
    assert root0 == 0.0 and ez[0] == 1.0


def test_a_dip_that_stays_within_round_off_is_no_root_with_shallow_dips():
    # F = a (cos wt - 1) + |b| (wt - sin wt) - eps t^2 / 2 (a, |b| > 0): zero value and
    # slope at t = 0, curvature -eps, jerk |b| w^3, so F dips to 2 eps^3 / (3 (b w^3)^2)
    # = 7e-31 below zero, far below the zero tolerance (~2e-15), and is positive after
    # 3 eps / (|b| w^3) = 3 ps; the jerk does not reverse the dip within s_min = 1 ps
    w, a, b, eps = 1000.0, 1e-3, -1e-3, 1e-6
    lam = np.array([complex(0.0, w)])
    coef = np.array([[complex(a, -b)]])  # Re(C e^{iwt}) = a cos wt + b sin wt
    args = (lam, np.array([1.0]), 1, 0.01, np.zeros(1), np.abs(lam), 0.0, lam[:0])
    c0, c1, c2 = -a, -b * w, (a * w * w - eps) / 2.0
    root_old, _ = K._first_root(c0, c1, c2, coef, 0, *args, False)
    root_new, _ = K._first_root(c0, c1, c2, coef, 0, *args, True)
    assert root_old == 0.0
    assert root_new == -1.0
