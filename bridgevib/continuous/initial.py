"""Initial conditions of a crossing (report Art. 4.5.1, eq. 4-2).

The bridge starts at rest in its static equilibrium under its own weight (y = 0).
The vehicle either rolls in smoothly (static equilibrium, "smooth vehicle") or oscillates
on the approach: while on the level, rigid approach each axle's force is taken as the
simple-harmonic ``P_i(t) = P_st,i [1 + C_i cos(omega_i t + theta_i)]`` so that at the
instant the front axle enters the bridge (t = 0) it is ``(1 + C_i cos theta_i) P_st,i``
(eq. 4-2).  The initial friction force F_i(0) may be anywhere in [-F'_i, F'_i]; it is
given as ``mu_i = F_i(0) / P_st,i`` (the report's initial coefficient of friction).

How the vehicle state follows (level approach, bridge undeflected, so u_i = z_i):

* force increment dP_i = C_i cos(theta_i) P_st,i; suspension deformation
  ds_i = (dP_i - F_i(0)) / k_s,i; tire deformation dP_i / k_t,i; z_i = u_i = their sum.
  With mu_i = inf ("suspension locked", the report's mu_i = infinity) F_i(0) = dP_i and ds_i = 0;
  with F' = 0 (mu = 0) the friction force is 0.
* velocity: dP/dt = k_i dz/dt with k_i the stiffness active at t = 0 (k_t while the
  friction holds, k_ts when F' = 0), and omega_i = 2 pi f_i the axle's pseudo-frequency on
  that stiffness, so ``dz_i/dt(0) = -C_i sin(theta_i) omega_i P_st,i / k_i``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._memo import Memo
from ..errors import InputError, check_finite, check_nonnegative

__all__ = ["InitialConditions", "SMOOTH"]

# the state at t = 0 of a vehicle under initial conditions, once per pair of objects (a case's
# checks and its crossing ask for it several times): keyed by the objects' ids, which the value
# keeps (then the state), so that an id stays its object's; both objects are frozen
_STATES = Memo(max_kept=256)


@dataclass(frozen=True)
class InitialConditions:
    """Vehicle state at entry.

    Parameters
    ----------
    C : tuple of float
        Amplitudes C_i of the initial force variation, per axle (eq. 4-2); () = smooth.
        One value applies to every axle.
    theta_deg : tuple of float
        Initial phase angles theta_i, degrees.
    initial_friction_ratio : tuple of float
        mu_i = F_i(0) / P_st,i, with |F_i(0)| <= F'_i; ``inf`` = suspension locked.
    """

    C: tuple = ()
    theta_deg: tuple = ()
    initial_friction_ratio: tuple = ()

    def __post_init__(self):
        for nm in ("C", "theta_deg", "initial_friction_ratio"):
            v = getattr(self, nm)
            if isinstance(v, (int, float)):
                v = (v,)
            object.__setattr__(self, nm, tuple(float(x) for x in v))
        for c in self.C:
            check_nonnegative("C", c)
        for t in self.theta_deg:
            check_finite("theta_deg", t)
        for mu in self.initial_friction_ratio:
            if not (math.isinf(mu) and mu > 0):
                check_finite("initial_friction_ratio", mu)

    @property
    def smooth(self) -> bool:
        return all(c == 0 for c in self.C)

    def per_axle(self, n_axles: int):
        def expand(name, v, default):
            if len(v) == 0:
                return np.full(n_axles, default)
            if len(v) == 1:
                return np.full(n_axles, v[0])
            if len(v) != n_axles:
                raise InputError(name, v, f"one value or a list of {n_axles} (one per axle)")
            return np.array(v, dtype=float)

        return (
            expand("C", self.C, 0.0),
            np.deg2rad(expand("theta_deg", self.theta_deg, 0.0)),
            expand("initial_friction_ratio", self.initial_friction_ratio, 0.0),
        )

    def vehicle_state(self, vehicle):
        """z, dz/dt, suspension deformation ds, force P at t = 0 (SI arrays per axle, the
        caller's own).

        Raises
        ------
        InputError
            An initial friction force beyond the friction limit, |F_i(0)| > F'_i (every time)."""
        kept = _STATES.get((id(self), id(vehicle)), lambda: (self, vehicle, self._vehicle_state(vehicle)))[2]
        return tuple(a.copy() for a in kept)

    def _vehicle_state(self, vehicle):
        n = vehicle.n_axles
        C, th, mu0 = self.per_axle(n)
        Pst = vehicle.static_axle_loads_N
        kt = vehicle.tire_stiffness_N_m
        kts = vehicle.series_stiffness_N_m
        ks = vehicle.suspension_stiffness_N_m
        Fp = vehicle.friction_limit_N
        dP = C * np.cos(th) * Pst
        z = np.zeros(n)
        zd = np.zeros(n)
        ds = np.zeros(n)
        for i in range(n):
            F0 = dP[i] if np.isinf(mu0[i]) else mu0[i] * Pst[i]
            if Fp[i] == 0.0:
                F0 = 0.0
            if abs(F0) > Fp[i] * (1 + 1e-12):
                raise InputError(
                    f"initial_friction_ratio[{i}]",
                    float(mu0[i]),
                    f"such that |F_i(0)| <= F' = mu P_st (|mu_i| <= {vehicle.interleaf_friction[i]})",
                )
            ds[i] = (dP[i] - F0) / ks[i]
            z[i] = dP[i] / kt[i] + ds[i]
            k_active = kts[i] if Fp[i] == 0.0 else kt[i]
            omega = math.sqrt(k_active * 9.80665 / Pst[i])
            zd[i] = -C[i] * math.sin(th[i]) * omega * Pst[i] / k_active
        return z, zd, ds, Pst + dP


SMOOTH = InitialConditions()
