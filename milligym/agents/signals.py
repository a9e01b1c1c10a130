"""What the hand-coded v1 baselines read from an observation, in every sensing mode.

A hand-coded policy needs two things the modes provide differently:

* the **mission**: goal distance, budget and clock (every mode observes them);
* a **progress signal**, the fraction of the expected progress the robot made:
  ``tracked`` (and ``privileged``, whose tracked columns it uses, never the privileged
  ones): the camera displacement over the expected displacement of the drive that
  produced it (the camera is one period late, so that is the drive of two calls ago);
  ``onboard``: ``1 - backward_impact_fraction / backward_reference`` (impacts against a
  face mean the foot is blocked; no position is sensed).

:func:`flat_menu` measures the nominal robot's speed and energy per metre on its own flat
ground for a set of drives - what a lab would measure once on its robot (the gait map's
way: fabrication realisations, a transient, a window); a drive that tumbled any of the
realisations is marked, and costs infinitely much per metre.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator
from milligym.physics.metrics import window_schedule
from milligym.physics.presets import get_robot

MENU_SEEDS = 8
MENU_WINDOW_S = 2.0


@dataclass(frozen=True)
class Menu:
    """Drives and what they achieve on flat ground (arrays, SI units)."""

    frequency_hz: np.ndarray
    voltage_v: np.ndarray
    speed_mps: np.ndarray
    energy_per_m_j: np.ndarray  # inf: no progress, or a drive that tumbled a realisation
    tumbled: np.ndarray  # a realisation tumbled (leg-module robots; symmetric ones never)

    def index(self, frequency_hz: float, voltage_v: float) -> int:
        d = np.abs(np.log(self.frequency_hz / frequency_hz)) + np.abs(self.voltage_v - voltage_v)
        return int(np.argmin(d))


@lru_cache(maxsize=64)
def _menu(robot_name: str, drives: tuple[tuple[float, float], ...]) -> Menu:
    robot = get_robot(robot_name)
    realisations = [robot.with_spread(s) for s in range(MENU_SEEDS)]
    f = np.repeat([d[0] for d in drives], MENU_SEEDS)
    v = np.repeat([d[1] for d in drives], MENU_SEEDS)
    sim = BatchSimulator(realisations * len(drives), None)
    transient, window = window_schedule(f, MENU_WINDOW_S)
    sim.advance(f, v, transient, check=False)
    stats = sim.advance(f, v, window, check=False).copy()
    ok = sim.status == K.OK
    progress = np.where(ok, stats[:, K.S_PROGRESS], 0.0).reshape(len(drives), MENU_SEEDS)
    energy = np.where(ok, stats[:, K.S_ENERGY], 0.0).reshape(len(drives), MENU_SEEDS)
    duration = window.reshape(len(drives), MENU_SEEDS)
    speed = np.maximum(progress.sum(axis=1) / duration.sum(axis=1), 1e-5)
    per_m = energy.sum(axis=1) / np.maximum(progress.sum(axis=1), 1e-9)
    # a drive that tumbled any realisation fails missions: no policy should travel on it
    tumbled = sim.tumbled().reshape(len(drives), MENU_SEEDS).any(axis=1)
    return Menu(
        frequency_hz=np.array([d[0] for d in drives]),
        voltage_v=np.array([d[1] for d in drives]),
        speed_mps=speed,
        energy_per_m_j=np.where((per_m > 0) & ~tumbled, per_m, np.inf),
        tumbled=tumbled,
    )


def flat_menu(robot_name: str, drives) -> Menu:
    """The nominal robot's flat-ground :class:`Menu` of ``drives`` ((f Hz, V) pairs)."""
    return _menu(robot_name, tuple((float(f), float(v)) for f, v in drives))


class Reader:
    """Column access and the progress signal for one v1 configuration."""

    def __init__(self, config, backward_reference: float = 0.3) -> None:
        if config.version != "v1":
            raise ValueError(f"Reader reads MilliGait-v1 observations, got {config.version!r}")
        self.names = config.obs_names
        self.mode = config.obs_mode
        self.period = config.control_period_s
        self.backward_reference = float(backward_reference)
        self._col = {name: k for k, name in enumerate(self.names)}

    def __call__(self, obs: np.ndarray, name: str) -> np.ndarray:
        return obs[:, self._col[name]]

    @property
    def has_camera(self) -> bool:
        return "camera_position_mm" in self._col

    def progress_fraction(self, obs: np.ndarray, expected_mm: np.ndarray) -> np.ndarray:
        """Progress made over progress expected, per lane (1: as expected, 0: blocked);
        ``expected_mm`` is the expected displacement the signal refers to."""
        if self.has_camera:
            return self(obs, "camera_progress_mm") / np.maximum(expected_mm, 1e-6)
        backward = self(obs, "backward_impact_fraction")
        return 1.0 - backward / self.backward_reference
