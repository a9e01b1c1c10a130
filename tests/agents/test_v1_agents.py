"""MilliGait-v1 baselines: names, switching logic on scripted observations, the planning
oracle against every policy and against exhaustive search, the tuner's output, the
scores and the suite."""

import json

import gymnasium as gym
import numpy as np
import pytest

import milligym  # noqa: F401
from milligym.agents import scores
from milligym.agents.budget import BudgetPlanner
from milligym.agents.planning_oracle import PlanningOracle, exhaustive_search
from milligym.agents.play import play, play_constant
from milligym.agents.reactive import REACTIVE_SPACE, ReactiveSwitcher
from milligym.agents.registry import V1_POLICY_NAMES, make_policy
from milligym.agents.signals import flat_menu
from milligym.agents.tune import TUNING_SEED_BASE, TuneResult, tune, write
from milligym.agents.tuned import tuned_entry, tuned_parameters
from milligym.envs.course import Course, Obstacle, RoughStretch
from milligym.envs.robot_tasks import LEG_MODULE_ROBOTS, V1_ROBOTS
from milligym.envs.suites import STANDARD_SEED_BASE, STANDARD_SUITE, get_suite, standard_suite
from milligym.envs.task import TaskConfig

SHORT = Course(
    goal_m=0.045,
    obstacles=(Obstacle(0.02, 0.6e-3, 2e-3),),
    rough=(RoughStretch(0.028, 0.01, 60e-6),),
)


def v1(**kw):
    return TaskConfig(version="v1", **kw).resolved()


def _obs(config, **values):
    names = config.obs_names
    obs = np.zeros(len(names), np.float32)
    for name, value in values.items():
        obs[names.index(name)] = value
    return obs


@pytest.mark.parametrize("robot", V1_ROBOTS)
def test_every_v1_name_resolves_for_every_robot(robot):
    for name in V1_POLICY_NAMES:
        mode = "privileged" if name == "oracle" else "tracked"
        policy = make_policy(name, v1(robot=robot, obs_mode=mode))
        assert policy.name == name
    assert isinstance(make_policy("oracle", v1(robot=robot, obs_mode="privileged")), PlanningOracle)


def test_v1_only_names_and_constant_drives():
    with pytest.raises(ValueError, match="'reactive' is a MilliGait-v1 baseline"):
        make_policy("reactive", TaskConfig().resolved())
    policy = make_policy("constant:216.4:60", v1())
    f, v = policy.actions.decode(policy.act(np.zeros(len(v1().obs_names), np.float32)))
    assert f == pytest.approx(216.4, rel=1e-5) and v == pytest.approx(60.0, rel=1e-5)
    with pytest.raises(ValueError, match="constant:<frequency Hz>:<voltage V>"):
        make_policy("constant:fast", v1())
    with pytest.raises(ValueError, match="needs MilliGait-v1 with obs_mode='privileged'"):
        PlanningOracle(v1(obs_mode="tracked"))


def test_reactive_hops_after_a_blocked_reading_and_skips_lagged_readings():
    cfg = v1()
    pol = ReactiveSwitcher(cfg, window_steps=1, threshold=0.3, hop_steps=1)
    pol.reset(n_envs=1)
    ok = pol.expected_mm
    script = [
        (0.0, 0.0),
        (0.5, 0.0),
        (1.0, ok),
        (1.5, ok),
        (2.0, 0.0),
        (2.5, 0.0),
        (3.0, 0.0),
        (3.5, ok),
        (4.0, 0.0),
    ]
    chosen = []
    for elapsed, moved in script:
        action = pol.act(_obs(cfg, elapsed_s=elapsed, camera_progress_mm=moved))
        chosen.append("hop" if np.array_equal(action, pol._hop_action) else "run")
    # the camera is one period late: the readings at 2.5 s (of the run before the hop)
    # and 3.0 s (of the hop) do not count; at 4.0 s a fresh run reads blocked again
    assert chosen == ["run", "run", "run", "run", "hop", "run", "run", "run", "hop"]


