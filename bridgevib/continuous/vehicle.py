"""Tractor-trailer load units of report Fig. 2.11 and Table 4.1.

A vehicle is one, two or three axles under rigid sprung masses (viscous damping and the
chassis neglected, unsprung weights lumped at the axles, report section 2.3.2):

* three axles: tractor (sprung weight W1, dynamic index i1, axles 1 and 2 at spacing l1,
  centre of gravity a1 l1 ahead of axle 2) and trailer (W2, i2, axle 3 at l2 behind
  axle 2, resting on the fifth-wheel pivot a5 l1 ahead of axle 2, centre of gravity
  a3 x (pivot-to-axle-3 distance) ahead of axle 3);
* two axles: one rigid body W1 on axles 1 and 2;
* one axle: a single mass on one spring system.

Coordinates z_i: vertical displacement (positive down) of the sprung mass above axle i.
The kinetic energy of the rigid bodies gives the mass matrix (W/g) A of eq. 2-72
(a_ij dimensionless); the equations of motion are eq. 2-71,
``A z'' = -(g/W) (P - P_st)``.

Each axle: a tire spring k_t in series with a suspension spring k_s that is locked by
interleaf (Coulomb) friction until the friction force reaches F' = mu P_st (Fig. 2.14):
stick, stiffness k_t; slip, k_ts = k_t k_s / (k_t + k_s).  k_t and k_ts follow from the
axle pseudo-frequencies of Table 4.1, f = (1/2 pi) sqrt(k g / P_st):
``k = (2 pi f)^2 P_st / g``.  mu = 0 means the suspension always acts (springs in series),
mu = inf that it never does (tire only).

Where Table 4.1 gives a range, presets take the middle of it (i1 = 0.75, i2 = 1.3 for three
axles, i1 = 1.3 for two; f_t = 3.425 Hz; f_ts = 1.61, 2.065, 2.05 Hz); the coefficient of
interleaf friction is 0.15 on every axle, the value the report uses for all its smooth-vehicle
studies (Art. 4.5.1.3), rather than Table 4.1's ranges.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import ClassVar

import numpy as np

from .._memo import Memo, fields_except
from ..errors import InputError, Interval, check_int, check_nonnegative, check_positive
from ..units import FT, KIP, G

__all__ = ["Vehicle", "VEHICLE_PRESETS", "vehicle_preset", "sprung_mass_vehicle", "SPRUNG_MASS", "F_T_MID_HZ"]

F_T_MID_HZ = 3.425  # middle of Table 4.1's 3.13-3.72 cps


@dataclass(frozen=True)
class Vehicle:
    """A one-, two- or three-axle load unit (report Fig. 2.11, Table 4.1).

    Parameters
    ----------
    n_axles : int
        1, 2 or 3.
    weight_N : float
        Total weight W, N.
    axle_spacings_m : tuple of float
        (l1,) or (l1, l2): spacing of axles 1-2 and 2-3, m (empty for one axle).
    sprung_weight_ratios : tuple of float
        W1/W (two or three axles) and W2/W (three axles).
    unsprung_weight_ratios : tuple of float
        w_i/W per axle (lumped at the axles; eq. 2-72's w1..w3).
    dynamic_indices : tuple of float
        i1 (tractor), i2 (trailer): radius of gyration squared over the product of the
        distances from the centre of gravity to the two supports.
    a1, a3, a5 : float
        Geometry ratios of Fig. 2.11 (a2 = 1 - a1, a4 = 1 - a3).
    tire_frequencies_hz : tuple of float
        f_t,i: axle pseudo-frequency on the tire spring only.
    series_frequencies_hz : tuple of float
        f_ts,i: axle pseudo-frequency on tire and suspension springs in series (< f_t,i).
    interleaf_friction : tuple of float
        mu_i, F'_i = mu_i P_st,i; 0 = suspension always active, inf = never.
    speed_m_s : float
        Constant speed v, m/s.
    name : str
    tire_damping_N_s_m : tuple of float
        c_t,i: a viscous damper in parallel with each tire spring, N s/m (one number for
        every axle, or a tuple of one per axle; empty: none, 0).
    suspension_damping_N_s_m : tuple of float
        c_s,i: a viscous damper in parallel with each suspension spring and its interleaf
        friction, N s/m (as ``tire_damping_N_s_m``).
    acceleration_m_s2 : float
        Constant acceleration a over the crossing, m/s^2, negative for braking; ``speed_m_s``
        is then the front axle's speed as it enters, and the front axle is at
        x = v t + a t^2 / 2 (a braking vehicle stands still once it stops).  Only the vertical
        dynamics are modelled: the longitudinal braking or traction force is not.
    """

    n_axles: int
    weight_N: float
    axle_spacings_m: tuple
    sprung_weight_ratios: tuple
    unsprung_weight_ratios: tuple
    dynamic_indices: tuple
    a1: float
    a3: float
    a5: float
    tire_frequencies_hz: tuple
    series_frequencies_hz: tuple
    interleaf_friction: tuple
    speed_m_s: float
    name: str = "vehicle"
    tire_damping_N_s_m: tuple = ()
    suspension_damping_N_s_m: tuple = ()
    acceleration_m_s2: float = 0.0

    #: the bounds of the ratios, once (the case table's keys read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {
        nm: Interval(0.0, 1.0) for nm in ("sprung_weight_ratios", "unsprung_weight_ratios", "a1", "a3", "a5")
    }

    def __post_init__(self):
        n = check_int("n_axles", self.n_axles, lo=1, hi=3)
        check_positive("weight_N", self.weight_N)
        check_positive("speed_m_s", self.speed_m_s)

        def vec(name, value, size, fn):
            v = tuple(value)
            if len(v) != size:
                raise InputError(name, v, f"a list of {size} values for a {n}-axle vehicle")
            for x in v:
                fn(name, x)
            return tuple(float(x) for x in v)

        object.__setattr__(self, "axle_spacings_m", vec("axle_spacings_m", self.axle_spacings_m, n - 1, check_positive))
        object.__setattr__(
            self,
            "sprung_weight_ratios",
            vec(
                "sprung_weight_ratios",
                self.sprung_weight_ratios,
                {1: 0, 2: 1, 3: 2}[n],
                self.BOUNDS["sprung_weight_ratios"].check,
            ),
        )
        object.__setattr__(
            self,
            "unsprung_weight_ratios",
            vec("unsprung_weight_ratios", self.unsprung_weight_ratios, n, self.BOUNDS["unsprung_weight_ratios"].check),
        )
        object.__setattr__(
            self, "dynamic_indices", vec("dynamic_indices", self.dynamic_indices, {1: 0, 2: 1, 3: 2}[n], check_positive)
        )
        object.__setattr__(
            self, "tire_frequencies_hz", vec("tire_frequencies_hz", self.tire_frequencies_hz, n, check_positive)
        )
        object.__setattr__(
            self, "series_frequencies_hz", vec("series_frequencies_hz", self.series_frequencies_hz, n, check_positive)
        )
        object.__setattr__(
            self,
            "interleaf_friction",
            vec(
                "interleaf_friction", self.interleaf_friction, n, lambda nm, x: check_nonnegative(nm, x, allow_inf=True)
            ),
        )
        if not (isinstance(self.acceleration_m_s2, (int, float)) and np.isfinite(self.acceleration_m_s2)):
            raise InputError("acceleration_m_s2", self.acceleration_m_s2, "a finite number (m/s^2; < 0 brakes)")
        object.__setattr__(self, "acceleration_m_s2", float(self.acceleration_m_s2))
        for nm in ("tire_damping_N_s_m", "suspension_damping_N_s_m"):
            c = getattr(self, nm)
            c = (c,) * n if np.isscalar(c) else tuple(c)
            object.__setattr__(self, nm, vec(nm, c or (0.0,) * n, n, check_nonnegative))
        for k, (ft, fts) in enumerate(zip(self.tire_frequencies_hz, self.series_frequencies_hz, strict=True)):
            if not fts < ft:
                raise InputError(
                    f"series_frequencies_hz[{k}]",
                    fts,
                    f"< tire_frequencies_hz[{k}] = {ft} (springs in series are softer than the tire alone)",
                )
        for nm in ("a1", "a3", "a5"):
            self.BOUNDS[nm].check(nm, getattr(self, nm))
        total = sum(self.sprung_weight_ratios) + sum(self.unsprung_weight_ratios)
        if n == 1:
            total = 1.0
        if abs(total - 1.0) > 1e-6:
            raise InputError(
                "sprung_weight_ratios",
                self.sprung_weight_ratios,
                f"such that sprung and unsprung weight ratios sum to 1 (they sum to {total:.6g})",
            )
        if np.any(self.static_axle_loads_N <= 0):
            raise InputError(
                "a1",
                self.a1,
                "such that every static axle load is > 0 "
                f"(got {np.round(self.static_axle_loads_N / KIP, 3).tolist()} kip)",
            )

    # ----------------------------------------------------------------- derived
    @property
    def damped(self) -> bool:
        """Whether any tire or suspension damper is not 0."""
        return any(self.tire_damping_N_s_m) or any(self.suspension_damping_N_s_m)

    @property
    def length_m(self) -> float:
        """Distance from the front to the last axle, m (l1 + l2)."""
        return float(sum(self.axle_spacings_m))

    @property
    def axle_offsets_m(self) -> np.ndarray:
        """Distance of each axle behind the front axle, m."""
        return np.concatenate([[0.0], np.cumsum(self.axle_spacings_m)])

    @cached_property
    def static_axle_loads_N(self) -> np.ndarray:
        """P_st,i from the weight distribution and geometry (statics of Fig. 2.11)."""
        W = self.weight_N
        n = self.n_axles
        w = np.array(self.unsprung_weight_ratios) * W
        if n == 1:
            return np.array([W])
        W1 = self.sprung_weight_ratios[0] * W
        a1 = self.a1
        if n == 2:
            return np.array([a1 * W1 + w[0], (1 - a1) * W1 + w[1]])
        W2 = self.sprung_weight_ratios[1] * W
        pivot = self.a3 * W2
        a5 = self.a5
        return np.array(
            [a1 * W1 + a5 * pivot + w[0], (1 - a1) * W1 + (1 - a5) * pivot + w[1], (1 - self.a3) * W2 + w[2]]
        )

    @cached_property
    def mass_coefficients(self) -> np.ndarray:
        """The dimensionless matrix A of eq. 2-72 (mass matrix = (W/g) A)."""
        n = self.n_axles
        w = np.array(self.unsprung_weight_ratios)
        if n == 1:
            return np.array([[1.0]])
        r1 = self.sprung_weight_ratios[0]
        a1, a2 = self.a1, 1.0 - self.a1
        i1 = self.dynamic_indices[0]
        A = np.zeros((n, n))
        A[0, 0] = (a1**2 + a1 * a2 * i1) * r1 + w[0]
        A[1, 1] = (a2**2 + a1 * a2 * i1) * r1 + w[1]
        A[0, 1] = a1 * a2 * (1 - i1) * r1
        if n == 3:
            r2 = self.sprung_weight_ratios[1]
            a3, a4, a5 = self.a3, 1.0 - self.a3, self.a5
            i2 = self.dynamic_indices[1]
            t = (a3**2 + a3 * a4 * i2) * r2
            A[0, 0] += a5**2 * t
            A[0, 1] += a5 * (1 - a5) * t
            A[1, 1] += (1 - a5) ** 2 * t
            A[0, 2] = a3 * a4 * a5 * (1 - i2) * r2
            A[1, 2] = a3 * a4 * (1 - a5) * (1 - i2) * r2
            A[2, 2] = (a4**2 + a3 * a4 * i2) * r2 + w[2]
        return A + np.triu(A, 1).T

    @property
    def mass_matrix_kg(self) -> np.ndarray:
        return self.weight_N / G * self.mass_coefficients

    @property
    def tire_stiffness_N_m(self) -> np.ndarray:
        """k_t,i = (2 pi f_t,i)^2 P_st,i / g."""
        return (2 * np.pi * np.array(self.tire_frequencies_hz)) ** 2 * self.static_axle_loads_N / G

    @property
    def series_stiffness_N_m(self) -> np.ndarray:
        """k_ts,i = (2 pi f_ts,i)^2 P_st,i / g."""
        return (2 * np.pi * np.array(self.series_frequencies_hz)) ** 2 * self.static_axle_loads_N / G

    @property
    def suspension_stiffness_N_m(self) -> np.ndarray:
        """k_s,i from 1/k_ts = 1/k_t + 1/k_s (eq. 2-74)."""
        kt, kts = self.tire_stiffness_N_m, self.series_stiffness_N_m
        return 1.0 / (1.0 / kts - 1.0 / kt)

    @property
    def friction_limit_N(self) -> np.ndarray:
        """F'_i = mu_i P_st,i (eq. 2-75); inf where mu is infinite."""
        mu = np.array(self.interleaf_friction)
        return np.where(np.isinf(mu), np.inf, mu * self.static_axle_loads_N)

    def frequencies_hz(self, active: str = "tire") -> np.ndarray:
        """Natural frequencies of the vehicle on a rigid level road (Hz), with every
        axle on its tire spring (``active='tire'``) or springs in series ('series')."""
        return _frequencies_hz(self.key_without_speed(), self, active).copy()

    def key_without_speed(self) -> tuple:
        """Every field but the speed, the acceleration and the name: what the vehicle's
        mechanics depend on."""
        return fields_except(self, "speed_m_s", "name", "acceleration_m_s2")


_FREQUENCIES = Memo()


def _frequencies_hz(key: tuple, vehicle: Vehicle, active: str) -> np.ndarray:
    """Vehicle.frequencies_hz, once per distinct vehicle (``key``: every field but the speed
    and the name, which do not change the frequencies)."""

    def compute():
        k = vehicle.tire_stiffness_N_m if active == "tire" else vehicle.series_stiffness_N_m
        w2 = np.linalg.eigvals(np.linalg.solve(vehicle.mass_matrix_kg, np.diag(k)))
        return np.sort(np.sqrt(np.abs(w2.real))) / (2 * np.pi)

    return _FREQUENCIES.get((key, active), compute)


# ------------------------------------------------------------------ presets
_FTS3 = (1.61, 2.065, 2.05)  # middles of Table 4.1's f_ts ranges, three-axle
_FTS2 = (2.065, 2.05)  # two-axle
_FTS1 = (2.05,)  # single-axle
_MU = 0.15


def _three_axle(W_kip, l1_ft, l2_ft, name, speed_m_s=60 * 0.44704):
    return Vehicle(
        3,
        W_kip * KIP,
        (l1_ft * FT, l2_ft * FT),
        (0.08, 0.80),
        (0.03, 0.05, 0.04),
        (0.75, 1.3),
        0.602,
        0.494,
        0.083,
        (F_T_MID_HZ,) * 3,
        _FTS3,
        (_MU,) * 3,
        speed_m_s,
        name,
    )


def _two_axle(W_kip, l1_ft, front_kip, name, speed_m_s=60 * 0.44704):
    W1 = 0.90 * W_kip
    a1 = (front_kip - 0.05 * W_kip) / W1
    return Vehicle(
        2,
        W_kip * KIP,
        (l1_ft * FT,),
        (0.90,),
        (0.05, 0.05),
        (1.3,),
        a1,
        0.5,
        0.0,
        (F_T_MID_HZ,) * 2,
        _FTS2,
        (_MU,) * 2,
        speed_m_s,
        name,
    )


#: VBI-2D's and Yang & Wu's 1-DOF verification vehicle: mass, spring, damper
SPRUNG_MASS = {"mass_kg": 5750.0, "stiffness_N_m": 1595e3, "damping_N_s_m": 0.0}


def sprung_mass_vehicle(
    mass_kg: float,
    stiffness_N_m: float,
    damping_N_s_m: float = 0.0,
    speed_m_s: float = 60 * 0.44704,
    name: str = "sprung mass",
) -> Vehicle:
    """A 1-DOF sprung mass: one mass m on one spring k and one damper c in parallel.

    The one-axle unit with no unsprung weight (its mass W/g = m), the suspension locked
    (mu = inf), the tire spring k (pseudo-frequency sqrt(k/m) / 2 pi) and the tire damper c.
    The series frequency, idle with the suspension locked, is set to half the tire's.
    """
    check_positive("mass_kg", mass_kg)
    check_positive("stiffness_N_m", stiffness_N_m)
    check_nonnegative("damping_N_s_m", damping_N_s_m)
    f = float(np.sqrt(stiffness_N_m / mass_kg) / (2 * np.pi))
    return Vehicle(
        1,
        mass_kg * G,
        (),
        (),
        (0.0,),
        (),
        0.5,
        0.5,
        0.0,
        (f,),
        (0.5 * f,),
        (float("inf"),),
        speed_m_s,
        name,
        tire_damping_N_s_m=(float(damping_N_s_m),),
    )


VEHICLE_PRESETS = {
    # HS 20-44 as the report idealises it: Table 4.1's three-axle unit, 8/32/32 kip,
    # tractor 12 ft, trailer 30 ft (the l2 = 30 ft column of Tables 4.9 and 5.5 is the baseline).
    "HS20-44": lambda: _three_axle(72.0, 12.0, 30.0, "HS20-44"),
    # HS 15-44: the same unit at 75 % of the weight (6/24/24 kip, AASHTO).
    "HS15-44": lambda: _three_axle(54.0, 12.0, 30.0, "HS15-44"),
    # H 20-44: two axles 8/32 kip at 14 ft (AASHTO); two-axle data of Table 4.1.
    "H20-44": lambda: _two_axle(40.0, 14.0, 8.0, "H20-44"),
    # H 15-44: two axles 6/24 kip at 14 ft.
    "H15-44": lambda: _two_axle(30.0, 14.0, 6.0, "H15-44"),
    # Table 4.1's "typical" vehicles. The three-axle column of Tables 4.8 and 5.4 equals the
    # l2 = 20 ft column of Tables 4.9 and 5.5, so its trailer spacing is 20 ft.
    "typical 3-axle": lambda: _three_axle(72.0, 12.0, 20.0, "typical 3-axle"),
    # two-axle 64 kip, 32/32: spacing 14-35 ft in Table 4.1; the middle, 24.5 ft, is taken.
    "typical 2-axle": lambda: _two_axle(64.0, 24.5, 32.0, "typical 2-axle"),
    # VBI-2D's and Yang & Wu's verification vehicle (the keys mass_<unit>, stiffness_<unit>,
    # damping_<unit> of a case file set its three parts)
    "sprung mass": lambda: sprung_mass_vehicle(**SPRUNG_MASS),
    "typical 1-axle": lambda: Vehicle(
        1, 64.0 * KIP, (), (), (0.0,), (), 0.5, 0.5, 0.0, (F_T_MID_HZ,), _FTS1, (_MU,), 60 * 0.44704, "typical 1-axle"
    ),
}


def vehicle_preset(name: str, **changes) -> Vehicle:
    """A named vehicle: 'HS20-44', 'HS15-44', 'H20-44', 'H15-44', 'typical 3-axle', ..."""
    if name not in VEHICLE_PRESETS:
        raise InputError("preset", name, "one of " + ", ".join(repr(k) for k in VEHICLE_PRESETS))
    v = _PRESETS_BUILT.get(name, VEHICLE_PRESETS[name])  # frozen: built and validated once
    return replace(v, **changes) if changes else v


_PRESETS_BUILT = Memo()
