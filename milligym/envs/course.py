"""Courses: a start, a goal distance, obstacles and surface patches along y.

A :class:`Course` is plain data that a user can build; :meth:`Course.terrain` turns it
into the piecewise-flat :class:`~milligym.physics.Terrain` the kernel simulates, so
obstacles act physically: a foot moving into a face below its top is stopped by an
impact, and clearing a barrier needs the foot above its top. Positions are measured
from the robot's starting foot position (y = 0).

Named courses (see ``docs/environment.md`` for how the heights were chosen):

========== ================================================================
``flat``      600 mm of wood, nothing in the way
``obstacles`` (default) 600 mm of wood, two 0.7 mm barriers (2 mm wide) at
              150 and 400 mm
``rough``     600 mm of wood with 15 um (sd) random height steps every 0.8 mm
``mixed``     a 0.7 mm barrier at 150 mm, a 0.5 mm step up at 300 mm and back down
              at 340 mm, a metal patch from 420 to 480 mm, 10 um roughness
``random``    drawn from the reset seed (distributions in :func:`random_course`)
========== ================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from milligym import _checks as check
from milligym.physics.terrain import Surface, Terrain

WOOD = Surface(cor=0.588, friction=0.27, name="wood")
METAL = Surface(cor=0.70, friction=0.20, name="metal")
#: a soft, grippy floor covering (felt, carpet): little rebound, high friction
CARPET = Surface(cor=0.20, friction=1.0, name="carpet")
#: a hard, grippy surface (rubber mat): the calibration CoR, high friction
RUBBER = Surface(cor=0.588, friction=0.80, name="rubber")
SURFACES = {"wood": WOOD, "metal": METAL, "carpet": CARPET, "rubber": RUBBER}


@dataclass(frozen=True)
class Obstacle:
    """A barrier (``width_m`` > 0) or a step (``width_m`` = None; stays up/down).

    Attributes:
        position_m: y of the obstacle's leading face (m).
        height_m: barrier height or step rise (m); a negative step is a drop.
        width_m: barrier depth along y (m), or ``None`` for a step.
    """

    position_m: float
    height_m: float
    width_m: float | None = 2e-3

    def __post_init__(self) -> None:
        check.real_number("position_m", self.position_m)
        height = check.real_number("height_m", self.height_m)
        if self.width_m is not None:
            check.positive("width_m", self.width_m, "m")
            if height <= 0.0:
                raise ValueError(f"a barrier needs height_m > 0, got {height!r}")
        if abs(height) > 0.05:
            raise ValueError(f"height_m must be within +/-50 mm, got {height!r}")

    @property
    def is_step(self) -> bool:
        return self.width_m is None


@dataclass(frozen=True)
class Patch:
    """A stretch of ground made of ``surface`` from ``start_m`` for ``length_m``."""

    start_m: float
    length_m: float
    surface: Surface

    def __post_init__(self) -> None:
        check.real_number("start_m", self.start_m)
        check.positive("length_m", self.length_m, "m")
        if not isinstance(self.surface, Surface):
            raise TypeError(f"surface must be a Surface, got {self.surface!r}")


@dataclass(frozen=True)
class RoughStretch:
    """Random height steps of standard deviation ``sd_m`` every ``step_m`` on
    ``[start_m, start_m + length_m)`` (the rest of the course keeps its own roughness)."""

    start_m: float
    length_m: float
    sd_m: float
    step_m: float = 0.8e-3

    def __post_init__(self) -> None:
        check.non_negative("start_m", self.start_m, "m")
        check.positive("length_m", self.length_m, "m")
        check.in_range("sd_m", self.sd_m, 0.0, 1e-3, "m")
        check.in_range("step_m", self.step_m, 1e-4, 0.05, "m")

    @property
    def end_m(self) -> float:
        return self.start_m + self.length_m

    def contains(self, y_m: float) -> bool:
        return self.start_m <= y_m < self.end_m


@dataclass(frozen=True)
class Course:
    """A 1-D course (SI units, y from the robot's starting foot position).

    Attributes:
        name: label.
        goal_m: distance of the goal line from the start (m); the episode terminates
            when the robot's CoM crosses it.
        obstacles: barriers and steps.
        patches: surface patches (the rest is ``base_surface``).
        base_surface: ground material; ``None`` uses the robot's own surface.
        roughness_m: standard deviation of random height steps (m); 0 = smooth.
        roughness_length_m: spacing of the roughness steps (m).
        length_m: how far the ground extends beyond the goal (m).
        rough: rough stretches (:class:`RoughStretch`) on top of ``roughness_m``.
    """

    name: str = "custom"
    goal_m: float = 0.60
    obstacles: tuple[Obstacle, ...] = ()
    patches: tuple[Patch, ...] = ()
    base_surface: Surface | None = None
    roughness_m: float = 0.0
    roughness_length_m: float = 0.8e-3
    length_m: float = 0.05
    rough: tuple[RoughStretch, ...] = ()

    def __post_init__(self) -> None:
        check.positive("goal_m", self.goal_m, "m")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "patches", tuple(self.patches))
        object.__setattr__(self, "rough", tuple(self.rough))
        for stretch in self.rough:
            if not isinstance(stretch, RoughStretch):
                raise TypeError(f"rough must hold RoughStretch objects, got {stretch!r}")
        for obs in self.obstacles:
            if not isinstance(obs, Obstacle):
                raise TypeError(f"obstacles must be Obstacle objects, got {obs!r}")
            if obs.position_m <= 0.0:
                raise ValueError(
                    f"obstacle at {obs.position_m!r} m must lie ahead of the start (position_m > 0)"
                )
        if self.base_surface is not None and not isinstance(self.base_surface, Surface):
            raise TypeError(f"base_surface must be a Surface or None, got {self.base_surface!r}")
        check.in_range("roughness_m", self.roughness_m, 0.0, 1e-3, "m")
        check.positive("roughness_length_m", self.roughness_length_m, "m")
        check.non_negative("length_m", self.length_m, "m")

    def next_obstacle(self, y_m: float) -> Obstacle | None:
        """The first obstacle whose face is ahead of ``y_m``."""
        ahead = [o for o in self.obstacles if o.position_m > y_m]
        return min(ahead, key=lambda o: o.position_m) if ahead else None

    def terrain(self, robot_surface: Surface, rng: np.random.Generator | None = None) -> Terrain:
        """The piecewise-flat ground of this course (roughness drawn from ``rng``)."""
        base = self.base_surface or robot_surface
        surfaces: list[Surface] = [base]
        for patch in self.patches:
            if patch.surface not in surfaces:
                surfaces.append(patch.surface)
        end = self.goal_m + self.length_m
        cuts = {0.0, end}
        for obs in self.obstacles:
            cuts.add(obs.position_m)
            if obs.width_m is not None:
                cuts.add(obs.position_m + obs.width_m)
        for patch in self.patches:
            cuts.update((patch.start_m, patch.start_m + patch.length_m))
        rough = None
        if self.roughness_m > 0.0:
            generator = rng if rng is not None else np.random.default_rng(0)
            n = int(math.ceil(end / self.roughness_length_m))
            rough_cuts = (np.arange(1, n) * self.roughness_length_m).tolist()
            cuts.update(rough_cuts)
            rough = generator.normal(0.0, self.roughness_m, n)
        stretch_heights = []
        for stretch in self.rough:
            # drawn after the course-wide roughness, so courses without stretches draw
            # exactly what they drew before stretches existed
            generator = rng if rng is not None else np.random.default_rng(0)
            n_steps = max(1, int(math.ceil(stretch.length_m / stretch.step_m)))
            edges = stretch.start_m + np.arange(n_steps + 1) * stretch.step_m
            edges[-1] = stretch.end_m
            cuts.update(float(e) for e in edges)
            stretch_heights.append((edges, generator.normal(0.0, stretch.sd_m, n_steps)))
        starts = sorted(c for c in cuts if 0.0 <= c <= end)
        heights: list[float] = [0.0]
        index: list[int] = [0]
        for k, start in enumerate(starts):
            mid = start + 0.5 * ((starts[k + 1] if k + 1 < len(starts) else start + 1e-3) - start)
            h = 0.0
            for obs in self.obstacles:
                if obs.is_step and mid >= obs.position_m:
                    h += obs.height_m
                elif not obs.is_step and obs.position_m <= mid < obs.position_m + obs.width_m:
                    h += obs.height_m
            if rough is not None and mid < end:
                h += float(rough[min(int(mid / self.roughness_length_m), len(rough) - 1)])
            for edges, steps in stretch_heights:
                if edges[0] <= mid < edges[-1]:
                    k_step = int(np.searchsorted(edges, mid, side="right")) - 1
                    h += float(steps[min(max(k_step, 0), len(steps) - 1)])
            surf = base
            for patch in self.patches:
                if patch.start_m <= mid < patch.start_m + patch.length_m:
                    surf = patch.surface
            heights.append(h)
            index.append(surfaces.index(surf))
        # merge equal neighbours (fewer boundaries to cross)
        m_starts: list[float] = []
        m_heights = [heights[0]]
        m_index = [index[0]]
        for start, h, s in zip(starts, heights[1:], index[1:]):
            if h == m_heights[-1] and s == m_index[-1]:
                continue
            m_starts.append(start)
            m_heights.append(h)
            m_index.append(s)
        return Terrain(
            start_m=tuple(m_starts),
            height_m=tuple(m_heights),
            surface_index=tuple(m_index),
            surfaces=tuple(surfaces),
        )


def flat() -> Course:
    return Course(name="flat", base_surface=WOOD)


def obstacles() -> Course:
    return Course(
        name="obstacles",
        base_surface=WOOD,
        obstacles=(Obstacle(0.150, 0.7e-3, 2e-3), Obstacle(0.400, 0.7e-3, 2e-3)),
    )


def rough() -> Course:
    return Course(name="rough", base_surface=WOOD, roughness_m=15e-6)


def mixed() -> Course:
    return Course(
        name="mixed",
        base_surface=WOOD,
        obstacles=(
            Obstacle(0.150, 0.7e-3, 2e-3),
            Obstacle(0.300, 0.5e-3, None),
            Obstacle(0.340, -0.5e-3, None),
        ),
        patches=(Patch(0.420, 0.060, METAL),),
        roughness_m=10e-6,
    )


@dataclass(frozen=True)
class RandomCourseSpec:
    """Distributions of :func:`random_course` (all uniform, SI units)."""

    goal_m: tuple[float, float] = (0.50, 0.70)
    n_obstacles: tuple[int, int] = (1, 3)
    first_obstacle_m: tuple[float, float] = (0.08, 0.20)
    gap_m: tuple[float, float] = (0.10, 0.25)
    height_m: tuple[float, float] = (0.55e-3, 0.85e-3)
    width_m: tuple[float, float] = (1e-3, 3e-3)
    metal_patch_probability: float = 0.5
    patch_length_m: tuple[float, float] = (0.02, 0.06)
    roughness_probability: float = 0.3
    roughness_m: tuple[float, float] = (5e-6, 20e-6)


def random_course(rng: np.random.Generator, spec: RandomCourseSpec | None = None) -> Course:
    """A procedural course drawn from ``rng`` (see :class:`RandomCourseSpec`)."""
    s = spec or RandomCourseSpec()
    goal = rng.uniform(*s.goal_m)
    n = int(rng.integers(s.n_obstacles[0], s.n_obstacles[1] + 1))
    obstacles_: list[Obstacle] = []
    y = rng.uniform(*s.first_obstacle_m)
    for _ in range(n):
        if y > goal - 0.01:
            break
        obstacles_.append(Obstacle(y, rng.uniform(*s.height_m), rng.uniform(*s.width_m)))
        y += obstacles_[-1].width_m + rng.uniform(*s.gap_m)
    patches: tuple[Patch, ...] = ()
    if rng.uniform() < s.metal_patch_probability:
        length = rng.uniform(*s.patch_length_m)
        patches = (Patch(rng.uniform(0.0, goal - length), length, METAL),)
    roughness = rng.uniform(*s.roughness_m) if rng.uniform() < s.roughness_probability else 0.0
    return Course(
        name="random",
        goal_m=goal,
        obstacles=tuple(obstacles_),
        patches=patches,
        base_surface=WOOD,
        roughness_m=roughness,
    )


NAMED_COURSES = {"flat": flat, "obstacles": obstacles, "rough": rough, "mixed": mixed}
COURSE_NAMES = (*NAMED_COURSES, "random")


def get_course(course: str | Course) -> Course | None:
    """A named course, ``None`` for ``"random"`` (drawn per episode), or ``course``."""
    if isinstance(course, Course):
        return course
    if course == "random":
        return None
    if not isinstance(course, str) or course not in NAMED_COURSES:
        raise ValueError(
            f"unknown course {course!r}; allowed: {', '.join(COURSE_NAMES)} or a Course object"
        )
    return NAMED_COURSES[course]()
