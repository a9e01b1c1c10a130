"""The per-configuration event tables of the sagittal kernel (sagittal_tables.py)."""

from __future__ import annotations

import numpy as np

from milligym.physics import BatchSimulator, get_robot
from milligym.physics import kernels as K
from milligym.physics.sagittal_tables import config_modes


def test_slot_event_tables_are_the_event_functions_of_their_configuration():
    # a spread hexapod over drives that visit flight, stick and slip configurations
    sim = BatchSimulator([get_robot("hexapod_modules").with_spread(3)], parallel=False)
    for f, v in ((16.0, 160.0), (216.0, 100.0), (400.0, 60.0)):
        sim.advance(f, v, 0.2)
    a = sim._tables.arrays
    nq = int(a.si[0, K.SI_NQ])
    n_contacts = int(a.si[0, K.SI_C])
    assert a.cn[0] >= 10
    modes_seen = set()
    for s in range(int(a.cn[0])):
        rr, dd, nt = (int(a.cint[0, s, c]) for c in (K.CI_R, K.CI_D, K.CI_NT))
        u = a.cU[0, s, :nq, :rr]
        modes = config_modes(int(a.ccode[0, s]), n_contacts)
        modes_seen.update(modes)
        # |lambda_j| (the scalar abs, as the kernel takes it; numpy's vectorised abs can
        # differ in the last bit) and the modal projections row . vec_j of every function
        assert list(a.cabsl[0, s, :nt]) == [abs(complex(lam)) for lam in a.clam[0, s, :nt]]
        proj = a.cevr[0, s, :, :dd] @ a.cvec[0, s, :dd, :nt]
        scale = np.abs(a.cevr[0, s, :, :dd]) @ np.abs(a.cvec[0, s, :dd, :nt]) + 1e-300
        assert np.all(np.abs(a.cevp[0, s, :, :nt] - proj) <= 1e-12 * scale)
        # the event list's first functions: each contact in order, a touchdown for an
        # open contact (its height: the anchor's z row through U), a lift-off otherwise
        k = 0
        for c, mode in enumerate(modes):
            row = a.cevr[0, s, k, :dd]
            if mode == K.CM_OFF:
                height = a.cg[0, c, K.CG_GZ : K.CG_GZ + nq] @ u
                assert np.allclose(row[:rr], height, rtol=0, atol=1e-12)
                assert np.all(row[rr:dd] == 0.0)
                k += 1
            else:
                assert np.any(row != 0.0)  # a force row
                k += 3 if mode == K.CM_STICK else 2
        # the two tumble functions: -/+ theta
        for sign, kk in ((-1.0, k), (1.0, k + 1)):
            assert np.allclose(a.cevr[0, s, kk, :rr], sign * u[2], rtol=0, atol=1e-12)
        assert np.all(a.cevr[0, s, k + 2 :] == 0.0)
    assert {K.CM_OFF, K.CM_STICK} <= modes_seen


def _first_ill_posed(st, mu, combos):
    """The reference rule, configuration by configuration: the first combination whose
    D = G M^-1 H^T has a non-positive determinant ratio (or None)."""
    from milligym.physics.sagittal_tables import _rows

    for modes in combos:
        g, h, _, _ = _rows(st, list(modes), mu)
        ref = g @ (st.minv[:, None] * g.T)
        det_ref = abs(np.linalg.det(ref)) + 1e-300
        if det_ref < 1e-12 * np.prod(np.abs(np.diag(ref)) + 1e-300):
            continue
        if np.linalg.det(g @ (st.minv[:, None] * h.T)) / det_ref <= 1e-9:
            return [int(m) for m in modes]
    return None


def test_the_batched_well_posedness_check_refuses_exactly_the_ill_posed_configurations():
    """check_well_posed takes every D as a block of one product matrix, batched by size;
    on the three leg-module robots (5 and 7 contacts: every combination, and the single /
    pair rule) over frictions from well-posed to Painleve it refuses exactly when a
    configuration by configuration check finds an ill-posed one, and names that one."""
    import dataclasses

    import pytest

    from milligym.physics.sagittal_tables import (
        _slip_combinations,
        check_well_posed,
        static_model,
    )

    refused = 0
    for name in ("biped_modules", "quadruped_modules", "hexapod_modules"):
        robot = get_robot(name).with_spread(2)
        st = static_model(robot)
        combos = _slip_combinations(len(st.roles))
        assert all(((c == K.CM_SLIP_P) | (c == K.CM_SLIP_N)).any() for c in combos)
        for mu in (0.3, 1.0, 2.0, 5.0):
            surface = dataclasses.replace(robot.surface, friction=mu)
            bad = _first_ill_posed(st, mu, combos)
            if bad is None:
                check_well_posed(robot, st, surface)
                continue
            refused += 1
            with pytest.raises(ValueError, match="Painleve") as err:
                check_well_posed(robot, st, surface)
            assert f"configuration {bad} " in str(err.value)
    assert refused >= 3  # the sweep reaches the ill-posed frictions
