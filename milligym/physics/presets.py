"""Named robots. Each factory's docstring quotes the source numbers it uses.

The paper's own robots (``table2``, ``mems``) live in :mod:`milligym.physics.paper`; the
calibrated ones here are members of the families in :mod:`milligym.physics.families`.
"""

from __future__ import annotations

from collections.abc import Callable

from milligym.physics.families import (
    BIPED_COLLECTIVE_FIT,
    HEXAPOD_COLLECTIVE_FIT,
    QUADRUPED_COLLECTIVE_FIT,
    multi_leg_hexapod,
    multi_leg_quadruped,
    two_mode_biped,
)
from milligym.physics.module_families import (
    BIPED_MODULES_FIT,
    HEXAPOD_MODULES_FIT,
    QUADRUPED_MODULES_FIT,
    sagittal_biped,
    sagittal_hexapod,
    sagittal_quadruped,
)
from milligym.physics.paper import mems, table2
from milligym.physics.robot import Robot
from milligym.physics.sagittal import SagittalRobot


def biped() -> Robot:
    """The calibrated two-leg robot (default of MilliGait-v0).

    Table 2's robot (0.49 g, mode 1 at 923 Hz, zeta 0.12, 10 deg, mass ratio 0.30) plus a
    second, nearly horizontal leg mode and Coulomb friction (``families.two_mode_biped``),
    fitted by ``python -m milligym.calibrate --family biped --generations 24
    --population 32 --seeds 12 --window-s 2.0 --start <first fit> --initial-spread 0.08
    --rng 1`` to the paper's experimental numbers (``data/paper_biped.json``): jump
    ~1.3 mm at 2 Hz/160 V, 4.2 mm/s at 5 Hz/160 V, 33.4 +/- 4.5 mm/s at 200 Hz/100 V,
    hop -> run transition at 15-20 Hz, jumps <= 1 mm above a few hundred Hz, top speed
    ~34 mm/s, hopping cheaper per metre than running. Fit report with residuals:
    ``docs/calibration/fit_biped.md`` (J = 0.225).
    """
    return two_mode_biped(**BIPED_COLLECTIVE_FIT)


def hexapod() -> Robot:
    """The calibrated six-leg robot (three cascaded leg modules, Sec. 2 and 6.2).

    ``families.multi_leg``: 1.2 g, 3 PZTs of Table 2's 4 nF, two collective leg modes,
    Coulomb friction. Fitted to ``data/paper_hexapod.json`` (170 mm/s at the second
    resonance, 350 Hz/100 V, and nothing faster at 100 V; eta = 0.117 running at
    17 mm/s, 0.029 in the bipolar convention, at an inferred 230 Hz/18 V; hops of at most
    ~1 mm) in six stages, each starting from the last (earlier stages on the dataset
    versions in git history): ``python -m milligym.calibrate
    --family hexapod`` with ``--generations 14 --population 32 --seeds 4``; ``24 40 12
    --window-s 2.0 --initial-spread 0.08 --rng 1`` (these two on the dataset of commit
    1f564c3, before the upper bounds and the 200 V jump target);
    ``30 48 4 --initial-spread 0.25 --rng 3`` and ``16 40 8 --window-s 2.0
    --initial-spread 0.08 --rng 4`` (on the dataset without the 380/400 Hz bounds);
    ``20 40 8 --window-s 2.0 --initial-spread 0.1 --rng 7`` (speed bounds at +25 %);
    ``20 40 8 --window-s 2.0 --initial-spread 0.1 --rng 9`` (speed bounds at 170 mm/s,
    the shipped dataset). Fit report: ``docs/calibration/fit_hexapod.md`` (J = 0.039).
    """
    return multi_leg_hexapod(**HEXAPOD_COLLECTIVE_FIT)


def quadruped() -> Robot:
    """The calibrated four-leg robot (two leg modules; the robot of the paper's Fig. 14).

    Assumed (the paper gives only "very similar behavior" to the hexapod, Sec. 6.2, and the
    shared 170 mm/s, Conclusion): 0.8 g, 2 PZTs, 14 mm long, and the hexapod's targets
    (``data/paper_quadruped.json``). ``families.multi_leg_quadruped`` fitted from the
    hexapod's stage-3 parameters by ``python -m milligym.calibrate --family quadruped
    --generations 24 --population 40 --seeds 4 --initial-spread 0.2 --rng 5``, then
    ``--generations 16 --population 40 --seeds 8 --window-s 2.0 --initial-spread 0.08
    --rng 6`` from that (both without the 380/400 Hz bounds), then ``--generations 20
    --population 40 --seeds 8 --window-s 2.0 --initial-spread 0.1 --rng 8`` (speed bounds
    at +25 %) and the same with ``--rng 10`` on the shipped dataset (bounds at 170 mm/s).
    Fit report: ``docs/calibration/fit_quadruped.md`` (J = 0.041).
    """
    return multi_leg_quadruped(**QUADRUPED_COLLECTIVE_FIT)


