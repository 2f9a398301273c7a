"""Road-surface profiles shared by both engines.

A profile gives the deviation of the riding surface from the horizontal line
through the first abutment, **positive upward** (the report's d_P, Fig. 2.12),
as a function of the distance x (m) from the first abutment.  Off the bridge
(x < 0 or x > L_b) the approach is level: every profile is zero there, except a
measured profile whose table extends off the bridge.

An **approach** (:class:`WithApproach`, ``[surface] approach_m``) is a stretch of the
same road before the bridge, -a <= x < 0, that the vehicle crosses on rigid ground
before it enters (docs/continuous_model.md, "The approach").  What the road is there
(:meth:`SurfaceProfile.approach_elevation`): level for the level and half-sine
profiles (the report's waves lie on the spans only); the table for a measured profile
(which must cover the approach); the same random process continued for an ISO 8608
profile (the same sum of cosines minus the same line through the abutments), held level
at its value at x = -a behind the approach's start.

Profiles are frozen dataclasses; :meth:`elevation` and :meth:`curvature`
(d^2 d / dx^2, 1/m) are vectorised.  The engines sample them at the axle or
wheel positions of every step before calling their kernels.

* :class:`LevelSurface` - a smooth level deck.
* :class:`HalfSineProfile` - the report's roughness: the same number of half-sine
  waves in every span, zero at every support, the first wave of each span upward,
  all waves of the same peak amplitude (sections 3.5 and 4.5.2).
* :class:`MeasuredProfile` - a table of station and elevation, interpolated by a
  natural cubic spline (so that its curvature exists for the unsprung masses of
  the plate engine) and taken as zero off the table.
* :class:`ISO8608Profile` - a seeded random profile of an ISO 8608 roughness class:
  displacement PSD Gd(n) = Gd(n0) (n/n0)^-w with n0 = 0.1 cycle/m, w = 2, built as
  a sum of cosines with random phases (the standard's annex construction).  A class
  means the **geometric mean** of its band: Gd(n0) = 16e-6 m^3 for A, times 4 for
  every class after it (B 64e-6 ... H 262144e-6).  The same seed gives the same
  profile.  On the bridge the line through the profile's values at the two
  abutments is removed, so that the deviation is measured from the line through
  the abutments and is zero at both ends.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from . import schema as _schema
from .errors import InputError, check_finite, check_int, check_nonnegative, check_positive
from .units import FT

__all__ = [
    "SurfaceProfile",
    "LevelSurface",
    "HalfSineProfile",
    "MeasuredProfile",
    "ISO8608Profile",
    "ISO8608_GD_N0",
    "surface_from_dict",
    "surface_from_values",
    "SURFACE_TABLE",
    "WithApproach",
    "approach_of",
    "cosine_sum",
]

#: ISO 8608 classes: geometric mean of Gd(n0) in m^3 (n0 = 0.1 cycle/m)
ISO8608_GD_N0 = {c: 16e-6 * 4.0**k for k, c in enumerate("ABCDEFGH")}


class SurfaceProfile:
    """Interface of a road profile (elevation positive upward, m)."""

    def elevation(self, x) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def curvature(self, x) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def bind(self, span_lengths_m: Sequence[float]) -> SurfaceProfile:
        """Return the profile fitted to a bridge of these spans (default: itself)."""
        return self

    def approach_elevation(self, x) -> np.ndarray:
        """The road before the bridge (x < 0) when an approach is given, m, up (default level)."""
        return np.zeros_like(np.asarray(x, dtype=float))

    def approach_slope(self, x) -> np.ndarray:
        """d/dx of :meth:`approach_elevation` (x < 0)."""
        return np.zeros_like(np.asarray(x, dtype=float))

    def check_approach(self, approach_m: float) -> None:
        """Raise :class:`InputError` when this profile cannot have an approach this long."""

    def to_dict(self) -> dict:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass(frozen=True)
class LevelSurface(SurfaceProfile):
    """A smooth level deck (the report's "level surface")."""

    def elevation(self, x):
        return np.zeros_like(np.asarray(x, dtype=float))

    def curvature(self, x):
        return np.zeros_like(np.asarray(x, dtype=float))

    def to_dict(self):
        return {"type": "level"}


@dataclass(frozen=True)
class HalfSineProfile(SurfaceProfile):
    """Equal numbers of half-sine waves in every span (the report's roughness).

    Parameters
    ----------
    waves_per_span : int
        Number of half-sine waves in each span (the report's NS, or m1 for a
        simple span); 0 means a level surface.
    amplitude_m : float
        Peak amplitude of every wave, m (the report uses 0 to 1 in).  The first
        wave of each span is upward; a negative amplitude turns every wave over.
    span_lengths_m : tuple of float, optional
        Span lengths; set by :meth:`bind` from the bridge when not given.
    """

    waves_per_span: int
    amplitude_m: float
    span_lengths_m: tuple = ()

    def __post_init__(self):
        check_int("waves_per_span", self.waves_per_span, lo=0, hi=1000)
        check_finite("amplitude_m", self.amplitude_m)
        for L in self.span_lengths_m:
            check_positive("span_lengths_m", L)

    def bind(self, span_lengths_m):
        return HalfSineProfile(
            int(self.waves_per_span), float(self.amplitude_m), tuple(float(L) for L in span_lengths_m)
        )

    def _local(self, x):
        if not self.span_lengths_m:
            raise InputError("span_lengths_m", (), "set (call bind() with the bridge's spans)")
        x = np.asarray(x, dtype=float)
        edges = np.concatenate([[0.0], np.cumsum(self.span_lengths_m)])
        k = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(self.span_lengths_m) - 1)
        L = np.asarray(self.span_lengths_m)[k]
        s = (x - edges[k]) / L
        on = (x >= 0.0) & (x <= edges[-1])
        return s, L, on

    def elevation(self, x):
        x = np.asarray(x, dtype=float)
        if x.ndim == 2 and self.span_lengths_m:
            from ._kernels.surface import half_sine_elevation

            out = np.empty(x.shape)
            edges = np.concatenate([[0.0], np.cumsum(self.span_lengths_m)])
            half_sine_elevation(
                np.ascontiguousarray(x), edges, float(self.amplitude_m), float(self.waves_per_span), out
            )
            return out
        s, L, on = self._local(x)
        n = self.waves_per_span
        return np.where(on, self.amplitude_m * np.sin(n * np.pi * s), 0.0)

    def curvature(self, x):
        s, L, on = self._local(x)
        n = self.waves_per_span
        return np.where(on, -self.amplitude_m * (n * np.pi / L) ** 2 * np.sin(n * np.pi * s), 0.0)

    def to_dict(self):
        return {"type": "half_sine", "waves_per_span": int(self.waves_per_span), "amplitude_m": float(self.amplitude_m)}


