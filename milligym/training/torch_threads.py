"""torch's CPU thread count, held against the simulator's OpenMP thread pool.

numba's ``omp`` threading layer and the CPU build of torch share one OpenMP runtime
(libgomp), and a parallel kernel launch can set the runtime's thread count back to
numba's (measured: ``torch.set_num_threads(1)``, one ``MilliGait-v1`` vector step,
``torch.get_num_threads()`` is 2 again). A run that asks for ``n`` torch threads therefore
re-applies them after every vector-env step (:class:`HoldTorchThreads`) and after the
warm start's demonstrations (:func:`apply`). Cost (measured, this 2-core machine): 0.5 us
when the count already holds, about 2 us per ``torch.set_num_threads`` when it does not -
nothing next to a vector step (about 10 ms for 16 lanes).
"""

from __future__ import annotations

from stable_baselines3.common.vec_env import VecEnvWrapper


def apply(threads: int | None) -> None:
    """Set torch's intra-op CPU threads (``None``: leave torch's own setting)."""
    if threads is None:
        return
    import torch

    if torch.get_num_threads() != threads:
        torch.set_num_threads(int(threads))


def current() -> int:
    """torch's intra-op CPU threads now."""
    import torch

    return int(torch.get_num_threads())


class HoldTorchThreads(VecEnvWrapper):
    """Re-apply ``threads`` torch threads after each ``reset`` and ``step`` of ``venv``
    (whose kernel may have reset them), so policy inference and the update run with them."""

    def __init__(self, venv, threads: int):
        super().__init__(venv)
        self.threads = int(threads)
        apply(self.threads)

    def reset(self):
        obs = self.venv.reset()
        apply(self.threads)
        return obs

    def step_wait(self):
        out = self.venv.step_wait()
        apply(self.threads)
        return out
