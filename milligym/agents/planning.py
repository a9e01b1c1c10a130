"""The planning oracle's model of the rest of a v1 course (privileged knowledge only).

:class:`CourseModel` splits what is left of a course into terrain classes (the robot's own
ground, each patch material, each rough stretch) and barriers; :func:`measure_menus`
measures, for the *realised* robot of the episode, the speed and the energy per metre of
every palette drive on every class (a short simulation of each); :func:`plan_energy`
solves the budget problem on those menus: the least energy that covers the class lengths
within the time left, a linear programme in the time spent per class and drive, solved
through its Lagrangian (a price of time, found by bisection; at that price each class
takes the drive that minimises energy + price x time per metre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from milligym.envs.course import Course
from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator
from milligym.physics.robot import Robot
from milligym.physics.terrain import Surface, Terrain

#: menu measurement: warm-up from rest, then the measured window (s)
MENU_WARMUP_S = 0.5
MENU_WINDOW_S = 1.5
#: speeds below this count as stalled (m/s)
MIN_SPEED_MPS = 1e-4


@dataclass(frozen=True)
class CourseModel:
    """Terrain classes of one course: class 0 is the course's own ground; then one class
    per patch material, then one per rough stretch (each with its own roughness)."""

    course: Course
    base: Surface
    patch_surfaces: tuple[Surface, ...]

    @classmethod
    def of(cls, course: Course, robot_surface: Surface) -> CourseModel:
        materials: list[Surface] = []
        for patch in course.patches:
            if patch.surface not in materials:
                materials.append(patch.surface)
        return cls(course, course.base_surface or robot_surface, tuple(materials))

    @property
    def n_classes(self) -> int:
        return 1 + len(self.patch_surfaces) + len(self.course.rough)

    @property
    def surfaces(self) -> tuple[Surface, ...]:
        return (self.base, *self.patch_surfaces, *(self.base for _ in self.course.rough))

    @property
    def rough_sd_m(self) -> tuple[float, ...]:
        flat = (0.0,) * (1 + len(self.patch_surfaces))
        return flat + tuple(r.sd_m for r in self.course.rough)

    def class_at(self, y_m: float) -> int:
        """Class of the ground at course position ``y_m`` (from the start)."""
        first_rough = 1 + len(self.patch_surfaces)
        for k, stretch in enumerate(self.course.rough):
            if stretch.contains(y_m):
                return first_rough + k
        for patch in self.course.patches:
            if patch.start_m <= y_m < patch.start_m + patch.length_m:
                return 1 + self.patch_surfaces.index(patch.surface)
        return 0

    def lengths(self, y_m: float, goal_m: float) -> np.ndarray:
        """Length (m) of each class between ``y_m`` and ``goal_m`` (course positions)."""
        out = np.zeros(self.n_classes)
        special = 0.0
        first_rough = 1 + len(self.patch_surfaces)
        for k, stretch in enumerate(self.course.rough):
            part = _overlap(stretch.start_m, stretch.end_m, y_m, goal_m)
            out[first_rough + k] = part
            special += part
        for patch in self.course.patches:
            part = _overlap(patch.start_m, patch.start_m + patch.length_m, y_m, goal_m)
            out[1 + self.patch_surfaces.index(patch.surface)] += part
            special += part
        out[0] = max(goal_m - y_m, 0.0) - special
        return np.maximum(out, 0.0)

    def barriers_ahead(self, y_m: float, goal_m: float) -> int:
        return sum(1 for o in self.course.obstacles if y_m < o.position_m < goal_m)


def _overlap(a0: float, a1: float, b0: float, b1: float) -> float:
    return max(0.0, min(a1, b1) - max(a0, b0))


def class_terrain(surface: Surface, sd_m: float, length_m: float) -> Terrain:
    """Generic ground of one class: ``surface``, with height steps of sd ``sd_m`` drawn
    from a fixed seed (the menus do not depend on the episode's draws)."""
    if sd_m <= 0.0:
        return Terrain.flat(surface)
    step = 0.8e-3
    n = int(np.ceil(length_m / step))
    heights = np.random.default_rng(12345).normal(0.0, sd_m, n)
    starts = tuple(float(k * step) for k in range(1, n))
    return Terrain(
        start_m=starts,
        height_m=(0.0, *(float(h) for h in heights[1:])),
        surface_index=(0,) * n,
        surfaces=(surface,),
    )


def measure_menus(
    robot: Robot,
    model: CourseModel,
    frequency_hz: np.ndarray,
    voltage_v: np.ndarray,
    length_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(speed m/s, energy J/m) of each palette drive on each class, ``(n_class, n_drive)``,
    for ``robot``: a warm-up from rest and a measured window on the class's ground."""
    n_d = len(frequency_hz)
    speeds = np.zeros((model.n_classes, n_d))
    energies = np.zeros((model.n_classes, n_d))
    terrains = [class_terrain(s, sd, length_m) for s, sd in zip(model.surfaces, model.rough_sd_m)]
    n_seg = max(t.n_segments for t in terrains) + 4
    robots = [robot] * (model.n_classes * n_d)
    lane_terrains = [t for t in terrains for _ in range(n_d)]
    sim = BatchSimulator(robots, lane_terrains, max_segments=n_seg)
    f = np.tile(frequency_hz, model.n_classes)
    v = np.tile(voltage_v, model.n_classes)
    sim.advance(f, v, MENU_WARMUP_S, check=False)
    stats = sim.advance(f, v, MENU_WINDOW_S, check=False).copy()
    ok = sim.status == K.OK
    progress = np.where(ok, stats[:, K.S_PROGRESS], 0.0)
    energy = np.where(ok, stats[:, K.S_ENERGY], np.inf)
    speed = np.maximum(progress / MENU_WINDOW_S, MIN_SPEED_MPS)
    per_m = energy / np.maximum(progress, MIN_SPEED_MPS * MENU_WINDOW_S)
    speeds[:] = speed.reshape(model.n_classes, n_d)
    energies[:] = per_m.reshape(model.n_classes, n_d)
    return speeds, energies


def plan_energy(
    lengths: np.ndarray,
    time_s: np.ndarray,
    speeds: np.ndarray,
    energies: np.ndarray,
    iterations: int = 40,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least energy to cover ``lengths`` within ``time_s`` (batched).

    Args:
        lengths: ``(S, C)`` metres of each class still to cover, per state.
        time_s: ``(S,)`` time available.
        speeds, energies: ``(S, C, D)`` menus (m/s, J/m) per state.

    Returns:
        (energy J, slack s, drive index per class ``(S, C)``): the plan's energy (the
        fastest plan's, scaled to the time available, when infeasible), the time left
        over by the fastest plan (negative: infeasible) and the chosen drives.
    """
    inv_v = 1.0 / speeds
    t_fast = np.sum(lengths / np.max(speeds, axis=2), axis=1)
    slack = time_s - t_fast

    def solve(price):
        cost = energies + price[:, None, None] * inv_v
        pick = np.argmin(cost, axis=2)
        v = np.take_along_axis(inv_v, pick[..., None], axis=2)[..., 0]
        e = np.take_along_axis(energies, pick[..., None], axis=2)[..., 0]
        return np.sum(lengths * v, axis=1), np.sum(lengths * e, axis=1), pick

    t0, e0, pick0 = solve(np.zeros(len(time_s)))
    lo = np.zeros(len(time_s))
    hi = np.full(len(time_s), 1.0)
    # grow the upper price until its plan fits (or the fastest plan is reached)
    for _ in range(60):
        t_hi, _, _ = solve(hi)
        grow = (t_hi > time_s) & (t_hi > t_fast * (1 + 1e-9))
        if not grow.any():
            break
        hi = np.where(grow, hi * 4.0, hi)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        t_mid, _, _ = solve(mid)
        fits = t_mid <= time_s
        hi = np.where(fits, mid, hi)
        lo = np.where(fits, lo, mid)
    t_p, e_p, pick = solve(hi)
    fits0 = t0 <= time_s
    energy = np.where(fits0, e0, e_p)
    pick = np.where(fits0[:, None], pick0, pick)
    infeasible = slack < 0
    # infeasible: the fastest plan, stopped when the time runs out
    energy = np.where(infeasible, e_p * np.clip(time_s / np.maximum(t_p, 1e-9), 0.0, 1.0), energy)
    return energy, slack, pick
