"""``MilliGait-v1``: reach a goal within a time budget at little charging energy."""

from __future__ import annotations

from milligym.envs.course import Course
from milligym.envs.course_spec import CourseSpec
from milligym.envs.milli_gait import MilliGaitEnv
from milligym.physics.robot import Robot


class MilliGaitV1Env(MilliGaitEnv):
    """
    ## Description
    (v1) docstring placeholder.
    """

    def __init__(
        self,
        robot: str | Robot = "biped",
        course: str | Course | None = None,
        *,
        control_period_s: float | None = None,
        energy_weight: float | None = None,
        progress_weight: float = 1.0,
        action_mode: str = "normalized",
        frequency_range_hz: tuple[float, float] = (1.0, 400.0),
        voltage_range_v: tuple[float, float] = (0.0, 200.0),
        obs_mode: str | None = None,
        history_length: int = 4,
        sensor_noise: float | None = None,
        fabrication_spread: float = 0.05,
        randomize: bool = False,
        random_course_spec: CourseSpec | None = None,
        on_simulation_error: str = "raise",
        render_mode: str | None = None,
        version: str = "v1",
        distance_m: float | None = None,
        budget_s: float | None = None,
        budget_speed_mps: tuple[float, float] | None = None,
    ) -> None:
        if version != "v1":
            raise ValueError(f"MilliGaitV1Env is version 'v1'; got version={version!r}")
        super().__init__(
            robot,
            course,
            control_period_s=control_period_s,
            energy_weight=energy_weight,
            progress_weight=progress_weight,
            action_mode=action_mode,
            frequency_range_hz=frequency_range_hz,
            voltage_range_v=voltage_range_v,
            obs_mode=obs_mode,
            history_length=history_length,
            sensor_noise=sensor_noise,
            fabrication_spread=fabrication_spread,
            randomize=randomize,
            random_course_spec=random_course_spec,
            on_simulation_error=on_simulation_error,
            render_mode=render_mode,
            version="v1",
            distance_m=distance_m,
            budget_s=budget_s,
            budget_speed_mps=budget_speed_mps,
        )


__all__ = ["MilliGaitV1Env"]
