"""Simple-span multi-girder bridge crossed by a single axle (report section 2.2).

The deck is a slab simply supported at x = 0 and x = L and free along its two
long edges, on p + 1 girders uniformly spaced across the width b (beam 1 on the
left edge, eta = 0; beam p + 1 on the right edge, eta = 1).  Interior girders
are alike; the two exterior girders lie on the slab edges and may differ.  The
vehicle is one axle with one or two wheels: a sprung mass (bounce z, roll u) on
linear tire springs and two equal unsprung masses that follow the deck; no
damping anywhere.

* Static problem (eqs. 2-2 to 2-19): Levy series in x (``m0`` terms) times a
  Rayleigh-Ritz expansion across the width in ``n0`` functions Y_-1 = 1,
  Y_0 = 0.5 - eta, Y_n = sin(n pi eta); :func:`static_response`.
* Dynamic problem (eqs. 2-20 to 2-57): w = w0 sin(pi xi) sum f_n(t) Y_n(eta)
  with ``n1`` functions, Lagrange's equations, the linear-acceleration step of
  section 2.2.3 iterated to a tolerance; dynamic deflections and moments from
  the dynamic wheel forces and the bridge inertia forces (eqs. 2-51 to 2-55);
  :func:`simulate_plate`.

The derivation is written out in ``docs/plate_derivation.md``.  Inputs are SI
inside; :class:`PlateParameters` holds the report's dimensionless form and
converts it to an equivalent SI system (eqs. 2-43, 2-44).

Sign conventions: deflection, acceleration and the report's surface deviation
w1 are positive downward; moments positive sagging; interacting forces positive
pressing on the deck.  Surface profiles of :mod:`bridgevib.surface` give
elevations positive UPWARD, so the engine uses ``w1 = -elevation`` under each
wheel path.
"""
from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from ._memo import Memo, fields_except
from .errors import (InputError, StabilityError, ConvergenceError, check_int, check_positive,
                     check_nonnegative, check_range, check_finite)
from .results import Result
from .sections import section as _section
from .surface import SurfaceProfile, LevelSurface, HalfSineProfile
from .units import FT, IN, KIP, KSI, MPH, G, LBF

__all__ = [
    "PlateBridge", "PlateVehicle", "PlateSolver", "PlateParameters",
    "simulate_plate", "static_response", "natural_frequencies_Hz",
    "bpr_bridge", "five_girder_bridge", "standard_vehicle", "y_functions",
    "STEEL_MODULUS_PA", "STEEL_SHEAR_MODULUS_PA", "CONCRETE_MODULUS_PA", "CONCRETE_POISSON", "CONCRETE_UNIT_WEIGHT_N_M3",
    "BPR_SLAB_WIDTH_FT", "TIRE_STIFFNESS_N_M", "STABILITY_RATIO", "MAX_FUNCTIONS", "MAX_TERMS",
]

# --------------------------------------------------------------------------- assumed values
#: Steel modulus, 29000 ksi (the usual value for structural steel; the report gives none).
STEEL_MODULUS_PA = 29000.0 * KSI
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
#: Tire spring of each wheel of the report's vehicles, 6 kip/in (section 3.3.1).
TIRE_STIFFNESS_N_M = 6.0 * KIP / IN
#: dt <= 0.389 T_min: bound of convergence of the iterated linear-acceleration step
#: ((omega dt)^2 / 6 < 1, i.e. dt / T < sqrt(6) / (2 pi) = 0.3898).
STABILITY_RATIO = 0.389
#: Upper limits of the numbers of Y_n functions and of Levy terms (beyond them the
#: quadrature of the Y_n integrals and the conditioning are not checked).
MAX_FUNCTIONS = 40
MAX_TERMS = 200

_GL_X, _GL_W = np.polynomial.legendre.leggauss(400)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


# --------------------------------------------------------------------------- Y functions
def y_functions(n_functions: int, eta, derivative: int = 0) -> np.ndarray:
    """Transverse functions Y_-1 = 1, Y_0 = 0.5 - eta, Y_n = sin(n pi eta) (eq. 2-5).

    Parameters
    ----------
    n_functions : int
        Number of functions (the report's n0, n1 or n2): Y_-1 ... Y_{n_functions-2}.
    eta : array_like
        Transverse coordinate y / b (the report's eta), 0 at beam 1.
    derivative : {0, 1, 2}
        Derivative with respect to eta.

    Returns
    -------
    ndarray, shape (len(eta), n_functions)
    """
    eta = np.atleast_1d(np.asarray(eta, dtype=float))
    out = np.zeros((eta.size, n_functions))
    for k in range(n_functions):
        n = k - 1
        if n == -1:
            out[:, k] = 1.0 if derivative == 0 else 0.0
        elif n == 0:
            out[:, k] = (0.5 - eta) if derivative == 0 else (-1.0 if derivative == 1 else 0.0)
        else:
            a = n * math.pi
            if derivative == 0:
                out[:, k] = np.sin(a * eta)
            elif derivative == 1:
                out[:, k] = a * np.cos(a * eta)
            else:
                out[:, k] = -a * a * np.sin(a * eta)
    return out


@functools.lru_cache(maxsize=None)
def _y_integrals(nf: int):
    """int_0^1 Y Y^T, Y' Y'^T, Y'' Y''^T d eta (400-point Gauss), read-only; they depend on
    nf alone, so they are computed once per process."""
    Y = y_functions(nf, _GL_X)
    Y1 = y_functions(nf, _GL_X, 1)
    Y2 = y_functions(nf, _GL_X, 2)
    w = _GL_W[:, None]
    return tuple(_read_only(a) for a in (Y.T @ (w * Y), Y1.T @ (w * Y1), Y2.T @ (w * Y2)))


