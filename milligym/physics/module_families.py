"""Parameterised families of sagittal robots (leg modules, pitch, flanges): what the
calibration fits for the robots the paper saw (docs/model_sagittal.md).

Each family starts from a collective robot of :mod:`milligym.physics.families` (its leg
modes, already fitted to the paper's measured points) and adds what the collective model
cannot have: the body's pitch inertia, the flanges the robot rests and rocks on, the
angle at which it tumbles, and a module-to-module asymmetry. ``MODULE_FAMILIES`` pairs
each with the bounds of its parameters and its shipped dataset, like
:data:`milligym.physics.families.FAMILIES`.
"""

from __future__ import annotations

import dataclasses

from milligym.physics.families import (
    BIPED_COLLECTIVE_FIT,
    HEXAPOD_COLLECTIVE_FIT,
    HEXAPOD_PARAMETERS,
    QUADRUPED_COLLECTIVE_FIT,
    Parameter,
    multi_leg_hexapod,
    multi_leg_quadruped,
    two_mode_biped,
)
from milligym.physics.robot import Robot
from milligym.physics.sagittal import ContactPoint, SagittalRobot, split_symmetric


def _scaled_gains(robot: Robot, scale: float) -> Robot:
    modes = tuple(dataclasses.replace(m, gain_npv=m.gain_npv * scale) for m in robot.modes)
    return robot.replace(modes=modes)


def _with_body(
    robot: SagittalRobot,
    *,
    flange_reach: float,
    flange_clearance_mm: float,
    pitch_inertia_scale: float,
    tumble_angle_deg: float,
) -> SagittalRobot:
    """Flanges at ``flange_reach`` x half the body length, ``flange_clearance_mm`` above
    the feet; pitch inertia ``pitch_inertia_scale`` x a uniform box; the tumble angle."""
    depth = robot.modules[0].depth_m
    a_z = -(depth - flange_clearance_mm * 1e-3)
    half = 0.5 * robot.body_length_m * flange_reach
    points = (
        ContactPoint((half, a_z), "flange", "front flange"),
        ContactPoint((-half, a_z), "flange", "back flange"),
    )
    box = robot.mass_kg * (robot.body_length_m**2 + robot.body_height_m**2) / 12.0
    return robot.replace(
        points=points,
        pitch_inertia_kgm2=box * pitch_inertia_scale,
        tumble_angle_deg=tumble_angle_deg,
    )


def sagittal_biped(
    *,
    gain_scale: float = 1.0,
    flange_reach: float = 1.0,
    flange_clearance_mm: float = 0.3,
    pitch_inertia_scale: float = 1.0,
    tumble_angle_deg: float = 10.0,
    name: str = "biped",
) -> SagittalRobot:
    """The two-leg robot in the sagittal plane: its one leg module (the shared PZT keeps
    the two legs in step, Sec. 2) under the CoM, pitch free, resting on flanges "extended
    in front and behind the legs" (Sec. 5.1).

    The leg modes are the collective biped's (``BIPED_COLLECTIVE_FIT``) with every gain
    times ``gain_scale``; ``flange_reach`` places the flanges at that fraction of the
    half body length (5.5 mm), ``flange_clearance_mm`` above the feet;
    ``pitch_inertia_scale`` scales the uniform-box pitch inertia; the robot has tumbled
    when ``|pitch|`` reaches ``tumble_angle_deg``.
    """
    collective = _scaled_gains(two_mode_biped(**BIPED_COLLECTIVE_FIT), gain_scale)
    robot = split_symmetric(collective, 1, flanges=True, name=name)
    robot = _with_body(
        robot,
        flange_reach=flange_reach,
        flange_clearance_mm=flange_clearance_mm,
        pitch_inertia_scale=pitch_inertia_scale,
        tumble_angle_deg=tumble_angle_deg,
    )
    return robot.replace(source="sagittal_biped family (milligym.physics.module_families)")


#: ``python -m milligym.calibrate --family biped_modules --generations 10 --population 16
#: --seeds 4`` (J = 0.97, 160 candidates, 411 s; docs/calibration/fit_biped_modules.md)
BIPED_MODULES_FIT = dict(
    gain_scale=0.9260504635511314,
    flange_reach=0.9370923748850136,
    flange_clearance_mm=0.42874811875425245,
    pitch_inertia_scale=0.9080019863973297,
    tumble_angle_deg=12.0,
)

#: ``python -m milligym.calibrate --family quadruped_modules --generations 10
#: --population 16 --seeds 4`` (J = 0.56, 160 candidates, 302 s;
#: docs/calibration/fit_quadruped_modules.md)
QUADRUPED_MODULES_FIT = dict(
    gain_scale=0.8625195595403599,
    module_asymmetry_sd=0.00044441879078012934,
    flange_clearance_mm=0.5724427390544544,
    pitch_inertia_scale=0.7567137620017002,
    tumble_angle_deg=12.0,
)

#: ``python -m milligym.calibrate --family hexapod_modules --generations 10
#: --population 16 --seeds 4`` (J = 0.38, 160 candidates, 3,059 s on a shared machine;
#: docs/calibration/fit_hexapod_modules.md)
HEXAPOD_MODULES_FIT = dict(
    gain_scale=0.9346172909030728,
    module_asymmetry_sd=0.022978965425777657,
    flange_clearance_mm=0.5706213531595917,
    pitch_inertia_scale=0.8646334524488949,
    tumble_angle_deg=11.855466467159934,
)

