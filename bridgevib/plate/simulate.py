"""The simple-span engine: a multi-girder bridge crossed by a single axle (report section 2.2).

The deck is a slab simply supported at x = 0 and x = L and free along its two
long edges, on p + 1 girders uniformly spaced across the width b (beam 1 on the
left edge, eta = 0; beam p + 1 on the right edge, eta = 1).  Interior girders
are alike; the two exterior girders lie on the slab edges and may differ.  The
vehicle is one axle with one or two wheels: a sprung mass (bounce z, roll u) on
linear tire springs (optionally with viscous tire dampers) and two equal unsprung
masses that follow the deck; the axle crosses at constant speed, or at a constant
acceleration (:func:`axle_motion`).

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

import math
import time

import numpy as np

from .._kernels import STEP_KERNEL_REPEATS
from .._memo import Memo, fields_except
from ..errors import ConvergenceError, InputError
from ..results import OutputRequest, Result
from ..stepping import TimeSteps, decide_steps
from ..surface import LevelSurface, SurfaceProfile, approach_of
from ..units import G
from ._kernels.step import Histories, Path, Stepping, System, integrate_plate, integrate_plate_direct
from .bridge import PlateBridge
from .dimensionless import PlateParameters
from .matrices import influence_coefficients, mass_matrix, natural_frequencies_Hz, stiffness_matrix, y_functions
from .solver import PlateSolver
from .vehicle import PlateVehicle

__all__ = ["simulate_plate", "check_crossing", "coupled_system", "highest_frequency_rad_s", "approach_crossing"]


# --------------------------------------------------------------------------- simulation
def coupled_system(bridge: PlateBridge, vehicle: PlateVehicle, n1: int) -> System:
    """The coupled system the step kernels integrate (:class:`~bridgevib.plate._kernels.step.System`):
    the bridge's generalised mass and stiffness in ``n1`` functions Y_s, the wheels (Y_s at
    their paths, tire springs, unsprung masses, static loads, roll arms) and the sprung mass."""
    nw = vehicle.n_wheels
    W = vehicle.axle_load_N
    Mv = vehicle.sprung_mass_kg
    mw = np.full(nw, vehicle.unsprung_ratio * W / G / nw)
    kw = np.full(nw, vehicle.tire_stiffness_N_m)
    Pst = np.full(nw, W / nw)
    if nw == 2:
        arm = np.array([-1.0, 1.0])  # (-1)^j: u = roll rotation x b1
        Mr = vehicle.roll_inertia_ratio * Mv  # J / b1^2
    else:
        arm = np.zeros(1)
        Mr = 1.0  # no roll coordinate (u'' = 0)
    return System(
        mass_matrix(bridge, n1),
        stiffness_matrix(bridge, 1, n1),
        y_functions(n1, vehicle.wheel_eta),
        kw,
        mw,
        Pst,
        arm,
        float(Mv),
        float(Mr),
        np.full(nw, vehicle.tire_damping_N_s_m),
    )


def highest_frequency_rad_s(bridge: PlateBridge, vehicle: PlateVehicle, n1: int) -> float:
    """Highest circular frequency (rad/s) of the coupled system over the crossing.

    Evaluated for the wheels at xi = 0, 1/2 and at 0.05 steps in between (S = sin pi xi),
    with the unsprung masses and tire springs attached; used for the time-step bound.
    The speed and the acceleration do not enter: computed once per bridge, vehicle and n1 in a
    process.
    """
    key = (bridge, fields_except(vehicle, "speed_m_s", "name", "acceleration_m_s2"), int(n1))
    return _HIGHEST_FREQUENCY.get(key, lambda: _highest_frequency_uncached(bridge, vehicle, int(n1)))


_HIGHEST_FREQUENCY = Memo()


def _highest_frequency_uncached(bridge: PlateBridge, vehicle: PlateVehicle, n1: int) -> float:
    s = coupled_system(bridge, vehicle, n1)
    nb = s.Mb.shape[0]
    best = 0.0
    for S in np.sin(np.pi * np.linspace(0.0, 0.5, 11)):
        M = np.zeros((nb + 2, nb + 2))
        K = np.zeros_like(M)
        M[:nb, :nb] = s.Mb + S * S * (s.Yw.T * s.mw) @ s.Yw
        M[nb, nb] = s.Mv
        M[nb + 1, nb + 1] = s.Mr
        K[:nb, :nb] = s.Kb + S * S * (s.Yw.T * s.kw) @ s.Yw
        c = np.stack([np.ones_like(s.arm), s.arm])  # (2, nw)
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
            raise InputError("surface", surface, f"a surface profile or one per wheel ({vehicle.n_wheels})")
        surfs = tuple(s.bind([L]) for s in surfs)
    a = {approach_of(sf) for sf in surfs}
    if len(a) > 1:
        raise InputError("surface", surface, "profiles with the same approach_m under every wheel")
    return surfs


def approach_crossing(vehicle: PlateVehicle, surfs, dt_s: float, solver: PlateSolver | None = None) -> dict:
    """The vehicle alone on the rigid approach (docs/plate_derivation.md, "The approach").

    The axle starts at x = -a (a the approach length of the profiles ``surfs``, one per wheel,
    :class:`~bridgevib.surface.WithApproach`) in static equilibrium on the road and moving with
    it (every tire spring at its static load and not deforming: z + (-1)^j u = w1_j and the
    same for the rates, w1 = -elevation), and rolls to x = 0 at its speed.  The vehicle
    equations with the bridge held (no bridge coordinate) are integrated by the crossing's
    scheme (the same kernel and step solution) in the fewest equal steps no longer than
    ``dt_s`` that end at x = 0.

    Returns
    -------
    dict
        ``q``, ``qd`` (2,): [z, u] and their rates at the entry (m, m/s; z down); ``n_steps``,
        ``dt_s``; ``time_s`` (n_steps + 1,) from the approach's start; ``z_m``, ``u_m`` their
        histories; ``x_m`` the axle's position.
    """
    solver = PlateSolver() if solver is None else solver
    a = approach_of(surfs[0])
    if not a > 0:
        raise InputError("approach_m", a, "> 0 for an approach crossing")
    v = vehicle.speed_m_s
    T = a / v
    n = max(1, math.ceil(T / dt_s * (1.0 - 1e-12)))
    dt = T / n
    x = -a + v * dt * np.arange(n + 1)
    x[-1] = 0.0
    x = np.minimum(x, 0.0)
    s = coupled_system_alone(vehicle)
    nw = vehicle.n_wheels
    w1 = np.empty((n + 1, nw))
    w1d0 = np.empty(nw)
    for j, sf in enumerate(surfs):
        w1[:, j] = -sf.elevation(x)  # the approach road before x = 0, the bridge's profile at x = 0
        w1d0[j] = -v * sf.approach_road(np.array([-a]))[1][0]
    # the start: every spring at its static load and not deforming
    q0 = np.zeros(2)
    qd0 = np.zeros(2)
    if nw == 2:
        q0[:] = 0.5 * (w1[0, 0] + w1[0, 1]), 0.5 * (w1[0, 1] - w1[0, 0])
        qd0[:] = 0.5 * (w1d0[0] + w1d0[1]), 0.5 * (w1d0[1] - w1d0[0])
    else:
        q0[0], qd0[0] = w1[0, 0], w1d0[0]
    out = Histories(
        q=np.zeros((n + 1, 2)),
        qd=np.zeros((n + 1, 2)),
        qdd=np.zeros((n + 1, 2)),
        P=np.zeros((n + 1, nw)),
        iters=np.zeros(n + 1, dtype=np.int64),
    )
    out.q[0], out.qd[0] = q0, qd0
    stepping = Stepping(float(dt), float(solver.tolerance), float(solver.tolerance * G), int(solver.max_iterations))
    zero = np.zeros(n + 1)
    path = Path(zero, zero, zero, np.ascontiguousarray(w1), np.zeros((n + 1, nw)))
    kernel = integrate_plate_direct if solver.step_solution == "direct" else integrate_plate
    status = kernel(s, path, stepping, out)
    if status != 0:
        raise ConvergenceError(f"approach_crossing: step {status} of the approach did not converge")
    return {
        "q": out.q[-1].copy(),
        "qd": out.qd[-1].copy(),
        "n_steps": int(n),
        "dt_s": float(dt),
        "time_s": dt * np.arange(n + 1),
        "x_m": x,
        "z_m": out.q[:, 0].copy(),
        "u_m": out.q[:, 1].copy(),
    }


def coupled_system_alone(vehicle: PlateVehicle) -> System:
    """The vehicle's equations with the bridge held: :func:`coupled_system` without bridge
    coordinates (the step kernels then integrate the sprung mass on rigid ground)."""
    nw = vehicle.n_wheels
    W = vehicle.axle_load_N
    Mv = vehicle.sprung_mass_kg
    if nw == 2:
        arm = np.array([-1.0, 1.0])
        Mr = vehicle.roll_inertia_ratio * Mv
    else:
        arm = np.zeros(1)
        Mr = 1.0
    return System(
        np.zeros((0, 0)),
        np.zeros((0, 0)),
        np.zeros((nw, 0)),
        np.full(nw, vehicle.tire_stiffness_N_m),
        np.full(nw, vehicle.unsprung_ratio * W / G / nw),
        np.full(nw, W / nw),
        arm,
        float(Mv),
        float(Mr),
        np.full(nw, vehicle.tire_damping_N_s_m),
    )


def check_crossing(bridge: PlateBridge, vehicle: PlateVehicle, solver: PlateSolver | None = None) -> TimeSteps:
    """Validate a crossing's inputs together and decide its time steps, before any computing.

    The one place of the plate engine's checks that involve several inputs: a braking axle
    must leave the span (or ``solver.duration_s`` be given); the stability bound
    dt <= 0.389 T_min over the crossing (the axle from x = 0 to x = L, or ``duration_s``), T_min the
    shortest period of the coupled system in ``solver.n1`` functions
    (:func:`highest_frequency_rad_s`).

    Returns
    -------
    TimeSteps
        N (``solver.n_steps``, or with ``auto_steps`` the fewest the bound allows), dt, the
        crossing's duration, T_min and the steps the bound requires.

    Raises
    ------
    InputError, StabilityError
    """
    solver = PlateSolver() if solver is None else solver
    if not isinstance(solver, PlateSolver):
        raise InputError("solver", solver, "a PlateSolver")
    if not isinstance(bridge, PlateBridge):
        raise InputError("bridge", bridge, "a PlateBridge or PlateParameters")
    if not isinstance(vehicle, PlateVehicle):
        raise InputError("vehicle", vehicle, "a PlateVehicle")
    if solver.duration_s is not None:
        T = solver.duration_s
    else:
        T = vehicle.crossing_time_s(bridge.span_m)
        if not math.isfinite(T):
            d = vehicle.stopping_distance_m()
            raise InputError(
                "acceleration_m_s2",
                vehicle.acceleration_m_s2,
                f"such that the axle leaves the span, or [solver] duration_s to simulate it standing: it stops "
                f"{d:.4g} m ({d / 0.3048:.4g} ft) past its entry, on the span (L = {bridge.span_m:.4g} m)",
            )
    T_min = 2 * math.pi / highest_frequency_rad_s(bridge, vehicle, solver.n1)
    return decide_steps(solver.n_steps, solver.auto_steps, T, T_min, _values_per_step(bridge, vehicle, solver))


def _values_per_step(bridge: PlateBridge, vehicle: PlateVehicle, solver: PlateSolver) -> int:
    """The 8-byte values the arrays of a crossing hold per step, counted from
    :func:`simulate_plate` and its responses (temporaries included), for the memory bound of
    :func:`~bridgevib.stepping.decide_steps`."""
    ng, nw, nq = len(bridge.EI), vehicle.n_wheels, solver.n1 + 2
    path = 7 + 2 * nw + 2  # t, tau, S, Sd, Sdd, x, a temporary; surface under each wheel
    integrate = 3 * nq + nw + 1  # q, q', q'', P, iterations
    responses = 13 * ng + 4 * solver.m0 + 2 * ng * nw + 3 * solver.n2 + 6 * nw
    return path + integrate + responses


#: The quantities the plate engine reports (the names of its Result's histories), in their
#: order: what ``OutputRequest.quantities`` may ask for (``acceleration_dimensionless`` only
#: for a bridge given by the report's dimensionless parameters).
QUANTITIES = (
    "acceleration",
    "deflection",
    "static_deflection",
    "deflection_increment",
    "moment",
    "static_moment",
    "moment_increment",
    "interacting_force",
    "static_interacting_force",
    "force_increment",
    "force_increment_ratio",
    "vehicle_acceleration",
    "tire_damper_force",
    "acceleration_dimensionless",
)


def simulate_plate(
    bridge,
    vehicle: PlateVehicle | None = None,
    surface=None,
    solver: PlateSolver | None = None,
    *,
    initial_state=None,
    output: OutputRequest | None = None,
    steps: TimeSteps | None = None,
    raise_on_failure: bool = True,
) -> Result:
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
        Level when None.  A :class:`~bridgevib.surface.WithApproach` (the same approach
        under every wheel) adds an approach: the axle starts at x = -a in static equilibrium
        on the road and crosses it on rigid ground (:func:`approach_crossing`); its state
        there is the initial state on the bridge, and ``info`` holds ``approach_m``,
        ``approach_n_steps``, ``approach_dt_s`` and ``entry_state``.
    solver : PlateSolver, optional
    initial_state : tuple (q0, qd0), optional
        Initial generalised coordinates [a_-1..., z, u] (m) and rates (m/s); default
        the static equilibrium (all zero) of the report.  Not with an approach.
    output : OutputRequest, optional
        The sections (x/L) at which the girders are reported (default the midspan).
    steps : TimeSteps, optional
        The time steps decided by :func:`check_crossing` (a case carries them, so that the
        checks run once); decided here when omitted.
    raise_on_failure : bool
        Raise :class:`ConvergenceError` when a step fails (default); otherwise return a
        Result with ``success = False``, the message, and the histories up to the failure
        (NaN after it).

    Returns
    -------
    Result
        engine ``"plate"``; histories against x/L of acceleration, deflection,
        static_deflection, deflection_increment, moment, static_moment,
        moment_increment per girder at each section of ``output`` ("beam 1" ... for one
        section, "beam 1 at x/L_b=0.25" ... for several); interacting_force,
        static_interacting_force, force_increment, force_increment_ratio (the
        report's Delta_j) and vehicle_acceleration (the sprung mass's z'' + (-1)^j u'' at
        the wheel, down) per wheel, and with tire dampers their tire_damper_force.

    Raises
    ------
    InputError
        Bad inputs (before any computing).
    StabilityError
        Time step longer than 0.389 T_min of the highest mode retained.
    ConvergenceError
        A step whose iteration did not converge (with ``raise_on_failure``).
    """
    solver = PlateSolver() if solver is None else solver
    if not isinstance(solver, PlateSolver):
        raise InputError("solver", solver, "a PlateSolver")
    wanted = (output or OutputRequest()).check_quantities(QUANTITIES)  # None: every quantity
    w0 = None
    params = None
    if isinstance(bridge, PlateParameters):
        if vehicle is not None or surface is not None:
            raise InputError("vehicle", vehicle, "None when the bridge is given as PlateParameters")
        params = bridge
        bridge, vehicle, surface, w0 = params.to_dimensional()
    if not isinstance(bridge, PlateBridge):
        raise InputError("bridge", bridge, "a PlateBridge or PlateParameters")
    if params is None and wanted is not None and "acceleration_dimensionless" in wanted:
        raise InputError(
            "quantities",
            list(output.quantities),
            "quantities of a dimensional bridge (acceleration_dimensionless needs the bridge given "
            "by the report's dimensionless parameters)",
        )
    if not isinstance(vehicle, PlateVehicle):
        raise InputError("vehicle", vehicle, "a PlateVehicle")
    if steps is None:
        steps = check_crossing(bridge, vehicle, solver)
    L, v = bridge.span_m, vehicle.speed_m_s
    surfs = _surfaces(surface, vehicle, L)
    n1, N = solver.n1, steps.n_steps
    T = steps.duration_s
    s = coupled_system(bridge, vehicle, n1)
    nb = n1
    nq = nb + 2
    nw = vehicle.n_wheels
    dt = steps.dt_s
    t = np.arange(N + 1) * dt
    if vehicle.acceleration_m_s2 == 0.0 and solver.duration_s is None:  # the report's constant speed
        tau = np.clip(t / T, 0.0, 1.0)
        tau[-1] = 1.0
        S = np.sin(np.pi * tau)
        Sd = (np.pi * v / L) * np.cos(np.pi * tau)
        Sdd = -((np.pi * v / L) ** 2) * S
        x = tau * L
        w1 = np.empty((N + 1, nw))
        w1dd = np.empty((N + 1, nw))
        for j, sf in enumerate(surfs):
            w1[:, j] = -np.asarray(sf.elevation(x), dtype=float)
            w1dd[:, j] = -v * v * np.asarray(sf.curvature(x), dtype=float)
    else:
        tau, S, Sd, Sdd, w1, w1dd = _moving_path(vehicle, surfs, L, t, exact_end=solver.duration_s is None)
    if not (np.all(np.isfinite(w1)) and np.all(np.isfinite(w1dd))):
        raise InputError("surface", surface, "a profile with finite elevation and curvature on the bridge")
    out = Histories(
        q=np.zeros((N + 1, nq)),
        qd=np.zeros((N + 1, nq)),
        qdd=np.zeros((N + 1, nq)),
        P=np.zeros((N + 1, nw)),
        iters=np.zeros(N + 1, dtype=np.int64),
    )
    approach_m = approach_of(surfs[0])
    if initial_state is not None:
        if approach_m > 0:
            raise InputError(
                "initial_state", initial_state, "None with an approach (the approach gives the state at entry)"
            )
        q0, qd0 = (np.asarray(a, dtype=float) for a in initial_state)
        if q0.shape != (nq,) or qd0.shape != (nq,):
            raise InputError("initial_state", initial_state, f"two arrays of length {nq}")
        out.q[0], out.qd[0] = q0, qd0
    approach = None
    if approach_m > 0:
        approach = approach_crossing(vehicle, surfs, dt, solver)
        out.q[0, nb:], out.qd[0, nb:] = approach["q"], approach["qd"]
    # absolute floor of the step test: tolerance x the acceleration the axle load would give
    # to the whole bridge plus vehicle (a crawling vehicle has q'' ~ 0 within round-off)
    a_ref = vehicle.axle_load_N / (bridge.mass_per_length_kg_m * L + vehicle.axle_load_N / G)
    stepping = Stepping(float(dt), float(solver.tolerance), float(solver.tolerance * a_ref), int(solver.max_iterations))
    path = Path(S, Sd, Sdd, w1, w1dd)
    kernel = integrate_plate_direct if solver.step_solution == "direct" else integrate_plate
    t0 = time.perf_counter()
    for _ in range(STEP_KERNEL_REPEATS):  # 1 but under the benchmark switch
        status = kernel(s, path, stepping, out)
    kernel_wall = time.perf_counter() - t0
    qdd, P, iters = out.qdd, out.P, out.iters
    message = "The crossing was integrated to the end."
    if status != 0:
        if solver.step_solution == "direct":
            message = f"simulate_plate: the step matrix of step {status} (x/L = {tau[status]:.4f}) is singular"
        else:
            message = (
                f"simulate_plate: the iteration of step {status} (x/L = {tau[status]:.4f}) did not converge "
                f"to tolerance {solver.tolerance:g} in {solver.max_iterations} iterations; "
                f"increase n_steps or max_iterations"
            )
        if raise_on_failure:
            raise ConvergenceError(message)
    last = N + 1 if status == 0 else status
    sections = (output or OutputRequest()).sections_x_over_Lb or (0.5,)
    hist = _responses(bridge, vehicle, solver, sections, s, tau, qdd, P)
    _vehicle_responses(hist, vehicle, s, path, out, dt)
    if status != 0:
        for _, vals in hist.values():
            vals[last:] = np.nan
    info = {
        # the keys both engines give
        "n_steps": int(N),
        "dt_s": dt,
        "crossing_time_s": float(T),
        "shortest_period_s": float(steps.shortest_period_s),
        "steps_required": int(steps.steps_required),
        "step_solution": solver.step_solution,
        "iterations_max": int(iters[:last].max()),
        "iterations_mean": float(iters[1:last].mean()) if last > 1 else 0.0,
        "kernel_wall_time_s": kernel_wall,  # the step loop
        "kernels_wall_time_s": kernel_wall,  # every compiled kernel of the call
        "fundamental_frequency_hz": bridge.beam_frequency_Hz,  # f_b of eq. 2-44
        "frequencies_hz": natural_frequencies_Hz(bridge, n1).tolist(),  # the bridge alone, n1 functions
        "bridge_length_m": float(L),
        "n_coordinates": int(s.Mb.shape[0]),
        "n_axles": 1,
        # the plate engine's own
        "vehicle_frequency_hz": vehicle.frequency_Hz,
        "bridge_weight_N": bridge.weight_N,
        "n_wheels": int(nw),
        "static_wheel_loads_N": [float(p) for p in s.Pst],
        "sections_x_over_Lb": list(sections),
        "m0": solver.m0,
        "n0": solver.n0,
        "n1": solver.n1,
        "n2": solver.n2,
        "w0_m": vehicle.axle_load_N * L**3 / bridge.EI[bridge.reference_girder],
        "reference_girder": bridge.reference_girder + 1,
    }
    dp = PlateParameters.from_dimensional(bridge, vehicle)
    info.update(
        {
            "c": dp.c,
            "alpha": dp.alpha,
            "kappa": dp.kappa,
            "nu": dp.nu,
            "omega": dp.omega,
            "lambda_interior": dp.lam,
            "lambda_exterior": dp.lam_exterior,
            "gamma_interior": dp.gamma,
            "gamma_exterior": dp.gamma_exterior,
        }
    )
    if STEP_KERNEL_REPEATS != 1:
        info["step_kernel_repeats"] = STEP_KERNEL_REPEATS
    if approach is not None:
        info["approach_m"] = approach_m
        info["approach_n_steps"] = approach["n_steps"]
        info["approach_dt_s"] = approach["dt_s"]
        info["entry_state"] = {
            "z_m": float(approach["q"][0]),
            "u_m": float(approach["q"][1]),
            "z_rate_m_s": float(approach["qd"][0]),
            "u_rate_m_s": float(approach["qd"][1]),
        }
    if w0 is not None:
        a = hist["acceleration"]
        hist["acceleration_dimensionless"] = (a[0], a[1] / (w0 * (v / L) ** 2))
    if wanted is not None:  # the quantities asked for, in the engine's order
        hist = {q: v for q, v in hist.items() if q in wanted}
    wheels = dict(zip(vehicle.labels, vehicle.wheel_eta, strict=True))
    if len(sections) == 1:
        where = bridge.location_info(sections[0], wheels)
    else:  # the girders at each section, labelled as in _responses
        where = {}
        for xo in sections:
            for lab, info in bridge.location_info(xo).items():
                where[f"{lab} at x/L_b={xo:g}"] = info
        where.update(bridge.location_info(sections[0], wheels))
        for lab in bridge.labels:
            where.pop(lab, None)
    return Result(
        engine="plate",
        time_s=t,
        x_over_Lb=tau,
        histories=hist,
        info=info,
        status=int(status != 0),
        message=message,
        location_info=where,
    )


