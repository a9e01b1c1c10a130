"""The gait-switching task on N lanes: one implementation behind every env flavour.

:class:`GaitTask` owns a :class:`~milligym.physics.BatchSimulator`, the per-lane courses,
episode bookkeeping, the observation and the reward. The single env is this task with
one lane, the native vector env and the SB3 adapter use N lanes; all step every lane in
one call of the batched kernel, so a lane gives the same numbers in every flavour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from milligym import _checks as check
from milligym.envs import sensing
from milligym.envs.actions import ActionMap
from milligym.envs.config import (  # noqa: F401  (the task's public names)
    DEFAULT_HORIZON_STEPS,
    ERROR_MODES,
    OBS_MODES,
    PRIVILEGED_FEATURES,
    V0_DEFAULTS,
    V1_DEFAULTS,
    V1_OBS_MODES,
    V1_ONLY,
    VERSIONS,
    TaskConfig,
    randomized_course,
    randomized_robot,
    task_course,
    terrain_capacity,
)
from milligym.envs.course import (
    Course,
    random_course,
)
from milligym.envs.course_spec import draw_course
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator, LaneState
from milligym.physics.metrics import cost_of_transport
from milligym.physics.robot import Robot
from milligym.physics.sagittal import SagittalRobot, is_sagittal
from milligym.physics.tables import internal_dim
from milligym.physics.terrain import Terrain


@dataclass(frozen=True, eq=False)
class LaneSnapshot:
    """Everything a planning oracle may know about one v1 lane (``obs_mode="privileged"``:
    ``info["privileged_state"]``): the simulator state, the realised robot, the terrain
    and course, and the mission bookkeeping (SI units; positions are absolute y;
    ``steps == 0`` marks the start of an episode)."""

    state: LaneState
    com_y_m: float
    robot: Robot
    terrain: Terrain
    course: Course
    start_y_m: float
    goal_y_m: float
    steps: int
    budget_steps: int
    control_period_s: float
    energy_j: float

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LaneSnapshot):
            return NotImplemented
        same_state = np.array_equal(self.state.x, other.state.x) and np.array_equal(
            self.state.ix, other.state.ix
        )
        rest = ("com_y_m", "robot", "terrain", "course", "start_y_m", "goal_y_m", "steps")
        rest += ("budget_steps", "control_period_s", "energy_j")
        return same_state and all(getattr(self, k) == getattr(other, k) for k in rest)

    __hash__ = None


def first_mode_ratios(
    robot: Robot | SagittalRobot, nominal: Robot | SagittalRobot
) -> tuple[float, float, float]:
    """(gain, stiffness, damping) of the realised robot's first leg mode over the
    nominal's: the privileged observation's strength of the robot. A leg-module robot's
    modules are realised independently; their ratios are averaged (plain floats: this
    runs per lane and step)."""
    legs = list(zip(robot.modules, nominal.modules)) if is_sagittal(robot) else [(robot, nominal)]
    names = ("gain_npv", "stiffness_npm", "damping_nspm")
    return tuple(
        sum(getattr(leg.modes[0], n) / getattr(ref.modes[0], n) for leg, ref in legs) / len(legs)
        for n in names
    )


class GaitTask:
    """N lanes of the gait-switching task (see module docstring)."""

    def __init__(self, n_lanes: int, config: TaskConfig, parallel: bool = True) -> None:
        self.config = config.resolved()
        self.n_lanes = check.integer("num_envs", n_lanes, 1, 1_000_000)
        cfg = self.config
        self.v1 = cfg.version == "v1"
        self.actions = ActionMap.of(cfg)
        self.robot: Robot = cfg.robot
        self.fixed_course = task_course(cfg)
        probe, probe_terrain, max_segments, self.max_surfaces = terrain_capacity(
            cfg, self.fixed_course
        )
        self.max_segments = max_segments
        self.sim = BatchSimulator(
            [self.robot] * self.n_lanes,
            [probe_terrain] * self.n_lanes,
            parallel=parallel,
            max_surfaces=self.max_surfaces,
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
        # v1 mission bookkeeping: budget, the camera's last reading, episode counters
        self.budget_steps = np.zeros(n, dtype=np.int64)
        self.prev_y = np.zeros(n)
        self.camera_mm = np.zeros(n)
        self._last_moved = np.zeros(n)
        self._period = np.full(n, cfg.control_period_s)
        self.error_count = 0
        if self.v1:
            self.features = self._feature_table()
            self.last_obs = np.zeros((n, len(self.features)), dtype=np.float32)
            self.obs_low = np.array([f.low for f in self.features], dtype=np.float32)
            self.obs_high = np.array([f.high for f in self.features], dtype=np.float32)
            self._noise_sd = cfg.sensor_noise * np.array([f.noise_sd for f in self.features])
            self._col = {f.name: k for k, f in enumerate(self.features)}
            #: privileged features zeroed by ``hide_privileged`` (ablations)
            self._hidden = sensing.hidden_features(cfg.hide_privileged)
        else:
            self.last_obs = np.zeros((n, len(cfg.obs_names)), dtype=np.float32)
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

    def _max_energy_mj(self) -> float:
        """Largest charging energy of one period (mJ): every switch at full swing."""
        cfg = self.config
        e_max = 1e3 * self.robot.switch_energy_j(
            -self.robot.max_voltage_v, self.robot.max_voltage_v
        )
        return e_max * (2.0 * cfg.frequency_range_hz[1] * cfg.control_period_s + 2.0)

    def _feature_table(self) -> tuple[sensing.Feature, ...]:
        cfg = self.config
        if cfg.distance_m is not None:
            distance = cfg.distance_m
        elif self.fixed_course is not None:
            distance = self.fixed_course.goal_m
        else:
            distance = cfg.random_course_spec.goal_m[1]
        if cfg.budget_s is not None:
            budget = cfg.budget_s
        else:
            budget = distance / cfg.budget_speed_mps[0]
        budget = 2.0 * (math.ceil(budget / cfg.control_period_s) + 1) * cfg.control_period_s
        return sensing.feature_table(
            cfg.obs_mode,
            cfg.history_length,
            2.0 * distance * 1e3,
            budget,
            self._max_energy_mj(),
            1000.0 * cfg.control_period_s,  # at most 1 m/s of progress (mm per period)
        )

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
        if self.v1:
            self._reset_v1(lanes, rngs)
            return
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
        if self.v1:
            return self._step_v1(actions, rngs, active)
        cfg = self.config
        act, freq, volt, normalized, was_clipped, stats, failed = self._drive(actions, active)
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

    # ------------------------------------------------------------------ v1
    def _reset_v1(self, lanes: np.ndarray, rngs: list[np.random.Generator]) -> None:
        cfg = self.config
        period = cfg.control_period_s
        distances = {}
        for lane, rng in zip(lanes, rngs):
            lane = int(lane)
            course = self.fixed_course or draw_course(rng, cfg.random_course_spec)
            robot = self.robot
            if cfg.fabrication_spread > 0.0:
                robot = robot.with_spread(rng, sd=cfg.fabrication_spread)
            if cfg.randomize:
                robot = randomized_robot(robot, rng)
                course = randomized_course(course, self.robot, rng)
            terrain = course.terrain(robot.surface, rng)
            distance = course.goal_m if cfg.distance_m is None else cfg.distance_m
            if cfg.budget_s is None:
                # the mission's required mean speed D / T, drawn from the robot's range
                speed = rng.uniform(*cfg.budget_speed_mps)
                budget = distance / speed
            else:
                budget = cfg.budget_s
            self.budget_steps[lane] = max(1, math.ceil(budget / period - 1e-9))
            self.sim.set_lane(lane, robot=robot, terrain=terrain)
            self.courses[lane] = course
            self.lane_robots[lane] = robot
            distances[lane] = distance
        self.sim.reset(lanes)
        idx = np.asarray(lanes, dtype=np.int64)
        self.history[idx] = 0.0
        self.prev_action[idx] = self.to_normalized(
            cfg.frequency_range_hz[0], cfg.voltage_range_v[0]
        )
        self.steps[idx] = 0
        self.energy_total[idx] = 0.0
        self.start_y[idx] = self.sim.com_position_m()[idx, 0]
        self.goal_y[idx] = [self.start_y[i] + distances[int(i)] for i in idx]
        self.prev_y[idx] = self.start_y[idx]
        self.last_obs[idx] = self._observe_v1(
            idx, np.zeros((len(idx), K.NSTAT)), rngs, self.start_y[idx], first=True
        )

    def _drive(self, actions, active) -> tuple:
        """Check and decode the actions, advance the active lanes one control period:
        (active mask, Hz, V, normalised actions, clipped mask, kernel stats, failed)."""
        clipped, was_clipped = self.check_actions(actions)
        act = np.ones(self.n_lanes, dtype=bool) if active is None else np.asarray(active, bool)
        if self.config.action_mode == "physical":
            freq, volt = clipped[:, 0].copy(), clipped[:, 1].copy()
            normalized = self.to_normalized(freq, volt)
        else:
            freq, volt = self.to_physical(clipped)
            normalized = clipped
        strict = self.config.on_simulation_error == "raise"
        stats = self.sim.advance(
            freq, volt, np.where(act, self._period, 0.0), check_inputs=False, check=strict
        )
        return act, freq, volt, normalized, was_clipped, stats, self.sim.status != K.OK

    def _step_v1(self, actions, rngs, active) -> dict[str, np.ndarray]:
        cfg = self.config
        act, freq, volt, normalized, was_clipped, stats, failed = self._drive(actions, active)
        errors = np.full(self.n_lanes, "", dtype=object)
        if failed.any():
            stats[failed] = 0.0
            stats[failed, K.S_DURATION] = cfg.control_period_s
            self.error_count += int(failed.sum())
            for k in np.flatnonzero(failed):
                errors[k] = self.sim.error_message(int(k))
        y_before = self.prev_y.copy()
        y = np.where(failed, y_before, self.sim.com_position_m()[:, 0])
        progress = np.where(act, stats[:, K.S_PROGRESS], 0.0)
        energy = np.where(act, stats[:, K.S_ENERGY], 0.0)
        self.steps += act
        self.energy_total += energy
        lanes = np.flatnonzero(act)
        self.prev_action[lanes] = normalized[lanes]
        # progress is rewarded up to the goal line only (no credit for overshooting it)
        capped = np.minimum(y, self.goal_y)
        reward_progress = np.where(
            act, cfg.progress_weight * (capped - np.minimum(y_before, self.goal_y)) * 1e3, 0.0
        )
        reward_energy = -cfg.energy_weight * energy * 1e3
        arrived = (y >= self.goal_y) & act
        tumbled = self.sim.tumbled() & act & ~arrived
        late = (self.steps >= self.budget_steps) & act & ~arrived & ~tumbled
        mission_failed = tumbled | late
        # a failed mission is worth nothing: the progress rewarded so far is taken back
        # (the progress reward is potential-based shaping of "D on arrival"; see docs)
        reward_mission = np.where(
            mission_failed, -cfg.progress_weight * (capped - self.start_y) * 1e3, 0.0
        )
        obs = self.last_obs.copy()
        obs[lanes] = self._observe_v1(
            lanes, stats[lanes], [rngs[k] for k in lanes], y_before[lanes]
        )
        self.last_obs[:] = obs
        self.prev_y[lanes] = y[lanes]
        masses = np.array([r.mass_kg for r in self.lane_robots])
        gravity = np.array([r.gravity_mps2 for r in self.lane_robots])
        codes = gaits.classify(stats)
        period = cfg.control_period_s
        return {
            "obs": obs,
            "reward": reward_progress + reward_energy + reward_mission,
            "terminated": arrived | mission_failed,
            "reward_progress": reward_progress,
            "reward_energy": reward_energy,
            "reward_mission": reward_mission,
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
            "mission_distance_m": self.goal_y - self.start_y,
            "budget_s": self.budget_steps * period,
            "remaining_s": (self.budget_steps - self.steps) * period,
            "face_hits": stats[:, K.S_FACE_HITS].astype(np.int64),
            "episode_energy_j": self.energy_total.copy(),
            "is_success": arrived.copy(),
            "deadline_missed": late,
            "tumbled": tumbled,
            "simulation_failed": failed.copy(),
            "simulation_error": errors,
        }

    def _observe_v1(
        self,
        lanes: np.ndarray,
        stats: np.ndarray,
        rngs: list[np.random.Generator],
        y_start_m: np.ndarray,
        first: bool = False,
    ) -> np.ndarray:
        """v1 observations of ``lanes`` after a period whose statistics are ``stats`` and
        which started with the CoM at ``y_start_m`` (what the camera reports now)."""
        cfg = self.config
        lanes = np.asarray(lanes, dtype=np.int64)
        n = lanes.size
        if n == 0:
            return np.zeros((0, len(self.features)), dtype=np.float32)
        period = cfg.control_period_s
        noisy = cfg.sensor_noise > 0.0
        cols: dict[str, np.ndarray] = {
            "goal_distance_mm": (self.goal_y[lanes] - self.start_y[lanes]) * 1e3,
            "budget_s": self.budget_steps[lanes] * period,
            "elapsed_s": self.steps[lanes] * period,
            "remaining_s": (self.budget_steps[lanes] - self.steps[lanes]) * period,
            "energy_mj": stats[:, K.S_ENERGY] * 1e3,
            "episode_energy_mj": self.energy_total[lanes] * 1e3,
            "prev_frequency": self.prev_action[lanes, 0],
            "prev_voltage": self.prev_action[lanes, 1],
        }
        noise = np.zeros((n, len(self.features)))
        if cfg.obs_mode == "onboard":
            sensed = sensing.self_sensing(stats)
            for k, feature in enumerate(sensing.SELF_SENSING):
                cols[feature.name] = sensed[:, k]
            if noisy:
                noise = np.stack([rng.standard_normal(len(self.features)) for rng in rngs])
                noise *= self._noise_sd
        else:
            # the camera reports the frame of one period ago: the position at the start
            # of the period just simulated, with centroid-tracking noise
            reading = (y_start_m - self.start_y[lanes]) * 1e3
            if noisy:
                reading = reading + sensing.CAMERA_SD_MM * cfg.sensor_noise * np.array(
                    [rng.standard_normal() for rng in rngs]
                )
            moved = np.zeros(n) if first else reading - self.camera_mm[lanes]
            self.camera_mm[lanes] = reading
            h = cfg.history_length
            if not first and h:
                self.history[lanes, 1:] = self.history[lanes, :-1]
                self.history[lanes, 0] = self._last_moved[lanes]
            self._last_moved[lanes] = moved
            cols["camera_position_mm"] = reading
            cols["camera_to_goal_mm"] = cols["goal_distance_mm"] - reading
            cols["camera_progress_mm"] = moved
            for k in range(h):
                cols[f"camera_progress_lag{k + 1}_mm"] = self.history[lanes, k]
            if cfg.obs_mode == "privileged":
                cols.update(self._privileged_v1(lanes, stats))
        obs = np.stack([cols[f.name] for f in self.features], axis=1) + noise
        return np.clip(obs, self.obs_low, self.obs_high).astype(np.float32)

    def _privileged_v1(self, lanes: np.ndarray, stats: np.ndarray) -> dict[str, np.ndarray]:
        cap = sensing.AHEAD_CAP_MM
        rows = []
        com_y = self.sim.com_position_m()[:, 0]
        nominal = self.robot
        for lane in lanes:
            lane = int(lane)
            course = self.courses[lane]
            foot_y, _ = self.sim.foot_position_m(lane)
            rel = foot_y - self.start_y[lane]
            barrier = course.next_obstacle(rel)
            here = [r for r in course.rough if r.contains(rel)]
            ahead = sorted((r for r in course.rough if r.start_m > rel), key=lambda r: r.start_m)
            surface = self.sim.surface_under_foot(lane)
            robot = self.lane_robots[lane]
            rows.append(
                [
                    (com_y[lane] - self.start_y[lane]) * 1e3,
                    cap if barrier is None else min(cap, (barrier.position_m - rel) * 1e3),
                    0.0 if barrier is None else barrier.height_m * 1e3,
                    here[0].sd_m * 1e6 if here else 0.0,
                    min(cap, (here[0].end_m - rel) * 1e3) if here else 0.0,
                    min(cap, (ahead[0].start_m - rel) * 1e3) if ahead else cap,
                    ahead[0].sd_m * 1e6 if ahead else 0.0,
                    min(cap, ahead[0].length_m * 1e3) if ahead else 0.0,
                    surface.cor,
                    min(surface.friction, 5.0),
                    robot.mass_kg / nominal.mass_kg,
                    *first_mode_ratios(robot, nominal),
                ]
            )
        arr = np.array(rows)
        # the rows hold the exact position, then the course and the robot groups in order
        groups = sensing.PRIVILEGED_GROUPS
        names = ("true_position_mm", *groups["course"], *groups["robot"])
        out = {name: arr[:, k] for k, name in enumerate(names)}
        out["true_progress_mm"] = stats[:, K.S_PROGRESS] * 1e3
        for name in self._hidden:
            out[name] = np.zeros(len(lanes))
        return out

    def privileged_states(self, lanes: np.ndarray | None = None) -> np.ndarray:
        """:class:`LaneSnapshot` of each lane (object array), for planning oracles."""
        idx = np.arange(self.n_lanes) if lanes is None else np.asarray(lanes, dtype=np.int64)
        out = np.empty(len(idx), dtype=object)
        com_y = self.sim.com_position_m()[:, 0]
        for k, lane in enumerate(idx):
            lane = int(lane)
            out[k] = LaneSnapshot(
                state=self.sim.snapshot(lane),
                com_y_m=float(com_y[lane]),
                robot=self.lane_robots[lane],
                terrain=self.sim.terrains[lane],
                course=self.courses[lane],
                start_y_m=float(self.start_y[lane]),
                goal_y_m=float(self.goal_y[lane]),
                steps=int(self.steps[lane]),
                budget_steps=int(self.budget_steps[lane]),
                control_period_s=float(self.config.control_period_s),
                energy_j=float(self.energy_total[lane]),
            )
        return out
