"""Property-based fuzzing of the sagittal phases (hypothesis): random modules, layouts,
flanges, surfaces, drives and ground heights.

Short profile (30 cases) by default; ``MILLIGYM_FUZZ=long python -m pytest
tests/physics/test_sagittal_fuzz.py`` runs the long one (600 cases).
"""

import os

import numpy as np
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from milligym.physics import BatchSimulator, Surface, Terrain
from milligym.physics import kernels as K
from milligym.physics.presets import biped, hexapod
from milligym.physics.sagittal import split_symmetric

LONG = os.environ.get("MILLIGYM_FUZZ") == "long"
FUZZ = settings(
    max_examples=600 if LONG else 30,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
GROUND_TOLERANCE_M = 1e-9  # no contact point ends below the ground by more than this


@st.composite
def sagittal_robots(draw):
    base = draw(st.sampled_from([biped, hexapod]))()
    n_modules = draw(st.integers(1, 3))
    length = base.body_length_m
    # cascaded modules 2-8 mm apart (the paper's modules sit ~7 mm apart; two feet within a
    # fraction of a millimetre make the two-foot stance nearly indeterminate, which the
    # regularised solve does not resolve robustly on frictionless ground: documented)
    spacing = draw(st.floats(2e-3, 8e-3))
    offset = draw(st.floats(-0.2 * length, 0.2 * length))
    positions = [offset + (k - 0.5 * (n_modules - 1)) * spacing for k in range(n_modules)]
    robot = split_symmetric(
        base,
        n_modules,
        positions_m=positions,
        depth_m=draw(st.floats(0.5e-3, 3e-3)),
        flanges=draw(st.booleans()),
        flange_clearance_m=draw(st.floats(0.1e-3, 0.4e-3)),
        pitch_locked=draw(st.booleans()),
    )
    friction = draw(st.sampled_from([0.0, 0.05, 0.2, 0.6, 1.2]))
    surface = Surface(cor=draw(st.floats(0.0, 1.0)), friction=friction)
    robot = robot.replace(
        surface=surface,
        tumble_angle_deg=draw(st.sampled_from([None, 5.0, 20.0])),
        module_asymmetry_sd=draw(st.sampled_from([0.0, 0.1])),
    )
    return robot.with_spread(draw(st.integers(0, 1000)))


@FUZZ
@given(
    robot=sagittal_robots(),
    frequency=st.floats(1.0, 400.0),
    voltage=st.floats(0.0, 200.0),
    ground=st.floats(-1e-3, 1e-3),
    duration=st.floats(0.02, 0.2),
    integrator=st.sampled_from(["exact", "exact", "rk4"]),
)
def test_sagittal_fuzz(robot, frequency, voltage, ground, duration, integrator):
    terrain = Terrain(height_m=(ground,), surfaces=(robot.surface,))
    try:
        sim = BatchSimulator(
            [robot],
            terrain,
            parallel=False,
            integrator=integrator,
            rk4_step_s=5e-6,
            diagnostics=integrator == "exact",
        )
    except ValueError as err:  # ill-posed (Painleve) parameter sets are refused up front
        assert "Painleve" in str(err) or "defective" in str(err)
        reject()
    e0 = sim.mechanical_energy_j()[0]
    s = sim.advance(frequency, voltage, duration, check=False)[0].copy()
    assert sim.status[0] == K.OK, sim.error_message(0)
    assert np.all(np.isfinite(sim.x[0]))
    if robot.surface.cor < 0.95:
        # Newton restitution with Coulomb sliding can gain energy on coupled bodies as the
        # CoR approaches 1 (Kane's paradox); below that no impact may gain energy
        assert s[K.S_KE_GAIN] == 0
    assert s[K.S_UNRESOLVED] <= 10  # rare undecidable instants are kept (counted), never many
    pos = sim.contact_positions_m()[0, : robot.n_modules + len(robot.points)]
    assert np.min(pos[:, 1]) >= ground - GROUND_TOLERANCE_M
    if integrator == "exact" and not s[K.S_TUMBLED]:
        de = sim.mechanical_energy_j()[0] - e0
        losses = s[K.S_DAMP] + s[K.S_IMPACT_LOSS] + s[K.S_FRICTION_LOSS]
        # absolute floor: the mechanical energy itself is computed to ~1e-16 of its size
        floor = 1e-12 * (abs(e0) + robot.mass_kg * robot.gravity_mps2 * robot.body_height_m)
        scale = abs(s[K.S_W_ACT]) + abs(de) + abs(losses)
        assert abs(s[K.S_W_ACT] - de - losses) <= 1e-6 * scale + floor
