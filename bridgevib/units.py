"""Units: SI inside the kernels, the report's US units accepted at the edges.

Case files and grids name every dimensional input with a unit suffix
(``span_ft`` or ``span_m``, ``speed_mph`` or ``speed_m_s``); :data:`UNITS` gives each
dimension's suffixes and their factors to SI (the case-file schema, :mod:`bridgevib.schema`,
reads the keys with it).  Output columns carry their unit in
their name (``acceleration_m_s2`` or, on request, ``acceleration_in_s2``).
"""

from __future__ import annotations

FT = 0.3048  # m
IN = 0.0254  # m
KIP = 4448.2216152605  # N
LBF = KIP / 1000.0
MPH = 0.44704  # m/s
KMH = 1.0 / 3.6
KSI = KIP / IN**2  # Pa
PSI = KSI / 1000.0
G = 9.80665  # m/s^2 (standard gravity)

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
    "mass": {"kg": 1.0, "t": 1e3, "lb": 0.45359237},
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
    "damping": {"N_s_m": 1.0, "kN_s_m": 1e3, "lbf_s_in": LBF / IN, "kip_s_in": KIP / IN},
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
