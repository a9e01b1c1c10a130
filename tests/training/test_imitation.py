"""The warm start: demonstrations on training seeds, primed normalisation, cloning."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.running_mean_std import RunningMeanStd  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

from milligym import seeds  # noqa: E402
from milligym.agents.palette import GaitPalette  # noqa: E402
from milligym.envs.sb3 import MilliGaitSB3VecEnv  # noqa: E402
from milligym.envs.task import TaskConfig  # noqa: E402
from milligym.training import grid as action_sets  # noqa: E402
from milligym.training.imitation import (  # noqa: E402
    clone,
    collect,
    discounted,
    merged,
    prime_normalization,
    relabel,
)

KWARGS = {"version": "v1", "robot": "biped", "randomize": True, "on_simulation_error": "truncate"}


def test_demonstration_seeds_lie_in_the_training_block_above_every_lane():
    first = seeds.demonstration_seed(3, 0)
    assert first > seeds.training_seed(3, seeds.DEMONSTRATION_OFFSET - 1)
    assert seeds.demonstration_seed(3, seeds.DEMONSTRATION_OFFSET - 1) < seeds.training_seed(4)
    assert first >= seeds.TRAIN_SEED_BASE > seeds.TUNING_SEED_BASE
    with pytest.raises(ValueError, match="episode must be in 0.."):
        seeds.demonstration_seed(0, seeds.DEMONSTRATION_OFFSET)


def test_discounted_returns_restart_at_episode_ends():
    r = np.array([1.0, 2.0, 3.0, 10.0, 20.0])
    ends = np.array([False, False, True, False, True])
    out = discounted(r, ends, 0.5)
    np.testing.assert_allclose(out, [1 + 0.5 * 2 + 0.25 * 3, 2 + 0.5 * 3, 3, 10 + 0.5 * 20, 20])


class _Demos:
    def __init__(self, rng):
        self.obs = rng.normal(size=(50, 3)).astype(np.float32)
        self.rewards = rng.normal(size=50)
        self.episode_end = np.zeros(50, dtype=bool)
        self.episode_end[[9, 30, 49]] = True


def test_primed_statistics_equal_what_vecnormalize_accumulates_step_by_step():
    demos = _Demos(np.random.default_rng(0))
    gamma = 0.9

    class _Norm:
        obs_rms = RunningMeanStd(shape=(3,))
        ret_rms = RunningMeanStd(shape=())

    prime_normalization(_Norm, demos, gamma)
    obs_rms, ret_rms, returns = RunningMeanStd(shape=(3,)), RunningMeanStd(shape=()), 0.0
    for k in range(50):  # VecNormalize.step_wait, one lane
        obs_rms.update(demos.obs[k : k + 1].astype(np.float64))
        returns = returns * gamma + demos.rewards[k]
        ret_rms.update(np.array([returns]))
        if demos.episode_end[k]:
            returns = 0.0
    np.testing.assert_allclose(_Norm.obs_rms.mean, obs_rms.mean, rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(_Norm.obs_rms.var, obs_rms.var, rtol=1e-3)
    np.testing.assert_allclose(_Norm.ret_rms.var, ret_rms.var, rtol=1e-3)


@pytest.fixture(scope="module")
def demos():
    cfg = TaskConfig(**KWARGS).resolved()
    palette = GaitPalette.of(cfg)
    seeds_ = [seeds.demonstration_seed(0, k) for k in range(64)]
    return cfg, palette, collect("planner", cfg, KWARGS, palette, seeds_)


def test_demonstrations_are_whole_episodes_on_the_palette(demos):
    _, palette, d = demos
    assert d.episode_end.sum() == 64 == len(d.episode_returns)
    assert 0 <= d.actions.min() and d.actions.max() < palette.size
    starts = np.r_[0, np.flatnonzero(d.episode_end)[:-1] + 1]
    np.testing.assert_allclose(np.add.reduceat(d.rewards, starts), d.episode_returns, rtol=1e-9)
    assert d.success.mean() > 0.5  # the tuned planner arrives in most missions


def _palette_model(cfg):
    """A small PPO on the gait palette, and its normalised training lanes."""
    venv = MilliGaitSB3VecEnv(num_envs=2, seed=seeds.training_seed(0), **KWARGS)
    venv = VecNormalize(
        action_sets.wrap(venv, *action_sets.discrete_actions({"action_palette": "gaits"}, cfg))
    )
    return PPO("MlpPolicy", venv, seed=0, n_steps=16, batch_size=32, device="cpu"), venv


def test_cloning_learns_the_teachers_choices(demos):
    cfg, palette, d = demos
    model, venv = _palette_model(cfg)
    before = clone(model, venv, d, epochs=0, seed=0)
    prime_normalization(venv, d, model.gamma)
    after = clone(model, venv, d, epochs=100, seed=0)
    majority = np.bincount(d.actions).max() / len(d.actions)
    assert before["accuracy"] < majority
    assert after["accuracy"] > max(0.6, majority + 0.1), (after, majority)
    assert after["cross_entropy"] < 0.5 * before["cross_entropy"]


def test_the_oracle_teaches_from_the_tracked_part_of_what_it_saw():
    cfg = TaskConfig(**KWARGS).resolved()
    palette = GaitPalette.of(cfg)
    seeds_ = [seeds.demonstration_seed(0, k) for k in range(4)]
    d = collect("oracle", cfg, KWARGS, palette, seeds_)
    tracked = MilliGaitSB3VecEnv(num_envs=1, seed=0, **KWARGS)
    assert d.obs.shape[1] == tracked.observation_space.shape[0]
    assert d.episode_end.sum() == 4 and 0 <= d.actions.min() and d.actions.max() < palette.size
    # the first observation of each episode is the tracked env's reset observation
    from milligym.envs.vector import MilliGaitVectorEnv

    first = np.r_[0, np.flatnonzero(d.episode_end)[:-1] + 1]
    obs, _ = MilliGaitVectorEnv(num_envs=4, **KWARGS).reset(seed=seeds_)
    np.testing.assert_array_equal(d.obs[first], obs)


def test_a_privileged_student_of_the_oracle_records_all_it_saw():
    kwargs = {**KWARGS, "obs_mode": "privileged"}
    cfg = TaskConfig(**kwargs).resolved()
    seeds_ = [seeds.demonstration_seed(0, k) for k in range(2)]
    d = collect("oracle", cfg, kwargs, GaitPalette.of(cfg), seeds_)
    from milligym.envs.vector import MilliGaitVectorEnv

    obs, _ = MilliGaitVectorEnv(num_envs=2, **kwargs).reset(seed=seeds_)
    first = np.r_[0, np.flatnonzero(d.episode_end)[:-1] + 1]
    np.testing.assert_array_equal(d.obs[first], obs)


def test_dagger_labels_the_students_states_with_the_oracles_drives(demos):
    from milligym.agents.registry import make_policy
    from milligym.envs.sensing import privileged_kwargs
    from milligym.envs.vector import MilliGaitVectorEnv

    cfg, palette, d = demos
    model, venv = _palette_model(cfg)
    prime_normalization(venv, d, model.gamma)
    clone(model, venv, d, epochs=5, seed=0)
    seeds_ = [seeds.demonstration_seed(0, 100 + k) for k in range(3)]
    student = relabel(model, venv, cfg, KWARGS, palette, seeds_)
    assert student.episode_end.sum() == 3 and len(student.obs) == len(student.actions)
    # replay: the student's own greedy drives reach the recorded states, and at each the
    # label is what the oracle plays there
    privileged = privileged_kwargs(KWARGS)
    env = MilliGaitVectorEnv(num_envs=1, **privileged)
    oracle = make_policy("oracle", TaskConfig(**privileged).resolved())
    starts = np.r_[0, np.flatnonzero(student.episode_end)[:-1] + 1]
    obs, info = env.reset(seed=[seeds_[0]])
    oracle.reset(n_envs=1)
    for k in range(starts[1]):
        np.testing.assert_array_equal(obs[0, : student.obs.shape[1]], student.obs[k])
        assert palette.nearest(oracle.act(obs, info))[0] == student.actions[k]
        chosen, _ = model.predict(venv.normalize_obs(student.obs[k : k + 1]), deterministic=True)
        obs, _, _, _, info = env.step(palette.to_action(chosen))
    both = merged(d, student)
    assert len(both.obs) == len(d.obs) + len(student.obs)
    assert both.episode_end.sum() == 64 + 3


@pytest.mark.parametrize(
    ("teacher", "obs_mode", "message"),
    [
        ("oracle", "onboard", "needs obs_mode='tracked' or 'privileged', got 'onboard'"),
        ("bogus", "tracked", "must be one of reactive, planner, oracle, got 'bogus'"),
    ],
)
def test_a_teacher_that_cannot_teach_the_student_is_refused(teacher, obs_mode, message):
    from milligym.training.imitation import check_teacher

    with pytest.raises(ValueError, match=message):
        check_teacher(teacher, obs_mode)
