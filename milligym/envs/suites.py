"""Benchmark suites of ``MilliGait-v1`` as data.

A suite is a tuple of :class:`SuiteEntry`: env keyword arguments (for ``gymnasium.make``
/ :class:`~milligym.envs.task.TaskConfig`, version v1) and the held-out seeds its episodes
use (one episode per seed; every policy plays the same seeds). The **standard suite**
covers every robot x tracked and onboard sensing x domain randomisation off and on, on
courses, robots and missions drawn from the held-out seeds ``STANDARD_SEED_BASE + k``
(the evaluation's held-out range, disjoint from training's and tuning's seeds).

The oracle of an entry runs on ``entry.oracle_kwargs`` (the same task with
``obs_mode="privileged"``); the episodes - course, robot realisation, mission - depend on
the seed only, not on the sensing mode or the noise, so an entry's oracle and fixed-drive
episodes are shared by its tracked and onboard variants.

The **leg-modules suite** (and its noise-free twin) is the same for the leg-module robots
(``LEG_MODULE_ROBOTS``), whose v1 tasks are level courses only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from milligym.envs.robot_tasks import LEG_MODULE_ROBOTS, ROBOT_TASKS, V1_ROBOTS
from milligym.envs.sensing import privileged_kwargs

#: first held-out seed of the standard suite (= milligym.evaluation.HELD_OUT_SEED_BASE)
STANDARD_SEED_BASE = 1_000_000
#: episodes per entry of the standard suite
STANDARD_EPISODES = 64
SENSING_MODES = ("tracked", "onboard")


@dataclass(frozen=True)
class SuiteEntry:
    """One suite course: ``env_kwargs`` and ``episodes`` seeds from ``seed_base``."""

    name: str
    env_kwargs: dict = field(hash=False)
    seed_base: int = STANDARD_SEED_BASE
    episodes: int = STANDARD_EPISODES

    @property
    def seeds(self) -> range:
        return range(self.seed_base, self.seed_base + self.episodes)

    @property
    def oracle_kwargs(self) -> dict:
        """The same task with the privileged observation (for the planning oracle)."""
        return privileged_kwargs(self.env_kwargs)

    @property
    def dynamics_key(self) -> tuple:
        """Entries with equal keys have identical episodes whatever the policy senses."""
        kw = self.env_kwargs
        return (kw["robot"], bool(kw.get("randomize", False)), self.seed_base, self.episodes)


def standard_suite(
    episodes: int = STANDARD_EPISODES,
    sensor_noise: float | None = None,
    robots: tuple[str, ...] = V1_ROBOTS,
    seed_base: int = STANDARD_SEED_BASE,
) -> tuple[SuiteEntry, ...]:
    """Every robot x ``tracked``/``onboard`` x randomisation off/on (see module docstring).

    ``sensor_noise=None`` keeps v1's default noise; ``0.0`` gives the noise-free variant.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes!r}")
    for robot in robots:
        if robot not in ROBOT_TASKS:
            raise ValueError(f"unknown v1 robot {robot!r}; allowed: {', '.join(ROBOT_TASKS)}")
    entries = []
    for robot in robots:
        for mode in SENSING_MODES:
            for randomize in (False, True):
                kwargs = {"version": "v1", "robot": robot, "obs_mode": mode, "randomize": randomize}
                suffix = ""
                if sensor_noise is not None:
                    kwargs["sensor_noise"] = float(sensor_noise)
                    suffix = f"/noise={sensor_noise:g}"
                name = f"{robot}/{mode}/{'randomized' if randomize else 'nominal'}{suffix}"
                entries.append(SuiteEntry(name, kwargs, seed_base, episodes))
    return tuple(entries)


#: the standard suite (v1's default sensor noise) and its noise-free variant
STANDARD_SUITE = standard_suite()
STANDARD_SUITE_NOISE_FREE = standard_suite(sensor_noise=0.0)
#: the leg-module robots on level ground (not in the standard suite: see robot_tasks)
LEG_MODULE_SUITE = standard_suite(robots=LEG_MODULE_ROBOTS)
LEG_MODULE_SUITE_NOISE_FREE = standard_suite(robots=LEG_MODULE_ROBOTS, sensor_noise=0.0)
SUITES = {
    "standard": STANDARD_SUITE,
    "standard-noise-free": STANDARD_SUITE_NOISE_FREE,
    "leg-modules": LEG_MODULE_SUITE,
    "leg-modules-noise-free": LEG_MODULE_SUITE_NOISE_FREE,
}


def get_suite(name: str) -> tuple[SuiteEntry, ...]:
    """A suite by name (``ValueError`` naming the allowed ones otherwise)."""
    if name not in SUITES:
        raise ValueError(f"unknown suite {name!r}; allowed: {', '.join(SUITES)}")
    return SUITES[name]