def test_reactive_onboard_uses_backward_impacts():
    cfg = v1(obs_mode="onboard")
    pol = ReactiveSwitcher(cfg, window_steps=1, threshold=0.3, hop_steps=2)
    pol.reset(n_envs=1)
    hops = []
    for elapsed, backward in [(0.0, 0.0), (0.5, 0.0), (1.0, 0.28), (1.5, 0.3), (2.0, 0.3)]:
        action = pol.act(_obs(cfg, elapsed_s=elapsed, backward_impact_fraction=backward))
        hops.append(bool(np.array_equal(action, pol._hop_action)))
    assert hops == [False, False, True, True, False]


def test_tuners_sharing_a_file_keep_each_others_entries(tmp_path):
    path = tmp_path / "tuned.json"

    def result(robot):
        return TuneResult("reactive", (robot, "tracked", "nominal"), {"x": 1}, 1.0, 1.0, 1, 0.0)

    write([result("biped")], "first", path=path)
    stale = tuned_parameters("reactive", v1(), path)  # the cache now holds biped only
    assert stale == {"x": 1}
    other = json.loads(path.read_text())  # another process adds the quadruped meanwhile
    other["reactive"]["quadruped"] = {"tracked": {"nominal": {"parameters": {"y": 2}}}}
    path.write_text(json.dumps(other))
    write([result("hexapod")], "second", path=path)
    assert set(json.loads(path.read_text())["reactive"]) == {"biped", "quadruped", "hexapod"}


def test_menus_mark_the_drives_that_tumble_and_the_planner_never_takes_them():
    drives = [(216.4, 60.0), (216.4, 200.0)]
    menu = flat_menu("biped_modules", drives)
    assert list(menu.tumbled) == [False, True]
    assert np.isfinite(menu.energy_per_m_j[0]) and np.isinf(menu.energy_per_m_j[1])
    assert not flat_menu("biped", drives).tumbled.any()  # symmetric robots never tumble
    cfg = v1(robot="biped_modules")
    pol = BudgetPlanner(cfg, margin_s=0.0, margin_fraction=0.0, margin_s_per_m=0.0)
    assert pol.menu.tumbled.any()
    pol.reset(n_envs=1)
    # a mission no drive can make: the fastest drive that tumbled no realisation
    action = pol.act(_obs(cfg, elapsed_s=0.0, goal_distance_mm=500.0, remaining_s=0.5))
    k = int(np.flatnonzero((pol._actions == action).all(1))[0])
    assert not pol.menu.tumbled[k]
    safe = ~pol.menu.tumbled & (np.arange(len(pol.menu.tumbled)) < pol.n_run)
    assert pol.menu.speed_mps[k] == pol.menu.speed_mps[safe].max()


def test_planner_speeds_up_when_time_runs_short_and_hops_when_blocked():
    cfg = v1()
    # the rule, not the tuned constants: no reserve, low-voltage runs allowed
    pol = BudgetPlanner(
        cfg,
        margin_s=0.0,
        margin_fraction=0.0,
        margin_s_per_m=0.0,
        threshold=0.3,
        hop_steps=1,
        min_run_voltage_v=40.0,
    )

    def voltage(remaining_s, moved=None):
        pol.reset(n_envs=1)
        pol.act(_obs(cfg, elapsed_s=0.0, goal_distance_mm=100.0, remaining_s=remaining_s))
        if moved is not None:
            for elapsed in (0.5, 1.0):
                pol.act(
                    _obs(
                        cfg,
                        elapsed_s=elapsed,
                        goal_distance_mm=100.0,
                        remaining_s=remaining_s,
                        camera_progress_mm=moved,
                    )
                )
        k = int(np.flatnonzero((pol._actions == pol._actions[pol._chosen[0, 1]]).all(1))[0])
        return pol.menu.frequency_hz[k], pol.menu.voltage_v[k]

    f_slow, v_slow = voltage(10.0)
    f_fast, v_fast = voltage(1.5)
    assert f_slow > 100 and f_fast > 100 and v_fast > v_slow
    f_block, v_block = voltage(10.0, moved=0.0)
    assert f_block < 50  # blocked: the barrier hop


