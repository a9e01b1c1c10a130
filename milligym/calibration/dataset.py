"""What a calibration is fitted to: measured points, relations between points, and
envelopes (bounds on the extreme of a quantity over a region of drives).

=================  =========================================================
quantity           meaning (ensemble mean over seeded 5 % realisations)
=================  =========================================================
``speed_mps``      mean forward CoM speed over the averaging window (m/s)
``jump_m``         CoM peak-to-peak height over the window (m)
``com_max_m``      highest CoM above the ground under the foot in the window (m)
``clearance_m``    per-cycle maximum foot height, averaged over cycles (m)
``hop_fraction``   fraction of realisations whose gait is ``hop``
``tumble_fraction`` fraction of realisations that tumbled
``walk_fraction``  fraction of realisations whose gait is ``walk`` (a foot always down)
``eta``            cost of transport, paper eq. 21 (dimensionless)
=================  =========================================================

A measurement's ``kind`` is ``"target"`` (relative error counts), ``"upper"`` or
``"lower"`` (a bound: only a violation counts). A relation requires
``lhs / rhs >= min_ratio``; each side is a point ``[quantity, frequency, voltage]`` or an
envelope's extreme ``["envelope", name]``. An envelope takes the ``max`` (or ``min``) of
the per-cell ensemble means over a grid of drives, optionally only over cells of one
regime (``"hop"``: at least 3 in 4 realisations hop; ``"non_hop"``: at most 1 in 4 do) and
without cells where most realisations tumble (a robot that tumbles there is bounded by
its tumbling, not by the envelope: "unless it tumbles"); with ``kind`` ``"upper"`` /
``"lower"`` it is itself a bound, with ``"none"`` it only feeds relations.

In JSON, an envelope's grid axes are lists or ``{"geom": [low, high, n]}`` /
``{"lin": [low, high, n]}``.
"""

from __future__ import annotations

import csv
import functools
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from milligym import _checks as check

QUANTITIES = (
    "speed_mps",
    "jump_m",
    "com_max_m",
    "clearance_m",
    "hop_fraction",
    "tumble_fraction",
    "walk_fraction",
    "eta",
)
KINDS = ("target", "upper", "lower")
ENVELOPE_KINDS = ("upper", "lower", "none")
AGGREGATES = ("max", "min")
CELLS = ("all", "hop", "non_hop")
#: regular hopping: at least this share of realisations hop (the gait map's rule)
HOP_CELL_FRACTION = 0.75
DATA_DIR = Path(__file__).resolve().parents[1] / "data"


@dataclass(frozen=True)
class Measurement:
    """One measured (or required) quantity at a constant excitation."""

    quantity: str
    frequency_hz: float
    voltage_v: float
    value: float
    kind: str = "target"
    sd: float = 0.0
    weight: float = 1.0
    source: str = ""

    def __post_init__(self) -> None:
        check.choice("quantity", self.quantity, QUANTITIES)
        check.choice("kind", self.kind, KINDS)
        check.positive("frequency_hz", self.frequency_hz, "Hz")
        check.non_negative("voltage_v", self.voltage_v, "V")
        check.real_number("value", self.value)
        check.non_negative("sd", self.sd)
        check.non_negative("weight", self.weight)

    @property
    def point(self) -> tuple[float, float]:
        return (float(self.frequency_hz), float(self.voltage_v))


@dataclass(frozen=True)
class Envelope:
    """The ``aggregate`` of ``quantity`` over the grid ``frequencies_hz x voltages_v``."""

    name: str
    quantity: str
    frequencies_hz: tuple[float, ...]
    voltages_v: tuple[float, ...]
    value: float = 0.0
    kind: str = "upper"
    aggregate: str = "max"
    cells: str = "all"
    exclude_tumbled: bool = True
    weight: float = 1.0
    source: str = ""

    def __post_init__(self) -> None:
        check.choice("quantity", self.quantity, QUANTITIES)
        check.choice("kind", self.kind, ENVELOPE_KINDS)
        check.choice("aggregate", self.aggregate, AGGREGATES)
        check.choice("cells", self.cells, CELLS)
        if not self.frequencies_hz or not self.voltages_v:
            raise ValueError(f"envelope {self.name!r}: its grid needs frequencies and voltages")
        for f in self.frequencies_hz:
            check.positive("envelope frequency", f, "Hz")
        for v in self.voltages_v:
            check.non_negative("envelope voltage", v, "V")
        check.real_number("value", self.value)
        check.non_negative("weight", self.weight)

    @property
    def points(self) -> list[tuple[float, float]]:
        return [(float(f), float(v)) for v in self.voltages_v for f in self.frequencies_hz]