# --------------------------------------------------------------------------- bridge
def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _girder_arrays(n, interior, exterior):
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

    def __post_init__(self):
        w = f"PlateBridge {self.name!r}" if self.name else "PlateBridge"
        _chk(check_positive, "span_m", self.span_m, w)
        _chk(check_positive, "width_m", self.width_m, w)
        try:
            check_int("n_girders", self.n_girders, lo=1, hi=15)
        except InputError as e:
            raise InputError(e.parameter, e.value, e.allowed, w) from None
        _chk(check_positive, "slab_D_N_m", self.slab_D_N_m, w)
        _chk(check_nonnegative, "slab_mass_kg_m2", self.slab_mass_kg_m2, w)
        _chk(check_positive, "EI_interior_N_m2", self.EI_interior_N_m2, w)
        _chk(check_positive, "mass_interior_kg_m", self.mass_interior_kg_m, w)
        for k in ("EI_exterior_N_m2", "mass_exterior_kg_m"):
            if getattr(self, k) is None:
                object.__setattr__(self, k, getattr(self, k.replace("exterior", "interior")))
            _chk(check_positive, k, getattr(self, k), w)
        if self.GJ_exterior_N_m2 is None:
            object.__setattr__(self, "GJ_exterior_N_m2", self.GJ_interior_N_m2)
        _chk(check_nonnegative, "GJ_interior_N_m2", self.GJ_interior_N_m2, w)
        _chk(check_nonnegative, "GJ_exterior_N_m2", self.GJ_exterior_N_m2, w)
        object.__setattr__(self, "n_girders", int(self.n_girders))

    # derived -------------------------------------------------------------
    @functools.cached_property
    def girder_eta(self) -> np.ndarray:
        """Transverse positions eta_i = y_i / b of the girders (beam 1 first); read-only."""
        eta = np.array([0.5]) if self.n_girders == 1 else np.linspace(0.0, 1.0, self.n_girders)
        return _read_only(eta)

    @property
    def spacing_m(self) -> float:
        return self.width_m / max(self.n_girders - 1, 1)

    @functools.cached_property
    def EI(self) -> np.ndarray:
        return _read_only(_girder_arrays(self.n_girders, self.EI_interior_N_m2, self.EI_exterior_N_m2))

    @functools.cached_property
    def GJ(self) -> np.ndarray:
        return _read_only(_girder_arrays(self.n_girders, self.GJ_interior_N_m2, self.GJ_exterior_N_m2))

    @functools.cached_property
    def girder_mass(self) -> np.ndarray:
        return _read_only(_girder_arrays(self.n_girders, self.mass_interior_kg_m, self.mass_exterior_kg_m))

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
        return math.pi / (2.0 * L * L) * math.sqrt(
            (self.slab_D_N_m * self.width_m + float(self.EI.sum())) / self.mass_per_length_kg_m)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(f"beam {i + 1}" for i in range(self.n_girders))

    def to_dict(self) -> dict:
        return {"span_m": self.span_m, "width_m": self.width_m, "n_girders": self.n_girders,
                "slab_D_N_m": self.slab_D_N_m, "slab_mass_kg_m2": self.slab_mass_kg_m2,
                "EI_interior_N_m2": self.EI_interior_N_m2, "EI_exterior_N_m2": self.EI_exterior_N_m2,
                "mass_interior_kg_m": self.mass_interior_kg_m,
                "mass_exterior_kg_m": self.mass_exterior_kg_m,
                "GJ_interior_N_m2": self.GJ_interior_N_m2, "GJ_exterior_N_m2": self.GJ_exterior_N_m2}

    @classmethod
    def from_dimensions(cls, span_m: float, width_m: float, n_girders: int, slab_thickness_m: float,
                        interior_section: str | None = None, exterior_section: str | None = None,
                        *, interior_I_m4: float | None = None, interior_weight_N_m: float | None = None,
                        exterior_I_m4: float | None = None, exterior_weight_N_m: float | None = None,
                        concrete_modulus_Pa: float = CONCRETE_MODULUS_PA,
                        concrete_poisson: float = CONCRETE_POISSON,
                        concrete_unit_weight_N_m3: float = CONCRETE_UNIT_WEIGHT_N_M3,
                        steel_modulus_Pa: float = STEEL_MODULUS_PA,
                        interior_GJ_N_m2: float | None = None, exterior_GJ_N_m2: float | None = None,
                        interior_J_m4: float | None = None, exterior_J_m4: float | None = None,
                        steel_shear_modulus_Pa: float = STEEL_SHEAR_MODULUS_PA,
                        name: str = "") -> "PlateBridge":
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
        _chk(check_positive, "slab_thickness_m", slab_thickness_m, w)
        _chk(check_positive, "concrete_modulus_Pa", concrete_modulus_Pa, w)
        _chk(lambda n, v: check_range(n, v, 0.0, 0.5, hi_open=True), "concrete_poisson",
             concrete_poisson, w)
        _chk(check_positive, "concrete_unit_weight_N_m3", concrete_unit_weight_N_m3, w)
        _chk(check_positive, "steel_modulus_Pa", steel_modulus_Pa, w)

        def girder(sec, I, wt, which):
            if sec is not None:
                s = _section(sec)
                return s.I_m4, s.weight_N_m
            if I is None or wt is None:
                raise InputError(f"{which}_section", sec,
                                 f"a WF section name or both {which}_I_m4 and {which}_weight_N_m", w)
            return _chk(check_positive, f"{which}_I_m4", I, w), _chk(check_positive, f"{which}_weight_N_m", wt, w)

        def torsion(GJ, J, which):
            if GJ is not None and J is not None:
                raise InputError(f"{which}_J_m4", J, f"absent when {which}_GJ_N_m2 is given", w)
            if J is not None:
                _chk(check_positive, "steel_shear_modulus_Pa", steel_shear_modulus_Pa, w)
                return steel_shear_modulus_Pa * _chk(check_nonnegative, f"{which}_J_m4", J, w)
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
        return cls(span_m=span_m, width_m=width_m, n_girders=n_girders, slab_D_N_m=D,
                   slab_mass_kg_m2=concrete_unit_weight_N_m3 * h / G,
                   EI_interior_N_m2=steel_modulus_Pa * Ii, mass_interior_kg_m=wi / G,
                   EI_exterior_N_m2=steel_modulus_Pa * Ie, mass_exterior_kg_m=we / G,
                   GJ_interior_N_m2=0.0 if GJi is None else GJi, GJ_exterior_N_m2=GJe, name=name)


def _chk(fn, name, value, where):
    try:
        return fn(name, value)
    except InputError as e:
        raise InputError(e.parameter, e.value, e.allowed, where) from None


