"""``MilliGait-v1``: reach a goal within a time budget at little charging energy."""

from __future__ import annotations

from milligym.envs.course import Course
from milligym.envs.course_spec import CourseSpec
from milligym.envs.milli_gait import MilliGaitEnv
from milligym.physics.robot import Robot


class MilliGaitV1Env(MilliGaitEnv):
    """
    ## Description
    A milli-robot (``robot=`` ``"biped"``, ``"quadruped"`` or ``"hexapod"``, or a leg-module
    robot below, each with its own task row in :mod:`milligym.envs.robot_tasks`) must cover a
    distance D within a time budget T, both drawn per episode and observed, spending as little
    PZT charging energy as it can. The drive (frequency, voltage of the square wave) is chosen
    every control period. The gaits trade speed against energy, and the ground decides which
    trade is best: a low-voltage run is the cheapest way over smooth ground and a high-voltage
    run the fastest; barriers of varied height stop the cheap run and need a hop whose voltage
    grows with the height (or a costly bouncing run); rough stretches slow running and raise its
    energy per metre while hopping hardly changes; patches of metal, carpet or rubber shift the
    balance again. The course is drawn from the reset seed (:class:`~milligym.envs.CourseSpec`)
    on the robot's own calibrated ground. Loose budgets reward the cheap gaits, tight ones the
    fast, most need a mix planned against what lies ahead - which the robot does not see.

    The leg-module robots (``"biped_modules"``, ``"quadruped_modules"``,
    ``"hexapod_modules"``: the sagittal model with pitch, one realisation per module and
    tumbling) run the same mission on **level courses only** (``course="flat"``,
    ``"random"`` with their rows' featureless :class:`~milligym.envs.CourseSpec`, or a
    :class:`~milligym.envs.Course` without obstacles, roughness or patches; anything else
    raises ``ValueError``): the sagittal kernel has no barriers yet. There, driving too
    hard tumbles the robot and fails the mission; for ``biped_modules`` hopping is the
    cheaper gait per metre and running the faster, so its missions are switching
    decisions; for the other two a low-voltage run is the cheapest drive at every speed.

    ## Action Space
    As v0: ``Box(-1, 1, (2,), float32)`` (``action_mode="normalized"``):

    | Num | Action    | Min | Max | Type (Unit)                                         |
    |-----|-----------|-----|-----|-----------------------------------------------------|
    | 0   | frequency | -1  | 1   | log scale: f = f_lo (f_hi/f_lo)^((a+1)/2) (Hz)      |
    | 1   | voltage   | -1  | 1   | linear: V = V_lo + (a+1)/2 (V_hi - V_lo) (V)        |

    Defaults ``frequency_range_hz=(1, 400)``, ``voltage_range_v=(0, 200)``;
    ``action_mode="physical"`` takes (Hz, V) directly. Out-of-range actions are clipped
    (``info["action_clipped"]``); NaN, inf or a wrong shape raise ``ValueError``.

    ## Observation Space
    ``Box(float32)``; its rows depend on ``obs_mode`` (names: ``env.config.obs_names``;
    meanings, units and noise: :mod:`milligym.envs.sensing`). Every mode starts with the
    mission and the robot's own bookkeeping:

    | Num | Observation                                     | Type (Unit) |
    |-----|-------------------------------------------------|-------------|
    | 0   | goal distance D                                 | float (mm)  |
    | 1   | time budget T                                   | float (s)   |
    | 2   | elapsed time                                    | float (s)   |
    | 3   | remaining time T - elapsed                      | float (s)   |
    | 4   | charging energy used in the last period         | float (mJ)  |
    | 5   | charging energy used since the start            | float (mJ)  |
    | 6   | previous frequency action (normalised)          | float (-)   |
    | 7   | previous voltage action (normalised)            | float (-)   |

    ``obs_mode="tracked"`` (default; an external camera, as in the paper's experiments)
    appends, with ``H = history_length`` (default 4):

    | Num      | Observation                                                | Type (Unit) |
    |----------|------------------------------------------------------------|-------------|
    | 8        | camera CoM position from the start, **one period old**     | float (mm)  |
    | 9        | D minus the camera position                                | float (mm)  |
    | 10       | camera displacement between the last two readings          | float (mm)  |
    | 11..10+H | the H displacements before (most recent first)             | float (mm)  |

    The camera reading carries Gaussian noise of sd 0.3 mm x ``sensor_noise``.
    ``obs_mode="onboard"`` (no position: only what the robot senses itself) appends PZT
    self-sensing of the last period, each with Gaussian noise x ``sensor_noise``:

    | Num | Observation                                                   | Type (Unit)  |
    |-----|---------------------------------------------------------------|--------------|
    | 8   | foot impact transients per second (sd 5 /s)                   | float (1/s)  |
    | 9   | fraction of the period with the leg unloaded (sd 0.03)        | float (-)    |
    | 10  | share of square-wave switches with the leg at rest (sd 0.05)  | float (-)    |
    | 11  | share of forcing cycles with an impact (sd 0.05)              | float (-)    |
    | 12  | share of impacts with a backward impulse, a face (sd 0.05)    | float (-)    |

    ``obs_mode="privileged"`` (for oracles) appends to the tracked rows the exact
    position and progress, the next barrier (distance from the foot, height), the rough
    stretch under the foot and the next one (roughness, lengths), the surface under the
    foot (CoR, friction) and the realised robot (mass, mode-1 gain, stiffness and
    damping over nominal); ``info["privileged_state"]`` then carries the lane's
    simulator state, robot, terrain and course (:class:`~milligym.envs.task.LaneSnapshot`)
    for planning oracles. ``hide_privileged`` (a tuple of ``"position"``, ``"course"``,
    ``"robot"``: :data:`~milligym.envs.sensing.PRIVILEGED_GROUPS`) zeroes those groups of
    privileged features, for ablations of what a privileged policy needs to know.

    ## Rewards
    ``reward = reward_progress + reward_energy + reward_mission``:
    ``reward_progress = progress_weight x`` CoM progress (mm) **up to the goal line**,
    ``reward_energy = -energy_weight x`` charging energy (mJ), and ``reward_mission``,
    zero except when the mission fails (budget spent, or a tumble): then minus all the
    progress reward the episode collected. An episode that arrives returns
    ``D - energy_weight x E``; one that fails returns ``-energy_weight x E``: the mission
    is worth D on arrival and nothing otherwise, and the progress reward is
    potential-based shaping of that value (``docs/environment.md`` has the reasoning and
    the trade-off it creates). ``energy_weight`` defaults to the robot row's: 0.5 over
    the fastest drive's mJ per mm. ``info`` holds the three parts and ``progress_m``,
    ``energy_j``, ``cost_of_transport``, ``gait``, ``frequency_hz``, ``voltage_v``,
    ``action_clipped``, ``distance_m``, ``mission_distance_m``, ``budget_s``,
    ``remaining_s``, ``face_hits``, ``episode_energy_j``, ``is_success``,
    ``deadline_missed`` and ``tumbled``.

    ## Starting State
    At rest on the start line, as v0. Each episode draws, from the reset seed: the
    course (``random_course_spec``, default the robot row's), a fabrication realisation
    of the robot (``fabrication_spread=0.05``), with ``randomize=True`` also payload,
    actuator gain and surface variations (as v0), and the mission: D is the course's
    goal (or ``distance_m``), T = D / u with the required mean speed u drawn uniformly
    from ``budget_speed_mps`` (default the robot row's), rounded up to whole control
    periods (or ``budget_s``).

    ## Episode End
    Terminated when the CoM crosses the goal line (success), when the budget is spent
    without arriving, or when the robot tumbles (``BatchSimulator.tumbled()``: the
    leg-module robots' pitch passed its tipping angle; the symmetric lumped robots cannot
    tumble). Truncated only by a
    simulation failure with ``on_simulation_error="truncate"`` or by the registered
    safety-net limit (longer than any budget).

    ## Arguments
    ``gymnasium.make("MilliGait-v1", robot="biped", course=None, obs_mode="tracked",
    sensor_noise=1.0, randomize=False, ...)``: every v0 keyword (with the robot row's
    defaults for ``control_period_s`` and ``energy_weight``) plus ``distance_m``,
    ``budget_s`` (fix the mission) and ``budget_speed_mps`` (its distribution).
    ``course``: ``None``/``"random"`` draws a course per episode; ``flat``,
    ``obstacles``, ``rough``, ``mixed`` are v0's layouts on the robot's own ground; a
    :class:`~milligym.envs.Course` replaces the drawn course (its ``goal_m`` is D unless
    ``distance_m`` is given; the budget is still drawn unless ``budget_s`` is given).

    ## Version History
    * v1: budgeted missions (D, T observed; failure forfeits the progress), drawn courses
      with barriers of varied height, rough stretches and patches on the robot's own
      ground, camera (tracked) / self-sensing (onboard) / privileged observations, a task
      row per robot.
    * v0: initial release.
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
        hide_privileged: tuple[str, ...] | None = None,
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
            hide_privileged=hide_privileged,
        )


__all__ = ["MilliGaitV1Env"]