def _responses(bridge, vehicle, solver, sections, s: System, tau, qdd, P) -> dict:
    """Girder responses at the sections from the wheel forces and inertia forces (eqs. 2-51..2-57)."""
    parts = [_section_responses(bridge, vehicle, solver, xo, s, tau, qdd, P) for xo in sections]
    if len(parts) == 1:
        return parts[0]
    out = {}
    for q, (labels, _) in parts[0].items():
        if labels == bridge.labels:
            labs = tuple(f"{lab} at x/L_b={xo:g}" for xo in sections for lab in labels)
            out[q] = (labs, np.hstack([p[q][1] for p in parts]))
        else:  # per wheel: the same at every section
            out[q] = parts[0][q]
    return out


def axle_motion(vehicle: PlateVehicle, span_m: float, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The axle's position x (m from the entry), speed and acceleration at the times ``t`` (s
    from the entry): x = v t + a t^2 / 2; a braking axle stands from t = v / |a| on, and an axle
    that has left the span (a ``duration_s`` beyond its crossing) is held at x = L, still: the
    bridge then rings down free (S = 0) and the vehicle's outputs are those of the axle standing
    on the road at the exit."""
    v, a = vehicle.speed_m_s, vehicle.acceleration_m_s2
    t = np.asarray(t, dtype=float)
    ts = np.minimum(t, v / -a) if a < 0.0 else t
    x = v * ts + 0.5 * a * ts * ts
    xd = v + a * ts
    xdd = np.full(t.shape, a)
    if a < 0.0:
        xdd[t >= v / -a] = 0.0
        xd[t >= v / -a] = 0.0
    off = x > span_m * (1.0 + 1e-12)  # past the exit (at it, within round-off, still moving)
    xd[off], xdd[off] = 0.0, 0.0
    np.minimum(x, span_m, out=x)
    return x, xd, xdd


#: Half the interval of the central difference that gives a profile's slope (m), for the road's
#: second time derivative under an accelerating wheel: x'' r'(x) beside x'^2 r''(x).
SLOPE_STEP_M = 1e-5


def _moving_path(vehicle: PlateVehicle, surfs, L: float, t, exact_end: bool):
    """The path arrays of an axle that accelerates (or whose ``duration_s`` outlasts its
    crossing): tau = x/L, S = sin(pi tau), S' = (pi/L) x' cos(pi tau),
    S'' = (pi/L) x'' cos(pi tau) - (pi/L)^2 x'^2 S, and under each wheel w1 = -r(x) and
    w1'' = -(x'^2 r''(x) + x'' r'(x)), r' by a central difference over 2 SLOPE_STEP_M (inside the
    span).  ``exact_end``: the last instant is the axle's exit (tau = 1)."""
    x, xd, xdd = axle_motion(vehicle, L, t)
    if exact_end:
        x[-1] = L
    tau = x / L
    S = np.sin(np.pi * tau)
    c = np.cos(np.pi * tau)
    k = np.pi / L
    Sd = k * xd * c
    Sdd = k * xdd * c - k * k * xd * xd * S
    nw = vehicle.n_wheels
    w1 = np.empty((x.size, nw))
    w1dd = np.empty((x.size, nw))
    lo, hi = np.clip(x - SLOPE_STEP_M, 0.0, L), np.clip(x + SLOPE_STEP_M, 0.0, L)
    for j, sf in enumerate(surfs):
        w1[:, j] = -np.asarray(sf.elevation(x), dtype=float)
        slope = (np.asarray(sf.elevation(hi), dtype=float) - np.asarray(sf.elevation(lo), dtype=float)) / (hi - lo)
        w1dd[:, j] = -(xd * xd * np.asarray(sf.curvature(x), dtype=float) + xdd * slope)
    return tau, S, Sd, Sdd, w1, w1dd


