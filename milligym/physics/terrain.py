"""Ground the robot stands on: contact surfaces and a piecewise-flat height profile.

The ground is a sequence of segments along ``y`` (forward). Segment ``k`` starts at
``start_m[k]`` (the first one extends to ``-inf``), has a constant height and one
:class:`Surface`. A rise between neighbouring segments is a vertical face: a foot moving
into it below its top is stopped by an impact with the surface's restitution, so steps
and thin barriers block the robot physically inside the kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from milligym import _checks as check


@dataclass(frozen=True)
class Surface:
    """Contact properties of robot foot on a ground material.

    Attributes:
        cor: normal coefficient of restitution alpha, in [0, 1] (dimensionless).
        friction: Coulomb coefficient mu for stance slip (dimensionless); ``inf`` is the
            paper's no-slip stance.
        impact_friction: Coulomb coefficient of the impact cone; ``None`` uses ``friction``
            ("friction everywhere"); ``inf`` gives no-slip impacts.
        name: label used in reports and observations.
    """

    cor: float = 0.588
    friction: float = math.inf
    impact_friction: float | None = None
    name: str = "default"

    def __post_init__(self) -> None:
        object.__setattr__(self, "cor", check.in_range("cor", self.cor, 0.0, 1.0))
        object.__setattr__(self, "friction", check.friction("friction", self.friction))
        if self.impact_friction is not None:
            object.__setattr__(
                self, "impact_friction", check.friction("impact_friction", self.impact_friction)
            )
        if not isinstance(self.name, str):
            raise TypeError(f"Surface name must be a str, got {self.name!r}")

    @property
    def effective_impact_friction(self) -> float:
        """The impact-cone coefficient actually used (``friction`` when not given)."""
        return self.friction if self.impact_friction is None else self.impact_friction


@dataclass(frozen=True)
class Terrain:
    """Piecewise-flat ground along y.

    Attributes:
        start_m: start of each segment after the first (m, strictly increasing); the first
            segment covers everything before ``start_m[0]``.
        height_m: height of each segment (m); one more entry than ``start_m``.
        surface_index: index into ``surfaces`` for each segment.
        surfaces: the distinct surfaces used.
    """

    start_m: tuple[float, ...] = ()
    height_m: tuple[float, ...] = (0.0,)
    surface_index: tuple[int, ...] = (0,)
    surfaces: tuple[Surface, ...] = field(default_factory=lambda: (Surface(),))

    def __post_init__(self) -> None:
        starts = tuple(check.real_number(f"start_m[{k}]", v) for k, v in enumerate(self.start_m))
        heights = tuple(check.real_number(f"height_m[{k}]", v) for k, v in enumerate(self.height_m))
        if len(heights) != len(starts) + 1:
            raise ValueError(
                f"height_m needs one entry per segment ({len(starts) + 1}), got {len(heights)}"
            )
        if any(b <= a for a, b in zip(starts, starts[1:])):
            raise ValueError(f"start_m must be strictly increasing, got {starts}")
        if len(self.surfaces) == 0 or not all(isinstance(s, Surface) for s in self.surfaces):
            raise TypeError("surfaces must be a non-empty tuple of Surface objects")
        index = tuple(
            check.integer(f"surface_index[{k}]", v, 0, len(self.surfaces) - 1)
            for k, v in enumerate(self.surface_index)
        )
        if len(index) != len(heights):
            raise ValueError(
                f"surface_index needs one entry per segment ({len(heights)}), got {len(index)}"
            )
        object.__setattr__(self, "start_m", starts)
        object.__setattr__(self, "height_m", heights)
        object.__setattr__(self, "surface_index", index)
        object.__setattr__(self, "surfaces", tuple(self.surfaces))

    @classmethod
    def flat(cls, surface: Surface | None = None) -> Terrain:
        """Level ground at height 0 made of one surface."""
        return cls(surfaces=(surface if surface is not None else Surface(),))

    @property
    def n_segments(self) -> int:
        return len(self.height_m)

    @property
    def is_level(self) -> bool:
        """One segment: level ground of one surface (all the sagittal kernel simulates)."""
        return self.n_segments == 1

    def segment_at(self, y_m: float) -> int:
        """Index of the segment that contains position ``y_m``."""
        return int(np.searchsorted(np.asarray(self.start_m), y_m, side="right"))

    def height_at(self, y_m: float) -> float:
        """Ground height (m) under position ``y_m``."""
        return self.height_m[self.segment_at(y_m)]
