"""The Gymnasium environments ``MilliGait-v0`` and ``MilliGait-v1``, their courses, task
rows and suites."""

from milligym.envs.course import (
    CARPET,
    COURSE_NAMES,
    METAL,
    RUBBER,
    SURFACES,
    WOOD,
    Course,
    Obstacle,
    Patch,
    RandomCourseSpec,
    RoughStretch,
    get_course,
    random_course,
)
from milligym.envs.course_spec import CourseSpec, draw_course
from milligym.envs.milli_gait import MilliGaitEnv
from milligym.envs.milli_gait_v1 import MilliGaitV1Env
from milligym.envs.robot_tasks import (
    LEG_MODULE_ROBOTS,
    ROBOT_TASKS,
    V1_ROBOTS,
    RobotTask,
    robot_task,
)
from milligym.envs.suites import STANDARD_SUITE, SuiteEntry, get_suite, standard_suite
from milligym.envs.task import GaitTask, LaneSnapshot, TaskConfig
from milligym.envs.vector import MilliGaitVectorEnv

__all__ = [
    "CARPET",
    "COURSE_NAMES",
    "METAL",
    "LEG_MODULE_ROBOTS",
    "ROBOT_TASKS",
    "RUBBER",
    "STANDARD_SUITE",
    "SURFACES",
    "V1_ROBOTS",
    "WOOD",
    "Course",
    "CourseSpec",
    "GaitTask",
    "LaneSnapshot",
    "MilliGaitEnv",
    "MilliGaitV1Env",
    "MilliGaitVectorEnv",
    "Obstacle",
    "Patch",
    "RandomCourseSpec",
    "RobotTask",
    "RoughStretch",
    "SuiteEntry",
    "TaskConfig",
    "draw_course",
    "get_course",
    "get_suite",
    "random_course",
    "robot_task",
    "standard_suite",
]
