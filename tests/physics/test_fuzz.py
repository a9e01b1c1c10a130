"""Property-based fuzzing of the simulator and the env (hypothesis).

Short profile by default; ``MILLIGYM_FUZZ=long python -m pytest -m slow tests/physics/test_fuzz.py``
runs the long one (the number of cases tried is printed by hypothesis' statistics with
``--hypothesis-show-statistics``).
"""

import math
import os
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from milligym.physics import BatchSimulator, Robot, Surface, Terrain, get_robot
from milligym.physics import kernels as K

LONG = os.environ.get("MILLIGYM_FUZZ") == "long"
settings.register_profile(
    "short", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "long", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("long" if LONG else "short")
# the long profile is selected with ``-m slow`` (the default run deselects slow tests and
# runs the short profile)
pytestmark = [pytest.mark.slow] if LONG else []

FOOT_TOLERANCE_M = 1e-9  # the foot is never below the ground by more than this


@pytest.fixture(scope="module", autouse=True)
def _compiled_kernels():
    """Compile (or load) the kernels before any example is timed: a cold numba cache
    takes minutes, which the no-hang check must not count."""
    BatchSimulator(["table2"], parallel=False, diagnostics=True).advance(100.0, 100.0, 0.01)


@st.composite
def robots(draw):
    preset = draw(st.sampled_from(["table2", "biped", "mems", "custom"]))
    if preset != "custom":
        robot = get_robot(preset)
        friction = draw(st.sampled_from([math.inf, 0.0, 0.2, 0.6, 2.0]))
        if len(robot.modes) > 1 and math.isinf(friction):
            friction = 0.5
        cor = draw(st.floats(0.0, 1.0))
        return robot.replace(surface=Surface(cor=cor, friction=friction))
    mass_ratio = draw(st.floats(0.05, 1.0))
    angle = draw(st.floats(0.0, 40.0))
    zeta = draw(st.floats(0.0, 0.5))
    cor = draw(st.floats(0.0, 1.0))
    friction = draw(st.sampled_from([math.inf, 0.1, 0.5, 1.5]))
    return Robot.from_groups(
        phi_u=draw(st.floats(1.01, 1.3)),
        phi_g=0.012 * mass_ratio / 0.3,
        mass_ratio=None,
        zeta=zeta,
        mode_angle_deg=angle,
        natural_frequency_hz=draw(st.floats(200.0, 3000.0)),
        mass_kg=0.49e-3,
        at_voltage_v=120.0,
        cor=cor,
    ).replace(surface=Surface(cor=cor, friction=friction))


@st.composite
def terrains(draw, surface):
    n = draw(st.integers(0, 4))
    starts = sorted(draw(st.lists(st.floats(0.001, 0.05), min_size=n, max_size=n, unique=True)))
    starts = [s for k, s in enumerate(starts) if k == 0 or s - starts[k - 1] > 1e-4]
    heights = [0.0] + [draw(st.floats(-1e-3, 1.5e-3)) for _ in starts]
    return Terrain(
        start_m=tuple(starts),
        height_m=tuple(heights),
        surface_index=(0,) * len(heights),
        surfaces=(surface,),
    )


@given(data=st.data())
def test_simulator_invariants(data):
    robot = data.draw(robots())
    terrain = data.draw(terrains(robot.surface))
    try:
        sim = BatchSimulator([robot], terrain, parallel=False, max_events=20000, diagnostics=True)
    except ValueError as error:
        # ill-posed parameter sets (Painleve slip) are refused up front, by design
        assert "Painleve" in str(error) or "ill-posed" in str(error) or "friction" in str(error)
        reject()
    e0 = sim.mechanical_energy_j()[0]
    work = damp = loss = 0.0
    energy = 0.0
    v_prev = 0.0
    for _ in range(data.draw(st.integers(1, 3))):
        f = data.draw(st.floats(0.1, 2000.0))
        v = data.draw(st.floats(0.0, robot.max_voltage_v))
        period = data.draw(st.floats(1e-3, 10.0))
        period = min(period, 2000.0 / max(f, 0.1), 2.0)  # bound the work per example
        t0 = time.perf_counter()
        stats = sim.advance(f, v, period)[0]
        wall = time.perf_counter() - t0
        assert np.all(np.isfinite(sim.x)), sim.x
        assert np.all(np.isfinite(stats[[K.S_PROGRESS, K.S_ENERGY, K.S_AIRBORNE]]))
        assert stats[K.S_ENERGY] >= 0.0
        assert stats[K.S_MAX_EVENTS_HALF] <= 20000
        assert wall < 60.0  # no hang
        energy += stats[K.S_ENERGY]
        work += stats[K.S_W_ACT]
        damp += stats[K.S_DAMP]
        loss += stats[K.S_IMPACT_LOSS] + stats[K.S_FRICTION_LOSS]
        # energy is the sum of the switch energies: each switch swings at most between
        # -/+ the largest level in play (this call's or the previous call's)
        n_sw = stats[K.S_SWITCHES]
        v_big = max(v, v_prev)
        assert stats[K.S_ENERGY] <= n_sw * robot.switch_energy_j(-v_big, v_big) * (1 + 1e-9) + 1e-18
        v_prev = v
        # foot above ground
        n = len(robot.modes)
        foot_z = sim.x[0, K.X_Z] - float(
            np.dot([m.direction[1] for m in robot.modes], sim.x[0, K.X_Q : K.X_Q + n])
        )
        ground = terrain.height_m[int(sim.ix[0, K.I_SEG])]
        assert foot_z >= ground - FOOT_TOLERANCE_M
    e1 = sim.mechanical_energy_j()[0]
    # closed-form energy integrals: round-off ~1e-6 of the gross flows at worst
    scale = abs(work) + damp + loss + abs(e0) + abs(e1)
    assert abs((work - damp - loss) - (e1 - e0)) <= 1e-5 * scale + 1e-15


@settings(max_examples=15 if not LONG else 300)
@given(
    seed=st.integers(0, 2**31 - 1),
    course=st.sampled_from(["obstacles", "random", "mixed", "rough"]),
    randomize=st.booleans(),
    period=st.sampled_from([0.001, 0.05, 0.5, 2.0]),
)
def test_env_observations_stay_in_space(seed, course, randomize, period):
    import gymnasium as gym

    import milligym  # noqa: F401

    env = gym.make(
        "MilliGait-v0",
        course=course,
        randomize=randomize,
        control_period_s=period,
        max_episode_steps=8,
    )
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    assert env.observation_space.contains(obs)
    for _ in range(8):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert env.observation_space.contains(obs)
        assert math.isfinite(reward) and info["energy_j"] >= 0.0
        if term or trunc:
            break
