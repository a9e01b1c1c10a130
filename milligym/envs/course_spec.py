"""Random courses of ``MilliGait-v1``: barriers, rough stretches and surface patches.

A :class:`CourseSpec` is a frozen, validated description of the distributions;
:func:`draw_course` draws one :class:`~milligym.envs.course.Course` from a generator (the
env passes the reset seed's generator). Every feature is placed without overlap on the
course, in random order, with random gaps (a Dirichlet split of the free length, at
least ``min_gap_m`` each), so that the same spec gives courses with the features
anywhere. The course keeps the robot's calibrated surface as its ground
(``base_surface=None``); patches name their own material from
:data:`~milligym.envs.course.SURFACES`.

Each robot's spec (``milligym.envs.robot_tasks``) is chosen from that robot's measured
terrain response so that each feature changes which drive is best:

* **barriers** higher than the cheap run's foot clearance: a hop whose voltage grows with
  the height, or a more expensive high-voltage run that bounces over;
* **rough stretches** (random height steps of a few tens of micrometres): running slows
  and its energy per metre rises, hopping hardly changes;
* **patches** of another material (metal, carpet, rubber): running and hopping speeds
  change differently on each.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from milligym import _checks as check
from milligym.envs.course import SURFACES, Course, Obstacle, Patch, RoughStretch


def _range(name: str, value: object, low: float, high: float, unit: str) -> tuple[float, float]:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}")
    lo = check.in_range(f"{name}[0]", value[0], low, high, unit)
    hi = check.in_range(f"{name}[1]", value[1], low, high, unit)
    if hi < lo:
        raise ValueError(f"{name} must satisfy low <= high, got {value!r}")
    return lo, hi


def _count(name: str, value: object) -> tuple[int, int]:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ValueError(f"{name} must be a (min, max) pair of integers, got {value!r}")
    lo = check.integer(f"{name}[0]", value[0], 0, 64)
    hi = check.integer(f"{name}[1]", value[1], 0, 64)
    if hi < lo:
        raise ValueError(f"{name} must satisfy min <= max, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class CourseSpec:
    """Distributions of a v1 random course (uniform draws; SI units).

    Attributes:
        goal_m: course length D, the distance to the goal line (m).
        barriers: (min, max) number of barriers.
        barrier_height_m: barrier heights (m).
        barrier_width_m: barrier depths along the course (m).
        rough_stretches: (min, max) number of rough stretches.
        rough_length_m: length of each rough stretch (m).
        rough_sd_m: standard deviation of the height steps inside a stretch (m).
        rough_step_m: spacing of the height steps (m).
        patches: (min, max) number of surface patches.
        patch_length_m: length of each patch (m).
        patch_surfaces: names of the materials a patch is drawn from (``SURFACES``).
        start_clear_m: nothing in the first metres (the robot starts on clean ground).
        end_clear_m: nothing in the last metres before the goal.
        min_gap_m: smallest free gap between features (m).
    """

    goal_m: tuple[float, float] = (0.30, 0.45)
    barriers: tuple[int, int] = (0, 3)
    barrier_height_m: tuple[float, float] = (0.3e-3, 1.3e-3)
    barrier_width_m: tuple[float, float] = (1e-3, 3e-3)
    rough_stretches: tuple[int, int] = (0, 2)
    rough_length_m: tuple[float, float] = (0.03, 0.08)
    rough_sd_m: tuple[float, float] = (30e-6, 100e-6)
    rough_step_m: float = 0.8e-3
    patches: tuple[int, int] = (0, 2)
    patch_length_m: tuple[float, float] = (0.02, 0.06)
    patch_surfaces: tuple[str, ...] = ("metal", "carpet", "rubber")
    start_clear_m: float = 0.02
    end_clear_m: float = 0.01
    min_gap_m: float = 0.01

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "goal_m", _range("goal_m", self.goal_m, 1e-3, 100.0, "m"))
        set_(self, "barriers", _count("barriers", self.barriers))
        set_(
            self,
            "barrier_height_m",
            _range("barrier_height_m", self.barrier_height_m, 1e-6, 0.05, "m"),
        )
        set_(
            self, "barrier_width_m", _range("barrier_width_m", self.barrier_width_m, 1e-4, 0.1, "m")
        )
        set_(self, "rough_stretches", _count("rough_stretches", self.rough_stretches))
        set_(
            self, "rough_length_m", _range("rough_length_m", self.rough_length_m, 1e-3, 100.0, "m")
        )
        set_(self, "rough_sd_m", _range("rough_sd_m", self.rough_sd_m, 0.0, 1e-3, "m"))
        check.in_range("rough_step_m", self.rough_step_m, 1e-4, 0.05, "m")
        set_(self, "patches", _count("patches", self.patches))
        set_(
            self, "patch_length_m", _range("patch_length_m", self.patch_length_m, 1e-3, 100.0, "m")
        )
        surfaces = tuple(self.patch_surfaces)
        if self.patches[1] > 0 and not surfaces:
            raise ValueError("patch_surfaces must name at least one surface when patches > 0")
        for name in surfaces:
            check.choice("patch_surfaces", name, tuple(SURFACES))
        set_(self, "patch_surfaces", surfaces)
        for name in ("start_clear_m", "end_clear_m", "min_gap_m"):
            check.non_negative(name, getattr(self, name), "m")
        needed = self.max_feature_length_m()
        room = self.goal_m[0] - self.start_clear_m - self.end_clear_m
        if needed > room:
            raise ValueError(
                f"the largest draw of features needs {needed * 1e3:.1f} mm (with gaps of "
                f"min_gap_m) but the shortest course has {room * 1e3:.1f} mm between "
                "start_clear_m and end_clear_m; allowed: fewer or shorter features, or a "
                "longer goal_m"
            )

    def max_features(self) -> int:
        return self.barriers[1] + self.rough_stretches[1] + self.patches[1]

    def max_feature_length_m(self) -> float:
        """Length (m) the largest draw of features takes, gaps included."""
        total = (
            self.barriers[1] * self.barrier_width_m[1]
            + self.rough_stretches[1] * self.rough_length_m[1]
            + self.patches[1] * self.patch_length_m[1]
        )
        return total + (self.max_features() + 1) * self.min_gap_m

    def max_segments(self, length_beyond_goal_m: float = 0.05) -> int:
        """An upper bound on the terrain segments of a drawn course."""
        steps = self.rough_stretches[1] * (int(self.rough_length_m[1] / self.rough_step_m) + 2)
        return steps + 2 * self.max_features() + 8

    def replace(self, **changes: object) -> CourseSpec:
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return CourseSpec(**values)


def draw_course(rng: np.random.Generator, spec: CourseSpec) -> Course:
    """A course drawn from ``rng`` by ``spec`` (see the module docstring)."""
    goal = float(rng.uniform(*spec.goal_m))
    features: list[tuple[str, float, object]] = []
    for _ in range(int(rng.integers(spec.barriers[0], spec.barriers[1] + 1))):
        height = float(rng.uniform(*spec.barrier_height_m))
        width = float(rng.uniform(*spec.barrier_width_m))
        features.append(("barrier", width, height))
    for _ in range(int(rng.integers(spec.rough_stretches[0], spec.rough_stretches[1] + 1))):
        length = float(rng.uniform(*spec.rough_length_m))
        features.append(("rough", length, float(rng.uniform(*spec.rough_sd_m))))
    for _ in range(int(rng.integers(spec.patches[0], spec.patches[1] + 1))):
        length = float(rng.uniform(*spec.patch_length_m))
        name = spec.patch_surfaces[int(rng.integers(len(spec.patch_surfaces)))]
        features.append(("patch", length, name))
    order = rng.permutation(len(features))
    span = goal - spec.start_clear_m - spec.end_clear_m
    free = span - sum(f[1] for f in features) - (len(features) + 1) * spec.min_gap_m
    gaps = rng.dirichlet(np.ones(len(features) + 1)) * max(free, 0.0) + spec.min_gap_m
    y = spec.start_clear_m + float(gaps[0])
    obstacles: list[Obstacle] = []
    rough: list[RoughStretch] = []
    patches: list[Patch] = []
    for k, index in enumerate(order):
        kind, length, value = features[int(index)]
        if kind == "barrier":
            obstacles.append(Obstacle(y, value, length))
        elif kind == "rough":
            rough.append(RoughStretch(y, length, value, spec.rough_step_m))
        else:
            patches.append(Patch(y, length, SURFACES[value]))
        y += length + float(gaps[k + 1])
    return Course(
        name="random-v1",
        goal_m=goal,
        obstacles=tuple(obstacles),
        patches=tuple(patches),
        base_surface=None,
        rough=tuple(rough),
    )
