"""Units: SI inside the kernels, the report's US units accepted at the edges.

Case files and grids name every dimensional input with a unit suffix
(``span_ft`` or ``span_m``, ``speed_mph`` or ``speed_m_s``); :func:`parse_quantity`
turns a mapping of such keys into SI values.  Output columns carry their unit in
their name (``acceleration_m_s2`` or, on request, ``acceleration_in_s2``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .errors import InputError

FT = 0.3048  # m
IN = 0.0254  # m
KIP = 4448.2216152605  # N
LBF = KIP / 1000.0
MPH = 0.44704  # m/s
KMH = 1.0 / 3.6
KSI = KIP / IN**2  # Pa
PSI = KSI / 1000.0
G = 9.80665  # m/s^2 (standard gravity)
G_IN_S2 = G / IN  # 386.09 in/s^2

# dimension -> {suffix: factor to SI}
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "ft": FT, "in": IN, "mm": 1e-3, "cm": 1e-2},
    "speed": {"m_s": 1.0, "mph": MPH, "km_h": KMH, "ft_s": FT},
    "force": {"N": 1.0, "kN": 1e3, "kip": KIP, "kips": KIP, "lbf": LBF},
    "force_per_length": {
        "N_m": 1.0,
        "kN_m": 1e3,
        "kip_ft": KIP / FT,
        "k_per_ft": KIP / FT,
        "kip_in": KIP / IN,
        "lbf_ft": LBF / FT,
    },
    "mass_per_length": {"kg_m": 1.0},
    "stiffness": {"N_m": 1.0, "kN_m": 1e3, "kip_in": KIP / IN, "kips_in": KIP / IN, "lbf_in": LBF / IN},
    "modulus": {"Pa": 1.0, "MPa": 1e6, "GPa": 1e9, "ksi": KSI, "psi": PSI},
    "second_moment": {"m4": 1.0, "in4": IN**4, "mm4": 1e-12},
    "area": {"m2": 1.0, "in2": IN**2, "mm2": 1e-6},
    "flexural_rigidity": {"N_m2": 1.0, "kN_m2": 1e3, "kip_in2": KIP * IN**2, "kip_ft2": KIP * FT**2},
    "moment": {"N_m": 1.0, "kN_m": 1e3, "kip_ft": KIP * FT, "kip_in": KIP * IN},
    "acceleration": {"m_s2": 1.0, "in_s2": IN, "g": G, "ft_s2": FT},
    "frequency": {"Hz": 1.0, "cps": 1.0},
    "angle": {"deg": 3.141592653589793 / 180.0, "rad": 1.0},
    "time": {"s": 1.0},
    "weight_density": {"N_m3": 1.0, "pcf": LBF / FT**3, "kN_m3": 1e3},
}

# Output quantities: SI column unit and US column unit with factor SI -> US.
OUTPUT_UNITS: dict[str, tuple[str, str, float]] = {
    "acceleration": ("m_s2", "in_s2", 1.0 / IN),
    "deflection": ("m", "in", 1.0 / IN),
    "moment": ("N_m", "kip_ft", 1.0 / (KIP * FT)),
    "force": ("N", "kip", 1.0 / KIP),
    "dimensionless": ("", "", 1.0),
}

#: Size of each output dimension's US unit in SI (in = 0.0254 m, kip ft = 1355.8 N m, ...):
#: a US-unit column is the SI value divided by it (``acceleration_in_s2 = acceleration_m_s2 / IN``).
US_UNIT_SIZE: dict[str, float] = {"acceleration": IN, "deflection": IN, "moment": KIP * FT, "force": KIP}

#: Location coordinates in SI (column suffix) and their US column: suffix and size in SI.
US_COORDINATE: dict[str, tuple[str, float]] = {"_m": ("_ft", FT)}


def to_si(value: float, dimension: str, unit: str) -> float:
    """Convert ``value`` given in ``unit`` of ``dimension`` to SI."""
    try:
        return float(value) * UNITS[dimension][unit]
    except KeyError:
        raise InputError("unit", unit, "one of " + ", ".join(UNITS.get(dimension, {}))) from None


def from_si(value, dimension: str, unit: str):
    """Convert an SI ``value`` (scalar or array) to ``unit`` of ``dimension``."""
    return value / UNITS[dimension][unit]


def parse_quantity(
    table: Mapping[str, Any], name: str, dimension: str, where: str, default: float | None = None, required: bool = True
):
    """Read field ``name`` from ``table`` whatever unit suffix it carries.

    Exactly one of ``name_<suffix>`` may be present (suffix from :data:`UNITS`).
    Returns ``(si_value, used_key)``; ``(default, None)`` when absent and not required.
    """
    found = [(k, u) for u in UNITS[dimension] for k in [f"{name}_{u}"] if k in table]
    if len(found) > 1:
        raise InputError(name, [k for k, _ in found], "given in one unit only", where)
    if not found:
        if required and default is None:
            allowed = ", ".join(f"{name}_{u}" for u in UNITS[dimension])
            raise InputError(name, None, f"given as one of {allowed}", where)
        return default, None
    key, unit = found[0]
    value = table[key]
    if isinstance(value, (list, tuple)):
        try:
            return [float(v) * UNITS[dimension][unit] for v in value], key
        except (TypeError, ValueError):
            raise InputError(key, value, "a list of numbers", where) from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(key, value, "a number", where)
    return float(value) * UNITS[dimension][unit], key


def quantity_keys(name: str, dimension: str) -> list[str]:
    """All accepted key spellings of a dimensional field."""
    return [f"{name}_{u}" for u in UNITS[dimension]]


def parse_quantities(table: Mapping[str, Any], fields: Mapping[str, tuple[str, str]], where: str) -> dict:
    """Read optional dimensional fields: ``{name: (dimension, target)}`` -> ``{target: SI value}``
    for the fields present in ``table`` (in any unit)."""
    out = {}
    for name, (dimension, target) in fields.items():
        v, _ = parse_quantity(table, name, dimension, where, required=False)
        if v is not None:
            out[target] = v
    return out
