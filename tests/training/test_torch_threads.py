"""``--torch-threads``: recorded, checked, and held against the simulator's OpenMP pool."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from milligym.training.args import parse_args  # noqa: E402
from milligym.training.config import resolve  # noqa: E402
from milligym.training.torch_threads import HoldTorchThreads, apply  # noqa: E402


@pytest.fixture
def restore_torch_threads():
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def test_torch_threads_are_recorded_and_checked():
    assert resolve(parse_args(["--torch-threads", "1"]))["torch_threads"] == 1
    assert resolve(parse_args([]))["torch_threads"] is None  # torch's own default
    with pytest.raises(ValueError, match="--torch-threads must be a positive integer, got 0"):
        resolve(parse_args(["--torch-threads", "0"]))


def test_held_threads_survive_the_kernels_parallel_launches(restore_torch_threads):
    import gymnasium as gym

    from milligym.envs.sb3 import MilliGaitSB3VecEnv

    adapter = MilliGaitSB3VecEnv(num_envs=4, **gym.spec("MilliGait-v1").kwargs)
    venv = HoldTorchThreads(adapter, 1)
    assert torch.get_num_threads() == 1
    venv.reset()
    for _ in range(3):
        venv.step(np.tile([0.7, 0.5], (4, 1)))
        assert torch.get_num_threads() == 1
    venv.close()


def test_apply_none_leaves_torch_alone(restore_torch_threads):
    torch.set_num_threads(1)
    apply(None)
    assert torch.get_num_threads() == 1