def _natural_spline_second_derivatives(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    n = x.size
    M = np.zeros(n)
    if n < 3:
        return M
    h = np.diff(x)
    a = h[:-1].copy()
    b = 2.0 * (h[:-1] + h[1:])
    c = h[1:].copy()
    d = 6.0 * ((y[2:] - y[1:-1]) / h[1:] - (y[1:-1] - y[:-2]) / h[:-1])
    # Thomas algorithm
    m = n - 2
    cp = np.zeros(m)
    dp = np.zeros(m)
    cp[0] = c[0] / b[0]
    dp[0] = d[0] / b[0]
    for i in range(1, m):
        den = b[i] - a[i] * cp[i - 1]
        cp[i] = c[i] / den if i < m - 1 else 0.0
        dp[i] = (d[i] - a[i] * dp[i - 1]) / den
    sol = np.zeros(m)
    sol[-1] = dp[-1]
    for i in range(m - 2, -1, -1):
        sol[i] = dp[i] - cp[i] * sol[i + 1]
    M[1:-1] = sol
    return M


@dataclass(frozen=True)
class MeasuredProfile(SurfaceProfile):
    """A measured profile: stations (m, strictly increasing) and elevations (m, up).

    Interpolated by a natural cubic spline between the first and last station and
    zero outside them.
    """

    stations_m: tuple
    elevations_m: tuple
    _M: np.ndarray = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        x = np.asarray(self.stations_m, dtype=float)
        y = np.asarray(self.elevations_m, dtype=float)
        if x.ndim != 1 or x.size < 2:
            raise InputError("stations_m", list(self.stations_m), "a list of at least 2 stations")
        if y.shape != x.shape:
            raise InputError(
                "elevations_m", list(self.elevations_m), f"a list of {x.size} elevations (one per station)"
            )
        if not np.all(np.isfinite(x)) or not np.all(np.isfinite(y)):
            raise InputError("stations_m", list(self.stations_m), "finite numbers")
        if np.any(np.diff(x) <= 0):
            i = int(np.argmax(np.diff(x) <= 0))
            raise InputError(
                "stations_m",
                list(self.stations_m),
                f"strictly increasing (station {i + 1} = {x[i + 1]} follows {x[i]})",
            )
        object.__setattr__(self, "stations_m", tuple(x.tolist()))
        object.__setattr__(self, "elevations_m", tuple(y.tolist()))
        object.__setattr__(self, "_M", _natural_spline_second_derivatives(x, y))

    def _eval(self, xq, deriv):
        x = np.asarray(self.stations_m)
        y = np.asarray(self.elevations_m)
        M = self._M
        xq = np.asarray(xq, dtype=float)
        k = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
        h = x[k + 1] - x[k]
        A = (x[k + 1] - xq) / h
        B = (xq - x[k]) / h
        if deriv == 0:
            v = A * y[k] + B * y[k + 1] + ((A**3 - A) * M[k] + (B**3 - B) * M[k + 1]) * h**2 / 6.0
        elif deriv == 1:
            v = (y[k + 1] - y[k]) / h - ((3.0 * A**2 - 1.0) * M[k] - (3.0 * B**2 - 1.0) * M[k + 1]) * h / 6.0
        else:
            v = A * M[k] + B * M[k + 1]
        inside = (xq >= x[0]) & (xq <= x[-1])
        return np.where(inside, v, 0.0)

    def elevation(self, x):
        return self._eval(x, 0)

    def curvature(self, x):
        return self._eval(x, 2)

    def approach_elevation(self, x):
        return self._eval(x, 0)

    def approach_slope(self, x):
        return self._eval(x, 1)

    def check_approach(self, approach_m):
        if approach_m > 0 and self.stations_m[0] > -approach_m:
            first = self.stations_m[0]
            most = max(0.0, -first)
            # in metres and feet: the case file may give the approach and the stations in either
            raise InputError(
                "approach_m",
                approach_m,
                f"<= {most:g} m ({most / FT:g} ft): a measured profile must cover its approach (its first "
                f"station is at {first:g} m = {first / FT:g} ft; give stations before the bridge, at negative x)",
            )

    def to_dict(self):
        return {"type": "measured", "stations_m": list(self.stations_m), "elevations_m": list(self.elevations_m)}


def _span_sum(span_lengths_m) -> float:
    """float(np.sum(span_lengths_m)), bit for bit, without NumPy's call for a few floats: its
    sum of n < 8 numbers is taken in order, as Python's sum takes it."""
    s = span_lengths_m
    if type(s) in (tuple, list) and len(s) < 8 and all(type(v) is float for v in s):
        return sum(s, 0.0)
    return float(np.sum(s))


@dataclass(frozen=True)
class ISO8608Profile(SurfaceProfile):
    """A seeded random profile of an ISO 8608 class (see the module docstring).

    Parameters
    ----------
    road_class : str
        'A' to 'H'; sets Gd(n0) to the class's geometric mean.
    seed : int
        Seed of the random phases (numpy's default_rng); same seed, same profile.
    gd_n0_m3 : float, optional
        Gd(n0) in m^3, overriding the class value.
    n_min_cycles_m, n_max_cycles_m : float
        Band of spatial frequencies (cycles/m), default the standard's 0.011 to 2.83.
    n_harmonics : int
        Number of cosines in the band (log-spaced).
    length_m : float
        Length of deck the profile covers (set by :meth:`bind`).
    """

    road_class: str = "A"
    seed: int = 0
    gd_n0_m3: float | None = None
    n_min_cycles_m: float = 0.011
    n_max_cycles_m: float = 2.83
    n_harmonics: int = 400
    waviness: float = 2.0
    length_m: float = 0.0

    def __post_init__(self):
        if self.road_class not in ISO8608_GD_N0:
            raise InputError("road_class", self.road_class, "one of " + ", ".join(ISO8608_GD_N0))
        # (the checks called where a value is not plainly allowed: a Monte Carlo study makes a
        # profile per case)
        if type(self.seed) is not int or self.seed < 0:
            check_int("seed", self.seed, lo=0)
        if self.gd_n0_m3 is not None:
            check_positive("gd_n0_m3", self.gd_n0_m3)
        if type(self.n_min_cycles_m) is not float or not 0.0 < self.n_min_cycles_m < math.inf:
            check_positive("n_min_cycles_m", self.n_min_cycles_m)
        if not self.n_max_cycles_m > self.n_min_cycles_m:
            raise InputError("n_max_cycles_m", self.n_max_cycles_m, f"> n_min_cycles_m = {self.n_min_cycles_m}")
        if type(self.n_harmonics) is not int or not 1 <= self.n_harmonics <= 100000:
            check_int("n_harmonics", self.n_harmonics, lo=1, hi=100000)
        check_positive("waviness", self.waviness)
        check_nonnegative("length_m", self.length_m)

    @property
    def gd_n0(self) -> float:
        return float(self.gd_n0_m3) if self.gd_n0_m3 is not None else ISO8608_GD_N0[self.road_class]

    def psd(self, n) -> np.ndarray:
        """Displacement PSD Gd(n), m^3, at spatial frequencies n (cycles/m)."""
        n = np.asarray(n, dtype=float)
        return self.gd_n0 * (n / 0.1) ** (-self.waviness)

    def bind(self, span_lengths_m):
        # dataclasses.replace with the other fields as checked already (it checks them all again)
        L = _span_sum(span_lengths_m)
        check_nonnegative("length_m", L)
        bound = object.__new__(ISO8608Profile)
        bound.__dict__.update(self.__dict__)
        bound.__dict__.pop("_kept", None)  # of the old length
        object.__setattr__(bound, "length_m", L)
        return bound

    def __getstate__(self):
        # the arrays kept by _arrays() are not part of the profile (found again where it is used)
        return {k: v for k, v in self.__dict__.items() if k != "_kept"}

    def _arrays(self):
        """n_k, 2 pi n_k, a_k, phi_k (:meth:`_components`), the sums at the abutments and the
        line through them (:func:`_iso_ends_and_line`): kept on the bound profile."""
        kept = self.__dict__.get("_kept")
        if kept is None:
            key = self._spectrum_key()
            n, amp, phase = _iso_components(*key)
            kept = (n, _iso_spectrum(*key[:5])[2], amp, phase, *_iso_ends_and_line(*key, float(self.length_m)))
            self.__dict__["_kept"] = kept
        return kept

    def _components(self):
        """Spatial frequencies n_k (cycles/m), amplitudes a_k (m) and phases phi_k (rad) of
        the cosines (read-only arrays, kept per profile parameters)."""
        return _iso_components(*self._spectrum_key())

    def _raw(self, x, deriv=0, lo=-np.inf, hi=np.inf, ends=None, line=None):
        """sum_k a_k cos(2 pi n_k x + phi_k) (``deriv`` 0), or its first or second derivative,
        at x (m) inside [lo, hi] (less ``line``), 0 outside (:func:`cosine_sum`)."""
        key = self._spectrum_key()
        n, amp, phase = _iso_components(*key)
        omega = _iso_spectrum(*key[:5])[2]
        return _cosine_sum(x, n, omega, amp, phase, deriv, lo, hi, _ends(ends), _line(line))

    def _abutments(self):
        """The sum of cosines at the two abutments, x = 0 and L (kept per profile)."""
        return _iso_abutments(*self._spectrum_key(), float(self.length_m))

    def _spectrum_key(self):
        """The parameters the profile's cosines depend on, typed alike for the caches."""
        return (
            float(self.n_min_cycles_m),
            float(self.n_max_cycles_m),
            int(self.n_harmonics),
            self.gd_n0,
            float(self.waviness),
            int(self.seed),
        )

    def elevation(self, x):
        if self.length_m <= 0:
            raise InputError("length_m", self.length_m, "> 0 (call bind() with the bridge's spans)")
        n, omega, amp, phase, ends, line = self._arrays()
        return _cosine_sum(x, n, omega, amp, phase, 0, 0.0, self.length_m, ends, line)

    def curvature(self, x):
        if self.length_m <= 0:
            raise InputError("length_m", self.length_m, "> 0 (call bind() with the bridge's spans)")
        x = np.asarray(x, dtype=float)
        return np.where((x >= 0) & (x <= self.length_m), self._raw(x, 2, 0.0, self.length_m), 0.0)

    def approach_elevation(self, x):
        """The same sum of cosines minus the same line through the abutments, continued to x < 0."""
        if self.length_m <= 0:
            raise InputError("length_m", self.length_m, "> 0 (call bind() with the bridge's spans)")
        x = np.asarray(x, dtype=float)
        L = self.length_m
        r0, r1 = self._abutments()
        return self._raw(x) - (r0 + (r1 - r0) * x / L)

    def approach_slope(self, x):
        if self.length_m <= 0:
            raise InputError("length_m", self.length_m, "> 0 (call bind() with the bridge's spans)")
        L = self.length_m
        r0, r1 = self._abutments()
        return self._raw(np.asarray(x, dtype=float), 1) - (r1 - r0) / L

    def to_dict(self):
        d = {
            "type": "iso8608",
            "road_class": self.road_class,
            "seed": int(self.seed),
            "n_min_cycles_m": self.n_min_cycles_m,
            "n_max_cycles_m": self.n_max_cycles_m,
            "n_harmonics": int(self.n_harmonics),
            "waviness": self.waviness,
        }
        if self.gd_n0_m3 is not None:
            d["gd_n0_m3"] = self.gd_n0_m3
        return d


def _kernels():
    """The compiled kernels' module (imported on first use: numba is not loaded with this one)."""
    global _KERNELS
    if _KERNELS is None:
        from ._kernels import surface

        _KERNELS = surface
    return _KERNELS


_KERNELS = None


@functools.lru_cache(maxsize=64)
def _iso_spectrum(n_min, n_max, n_harmonics, gd_n0, waviness):
    """The spatial frequencies n_k, amplitudes a_k and 2 pi n_k of the cosines (kept per class:
    a Monte Carlo study draws a new seed for every case, few classes)."""
    edges = np.geomspace(n_min, n_max, n_harmonics + 1)
    n = np.sqrt(edges[:-1] * edges[1:])
    dn = np.diff(edges)
    amp = np.sqrt(2.0 * (gd_n0 * (n / 0.1) ** (-waviness)) * dn)
    omega = 2.0 * np.pi * n
    for a in (n, amp, omega):
        a.flags.writeable = False
    return n, amp, omega


@functools.lru_cache(maxsize=64)
def _iso_components(n_min, n_max, n_harmonics, gd_n0, waviness, seed):
    """n_k, a_k and the phases phi_k of a seed (kept per profile parameters)."""
    n, amp, _ = _iso_spectrum(n_min, n_max, n_harmonics, gd_n0, waviness)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, n.size)
    phase.flags.writeable = False
    return n, amp, phase