# --------------------------------------------------------------------------- vehicle
@dataclass(frozen=True)
class PlateVehicle:
    """Single-axle vehicle of Figure 2.2 (SI).

    Parameters
    ----------
    axle_load_N : float
        Total weight W = (M + 2 m) g, N.
    speed_m_s : float
        Speed v, m/s.
    wheel_eta : tuple of float
        Transverse wheel positions eta_j = y_j / b (one or two wheels), in [0, 1].
    tire_stiffness_N_m : float
        Linear tire spring k of each wheel, N/m.
    unsprung_ratio : float
        omega = 2 m / (2 m + M), in [0, 1); the unsprung mass is shared equally by the wheels.
    roll_inertia_ratio : float
        rho = J / (M b1^2), b1 half the wheel spacing (two wheels only).
    name : str
        Label.
    """

    axle_load_N: float
    speed_m_s: float
    wheel_eta: tuple
    tire_stiffness_N_m: float = TIRE_STIFFNESS_N_M
    unsprung_ratio: float = 0.0
    roll_inertia_ratio: float = 0.5
    name: str = ""

    def __post_init__(self):
        w = f"PlateVehicle {self.name!r}" if self.name else "PlateVehicle"
        _chk(check_positive, "axle_load_N", self.axle_load_N, w)
        _chk(check_positive, "speed_m_s", self.speed_m_s, w)
        eta = self.wheel_eta
        if isinstance(eta, (int, float)):
            eta = (eta,)
        try:
            eta = tuple(float(e) for e in eta)
        except (TypeError, ValueError):
            raise InputError("wheel_eta", self.wheel_eta, "one or two numbers in [0, 1]", w) from None
        if len(eta) not in (1, 2):
            raise InputError("wheel_eta", self.wheel_eta, "one or two wheel positions", w)
        for e in eta:
            if not (math.isfinite(e) and 0.0 <= e <= 1.0):
                raise InputError("wheel_eta", self.wheel_eta,
                                 "positions on the deck, eta = y/b in [0, 1]", w)
        if len(eta) == 2 and not eta[0] < eta[1]:
            raise InputError("wheel_eta", self.wheel_eta, "two increasing positions (left wheel first)", w)
        object.__setattr__(self, "wheel_eta", eta)
        _chk(check_positive, "tire_stiffness_N_m", self.tire_stiffness_N_m, w)
        _chk(lambda n, v: check_range(n, v, 0.0, 1.0, hi_open=True), "unsprung_ratio",
             self.unsprung_ratio, w)
        _chk(check_positive, "roll_inertia_ratio", self.roll_inertia_ratio, w)

    @property
    def n_wheels(self) -> int:
        return len(self.wheel_eta)

    @property
    def sprung_mass_kg(self) -> float:
        return (1.0 - self.unsprung_ratio) * self.axle_load_N / G

    @property
    def frequency_Hz(self) -> float:
        """f_v of eq. 2-44: sqrt(sum k / M) / (2 pi)."""
        return math.sqrt(self.n_wheels * self.tire_stiffness_N_m / self.sprung_mass_kg) / (2 * math.pi)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(f"wheel {j + 1}" for j in range(self.n_wheels))

    def to_dict(self) -> dict:
        return {"axle_load_N": self.axle_load_N, "speed_m_s": self.speed_m_s,
                "wheel_eta": list(self.wheel_eta), "tire_stiffness_N_m": self.tire_stiffness_N_m,
                "unsprung_ratio": self.unsprung_ratio, "roll_inertia_ratio": self.roll_inertia_ratio}


# --------------------------------------------------------------------------- solver
@dataclass(frozen=True)
class PlateSolver:
    """Solution parameters of the plate engine (the report's N, m0, n0, n1, n2).

    Parameters
    ----------
    n_steps : int
        N, integration steps over the crossing 0 <= tau <= 1 (report: 400).
    m0 : int
        Levy terms of the static solutions (report: 15).
    n0 : int
        Y_n functions of the static solutions for the wheel loads (report: 8).
    n1 : int
        Y_n functions in the equations of motion (report: 6; 4 in Table 3.1).
    n2 : int, optional
        Y_n functions of the static solution for the bridge inertia loads
        (D^0_{i,s}); default n1, as the report's runs (n1 = n2 = 4 in Table 3.1, 6 later).
        (The text does not define n2; this is the reading adopted.)
    tolerance : float
        Relative tolerance of the iteration of a step (steps 1-5).
    max_iterations : int
        Iterations allowed per step; more raise ConvergenceError.
    section_x_over_L : float
        Section xi at which girder responses are reported (0.5 = midspan).
    auto_steps : bool
        Raise a too small n_steps to twice the stability bound (dt = 0.195 T_min, where
        the iteration converges by a factor of about 4 per pass) instead of rejecting it.
    step_solution : {"direct", "iteration"}
        How each step's equations are solved: ``"iteration"`` is the report's steps 1-5
        (iterated to ``tolerance``); ``"direct"`` (default) solves the same linear step
        equations at once (one LU per step, docs/plate_derivation.md), the same histories
        to the tolerance.
    """

    n_steps: int = 400
    m0: int = 15
    n0: int = 8
    n1: int = 6
    n2: int | None = None
    tolerance: float = 1e-10
    max_iterations: int = 100
    section_x_over_L: float = 0.5
    auto_steps: bool = False
    step_solution: str = "direct"

    def __post_init__(self):
        w = "PlateSolver"
        if self.step_solution not in ("direct", "iteration"):
            raise InputError("step_solution", self.step_solution, "'direct' or 'iteration'", w)
        for k, lo, hi in (("n_steps", 1, 10_000_000), ("m0", 1, MAX_TERMS), ("n0", 1, MAX_FUNCTIONS),
                          ("n1", 1, MAX_FUNCTIONS), ("max_iterations", 1, 100000)):
            try:
                object.__setattr__(self, k, check_int(k, getattr(self, k), lo=lo, hi=hi))
            except InputError as e:
                raise InputError(e.parameter, e.value, e.allowed, w) from None
        if self.n2 is None:
            object.__setattr__(self, "n2", self.n1)
        try:
            object.__setattr__(self, "n2", check_int("n2", self.n2, lo=1, hi=MAX_FUNCTIONS))
        except InputError as e:
            raise InputError(e.parameter, e.value, e.allowed, w) from None
        _chk(lambda n, v: check_range(n, v, 0.0, 1e-2, lo_open=True), "tolerance", self.tolerance, w)
        _chk(lambda n, v: check_range(n, v, 0.0, 1.0), "section_x_over_L", self.section_x_over_L, w)


