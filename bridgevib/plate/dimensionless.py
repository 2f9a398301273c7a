"""The report's dimensionless inputs of the simple-span engine (eqs. 2-1, 2-17, 2-24, 2-43,
2-44) and their equivalent SI system."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from ..errors import InputError, Interval, check_at, check_nonnegative, check_positive
from ..surface import HalfSineProfile
from ..units import G
from .bridge import PlateBridge, girder_values
from .vehicle import PlateVehicle

__all__ = ["PlateParameters"]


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

    #: the bounds of the inputs that have them, once (the [dimensionless] table's keys read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {
        "n_girders": PlateBridge.BOUNDS["n_girders"],
        "m1": Interval(0, 1000, integer=True),
        "omega": PlateVehicle.BOUNDS["unsprung_ratio"],
        "eta": PlateVehicle.BOUNDS["wheel_eta"],
    }

    def __post_init__(self):
        w = "PlateParameters"
        self.BOUNDS["n_girders"].check("n_girders", self.n_girders, w)
        self.BOUNDS["m1"].check("m1", self.m1, w)
        for k in ("c", "lam", "alpha", "nu", "kappa", "rho"):
            check_at(check_positive, k, getattr(self, k), w)
        check_at(check_nonnegative, "k", self.k, w)
        check_at(check_nonnegative, "gamma", self.gamma, w)
        self.BOUNDS["omega"].check("omega", self.omega, w)
        for k in ("lam", "k", "gamma"):
            if getattr(self, k + "_exterior") is None:
                object.__setattr__(self, k + "_exterior", getattr(self, k))
        check_at(check_positive, "lam_exterior", self.lam_exterior, w)
        check_at(check_nonnegative, "k_exterior", self.k_exterior, w)
        check_at(check_nonnegative, "gamma_exterior", self.gamma_exterior, w)
        g = girder_values(self.n_girders, self.gamma, self.gamma_exterior)
        if not g.sum() < 1.0:
            raise InputError(
                "gamma",
                self.gamma,
                f"such that the girders weigh less than the bridge (sum gamma_i = {g.sum():g} must be < 1)",
                w,
            )
        eta = tuple(float(x) for x in (self.eta if not isinstance(self.eta, (int, float)) else (self.eta,)))
        if (
            len(eta) not in (1, 2)
            or not all(self.BOUNDS["eta"].contains(x) for x in eta)
            or (len(eta) == 2 and not eta[0] < eta[1])
        ):
            raise InputError(
                "eta", self.eta, "one or two increasing wheel positions on the deck, eta = y/b in [0, 1]", w
            )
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
        lam = girder_values(n, self.lam, self.lam_exterior)
        kk = girder_values(n, self.k, self.k_exterior)
        gam = girder_values(n, self.gamma, self.gamma_exterior)
        b = self.c * L
        mpl = Mb / L
        mu = (1.0 - gam.sum()) * mpl / b
        mb = gam * mpl
        Tb = 2.0 * self.alpha * L / v
        fb = 1.0 / Tb
        total = fb**2 * 4.0 * L**4 * mpl / math.pi**2  # D b + sum EI
        Db = total / (1.0 + lam.sum())
        D = Db / b
        EI = lam * Db
        GJ = kk * Db
        ext = 0 if n == 1 else -1
        bridge = PlateBridge(
            span_m=L,
            width_m=b,
            n_girders=n,
            slab_D_N_m=D,
            slab_mass_kg_m2=mu,
            EI_interior_N_m2=float(EI[1] if n >= 3 else EI[0]),
            EI_exterior_N_m2=float(EI[ext]),
            mass_interior_kg_m=float(mb[1] if n >= 3 else mb[0]),
            mass_exterior_kg_m=float(mb[ext]),
            GJ_interior_N_m2=float(GJ[1] if n >= 3 else GJ[0]),
            GJ_exterior_N_m2=float(GJ[ext]),
            name="dimensionless",
        )
        W = self.nu * Mb * G
        M = (1.0 - self.omega) * W / G
        nw = len(self.eta)
        ktot = 4.0 * math.pi**2 * self.kappa * fb**2 * M
        vehicle = PlateVehicle(
            axle_load_N=W,
            speed_m_s=v,
            wheel_eta=self.eta,
            tire_stiffness_N_m=ktot / nw,
            unsprung_ratio=self.omega,
            roll_inertia_ratio=self.rho,
            name="dimensionless",
        )
        w0 = W * L**3 / bridge.EI[bridge.reference_girder]
        surfaces = tuple(HalfSineProfile(int(self.m1), -w0 * ej).bind([L]) for ej in self.e)
        return bridge, vehicle, surfaces, w0

    @classmethod
    def from_dimensional(cls, bridge: PlateBridge, vehicle: PlateVehicle) -> PlateParameters:
        """The dimensionless parameters of a dimensional system (eqs. 2-43, 2-44)."""
        Db = bridge.slab_D_N_m * bridge.width_m
        Wb = bridge.weight_N
        ms = bridge.girder_mass * bridge.span_m * G / Wb
        n = bridge.n_girders
        ext = 0 if n == 1 else -1
        ii = 1 if n >= 3 else 0
        fb = bridge.beam_frequency_Hz
        return cls(
            n_girders=n,
            c=bridge.width_m / bridge.span_m,
            lam=bridge.EI[ii] / Db,
            lam_exterior=bridge.EI[ext] / Db,
            k=bridge.GJ[ii] / Db,
            k_exterior=bridge.GJ[ext] / Db,
            gamma=float(ms[ii]),
            gamma_exterior=float(ms[ext]),
            rho=vehicle.roll_inertia_ratio,
            omega=vehicle.unsprung_ratio,
            alpha=vehicle.speed_m_s / (fb * 2.0 * bridge.span_m),
            nu=vehicle.axle_load_N / Wb,
            kappa=(vehicle.frequency_Hz / fb) ** 2,
            eta=vehicle.wheel_eta,
        )
