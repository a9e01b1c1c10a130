"""Robot parameters: the lumped hybrid model of Qu, Zhang and Oldham (2018), Sec. 3.

A :class:`Robot` is a rigid body of mass ``M`` carrying ``n`` elastic leg modes (the
collective reading of docs/model.md: each mode describes the whole, identically moving, leg
set). Mode ``i`` has modal mass ``m_i``, stiffness ``k_i``, damping ``b_i``, actuation
gain ``kappa_i`` (modal force per volt) and foot direction ``e_i = (e_y, e_z)``: the foot
sits at ``(y - sum e_iy q_i, z - sum e_iz q_i)``. Everything is SI. Objects are frozen;
derived quantities (natural frequencies, the paper's non-dimensional groups) are computed
by methods, never stored.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from milligym import _checks as check
from milligym.physics.terrain import Surface

GRAVITY_MPS2 = 9.81
ENERGY_CONVENTIONS = ("bipolar", "literal")
SPREAD_PARAMETERS = ("stiffness", "damping", "modal_mass", "gain", "mass", "cor", "capacitance")


def mode_direction(mode_angle_deg: float, decomposition: str = "paper") -> tuple[float, float]:
    """Foot direction vector ``(e_y, e_z)`` of a leg mode tilted by ``mode_angle_deg``.

    ``"paper"`` is the paper's ``(gamma^2, 1 - gamma^2)`` with ``gamma^2 = sin(phi)`` (eqs.
    9-11; not a unit vector); ``"unit"`` is ``(sin phi, cos phi)``.
    """
    angle = check.in_range("mode_angle_deg", mode_angle_deg, -90.0, 90.0)
    check.choice("decomposition", decomposition, ("paper", "unit"))
    s = math.sin(math.radians(angle))
    if decomposition == "paper":
        return (s, 1.0 - s)
    return (s, math.cos(math.radians(angle)))


@dataclass(frozen=True)
class LegMode:
    """One elastic leg mode (collective over all legs).

    Attributes:
        modal_mass_kg: modal mass m_i (kg).
        stiffness_npm: modal stiffness k_i (N/m).
        damping_nspm: modal damping b_i (N s/m).
        gain_npv: actuation gain kappa_i (N/V): modal force per volt of PZT drive.
        direction: foot displacement per unit modal coordinate, ``(e_y, e_z)``
            (dimensionless); extending the leg (q > 0) moves the foot by ``-e q``.
    """

    modal_mass_kg: float
    stiffness_npm: float
    damping_nspm: float
    gain_npv: float
    direction: tuple[float, float]

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "modal_mass_kg", check.positive("modal_mass_kg", self.modal_mass_kg, "kg")
        )
        object.__setattr__(
            self, "stiffness_npm", check.positive("stiffness_npm", self.stiffness_npm, "N/m")
        )
        object.__setattr__(
            self, "damping_nspm", check.non_negative("damping_nspm", self.damping_nspm, "N s/m")
        )
        object.__setattr__(self, "gain_npv", check.real_number("gain_npv", self.gain_npv))
        if not isinstance(self.direction, Sequence) or len(self.direction) != 2:
            raise ValueError(f"direction must be a pair (e_y, e_z), got {self.direction!r}")
        ey = check.real_number("direction[0] (e_y)", self.direction[0])
        ez = check.real_number("direction[1] (e_z)", self.direction[1])
        if math.hypot(ey, ez) > 10.0:
            raise ValueError(f"direction must have length <= 10, got {(ey, ez)}")
        object.__setattr__(self, "direction", (ey, ez))
        zeta = self.damping_ratio
        if zeta >= 0.999:
            raise ValueError(
                f"damping_nspm gives a flight damping ratio of {zeta:.4g}; allowed is < 0.999 "
                "(the leg modes are resonant, underdamped oscillators)"
            )

    @property
    def natural_frequency_hz(self) -> float:
        """Free-leg (flight) natural frequency sqrt(k/m) / 2 pi (Hz)."""
        return math.sqrt(self.stiffness_npm / self.modal_mass_kg) / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """Flight damping ratio b / (2 sqrt(k m)) (dimensionless)."""
        return self.damping_nspm / (2.0 * math.sqrt(self.stiffness_npm * self.modal_mass_kg))


class NondimGroups(NamedTuple):
    """The paper's non-dimensional groups (eqs. 12-16) of mode 1 at one voltage."""

    phi_u: float
    phi_g: float
    zeta: float
    mass_ratio: float
    mode_angle_deg: float
    cor: float
    z_eq_m: float
    natural_frequency_hz: float
    voltage_v: float


