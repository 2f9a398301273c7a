"""The simple-span slab-and-girder bridge (report section 2.2): :class:`PlateBridge`, the
values the report leaves open (materials, B.P.R. slab widths) with their reasons, and the
report's bridges (:func:`bpr_bridge`, :func:`five_girder_bridge`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import InputError, Interval, check_at, check_nonnegative, check_positive
from ..sections import STEEL_MODULUS_PA
from ..sections import section as _section
from ..units import FT, IN, KSI, LBF, G

__all__ = [
    "PlateBridge",
    "girder_values",
    "read_only",
    "bpr_bridge",
    "five_girder_bridge",
    "STEEL_MODULUS_PA",
    "STEEL_SHEAR_MODULUS_PA",
    "CONCRETE_MODULUS_PA",
    "CONCRETE_POISSON",
    "CONCRETE_UNIT_WEIGHT_N_M3",
    "BPR_SLAB_WIDTH_FT",
]

# --------------------------------------------------------------------------- assumed values
#: Shear modulus of steel for girder torsion constants, 11200 ksi (AISC).
STEEL_SHEAR_MODULUS_PA = 11200.0 * KSI
#: Concrete modulus.  The report gives none.  Table 3.7 prints f_b for six girders of
#: the same 60 ft five-girder bridge; each printed frequency (to +-0.005 Hz) bounds
#: E_c / (1 - nu^2) and the six bounds overlap in 4351 to 4513 ksi.  4350 ksi with
#: nu = 0.15 gives E_c / (1 - nu^2) = 4450 ksi, inside that band (checked in tests).
CONCRETE_MODULUS_PA = 4350.0 * KSI
#: Poisson's ratio of the slab (the usual 0.15 for concrete) in D = E h^3 / 12 (1 - nu^2).
CONCRETE_POISSON = 0.15
#: Unit weight of concrete, 150 pcf: reproduces every printed weight of Tables 3.4
#: and 3.7 with the slab widths below (the 5-girder bridge: 32 ft x 7.5 in x 150 pcf
#: = 3.0 k/ft = 180 kip / 60 ft exactly).
CONCRETE_UNIT_WEIGHT_N_M3 = 150.0 * LBF / FT**3
#: Slab width b of the B.P.R. bridges (edge girder to edge girder).  The printed
#: weights of Table 3.4 imply a slab of 23.0 ft (28 ft roadway) and 39.0 ft (44 ft
#: roadway) at 150 pcf for every span, i.e. the roadway less 5 ft; the girders are
#: spaced b / p (7.67 ft and 7.80 ft).
BPR_SLAB_WIDTH_FT = {28: 23.0, 44: 39.0}


def read_only(a: np.ndarray) -> np.ndarray:
    """``a``, made read-only (the bridge's cached arrays are shared)."""
    a.setflags(write=False)
    return a


def girder_values(n: int, interior: float, exterior: float) -> np.ndarray:
    """A property of each of ``n`` girders: ``exterior`` for the two outer ones, ``interior`` between."""
    arr = np.full(n, float(interior))
    if n >= 2:
        arr[0] = arr[-1] = float(exterior)
    return arr


@dataclass(frozen=True)
class PlateBridge:
    """A simple-span slab-and-girder bridge (SI).

    Parameters
    ----------
    span_m : float
        Span L, m.
    width_m : float
        Slab width b between the exterior girders, m (c = b / L).
    n_girders : int
        Number of girders p + 1 (1 to 15), uniformly spaced b / p; a single girder
        sits on the centre line.
    slab_D_N_m : float
        Flexural rigidity of the slab per unit width D, N m.
    slab_mass_kg_m2 : float
        Slab mass per unit area mu, kg/m^2.
    EI_interior_N_m2, EI_exterior_N_m2 : float
        Flexural rigidity (E_b I_b)_i of an interior / exterior girder, N m^2
        (exterior defaults to interior).
    mass_interior_kg_m, mass_exterior_kg_m : float
        Mass per length (m_b)_i of an interior / exterior girder, kg/m.
    GJ_interior_N_m2, GJ_exterior_N_m2 : float
        Torsional rigidity (G_b J_b)_i, N m^2 (default 0: open WF sections).
    name : str
        Label.
    """

    span_m: float
    width_m: float
    n_girders: int
    slab_D_N_m: float
    slab_mass_kg_m2: float
    EI_interior_N_m2: float
    mass_interior_kg_m: float
    EI_exterior_N_m2: float | None = None
    mass_exterior_kg_m: float | None = None
    GJ_interior_N_m2: float = 0.0
    GJ_exterior_N_m2: float | None = None
    name: str = ""

    #: the bounds of the dimensionless inputs, once (the case tables' keys read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {
        "n_girders": Interval(1, 15, integer=True),
        "concrete_poisson": Interval(0.0, 0.5, hi_open=True),
    }

    def __post_init__(self):
        w = f"PlateBridge {self.name!r}" if self.name else "PlateBridge"
        check_at(check_positive, "span_m", self.span_m, w)
        check_at(check_positive, "width_m", self.width_m, w)
        self.BOUNDS["n_girders"].check("n_girders", self.n_girders, w)
        check_at(check_positive, "slab_D_N_m", self.slab_D_N_m, w)
        check_at(check_nonnegative, "slab_mass_kg_m2", self.slab_mass_kg_m2, w)
        check_at(check_positive, "EI_interior_N_m2", self.EI_interior_N_m2, w)
        check_at(check_positive, "mass_interior_kg_m", self.mass_interior_kg_m, w)
        for k in ("EI_exterior_N_m2", "mass_exterior_kg_m"):
            if getattr(self, k) is None:
                object.__setattr__(self, k, getattr(self, k.replace("exterior", "interior")))
            check_at(check_positive, k, getattr(self, k), w)
        if self.GJ_exterior_N_m2 is None:
            object.__setattr__(self, "GJ_exterior_N_m2", self.GJ_interior_N_m2)
        check_at(check_nonnegative, "GJ_interior_N_m2", self.GJ_interior_N_m2, w)
        check_at(check_nonnegative, "GJ_exterior_N_m2", self.GJ_exterior_N_m2, w)
        object.__setattr__(self, "n_girders", int(self.n_girders))

    # derived -------------------------------------------------------------
    @functools.cached_property
    def girder_eta(self) -> np.ndarray:
        """Transverse positions eta_i = y_i / b of the girders (beam 1 first); read-only."""
        eta = np.array([0.5]) if self.n_girders == 1 else np.linspace(0.0, 1.0, self.n_girders)
        return read_only(eta)

    @property
    def spacing_m(self) -> float:
        return self.width_m / max(self.n_girders - 1, 1)

    @functools.cached_property
    def EI(self) -> np.ndarray:
        return read_only(girder_values(self.n_girders, self.EI_interior_N_m2, self.EI_exterior_N_m2))

    @functools.cached_property
    def GJ(self) -> np.ndarray:
        return read_only(girder_values(self.n_girders, self.GJ_interior_N_m2, self.GJ_exterior_N_m2))

    @functools.cached_property
    def girder_mass(self) -> np.ndarray:
        return read_only(girder_values(self.n_girders, self.mass_interior_kg_m, self.mass_exterior_kg_m))

    @property
    def mass_per_length_kg_m(self) -> float:
        """mu b + sum (m_b)_i, kg/m."""
        return self.slab_mass_kg_m2 * self.width_m + float(self.girder_mass.sum())

    @property
    def weight_N(self) -> float:
        """Total weight of the bridge, N."""
        return self.mass_per_length_kg_m * self.span_m * G

    @property
    def reference_girder(self) -> int:
        """Index i0 of the reference girder of w0 = W L^3 / (E_b I_b)_i0 (an interior one)."""
        return 1 if self.n_girders >= 3 else 0

    @property
    def beam_frequency_Hz(self) -> float:
        """f_b of eq. 2-44: the bridge as one beam, f^2 = pi^2/(4 L^4) (Db + sum EI)/(mu b + sum m)."""
        L = self.span_m
        return (
            math.pi
            / (2.0 * L * L)
            * math.sqrt((self.slab_D_N_m * self.width_m + float(self.EI.sum())) / self.mass_per_length_kg_m)
        )

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(f"beam {i + 1}" for i in range(self.n_girders))

    def location_info(self, section_x_over_L: float = 0.5, wheels=None) -> dict[str, dict]:
        """Where each girder's output point is: ``"beam i" -> {location_y_m, location_eta,
        location_y_from_centerline_m, location_x_m, location_x_over_Lb,
        location_x_from_midspan_m, location_span, location_label}``.  y across the deck from
        beam 1 (the left edge, eta = y/b = 0), m; x along the span from the left support at the
        output section ``section_x_over_L``, m.  ``wheels`` (``label -> eta``) adds each wheel's
        path across the deck (its x moves with the axle)."""
        b, L = self.width_m, self.span_m
        xo = float(section_x_over_L)
        at = "midspan" if abs(xo - 0.5) <= 1e-12 else f"x/L = {xo:g}"
        out = {}
        for i, (lab, eta) in enumerate(zip(self.labels, self.girder_eta, strict=True)):
            edge = " (left edge girder)" if i == 0 else " (right edge girder)" if i == self.n_girders - 1 else ""
            out[lab] = {
                "location_y_m": float(eta) * b,
                "location_eta": float(eta),
                "location_y_from_centerline_m": (float(eta) - 0.5) * b,
                "location_x_m": xo * L,
                "location_x_over_Lb": xo,
                "location_x_from_midspan_m": (xo - 0.5) * L,
                "location_span": 1,
                "location_label": f"{lab}{edge} at {at}",
            }
        for lab, eta in (wheels or {}).items():
            out[lab] = {
                "location_y_m": float(eta) * b,
                "location_eta": float(eta),
                "location_y_from_centerline_m": (float(eta) - 0.5) * b,
                "location_label": f"{lab} path (moves with the axle)",
            }
        return out

    def to_dict(self) -> dict:
        return {
            "span_m": self.span_m,
            "width_m": self.width_m,
            "n_girders": self.n_girders,
            "slab_D_N_m": self.slab_D_N_m,
            "slab_mass_kg_m2": self.slab_mass_kg_m2,
            "EI_interior_N_m2": self.EI_interior_N_m2,
            "EI_exterior_N_m2": self.EI_exterior_N_m2,
            "mass_interior_kg_m": self.mass_interior_kg_m,
            "mass_exterior_kg_m": self.mass_exterior_kg_m,
            "GJ_interior_N_m2": self.GJ_interior_N_m2,
            "GJ_exterior_N_m2": self.GJ_exterior_N_m2,
        }

    @classmethod
    def from_dimensions(
        cls,
        span_m: float,
        width_m: float,
        n_girders: int,
        slab_thickness_m: float,
        interior_section: str | None = None,
        exterior_section: str | None = None,
        *,
        interior_I_m4: float | None = None,
        interior_weight_N_m: float | None = None,
        exterior_I_m4: float | None = None,
        exterior_weight_N_m: float | None = None,
        concrete_modulus_Pa: float = CONCRETE_MODULUS_PA,
        concrete_poisson: float = CONCRETE_POISSON,
        concrete_unit_weight_N_m3: float = CONCRETE_UNIT_WEIGHT_N_M3,
        steel_modulus_Pa: float = STEEL_MODULUS_PA,
        interior_GJ_N_m2: float | None = None,
        exterior_GJ_N_m2: float | None = None,
        interior_J_m4: float | None = None,
        exterior_J_m4: float | None = None,
        steel_shear_modulus_Pa: float = STEEL_SHEAR_MODULUS_PA,
        name: str = "",
    ) -> PlateBridge:
        """Bridge from dimensions, as the report's program reads them (sec. 2.2.4).

        Parameters
        ----------
        span_m, width_m : float
            Span L and slab width b, m.
        n_girders : int
            p + 1.
        slab_thickness_m : float
            Slab thickness h, m: D = E_c h^3 / (12 (1 - nu^2)), mu = gamma_c h / g.
        interior_section, exterior_section : str, optional
            WF section names (:func:`bridgevib.sections.section`), giving I and weight;
            or give ``interior_I_m4`` and ``interior_weight_N_m`` (and exterior ones).
        concrete_modulus_Pa, concrete_poisson, concrete_unit_weight_N_m3 : float
            E_c, nu, gamma_c (defaults: the module constants, with their reasons).
        steel_modulus_Pa : float
            E_b of the girders.
        interior_GJ_N_m2, exterior_GJ_N_m2 : float, optional
            Torsional rigidities (G_b J_b)_i, N m^2 (default 0; exterior defaults to interior).
        interior_J_m4, exterior_J_m4 : float, optional
            St-Venant torsion constants J_b, m^4, instead of the rigidities: GJ = G_b J_b.
        steel_shear_modulus_Pa : float
            G_b for ``*_J_m4`` (default 11200 ksi).
        """
        w = "PlateBridge.from_dimensions"
        check_at(check_positive, "slab_thickness_m", slab_thickness_m, w)
        check_at(check_positive, "concrete_modulus_Pa", concrete_modulus_Pa, w)
        PlateBridge.BOUNDS["concrete_poisson"].check("concrete_poisson", concrete_poisson, w)
        check_at(check_positive, "concrete_unit_weight_N_m3", concrete_unit_weight_N_m3, w)
        check_at(check_positive, "steel_modulus_Pa", steel_modulus_Pa, w)

        def girder(sec, I, wt, which):
            if sec is not None:
                s = _section(sec)
                return s.I_m4, s.weight_N_m
            if I is None or wt is None:
                raise InputError(
                    f"{which}_section", sec, f"a WF section name or both {which}_I_m4 and {which}_weight_N_m", w
                )
            return check_at(check_positive, f"{which}_I_m4", I, w), check_at(
                check_positive, f"{which}_weight_N_m", wt, w
            )

        def torsion(GJ, J, which):
            if GJ is not None and J is not None:
                raise InputError(f"{which}_J_m4", J, f"absent when {which}_GJ_N_m2 is given", w)
            if J is not None:
                check_at(check_positive, "steel_shear_modulus_Pa", steel_shear_modulus_Pa, w)
                return steel_shear_modulus_Pa * check_at(check_nonnegative, f"{which}_J_m4", J, w)
            return GJ

        GJi = torsion(interior_GJ_N_m2, interior_J_m4, "interior")
        GJe = torsion(exterior_GJ_N_m2, exterior_J_m4, "exterior")
        Ii, wi = girder(interior_section, interior_I_m4, interior_weight_N_m, "interior")
        if exterior_section is None and exterior_I_m4 is None:
            Ie, we = Ii, wi
        else:
            Ie, we = girder(exterior_section, exterior_I_m4, exterior_weight_N_m, "exterior")
        h = slab_thickness_m
        D = concrete_modulus_Pa * h**3 / (12.0 * (1.0 - concrete_poisson**2))
        return cls(
            span_m=span_m,
            width_m=width_m,
            n_girders=n_girders,
            slab_D_N_m=D,
            slab_mass_kg_m2=concrete_unit_weight_N_m3 * h / G,
            EI_interior_N_m2=steel_modulus_Pa * Ii,
            mass_interior_kg_m=wi / G,
            EI_exterior_N_m2=steel_modulus_Pa * Ie,
            mass_exterior_kg_m=we / G,
            GJ_interior_N_m2=0.0 if GJi is None else GJi,
            GJ_exterior_N_m2=GJe,
            name=name,
        )