def _vehicle_responses(hist: dict, vehicle: PlateVehicle, s: System, path: Path, out: Histories, dt: float) -> None:
    """The sprung mass's own response at each wheel, added to ``hist``: vehicle_acceleration
    z'' + arm_j u'' (m/s^2, down; the bounce and the roll times the wheel's arm), and with tire
    dampers tire_damper_force c (e_j(t) - e_j(t - dt)) / dt (N, pressing the deck positive, as
    the interacting force; 0 at t = 0), e_j = z + arm_j u - (S Y_j.a + w1_j) the tire spring's
    shortening (the kernels' dashpot law, docs/plate_derivation.md)."""
    nb = s.Mb.shape[0]
    wl = vehicle.labels
    q, qdd = out.q, out.qdd
    hist["vehicle_acceleration"] = (wl, qdd[:, nb : nb + 1] + s.arm[None, :] * qdd[:, nb + 1 : nb + 2])
    if np.any(s.cw != 0.0):
        y = path.S[:, None] * (q[:, :nb] @ s.Yw.T) + path.w1  # the deck under each wheel, down
        e = q[:, nb : nb + 1] + s.arm[None, :] * q[:, nb + 1 : nb + 2] - y
        f = np.zeros_like(e)
        f[1:] = s.cw[None, :] / dt * np.diff(e, axis=0)
        hist["tire_damper_force"] = (wl, f)


