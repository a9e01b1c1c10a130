"""The gait-switching task on N lanes: one implementation behind every env flavour.

:class:`GaitTask` owns a :class:`~milligym.physics.BatchSimulator`, the per-lane courses,
episode bookkeeping, the observation and the reward. The single env is this task with
one lane, the native vector env and the SB3 adapter use N lanes; all step every lane in
one call of the batched kernel, so a lane gives the same numbers in every flavour.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from milligym import _checks as check
from milligym.envs.actions import ACTION_MODES, ActionMap
from milligym.envs.course import Course, RandomCourseSpec, get_course, random_course
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator
from milligym.physics.metrics import cost_of_transport
from milligym.physics.presets import get_robot
from milligym.physics.robot import Robot
from milligym.physics.tables import internal_dim
from milligym.registration import EPISODE_STEPS

ERROR_MODES = ("raise", "truncate")
OBS_MODES = ("blind", "privileged")
DEFAULT_HORIZON_STEPS = EPISODE_STEPS["MilliGait-v0"]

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
    """Everything that defines the task (see the env docstring for meanings and units)."""

    robot: str | Robot = "biped"
    course: str | Course = "obstacles"
    control_period_s: float = 0.5
    energy_weight: float = 0.5
    progress_weight: float = 1.0
    action_mode: str = "normalized"
    frequency_range_hz: tuple[float, float] = (1.0, 400.0)
    voltage_range_v: tuple[float, float] = (0.0, 200.0)
    obs_mode: str = "blind"
    history_length: int = 4
    sensor_noise: float = 0.0
    fabrication_spread: float = 0.05
    randomize: bool = False
    random_course_spec: RandomCourseSpec | None = None
    on_simulation_error: str = "raise"

    def resolved(self) -> TaskConfig:
        robot = get_robot(self.robot)
        if self.course != "random":
            get_course(self.course)
        check.in_range("control_period_s", self.control_period_s, 1e-3, 10.0, "s")
        check.non_negative("energy_weight", self.energy_weight)
        check.real_number("progress_weight", self.progress_weight)
        check.choice("action_mode", self.action_mode, ACTION_MODES)
        check.choice("obs_mode", self.obs_mode, OBS_MODES)
        check.choice("on_simulation_error", self.on_simulation_error, ERROR_MODES)
        f_lo, f_hi = _pair("frequency_range_hz", self.frequency_range_hz)
        if not (0.0 < f_lo < f_hi <= 1e5):
            raise ValueError(
                f"frequency_range_hz must satisfy 0 < low < high <= 1e5 Hz, "
                f"got {self.frequency_range_hz!r}"
            )
        v_lo, v_hi = _pair("voltage_range_v", self.voltage_range_v)
        if not (0.0 <= v_lo < v_hi):
            raise ValueError(
                f"voltage_range_v must satisfy 0 <= low < high, got {self.voltage_range_v!r}"
            )
        if v_hi > robot.max_voltage_v:
            raise ValueError(
                f"voltage_range_v high end {v_hi:g} V exceeds robot "
                f"{robot.name!r}'s limit of {robot.max_voltage_v:g} V"
            )
        check.integer("history_length", self.history_length, 0, 64)
        check.in_range("sensor_noise", self.sensor_noise, 0.0, 10.0)
        check.in_range("fabrication_spread", self.fabrication_spread, 0.0, 0.3)
        if not isinstance(self.randomize, bool):
            raise TypeError(f"randomize must be a bool, got {self.randomize!r}")
        return replace(
            self, robot=robot, frequency_range_hz=(f_lo, f_hi), voltage_range_v=(v_lo, v_hi)
        )

    @property
    def obs_names(self) -> tuple[str, ...]:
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
        if self.obs_mode == "privileged":
            names += [name for name, _, _ in PRIVILEGED_FEATURES]
        return tuple(names)


def _pair(name: str, value: object) -> tuple[float, float]:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}")
    return check.real_number(f"{name}[0]", value[0]), check.real_number(f"{name}[1]", value[1])


def randomized_robot(robot: Robot, rng: np.random.Generator) -> Robot:
    """A domain-randomised robot (``randomize=True``), drawn from ``rng``.

    On top of the fabrication spread: payload, mass times U(1.0, 1.2); actuator gain of
    every mode times U(0.9, 1.1); surface CoR times U(0.9, 1.1) (capped at 1) and
    friction times U(0.8, 1.25) (:func:`randomized_course`).
    """
    spread = robot
    gain = rng.uniform(0.9, 1.1)
    modes = tuple(replace(m, gain_npv=m.gain_npv * gain) for m in spread.modes)
    return spread.replace(modes=modes, mass_kg=robot.mass_kg * rng.uniform(1.0, 1.2))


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


class GaitTask:
    """N lanes of the gait-switching task (see module docstring)."""

    def __init__(self, n_lanes: int, config: TaskConfig, parallel: bool = True) -> None:
        self.config = config.resolved()
        self.n_lanes = check.integer("num_envs", n_lanes, 1, 1_000_000)
        cfg = self.config
        self.actions = ActionMap.of(cfg)
        self.robot: Robot = cfg.robot
        self.fixed_course = get_course(cfg.course)
        probe_rng = np.random.default_rng(0)
        probe = self.fixed_course or random_course(probe_rng, cfg.random_course_spec)
        probe_terrain = probe.terrain(self.robot.surface, probe_rng)
        max_segments = probe_terrain.n_segments * 2 + 16
        if self.fixed_course is None:
            spec = cfg.random_course_spec or RandomCourseSpec()
            end = spec.goal_m[1] + 0.05
            max_segments = max(max_segments, int(end / 0.8e-3) + 64)
        self.sim = BatchSimulator(
            [self.robot] * self.n_lanes,
            [probe_terrain] * self.n_lanes,
            parallel=parallel,
            max_surfaces=4,
            max_segments=max_segments,
            max_dim=internal_dim(self.robot),
        )
        n, h = self.n_lanes, cfg.history_length
        self.courses: list[Course] = [probe] * n
        self.lane_robots: list[Robot] = [self.robot] * n
        self.history = np.zeros((n, h))
        self.prev_action = np.zeros((n, 2))
        self.steps = np.zeros(n, dtype=np.int64)
        self.start_y = np.zeros(n)
        self.goal_y = np.zeros(n)
        self.energy_total = np.zeros(n)
        self.last_obs = np.zeros((n, len(cfg.obs_names)), dtype=np.float32)
        self._period = np.full(n, cfg.control_period_s)
        self.error_count = 0
        self.obs_low, self.obs_high = self._obs_bounds()

    # ------------------------------------------------------------------ spaces
    def _obs_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.config
        dist = 1000.0 * cfg.control_period_s  # at most 1 m/s of progress (mm)
        low = [-dist, -1000.0] + [-dist] * cfg.history_length
        high = [dist, 1000.0] + [dist] * cfg.history_length
        e_max = 1e3 * self.robot.switch_energy_j(
            -self.robot.max_voltage_v, self.robot.max_voltage_v
        )
        e_max *= 2.0 * cfg.frequency_range_hz[1] * cfg.control_period_s + 2.0
        low += [0.0, 0.0, 0.0, -1.0, -1.0, 0.0]
        high += [100.0, 1.0, e_max, 1.0, 1.0, 1e5]
        if cfg.obs_mode == "privileged":
            low += [0.0, -50.0, 0.0, 0.0, -1000.0]
            high += [200.0, 50.0, 1.0, 5.0, 1000.0]
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.actions.bounds()

    # ------------------------------------------------------------------ actions
    def to_physical(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised actions in [-1, 1]^2 -> (frequency Hz, voltage V); see
        :class:`~milligym.envs.actions.ActionMap`."""
        return self.actions.to_physical(action)

    def to_normalized(self, frequency_hz, voltage_v) -> np.ndarray:
        """Inverse of :meth:`to_physical`."""
        return self.actions.to_normalized(frequency_hz, voltage_v)

    def check_actions(self, actions: object) -> tuple[np.ndarray, np.ndarray]:
        """(clipped physical-unit-free actions (N, 2), clipped mask); raises on bad input."""
        arr = (
            np.asarray(actions, dtype=float)
            if not isinstance(actions, np.ndarray)
            else (actions.astype(float, copy=False))
        )
        if arr.shape != (self.n_lanes, 2):
            expected = "(2,)" if self.n_lanes == 1 else f"({self.n_lanes}, 2)"
            raise ValueError(
                f"action must have shape {expected} (frequency, voltage), got "
                f"shape {np.shape(actions)}"
            )
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"action must be finite (no NaN or inf), got {arr.tolist()}")
        low, high = self.action_bounds()
        clipped = np.clip(arr, low, high)
        return clipped, np.any(clipped != arr, axis=1)

    # ------------------------------------------------------------------ episodes
    def reset_lanes(self, lanes: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """Start new episodes on ``lanes``, drawing from one generator per lane."""
        cfg = self.config
        for lane, rng in zip(lanes, rngs):
            lane = int(lane)
            course = self.fixed_course or random_course(rng, cfg.random_course_spec)
            robot = self.robot
            if cfg.fabrication_spread > 0.0:
                # a fabrication realisation per episode: stiffness and damping of every
                # mode times 1 + sd N(0, 1) (the paper's 5 % "resolution error")
                robot = robot.with_spread(rng, sd=cfg.fabrication_spread)
            if cfg.randomize:
                robot = randomized_robot(robot, rng)
                course = randomized_course(course, self.robot, rng)
            terrain = course.terrain(robot.surface, rng)
            self.sim.set_lane(lane, robot=robot, terrain=terrain)
            self.courses[lane] = course
            self.lane_robots[lane] = robot
        self.sim.reset(lanes)
        idx = np.asarray(lanes, dtype=np.int64)
        self.history[idx] = 0.0
        self.prev_action[idx] = self.to_normalized(
            cfg.frequency_range_hz[0], cfg.voltage_range_v[0]
        )
        self.steps[idx] = 0
        self.energy_total[idx] = 0.0
        self.start_y[idx] = self.sim.com_position_m()[idx, 0]
        self.goal_y[idx] = [self.start_y[i] + self.courses[i].goal_m for i in idx]
        self.last_obs[idx] = self._observe(idx, np.zeros((len(idx), K.NSTAT)), rngs)

    def step(
        self,
        actions: np.ndarray,
        rngs: list[np.random.Generator | None],
        active: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Advance the ``active`` lanes (default all) by one control period.

        Inactive lanes (about to be reset by a vector env) are not advanced, draw no
        random numbers and keep their bookkeeping; their outputs are meaningless.
        """
        cfg = self.config
        clipped, was_clipped = self.check_actions(actions)
        act = np.ones(self.n_lanes, dtype=bool) if active is None else np.asarray(active, bool)
        if cfg.action_mode == "physical":
            freq, volt = clipped[:, 0].copy(), clipped[:, 1].copy()
            normalized = self.to_normalized(freq, volt)
        else:
            freq, volt = self.to_physical(clipped)
            normalized = clipped
        strict = cfg.on_simulation_error == "raise"
        stats = self.sim.advance(
            freq, volt, np.where(act, self._period, 0.0), check_inputs=False, check=strict
        )
        failed = self.sim.status != K.OK
        errors = (
            np.array(
                [self.sim.error_message(k) if failed[k] else "" for k in range(self.n_lanes)],
                dtype=object,
            )
            if failed.any()
            else None
        )
        if failed.any():
            # a lane whose simulation failed: no progress and no energy for this period;
            # the env truncates its episode (on_simulation_error="truncate")
            stats[failed] = 0.0
            stats[failed, K.S_DURATION] = cfg.control_period_s
            self.error_count += int(failed.sum())
        progress = np.where(act, stats[:, K.S_PROGRESS], 0.0)
        energy = np.where(act, stats[:, K.S_ENERGY], 0.0)
        self.steps += act
        self.energy_total += energy
        lanes = np.flatnonzero(act)
        if cfg.history_length:
            self.history[lanes, 1:] = self.history[lanes, :-1]
            self.history[lanes, 0] = self.last_obs[lanes, 0]
        self.prev_action[lanes] = normalized[lanes]
        obs = self.last_obs.copy()
        obs[lanes] = self._observe(lanes, stats[lanes], [rngs[k] for k in lanes])
        self.last_obs[:] = obs
        reward_progress = cfg.progress_weight * progress * 1e3
        reward_energy = -cfg.energy_weight * energy * 1e3
        y = self.sim.com_position_m()[:, 0]
        terminated = (y >= self.goal_y) & act
        masses = np.array([r.mass_kg for r in self.lane_robots])
        gravity = np.array([r.gravity_mps2 for r in self.lane_robots])
        codes = gaits.classify(stats)
        return {
            "obs": obs,
            "reward": reward_progress + reward_energy,
            "terminated": terminated,
            "reward_progress": reward_progress,
            "reward_energy": reward_energy,
            "progress_m": progress,
            "energy_j": energy,
            "cost_of_transport": cost_of_transport(
                masses, gravity, progress / self._period, energy / self._period
            ),
            "gait": np.array([gaits.GAITS[c] for c in codes], dtype=object),
            "frequency_hz": freq,
            "voltage_v": volt,
            "action_clipped": was_clipped,
            "distance_m": y - self.start_y,
            "face_hits": stats[:, K.S_FACE_HITS].astype(np.int64),
            "episode_energy_j": self.energy_total.copy(),
            "is_success": terminated.copy(),
            "simulation_failed": failed.copy(),
            "simulation_error": errors if errors is not None else np.full(self.n_lanes, "", object),
        }

    def episode_end(
        self,
        out: dict[str, np.ndarray],
        max_episode_steps: int | None,
        active: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(terminated, truncated) per lane after :meth:`step` returned ``out``.

        Terminated: the goal was reached. Truncated (only if not terminated): the time
        limit of ``max_episode_steps`` periods (``None``: no limit) was reached, or the
        lane's simulation failed (``on_simulation_error="truncate"``). Lanes outside
        ``active`` (not stepped) end neither way.
        """
        terminated = out["terminated"].copy()
        truncated = out["simulation_failed"].copy()
        if max_episode_steps is not None:
            truncated |= self.steps >= max_episode_steps
        truncated &= ~terminated
        if active is not None:
            truncated &= np.asarray(active, dtype=bool)
        return terminated, truncated

    def _observe(
        self, lanes: np.ndarray, stats: np.ndarray, rngs: list[np.random.Generator]
    ) -> np.ndarray:
        cfg = self.config
        lanes = np.asarray(lanes, dtype=np.int64)
        if lanes.size == 0:
            return np.zeros((0, len(cfg.obs_names)), dtype=np.float32)
        period = cfg.control_period_s
        progress_mm = stats[:, K.S_PROGRESS] * 1e3
        dur = np.where(stats[:, K.S_DURATION] > 0, stats[:, K.S_DURATION], period)
        max_height = np.where(stats[:, K.S_DURATION] > 0, stats[:, K.S_COM_MAX] * 1e3, 0.0)
        duty = np.where(stats[:, K.S_DURATION] > 0, 1.0 - stats[:, K.S_AIRBORNE] / dur, 1.0)
        cols = [progress_mm, progress_mm / period]
        cols += [self.history[lanes, k] for k in range(cfg.history_length)]
        cols += [
            np.maximum(max_height, 0.0),
            duty,
            stats[:, K.S_ENERGY] * 1e3,
            self.prev_action[lanes, 0],
            self.prev_action[lanes, 1],
            self.steps[lanes] * period,
        ]
        obs = np.stack(cols, axis=1)
        if cfg.sensor_noise > 0.0:
            # additive Gaussian noise on the sensed motion and energy features, sd =
            # sensor_noise x (1 mm, 2 mm/s, 1 mm per lag, 0.05 mm, 0.02, 0.05 mJ)
            n_sensed = 2 + cfg.history_length + 3
            scale = np.array([1.0, 2.0] + [1.0] * cfg.history_length + [0.05, 0.02, 0.05])
            noise = np.stack([rng.standard_normal(n_sensed) for rng in rngs]) * scale
            obs[:, :n_sensed] += cfg.sensor_noise * noise
            obs[:, 2 + cfg.history_length + 1] = np.clip(obs[:, 2 + cfg.history_length + 1], 0, 1)
        if cfg.obs_mode == "privileged":
            obs = np.concatenate([obs, self._privileged(lanes)], axis=1).reshape(len(lanes), -1)
        return np.clip(obs, self.obs_low, self.obs_high).astype(np.float32)

    def _privileged(self, lanes: np.ndarray) -> np.ndarray:
        rows = []
        com_y = self.sim.com_position_m()[:, 0]
        for lane in lanes:
            foot_y, _ = self.sim.foot_position_m(lane)
            rel = foot_y - self.start_y[lane]
            obstacle = self.courses[lane].next_obstacle(rel)
            dist = 200.0 if obstacle is None else min(200.0, (obstacle.position_m - rel) * 1e3)
            height = 0.0 if obstacle is None else obstacle.height_m * 1e3
            surface = self.sim.surface_under_foot(lane)
            mu = min(surface.friction, 5.0)
            rows.append([dist, height, surface.cor, mu, (self.goal_y[lane] - com_y[lane]) * 1e3])
        return np.array(rows)