# --------------------------------------------------------------------------- presets
def bpr_bridge(roadway_ft: int, span_ft: float, girder: str | None = None, **kw) -> PlateBridge:
    """A B.P.R. standard bridge of Table 3.4.

    Parameters
    ----------
    roadway_ft : {28, 44}
        28 ft roadway (H15-44): 4 girders, 7 in slab; 44 ft roadway (HS20-44): 6 girders,
        7.5 in slab.  Slab width b from :data:`BPR_SLAB_WIDTH_FT`.
    span_ft : float
        Span; girder from Table 3.4 when ``girder`` is not given (spans 20, 25, ..., 70).
    girder : str, optional
        WF section.
    kw :
        Passed to :meth:`PlateBridge.from_dimensions` (concrete modulus, ...).
    """
    table = {
        28: {
            20: "21WF55",
            25: "24WF68",
            30: "24WF76",
            35: "27WF94",
            40: "30WF108",
            45: "33WF118",
            50: "33WF130",
            60: "36WF160",
            70: "36WF230",
        },
        44: {
            20: "21WF62",
            25: "24WF76",
            30: "27WF94",
            35: "30WF116",
            40: "33WF130",
            45: "36WF150",
            50: "36WF170",
            60: "36WF230",
            70: "36WF300",
        },
    }
    if roadway_ft not in table:
        raise InputError("roadway_ft", roadway_ft, "28 or 44 (the B.P.R. bridges of Table 3.4)")
    if girder is None:
        if span_ft not in table[roadway_ft]:
            raise InputError(
                "span_ft", span_ft, "one of " + ", ".join(map(str, table[roadway_ft])) + " (or give the girder)"
            )
        girder = table[roadway_ft][span_ft]
    ng, h = (4, 7.0) if roadway_ft == 28 else (6, 7.5)
    return PlateBridge.from_dimensions(
        span_ft * FT,
        BPR_SLAB_WIDTH_FT[roadway_ft] * FT,
        ng,
        h * IN,
        girder,
        name=f"BPR {roadway_ft} ft roadway {span_ft} ft {girder}",
        **kw,
    )


def five_girder_bridge(girder: str = "36WF230", width_ft: float = 32.0, span_ft: float = 60.0, **kw) -> PlateBridge:
    """The bridge of Tables 3.6 to 3.13: 8 ft girder spacing, 7.5 in slab, 60 ft span.

    ``width_ft`` 24, 32 or 40 gives 4, 5 or 6 girders (Table 3.6); 32 ft is the
    five-girder bridge of Tables 3.7 to 3.13.
    """
    ng = width_ft / 8.0 + 1
    if not float(ng).is_integer():
        raise InputError("width_ft", width_ft, "a multiple of the 8 ft girder spacing")
    return PlateBridge.from_dimensions(
        span_ft * FT, width_ft * FT, int(ng), 7.5 * IN, girder, name=f"{int(ng)}-girder {span_ft:g} ft {girder}", **kw
    )