@dataclass(frozen=True)
class Robot:
    """A planar lumped milli-robot (see the module docstring for the model).

    Attributes:
        name: preset or user label.
        mass_kg: total mass M (kg).
        modes: the leg modes (at least one, at most four).
        capacitance_f: capacitance of one PZT element (F).
        n_pzt: number of PZT elements driven in parallel by the same square wave.
        max_voltage_v: largest drive amplitude accepted (V).
        reference_voltage_v: voltage at which the non-dimensional groups are quoted (V).
        surface: default contact surface (used on flat ground).
        plastic_speed_mps: impacts whose rebound normal speed ``alpha |v|`` is below this
            are plastic (m/s); ``None`` uses ``1e-3 z_eq omega_1`` at the reference voltage.
        actuator_tau_s: first-order time constant of the drive (s); 0 = ideal square wave.
        energy_convention: ``"bipolar"`` (energy per switch 1/2 C dV^2: a +/-V wave swings
            2V) or ``"literal"`` (the paper's eq. 20, 1/2 C V^2 per switch).
        parasitic_factor: multiplies the charging energy (>= 1 models wiring parasitics;
            the paper measured 7 uJ against 3.2 uJ calculated).
        gravity_mps2: gravitational acceleration (m/s^2).
        body_length_m, body_height_m: body dimensions for reports and rendering (m).
        spread_sd: default relative standard deviation of fabrication spread.
        source: where the numbers come from.
    """

    name: str
    mass_kg: float
    modes: tuple[LegMode, ...]
    capacitance_f: float = 4e-9
    n_pzt: int = 1
    max_voltage_v: float = 200.0
    reference_voltage_v: float = 120.0
    surface: Surface = field(default_factory=Surface)
    plastic_speed_mps: float | None = None
    actuator_tau_s: float = 0.0
    energy_convention: str = "bipolar"
    parasitic_factor: float = 1.0
    gravity_mps2: float = GRAVITY_MPS2
    body_length_m: float = 11e-3
    body_height_m: float = 3.2e-3
    spread_sd: float = 0.05
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a str, got {self.name!r}")
        object.__setattr__(self, "mass_kg", check.positive("mass_kg", self.mass_kg, "kg"))
        modes = tuple(self.modes) if isinstance(self.modes, (list, tuple)) else None
        if not modes or not all(isinstance(m, LegMode) for m in modes):
            raise TypeError("modes must be a non-empty sequence of LegMode")
        if len(modes) > 4:
            raise ValueError(f"at most 4 leg modes are supported, got {len(modes)}")
        object.__setattr__(self, "modes", modes)
        object.__setattr__(
            self, "capacitance_f", check.positive("capacitance_f", self.capacitance_f, "F")
        )
        object.__setattr__(self, "n_pzt", check.integer("n_pzt", self.n_pzt, 1, 1000))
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
        if not isinstance(self.surface, Surface):
            raise TypeError(f"surface must be a Surface, got {self.surface!r}")
        if self.plastic_speed_mps is not None:
            object.__setattr__(
                self,
                "plastic_speed_mps",
                check.non_negative("plastic_speed_mps", self.plastic_speed_mps, "m/s"),
            )
        object.__setattr__(
            self, "actuator_tau_s", check.non_negative("actuator_tau_s", self.actuator_tau_s, "s")
        )
        check.choice("energy_convention", self.energy_convention, ENERGY_CONVENTIONS)
        object.__setattr__(
            self, "parasitic_factor", check.positive("parasitic_factor", self.parasitic_factor)
        )
        object.__setattr__(
            self, "gravity_mps2", check.non_negative("gravity_mps2", self.gravity_mps2, "m/s^2")
        )
        object.__setattr__(
            self, "body_length_m", check.positive("body_length_m", self.body_length_m, "m")
        )
        object.__setattr__(
            self, "body_height_m", check.positive("body_height_m", self.body_height_m, "m")
        )
        object.__setattr__(self, "spread_sd", check.in_range("spread_sd", self.spread_sd, 0, 0.3))

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_groups(
        cls,
        *,
        phi_u: float,
        phi_g: float,
        zeta: float,
        mode_angle_deg: float,
        natural_frequency_hz: float,
        mass_kg: float,
        at_voltage_v: float,
        mass_ratio: float | None = None,
        cor: float = 0.588,
        decomposition: str = "paper",
        name: str = "custom",
        **robot_kwargs: object,
    ) -> Robot:
        """Build a single-mode robot from the paper's non-dimensional groups.

        The groups are tied by the identity ``phi_u - 1 = phi_g / mass_ratio`` (docs/model.md
        Sec. 9): give two of ``(phi_u, phi_g, mass_ratio)`` and the third is implied; if
        all three are given they must agree to 1e-6 relative, else ``ValueError`` reports
        the implied value. Dimensional values follow with ``omega_n = 2 pi f_n``,
        ``m = mass_ratio M``, ``k = m omega_n^2``, ``z_eq = g / (phi_g omega_n^2)``,
        ``u0 = phi_u k z_eq`` (at ``at_voltage_v``), ``b = 2 zeta sqrt(k m)``.
        """
        phi_u = check.positive("phi_u", phi_u)
        phi_g = check.positive("phi_g", phi_g)
        if phi_u <= 1.0:
            raise ValueError(
                f"phi_u must be > 1 (the actuator must be able to lift the robot), got {phi_u}"
            )
        implied_ratio = phi_g / (phi_u - 1.0)
        if mass_ratio is None:
            mass_ratio = implied_ratio
        else:
            mass_ratio = check.positive("mass_ratio", mass_ratio)
            if abs(mass_ratio - implied_ratio) > 1e-6 * implied_ratio:
                raise ValueError(
                    f"mass_ratio={mass_ratio} contradicts phi_u - 1 = phi_g / mass_ratio: "
                    f"phi_u={phi_u} and phi_g={phi_g} imply mass_ratio={implied_ratio:.6g}"
                )
        zeta = check.in_range("zeta", zeta, 0.0, 0.999, high_open=True)
        f_n = check.positive("natural_frequency_hz", natural_frequency_hz, "Hz")
        mass = check.positive("mass_kg", mass_kg, "kg")
        volts = check.positive("at_voltage_v", at_voltage_v, "V")
        g = float(robot_kwargs.get("gravity_mps2", GRAVITY_MPS2))
        omega = 2.0 * math.pi * f_n
        modal_mass = mass_ratio * mass
        stiffness = modal_mass * omega**2
        z_eq = g / (phi_g * omega**2)
        u0 = phi_u * stiffness * z_eq
        mode = LegMode(
            modal_mass_kg=modal_mass,
            stiffness_npm=stiffness,
            damping_nspm=2.0 * zeta * math.sqrt(stiffness * modal_mass),
            gain_npv=u0 / volts,
            direction=mode_direction(mode_angle_deg, decomposition),
        )
        surface = robot_kwargs.pop("surface", None) or Surface(cor=cor)
        robot_kwargs.setdefault("reference_voltage_v", volts)
        return cls(name=name, mass_kg=mass, modes=(mode,), surface=surface, **robot_kwargs)

    # ---------------------------------------------------------------- derived values
    def groups(self, voltage_v: float | None = None) -> NondimGroups:
        """Non-dimensional groups of mode 1 at ``voltage_v`` (default: reference voltage).

        Dimensional parameters are fixed, so the groups change with voltage (docs/model.md Sec. 9).
        """
        volts = (
            self.reference_voltage_v
            if voltage_v is None
            else check.positive("voltage_v", voltage_v, "V")
        )
        mode = self.modes[0]
        omega = 2.0 * math.pi * mode.natural_frequency_hz
        u0 = mode.gain_npv * volts
        z_eq = (u0 - self.mass_kg * self.gravity_mps2) / mode.stiffness_npm
        ey, ez = mode.direction
        return NondimGroups(
            phi_u=u0 / (mode.stiffness_npm * z_eq) if z_eq != 0 else math.inf,
            phi_g=self.gravity_mps2 / (z_eq * omega**2) if z_eq != 0 else math.inf,
            zeta=mode.damping_ratio,
            mass_ratio=mode.modal_mass_kg / self.mass_kg,
            mode_angle_deg=math.degrees(math.asin(max(-1.0, min(1.0, ey)))),
            cor=self.surface.cor,
            z_eq_m=z_eq,
            natural_frequency_hz=mode.natural_frequency_hz,
            voltage_v=volts,
        )

    @property
    def resolved_plastic_speed_mps(self) -> float:
        """Plastic-impact threshold actually used (m/s)."""
        if self.plastic_speed_mps is not None:
            return self.plastic_speed_mps
        mode = self.modes[0]
        omega = 2.0 * math.pi * mode.natural_frequency_hz
        z_eq = abs(mode.gain_npv * self.reference_voltage_v - self.mass_kg * self.gravity_mps2)
        return 1e-3 * (z_eq / mode.stiffness_npm) * omega

    @property
    def total_capacitance_f(self) -> float:
        """Capacitance of all PZT elements together (F)."""
        return self.capacitance_f * self.n_pzt

    def switch_energy_j(self, v_from: float, v_to: float) -> float:
        """Charging energy (J) of one drive switch from ``v_from`` to ``v_to`` (V)."""
        c = self.total_capacitance_f * self.parasitic_factor
        if self.energy_convention == "bipolar":
            return 0.5 * c * (v_to - v_from) ** 2
        return 0.5 * c * v_to**2

    def replace(self, **changes: object) -> Robot:
        """A copy with some fields changed (checked again)."""
        return dataclasses.replace(self, **changes)

    def with_spread(
        self,
        rng: np.random.Generator | int | None,
        sd: float | None = None,
        parameters: Sequence[str] = ("stiffness", "damping"),
    ) -> Robot:
        """A fabrication realisation: each named parameter times ``1 + sd * N(0, 1)``.

        The paper's "5 % resolution error" (docs/model.md Sec. 11.14) is the default: independent
        Gaussian factors with ``sd = spread_sd`` on every mode's stiffness and damping.
        ``parameters`` may name any of ``SPREAD_PARAMETERS``. Factors below 0.2 (more than
        4 sd at the default) are redrawn so that no parameter changes sign; a drawn CoR
        above 1 is set to 1 (a restitution coefficient cannot exceed 1).
        """
        generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        rel = self.spread_sd if sd is None else check.in_range("sd", sd, 0.0, 0.3)
        names = tuple(parameters)
        for name in names:
            check.choice("parameters", name, SPREAD_PARAMETERS)

        def factor() -> float:
            while True:
                value = 1.0 + rel * generator.standard_normal()
                if value >= 0.2:
                    return value

        modes = []
        for mode in self.modes:
            changes: dict[str, float] = {}
            for name, attr in (
                ("stiffness", "stiffness_npm"),
                ("damping", "damping_nspm"),
                ("modal_mass", "modal_mass_kg"),
                ("gain", "gain_npv"),
            ):
                if name in names:
                    changes[attr] = getattr(mode, attr) * factor()
            modes.append(dataclasses.replace(mode, **changes))
        robot_changes: dict[str, object] = {"modes": tuple(modes)}
        if "mass" in names:
            robot_changes["mass_kg"] = self.mass_kg * factor()
        if "cor" in names:
            robot_changes["surface"] = dataclasses.replace(
                self.surface, cor=min(1.0, self.surface.cor * factor())
            )
        if "capacitance" in names:
            robot_changes["capacitance_f"] = self.capacitance_f * factor()
        return dataclasses.replace(self, **robot_changes)

    def describe(self) -> str:
        """A short human-readable summary with units."""
        lines = [f"{self.name}: M = {self.mass_kg * 1e3:.4g} g, {len(self.modes)} leg mode(s)"]
        for i, mode in enumerate(self.modes, 1):
            lines.append(
                f"  mode {i}: m = {mode.modal_mass_kg * 1e3:.4g} g, "
                f"f_n = {mode.natural_frequency_hz:.1f} Hz, zeta = {mode.damping_ratio:.3f}, "
                f"kappa = {mode.gain_npv * 1e3:.4g} mN/V, e = ({mode.direction[0]:.3f}, "
                f"{mode.direction[1]:.3f})"
            )
        lines.append(
            f"  C = {self.capacitance_f * 1e9:.3g} nF x {self.n_pzt} PZT, V_max = "
            f"{self.max_voltage_v:g} V, alpha = {self.surface.cor:g}, "
            f"mu = {self.surface.friction:g}"
        )
        return "\n".join(lines)