# --------------------------------------------------------------------------- matrices
def stiffness_matrix(bridge: PlateBridge, m: int, nf: int) -> np.ndarray:
    """K_m (N/m) of the Levy term m in nf functions: V_m = 1/2 alpha^T K_m alpha.

    K_m = m^4 pi^4 D b / (2 L^3) [F_m] with [F_m] of eq. 2-17.  (Computed once per bridge,
    term and size in a process; a fresh copy is returned.)
    """
    return _stiffness_matrix(bridge, int(m), int(nf)).copy()


@functools.lru_cache(maxsize=1024)
def _stiffness_matrix(bridge: PlateBridge, m: int, nf: int) -> np.ndarray:
    L, b, D = bridge.span_m, bridge.width_m, bridge.slab_D_N_m
    I0, I1, I2 = _y_integrals(nf)
    Y = y_functions(nf, bridge.girder_eta)
    Y1 = y_functions(nf, bridge.girder_eta, 1)
    mc2 = (m * b / L) ** 2
    slab = D * b * (I0 + 2.0 / (math.pi**2 * mc2) * I1 + 1.0 / (math.pi**4 * mc2**2) * I2)
    beams = (Y.T * bridge.EI) @ Y
    tors = (Y1.T * bridge.GJ) @ Y1 * (L / (m * math.pi * b)) ** 2
    return m**4 * math.pi**4 / (2.0 * L**3) * (slab + beams + tors)


def mass_matrix(bridge: PlateBridge, nf: int, nf2: int | None = None) -> np.ndarray:
    """Generalised mass M_ns (kg) of the shapes sin(pi xi) Y_n: T = 1/2 a'^T M a'.

    M_ns = L/2 [mu b int Y_n Y_s d eta + sum_i (m_b)_i Y_n(eta_i) Y_s(eta_i)];
    rectangular (nf x nf2) when nf2 is given.
    """
    nf2 = nf if nf2 is None else nf2
    n = max(nf, nf2)
    I0, _, _ = _y_integrals(n)
    Y = y_functions(n, bridge.girder_eta)
    M = 0.5 * bridge.span_m * (bridge.slab_mass_kg_m2 * bridge.width_m * I0
                               + (Y.T * bridge.girder_mass) @ Y)
    return M[:nf, :nf2]


def natural_frequencies_Hz(bridge: PlateBridge, n1: int = 6) -> np.ndarray:
    """Natural frequencies (Hz) of the bridge alone in the shapes sin(pi xi) Y_n, n1 functions."""
    K = stiffness_matrix(bridge, 1, n1)
    M = mass_matrix(bridge, n1)
    ev = np.linalg.eigvals(np.linalg.solve(M, K)).real
    return np.sort(np.sqrt(np.abs(ev))) / (2 * math.pi)


def _influence(bridge: PlateBridge, eta_load, m0: int, n0: int):
    """G[m, i, j] = Y(eta_i)^T K_m^-1 Y(eta_j) for m = 1..m0 (m/N); once per bridge, load
    positions and sizes in a process (a fresh copy is returned)."""
    eta = tuple(float(e) for e in np.atleast_1d(np.asarray(eta_load, dtype=float)))
    return _influence_cached(bridge, eta, int(m0), int(n0)).copy()


@functools.lru_cache(maxsize=256)
def _influence_cached(bridge: PlateBridge, eta_load: tuple, m0: int, n0: int):
    Yb = y_functions(n0, bridge.girder_eta)
    Yl = y_functions(n0, eta_load)
    G_ = np.empty((m0, bridge.n_girders, Yl.shape[0]))
    for m in range(1, m0 + 1):
        K = stiffness_matrix(bridge, m, n0)
        G_[m - 1] = Yb @ np.linalg.solve(K, Yl.T)
    return G_


def static_response(bridge: PlateBridge, loads, section_x_over_L: float = 0.5, m0: int = 15,
                    n0: int = 8) -> dict:
    """Static deflections and moments of every girder (eqs. 2-16 to 2-19).

    Parameters
    ----------
    bridge : PlateBridge
    loads : sequence of (P_N, xi, eta)
        Concentrated loads P (N, downward) at xi = x/L, eta = y/b.
    section_x_over_L : float or array
        Section(s) xi at which the girders are evaluated.
    m0, n0 : int
        Levy terms and Y_n functions.

    Returns
    -------
    dict
        ``deflection_m`` and ``moment_N_m``, arrays (n_sections, n_girders).
    """
    check_int("m0", m0, lo=1, hi=MAX_TERMS)
    check_int("n0", n0, lo=1, hi=MAX_FUNCTIONS)
    loads = [tuple(map(float, ld)) for ld in loads]
    for P, xi, eta in loads:
        check_finite("P_N", P)
        check_range("xi", xi, 0.0, 1.0)
        check_range("eta", eta, 0.0, 1.0)
    xs = np.atleast_1d(np.asarray(section_x_over_L, dtype=float))
    G_ = _influence(bridge, [e for _, _, e in loads], m0, n0)
    m = np.arange(1, m0 + 1)
    sx = np.sin(np.outer(xs, m) * math.pi)                     # (ns, m0)
    defl = np.zeros((xs.size, bridge.n_girders))
    mom = np.zeros_like(defl)
    for j, (P, xi, _) in enumerate(loads):
        c = P * np.sin(m * math.pi * xi)                       # (m0,)
        defl += (sx * c) @ G_[:, :, j]
        mom += (sx * c * (m * math.pi / bridge.span_m) ** 2) @ G_[:, :, j]
    return {"deflection_m": defl, "moment_N_m": mom * bridge.EI}


