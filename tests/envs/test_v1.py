"""MilliGait-v1: checkers, lane equality, the mission (budget, reward parts, episode end),
the course generator, the sensing modes, tumbling and bad inputs."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import milligym  # noqa: F401  (registers the envs)
from milligym.envs import robot_tasks
from milligym.envs.course import CARPET, Course, Obstacle, RoughStretch
from milligym.envs.course_spec import CourseSpec, draw_course
from milligym.envs.milli_gait_v1 import MilliGaitV1Env
from milligym.envs.sensing import CAMERA_SD_MM
from milligym.envs.task import GaitTask, TaskConfig
from milligym.registration import EPISODE_STEPS

MODES = ("tracked", "onboard", "privileged")
SHORT = Course(goal_m=0.03)  # 30 mm of the robot's own ground


def _errors_only():
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.simplefilter("error")
    return ctx


@pytest.mark.parametrize("obs_mode", MODES)
def test_gymnasium_checker_passes_in_every_mode(obs_mode):
    env = gym.make("MilliGait-v1", obs_mode=obs_mode)
    ctx = _errors_only()
    try:
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        ctx.__exit__(None, None, None)


@pytest.mark.parametrize("obs_mode", MODES)
def test_sb3_checker_passes_in_every_mode(obs_mode):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    ctx = _errors_only()
    try:
        sb3_checker.check_env(MilliGaitV1Env(obs_mode=obs_mode), warn=True)
    finally:
        ctx.__exit__(None, None, None)


@pytest.mark.parametrize("robot", ["quadruped", "hexapod"])
def test_every_robot_has_a_v1_task(robot):
    env = gym.make("MilliGait-v1", robot=robot)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    task = env.unwrapped.task
    row = robot_tasks.ROBOT_TASKS[robot]
    assert task.config.energy_weight == pytest.approx(row.energy_weight)
    assert task.config.random_course_spec == row.course
    assert row.course.goal_m[0] <= task.goal_y[0] - task.start_y[0] <= row.course.goal_m[1]


def test_registration_and_time_limit_cover_every_budget():
    env = gym.make("MilliGait-v1")
    assert env.spec.max_episode_steps == EPISODE_STEPS["MilliGait-v1"]
    assert EPISODE_STEPS["MilliGait-v0"] == 56
    for row in robot_tasks.ROBOT_TASKS.values():
        longest = row.max_budget_s() / row.control_period_s
        assert EPISODE_STEPS["MilliGait-v1"] > longest, row.robot


@pytest.mark.parametrize(
    "kwargs",
    [
        {"randomize": True},
        {"obs_mode": "onboard"},
        {"obs_mode": "privileged", "randomize": True},
    ],
)
def test_make_vs_make_vec_lane_equality_with_autoresets(kwargs):
    n, steps = 3, 40
    kwargs = {**kwargs, "budget_speed_mps": (0.08, 0.12)}  # short missions: autoresets
    venv = gym.make_vec("MilliGait-v1", num_envs=n, **kwargs)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    rng = np.random.default_rng(5)
    actions = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    obs, _ = venv.reset(seed=20)
    v_obs, v_rew, v_end = [obs], [], []
    for t in range(steps):
        obs, rew, term, trunc, _ = venv.step(actions[t])
        v_obs.append(obs)
        v_rew.append(rew)
        v_end.append(term | trunc)
    assert np.any(v_end), "the test should cover autoresets"
    for lane in range(n):
        env = gym.make("MilliGait-v1", **kwargs)
        obs, _ = env.reset(seed=20 + lane)
        np.testing.assert_array_equal(obs, v_obs[0][lane])
        done = False
        for t in range(steps):
            if done:
                obs, _ = env.reset()
                reward, done = 0.0, False
            else:
                obs, reward, term, trunc, _ = env.step(actions[t, lane])
                done = term or trunc
            np.testing.assert_array_equal(obs, v_obs[t + 1][lane])
            assert reward == v_rew[t][lane]


def _rollout(seed, **kwargs):
    env = gym.make("MilliGait-v1", **kwargs)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    out = [obs]
    for _ in range(10):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(np.concatenate([obs, [reward, info["energy_j"]]]))
        if term or trunc:
            obs, _ = env.reset()
    return np.concatenate(out)


def test_determinism_same_seed_equal_other_seed_differs():
    a = _rollout(0, randomize=True)
    b = _rollout(0, randomize=True)
    c = _rollout(1, randomize=True)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def _drive(env, frequency_hz, voltage_v):
    action = env.unwrapped.to_normalized(frequency_hz, voltage_v)
    total, parts, infos = 0.0, np.zeros(3), []
    while True:
        _, reward, term, trunc, info = env.step(action)
        step_parts = [info["reward_progress"], info["reward_energy"], info["reward_mission"]]
        assert reward == pytest.approx(sum(step_parts))
        total += reward
        parts += step_parts
        infos.append(info)
        if term or trunc:
            return total, parts, infos


def test_arrival_returns_distance_minus_weighted_energy():
    env = gym.make("MilliGait-v1", course=SHORT, budget_s=20.0)
    env.reset(seed=3)
    total, parts, infos = _drive(env, 216.4, 120.0)
    last = infos[-1]
    assert last["is_success"] and not last["deadline_missed"]
    weight = env.unwrapped.config.energy_weight
    # progress is credited up to the goal line only: the return is D - w E exactly
    assert parts[0] == pytest.approx(30.0, abs=1e-6)
    assert parts[2] == 0.0
    assert total == pytest.approx(30.0 - weight * last["episode_energy_j"] * 1e3)
    for info in infos:
        assert info["reward_energy"] == pytest.approx(-weight * info["energy_j"] * 1e3)


def test_missed_budget_takes_the_progress_back():
    env = gym.make("MilliGait-v1", course=Course(goal_m=0.2), budget_s=1.5)
    obs, _ = env.reset(seed=3)
    names = env.unwrapped.config.obs_names
    assert obs[names.index("budget_s")] == pytest.approx(1.5)
    total, parts, infos = _drive(env, 216.4, 60.0)
    last = infos[-1]
    assert len(infos) == 3  # the budget is 3 periods of 0.5 s
    assert last["deadline_missed"] and not last["is_success"]
    assert last["reward_mission"] == pytest.approx(-parts[0])
    weight = env.unwrapped.config.energy_weight
    assert total == pytest.approx(-weight * last["episode_energy_j"] * 1e3)


def test_budget_is_drawn_from_the_required_speed_range():
    task = GaitTask(32, TaskConfig(version="v1", robot="biped"), parallel=False)
    rngs = [np.random.default_rng(k) for k in range(32)]
    task.reset_lanes(np.arange(32), rngs)
    row = robot_tasks.ROBOT_TASKS["biped"]
    distance = task.goal_y - task.start_y
    budget = task.budget_steps * row.control_period_s
    speed = distance / budget
    lo, hi = row.budget_speed_mps
    # the budget is rounded up to whole periods: speeds at most the drawn ones
    assert np.all(speed <= hi + 1e-12)
    assert np.all(distance / (budget - row.control_period_s) >= lo - 1e-12)
    assert speed.std() > 0.1 * speed.mean()


def test_tumble_ends_the_episode_as_a_failed_mission():
    env = gym.make("MilliGait-v1", course=Course(goal_m=0.2), budget_s=10.0)
    env.reset(seed=0)
    sim = env.unwrapped.task.sim
    calls = {"n": 0}

    def tumbled():
        calls["n"] += 1
        return np.array([calls["n"] >= 3])

    sim.tumbled = tumbled
    total, parts, infos = _drive(env, 216.4, 100.0)
    assert len(infos) == 3
    assert infos[-1]["tumbled"] and not infos[-1]["is_success"]
    assert not infos[-1]["deadline_missed"]
    assert infos[-1]["reward_mission"] == pytest.approx(-parts[0])
    assert not any(i["tumbled"] for i in infos[:-1])


def test_symmetric_robots_report_no_tumble():
    env = gym.make("MilliGait-v1")
    env.reset(seed=0)
    assert not env.unwrapped.task.sim.tumbled().any()


def test_camera_latency_is_one_period_and_noise_has_the_stated_sd():
    env = gym.make("MilliGait-v1", obs_mode="privileged", sensor_noise=0.0)
    obs, _ = env.reset(seed=2)
    names = env.unwrapped.config.obs_names
    cam, true = names.index("camera_position_mm"), names.index("true_position_mm")
    previous_true, previous_camera = obs[true], obs[cam]
    for _ in range(6):
        obs, *_ = env.step(env.unwrapped.to_normalized(216.4, 100.0))
        # the camera reports where the robot was one period ago
        assert obs[cam] == pytest.approx(previous_true, abs=1e-4)
        moved = obs[names.index("camera_progress_mm")]
        assert moved == pytest.approx(obs[cam] - previous_camera, abs=1e-4)
        previous_true, previous_camera = obs[true], obs[cam]
    assert previous_true > 10.0
    noisy = gym.make("MilliGait-v1", obs_mode="tracked")
    errors = []
    for seed in range(200):
        obs, _ = noisy.reset(seed=seed)
        errors.append(obs[names.index("camera_position_mm")])  # true position is 0 at reset
    assert np.std(errors) == pytest.approx(CAMERA_SD_MM, rel=0.15)


def test_onboard_senses_no_position():
    names = TaskConfig(version="v1", obs_mode="onboard").obs_names
    assert not [n for n in names if "position" in n or "camera" in n or "true_" in n]
    assert "backward_impact_fraction" in names and "remaining_s" in names


def test_onboard_self_sensing_sees_a_barrier():
    wall = Course(goal_m=0.1, obstacles=(Obstacle(0.03, 1.0e-3, 2e-3),))
    env = gym.make("MilliGait-v1", course=wall, obs_mode="onboard", sensor_noise=0.0)
    names = env.unwrapped.config.obs_names
    env.reset(seed=0)
    readings = []
    for _ in range(8):
        obs, *_ = env.step(env.unwrapped.to_normalized(216.4, 60.0))
        readings.append(obs[names.index("backward_impact_fraction")])
    assert readings[0] == 0.0 and max(readings[3:]) > 0.1


def test_privileged_info_carries_the_lane_state():
    env = gym.make("MilliGait-v1", obs_mode="privileged")
    _, info = env.reset(seed=0)
    snap = info["privileged_state"]
    task = env.unwrapped.task
    assert snap.budget_steps == task.budget_steps[0] and snap.steps == 0
    assert snap.goal_y_m == task.goal_y[0] and snap.course is task.courses[0]
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert info["privileged_state"].steps == 1
    assert "privileged_state" not in gym.make("MilliGait-v1").reset(seed=0)[1]


def test_the_privileged_observation_begins_with_the_tracked_one():
    from milligym.envs.sensing import tracked_part

    modes = ("tracked", "privileged")
    tracked, privileged = (gym.make("MilliGait-v1", obs_mode=m, randomize=True) for m in modes)
    a, _ = tracked.reset(seed=7)
    b, _ = privileged.reset(seed=7)
    assert privileged.observation_space.shape[0] > tracked.observation_space.shape[0]
    for _ in range(3):
        np.testing.assert_array_equal(a, tracked_part(b))
        action = tracked.unwrapped.to_normalized(216.4, 120.0)
        a, *_ = tracked.step(action)
        b, *_ = privileged.step(action)


def test_the_history_length_changes_the_observation_only():
    """The same seeds give the same episodes whatever the camera history (the benchmark
    plays a run trained with another ``history_length`` on the references' episodes)."""
    kwargs = {"obs_mode": "tracked", "randomize": True}
    short, long = (gym.make("MilliGait-v1", **kwargs, history_length=h) for h in (4, 8))
    names = (short.unwrapped.config.obs_names, long.unwrapped.config.obs_names)
    common = [n for n in names[0] if n in names[1]]
    assert len(names[1]) == len(names[0]) + 4 and len(common) == len(names[0])
    pick = [[list(n).index(c) for c in common] for n in names]
    a, _ = short.reset(seed=5)
    b, _ = long.reset(seed=5)
    lags_filled = False
    for step in range(20):
        np.testing.assert_array_equal(a[pick[0]], b[pick[1]])
        lags_filled |= bool(b[list(names[1]).index("camera_progress_lag8_mm")] != 0.0)
        drive = (216.4, 120.0) if step % 6 < 4 else (15.0, 160.0)
        action = short.unwrapped.to_normalized(*drive)
        (a, ra, ta, *_), (b, rb, tb, *_) = short.step(action), long.step(action)
        assert ra == rb and ta == tb
        if ta:
            break
    assert lags_filled  # the long history was really longer


def test_the_privileged_groups_partition_the_privileged_features():
    from milligym.envs.sensing import PRIVILEGED_GROUPS, hidden_features, privileged_features

    names = [f.name for f in privileged_features(1.0, 1.0)]
    grouped = hidden_features(PRIVILEGED_GROUPS)
    assert sorted(grouped) == sorted(names) and len(grouped) == len(set(grouped))


@pytest.mark.parametrize("hidden", [("course",), ("robot",), ("position", "robot")])
def test_hiding_privileged_groups_zeroes_exactly_them(hidden):
    from milligym.envs.sensing import hidden_features

    kwargs = {"obs_mode": "privileged", "randomize": True}
    whole, part = (
        gym.make("MilliGait-v1", **kwargs, **extra) for extra in ({}, {"hide_privileged": hidden})
    )
    names = whole.unwrapped.config.obs_names
    zeroed = np.isin(names, hidden_features(hidden))
    assert part.observation_space == whole.observation_space
    a, _ = whole.reset(seed=11)
    b, _ = part.reset(seed=11)
    seen_nonzero = np.zeros(len(names), dtype=bool)
    for _ in range(4):
        np.testing.assert_array_equal(a[~zeroed], b[~zeroed])
        assert np.all(b[zeroed] == 0.0)
        seen_nonzero |= a != 0.0
        action = whole.unwrapped.to_normalized(216.4, 120.0)
        (a, *_), (b, *_) = whole.step(action), part.step(action)
    # the hidden features were not zero anyway (the test would pass vacuously)
    assert seen_nonzero[zeroed].sum() >= 2


def test_named_courses_keep_the_robots_surface_in_v1_only():
    v1 = GaitTask(1, TaskConfig(version="v1", robot="hexapod", course="obstacles"), False)
    v1.reset_lanes(np.array([0]), [np.random.default_rng(0)])
    assert v1.sim.terrains[0].surfaces[0].friction == pytest.approx(0.677023)
    v0 = GaitTask(1, TaskConfig(robot="hexapod", course="obstacles"), False)
    v0.reset_lanes(np.array([0]), [np.random.default_rng(0)])
    assert v0.sim.terrains[0].surfaces[0].friction == pytest.approx(0.27)


def test_a_course_object_sets_the_distance_and_a_budget_is_still_drawn():
    course = Course(goal_m=0.12, base_surface=CARPET)
    env = gym.make("MilliGait-v1", course=course)
    env.reset(seed=0)
    task = env.unwrapped.task
    assert task.goal_y[0] - task.start_y[0] == pytest.approx(0.12)
    budgets = set()
    for seed in range(5):
        env.reset(seed=seed)
        budgets.add(int(task.budget_steps[0]))
    assert len(budgets) > 1
    assert task.sim.terrains[0].surfaces[0] == CARPET
    env = gym.make("MilliGait-v1", course=course, distance_m=0.05, budget_s=3.0)
    env.reset(seed=0)
    task = env.unwrapped.task
    assert task.goal_y[0] - task.start_y[0] == pytest.approx(0.05)
    assert task.budget_steps[0] == 6


def test_drawn_courses_respect_their_spec():
    spec = robot_tasks.ROBOT_TASKS["biped"].course
    rng = np.random.default_rng(0)
    for _ in range(200):
        course = draw_course(rng, spec)
        assert spec.goal_m[0] <= course.goal_m <= spec.goal_m[1]
        assert spec.barriers[0] <= len(course.obstacles) <= spec.barriers[1]
        assert spec.rough_stretches[0] <= len(course.rough) <= spec.rough_stretches[1]
        assert spec.patches[0] <= len(course.patches) <= spec.patches[1]
        spans = [(o.position_m, o.position_m + o.width_m) for o in course.obstacles]
        spans += [(r.start_m, r.end_m) for r in course.rough]
        spans += [(p.start_m, p.start_m + p.length_m) for p in course.patches]
        spans.sort()
        assert spans == [] or spans[0][0] >= spec.start_clear_m - 1e-12
        assert spans == [] or spans[-1][1] <= course.goal_m - spec.end_clear_m + 1e-9
        for (_, end), (start, _) in zip(spans, spans[1:]):
            assert start - end >= spec.min_gap_m - 1e-9
        for o in course.obstacles:
            assert spec.barrier_height_m[0] <= o.height_m <= spec.barrier_height_m[1]
        for r in course.rough:
            assert spec.rough_sd_m[0] <= r.sd_m <= spec.rough_sd_m[1]
        assert course.base_surface is None
        terrain = course.terrain(robot_tasks_surface(), rng)
        assert terrain.n_segments <= spec.max_segments()


def robot_tasks_surface():
    from milligym.physics import get_robot

    return get_robot("biped").surface


def test_rough_stretch_heights_stay_inside_the_stretch():
    course = Course(goal_m=0.1, rough=(RoughStretch(0.02, 0.01, 50e-6),))
    terrain = course.terrain(robot_tasks_surface(), np.random.default_rng(1))
    for y in (0.005, 0.019, 0.031, 0.06):
        assert terrain.height_at(y) == 0.0
    inside = [terrain.height_at(0.0204 + 0.0008 * k) for k in range(12)]
    assert np.std(inside) > 10e-6


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"barriers": (3, 1)}, r"barriers must satisfy min <= max"),
        ({"barrier_height_m": (-1e-3, 1e-3)}, r"barrier_height_m\[0\] must be in"),
        ({"goal_m": (0.05, 0.06)}, "the largest draw of features needs"),
        ({"patch_surfaces": ("ice",)}, "patch_surfaces must be one of"),
        ({"rough_sd_m": (1e-5,)}, r"rough_sd_m must be a \(low, high\) pair"),
    ],
)
def test_bad_course_specs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CourseSpec(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"version": "v2"}, "MilliGaitV1Env is version 'v1'; got version='v2'"),
        ({"obs_mode": "blind"}, "obs_mode must be one of 'tracked', 'onboard', 'privileged'"),
        ({"budget_s": -1.0}, r"budget_s must be in \[0.001, 100000\] s, got -1.0"),
        ({"distance_m": 0.0}, r"distance_m must be in \[0.001, 100\] m, got 0.0"),
        ({"budget_speed_mps": (0.05, 0.01)}, "budget_speed_mps must satisfy 0 < low <= high"),
        ({"robot": "table2"}, "MilliGait-v1 has task configurations for robots biped"),
        ({"sensor_noise": -1.0}, r"sensor_noise must be in \[0, 10\]"),
        ({"course": "moon"}, "unknown course 'moon'"),
        ({"hide_privileged": ("course",)}, "needs obs_mode='privileged', got obs_mode='tracked'"),
        (
            {"obs_mode": "privileged", "hide_privileged": "course"},
            "hide_privileged must be a tuple of group names from",
        ),
        (
            {"obs_mode": "privileged", "hide_privileged": ("walls",)},
            "hide_privileged entry must be one of 'position', 'course', 'robot'; got 'walls'",
        ),
        (
            {"obs_mode": "privileged", "hide_privileged": ("robot", "robot")},
            "hide_privileged names a group twice",
        ),
    ],
)
def test_bad_v1_kwargs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("MilliGait-v1", **kwargs)


