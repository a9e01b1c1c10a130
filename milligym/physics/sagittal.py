"""The sagittal form of the paper's general model (Sec. 3.1, eqs. 1-5): leg modules and pitch.

A :class:`SagittalRobot` is a rigid body (mass ``M``, pitch inertia ``J`` about the CoM,
pitch angle ``theta``, positive nose up) carrying ``K`` leg modules along the body. Module
``k`` sits at ``d_k = (position_m, -depth_m)`` in the body frame (relative to the CoM) and
has its own leg modes (the existing :class:`LegMode` data, body-frame directions), its own
PZT (capacitance share) and its own foot contact. Rigid :class:`ContactPoint` s (flanges,
body corners) can touch the ground too. Generalised coordinates

    Q = (y, z, theta, q_1 .. q_K)            (m, m, rad, m ...)

with linearised kinematics (small pitch, theta*q terms dropped, docs/model_sagittal.md):

    foot k:  p_k = r + d_k + theta S d_k - E_k q_k,     S (a_y, a_z) = (-a_z, a_y)
    point c: p_c = r + a_c + theta S a_c

so that every contact point's velocity is ``G_c Q'`` with a constant Jacobian. The RK4
reference of the kernel uses the exact ``R(theta)`` instead. Everything is SI; objects are
frozen and validated when built; derived quantities are methods.

The compiled arrays the kernel reads are built by :mod:`milligym.physics.sagittal_tables`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from milligym import _checks as check
from milligym.physics.robot import ENERGY_CONVENTIONS, GRAVITY_MPS2, LegMode, Robot
from milligym.physics.terrain import Surface

#: largest number of leg modules (biped 1, quadruped 2, hexapod 3)
MAX_MODULES = 4
#: largest number of leg modes per module
MAX_MODULE_MODES = 2
#: largest number of rigid contact points (flanges, corners)
MAX_POINTS = 4
POINT_ROLES = ("flange", "corner")
SPREAD_PARAMETERS = ("stiffness", "damping", "modal_mass", "gain")


@dataclass(frozen=True)
class LegModule:
    """One leg module: a pair of legs side by side on a shared PZT (one sagittal foot).

    Attributes:
        position_m: rest foot position along the body, forward of the CoM (m).
        depth_m: rest foot depth below the CoM (m, > 0).
        modes: the module's leg modes (1 or 2), directions in the body frame.
        capacitance_f: capacitance of the module's PZT (F).
        name: label.
    """

    position_m: float
    depth_m: float
    modes: tuple[LegMode, ...]
    capacitance_f: float = 4e-9
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "position_m", check.real_number("position_m", self.position_m))
        object.__setattr__(self, "depth_m", check.positive("depth_m", self.depth_m, "m"))
        modes = tuple(self.modes) if isinstance(self.modes, (list, tuple)) else None
        if not modes or not all(isinstance(m, LegMode) for m in modes):
            raise TypeError("modes must be a non-empty sequence of LegMode")
        if len(modes) > MAX_MODULE_MODES:
            raise ValueError(f"a leg module has at most {MAX_MODULE_MODES} modes, got {len(modes)}")
        object.__setattr__(self, "modes", modes)
        object.__setattr__(
            self, "capacitance_f", check.positive("capacitance_f", self.capacitance_f, "F")
        )
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a str, got {self.name!r}")


@dataclass(frozen=True)
class ContactPoint:
    """A rigid point of the body that can touch the ground (no modes).

    Attributes:
        position_m: ``(a_y, a_z)`` in the body frame relative to the CoM (m).
        role: ``"flange"`` (a support: it lands, sticks, slips and lifts off like a foot)
            or ``"corner"`` (the body itself: touching the ground is a tumble).
        name: label.
    """

    position_m: tuple[float, float]
    role: str = "flange"
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.position_m, Sequence) or len(self.position_m) != 2:
            raise ValueError(f"position_m must be a pair (a_y, a_z), got {self.position_m!r}")
        ay = check.real_number("position_m[0] (a_y)", self.position_m[0])
        az = check.real_number("position_m[1] (a_z)", self.position_m[1])
        object.__setattr__(self, "position_m", (ay, az))
        check.choice("role", self.role, POINT_ROLES)


@dataclass(frozen=True)
class SagittalRobot:
    """A milli-robot in the sagittal plane with leg modules and body pitch.

    Attributes:
        name: preset or user label.
        mass_kg: total mass M (kg).
        pitch_inertia_kgm2: pitch inertia J about the CoM, legs included (kg m^2); ``None``
            uses a uniform box of ``body_length_m`` x ``body_height_m``: M (L^2 + H^2) / 12.
        modules: the leg modules (1 to 4).
        points: rigid contact points (flanges, corners; at most 4).
        pitch_locked: hold theta = 0 (the J -> infinity limit: zero inverse inertia).
        pitch_damping_nmsprad: viscous pitch damping (N m s/rad; 0 = none, paper A3).
        tumble_angle_deg: |theta| at which the robot has tumbled (deg); ``None`` uses the
            smaller of the geometric tipping angle and ``DEFAULT_TUMBLE_DEG`` (10 deg).
        surface: default contact surface.
        max_voltage_v, reference_voltage_v: drive limit and the voltage of quoted groups (V).
        plastic_speed_mps: impacts whose rebound normal speed ``alpha |v|`` is below this
            are plastic (m/s); ``None``: ``1e-3 z_eq omega_1`` of module 1 at the reference
            voltage (the symmetric model's rule).
        energy_convention, parasitic_factor: as :class:`~milligym.physics.robot.Robot`.
        gravity_mps2: (m/s^2).
        body_length_m, body_height_m: body dimensions (m).
        spread_sd: relative sd of the per-module fabrication spread (stiffness, damping).
        module_asymmetry_sd: extra relative sd of each module's actuation gain and
            stiffness (a calibrated module-to-module asymmetry, e.g. PZT placement).
        source: where the numbers come from.
    """

    name: str
    mass_kg: float
    modules: tuple[LegModule, ...]
    pitch_inertia_kgm2: float | None = None
    points: tuple[ContactPoint, ...] = ()
    pitch_locked: bool = False
    pitch_damping_nmsprad: float = 0.0
    tumble_angle_deg: float | None = None
    surface: Surface = field(default_factory=Surface)
    max_voltage_v: float = 200.0
    reference_voltage_v: float = 120.0
    plastic_speed_mps: float | None = None
    energy_convention: str = "bipolar"
    parasitic_factor: float = 1.0
    gravity_mps2: float = GRAVITY_MPS2
    body_length_m: float = 11e-3
    body_height_m: float = 3.2e-3
    spread_sd: float = 0.05
    module_asymmetry_sd: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a str, got {self.name!r}")
        object.__setattr__(self, "mass_kg", check.positive("mass_kg", self.mass_kg, "kg"))
        modules = tuple(self.modules) if isinstance(self.modules, (list, tuple)) else None
        if not modules or not all(isinstance(m, LegModule) for m in modules):
            raise TypeError("modules must be a non-empty sequence of LegModule")
        if len(modules) > MAX_MODULES:
            raise ValueError(f"at most {MAX_MODULES} leg modules are supported, got {len(modules)}")
        object.__setattr__(self, "modules", modules)
        points = tuple(self.points) if isinstance(self.points, (list, tuple)) else None
        if points is None or not all(isinstance(p, ContactPoint) for p in points):
            raise TypeError("points must be a sequence of ContactPoint")
        if len(points) > MAX_POINTS:
            raise ValueError(
                f"at most {MAX_POINTS} contact points are supported, got {len(points)}"
            )
        object.__setattr__(self, "points", points)
        object.__setattr__(
            self, "body_length_m", check.positive("body_length_m", self.body_length_m, "m")
        )
        object.__setattr__(
            self, "body_height_m", check.positive("body_height_m", self.body_height_m, "m")
        )
        if self.pitch_inertia_kgm2 is not None:
            object.__setattr__(
                self,
                "pitch_inertia_kgm2",
                check.positive("pitch_inertia_kgm2", self.pitch_inertia_kgm2, "kg m^2"),
            )
        object.__setattr__(self, "pitch_locked", bool(self.pitch_locked))
        object.__setattr__(
            self,
            "pitch_damping_nmsprad",
            check.non_negative("pitch_damping_nmsprad", self.pitch_damping_nmsprad, "N m s/rad"),
        )
        if self.tumble_angle_deg is not None:
            object.__setattr__(
                self,
                "tumble_angle_deg",
                check.in_range(
                    "tumble_angle_deg", self.tumble_angle_deg, 0.0, 89.0, "deg", low_open=True
                ),
            )
        if not isinstance(self.surface, Surface):
            raise TypeError(f"surface must be a Surface, got {self.surface!r}")
        object.__setattr__(
            self, "max_voltage_v", check.positive("max_voltage_v", self.max_voltage_v, "V")
        )
        object.__setattr__(
            self,
            "reference_voltage_v",
            check.in_range(
                "reference_voltage_v",
                self.reference_voltage_v,
                0.0,
                self.max_voltage_v,
                "V",
                low_open=True,
            ),
        )
        if self.plastic_speed_mps is not None:
            object.__setattr__(
                self,
                "plastic_speed_mps",
                check.non_negative("plastic_speed_mps", self.plastic_speed_mps, "m/s"),
            )
        check.choice("energy_convention", self.energy_convention, ENERGY_CONVENTIONS)
        object.__setattr__(
            self, "parasitic_factor", check.positive("parasitic_factor", self.parasitic_factor)
        )
        object.__setattr__(
            self, "gravity_mps2", check.non_negative("gravity_mps2", self.gravity_mps2, "m/s^2")
        )
        object.__setattr__(self, "spread_sd", check.in_range("spread_sd", self.spread_sd, 0, 0.3))
        object.__setattr__(
            self,
            "module_asymmetry_sd",
            check.in_range("module_asymmetry_sd", self.module_asymmetry_sd, 0.0, 0.3),
        )
        depth = self.modules[0].depth_m
        for k, module in enumerate(self.modules):
            if abs(module.depth_m - depth) > 1e-12:
                raise ValueError(
                    f"modules[{k}].depth_m={module.depth_m!r} differs from modules[0].depth_m="
                    f"{depth!r}: all feet of the level robot must stand on the ground at rest"
                )
        for c, point in enumerate(self.points):
            if -point.position_m[1] > depth - 1e-12:
                raise ValueError(
                    f"points[{c}] at depth {-point.position_m[1]!r} m is not above the feet "
                    f"(depth {depth!r} m): allowed a_z > -{depth!r} (the level robot stands "
                    "on its feet)"
                )

    # ---------------------------------------------------------------- derived values
    @property
    def n_modules(self) -> int:
        return len(self.modules)

    @property
    def n_coordinates(self) -> int:
        """Generalised coordinates: y, z, theta and every module's modes."""
        return 3 + sum(len(m.modes) for m in self.modules)

    @property
    def standing_height_m(self) -> float:
        """CoM height above the ground of the level robot with undeformed legs (m)."""
        return self.modules[0].depth_m

    @property
    def resolved_pitch_inertia_kgm2(self) -> float:
        """J actually used (kg m^2)."""
        if self.pitch_inertia_kgm2 is not None:
            return self.pitch_inertia_kgm2
        return self.mass_kg * (self.body_length_m**2 + self.body_height_m**2) / 12.0

    @property
    def tipping_angle_deg(self) -> float:
        """Pitch at which the CoM passes over the outermost support point (deg)."""
        supports = [(m.position_m, m.depth_m) for m in self.modules]
        supports += [(p.position_m[0], -p.position_m[1]) for p in self.points if p.role == "flange"]
        lever = max(abs(a) for a, _ in supports)
        depth = min(h for a, h in supports if abs(a) == lever)
        return math.degrees(math.atan2(lever, max(depth, 1e-12)))

    @property
    def resolved_tumble_angle_deg(self) -> float:
        """Tumble threshold actually used (deg)."""
        if self.tumble_angle_deg is not None:
            return self.tumble_angle_deg
        tip = self.tipping_angle_deg
        # supports all under the CoM (no lever): the linearised model has no toppling
        # torque there, so only the validity limit applies
        return DEFAULT_TUMBLE_DEG if tip < 1.0 else min(tip, DEFAULT_TUMBLE_DEG)

    @property
    def resolved_plastic_speed_mps(self) -> float:
        """Plastic-impact threshold actually used (m/s)."""
        if self.plastic_speed_mps is not None:
            return self.plastic_speed_mps
        # the symmetric model's rule for the collective leg (module 1, K-fold)
        n = self.n_modules
        mode = self.modules[0].modes[0]
        omega = 2.0 * math.pi * mode.natural_frequency_hz
        z_eq = abs(n * mode.gain_npv * self.reference_voltage_v - self.mass_kg * self.gravity_mps2)
        return 1e-3 * (z_eq / (n * mode.stiffness_npm)) * omega

    @property
    def total_capacitance_f(self) -> float:
        """Capacitance of all PZT elements together (F)."""
        return sum(m.capacitance_f for m in self.modules)

    @property
    def n_pzt(self) -> int:
        return self.n_modules

    @property
    def max_frequency_hz(self) -> float:
        """Fastest free-leg natural frequency (Hz), for default RK4 steps."""
        return max(mode.natural_frequency_hz for m in self.modules for mode in m.modes)

    def switch_energy_j(self, v_from: float, v_to: float) -> float:
        """Charging energy (J) of one drive switch of every module's PZT."""
        c = self.total_capacitance_f * self.parasitic_factor
        if self.energy_convention == "bipolar":
            return 0.5 * c * (v_to - v_from) ** 2
        return 0.5 * c * v_to**2

    def replace(self, **changes: object) -> SagittalRobot:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def with_spread(
        self,
        rng: np.random.Generator | int | None,
        sd: float | None = None,
        parameters: Sequence[str] = ("stiffness", "damping"),
    ) -> SagittalRobot:
        """A fabrication realisation, drawn independently for every module.

        Each named parameter of every mode of every module is multiplied by
        ``1 + sd N(0, 1)`` (``sd`` default ``spread_sd``, the paper's 5 %); on top, each
        module's gain and stiffness get one common factor ``1 + module_asymmetry_sd N(0,1)``
        (a module-to-module asymmetry: PZT placement, bonding). Factors below 0.2 are redrawn.
        """
        generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        rel = self.spread_sd if sd is None else check.in_range("sd", sd, 0.0, 0.3)
        names = tuple(parameters)
        for name in names:
            check.choice("parameters", name, SPREAD_PARAMETERS)

        def factor(width: float) -> float:
            while True:
                value = 1.0 + width * generator.standard_normal()
                if value >= 0.2:
                    return value

        modules = []
        for module in self.modules:
            asym_gain = factor(self.module_asymmetry_sd) if self.module_asymmetry_sd else 1.0
            asym_stiff = factor(self.module_asymmetry_sd) if self.module_asymmetry_sd else 1.0
            modes = []
            for mode in module.modes:
                changes: dict[str, float] = {}
                for name, attr in (
                    ("stiffness", "stiffness_npm"),
                    ("damping", "damping_nspm"),
                    ("modal_mass", "modal_mass_kg"),
                    ("gain", "gain_npv"),
                ):
                    if name in names:
                        changes[attr] = getattr(mode, attr) * factor(rel)
                changes["gain_npv"] = changes.get("gain_npv", mode.gain_npv) * asym_gain
                changes["stiffness_npm"] = changes.get("stiffness_npm", mode.stiffness_npm) * (
                    asym_stiff
                )
                modes.append(dataclasses.replace(mode, **changes))
            modules.append(dataclasses.replace(module, modes=tuple(modes)))
        return dataclasses.replace(self, modules=tuple(modules))

    def describe(self) -> str:
        """A short human-readable summary with units."""
        lines = [
            f"{self.name}: M = {self.mass_kg * 1e3:.4g} g, J = "
            f"{self.resolved_pitch_inertia_kgm2 * 1e9:.4g} g mm^2, {self.n_modules} module(s)"
            + (", pitch locked" if self.pitch_locked else "")
        ]
        for k, module in enumerate(self.modules, 1):
            lines.append(
                f"  module {k}: at {module.position_m * 1e3:+.3g} mm, depth "
                f"{module.depth_m * 1e3:.3g} mm, C = {module.capacitance_f * 1e9:.3g} nF"
            )
            for i, mode in enumerate(module.modes, 1):
                lines.append(
                    f"    mode {i}: m = {mode.modal_mass_kg * 1e3:.4g} g, k = "
                    f"{mode.stiffness_npm:.4g} N/m, zeta = {mode.damping_ratio:.3f}, kappa = "
                    f"{mode.gain_npv * 1e3:.4g} mN/V, e = ({mode.direction[0]:.3f}, "
                    f"{mode.direction[1]:.3f})"
                )
        for point in self.points:
            lines.append(
                f"  {point.role} at ({point.position_m[0] * 1e3:+.3g}, "
                f"{point.position_m[1] * 1e3:+.3g}) mm"
            )
        lines.append(
            f"  tumble at |theta| = {self.resolved_tumble_angle_deg:.3g} deg, alpha = "
            f"{self.surface.cor:g}, mu = {self.surface.friction:g}"
        )
        return "\n".join(lines)


#: pitch up to which the linearised kinematics keep the pitch and CoM trajectories of the
#: exact-R(theta) RK4 reference within 1 % (drop tests, docs/model_sagittal.md Sec. 2)
LINEARISATION_LIMIT_DEG = 4.0
#: default tumble threshold (deg): where the drop-test errors of the linearised model
#: reach ~5 % (pitch 2.5 %, CoM height 5 %); beyond it the model no longer holds
DEFAULT_TUMBLE_DEG = 10.0


def split_symmetric(
    robot: Robot,
    n_modules: int,
    *,
    name: str | None = None,
    depth_m: float | None = None,
    flanges: bool = False,
    flange_clearance_m: float = 0.3e-3,
    pitch_locked: bool = False,
    positions_m: Sequence[float] | None = None,
    **changes: object,
) -> SagittalRobot:
    """A sagittal robot from a collective (symmetric) one: K modules of 1/K each.

    Each module gets ``1/K`` of every collective modal mass, stiffness, damping and gain
    and ``1/K`` of the PZT capacitance (``robot.total_capacitance_f``); the body keeps the
    total mass. Modules are spread evenly along the body (``position_k = (k - (K-1)/2) L/K``)
    unless ``positions_m`` is given; all feet at ``depth_m`` (default half the body height)
    below the CoM. ``flanges`` adds support points at the body ends, ``flange_clearance_m``
    above the feet. With ``n_modules=1``, the module under the CoM and ``pitch_locked``
    this is the symmetric robot itself (the reduction check of docs/model_sagittal.md).
    """
    k_mod = check.integer("n_modules", n_modules, 1, MAX_MODULES)
    length = robot.body_length_m
    depth = 0.5 * robot.body_height_m if depth_m is None else check.positive("depth_m", depth_m)
    if positions_m is None:
        positions = [(k - 0.5 * (k_mod - 1)) * length / k_mod for k in range(k_mod)]
    else:
        positions = [check.real_number(f"positions_m[{k}]", p) for k, p in enumerate(positions_m)]
        if len(positions) != k_mod:
            raise ValueError(f"positions_m needs {k_mod} entries, got {len(positions)}")
    modes = tuple(
        LegMode(
            m.modal_mass_kg / k_mod,
            m.stiffness_npm / k_mod,
            m.damping_nspm / k_mod,
            m.gain_npv / k_mod,
            m.direction,
        )
        for m in robot.modes
    )
    cap = robot.total_capacitance_f / k_mod
    modules = tuple(
        LegModule(p, depth, modes, cap, name=f"module{k + 1}") for k, p in enumerate(positions)
    )
    points: tuple[ContactPoint, ...] = ()
    if flanges:
        a_z = -(depth - check.positive("flange_clearance_m", flange_clearance_m, "m"))
        points = (
            ContactPoint((0.5 * length, a_z), "flange", "front flange"),
            ContactPoint((-0.5 * length, a_z), "flange", "back flange"),
        )
    if robot.actuator_tau_s > 0.0:
        raise ValueError(
            f"robot {robot.name!r} has actuator_tau_s={robot.actuator_tau_s!r}: the sagittal "
            "kernel has no actuator lag; allowed: 0"
        )
    fields = dict(
        name=name or f"{robot.name}_modules",
        mass_kg=robot.mass_kg,
        modules=modules,
        points=points,
        pitch_locked=pitch_locked,
        surface=robot.surface,
        max_voltage_v=robot.max_voltage_v,
        reference_voltage_v=robot.reference_voltage_v,
        plastic_speed_mps=robot.resolved_plastic_speed_mps,
        energy_convention=robot.energy_convention,
        parasitic_factor=robot.parasitic_factor,
        gravity_mps2=robot.gravity_mps2,
        body_length_m=robot.body_length_m,
        body_height_m=robot.body_height_m,
        spread_sd=robot.spread_sd,
        source=f"split_symmetric({robot.name!r}, {k_mod}): 1/K of the collective parameters",
    )
    fields.update(changes)
    return SagittalRobot(**fields)  # type: ignore[arg-type]


def is_sagittal(robot: object) -> bool:
    return isinstance(robot, SagittalRobot)
