"""The task configuration of the MilliGait envs and what follows from it alone: the
version defaults, domain randomisation of robot and course, and the simulator capacity
every course of a configuration needs (:class:`TaskConfig`, one per env)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from milligym import _checks as check
from milligym.envs import sensing
from milligym.envs.actions import ACTION_MODES
from milligym.envs.course import (
    Course,
    RandomCourseSpec,
    get_course,
    random_course,
)
from milligym.envs.course_spec import CourseSpec, draw_course
from milligym.envs.robot_tasks import RobotTask, robot_task
from milligym.physics.presets import get_robot
from milligym.physics.robot import Robot
from milligym.physics.sagittal import SagittalRobot, is_sagittal
from milligym.physics.terrain import Terrain
from milligym.registration import EPISODE_STEPS

ERROR_MODES = ("raise", "truncate")
OBS_MODES = ("blind", "privileged")
V1_OBS_MODES = sensing.V1_OBS_MODES
VERSIONS = ("v0", "v1")
DEFAULT_HORIZON_STEPS = EPISODE_STEPS["MilliGait-v0"]
#: defaults that differ between the versions (v1: ``None`` = the robot's task row)
V0_DEFAULTS = {
    "course": "obstacles",
    "control_period_s": 0.5,
    "energy_weight": 0.5,
    "obs_mode": "blind",
    "sensor_noise": 0.0,
}
V1_DEFAULTS = {"course": "random", "obs_mode": "tracked", "sensor_noise": 1.0}
#: options only v1 has
V1_ONLY = ("distance_m", "budget_s", "budget_speed_mps", "hide_privileged")

PRIVILEGED_FEATURES = (
    (
        "obstacle_distance_mm",
        "distance from the foot to the next obstacle face (200 if none)",
        "mm",
    ),
    ("obstacle_height_mm", "height of the next obstacle (0 if none)", "mm"),
    ("surface_cor", "coefficient of restitution under the foot", "-"),
    ("surface_friction", "friction coefficient under the foot (capped at 5)", "-"),
    ("goal_distance_mm", "distance from the CoM to the goal line", "mm"),
)


@dataclass(frozen=True)
class TaskConfig:
    """Everything that defines the task (see the env docstrings for meanings and units).

    ``version`` picks the task: ``"v0"`` (``MilliGait-v0``) or ``"v1"`` (``MilliGait-v1``).
    Fields left at ``None`` take the version's default (v1: the robot's row of
    :data:`~milligym.envs.robot_tasks.ROBOT_TASKS`); :meth:`resolved` fills them in.
    """

    robot: str | Robot = "biped"
    course: str | Course | None = None
    control_period_s: float | None = None
    energy_weight: float | None = None
    progress_weight: float = 1.0
    action_mode: str = "normalized"
    frequency_range_hz: tuple[float, float] = (1.0, 400.0)
    voltage_range_v: tuple[float, float] = (0.0, 200.0)
    obs_mode: str | None = None
    history_length: int = 4
    sensor_noise: float | None = None
    fabrication_spread: float = 0.05
    randomize: bool = False
    random_course_spec: RandomCourseSpec | CourseSpec | None = None
    on_simulation_error: str = "raise"
    version: str = "v0"
    distance_m: float | None = None
    budget_s: float | None = None
    budget_speed_mps: tuple[float, float] | None = None
    hide_privileged: tuple[str, ...] | None = None

    def resolved(self) -> TaskConfig:
        version = check.choice("version", self.version, VERSIONS)
        robot = get_robot(self.robot)
        if version == "v0":
            for name in V1_ONLY:
                if getattr(self, name) is not None:
                    raise ValueError(
                        f"{name} is a MilliGait-v1 option (version='v1'); v0 has a fixed "
                        f"course goal and time limit and no privileged groups, got "
                        f"{name}={getattr(self, name)!r}"
                    )
            filled = {k: v for k, v in V0_DEFAULTS.items() if getattr(self, k) is None}
            if self.random_course_spec is not None and not isinstance(
                self.random_course_spec, RandomCourseSpec
            ):
                raise TypeError(
                    "v0's random_course_spec must be a RandomCourseSpec, got "
                    f"{self.random_course_spec!r}"
                )
        else:
            row = robot_task(robot.name)
            filled = {k: v for k, v in V1_DEFAULTS.items() if getattr(self, k) is None}
            if self.control_period_s is None:
                filled["control_period_s"] = row.control_period_s
            if self.energy_weight is None:
                filled["energy_weight"] = row.energy_weight
            if self.budget_speed_mps is None:
                filled["budget_speed_mps"] = row.budget_speed_mps
            else:
                lo, hi = _pair("budget_speed_mps", self.budget_speed_mps)
                if not (0.0 < lo <= hi):
                    raise ValueError(
                        f"budget_speed_mps must satisfy 0 < low <= high (m/s), got "
                        f"{self.budget_speed_mps!r}"
                    )
                filled["budget_speed_mps"] = (lo, hi)
            if self.random_course_spec is None:
                filled["random_course_spec"] = row.course
            elif not isinstance(self.random_course_spec, CourseSpec):
                raise TypeError(
                    "v1's random_course_spec must be a milligym.envs.CourseSpec, got "
                    f"{self.random_course_spec!r}"
                )
            filled["hide_privileged"] = _hidden_groups(
                self.hide_privileged, self.obs_mode or V1_DEFAULTS["obs_mode"]
            )
            if self.distance_m is not None:
                check.in_range("distance_m", self.distance_m, 1e-3, 100.0, "m")
            if self.budget_s is not None:
                check.in_range("budget_s", self.budget_s, 1e-3, 1e5, "s")
        cfg = replace(self, **filled)
        if cfg.course != "random":
            get_course(cfg.course)
        if is_sagittal(robot):
            _check_flat(cfg, robot)
        check.in_range("control_period_s", cfg.control_period_s, 1e-3, 10.0, "s")
        check.non_negative("energy_weight", cfg.energy_weight)
        check.real_number("progress_weight", cfg.progress_weight)
        check.choice("action_mode", cfg.action_mode, ACTION_MODES)
        check.choice("obs_mode", cfg.obs_mode, OBS_MODES if version == "v0" else V1_OBS_MODES)
        check.choice("on_simulation_error", cfg.on_simulation_error, ERROR_MODES)
        f_lo, f_hi = _pair("frequency_range_hz", cfg.frequency_range_hz)
        if not (0.0 < f_lo < f_hi <= 1e5):
            raise ValueError(
                f"frequency_range_hz must satisfy 0 < low < high <= 1e5 Hz, "
                f"got {cfg.frequency_range_hz!r}"
            )
        v_lo, v_hi = _pair("voltage_range_v", cfg.voltage_range_v)
        if not (0.0 <= v_lo < v_hi):
            raise ValueError(
                f"voltage_range_v must satisfy 0 <= low < high, got {cfg.voltage_range_v!r}"
            )
        if v_hi > robot.max_voltage_v:
            raise ValueError(
                f"voltage_range_v high end {v_hi:g} V exceeds robot "
                f"{robot.name!r}'s limit of {robot.max_voltage_v:g} V"
            )
        check.integer("history_length", cfg.history_length, 0, 64)
        check.in_range("sensor_noise", cfg.sensor_noise, 0.0, 10.0)
        check.in_range("fabrication_spread", cfg.fabrication_spread, 0.0, 0.3)
        if not isinstance(cfg.randomize, bool):
            raise TypeError(f"randomize must be a bool, got {cfg.randomize!r}")
        return replace(
            cfg, robot=robot, frequency_range_hz=(f_lo, f_hi), voltage_range_v=(v_lo, v_hi)
        )

    @property
    def task_row(self) -> RobotTask:
        """The v1 task row of the robot (v1 only)."""
        return robot_task(get_robot(self.robot).name)

    @property
    def obs_names(self) -> tuple[str, ...]:
        if self.version == "v1":
            mode = self.obs_mode or V1_DEFAULTS["obs_mode"]
            table = sensing.feature_table(mode, self.history_length, 1.0, 1.0, 1.0, 1.0)
            return tuple(f.name for f in table)
        names = ["progress_mm", "speed_mmps"]
        names += [f"progress_lag{k}_mm" for k in range(1, self.history_length + 1)]
        names += [
            "max_height_mm",
            "contact_duty",
            "energy_mj",
            "prev_frequency",
            "prev_voltage",
            "elapsed_s",
        ]
        if (self.obs_mode or V0_DEFAULTS["obs_mode"]) == "privileged":
            names += [name for name, _, _ in PRIVILEGED_FEATURES]
        return tuple(names)


def _hidden_groups(groups: object, obs_mode: str | None) -> tuple[str, ...]:
    """``hide_privileged`` checked: groups of :data:`sensing.PRIVILEGED_GROUPS`, each once,
    and only on the privileged observation."""
    if groups is None or groups == ():
        return ()
    allowed = tuple(sensing.PRIVILEGED_GROUPS)
    if isinstance(groups, str) or not isinstance(groups, (tuple, list)):
        raise ValueError(
            f"hide_privileged must be a tuple of group names from {allowed}, got {groups!r}"
        )
    for group in groups:
        check.choice("hide_privileged entry", group, allowed)
    if len(set(groups)) != len(groups):
        raise ValueError(f"hide_privileged names a group twice: {groups!r}")
    if obs_mode != "privileged":
        raise ValueError(
            f"hide_privileged={tuple(groups)!r} hides privileged features and needs "
            f"obs_mode='privileged', got obs_mode={obs_mode!r}"
        )
    return tuple(groups)


def _check_flat(config: TaskConfig, robot: SagittalRobot) -> None:
    """Leg-module robots run in v1 on level courses of one surface only: the sagittal
    kernel has no barriers, steps, roughness or patches yet (docs/model_sagittal.md)."""
    if config.version != "v1":
        raise ValueError(
            f"robot {robot.name!r} has leg modules: it runs in MilliGait-v1 (version='v1') "
            "only; v0 stays the symmetric robots' task"
        )
    where = "the sagittal kernel simulates level ground of one surface only"
    if config.course == "random":
        spec = config.random_course_spec
        if spec.max_features() > 0:
            raise ValueError(
                f"robot {robot.name!r} has leg modules and {where}; its random_course_spec "
                f"draws up to {spec.barriers[1]} barriers, {spec.rough_stretches[1]} rough "
                f"stretches and {spec.patches[1]} patches; allowed: barriers=(0, 0), "
                "rough_stretches=(0, 0), patches=(0, 0)"
            )
        return
    course = get_course(config.course)
    terrain = course.terrain(robot.surface)
    if not terrain.is_level:
        raise ValueError(
            f"robot {robot.name!r} has leg modules and {where}; course {course.name!r} has "
            f"{terrain.n_segments} segments (obstacles, roughness or patches); allowed: 'flat', "
            "'random' or a Course without obstacles, roughness or patches"
        )


def _pair(name: str, value: object) -> tuple[float, float]:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}")
    return check.real_number(f"{name}[0]", value[0]), check.real_number(f"{name}[1]", value[1])


def randomized_robot(robot: Robot, rng: np.random.Generator) -> Robot:
    """A domain-randomised robot (``randomize=True``), drawn from ``rng``.

    On top of the fabrication spread: payload, mass times U(1.0, 1.2); actuator gain of
    every mode times U(0.9, 1.1); surface CoR times U(0.9, 1.1) (capped at 1) and
    friction times U(0.8, 1.25) (:func:`randomized_course`).

    A leg-module robot's payload sits at its CoM (an explicit pitch inertia is kept) and
    the gain factor is common to every mode of every module.
    """
    gain = rng.uniform(0.9, 1.1)
    mass_kg = robot.mass_kg * rng.uniform(1.0, 1.2)

    def scaled(modes):
        return tuple(replace(m, gain_npv=m.gain_npv * gain) for m in modes)

    if is_sagittal(robot):
        modules = tuple(replace(mod, modes=scaled(mod.modes)) for mod in robot.modules)
        return robot.replace(modules=modules, mass_kg=mass_kg)
    return robot.replace(modes=scaled(robot.modes), mass_kg=mass_kg)


def randomized_course(course: Course, robot: Robot, rng: np.random.Generator) -> Course:
    """Surface properties of ``course`` perturbed as documented in :func:`randomized_robot`."""
    cor_f = rng.uniform(0.9, 1.1)
    mu_f = rng.uniform(0.8, 1.25)

    def perturb(surface):
        return replace(
            surface,
            cor=min(1.0, surface.cor * cor_f),
            friction=surface.friction * mu_f,
            impact_friction=None,
        )

    base = course.base_surface or robot.surface
    patches = tuple(replace(p, surface=perturb(p.surface)) for p in course.patches)
    return replace(course, base_surface=perturb(base), patches=patches)


def task_course(config: TaskConfig) -> Course | None:
    """The fixed course of a resolved config (``None``: drawn per episode); v1's named
    courses are made of the robot's own calibrated surface."""
    course = get_course(config.course)
    if config.version == "v1" and isinstance(config.course, str) and course is not None:
        course = replace(course, base_surface=None)
    return course


def terrain_capacity(
    config: TaskConfig, fixed_course: Course | None
) -> tuple[Course, Terrain, int, int]:
    """(probe course, its terrain, max segments, max surfaces) a simulator needs for every
    course of the resolved ``config`` (the probe is drawn from seed 0)."""
    probe_rng = np.random.default_rng(0)
    robot = get_robot(config.robot)
    if config.version == "v1":
        probe = fixed_course or draw_course(probe_rng, config.random_course_spec)
    else:
        probe = fixed_course or random_course(probe_rng, config.random_course_spec)
    probe_terrain = probe.terrain(robot.surface, probe_rng)
    max_segments = probe_terrain.n_segments * 2 + 16
    if fixed_course is None and config.version == "v1":
        max_segments = max(max_segments, config.random_course_spec.max_segments() + 16)
    elif fixed_course is None:
        spec = config.random_course_spec or RandomCourseSpec()
        end = spec.goal_m[1] + 0.05
        max_segments = max(max_segments, int(end / 0.8e-3) + 64)
    return probe, probe_terrain, max_segments, (6 if config.version == "v1" else 4)
