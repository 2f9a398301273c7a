"""Wide-flange girder sections named in the report ("WF", pre-1971 AISC designations).

Each entry: area (in^2), strong-axis moment of inertia I_xx (in^4), weight (kip/ft).
Where the report prints a property (Tables 3.7, 4.6, 5.3, and the totals of Tables
4.3 and 5.2) the printed value is used, because it is what the report's programs
were given; the others are the AISC Manual (6th ed.) values.  The weight per foot is
the number in the designation, which every weight check of Tables 3.4 and 3.7 confirms.

St.-Venant torsion constants of these open sections are a few in^4 against I_xx of
10^3-10^4 in^4; the report gives none, and the engines take GJ = 0 unless a value is
given (see the plate engine's documentation).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import InputError
from .units import FT, IN, KIP, KSI

__all__ = ["Section", "SECTIONS", "section", "STEEL_MODULUS_PA"]

#: Young's modulus of the girders' structural steel, 29 000 ksi.  The report gives none;
#: with it the printed I and W_b of Tables 4.3 and 5.2 give the printed frequencies to 0.1 %
#: (g = 386.1 in/s^2), and both engines use it.
STEEL_MODULUS_PA = 29000.0 * KSI


@dataclass(frozen=True)
class Section:
    """A girder section. Units: in^2, in^4, kip/ft (report units); SI via properties."""

    name: str
    area_in2: float
    I_in4: float
    weight_k_per_ft: float
    source: str

    @property
    def I_m4(self) -> float:
        return self.I_in4 * IN**4

    @property
    def area_m2(self) -> float:
        return self.area_in2 * IN**2

    @property
    def weight_N_m(self) -> float:
        return self.weight_k_per_ft * KIP / FT


_R = "report"
_A = "AISC 6th ed."
SECTIONS: dict[str, Section] = {
    s.name: s
    for s in [
        Section("21WF55", 16.18, 1140.7, 0.055, _A),
        Section("21WF62", 18.23, 1326.8, 0.062, _A),
        Section("24WF68", 20.00, 1814.5, 0.068, _A),
        Section("24WF76", 22.37, 2096.4, 0.076, _A),
        Section("27WF84", 24.8, 2830.0, 0.084, _R + " Table 5.3"),
        Section("27WF94", 27.65, 3266.7, 0.094, _A),
        Section("30WF99", 29.1, 4000.0, 0.099, _R + " Table 5.3"),
        Section("30WF108", 31.77, 4461.0, 0.108, _A),
        Section("30WF116", 34.2, 4930.0, 0.116, _R + " Table 5.3"),
        Section("33WF118", 34.8, 5900.0, 0.118, _R + " Table 5.3"),
        Section("33WF130", 38.26, 6710.0, 0.130, _R + " Table 4.6 (area AISC)"),
        Section("36WF135", 39.8, 7820.0, 0.135, _R + " Tables 3.7, 4.6"),
        Section("36WF150", 44.2, 9030.0, 0.150, _R + " Table 4.6"),
        Section("36WF160", 47.1, 9760.0, 0.160, _R + " Table 3.7"),
        Section("36WF170", 50.0, 10500.0, 0.170, _R + " Tables 3.7, 4.6"),
        Section("36WF182", 53.6, 11300.0, 0.182, _R + " Table 3.7"),
        Section("36WF194", 57.2, 12100.0, 0.194, _R + " Table 3.7"),
        Section("36WF230", 67.7, 15000.0, 0.230, _R + " Table 3.7"),
        Section("36WF245", 72.03, 16100.0, 0.245, _R + " Table 4.3 total (116400 - 19800) / 6"),
        Section("36WF300", 88.17, 20290.2, 0.300, _A),
    ]
}


def section(name: str) -> Section:
    """Look up a section by name ('36WF230'; spaces and case ignored)."""
    key = name.replace(" ", "").upper()
    if key not in SECTIONS:
        raise InputError("girder", name, "one of " + ", ".join(SECTIONS))
    return SECTIONS[key]