# --------------------------------------------------------------------------- dimensionless
@dataclass(frozen=True)
class PlateParameters:
    """The report's dimensionless inputs (eqs. 2-1, 2-17, 2-24, 2-43, 2-44).

    Parameters
    ----------
    n_girders : int
        p + 1.
    c : float
        b / L.
    lam, lam_exterior : float
        lambda_i = (E_b I_b)_i / (D b), interior / exterior girders.
    k, k_exterior : float
        k_i = (G_b J_b)_i / (D b).
    gamma, gamma_exterior : float
        gamma_i = weight of girder i / total weight of the bridge.
    rho : float
        J / (M b1^2).
    omega : float
        Unsprung / total vehicle weight.
    alpha : float
        v T_b / (2 L).
    nu : float
        Vehicle / bridge weight (printed "mu = 0.2" in the OCR of Table 3.1).
    kappa : float
        (f_v / f_b)^2.
    eta : tuple of float
        Wheel positions eta_j.
    e : tuple of float
        Roughness amplitudes e_j of (w1)_j = w0 e_j sin(m1 pi xi), positive DOWN (eq. 2-24).
    m1 : int
        Number of half-sine waves of the roughness.
    """

    n_girders: int
    c: float
    lam: float
    k: float
    gamma: float
    rho: float
    omega: float
    alpha: float
    nu: float
    kappa: float
    eta: tuple
    e: tuple = ()
    m1: int = 0
    lam_exterior: float | None = None
    k_exterior: float | None = None
    gamma_exterior: float | None = None

    def __post_init__(self):
        w = "PlateParameters"
        try:
            check_int("n_girders", self.n_girders, lo=1, hi=15)
            check_int("m1", self.m1, lo=0, hi=1000)
        except InputError as e:
            raise InputError(e.parameter, e.value, e.allowed, w) from None
        for k in ("c", "lam", "alpha", "nu", "kappa", "rho"):
            _chk(check_positive, k, getattr(self, k), w)
        _chk(check_nonnegative, "k", self.k, w)
        _chk(check_nonnegative, "gamma", self.gamma, w)
        _chk(lambda n, v: check_range(n, v, 0.0, 1.0, hi_open=True), "omega", self.omega, w)
        for k in ("lam", "k", "gamma"):
            if getattr(self, k + "_exterior") is None:
                object.__setattr__(self, k + "_exterior", getattr(self, k))
        _chk(check_positive, "lam_exterior", self.lam_exterior, w)
        _chk(check_nonnegative, "k_exterior", self.k_exterior, w)
        _chk(check_nonnegative, "gamma_exterior", self.gamma_exterior, w)
        g = _girder_arrays(self.n_girders, self.gamma, self.gamma_exterior)
        if not g.sum() < 1.0:
            raise InputError("gamma", self.gamma, f"such that the girders weigh less than the bridge "
                             f"(sum gamma_i = {g.sum():g} must be < 1)", w)
        eta = tuple(float(x) for x in (self.eta if not isinstance(self.eta, (int, float)) else (self.eta,)))
        if len(eta) not in (1, 2) or not all(math.isfinite(x) and 0.0 <= x <= 1.0 for x in eta) or (
                len(eta) == 2 and not eta[0] < eta[1]):
            raise InputError("eta", self.eta, "one or two increasing wheel positions on the deck, "
                             "eta = y/b in [0, 1]", w)
        object.__setattr__(self, "eta", eta)
        e = tuple(float(x) for x in self.e) if self.e else tuple(0.0 for _ in eta)
        if len(e) != len(eta):
            raise InputError("e", self.e, f"one amplitude per wheel ({len(eta)})", w)
        object.__setattr__(self, "e", e)
        # wheel positions are checked by PlateVehicle
        self.to_dimensional()

    def to_dimensional(self, span_m: float = 1.0, speed_m_s: float = 1.0, bridge_mass_kg: float = 1.0):
        """Equivalent SI system: (bridge, vehicle, surfaces, w0_m).

        Any scales give the same dimensionless answers; L = 1 m, v = 1 m/s and a bridge
        mass of 1 kg by default.  ``surfaces`` is a tuple of one HalfSineProfile per
        wheel with amplitude -w0 e_j (elevation up = -w1).
        """
        L, v, Mb = span_m, speed_m_s, bridge_mass_kg
        n = self.n_girders
        lam = _girder_arrays(n, self.lam, self.lam_exterior)
        kk = _girder_arrays(n, self.k, self.k_exterior)
        gam = _girder_arrays(n, self.gamma, self.gamma_exterior)
        b = self.c * L
        mpl = Mb / L
        mu = (1.0 - gam.sum()) * mpl / b
        mb = gam * mpl
        Tb = 2.0 * self.alpha * L / v
        fb = 1.0 / Tb
        total = fb**2 * 4.0 * L**4 * mpl / math.pi**2         # D b + sum EI
        Db = total / (1.0 + lam.sum())
        D = Db / b
        EI = lam * Db
        GJ = kk * Db
        ext = 0 if n == 1 else -1
        bridge = PlateBridge(span_m=L, width_m=b, n_girders=n, slab_D_N_m=D, slab_mass_kg_m2=mu,
                             EI_interior_N_m2=float(EI[1] if n >= 3 else EI[0]),
                             EI_exterior_N_m2=float(EI[ext]),
                             mass_interior_kg_m=float(mb[1] if n >= 3 else mb[0]),
                             mass_exterior_kg_m=float(mb[ext]),
                             GJ_interior_N_m2=float(GJ[1] if n >= 3 else GJ[0]),
                             GJ_exterior_N_m2=float(GJ[ext]), name="dimensionless")
        W = self.nu * Mb * G
        M = (1.0 - self.omega) * W / G
        nw = len(self.eta)
        ktot = 4.0 * math.pi**2 * self.kappa * fb**2 * M
        vehicle = PlateVehicle(axle_load_N=W, speed_m_s=v, wheel_eta=self.eta,
                               tire_stiffness_N_m=ktot / nw, unsprung_ratio=self.omega,
                               roll_inertia_ratio=self.rho, name="dimensionless")
        w0 = W * L**3 / bridge.EI[bridge.reference_girder]
        surfaces = tuple(HalfSineProfile(int(self.m1), -w0 * ej).bind([L]) for ej in self.e)
        return bridge, vehicle, surfaces, w0

    @classmethod
    def from_dimensional(cls, bridge: PlateBridge, vehicle: PlateVehicle) -> "PlateParameters":
        """The dimensionless parameters of a dimensional system (eqs. 2-43, 2-44)."""
        Db = bridge.slab_D_N_m * bridge.width_m
        Wb = bridge.weight_N
        ms = bridge.girder_mass * bridge.span_m * G / Wb
        n = bridge.n_girders
        ext = 0 if n == 1 else -1
        ii = 1 if n >= 3 else 0
        fb = bridge.beam_frequency_Hz
        return cls(n_girders=n, c=bridge.width_m / bridge.span_m,
                   lam=bridge.EI[ii] / Db, lam_exterior=bridge.EI[ext] / Db,
                   k=bridge.GJ[ii] / Db, k_exterior=bridge.GJ[ext] / Db,
                   gamma=float(ms[ii]), gamma_exterior=float(ms[ext]),
                   rho=vehicle.roll_inertia_ratio, omega=vehicle.unsprung_ratio,
                   alpha=vehicle.speed_m_s / (fb * 2.0 * bridge.span_m),
                   nu=vehicle.axle_load_N / Wb, kappa=(vehicle.frequency_Hz / fb) ** 2,
                   eta=vehicle.wheel_eta)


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
    table = {28: {20: "21WF55", 25: "24WF68", 30: "24WF76", 35: "27WF94", 40: "30WF108",
                  45: "33WF118", 50: "33WF130", 60: "36WF160", 70: "36WF230"},
             44: {20: "21WF62", 25: "24WF76", 30: "27WF94", 35: "30WF116", 40: "33WF130",
                  45: "36WF150", 50: "36WF170", 60: "36WF230", 70: "36WF300"}}
    if roadway_ft not in table:
        raise InputError("roadway_ft", roadway_ft, "28 or 44 (the B.P.R. bridges of Table 3.4)")
    if girder is None:
        if span_ft not in table[roadway_ft]:
            raise InputError("span_ft", span_ft, "one of " + ", ".join(map(str, table[roadway_ft]))
                             + " (or give the girder)")
        girder = table[roadway_ft][span_ft]
    ng, h = (4, 7.0) if roadway_ft == 28 else (6, 7.5)
    return PlateBridge.from_dimensions(span_ft * FT, BPR_SLAB_WIDTH_FT[roadway_ft] * FT, ng, h * IN,
                                       girder, name=f"BPR {roadway_ft} ft roadway {span_ft} ft {girder}",
                                       **kw)