def _section_responses(bridge, vehicle, solver, xo, s: System, tau, qdd, P) -> dict:
    """Girder responses at one section x/L = ``xo``."""
    nb = s.Mb.shape[0]
    L = bridge.span_m
    Yg = y_functions(nb, bridge.girder_eta)
    acc = math.sin(math.pi * xo) * qdd[:, :nb] @ Yg.T  # (N+1, ng)
    # wheel-load influence: infl[t, i, j] deflection of girder i from unit load at wheel j
    m0, n0, n2 = solver.m0, solver.n0, solver.n2
    G_ = influence_coefficients(bridge, vehicle.wheel_eta, m0, n0)  # (m0, ng, nw)
    m = np.arange(1, m0 + 1)
    st = np.sin(np.outer(tau, m) * math.pi) * np.sin(m * math.pi * xo)  # (N+1, m0)
    infl_d = np.einsum("tm,mij->tij", st, G_)
    infl_m = np.einsum("tm,mij->tij", st * (m * math.pi / L) ** 2, G_) * bridge.EI[None, :, None]
    Pst = s.Pst
    defl_static = infl_d @ Pst
    mom_static = infl_m @ Pst
    # inertia loads -mass * w'' of the shapes Y_s (s < n1), solved statically in n2 functions
    K1 = stiffness_matrix(bridge, 1, n2)
    M2 = mass_matrix(bridge, n2, nb)
    alpha_in = -np.linalg.solve(K1, M2 @ qdd[:, :nb].T).T  # (N+1, n2)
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