@functools.lru_cache(maxsize=64)
def _iso_abutments(n_min, n_max, n_harmonics, gd_n0, waviness, seed, length_m):
    n, amp, phase = _iso_components(n_min, n_max, n_harmonics, gd_n0, waviness, seed)
    r = np.empty(2)
    _kernels().cosine_sum_terms(
        np.array([0.0, length_m]), _iso_spectrum(n_min, n_max, n_harmonics, gd_n0, waviness)[2], n, amp, phase, 0, r
    )
    return float(r[0]), float(r[1])


@functools.lru_cache(maxsize=64)
def _iso_ends_and_line(n_min, n_max, n_harmonics, gd_n0, waviness, seed, length_m):
    """The sums at the abutments, (r0, r1), and the line through them, (r0, r1, L), as the
    arrays :func:`_cosine_sum` takes (kept per profile)."""
    r0, r1 = _iso_abutments(n_min, n_max, n_harmonics, gd_n0, waviness, seed, length_m)
    # writable, as every array of ends and line the kernel takes (one compiled version)
    return np.array([r0, r1]), np.array([r0, r1, length_m])


#: spreading half-width of the Gaussian gridding (grid points each side of a source) and the
#: least oversampling of its grid (a power of 2 >= 2 M): the profile within 1e-13 of its
#: largest value, at grid ratios 2 and 4 (tests/test_surface.py)
_NUFFT_HALF_WIDTH = 16
_NUFFT_OVERSAMPLING = 2
#: runs shorter than this are summed term by term (the FFT does not pay for itself)
_NUFFT_MIN_RUN = 64