def _play(env, policy, seed):
    obs, info = env.reset(seed=seed)
    policy.reset(n_envs=1)
    ret = 0.0
    while True:
        obs, reward, term, trunc, info = env.step(policy.act(obs, info))
        ret += reward
        if term or trunc:
            return ret


def test_oracle_matches_exhaustive_search_on_a_short_course():
    """Where the whole tree fits, the oracle is the optimum over its palette; its MPC
    alone (exact endgame off) is still at least the best constant drive."""
    env = gym.make("MilliGait-v1", course=SHORT, budget_s=2.0, obs_mode="privileged")
    cfg = env.unwrapped.config
    palette = dict(run_voltages=(60, 100), hop_voltages=(170,))
    oracle = PlanningOracle(cfg, **palette)
    mpc = PlanningOracle(cfg, exact_endgame_lanes=0, **palette)
    drives = np.c_[oracle.freqs, oracle.volts]
    assert oracle.n_drives ** round(2.0 / cfg.control_period_s) <= oracle.exact_endgame_lanes
    for seed in (0, 1):
        _, info = env.reset(seed=seed)
        best, _, values = exhaustive_search(cfg, info["privileged_state"], drives)
        constant = values[[k * (len(values) - 1) // (len(drives) - 1) for k in range(len(drives))]]
        assert _play(env, oracle, seed) == pytest.approx(best, abs=1e-9)
        assert _play(env, mpc, seed) >= constant.max() - 1e-9


def test_oracle_beats_every_baseline_and_fixed_drive_on_short_missions():
    kwargs = {"course": SHORT, "budget_speed_mps": (0.012, 0.03)}
    seeds = range(TUNING_SEED_BASE + 900, TUNING_SEED_BASE + 904)
    oracle = play(
        PlanningOracle(v1(obs_mode="privileged", **kwargs)),
        {**kwargs, "obs_mode": "privileged"},
        seeds,
    )
    for name in ("naive", "reactive", "planner"):
        other = play(make_policy(name, v1(**kwargs)), kwargs, seeds)
        assert oracle.mean_return >= other.mean_return, name
    fixed = play_constant([(216.4, 60), (216.4, 120), (11.7, 200)], kwargs, seeds)
    assert oracle.mean_return >= max(e.mean_return for e in fixed.values())


def test_tuner_writes_its_entry(tmp_path):
    res = tune(
        "reactive",
        {"robot": "biped", "course": SHORT},
        episodes=2,
        generations=1,
        population=2,
        validation_episodes=2,
        progress=False,
    )
    assert set(res.parameters) == set(REACTIVE_SPACE)
    assert isinstance(res.parameters["window_steps"], int)
    path = tmp_path / "tuned.json"
    write([res], "python -m milligym.agents.tune --test", path=path)
    data = json.loads(path.read_text())
    entry = data["reactive"]["biped"]["tracked"]["nominal"]
    assert entry["command"].startswith("python -m milligym.agents.tune")
    assert entry["validation_mean_return"] == pytest.approx(res.score)
    assert "search_mean_return" in entry
    cfg = v1(course=SHORT)
    assert tuned_parameters("reactive", cfg, path) == res.parameters
    assert tuned_entry("planner", cfg, path) is None
    with pytest.raises(ValueError, match="policy must be one of reactive, planner"):
        tune("oracle", {})
    with pytest.raises(ValueError, match="episodes must be an integer >= 1"):
        tune("reactive", {}, episodes=0)


def test_normalised_score_and_headroom():
    assert scores.normalized_score(50.0, 0.0, 100.0) == 0.5
    assert scores.headroom(100.0, 70.0, 0.0) == pytest.approx(0.3)
    o, f = np.array([100.0, 110.0, 90.0]), np.array([0.0, 10.0, -10.0])
    out = scores.normalized_score_ci(np.array([50.0, 60.0, 40.0]), f, o)
    assert out["value"] == pytest.approx(0.5) and out["ci_low"] <= 0.5 <= out["ci_high"]
    hr = scores.headroom_ci(o, {"a": o - 30, "b": o - 60}, f)
    assert hr["value"] == pytest.approx(0.3) and hr["best_hand_coded"] == "a"
    with pytest.raises(ValueError, match="returns must be a non-empty 1-D array"):
        scores.normalized_score_ci([], f, o)
    with pytest.raises(ValueError, match="equal lengths"):
        scores.normalized_score_ci(o[:2], f, o)


def test_fixed_grid_covers_the_whole_action_grid():
    drives = scores.fixed_grid(v1())
    assert len(drives) == 32 * 10 + 1  # 0 V once
    assert drives[:, 0].min() == pytest.approx(1.0) and drives[:, 0].max() == pytest.approx(400.0)
    assert drives[:, 1].max() == pytest.approx(200.0)


def test_standard_suite_is_every_robot_sensing_and_randomisation():
    assert len(STANDARD_SUITE) == 3 * 2 * 2
    keys = {
        (e.env_kwargs["robot"], e.env_kwargs["obs_mode"], e.env_kwargs["randomize"])
        for e in STANDARD_SUITE
    }
    assert len(keys) == 12
    assert all(e.seed_base == STANDARD_SEED_BASE for e in STANDARD_SUITE)
    assert STANDARD_SEED_BASE + STANDARD_SUITE[0].episodes <= TUNING_SEED_BASE
    assert all(e.oracle_kwargs["obs_mode"] == "privileged" for e in STANDARD_SUITE)
    noise_free = get_suite("standard-noise-free")
    assert all(e.env_kwargs["sensor_noise"] == 0.0 for e in noise_free)
    with pytest.raises(ValueError, match="unknown suite 'hard'"):
        get_suite("hard")
    legs = get_suite("leg-modules") + get_suite("leg-modules-noise-free")
    assert {e.env_kwargs["robot"] for e in legs} == set(LEG_MODULE_ROBOTS)
    assert not {e.env_kwargs["robot"] for e in STANDARD_SUITE} & set(LEG_MODULE_ROBOTS)
    assert len(legs) == 2 * 12 and sum(e.env_kwargs.get("sensor_noise") == 0.0 for e in legs) == 12
    with pytest.raises(ValueError, match="unknown v1 robot 'table2'"):
        standard_suite(robots=("table2",))


def test_snapshot_restore_continues_bit_for_bit():
    env = gym.make("MilliGait-v1", obs_mode="privileged", randomize=True)
    _, info = env.reset(seed=7)
    for _ in range(3):
        _, _, _, _, info = env.step(env.unwrapped.to_normalized(216.4, 100.0))
    snap = info["privileged_state"]
    task = env.unwrapped.task
    stats = task.sim.advance(216.4, 120.0, 0.5).copy()
    after = task.sim.com_position_m()
    from milligym.physics import BatchSimulator

    clone = BatchSimulator(
        ["biped"] * 3, None, max_segments=task.max_segments, max_surfaces=task.max_surfaces
    )
    clone.set_lane(0, robot=snap.robot, terrain=snap.terrain)
    clone.copy_lane(0, [1, 2])
    clone.restore([0, 1, 2], snap.state)
    assert clone.com_position_m()[0, 0] == snap.com_y_m
    out = clone.advance(216.4, 120.0, 0.5)
    np.testing.assert_array_equal(out[2], stats[0])
    np.testing.assert_array_equal(clone.com_position_m()[1], after[0])
    clone.copy_state([1], [0])
    np.testing.assert_array_equal(clone.snapshot(0).x, clone.snapshot(1).x)
    with pytest.raises(ValueError, match="state must hold x of shape"):
        clone.restore(0, snap.state._replace(x=snap.state.x[:3]))
