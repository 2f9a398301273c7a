"""The single-axle vehicle of the simple-span engine (report Fig. 2.2): :class:`PlateVehicle`
and the report's H15-44 / HS20-44 axles (:func:`standard_vehicle`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .. import kinematics
from ..errors import InputError, Interval, check_at, check_nonnegative, check_positive
from ..units import IN, KIP, MPH, G

__all__ = ["PlateVehicle", "standard_vehicle", "TIRE_STIFFNESS_N_M"]

#: Tire spring of each wheel of the report's vehicles, 6 kip/in (section 3.3.1).
TIRE_STIFFNESS_N_M = 6.0 * KIP / IN


# --------------------------------------------------------------------------- vehicle
@dataclass(frozen=True)
class PlateVehicle:
    """Single-axle vehicle of Figure 2.2 (SI).

    Parameters
    ----------
    axle_load_N : float
        Total weight W = (M + 2 m) g, N.
    speed_m_s : float
        Speed v, m/s (with an acceleration, the speed at which the axle enters the span).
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
    tire_damping_N_s_m : float
        A viscous damper c in parallel with each wheel's tire spring, N s/m (0: none).
    acceleration_m_s2 : float
        Constant acceleration over the crossing, m/s^2 (negative brakes; 0: constant speed): the
        axle is at x(t) = v t + a t^2 / 2 from its entry, and stands once a braking axle stops.
    """

    axle_load_N: float
    speed_m_s: float
    wheel_eta: tuple
    tire_stiffness_N_m: float = TIRE_STIFFNESS_N_M
    unsprung_ratio: float = 0.0
    roll_inertia_ratio: float = 0.5
    name: str = ""
    tire_damping_N_s_m: float = 0.0
    acceleration_m_s2: float = 0.0

    #: the bounds of the dimensionless inputs, once (the case tables' keys read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {
        "wheel_eta": Interval(0.0, 1.0),
        "unsprung_ratio": Interval(0.0, 1.0, hi_open=True),
    }

    def __post_init__(self):
        w = f"PlateVehicle {self.name!r}" if self.name else "PlateVehicle"
        check_at(check_positive, "axle_load_N", self.axle_load_N, w)
        check_at(check_positive, "speed_m_s", self.speed_m_s, w)
        eta = self.wheel_eta
        if isinstance(eta, (int, float)):
            eta = (eta,)
        try:
            eta = tuple(float(e) for e in eta)
        except (TypeError, ValueError):
            raise InputError("wheel_eta", self.wheel_eta, "one or two numbers in [0, 1]", w) from None
        if len(eta) not in (1, 2):
            raise InputError("wheel_eta", self.wheel_eta, "one or two wheel positions", w)
        on_deck = self.BOUNDS["wheel_eta"]
        for e in eta:
            if not on_deck.contains(e):
                raise InputError("wheel_eta", self.wheel_eta, f"positions on the deck, eta = y/b {on_deck.allowed}", w)
        if len(eta) == 2 and not eta[0] < eta[1]:
            raise InputError("wheel_eta", self.wheel_eta, "two increasing positions (left wheel first)", w)
        object.__setattr__(self, "wheel_eta", eta)
        check_at(check_positive, "tire_stiffness_N_m", self.tire_stiffness_N_m, w)
        self.BOUNDS["unsprung_ratio"].check("unsprung_ratio", self.unsprung_ratio, w)
        check_at(check_positive, "roll_inertia_ratio", self.roll_inertia_ratio, w)
        check_at(check_nonnegative, "tire_damping_N_s_m", self.tire_damping_N_s_m, w)
        object.__setattr__(self, "tire_damping_N_s_m", float(self.tire_damping_N_s_m))
        a = self.acceleration_m_s2
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a):
            raise InputError("acceleration_m_s2", a, "a finite number (m/s^2; < 0 brakes)", w)
        object.__setattr__(self, "acceleration_m_s2", float(a))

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
        return {
            "axle_load_N": self.axle_load_N,
            "speed_m_s": self.speed_m_s,
            "wheel_eta": list(self.wheel_eta),
            "tire_stiffness_N_m": self.tire_stiffness_N_m,
            "unsprung_ratio": self.unsprung_ratio,
            "roll_inertia_ratio": self.roll_inertia_ratio,
            **({"tire_damping_N_s_m": self.tire_damping_N_s_m} if self.tire_damping_N_s_m else {}),
            **({"acceleration_m_s2": self.acceleration_m_s2} if self.acceleration_m_s2 else {}),
        }

    def crossing_time_s(self, span_m: float) -> float:
        """From the axle's entry until it leaves the span, s: L / v; with an acceleration a the
        root of v T + a T^2 / 2 = L (inf when a braking axle stops on the span first)."""
        return kinematics.travel_time_s(span_m, self.speed_m_s, self.acceleration_m_s2)

    def stopping_distance_m(self) -> float:
        """How far past its entry a braking axle stops, m: v^2 / (2 |a|) (inf unless a < 0)."""
        return kinematics.stopping_distance_m(self.speed_m_s, self.acceleration_m_s2)


def standard_vehicle(loading: str, wheel_eta, speed_mph: float = 60.0, n_wheels: int = 2, **kw) -> PlateVehicle:
    """The report's single-axle vehicles: 'H15-44' (30 kip) or 'HS20-44' (72 kip).

    Tire spring 6 kip/in per wheel, unsprung weight neglected (sec. 3.3.1), rho = 0.5
    (the only value the report prints, Table 3.1).  With ``n_wheels = 1`` the single
    wheel carries the whole axle load and both tire springs (12 kip/in), so that the
    vehicle frequency is unchanged (and both tire dampers, ``tire_damping_N_s_m``).
    """
    loads = {"H15-44": 30.0, "HS20-44": 72.0}
    if loading not in loads:
        raise InputError("loading", loading, "one of 'H15-44', 'HS20-44'")
    k = kw.pop("tire_stiffness_N_m", TIRE_STIFFNESS_N_M) * (2 if n_wheels == 1 else 1)
    if "tire_damping_N_s_m" in kw and n_wheels == 1:
        kw["tire_damping_N_s_m"] = 2 * kw["tire_damping_N_s_m"]
    return PlateVehicle(
        axle_load_N=loads[loading] * KIP,
        speed_m_s=speed_mph * MPH,
        wheel_eta=wheel_eta,
        tire_stiffness_N_m=k,
        name=loading,
        **kw,
    )