@dataclass(frozen=True)
class Relation:
    """``lhs / rhs >= min_ratio``; each side is ``(quantity, frequency, voltage)`` or
    ``("envelope", name)``."""

    name: str
    lhs: tuple
    rhs: tuple
    min_ratio: float
    weight: float = 1.0
    source: str = ""

    def __post_init__(self) -> None:
        for side in (self.lhs, self.rhs):
            if len(side) == 2 and side[0] == "envelope":
                continue
            if len(side) != 3:
                raise ValueError(
                    f"relation {self.name!r}: a side is [quantity, frequency_hz, voltage_v] "
                    f"or ['envelope', name], got {list(side)!r}"
                )
            check.choice("quantity", side[0], QUANTITIES)
        check.positive("min_ratio", self.min_ratio)


@dataclass
class Dataset:
    """Measurements, envelopes and relations for one robot, with provenance."""

    name: str
    measurements: list[Measurement]
    relations: list[Relation] = field(default_factory=list)
    description: str = ""
    envelopes: list[Envelope] = field(default_factory=list)

    def __post_init__(self) -> None:
        names = [e.name for e in self.envelopes]
        if len(set(names)) != len(names):
            raise ValueError(f"dataset {self.name!r}: envelope names repeat: {names}")
        for rel in self.relations:
            for side in (rel.lhs, rel.rhs):
                if side[0] == "envelope" and side[1] not in names:
                    raise ValueError(
                        f"relation {rel.name!r} names envelope {side[1]!r}; defined: {names}"
                    )

    @property
    def points(self) -> list[tuple[float, float]]:
        pts: list[tuple[float, float]] = []
        seen: set[tuple[float, float]] = set()

        def add(pt: tuple[float, float]) -> None:
            if pt not in seen:
                seen.add(pt)
                pts.append(pt)

        for m in self.measurements:
            add(m.point)
        for rel in self.relations:
            for side in (rel.lhs, rel.rhs):
                if side[0] != "envelope":
                    add((float(side[1]), float(side[2])))
        for env in self.envelopes:
            for pt in env.points:
                add(pt)
        return pts

    def fitted_sources(
        self,
        quantities: Sequence[str],
        frequencies_hz: tuple[float, float],
        voltages_v: Sequence[float] | None = None,
    ) -> list[str]:
        """Sources of the measurements, envelope cells and relation sides of any of
        ``quantities`` at a frequency inside ``frequencies_hz`` (low, high; Hz) and a
        voltage in ``voltages_v`` (V; ``None``: any): what a fit to this dataset targeted
        there. Empty if nothing."""
        low, high = frequencies_hz

        def inside(quantity: str, f: float, v: float) -> bool:
            return (
                quantity in quantities
                and low <= f <= high
                and (voltages_v is None or any(math.isclose(v, u) for u in voltages_v))
            )

        found = [m.source or m.quantity for m in self.measurements if inside(m.quantity, *m.point)]
        found += [
            e.source or e.name
            for e in self.envelopes
            if any(inside(e.quantity, f, v) for f, v in e.points)
        ]
        found += [
            r.source or r.name
            for r in self.relations
            if any(side[0] != "envelope" and inside(*side) for side in (r.lhs, r.rhs))
        ]
        return list(dict.fromkeys(found))

    def envelope(self, name: str) -> Envelope:
        return next(e for e in self.envelopes if e.name == name)

    @classmethod
    def load(cls, path: str | Path) -> Dataset:
        """Read a dataset from JSON (measurements, envelopes, relations) or CSV
        (measurements)."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"dataset file {str(path)!r} does not exist")
        try:
            if path.suffix == ".csv":
                with path.open(newline="") as handle:
                    rows = list(csv.DictReader(handle))
                return cls(name=path.stem, measurements=[_measurement(row) for row in rows])
            data = json.loads(path.read_text())
            return cls(
                name=data.get("name", path.stem),
                measurements=[_measurement(row) for row in data["measurements"]],
                relations=[
                    Relation(
                        name=r["name"],
                        lhs=tuple(r["lhs"]),
                        rhs=tuple(r["rhs"]),
                        min_ratio=float(r["min_ratio"]),
                        weight=float(r.get("weight", 1.0)),
                        source=r.get("source", ""),
                    )
                    for r in data.get("relations", [])
                ],
                description=data.get("description", ""),
                envelopes=[_envelope(row) for row in data.get("envelopes", [])],
            )
        except (KeyError, TypeError, json.JSONDecodeError) as error:
            raise ValueError(f"dataset file {str(path)!r} is malformed: {error}") from error

    def save(self, path: str | Path) -> None:
        payload = {
            "name": self.name,
            "description": self.description,
            "measurements": [asdict(m) for m in self.measurements],
            "envelopes": [asdict(e) for e in self.envelopes],
            "relations": [asdict(r) for r in self.relations],
        }
        Path(path).write_text(json.dumps(payload, indent=2))


def _measurement(row: dict) -> Measurement:
    def num(key: str, default: float | None = None) -> float:
        value = row.get(key, default)
        if value in (None, ""):
            if default is None:
                raise KeyError(key)
            return default
        return float(value)

    return Measurement(
        quantity=row["quantity"],
        frequency_hz=num("frequency_hz"),
        voltage_v=num("voltage_v"),
        value=num("value"),
        kind=row.get("kind") or "target",
        sd=num("sd", 0.0),
        weight=num("weight", 1.0),
        source=row.get("source", ""),
    )


def grid_axis(spec: Any, name: str) -> tuple[float, ...]:
    """A list of values, or ``{"geom": [low, high, n]}`` / ``{"lin": [low, high, n]}``."""
    if isinstance(spec, dict):
        if len(spec) != 1 or next(iter(spec)) not in ("geom", "lin"):
            raise ValueError(f"{name}: use a list or {{'geom'|'lin': [low, high, n]}}, got {spec}")
        kind, (low, high, n) = next(iter(spec.items()))
        values = (np.geomspace if kind == "geom" else np.linspace)(float(low), float(high), int(n))
        return tuple(float(x) for x in values)
    return tuple(float(x) for x in spec)


def _envelope(row: dict) -> Envelope:
    return Envelope(
        name=row["name"],
        quantity=row["quantity"],
        frequencies_hz=grid_axis(row["frequencies_hz"], "frequencies_hz"),
        voltages_v=grid_axis(row["voltages_v"], "voltages_v"),
        value=float(row.get("value", 0.0)),
        kind=row.get("kind", "upper"),
        aggregate=row.get("aggregate", "max"),
        cells=row.get("cells", "all"),
        exclude_tumbled=bool(row.get("exclude_tumbled", True)),
        weight=float(row.get("weight", 1.0)),
        source=row.get("source", ""),
    )


def builtin_dataset(name: str) -> Dataset:
    """A dataset shipped with milligym (``paper_biped``, ``paper_hexapod``, ...)."""
    path = DATA_DIR / f"{name}.json"
    if not path.is_file():
        available = sorted(p.stem for p in DATA_DIR.glob("paper_*.json"))
        raise ValueError(f"unknown dataset {name!r}; shipped datasets: {', '.join(available)}")
    return Dataset.load(path)


def calibration_families() -> dict[str, tuple[Any, ...]]:
    """Every calibrated family: name -> (factory, parameters, dataset name). The preset of
    the same name (``biped``, ``hexapod``, ``biped_modules``, ...) is the shipped fit."""
    from milligym.physics import families, module_families

    return {**families.FAMILIES, **module_families.MODULE_FAMILIES}


@functools.cache
def fitted_dataset(preset: str) -> Dataset | None:
    """The dataset preset ``preset`` was calibrated to; ``None`` for a robot nothing was
    fitted for (the paper's own ``table2`` and ``mems``, or any other name)."""
    family = calibration_families().get(preset)
    return None if family is None else builtin_dataset(family[2])