def five_girder_bridge(girder: str = "36WF230", width_ft: float = 32.0, span_ft: float = 60.0,
                       **kw) -> PlateBridge:
    """The bridge of Tables 3.6 to 3.13: 8 ft girder spacing, 7.5 in slab, 60 ft span.

    ``width_ft`` 24, 32 or 40 gives 4, 5 or 6 girders (Table 3.6); 32 ft is the
    five-girder bridge of Tables 3.7 to 3.13.
    """
    ng = width_ft / 8.0 + 1
    if not float(ng).is_integer():
        raise InputError("width_ft", width_ft, "a multiple of the 8 ft girder spacing")
    return PlateBridge.from_dimensions(span_ft * FT, width_ft * FT, int(ng), 7.5 * IN, girder,
                                       name=f"{int(ng)}-girder {span_ft:g} ft {girder}", **kw)


def standard_vehicle(loading: str, wheel_eta, speed_mph: float = 60.0, n_wheels: int = 2,
                     **kw) -> PlateVehicle:
    """The report's single-axle vehicles: 'H15-44' (30 kip) or 'HS20-44' (72 kip).

    Tire spring 6 kip/in per wheel, unsprung weight neglected (sec. 3.3.1), rho = 0.5
    (the only value the report prints, Table 3.1).  With ``n_wheels = 1`` the single
    wheel carries the whole axle load and both tire springs (12 kip/in), so that the
    vehicle frequency is unchanged.
    """
    loads = {"H15-44": 30.0, "HS20-44": 72.0}
    if loading not in loads:
        raise InputError("loading", loading, "one of 'H15-44', 'HS20-44'")
    k = kw.pop("tire_stiffness_N_m", TIRE_STIFFNESS_N_M) * (2 if n_wheels == 1 else 1)
    return PlateVehicle(axle_load_N=loads[loading] * KIP, speed_m_s=speed_mph * MPH,
                        wheel_eta=wheel_eta, tire_stiffness_N_m=k, name=loading, **kw)


# --------------------------------------------------------------------------- simulation
@dataclass(frozen=True)
class _System:
    Mb: np.ndarray
    Kb: np.ndarray
    Yw: np.ndarray
    kw: np.ndarray
    mw: np.ndarray
    Pst: np.ndarray
    arm: np.ndarray
    Mv: float
    Mr: float


def _system(bridge: PlateBridge, vehicle: PlateVehicle, n1: int) -> _System:
    nw = vehicle.n_wheels
    W = vehicle.axle_load_N
    Mv = vehicle.sprung_mass_kg
    mw = np.full(nw, vehicle.unsprung_ratio * W / G / nw)
    kw = np.full(nw, vehicle.tire_stiffness_N_m)
    Pst = np.full(nw, W / nw)
    if nw == 2:
        arm = np.array([-1.0, 1.0])          # (-1)^j: u = roll rotation x b1
        Mr = vehicle.roll_inertia_ratio * Mv  # J / b1^2
    else:
        arm = np.zeros(1)
        Mr = 1.0                              # no roll coordinate (u'' = 0)
    return _System(mass_matrix(bridge, n1), stiffness_matrix(bridge, 1, n1),
                   y_functions(n1, vehicle.wheel_eta), kw, mw, Pst, arm, Mv, Mr)


def highest_frequency_rad_s(bridge: PlateBridge, vehicle: PlateVehicle, n1: int) -> float:
    """Highest circular frequency (rad/s) of the coupled system over the crossing.

    Evaluated for the wheels at xi = 0, 1/2 and at 0.05 steps in between (S = sin pi xi),
    with the unsprung masses and tire springs attached; used for the time-step bound.
    The speed does not enter: computed once per bridge, vehicle and n1 in a process.
    """
    key = (bridge, fields_except(vehicle, "speed_m_s", "name"), int(n1))
    return _HIGHEST_FREQUENCY.get(key, lambda: _highest_frequency_uncached(bridge, vehicle, int(n1)))


_HIGHEST_FREQUENCY = Memo()


