"""The Gymnasium environment ``MilliGait-v0`` and its course description."""

from milligym.envs.course import (
    COURSE_NAMES,
    METAL,
    WOOD,
    Course,
    Obstacle,
    Patch,
    RandomCourseSpec,
    get_course,
    random_course,
)
from milligym.envs.milli_gait import MilliGaitEnv
from milligym.envs.task import GaitTask, TaskConfig
from milligym.envs.vector import MilliGaitVectorEnv

__all__ = [
    "COURSE_NAMES",
    "METAL",
    "WOOD",
    "Course",
    "GaitTask",
    "MilliGaitEnv",
    "MilliGaitVectorEnv",
    "Obstacle",
    "Patch",
    "RandomCourseSpec",
    "TaskConfig",
    "get_course",
    "random_course",
]