def cosine_sum(x, n, amp, phase, deriv=0, lo=-np.inf, hi=np.inf, ends=None, line=None) -> np.ndarray:
    """f(x) = sum_k a_k cos(2 pi n_k x + phi_k) (``deriv`` 0), f' (1) or f'' (2), at the
    positions ``x`` (m, any shape) inside [lo, hi]; 0 outside.

    A column of positions (the last axis of a 2-D ``x``; a 1-D ``x`` is one column) that steps
    uniformly, as an axle at constant speed does, is evaluated on its longest uniform run by a
    non-uniform FFT (``bridgevib._kernels.surface``), the rest term by term.  Equal to the sum
    taken term by term to 1e-13 of the largest value (tests/test_surface.py).  What depends on
    the positions and frequencies alone (the runs, their grids, the sources' windows) is kept
    for the next call at the same positions, found again only for positions and frequencies
    equal bit for bit: a new draw of phases at the same axle positions computes the rest.

    Parameters
    ----------
    x : array_like
        Positions, m.
    n, amp, phase : ndarray (K,)
        Spatial frequencies (cycles/m), amplitudes (m) and phases (rad).
    deriv : int
        0, 1 or 2: the sum or its first or second derivative in x (m/m, 1/m).
    lo, hi : float
        The positions summed (m); the others give 0.  At lo and hi themselves the sum is
        taken term by term, or is ``ends`` when given.
    ends : (float, float), optional
        The sum at lo and at hi, taken term by term before (this function's value there).
    line : (float, float, float), optional
        (r0, r1, L): subtract the line r0 + (r1 - r0) x / L (m) from the sum inside [lo, hi].
    """
    if deriv not in (0, 1, 2):
        raise InputError("deriv", deriv, "0, 1 or 2")
    n = np.ascontiguousarray(n, dtype=float)
    amp = np.ascontiguousarray(amp, dtype=float)
    phase = np.ascontiguousarray(phase, dtype=float)
    return _cosine_sum(x, n, 2.0 * np.pi * n, amp, phase, int(deriv), lo, hi, _ends(ends), _line(line))