def _highest_frequency_uncached(bridge: PlateBridge, vehicle: PlateVehicle, n1: int) -> float:
    s = _system(bridge, vehicle, n1)
    nb = s.Mb.shape[0]
    best = 0.0
    for S in np.sin(np.pi * np.linspace(0.0, 0.5, 11)):
        M = np.zeros((nb + 2, nb + 2))
        K = np.zeros_like(M)
        M[:nb, :nb] = s.Mb + S * S * (s.Yw.T * s.mw) @ s.Yw
        M[nb, nb] = s.Mv
        M[nb + 1, nb + 1] = s.Mr
        K[:nb, :nb] = s.Kb + S * S * (s.Yw.T * s.kw) @ s.Yw
        c = np.stack([np.ones_like(s.arm), s.arm])            # (2, nw)
        K[nb:, nb:] = (c * s.kw) @ c.T
        K[:nb, nb:] = -S * (s.Yw.T * s.kw) @ c.T
        K[nb:, :nb] = K[:nb, nb:].T
        ev = np.linalg.eigvals(np.linalg.solve(M, K)).real
        best = max(best, float(np.sqrt(np.max(np.abs(ev)))))
    return best


def _surfaces(surface, vehicle: PlateVehicle, L: float):
    if surface is None:
        surface = LevelSurface()
    if isinstance(surface, SurfaceProfile):
        surfs = tuple(surface.bind([L]) for _ in range(vehicle.n_wheels))
    else:
        surfs = tuple(surface)
        if len(surfs) != vehicle.n_wheels or not all(isinstance(s, SurfaceProfile) for s in surfs):
            raise InputError("surface", surface, f"a surface profile or one per wheel "
                             f"({vehicle.n_wheels})")
        surfs = tuple(s.bind([L]) for s in surfs)
    return surfs


def simulate_plate(bridge, vehicle: PlateVehicle | None = None, surface=None,
                   solver: PlateSolver | None = None, *, initial_state=None) -> Result:
    """Crossing of a simple-span multi-girder bridge by a single axle (sec. 2.2.3).

    Parameters
    ----------
    bridge : PlateBridge or PlateParameters
        The bridge; or the report's dimensionless parameters (then ``vehicle`` and
        ``surface`` must be None; the roughness is the report's w0 e_j sin(m1 pi xi)),
        and the result also holds ``acceleration_dimensionless`` (acceleration over
        w0 (v/L)^2, the unit of Tables 3.1 to 3.3, eq. 2-57).
    vehicle : PlateVehicle
    surface : SurfaceProfile or sequence of SurfaceProfile, optional
        Road profile (elevation positive up) under every wheel path, or one per wheel.
        Level when None.
    solver : PlateSolver, optional
    initial_state : tuple (q0, qd0), optional
        Initial generalised coordinates [a_-1..., z, u] (m) and rates (m/s); default
        the static equilibrium (all zero) of the report.

    Returns
    -------
    Result
        engine ``"plate"``; histories against x/L of acceleration, deflection,
        static_deflection, deflection_increment, moment, static_moment,
        moment_increment per girder at ``solver.section_x_over_L``; interacting_force,
        static_interacting_force, force_increment and force_increment_ratio (the
        report's Delta_j) per wheel.

    Raises
    ------
    InputError
        Bad inputs (before any computing).
    StabilityError
        Time step longer than 0.389 T_min of the highest mode retained.
    ConvergenceError
        A step whose iteration did not converge.
    """
    from ._kernels import STEP_KERNEL_REPEATS
    from ._kernels.plate_kernels import integrate_plate, integrate_plate_direct

    solver = PlateSolver() if solver is None else solver
    if not isinstance(solver, PlateSolver):
        raise InputError("solver", solver, "a PlateSolver")
    w0 = None
    params = None
    if isinstance(bridge, PlateParameters):
        if vehicle is not None or surface is not None:
            raise InputError("vehicle", vehicle, "None when the bridge is given as PlateParameters")
        params = bridge
        bridge, vehicle, surface, w0 = params.to_dimensional()
    if not isinstance(bridge, PlateBridge):
        raise InputError("bridge", bridge, "a PlateBridge or PlateParameters")
    if not isinstance(vehicle, PlateVehicle):
        raise InputError("vehicle", vehicle, "a PlateVehicle")
    L, v = bridge.span_m, vehicle.speed_m_s
    surfs = _surfaces(surface, vehicle, L)
    n1, N = solver.n1, solver.n_steps
    T = L / v
    omega_max = highest_frequency_rad_s(bridge, vehicle, n1)
    T_min = 2 * math.pi / omega_max
    needed = int(math.ceil(T / (STABILITY_RATIO * T_min)))
    if N < needed:
        if solver.auto_steps:
            # twice the bound: at the bound itself the iteration ratio (omega dt)^2 / 6 -> 1
            N = 2 * needed
        else:
            raise StabilityError("n_steps", N,
                                 f">= {needed} for the highest mode retained (T_min = {T_min:.4g} s; "
                                 f"dt = {T / N:.4g} s must be <= {STABILITY_RATIO} T_min)", "simulate_plate")
    s = _system(bridge, vehicle, n1)
    nb = n1
    nq = nb + 2
    nw = vehicle.n_wheels
    dt = T / N
    t = np.arange(N + 1) * dt
    tau = np.clip(t / T, 0.0, 1.0)
    tau[-1] = 1.0
    S = np.sin(np.pi * tau)
    Sd = (np.pi * v / L) * np.cos(np.pi * tau)
    Sdd = -(np.pi * v / L) ** 2 * S
    x = tau * L
    w1 = np.empty((N + 1, nw))
    w1dd = np.empty((N + 1, nw))
    for j, sf in enumerate(surfs):
        w1[:, j] = -np.asarray(sf.elevation(x), dtype=float)
        w1dd[:, j] = -v * v * np.asarray(sf.curvature(x), dtype=float)
    if not (np.all(np.isfinite(w1)) and np.all(np.isfinite(w1dd))):
        raise InputError("surface", surface, "a profile with finite elevation and curvature on the bridge")
    q = np.zeros((N + 1, nq))
    qd = np.zeros((N + 1, nq))
    if initial_state is not None:
        q0, qd0 = (np.asarray(a, dtype=float) for a in initial_state)
        if q0.shape != (nq,) or qd0.shape != (nq,):
            raise InputError("initial_state", initial_state, f"two arrays of length {nq}")
        q[0], qd[0] = q0, qd0
    qdd = np.zeros((N + 1, nq))
    P = np.zeros((N + 1, nw))
    iters = np.zeros(N + 1, dtype=np.int64)
    # absolute floor of the step test: tolerance x the acceleration the axle load would give
    # to the whole bridge plus vehicle (a crawling vehicle has q'' ~ 0 within round-off)
    a_ref = vehicle.axle_load_N / (bridge.mass_per_length_kg_m * L + vehicle.axle_load_N / G)
    t0 = time.perf_counter()
    for _ in range(STEP_KERNEL_REPEATS):    # 1 but under the benchmark switch
        if solver.step_solution == "direct":
            status = integrate_plate_direct(s.Mb, s.Kb, s.Yw, s.kw, s.mw, s.Pst, s.arm, s.Mv, s.Mr, S, Sd, Sdd,
                                            w1, w1dd, dt, q, qd, qdd, P, iters)
        else:
            status = integrate_plate(s.Mb, s.Kb, s.Yw, s.kw, s.mw, s.Pst, s.arm, s.Mv, s.Mr, S, Sd, Sdd,
                                     w1, w1dd, dt, solver.tolerance, solver.tolerance * a_ref, solver.max_iterations,
                                     q, qd, qdd, P, iters)
    kernel_wall = time.perf_counter() - t0
    if status != 0 and solver.step_solution == "direct":
        raise ConvergenceError(f"simulate_plate: the step matrix of step {status} (x/L = {tau[status]:.4f}) "
                               "is singular")
    if status != 0:
        raise ConvergenceError(
            f"simulate_plate: the iteration of step {status} (x/L = {tau[status]:.4f}) did not converge "
            f"to tolerance {solver.tolerance:g} in {solver.max_iterations} iterations; "
            f"increase n_steps or max_iterations")
    hist = _responses(bridge, vehicle, solver, s, tau, qdd, P)
    info = {"f_b_Hz": bridge.beam_frequency_Hz, "f_v_Hz": vehicle.frequency_Hz,
            "bridge_frequencies_Hz": natural_frequencies_Hz(bridge, n1).tolist(),
            "bridge_weight_N": bridge.weight_N, "n_steps": int(N), "dt_s": dt,
            "T_min_s": T_min, "max_iterations_used": int(iters.max()),
            "iterations_mean": float(iters[1:].mean()) if N > 0 else 0.0,
            "kernel_wall_time_s": kernel_wall, "n_bridge_coordinates": int(s.Mb.shape[0]),
            "step_solution": solver.step_solution,
            "section_x_over_L": solver.section_x_over_L, "m0": solver.m0, "n0": solver.n0,
            "n1": solver.n1, "n2": solver.n2, "w0_m": vehicle.axle_load_N * L**3
            / bridge.EI[bridge.reference_girder], "reference_girder": bridge.reference_girder + 1}
    dp = PlateParameters.from_dimensional(bridge, vehicle)
    info.update({"c": dp.c, "alpha": dp.alpha, "kappa": dp.kappa, "nu": dp.nu, "omega": dp.omega,
                 "lambda_interior": dp.lam, "lambda_exterior": dp.lam_exterior,
                 "gamma_interior": dp.gamma, "gamma_exterior": dp.gamma_exterior})
    if STEP_KERNEL_REPEATS != 1:
        info["step_kernel_repeats"] = STEP_KERNEL_REPEATS
    if w0 is not None:
        a = hist["acceleration"]
        hist["acceleration_dimensionless"] = (a[0], a[1] / (w0 * (v / L) ** 2))
    return Result(engine="plate", time_s=t, x_over_Lb=tau, histories=hist, info=info)