SAGITTAL_BIPED_PARAMETERS = (
    Parameter("gain_scale", 0.8, 1.25, 1.0),
    Parameter("flange_reach", 0.5, 1.0, 1.0),
    Parameter("flange_clearance_mm", 0.05, 0.8, 0.3, log=True),
    Parameter("pitch_inertia_scale", 0.3, 3.0, 1.0, log=True),
    Parameter("tumble_angle_deg", 3.0, 12.0, 10.0),
)


def _sagittal_multi_leg(
    collective: Robot,
    n_modules: int,
    *,
    gain_scale: float,
    module_asymmetry_sd: float,
    flange_clearance_mm: float,
    pitch_inertia_scale: float,
    tumble_angle_deg: float,
    name: str,
) -> SagittalRobot:
    robot = split_symmetric(
        _scaled_gains(collective, gain_scale), n_modules, flanges=True, name=name
    )
    robot = _with_body(
        robot,
        flange_reach=1.0,
        flange_clearance_mm=flange_clearance_mm,
        pitch_inertia_scale=pitch_inertia_scale,
        tumble_angle_deg=tumble_angle_deg,
    )
    return robot.replace(
        module_asymmetry_sd=module_asymmetry_sd,
        source="sagittal multi-leg family (milligym.physics.module_families)",
    )


def sagittal_hexapod(
    *,
    gain_scale: float = 1.0,
    module_asymmetry_sd: float = 0.0,
    flange_clearance_mm: float = 0.3,
    pitch_inertia_scale: float = 1.0,
    tumble_angle_deg: float = 10.0,
    collective: dict[str, float] | None = None,
    name: str = "hexapod",
) -> SagittalRobot:
    """The six-leg robot: three leg modules of 1/3 of the collective hexapod each (at
    -7, 0, +7 mm), every gain times ``gain_scale``, modules differing by
    ``module_asymmetry_sd`` (gain and stiffness, per realisation), flanges at the body
    ends; ``collective`` are the collective family's parameters (default: its shipped
    fit, :data:`HEXAPOD_COLLECTIVE_FIT`)."""
    base = multi_leg_hexapod(**(collective or HEXAPOD_COLLECTIVE_FIT))
    return _sagittal_multi_leg(
        base,
        3,
        gain_scale=gain_scale,
        module_asymmetry_sd=module_asymmetry_sd,
        flange_clearance_mm=flange_clearance_mm,
        pitch_inertia_scale=pitch_inertia_scale,
        tumble_angle_deg=tumble_angle_deg,
        name=name,
    )


def sagittal_quadruped(
    *,
    gain_scale: float = 1.0,
    module_asymmetry_sd: float = 0.0,
    flange_clearance_mm: float = 0.3,
    pitch_inertia_scale: float = 1.0,
    tumble_angle_deg: float = 10.0,
    collective: dict[str, float] | None = None,
    name: str = "quadruped",
) -> SagittalRobot:
    """The four-leg robot of Fig. 14: two leg modules (at -3.5 and +3.5 mm) of 1/2 of
    the collective quadruped each; otherwise as :func:`sagittal_hexapod`."""
    base = multi_leg_quadruped(**(collective or QUADRUPED_COLLECTIVE_FIT))
    return _sagittal_multi_leg(
        base,
        2,
        gain_scale=gain_scale,
        module_asymmetry_sd=module_asymmetry_sd,
        flange_clearance_mm=flange_clearance_mm,
        pitch_inertia_scale=pitch_inertia_scale,
        tumble_angle_deg=tumble_angle_deg,
        name=name,
    )


SAGITTAL_MULTI_LEG_PARAMETERS = (
    Parameter("gain_scale", 0.8, 1.6, 1.0),
    Parameter("module_asymmetry_sd", 0.0, 0.3, 0.05),
    Parameter("flange_clearance_mm", 0.05, 0.8, 0.3, log=True),
    Parameter("pitch_inertia_scale", 0.3, 3.0, 1.0, log=True),
    Parameter("tumble_angle_deg", 3.0, 12.0, 10.0),
)

MODULE_FAMILIES = {
    "biped_modules": (sagittal_biped, SAGITTAL_BIPED_PARAMETERS, "paper_biped_modules"),
    "hexapod_modules": (sagittal_hexapod, SAGITTAL_MULTI_LEG_PARAMETERS, "paper_hexapod_modules"),
    "quadruped_modules": (
        sagittal_quadruped,
        SAGITTAL_MULTI_LEG_PARAMETERS,
        "paper_quadruped_modules",
    ),
}

__all__ = [
    "BIPED_COLLECTIVE_FIT",
    "HEXAPOD_COLLECTIVE_FIT",
    "HEXAPOD_PARAMETERS",
    "MODULE_FAMILIES",
    "QUADRUPED_COLLECTIVE_FIT",
    "SAGITTAL_BIPED_PARAMETERS",
    "SAGITTAL_MULTI_LEG_PARAMETERS",
    "sagittal_biped",
    "sagittal_hexapod",
    "sagittal_quadruped",
]