def _ends(ends):
    """The kernels' array of the sums at lo and hi (NaN: not given)."""
    return _NO_ENDS if ends is None else np.array(ends, dtype=float)


def _line(line):
    """The kernels' array of the line (r0, r1, L) to subtract (NaN: none)."""
    return _NO_LINE if line is None else np.array(line, dtype=float)


_NO_ENDS = np.full(2, np.nan)
_NO_LINE = np.full(3, np.nan)
_NO_SPECTRUM = np.zeros((1, 1))
_NO_WORDS = np.zeros(0, dtype=np.uint64)


def _cosine_sum(x, n, omega, amp, phase, deriv, lo, hi, ends, line):
    """:func:`cosine_sum` on prepared arrays: ``omega`` = 2 pi ``n``, ``ends`` (2,) and ``line``
    (3,) NaN where not given."""
    _k = _kernels()
    x = np.asarray(x, dtype=float)
    shape = x.shape
    x2 = np.ascontiguousarray(x.reshape(-1, 1) if x.ndim != 2 else x)
    lo, hi = float(lo), float(hi)
    # the layout and windows last used for these arrays, checked (bit for bit) by the spreading
    lay = _LAYOUT_OF_ARRAY.get(id(x2))
    kept = None if lay is None else lay.windows.get(id(omega))
    grid = None
    if kept is not None and lay.params == _params(x2, lo, hi):
        grid = _k.cosine_sum_spread_grid(x2, lay.words, kept[0], *kept[1], omega, amp, phase, deriv, lay.N)
        if not grid.shape[0]:  # other bits: found by the positions' bits, or made
            grid = None
    if grid is None:
        lay = _layout(x2, lo, hi)
        win = _windows(lay, omega) if lay.M else None
        if win is not None:
            grid = _k.cosine_sum_spread_grid(x2, _NO_WORDS, _NO_WORDS, *win, omega, amp, phase, deriv, lay.N)
        elif lay.M:  # too many sources to keep their windows: a block of them at a time
            grid = np.zeros((lay.n_grids, 2 * (lay.N // 2 + 1)))
            for a in range(0, omega.shape[0], _WINDOWS_BLOCK):
                sl = slice(a, a + _WINDOWS_BLOCK)
                win = _make_windows(lay, omega[sl])
                _k.cosine_sum_spread(*win, omega[sl], amp[sl], phase[sl], deriv, lay.N, grid)
    spectrum = _NO_SPECTRUM
    if lay.M:
        # the sources spread onto the hermitian half of each grid (above), its inverse real FFT
        spectrum = _irfft_rows(grid.view(complex), lay.N)
    out = _k.cosine_sum_gathered(
        x2,
        lay.lo,
        lay.hi,
        ends,
        line,
        lay.runs,
        lay.off,
        lay.n_grids,
        lay.M,
        spectrum,
        lay.ea,
        omega,
        n,
        amp,
        phase,
        deriv,
    )
    return out.reshape(shape)


class _Layout:
    """What the NUFFT of a sum of cosines needs of its positions alone: the uniform runs of
    their columns and the grids that hold them (:func:`bridgevib._kernels.surface.cosine_sum_layout`),
    the positions the grids do not give (``off``), the oversampled grid's size ``N``, the
    Gaussian's ``tau`` and Fourier factors ``ea``; and the sources' windows per spectrum of
    frequencies (``windows``, see :func:`_windows`).  ``words``: the positions, bit for bit."""

    __slots__ = (
        "params",
        "words",
        "lo",
        "hi",
        "runs",
        "grids",
        "n_grids",
        "M",
        "N",
        "tau",
        "ea",
        "off",
        "windows",
        "nbytes",
    )


#: layouts kept, most recently used last: a Monte Carlo study or a sweep evaluates every draw
#: at the same axle positions (of its crossing), so that only the phases' part is per call
_LAYOUTS: dict = {}
#: the layout last found for an array (by its id; its bits are still compared)
_LAYOUT_OF_ARRAY: dict = {}
#: the most bytes the kept layouts (with their windows) may hold
_LAYOUTS_BYTES = 32 * 2**20
#: windows of at most this many sources x grids are kept (per spectrum and layout); more are
#: made and spread a block of _WINDOWS_BLOCK sources at a time
_WINDOWS_KEPT = 8192
_WINDOWS_BLOCK = 1024
_WINDOWS_PER_LAYOUT = 4


def _layout(x2, lo, hi):
    """The :class:`_Layout` of the positions ``x2`` (S, m), C-contiguous, summed on [lo, hi]:
    kept per positions (found by the array's identity or a hash of its bits, then compared
    with the positions kept bit for bit, so that it is the one computed afresh whatever array
    holds them and whatever was written into it), bounds and NUFFT parameters."""
    _k = _kernels()
    params = _params(x2, lo, hi)
    lay = _LAYOUT_OF_ARRAY.get(id(x2))
    if lay is not None and lay.params == params and _k.same_bits(x2, lay.words):
        return lay
    key = (params, int(_k.positions_fingerprint(x2)))
    lay = _LAYOUTS.pop(key, None)
    if lay is None or not _k.same_bits(x2, lay.words):
        lay = _new_layout(x2, lo, hi)
        lay.params = params
    _LAYOUTS[key] = lay  # the most recently used last
    if len(_LAYOUT_OF_ARRAY) >= 64:
        _LAYOUT_OF_ARRAY.clear()
    _LAYOUT_OF_ARRAY[id(x2)] = lay
    _trim()
    return lay


def _trim():
    """Forget the least recently used layouts while the kept ones (with their windows) hold
    more than _LAYOUTS_BYTES (the last one is kept)."""
    total = sum(v.nbytes for v in _LAYOUTS.values())
    if total <= _LAYOUTS_BYTES:
        return
    while total > _LAYOUTS_BYTES and len(_LAYOUTS) > 1:
        total -= _LAYOUTS.pop(next(iter(_LAYOUTS))).nbytes
    kept = {id(v) for v in _LAYOUTS.values()}
    for k in [k for k, v in _LAYOUT_OF_ARRAY.items() if id(v) not in kept]:
        del _LAYOUT_OF_ARRAY[k]


def _params(x2, lo, hi):
    """What a layout depends on besides the positions' values."""
    return (x2.shape, lo, hi, _NUFFT_HALF_WIDTH, _NUFFT_OVERSAMPLING, _NUFFT_MIN_RUN)


def _new_layout(x2, lo, hi):
    """A :class:`_Layout` computed afresh."""
    _k = _kernels()
    lay = _Layout()
    m = x2.shape[1]
    lay.words = x2.reshape(-1).view(np.uint64).copy()
    lay.lo, lay.hi = lo, hi
    lay.runs = np.empty((4, m), dtype=np.int64)  # start, length, group, offset
    lay.grids = np.zeros((2, m))  # x_ref, h
    lay.n_grids, lay.M = _k.cosine_sum_layout(x2, lo, hi, _NUFFT_MIN_RUN, lay.runs, lay.grids)
    off = np.empty(x2.size, dtype=np.int64)
    lay.off = off[: _k.cosine_sum_off(x2, lo, hi, lay.runs, lay.grids, lay.M, off)].copy()
    M = lay.M
    lay.N, lay.tau, lay.ea = 1, 1.0, np.zeros(1)
    if M:
        lay.N = N = _fft_size(_NUFFT_OVERSAMPLING * M)
        R = N / M
        lay.tau = np.pi * _NUFFT_HALF_WIDTH / (M * M * R * (R - 0.5))
        lay.ea = np.empty(M // 2 + 1)
        _k.cosine_sum_factors(M, lay.tau, lay.ea)
    lay.windows = {}
    lay.nbytes = _layout_nbytes(lay)
    return lay


def _layout_nbytes(lay) -> int:
    """The bytes a :class:`_Layout` holds: its positions, offsets, factors, runs and grids
    (48 bytes a column), and its kept windows with their frequencies."""
    own = lay.words.nbytes + lay.off.nbytes + lay.ea.nbytes + 48 * lay.runs.shape[1]
    return own + sum(w[0].nbytes + sum(a.nbytes for a in w[1]) for w in lay.windows.values())


def _windows(lay, omega):
    """The sources' windows of the frequencies ``omega`` on the grids of ``lay``
    (:func:`bridgevib._kernels.surface.cosine_sum_windows`), kept with the layout per
    frequencies array (compared bit for bit with the frequencies they were made of): the same
    for every seed of a spectrum.  None when there are too many sources to keep them."""
    if omega.shape[0] * lay.n_grids > _WINDOWS_KEPT:
        return None
    _k = _kernels()
    kept = lay.windows.get(id(omega))
    if kept is not None and _k.same_bits(omega, kept[0]):
        return kept[1]
    win = _make_windows(lay, omega)
    if len(lay.windows) >= _WINDOWS_PER_LAYOUT:
        lay.windows.pop(next(iter(lay.windows)))
    lay.windows[id(omega)] = (omega.view(np.uint64).copy(), win)
    lay.nbytes = _layout_nbytes(lay)
    _trim()
    return win


def _make_windows(lay, omega):
    """The windows (k0, conj, psi0, psi1, wt) of the frequencies ``omega`` on the grids of ``lay``."""
    _k = _kernels()
    K, G = omega.shape[0], lay.n_grids
    win = (
        np.empty((K, G), dtype=np.int64),
        np.empty((K, G), dtype=np.int8),
        np.empty((K, G)),
        np.empty((K, G)),
        np.empty((K, G, 2 * _NUFFT_HALF_WIDTH)),
    )
    _k.cosine_sum_windows(omega, lay.grids[0], lay.grids[1], _NUFFT_HALF_WIDTH, lay.tau, lay.M, lay.N, *win)
    return win


def _irfft_rows(half, N):
    """``np.fft.irfft(half, n=N, axis=1)`` of ``half`` (G, N // 2 + 1), bit for bit: NumPy's
    pocketfft ufunc called as that function calls it, with its factor 1 / N, where NumPy has it
    (NumPy 2; its Python wrapper costs about 10 us after an engine call, a third of the FFT),
    and gives the same bits on a test array the first time; else ``np.fft.irfft``."""
    global _IRFFT_UFUNC
    if _IRFFT_UFUNC is None:
        _IRFFT_UFUNC = _irfft_ufunc()
    if _IRFFT_UFUNC is False:
        return np.fft.irfft(half, n=N, axis=1)
    return _IRFFT_UFUNC(half, 1.0 / N, axes=[(1,), (), (1,)], out=np.empty((half.shape[0], N)))


def _irfft_ufunc():
    """NumPy's irfft ufunc (numpy.fft._pocketfft_umath.irfft) when it is there and gives
    np.fft.irfft's bits; False otherwise."""
    try:
        from numpy.fft import _pocketfft_umath

        f = _pocketfft_umath.irfft
        rng = np.random.default_rng(0)
        for N in (64, 4096):
            a = rng.standard_normal((2, N // 2 + 1)) + 1j * rng.standard_normal((2, N // 2 + 1))
            got = f(a, 1.0 / N, axes=[(1,), (), (1,)], out=np.empty((2, N)))
            if not np.array_equal(got, np.fft.irfft(a, n=N, axis=1)):
                return False
        return f
    except Exception:  # noqa: BLE001 - any failure of the private interface: the public one
        return False


_IRFFT_UFUNC = None


def _fft_size(n: int) -> int:
    """The smallest power of 2 >= n (the FFT's size)."""
    return 1 << (int(n) - 1).bit_length()


@dataclass(frozen=True)
class WithApproach(SurfaceProfile):
    """A profile with an approach: ``approach_m`` of the same road before the bridge.

    On and after the bridge (x >= 0) it is ``profile``, value for value.  Before it
    (-a <= x < 0) it is ``profile.approach_elevation`` (see the module docstring), and behind
    the approach's start (x < -a, where the rear axles of a long vehicle stand at the start)
    it is held level at its value at x = -a.  The vehicle starts with its front axle at
    x = -a (:func:`bridgevib.plate.simulate_plate`, :func:`bridgevib.continuous.simulate_continuous`).
    ``approach_m = 0`` is the profile itself: the same results as no approach.

    :meth:`curvature` is the profile's (the plate engine's unsprung masses use it on the
    bridge only).
    """

    profile: SurfaceProfile
    approach_m: float = 0.0

    def __post_init__(self):
        if not isinstance(self.profile, SurfaceProfile) or isinstance(self.profile, WithApproach):
            raise InputError("profile", self.profile, "a surface profile (without an approach)")
        check_nonnegative("approach_m", self.approach_m)
        object.__setattr__(self, "approach_m", float(self.approach_m))
        self.profile.check_approach(self.approach_m)

    def bind(self, span_lengths_m):
        return WithApproach(self.profile.bind(span_lengths_m), self.approach_m)

    def elevation(self, x):
        x = np.asarray(x, dtype=float)
        out = np.array(self.profile.elevation(x), dtype=float)
        if self.approach_m > 0:
            m = x < 0.0
            if np.any(m):
                out[m] = self.profile.approach_elevation(np.maximum(x[m], -self.approach_m))
        return out

    def approach_road(self, x):
        """Elevation (m) and slope d/dx of the road at points before the bridge (x < 0)."""
        x = np.asarray(x, dtype=float)
        xa = np.maximum(x, -self.approach_m)
        slope = np.where(x >= -self.approach_m, self.profile.approach_slope(xa), 0.0)
        return self.profile.approach_elevation(xa), slope

    def curvature(self, x):
        return self.profile.curvature(x)

    def to_dict(self):
        d = self.profile.to_dict()
        d["approach_m"] = self.approach_m
        return d


def approach_of(surface) -> float:
    """The approach length (m) of a profile: ``approach_m`` of a :class:`WithApproach`, else 0."""
    return surface.approach_m if isinstance(surface, WithApproach) else 0.0


#: The ``[surface]`` table of a case file (both engines): ``type`` chooses the profile.
SURFACE_TABLE = _schema.Table(
    "surface",
    (
        _schema.Key(
            "type",
            "the road profile: level, the report's half-sine waves, a measured profile, or an ISO 8608 class",
            type="text",
            choices=("level", "half_sine", "measured", "iso8608"),
            default="level",
        ),
        _schema.Key(
            "approach",
            "a stretch of the same road before the bridge, crossed on rigid ground so that the vehicle enters "
            "oscillating (level for level and half-sine; a measured profile's stations must cover it; an ISO 8608 "
            "profile continues); not with [initial] C",
            dimension="length",
            check=_schema.nonnegative(),
            default="0",
            field="WithApproach.approach_m",
            symbol="a",
        ),
    ),
    doc="The riding surface's deviation from the line through the abutments, positive upward "
    "(the report's d_P), zero off the bridge; with approach_<unit>, also on the approach before it.",
    by="type",
    variants={
        "level": (),
        "half_sine": (
            _schema.Key(
                "waves_per_span",
                "half-sine waves in each span (the report's NS; m1 for a simple span); 0 is a level surface",
                type="integer",
                check=_schema.within(0, 1000),
                default="0",
                field="HalfSineProfile.waves_per_span",
                symbol="NS, m1",
            ),
            _schema.Key(
                "amplitude",
                "peak amplitude of every wave; the first wave of each span upward",
                dimension="length",
                check=_schema.finite(),
                field="HalfSineProfile.amplitude_m",
            ),
        ),
        "measured": (
            _schema.Key(
                "stations",
                "stations from the first abutment, strictly increasing",
                dimension="length",
                many=True,
                field="MeasuredProfile.stations_m",
            ),
            _schema.Key(
                "elevations",
                "elevation at each station, positive up (natural cubic spline between them)",
                dimension="length",
                many=True,
                field="MeasuredProfile.elevations_m",
            ),
        ),
        "iso8608": (
            _schema.Key(
                "road_class",
                "ISO 8608 class A to H; Gd(n0) is the class's geometric mean (16e-6 m^3 for A, x4 per class)",
                type="text",
                choices=tuple(ISO8608_GD_N0),
                default="A",
                field="ISO8608Profile.road_class",
            ),
            _schema.Key(
                "seed",
                "seed of the random phases: the same seed gives the same profile",
                type="integer",
                check=_schema.at_least(0),
                default="0",
                field="ISO8608Profile.seed",
            ),
            _schema.Key(
                "gd_n0_m3",
                "Gd(n0) in m^3, overriding the class's",
                check=_schema.positive(),
                field="ISO8608Profile.gd_n0_m3",
            ),
            _schema.Key(
                "n_min_cycles_m",
                "lowest spatial frequency, cycles/m",
                check=_schema.positive(),
                default="0.011",
                field="ISO8608Profile.n_min_cycles_m",
            ),
            _schema.Key(
                "n_max_cycles_m",
                "highest spatial frequency, cycles/m",
                check=_schema.positive(),
                default="2.83",
                field="ISO8608Profile.n_max_cycles_m",
            ),
            _schema.Key(
                "n_harmonics",
                "cosines in the band (log-spaced)",
                type="integer",
                check=_schema.within(1, 100000),
                default="400",
                field="ISO8608Profile.n_harmonics",
            ),
            _schema.Key(
                "waviness",
                "exponent w of Gd(n) = Gd(n0) (n/n0)^-w",
                check=_schema.positive(),
                default="2",
                field="ISO8608Profile.waviness",
            ),
        ),
    },
)


def surface_from_values(v: _schema.Values) -> SurfaceProfile:
    """The profile of a parsed ``[surface]`` table (:data:`SURFACE_TABLE`); with
    ``approach_<unit>``, a :class:`WithApproach`."""
    profile = _profile_from_values(v)
    if "approach" in v:
        return _schema.translated(v, WithApproach, profile, v.si("approach"))
    return profile


def _profile_from_values(v: _schema.Values) -> SurfaceProfile:
    kind = v.variant
    if kind == "level":
        return LevelSurface()
    if kind == "half_sine":
        amp = v.require("amplitude")
        return _schema.translated(v, HalfSineProfile, v.typed("waves_per_span", 0), amp)
    if kind == "measured":
        st, el = v.require("stations"), v.require("elevations")
        return _schema.translated(v, MeasuredProfile, tuple(st), tuple(el))
    kw = {name: v.typed(name) for name in v if name not in ("type", "approach")}
    return _schema.translated(v, ISO8608Profile, **kw)


def surface_from_dict(d: dict | None, where: _schema.Where | None = None) -> SurfaceProfile:
    """Build a profile from a case-file ``[surface]`` table (see :data:`SURFACE_TABLE`)."""
    where = (where or _schema.Where()).at("surface")
    return surface_from_values(SURFACE_TABLE.parse(d if d is not None else {}, where))
