"""The gait palette: every drive on the robot's own running or hopping frequency."""

import numpy as np
import pytest

from milligym.agents.palette import HOP_VOLTAGES, RUN_VOLTAGES, GaitPalette
from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.task import TaskConfig


def _config(**kw):
    return TaskConfig(version="v1", **kw).resolved()


@pytest.mark.parametrize("robot", ["biped", "quadruped", "hexapod"])
def test_palette_drives_sit_on_the_gait_map_optimum_frequencies(robot):
    cfg = _config(robot=robot)
    palette = GaitPalette.of(cfg)
    best = optimal_excitations(cfg.robot.name, cfg.robot)
    assert palette.size == len(RUN_VOLTAGES) + len(HOP_VOLTAGES)
    assert np.all(palette.frequency_hz[: palette.n_run] == best["running"][0])
    assert np.all(palette.frequency_hz[palette.n_run :] == best["hopping"][0])
    assert palette.voltage_v[0] == 0.0  # index 0 stands still


def test_to_action_decodes_to_the_palette_drive_and_nearest_inverts_it():
    cfg = _config()
    palette = GaitPalette.of(cfg)
    idx = np.arange(palette.size)
    actions = palette.to_action(idx)
    freq, volt = palette.action_map.decode(actions.astype(float))
    np.testing.assert_allclose(freq, palette.frequency_hz, rtol=1e-5)
    np.testing.assert_allclose(volt, palette.voltage_v, atol=1e-4)
    assert np.array_equal(palette.nearest(actions), idx)


def test_nearest_projects_a_tuned_drive_to_its_gait_and_voltage():
    cfg = _config()
    palette = GaitPalette.of(cfg)
    best = optimal_excitations(cfg.robot.name, cfg.robot)
    f_run, f_hop = best["running"][0], best["hopping"][0]
    actions = palette.action_map.encode(
        np.array([f_run, f_hop, f_hop, 214.2, 30.0]), np.array([130.8, 188.6, 2.0, 148.1, 104.0])
    )
    k = palette.nearest(actions)
    assert palette.voltage_v[k].tolist() == [130.0, 190.0, 0.0, 150.0, 100.0]
    assert (k < palette.n_run).tolist() == [True, False, True, True, False]


def test_bad_indices_and_ranges_are_refused():
    cfg = _config()
    palette = GaitPalette.of(cfg)
    with pytest.raises(ValueError, match=r"palette index 32 out of range 0..31"):
        palette.to_action([0, 32])
    with pytest.raises(ValueError, match="action_palette must be one of gaits"):
        GaitPalette.of(cfg, "grid")
    narrow = _config(voltage_range_v=(0.0, 80.0))
    small = GaitPalette.of(narrow)
    assert small.size == 9 and small.n_run == 9  # 0-80 V runs, no hop fits the range
    assert np.all(small.nearest(small.to_action(np.arange(9))) == np.arange(9))
