"""How a simulation reports trouble, shared by both batch simulators: the kernels' status
codes in words, :class:`SimulationError`, and the check of a drive before it runs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from milligym.physics import kernels as K
from milligym.physics.robot import Robot

MAX_FREQUENCY_HZ = 1e5
MAX_DURATION_S = 1e5

#: the kernels' error codes in words
STATUS_TEXT = {
    K.ERR_EVENT_CAP: "event cap reached inside one half period (contact chattering)",
    K.ERR_ROOT: "event root search did not converge",
    K.ERR_NONFINITE: "state became non-finite",
    K.ERR_CONSISTENCY: "contact mode could not be resolved at an instant (Painleve-type)",
    K.ERR_PHASE: "entered a contact phase that the surface does not allow",
}


class SimulationError(RuntimeError):
    """The simulation could not continue; ``state`` holds the lane state that caused it."""

    def __init__(self, message: str, state: dict[str, object]):
        super().__init__(f"{message}; state: {state}")
        self.message = message
        self.state = state

    def __reduce__(self):
        # picklable with its two arguments (a Ray task's error travels pickled)
        return (type(self), (self.message, self.state))


def check_drive(
    robots: Sequence[Robot],
    frequency_hz: np.ndarray,
    voltage_v: np.ndarray,
    duration_s: np.ndarray,
) -> None:
    """Raise ``ValueError`` naming the first bad lane value (arrays: one entry per lane)."""
    for name, arr, low, high, unit in (
        ("frequency_hz", frequency_hz, 0.0, MAX_FREQUENCY_HZ, "Hz"),
        ("duration_s", duration_s, 0.0, MAX_DURATION_S, "s"),
    ):
        bad = ~np.isfinite(arr) | (arr <= low) | (arr > high)
        if np.any(bad):
            lane = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{name}[{lane}] must be in ({low:g}, {high:g}] {unit}, got {arr[lane]!r}"
            )
    v_max = np.array([r.max_voltage_v for r in robots])
    bad = ~np.isfinite(voltage_v) | (voltage_v < 0.0) | (voltage_v > v_max)
    if np.any(bad):
        lane = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"voltage_v[{lane}] must be in [0, {v_max[lane]:g}] V "
            f"(robot {robots[lane].name!r}), got {voltage_v[lane]!r}"
        )
