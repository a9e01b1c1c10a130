"""``MilliGait-v0``: switch gaits of a piezoelectric milli-robot on an obstacle course."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from milligym.envs.course import Course, RandomCourseSpec
from milligym.envs.course_spec import CourseSpec
from milligym.envs.task import GaitTask, TaskConfig
from milligym.physics.robot import Robot


class MilliGaitEnv(gym.Env):
    """
    ## Description
    A centimetre-scale elastic robot (Qu, Zhang and Oldham 2018) is driven by a square
    wave on its piezoelectric legs. At low frequency and high voltage it *hops* (about
    1.2 mm high, up to ~13 mm/s); near its leg resonance (~220 Hz) it *runs*
    (~34 mm/s at 60 V) with the feet barely leaving the ground, so barriers a fraction of a
    millimetre high block it. The agent picks the drive (frequency, voltage) every control
    period to reach the goal line of a course before the time limit while spending little
    PZT charging energy. The robot is blind: it senses its own progress, height, contact
    duty (PZT self-sensing) and energy, not the obstacles. Physics: the exact event-driven
    simulator of :mod:`milligym.physics` (two leg modes, Coulomb friction; obstacles act
    through foot impacts on their faces).

    ## Action Space
    ``Box(-1, 1, (2,), float32)`` by default (``action_mode="normalized"``):

    | Num | Action    | Min | Max | Type (Unit)                                         |
    |-----|-----------|-----|-----|-----------------------------------------------------|
    | 0   | frequency | -1  | 1   | log scale: f = f_lo (f_hi/f_lo)^((a+1)/2) (Hz)      |
    | 1   | voltage   | -1  | 1   | linear: V = V_lo + (a+1)/2 (V_hi - V_lo) (V)        |

    Defaults ``frequency_range_hz=(1, 400)``, ``voltage_range_v=(0, 200)``;
    ``action_mode="physical"`` makes the Box ``[f_lo, f_hi] x [V_lo, V_hi]`` in Hz and V.
    :meth:`to_physical` / :meth:`to_normalized` expose the mapping. Out-of-range actions
    are clipped (``info["action_clipped"]``); NaN, inf or a wrong shape raise ``ValueError``.
    The square wave keeps its phase across control periods.

    ## Observation Space
    ``Box(float32)``; with ``history_length=H`` (default 4):

    | Num     | Observation                                            | Type (Unit)      |
    |---------|--------------------------------------------------------|------------------|
    | 0       | forward CoM progress over the last period              | float (mm)       |
    | 1       | mean forward speed over the last period                | float (mm/s)     |
    | 2..H+1  | progress of the H periods before (most recent first)   | float (mm)       |
    | H+2     | max CoM height above the ground in the last period     | float (mm)       |
    | H+3     | contact duty: fraction of the period in stance         | float (-)        |
    | H+4     | PZT charging energy used in the last period            | float (mJ)       |
    | H+5     | previous frequency action (normalised)                 | float (-)        |
    | H+6     | previous voltage action (normalised)                   | float (-)        |
    | H+7     | time since the episode started (the robot's clock)     | float (s)        |

    ``obs_mode="privileged"`` appends what a blind robot cannot know: distance from the
    foot to the next obstacle face (mm, 200 if none), its height (mm), CoR and friction
    under the foot, distance from the CoM to the goal (mm). ``sensor_noise=s`` adds
    Gaussian noise of sd ``s`` x (1 mm, 2 mm/s, 1 mm per lag, 0.05 mm, 0.02, 0.05 mJ) to
    the sensed features.

    ## Rewards
    ``reward = reward_progress + reward_energy`` with
    ``reward_progress = progress_weight x progress (mm)`` (CoM displacement along y in
    the period) and ``reward_energy = -energy_weight x charging energy (mJ)``; defaults
    ``progress_weight=1`` per mm and ``energy_weight=0.5`` per mJ (the gait map's optimal
    run, 216 Hz / 60 V, costs ~0.37 mJ per mm, its optimal hop, 11.7 Hz / 170 V, ~0.43 mJ
    per mm). ``info`` holds both parts and ``progress_m``, ``energy_j``,
    ``cost_of_transport`` (paper eq. 21 over the period), ``gait`` (stand / hop / run /
    irregular), ``frequency_hz``, ``voltage_v``,
    ``action_clipped``, ``distance_m``, ``face_hits`` (impacts on obstacle faces),
    ``episode_energy_j`` and ``is_success``.

    ## Starting State
    At rest on the start line, standing on the zero-voltage stance equilibrium, drive phase
    0. Each episode is a fabrication realisation of the robot drawn from the reset seed
    (``fabrication_spread=0.05``: stiffness and damping of every mode times
    1 + 0.05 N(0, 1), the paper's 5 % "resolution error"; 0 gives the nominal robot).
    ``randomize=True`` adds payload (mass x U(1, 1.2)), actuator gain (x U(0.9, 1.1)) and
    surface CoR (x U(0.9, 1.1)) and friction (x U(0.8, 1.25)).

    ## Episode End
    Terminated when the CoM crosses the goal line. Truncated by the time limit of the
    registration (``max_episode_steps=56``: 28 s at the default 0.5 s period; pass
    ``max_episode_steps`` to ``gymnasium.make`` when changing ``control_period_s``).

    ## Arguments
    ``gymnasium.make("MilliGait-v0", robot="biped", course="obstacles",
    control_period_s=0.5, energy_weight=0.5, progress_weight=1.0,
    action_mode="normalized", frequency_range_hz=(1, 400), voltage_range_v=(0, 200),
    obs_mode="blind", history_length=4, sensor_noise=0.0, fabrication_spread=0.05,
    randomize=False,
    random_course_spec=None, render_mode=None)``. ``robot`` is a preset name or a
    :class:`~milligym.physics.Robot`; ``course`` is ``flat``, ``obstacles``, ``rough``,
    ``mixed``, ``random`` (drawn per episode) or a :class:`~milligym.envs.Course`.

    ``on_simulation_error``: ``"raise"`` (default) raises
    :class:`~milligym.physics.SimulationError` with the state if the simulator cannot
    continue (its event cap against chattering, a contact paradox); ``"truncate"``
    truncates that episode instead (``info["simulation_failed"]``,
    ``info["simulation_error"]``), which long training runs use.

    ## Version History
    * v1: ``MilliGait-v1`` (:class:`~milligym.envs.milli_gait_v1.MilliGaitV1Env`):
      budgeted missions, drawn terrain, camera / self-sensing observations, every robot.
      This class serves both (``version="v1"``); v0's behaviour is unchanged.
    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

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
        random_course_spec: RandomCourseSpec | CourseSpec | None = None,
        on_simulation_error: str = "raise",
        render_mode: str | None = None,
        version: str = "v0",
        distance_m: float | None = None,
        budget_s: float | None = None,
        budget_speed_mps: tuple[float, float] | None = None,
        hide_privileged: tuple[str, ...] | None = None,
    ) -> None:
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or "
                f"None, got {render_mode!r}"
            )
        if render_mode == "human":
            from milligym.envs.render import Renderer

            Renderer.check_display()
        config = TaskConfig(
            robot=robot,
            course=course,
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
            version=version,
            distance_m=distance_m,
            budget_s=budget_s,
            budget_speed_mps=budget_speed_mps,
            hide_privileged=hide_privileged,
        )
        self.task = GaitTask(1, config, parallel=False)
        self.render_mode = render_mode
        low, high = self.task.action_bounds()
        self.action_space = spaces.Box(low, high, dtype=np.float32)
        self.observation_space = spaces.Box(self.task.obs_low, self.task.obs_high, dtype=np.float32)
        self.metadata = {
            **self.metadata,
            "render_fps": _render_fps(self.task.config.control_period_s),
        }
        self._renderer = None
        self._last_info: dict[str, Any] = {}
        cfg = self.task.config
        self._exposes_state = cfg.version == "v1" and cfg.obs_mode == "privileged"

    @property
    def config(self) -> TaskConfig:
        return self.task.config

    def to_physical(self, action: np.ndarray) -> tuple[float, float]:
        """Normalised action -> (frequency Hz, voltage V)."""
        f, v = self.task.to_physical(np.asarray(action, dtype=float))
        return float(f), float(v)

    def to_normalized(self, frequency_hz: float, voltage_v: float) -> np.ndarray:
        """(frequency Hz, voltage V) -> normalised action."""
        return self.task.to_normalized(frequency_hz, voltage_v).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.task.reset_lanes(np.array([0]), [self.np_random])
        self._last_info = {"distance_m": 0.0, "gait": "stand", "is_success": False}
        obs = self.task.last_obs[0].copy()
        info = dict(self._last_info)
        if self._exposes_state:
            info["privileged_state"] = self.task.privileged_states()[0]
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        out = self.task.step(
            np.asarray(action, dtype=float).reshape(1, -1)
            if np.ndim(action) == 1
            else np.asarray(action),
            [self.np_random],
        )
        obs = out["obs"][0].copy()
        info = {
            key: python_scalar(val[0])
            for key, val in out.items()
            if key not in ("obs", "reward", "terminated")
        }
        self._last_info = info
        if self._exposes_state:
            info = {**info, "privileged_state": self.task.privileged_states()[0]}
        if self.render_mode == "human":
            self.render()
        truncated = bool(out["simulation_failed"][0])  # on_simulation_error="truncate"
        return obs, float(out["reward"][0]), bool(out["terminated"][0]), truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode="
                "'rgb_array' or 'human' to gymnasium.make"
            )
            return None
        from milligym.envs.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer()
        frame = self._renderer.draw(self.task, 0, self._last_info)
        if self.render_mode == "human":
            self._renderer.show(frame)
            return None
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def python_scalar(value: Any) -> Any:
    """Python scalars at the Gymnasium boundary."""
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def _render_fps(control_period_s: float) -> int:
    """One frame per control period, played back in real time."""
    return max(1, int(round(1.0 / float(control_period_s))))


__all__ = ["MilliGaitEnv"]
