"""The ``MilliGait-v1`` task of each robot: one table row per robot, every tuned number here.

Each :class:`RobotTask` holds the numbers that make v1 a switching task *for that robot*,
with the measurement that produced them (``source``); ``docs/environment.md`` shows the
tables. When the presets change (the sagittal multi-module physics and the recalibration
to the paper's envelopes), rerun the commands in ``source`` and update the row: nothing
else in the package holds a tuned task number. Derived quantities (the energy weight, the
registered time limit) are computed from the row, never stored beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from milligym import _checks as check
from milligym.envs.course_spec import CourseSpec

#: share of a millimetre's value the fastest drive may spend on energy (see energy_weight)
ENERGY_VALUE_FRACTION = 0.5


@dataclass(frozen=True)
class RobotTask:
    """One robot's v1 task (SI units).

    Attributes:
        robot: preset name.
        control_period_s: length of a control period (s).
        course: the random course distribution (:class:`CourseSpec`).
        budget_speed_mps: the mission's required mean speed D / T is drawn uniformly from
            this range (m/s); the budget T is D over that speed, rounded up to whole
            control periods.
        fastest_energy_per_m_j: charging energy per metre (J/m = mJ/mm) of the robot's
            fastest flat-ground drive at its voltage limit (measured; see ``source``).
        source: the commands and measurements behind the numbers.
    """

    robot: str
    control_period_s: float
    course: CourseSpec
    budget_speed_mps: tuple[float, float]
    fastest_energy_per_m_j: float
    source: str

    def __post_init__(self) -> None:
        check.in_range("control_period_s", self.control_period_s, 1e-3, 10.0, "s")
        lo, hi = self.budget_speed_mps
        check.positive("budget_speed_mps[0]", lo, "m/s")
        if not hi >= lo:
            raise ValueError(f"budget_speed_mps must satisfy low <= high, got {(lo, hi)!r}")
        check.positive("fastest_energy_per_m_j", self.fastest_energy_per_m_j, "J/m")

    @property
    def energy_weight(self) -> float:
        """Reward per mJ: ``ENERGY_VALUE_FRACTION`` / (fastest drive's mJ per mm).

        Progress is worth 1 per mm; at this weight the fastest, most expensive drive
        still keeps half of each millimetre's value, so arriving is always worth its
        energy, while the cheap drives (3-5x cheaper per mm) keep 80-90 %: energy is a
        real share of the return without ever making the mission not worth doing.
        """
        return ENERGY_VALUE_FRACTION / self.fastest_energy_per_m_j

    def max_budget_s(self) -> float:
        """The longest budget a drawn mission can have (s, whole periods)."""
        longest = self.course.goal_m[1] / self.budget_speed_mps[0]
        return math.ceil(longest / self.control_period_s - 1e-9) * self.control_period_s


ROBOT_TASKS: dict[str, RobotTask] = {
    "biped": RobotTask(
        robot="biped",
        control_period_s=0.5,
        course=CourseSpec(
            goal_m=(0.20, 0.30),
            barriers=(0, 3),
            barrier_height_m=(0.3e-3, 1.3e-3),
            barrier_width_m=(1e-3, 3e-3),
            rough_stretches=(0, 2),
            rough_length_m=(0.025, 0.04),
            rough_sd_m=(30e-6, 100e-6),
            patches=(0, 1),
            patch_length_m=(0.02, 0.04),
            patch_surfaces=("metal", "carpet", "rubber"),
            min_gap_m=0.005,
        ),
        budget_speed_mps=(0.015, 0.045),
        fastest_energy_per_m_j=1.13,
        source=(
            "barrier heights: `python benchmarks/barrier_pass.py --v1 --robot biped --heights "
            "0.3,0.5,0.7,1.0,1.3 --seeds 8 --seconds 3` (the 60 V run passes none above 0.3 "
            "mm; a hop needs 100 / 120 / 140 / 180 / 200 V for 0.3 / 0.5 / 0.7 / 1.0 / 1.3 "
            "mm); rough and patches: `python benchmarks/terrain_response.py --robot biped "
            "--seeds 8 --window-s 3` (30-100 um slows the 60 V run from 35 to 21-4 mm/s and "
            "raises it from 0.36 to 0.60-3.0 mJ/mm, the 200 V hop stays at 16-17 mm/s and "
            "0.45 mJ/mm); budget speeds: the 200 V hop's 17 mm/s to 1.3 x the gait map's "
            "optimal run (34 mm/s); fastest drive 216 Hz / 200 V: 1.13 mJ/mm "
            "(docs/gait_map/gait_map_biped.csv)"
        ),
    ),
    "quadruped": RobotTask(
        robot="quadruped",
        control_period_s=0.5,
        course=CourseSpec(
            goal_m=(0.50, 0.80),
            barriers=(0, 3),
            barrier_height_m=(0.3e-3, 0.9e-3),
            barrier_width_m=(1e-3, 3e-3),
            rough_stretches=(0, 2),
            rough_length_m=(0.06, 0.12),
            rough_sd_m=(30e-6, 100e-6),
            patches=(0, 1),
            patch_length_m=(0.04, 0.08),
            patch_surfaces=("metal", "carpet", "rubber"),
        ),
        budget_speed_mps=(0.04, 0.15),
        fastest_energy_per_m_j=1.36,
        source=(
            "barrier heights: `python benchmarks/barrier_pass.py --v1 --robot quadruped "
            "--heights 0.3,0.6,0.9 --seeds 8 --seconds 3` (hops need 140 / 180 V for 0.3 / 0.6 "
            "mm and mostly fail at 0.9 mm, where a 100 V run bounces over for ~43 mJ); rough "
            "and patches: `python benchmarks/terrain_response.py --robot quadruped --seeds 8 "
            "--window-s 3` (roughness slows running 2-10x, hops on carpet and rubber are the "
            "cheapest gait, hops on metal the dearest); budget speeds: the 200 V hop's 41 mm/s "
            "to 1.5 x the gait map's optimal run (96 mm/s); fastest drive 381 Hz / 190 V: "
            "1.36 mJ/mm (docs/gait_map/gait_map_quadruped.csv)"
        ),
    ),
    "hexapod": RobotTask(
        robot="hexapod",
        control_period_s=0.5,
        course=CourseSpec(
            goal_m=(0.50, 0.80),
            barriers=(0, 3),
            barrier_height_m=(0.3e-3, 0.9e-3),
            barrier_width_m=(1e-3, 3e-3),
            rough_stretches=(0, 2),
            rough_length_m=(0.06, 0.12),
            rough_sd_m=(30e-6, 100e-6),
            patches=(0, 1),
            patch_length_m=(0.04, 0.08),
            patch_surfaces=("metal", "carpet", "rubber"),
        ),
        budget_speed_mps=(0.05, 0.19),
        fastest_energy_per_m_j=2.27,
        source=(
            "barrier heights: `python benchmarks/barrier_pass.py --v1 --robot hexapod "
            "--heights 0.3,0.6,0.9 --seeds 8 --seconds 3` (hops need 140 / 180 V for 0.3 / 0.6 "
            "mm and mostly fail at 0.9 mm, where a 100 V run bounces over for ~82 mJ); rough "
            "and patches: `python benchmarks/terrain_response.py --robot hexapod --seeds 8 "
            "--window-s 3`; budget speeds: the 140 V hop's 41 mm/s (x 1.2) to 1.45 x the gait "
            "map's optimal run (130 mm/s); fastest drive 381 Hz / 200 V: 2.27 mJ/mm "
            "(docs/gait_map/gait_map_hexapod.csv)"
        ),
    ),
}


#: the leg-module robots' rule (one for all three): budget speeds from the fastest regular
#: hop of the level gait map to 0.9 x its fastest drive at which none of 8 realisations
#: tumbles; that drive's mJ/mm is the fastest energy
_LEVEL_SOURCE = (
    "level ground only (the sagittal kernel has no barriers, steps, roughness or patches "
    "yet). `python -m milligym.analysis.gait_map --robot {robot} --seeds 8 --window-s 2` "
    "(40 x 20 cells, 1-400 Hz x 10-200 V) and the cells' tumbled realisations "
    "(`GaitMap.tumbled_seeds`): the fastest hop {hop}, the fastest untumbled drive "
    "{fastest}; {verdict}"
)
_RUN_ONLY = (
    "on level ground a {band} run at 20-{v_top} V is the cheapest drive at every speed "
    "from {slowest} ({costs} mJ/mm) and no hop is on the efficient frontier: the task is "
    "pace and tumble avoidance, not a gait switch, until the kernel knows terrain"
)


def _level_row(
    robot: str,
    goal_m: tuple[float, float],
    budget_speed_mps: tuple[float, float],
    fastest_energy_per_m_j: float,
    **source: str,
) -> RobotTask:
    """A leg-module robot's row: level ground of its own surface, 0.5 s periods."""
    return RobotTask(
        robot=robot,
        control_period_s=0.5,
        course=CourseSpec(goal_m=goal_m, barriers=(0, 0), rough_stretches=(0, 0), patches=(0, 0)),
        budget_speed_mps=budget_speed_mps,
        fastest_energy_per_m_j=fastest_energy_per_m_j,
        source=_LEVEL_SOURCE.format(robot=robot, **source),
    )


ROBOT_TASKS.update(
    {
        "biped_modules": _level_row(
            "biped_modules",
            (0.10, 0.20),
            (0.0135, 0.0344),
            0.733,
            hop="13.5 mm/s at 11.7 Hz / 180 V (0.41 mJ/mm)",
            fastest=(
                "216.4 Hz / 90 V, 38.2 mm/s, 0.733 mJ/mm (236 of 800 cells with a tumbled "
                "realisation, all near the 216 Hz resonance)"
            ),
            verdict=(
                "hops are the cheaper gait per metre (0.36-0.41 against the run's 0.53 "
                "mJ/mm), so a mission between the two speeds is a switching decision"
            ),
        ),
        "quadruped_modules": _level_row(
            "quadruped_modules",
            (0.50, 0.80),
            (0.0391, 0.127),
            0.734,
            hop="39.1 mm/s at 21.6 Hz / 200 V (0.71 mJ/mm)",
            fastest="400 Hz / 90 V, 141.2 mm/s, 0.734 mJ/mm (44 of 800 cells with a tumbled "
            "realisation)",
            verdict=_RUN_ONLY.format(
                band="343-400 Hz", v_top=90, slowest="35 mm/s", costs="0.12-0.73"
            ),
        ),
        "hexapod_modules": _level_row(
            "hexapod_modules",
            (0.50, 0.80),
            (0.0546, 0.174),
            1.204,
            hop="54.6 mm/s at 15.9 Hz / 200 V (0.56 mJ/mm)",
            fastest="400 Hz / 110 V, 192.9 mm/s, 1.204 mJ/mm (21 of 800 cells with a "
            "tumbled realisation)",
            verdict=_RUN_ONLY.format(band="400 Hz", v_top=80, slowest="32 mm/s", costs="0.24-0.84"),
        ),
    }
)

#: the robots of the standard suite (symmetric lumped models, terrain of every kind)
V1_ROBOTS = ("biped", "quadruped", "hexapod")
#: the leg-module robots (sagittal kernel, level ground only; not in the standard suite)
LEG_MODULE_ROBOTS = ("biped_modules", "quadruped_modules", "hexapod_modules")


def robot_task(robot: str) -> RobotTask:
    """The v1 task row of a preset (``ValueError`` naming the allowed robots otherwise)."""
    if not isinstance(robot, str) or robot not in ROBOT_TASKS:
        raise ValueError(
            f"MilliGait-v1 has task configurations for robots {', '.join(ROBOT_TASKS)}; got "
            f"{robot!r} (a custom Robot object uses the row of its preset name: pass "
            "robot_task= to choose one)"
        )
    return ROBOT_TASKS[robot]