def _responses(bridge, vehicle, solver, s: _System, tau, qdd, P) -> dict:
    """Girder responses at the section from the wheel forces and inertia forces (eqs. 2-51..2-57)."""
    nb = s.Mb.shape[0]
    xo = solver.section_x_over_L
    L = bridge.span_m
    Yg = y_functions(nb, bridge.girder_eta)
    acc = math.sin(math.pi * xo) * qdd[:, :nb] @ Yg.T          # (N+1, ng)
    # wheel-load influence: infl[t, i, j] deflection of girder i from unit load at wheel j
    m0, n0, n2 = solver.m0, solver.n0, solver.n2
    G_ = _influence(bridge, vehicle.wheel_eta, m0, n0)           # (m0, ng, nw)
    m = np.arange(1, m0 + 1)
    st = np.sin(np.outer(tau, m) * math.pi) * np.sin(m * math.pi * xo)   # (N+1, m0)
    infl_d = np.einsum("tm,mij->tij", st, G_)
    infl_m = np.einsum("tm,mij->tij", st * (m * math.pi / L) ** 2, G_) * bridge.EI[None, :, None]
    Pst = s.Pst
    defl_static = infl_d @ Pst
    mom_static = infl_m @ Pst
    # inertia loads -mass * w'' of the shapes Y_s (s < n1), solved statically in n2 functions
    K1 = stiffness_matrix(bridge, 1, n2)
    M2 = mass_matrix(bridge, n2, nb)
    alpha_in = -np.linalg.solve(K1, M2 @ qdd[:, :nb].T).T       # (N+1, n2)
    Y2 = y_functions(n2, bridge.girder_eta)
    d_in = math.sin(math.pi * xo) * alpha_in @ Y2.T
    m_in = d_in * (math.pi / L) ** 2 * bridge.EI[None, :]
    defl = np.einsum("tij,tj->ti", infl_d, P) + d_in
    mom = np.einsum("tij,tj->ti", infl_m, P) + m_in
    gl, wl = bridge.labels, vehicle.labels
    Pst_h = np.broadcast_to(Pst, P.shape).copy()
    return {
        "acceleration": (gl, acc),
        "deflection": (gl, defl),
        "static_deflection": (gl, defl_static),
        "deflection_increment": (gl, defl - defl_static),
        "moment": (gl, mom),
        "static_moment": (gl, mom_static),
        "moment_increment": (gl, mom - mom_static),
        "interacting_force": (wl, P),
        "static_interacting_force": (wl, Pst_h),
        "force_increment": (wl, P - Pst_h),
        "force_increment_ratio": (wl, (P - Pst_h) / Pst_h),
    }