def test_unknown_version_names_the_allowed_ones():
    with pytest.raises(ValueError, match="version must be one of 'v0', 'v1'; got 'v2'"):
        TaskConfig(version="v2").resolved()


def test_v1_options_are_refused_by_v0():
    with pytest.raises(ValueError, match="budget_s is a MilliGait-v1 option"):
        gym.make("MilliGait-v0", budget_s=10.0)
    with pytest.raises(ValueError, match="hide_privileged is a MilliGait-v1 option"):
        gym.make("MilliGait-v0", obs_mode="privileged", hide_privileged=("course",))
    with pytest.raises(ValueError, match="obs_mode must be one of 'blind', 'privileged'"):
        gym.make("MilliGait-v0", obs_mode="tracked")
    with pytest.raises(TypeError, match="v1's random_course_spec must be"):
        gym.make("MilliGait-v1", random_course_spec="wide")
    with pytest.raises(ValueError, match="MilliGaitV1Env is version 'v1'"):
        MilliGaitV1Env(version="v0")


def test_observation_bounds_hold_over_long_missions():
    env = gym.make("MilliGait-v1", robot="quadruped", randomize=True)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        assert env.observation_space.contains(obs)
        for _ in range(80):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            assert env.observation_space.contains(obs) and math.isfinite(r)
            if term or trunc:
                break