PRESETS: dict[str, Callable[[], Robot]] = {
    "table2": table2,
    "mems": mems,
    "biped": biped,
    "hexapod": hexapod,
    "quadruped": quadruped,
}


def biped_modules() -> SagittalRobot:
    """The sagittal biped calibrated to the paper's envelopes (``BIPED_MODULES_FIT``).

    One leg module under the CoM (the shared PZT keeps the legs in step), pitch free,
    flanges near the body ends above the feet, fitted to ``paper_biped_modules``: the
    paper's biped points plus its envelopes (top speed at most 42.5 mm/s over the whole
    1-400 Hz x 20-200 V drive range, CoM at most 1.25 mm at 300-1000 Hz, no tumbling at
    the paper's drives). Measured on the fit (4 realisations, docs/calibration/
    fit_biped_modules.md): 40.2 mm/s at 216 Hz/100 V, tumbling at >= 140 V from 50 Hz
    up; misses: 20.5 mm/s at the paper's 200 Hz/100 V (paper 33.4), a 0.90 mm hop at
    2 Hz/160 V (paper 1.3) and the hop still 4 % dearer per metre than the run.
    """
    return sagittal_biped(**BIPED_MODULES_FIT, name="biped_modules")


def quadruped_modules() -> SagittalRobot:
    """The sagittal quadruped (Fig. 14's robot) calibrated to the paper's envelopes
    (``QUADRUPED_MODULES_FIT``): two leg modules at -/+3.5 mm, pitch free, flanges at the
    body ends. Measured on the fit (4 realisations, docs/calibration/
    fit_quadruped_modules.md): 137 mm/s at 350 Hz / 100 V (paper 170), 0.72 mm hops at
    2 Hz / 200 V (paper ~1), the most efficient drive a run, tumbling at 400 Hz / 200 V
    and not at the paper's drives; misses: no walking region, and the fit drove the
    module asymmetry to ~0 (its hops are not caused by asynchrony).
    """
    return sagittal_quadruped(**QUADRUPED_MODULES_FIT, name="quadruped_modules")


def hexapod_modules() -> SagittalRobot:
    """The sagittal hexapod (Fig. 13's robot) calibrated to the paper's envelopes
    (``HEXAPOD_MODULES_FIT``): three leg modules at -7, 0, +7 mm, pitch free, flanges at
    the body ends, modules differing by 2.3 % per realisation. Measured on the fit (4
    realisations, docs/calibration/fit_hexapod_modules.md): 151 mm/s at 350 Hz / 100 V
    (paper 170), top speed 173 mm/s (400 Hz / 100 V), 0.87 mm hops at 2 Hz / 200 V
    (paper ~1), the most efficient drive a run (eta 2.4x the hop's), tumbling at 400 Hz /
    200 V and at none of the paper's drives; misses: no walking region.
    """
    return sagittal_hexapod(**HEXAPOD_MODULES_FIT, name="hexapod_modules")


#: sagittal (leg-module, pitch) presets; ``get_robot`` accepts these names too
SAGITTAL_PRESETS: dict[str, Callable[[], SagittalRobot]] = {
    "biped_modules": biped_modules,
    "quadruped_modules": quadruped_modules,
    "hexapod_modules": hexapod_modules,
}


def sagittal_robot_names() -> tuple[str, ...]:
    """Names of the sagittal presets (also accepted by :func:`get_robot`)."""
    return tuple(sorted(SAGITTAL_PRESETS))


def robot_names() -> tuple[str, ...]:
    """Names accepted by :func:`get_robot`."""
    return tuple(sorted(PRESETS))


def get_robot(robot: str | Robot | SagittalRobot) -> Robot | SagittalRobot:
    """A preset by name, or ``robot`` itself if it already is a :class:`Robot` or a
    :class:`~milligym.physics.sagittal.SagittalRobot`."""
    if isinstance(robot, (Robot, SagittalRobot)):
        return robot
    if not isinstance(robot, str):
        raise TypeError(f"robot must be a preset name or a Robot, got {robot!r}")
    factory = PRESETS.get(robot) or SAGITTAL_PRESETS.get(robot)
    if factory is None:
        raise ValueError(
            f"unknown robot {robot!r}; presets are "
            f"{', '.join(robot_names() + sagittal_robot_names())}"
        )
    return factory()
