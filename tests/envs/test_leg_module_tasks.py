"""MilliGait-v1 with the leg-module (sagittal) robots: level courses only, tumbling as a
failed mission, randomisation and the privileged robot features per module, state copies
for the planners, and the errors for what the sagittal kernel cannot simulate yet."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import milligym  # noqa: F401  (registers the envs)
from milligym.envs import robot_tasks
from milligym.envs.config import randomized_robot
from milligym.envs.course import Course
from milligym.envs.course_spec import CourseSpec
from milligym.envs.task import first_mode_ratios
from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator
from milligym.physics.presets import get_robot

MODULE_ROBOTS = ("biped_modules", "quadruped_modules", "hexapod_modules")


def _run(env, frequency_hz, voltage_v, max_steps=200):
    """Hold one drive until the episode ends; the infos of every step."""
    action = env.unwrapped.task.to_normalized(frequency_hz, voltage_v).astype(np.float32)
    infos = []
    for _ in range(max_steps):
        _, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        if terminated or truncated:
            break
    return infos


@pytest.mark.parametrize("robot", MODULE_ROBOTS)
def test_every_leg_module_robot_has_a_level_v1_task(robot):
    row = robot_tasks.ROBOT_TASKS[robot]
    assert row.course.max_features() == 0
    env = gym.make("MilliGait-v1", robot=robot)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    task = env.unwrapped.task
    assert type(task.sim).__name__ == "SagittalBatchSimulator"
    assert row.course.goal_m[0] <= task.goal_y[0] - task.start_y[0] <= row.course.goal_m[1]


def test_gymnasium_checker_passes_for_the_hexapod_with_modules():
    env = gym.make("MilliGait-v1", robot="hexapod_modules", obs_mode="privileged")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


def test_driving_too_hard_tumbles_and_fails_the_mission():
    env = gym.make("MilliGait-v1", robot="hexapod_modules", budget_s=20.0)
    env.reset(seed=0)
    infos = _run(env, 400.0, 200.0)
    last = infos[-1]
    assert last["tumbled"] and not last["is_success"] and not last["deadline_missed"]
    assert last["gait"] == "tumble"
    assert len(infos) < 40  # long before the 20 s budget
    rewarded = sum(i["reward_progress"] for i in infos)
    assert rewarded > 0.0
    assert last["reward_mission"] == pytest.approx(-rewarded)
    assert not any(i["tumbled"] for i in infos[:-1])


def test_a_moderate_run_arrives_without_tumbling():
    env = gym.make("MilliGait-v1", robot="hexapod_modules", budget_s=20.0)
    env.reset(seed=0)
    infos = _run(env, 400.0, 60.0)
    assert infos[-1]["is_success"] and not any(i["tumbled"] for i in infos)


def test_leg_module_robots_are_v1_only():
    with pytest.raises(ValueError, match=r"MilliGait-v1 \(version='v1'\) only"):
        gym.make("MilliGait-v0", robot="hexapod_modules", course="flat")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"course": "obstacles"}, r"course 'obstacles' has \d+ segments.*allowed: 'flat'"),
        ({"course": Course(goal_m=0.1, roughness_m=20e-6)}, r"segments"),
        (
            {"random_course_spec": CourseSpec(barriers=(0, 2), rough_stretches=(0, 0))},
            r"draws up to 2 barriers.*allowed: barriers=\(0, 0\)",
        ),
    ],
)
def test_terrain_the_sagittal_kernel_cannot_simulate_is_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("MilliGait-v1", robot="quadruped_modules", **kwargs)


def test_randomisation_scales_every_module_alike():
    nominal = get_robot("quadruped_modules")
    robot = randomized_robot(nominal, np.random.default_rng(5))
    gains = [
        m.gain_npv / n.gain_npv
        for mod, ref in zip(robot.modules, nominal.modules)
        for m, n in zip(mod.modes, ref.modes)
    ]
    assert np.allclose(gains, gains[0]) and 0.9 <= gains[0] <= 1.1 and gains[0] != 1.0
    assert 1.0 <= robot.mass_kg / nominal.mass_kg <= 1.2
    assert robot.pitch_inertia_kgm2 == nominal.pitch_inertia_kgm2
    env = gym.make("MilliGait-v1", robot="quadruped_modules", randomize=True)
    env.reset(seed=1)
    lane_robot = env.unwrapped.task.lane_robots[0]
    assert lane_robot.mass_kg != nominal.mass_kg
    assert len(_run(env, 300.0, 80.0, max_steps=2)) == 2


def test_privileged_robot_features_average_the_modules():
    env = gym.make("MilliGait-v1", robot="hexapod_modules", obs_mode="privileged", randomize=True)
    obs, _ = env.reset(seed=2)
    task = env.unwrapped.task
    robot, nominal = task.lane_robots[0], get_robot("hexapod_modules")
    names = [f.name for f in task.features]
    got = [obs[names.index(n)] for n in ("robot_gain_ratio", "robot_stiffness_ratio")]
    ratios = first_mode_ratios(robot, nominal)
    per_module = [
        m.modes[0].stiffness_npm / n.modes[0].stiffness_npm
        for m, n in zip(robot.modules, nominal.modules)
    ]
    assert ratios[1] == pytest.approx(np.mean(per_module))
    assert np.ptp(per_module) > 0.0  # the modules were realised independently
    assert got == pytest.approx(ratios[:2], rel=1e-6)
    symmetric, sym_nominal = get_robot("biped").with_spread(0), get_robot("biped")
    assert first_mode_ratios(symmetric, sym_nominal)[1] == (
        symmetric.modes[0].stiffness_npm / sym_nominal.modes[0].stiffness_npm
    )


def test_sagittal_snapshots_continue_bit_for_bit():
    robot = get_robot("quadruped_modules")
    sim = BatchSimulator([robot] * 3)
    sim.advance(300.0, 90.0, 0.05)
    state = sim.snapshot(0)
    sim.copy_lane(0, [1, 2])
    sim.restore([1], state)
    sim.copy_state([0], [2])
    stats = sim.advance(300.0, 90.0, 0.1).copy()
    assert np.array_equal(stats[0], stats[1]) and np.array_equal(stats[0], stats[2])
    assert np.array_equal(sim.x[0], sim.x[1])
    with pytest.raises(ValueError, match="sagittal lane"):
        sim.restore(0, BatchSimulator(["biped"]).snapshot(0))


def test_tables_are_recycled_not_piled_up():
    env = gym.make("MilliGait-v1", robot="biped_modules", randomize=True)
    sim = env.unwrapped.task.sim
    for seed in range(12):
        env.reset(seed=seed)
        _run(env, 216.4, 60.0, max_steps=1)
    assert len(sim._tables.pairs) == 1  # one lane: its table rebuilt for each realisation
    robots = [get_robot("biped_modules").with_spread(k) for k in range(3)]
    big = BatchSimulator([robots[0]] * 6)
    for episode in range(1, 3):
        big.set_lane(0, robot=robots[episode])
        big.copy_lane(0, range(1, 6))  # a planner's pattern: one lane set, the rest copied
    assert len(big._tables.pairs) <= 2 and len(big._pair_index) == 1


def test_a_snapshot_restored_elsewhere_keeps_the_lanes_own_table():
    robots = [get_robot("quadruped_modules").with_spread(k) for k in range(2)]
    env_sim = BatchSimulator([robots[0], robots[1]])
    env_sim.advance(300.0, 90.0, 0.05)
    planner = BatchSimulator([robots[1]] * 2)  # robot 1 is table 0 here, table 1 there
    planner.restore([0, 1], env_sim.snapshot(1))
    a = planner.advance(300.0, 90.0, 0.05).copy()
    b = env_sim.advance(300.0, 90.0, 0.05)
    assert np.array_equal(planner.x[0], env_sim.x[1]) and np.array_equal(a[0], a[1])
    # every statistic but the diagnostic event count per half period, which restarts
    # where a run paused to build a configuration table
    same = np.arange(K.NSTAT) != K.S_MAX_EVENTS_HALF
    assert np.array_equal(a[0, same], b[1, same])
