"""The continuous-bridge engine: a lumped-mass continuous beam crossed by a one-, two- or
three-axle vehicle (report section 2.3).

A crossing runs in three parts, each a public function:

* :func:`check_crossing` validates the combination of inputs and decides the time steps
  (the stability bound dt <= 0.389 T_min, eq. 2-82) once;
* :func:`prepare_crossing` builds what the step kernels see, grouped by concept (the
  bridge, the axles' coupling to it at every step, the axles, the state at t = 0): the
  coefficients of the beam, the load coefficients of every axle at every step and the road
  profile under every axle;
* :func:`simulate_continuous` integrates it (the Numba kernels of
  :mod:`bridgevib.continuous._kernels.step`) and evaluates moments, reactions and
  deflections by statics from the nodal deflections and the interacting forces (report:
  "by statics").
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._kernels import STEP_KERNEL_REPEATS
from .._memo import Memo, arrays_nbytes
from ..errors import ConvergenceError, InputError
from ..results import OutputRequest, Result
from ..stepping import TimeSteps, decide_steps
from ..surface import HalfSineProfile, LevelSurface, SurfaceProfile, approach_of
from ..units import G
from ._kernels import moment_distribution as _md
from ._kernels import step as _cs
from .beam import ContinuousBeam
from .initial import SMOOTH, InitialConditions
from .model import COMPLETE, ModelOptions
from .solver import SolverSettings
from .traffic import MovingForces, Traffic, as_traffic
from .vehicle import Vehicle

__all__ = [
    "QUANTITIES",
    "simulate_continuous",
    "prepare_crossing",
    "check_crossing",
    "check_approach",
    "approach_crossing",
    "Crossing",
    "OutputRequest",
    "MovingForces",
]


_HIGHEST_FREQUENCY = Memo()
_VEHICLE_ARRAYS = Memo()
# the axles' load coefficients of a crossing depend on the beam, the coordinates, the model
# and the axle positions alone (not on the speed, the damping, the vehicle's springs or the
# road): cases of a sweep that share them (the same positions, bit for bit) share one
# computation.  About 1 MB per 1000 steps and axle of a 13-node beam: a few are kept.
#: the most bytes of per-step arrays each memo below keeps in a process (a worker): the
#: newest entry is always kept, so that consecutive cases of one speed still share it
MEMO_MAX_BYTES = 256 * 2**20
# (value: beam, AxleCoefficients, wall): the beam's own arrays are not the memo's
_AXLE_COEFFICIENTS = Memo(max_kept=8, max_bytes=MEMO_MAX_BYTES, size_of=lambda v: arrays_nbytes(tuple(v[1])))
_LOCATION_INFO = Memo(max_kept=64)
#: the axle positions at the steps, once per what decides them (:func:`_step_positions`)
_STEP_POSITIONS = Memo(max_kept=8, max_bytes=MEMO_MAX_BYTES, size_of=lambda v: arrays_nbytes(v[0], v[1]) + len(v[2]))
# a crossing's time axis, axle positions, vehicle and bridge arrays and load coefficients
# (:func:`_crossing_arrays`): once per beam, vehicles, N, dt, basis and model (value: beam,
# kept for its id, then the arrays; their bytes are mostly the axle coefficients')
_CROSSING_ARRAYS = Memo(
    max_kept=8,
    max_bytes=MEMO_MAX_BYTES,
    size_of=lambda v: arrays_nbytes(v[1].time_s, v[1].front_x_m, v[1].axle_x_m, tuple(v[1].coefficients)),
)
# the static response (Yst, BM_st, Rs_st) depends on the axle coefficients and the static
# axle loads alone: once per axle-coefficient entry and P_st (value: Qall, kept for its id, then
# the memo's own arrays)
_STATIC_RESPONSE = Memo(max_kept=8, max_bytes=MEMO_MAX_BYTES, size_of=lambda v: arrays_nbytes(v[1:]))
# the modal step matrices GQ, W: once per axle-coefficient entry, dt, modes and B_v
_MODAL_STEP_MATRICES = Memo(max_kept=8, max_bytes=MEMO_MAX_BYTES, size_of=lambda v: arrays_nbytes(v[1], v[2]))
# the half-sine shape under the axles: once per axle positions, spans and wave count
_PROFILE_SHAPES = Memo(max_kept=16, max_bytes=MEMO_MAX_BYTES, size_of=lambda v: arrays_nbytes(v[0], v[1]))
# where the output sections are against the axles (each section's panel, and each axle's
# influence on it while inside that panel): once per axle-coefficient entry and sections
# (value: Qall, kept for its id, then the geometry)
_SECTION_GEOMETRY = Memo(
    max_kept=8,
    max_bytes=MEMO_MAX_BYTES,
    size_of=lambda v: arrays_nbytes(*(a for g in v[1] for ax in g[5] for a in ax)),
)
# the static response at the output sections: once per static-response entry and sections
# (value: Qall, kept for its id, then the static deflections and moments there)
_STATIC_SECTIONS = Memo(max_kept=8, max_bytes=MEMO_MAX_BYTES, size_of=lambda v: arrays_nbytes(v[1], v[2]))


def _axle_histories(S: int, n_axles: int) -> _cs.AxleHistories:
    """The per-axle histories a step kernel fills (S instants; every entry is written)."""
    return _cs.AxleHistories(
        Z=np.empty((S, n_axles)),
        ZD=np.empty((S, n_axles)),
        ZDD=np.empty((S, n_axles)),
        P=np.empty((S, n_axles)),
        DS=np.empty((S, n_axles)),
        iters=np.zeros(S, dtype=np.int64),
        U=np.empty((S, n_axles)),
    )


def _profile_under_axles(surface: SurfaceProfile, axle_x: np.ndarray, positions: bytes) -> np.ndarray:
    """The road profile under every axle at every instant, d_P (S, n_axles), m, positive up.

    For half-sine waves (the report's roughness) the shape sin(n pi (x - x_k) / L_k) is kept
    once per axle positions (``positions``: their bytes), spans and wave count, and each case
    scales it by its amplitude: the same product the profile's kernel forms, so the same
    numbers bit for bit (0 off the bridge, as there).  A speed x waves x amplitude sweep
    computes each shape once per speed and wave count."""
    if type(surface) is not HalfSineProfile or not surface.span_lengths_m:
        return np.ascontiguousarray(surface.elevation(axle_x))

    def shape():
        unit = HalfSineProfile(surface.waves_per_span, 1.0, surface.span_lengths_m).elevation(axle_x)
        end = float(np.sum(surface.span_lengths_m))
        off = (axle_x < 0.0) | (axle_x > end)
        return unit, off, axle_x.shape

    key = (positions, int(surface.waves_per_span), tuple(surface.span_lengths_m))
    unit, off, _ = _PROFILE_SHAPES.get(key, shape)
    out = surface.amplitude_m * unit
    out[off] = 0.0  # +0.0 whatever the amplitude's sign
    return out


def _axle_coefficients(
    beam: ContinuousBeam,
    axle_x: np.ndarray,
    modal: bool,
    nodal_feel: bool,
    positions: bytes | None = None,
    statics: bool = True,
):
    """(AxleCoefficients with Hpp divided by EI, the kernel's wall time, 0 when shared): once per
    beam (its instance: equal beams are shared, :func:`~bridgevib.continuous.beam.shared_beam`),
    basis, model and axle positions (``positions``: their bytes, when the caller has them).
    ``statics`` False: Q and G, which only the statics of every instant read, are not kept
    (shape (S, 0, na)) on a prismatic beam on rigid supports (the members' path keeps them
    always; :func:`prepare_crossing` asks with True for such a beam); an entry that has them
    serves too.
    The arrays are shared: nothing downstream writes them."""

    computed = []

    def compute():
        computed.append(True)
        if not beam.is_prismatic:  # the members' kernel, in true units (Hpp in m/N)
            t_k = _time.perf_counter()
            out = beam.member_axle_coefficients(axle_x, modal, nodal_feel)
            return beam, out, _time.perf_counter() - t_k
        co = beam.coefficients
        S, n_ax = axle_x.shape
        Nn = co.node_x_m.size - 1
        n = co.free.size
        kept = Nn + 1 if statics else 0
        out = _md.AxleCoefficients(  # the kernel writes every entry
            Q=np.empty((S, kept, n_ax)),
            G=np.empty((S, kept, n_ax)),
            QfB=np.empty((S, n, n_ax)),  # generalised forces (nodal or modal) per unit axle load
            HyB=np.empty((S, n_ax, n)),  # deflection under the axles per unit coordinate
            Hpp=np.empty((S, n_ax, n_ax)),
        )
        t_k = _time.perf_counter()
        _md.crossing_axle_coefficients(
            _md.Panels(co.panel_lengths_m, co.node_x_m),
            beam.panel_responses,
            beam.modal_basis if modal else beam.nodal_basis,
            axle_x,
            nodal_feel,
            out,
        )
        wall = _time.perf_counter() - t_k
        Hpp = out.Hpp
        Hpp /= beam.EI_N_m2  # in place, as before
        return beam, out, wall  # the beam is kept with its entry, so that its id stays its own

    key = (id(beam), modal, bool(nodal_feel), axle_x.shape, axle_x.tobytes() if positions is None else positions)
    entry = None if statics else _AXLE_COEFFICIENTS.peek((*key, True))
    _, out, wall = entry if entry is not None else _AXLE_COEFFICIENTS.get((*key, statics), compute)
    return out, (wall if computed else 0.0)


def _modal_step_matrices(dt: float, bridge: _cs.ModalBridge, coupling: _cs.Coupling, Bv: np.ndarray):
    """(GQ, W, the kernel's wall time, 0 when shared) of :func:`modal_step_matrices`: once per
    axle-coefficient entry (``coupling.Q`` and ``coupling.Hpp`` are its shared arrays), time
    step, modes, modal damping and vehicle mass matrix B_v.  A speed x roughness x friction
    sweep shares them across every case of one speed; the road profile and the springs do
    not enter them.  The arrays are shared: the step kernel only reads them."""
    computed = []

    def compute():
        computed.append(True)
        S, n, n_ax = coupling.Q.shape
        GQ = np.empty((S, n, n_ax))
        W = np.empty((S, n_ax, n_ax))
        t_k = _time.perf_counter()
        _cs.modal_step_matrices(dt, bridge, coupling, Bv, GQ, W)
        # the coefficient arrays are kept with the entry, so that their ids stay their own
        return (coupling.Q, coupling.H, coupling.Hpp), GQ, W, _time.perf_counter() - t_k

    key = (
        id(coupling.Q),
        id(coupling.H),
        id(coupling.Hpp),
        float(dt),
        Bv.shape,
        Bv.tobytes(),
        bridge.lam.tobytes(),
        bridge.cm.tobytes(),
    )
    _, GQ, W, wall = _MODAL_STEP_MATRICES.get(key, compute)
    return GQ, W, (wall if computed else 0.0)


def _location_info(beam: ContinuousBeam, sections: tuple) -> dict:
    """``beam.location_info(sections)``, once per beam and sections (a fresh outer dict)."""
    key = (id(beam), tuple(sections))
    return {lab: dict(v) for lab, v in _LOCATION_INFO.get(key, lambda: (beam, beam.location_info(sections)))[1].items()}


def _highest_frequency_hz(beam: ContinuousBeam, traffic: Traffic) -> float:
    """Once per beam and set of vehicles (speeds and names aside; moving forces add no mode)."""
    vehicles = tuple(v for v in traffic.vehicles if isinstance(v, Vehicle))
    key = (beam, tuple(v.key_without_speed() for v in vehicles))
    return _HIGHEST_FREQUENCY.get(key, lambda: _highest_frequency(beam, vehicles))


def _highest_frequency(beam: ContinuousBeam, vehicles: tuple) -> float:
    fb = beam.frequencies_hz[-1]
    if not vehicles:
        return float(fb)
    # the vehicles on their stiffest springs; and tire springs acting on the lightest node:
    # one axle of each vehicle at most can stand on one node at a time
    kt = sum(v.tire_stiffness_N_m.max() for v in vehicles)
    c = beam.coefficients
    fn = np.sqrt((np.diag(c.K) + kt) / c.masses_kg).max() / (2 * np.pi)
    # a vehicle whose frequencies are all below the bridge's cannot set the highest: its
    # eigenvalues are not needed (the same maximum)
    other = max(fb, fn)
    fv = max((v.frequencies_hz("tire")[-1] for v in vehicles if _tire_frequency_bound_hz(v) >= other), default=0.0)
    return float(max(fb, fv, fn))


def _tire_frequency_bound_hz(vehicle: Vehicle) -> float:
    """An upper bound of the vehicle's highest natural frequency on its tire springs, Hz:
    the eigenvalues w^2 of M^-1 K_t (M symmetric positive definite, K_t = diag(k_t)) are all
    positive, so the largest is at most their sum, the trace sum_i (M^-1)_ii k_t,i; with a
    margin of 1e-9 for the eigenvalues' rounding."""
    trace = np.dot(np.diag(np.linalg.inv(vehicle.mass_coefficients)), vehicle.tire_stiffness_N_m) * G / vehicle.weight_N
    return (1.0 + 1e-9) * np.sqrt(trace) / (2 * np.pi)


def _vehicle_arrays(vehicle: Vehicle, initial: InitialConditions):
    """P_st, k_t, k_s, F', B_v = (g/W) A^-1 and the state at t = 0, once per distinct
    vehicle (speed and name aside: they do not enter) and initial conditions."""

    def compute():
        Bv = np.linalg.inv(vehicle.mass_coefficients) * G / vehicle.weight_N
        return (
            vehicle.static_axle_loads_N,
            vehicle.tire_stiffness_N_m,
            vehicle.suspension_stiffness_N_m,
            vehicle.friction_limit_N,
            Bv,
            initial.vehicle_state(vehicle),
        )

    return _VEHICLE_ARRAYS.get((vehicle.key_without_speed(), initial), compute)


def check_crossing(
    beam: ContinuousBeam,
    vehicle: Vehicle | MovingForces | Traffic,
    solver: SolverSettings | None = None,
    model: ModelOptions | None = None,
) -> TimeSteps:
    """Validate a crossing's inputs together and decide its time steps, before any computing.

    The one place of the continuous engine's checks that involve several inputs: the model
    options against the bridge; vehicles in the same direction that would overlap
    (:meth:`~bridgevib.continuous.traffic.Traffic.check`); and the stability bound
    dt <= 0.389 T_min (eq. 2-83) over the crossing (from the first front axle entering until
    the last axle of the last vehicle has left), T_min the shortest natural period of the
    bridge, the vehicles on their stiffest springs, and a tire spring of each vehicle on the
    lightest node.

    Returns
    -------
    TimeSteps
        N (``solver.n_steps``, or with ``auto_steps`` the fewest the bound allows), dt, the
        crossing's duration, T_min and the steps the bound requires.

    Raises
    ------
    InputError, StabilityError
    """
    solver = SolverSettings() if solver is None else solver
    model = COMPLETE if model is None else model
    if not isinstance(beam, ContinuousBeam):
        raise InputError("beam", type(beam).__name__, "a ContinuousBeam")
    traffic = as_traffic(vehicle)
    model.check(len(beam.span_lengths_m))
    traffic.check(beam.length_m)
    T_total = traffic.duration_s(beam.length_m) if solver.duration_s is None else float(solver.duration_s)
    if not np.isfinite(T_total):  # a braking vehicle stops before its last axle leaves
        e = next(e for e in traffic.entries if not np.isfinite(e.travel_time_s(beam.length_m)))
        d = e.stopping_distance_m()
        raise InputError(
            "acceleration_m_s2",
            e.acceleration_m_s2,
            f"such that the vehicle leaves the bridge, or [solver] duration_s to simulate it standing: it stops "
            f"{d:.4g} m ({d / 0.3048:.4g} ft) past its entry end, before its last axle has left "
            f"(L_b + its length = {beam.length_m + e.length_m:.4g} m)",
        )
    T_min = 1.0 / _highest_frequency_hz(beam, traffic)
    if solver.duration_s is None:
        T_n, _ = traffic.steps_duration_s(beam.length_m, solver.n_steps_over)
    else:  # n_steps over the duration asked for
        T_n = T_total
    if T_n != T_total:  # several vehicles: one vehicle's time step (its N, bound), over the whole crossing
        dt = decide_steps(solver.n_steps, solver.auto_steps, T_n, T_min).dt_s
        # (1e-6 of a step: a crossing a whole number of steps long, its times typed to 9 decimals)
        n_total = max(int(np.ceil(T_total / dt - 1e-6)), solver.n_steps)
        return decide_steps(n_total, False, T_total, T_min, _values_per_step(beam, traffic))
    return decide_steps(solver.n_steps, solver.auto_steps, T_total, T_min, _values_per_step(beam, traffic))


def check_approach(surface: SurfaceProfile | None, vehicle, initial: InitialConditions = SMOOTH) -> float:
    """The approach length of ``surface`` (m, 0 without one), checked against the vehicles and
    the initial conditions, before any computing.

    An approach (:class:`~bridgevib.surface.WithApproach`) is modelled for one vehicle entering
    forward at x = 0 (a Vehicle, or a Traffic of one forward entry); eq. 4-2's initial
    oscillation (C_i) is its alternative, so C_i must be 0 with it (the initial friction ratio
    mu_i then applies at the approach's start).  Moving forces have no vehicle state: the
    approach changes nothing for them.

    Raises
    ------
    InputError
        Named ``approach_m``, its value and what is allowed.
    """
    a = approach_of(surface) if surface is not None else 0.0
    if a == 0:
        return 0.0
    traffic = as_traffic(vehicle, initial)
    if traffic.n_vehicles != 1 or traffic.entries[0].direction != "forward":
        raise InputError(
            "approach_m", a, "0 with several vehicles or a backward one (the approach is modelled for one vehicle)"
        )
    e = traffic.entries[0]
    if not traffic.rigid and any(c != 0 for c in e.initial.C):
        raise InputError(
            "approach_m",
            a,
            f"0 with [initial] C = {list(e.initial.C)} (eq. 4-2's initial oscillation is the alternative to an "
            "approach: give one or the other)",
        )
    return a


def approach_crossing(
    vehicle: Vehicle,
    surface: SurfaceProfile,
    initial: InitialConditions = SMOOTH,
    dt_s: float = 1e-3,
    solver: SolverSettings | None = None,
) -> dict:
    """The vehicle alone on the rigid approach (docs/continuous_model.md, "The approach").

    The front axle starts at x = -a (a the approach of ``surface``, a
    :class:`~bridgevib.surface.WithApproach`), every axle in static equilibrium on the road
    under it and moving with it (u_i = 0 and du_i/dt = 0: z_i = ds_i - d_P(x_i),
    dz_i/dt = -v d_P'(x_i), with ds_i, and the friction force, from ``initial``'s mu_i; C_i
    must be 0), and the vehicle rolls until its front axle is at x = 0.  The vehicle's
    equations with the bridge held (no bridge coordinate) are integrated by the crossing's
    scheme (the same kernel: ``solver.step_solution``'s) in the fewest equal steps no
    longer than ``dt_s`` that end at x = 0.

    Returns
    -------
    dict
        ``z``, ``zd``, ``ds``, ``P`` (na,) the state at the front axle's entry; ``n_steps``,
        ``dt_s``; ``time_s`` (S,) from the approach's start, ``axle_x_m`` (S, na), and the
        histories ``Z``, ``ZD``, ``P``, ``DS`` (S, na).
    """
    solver = SolverSettings() if solver is None else solver
    a = approach_of(surface)
    if not a > 0:
        raise InputError("approach_m", a, "> 0 for an approach crossing")
    if any(c != 0 for c in initial.C):
        raise InputError("C", list(initial.C), "0 with an approach")
    v = vehicle.speed_m_s
    T = a / v
    n = max(1, int(np.ceil(T / dt_s * (1.0 - 1e-12))))
    dt = T / n
    front = np.minimum(-a + v * dt * np.arange(n + 1), 0.0)
    front[0], front[-1] = -a, 0.0
    axle_x = front[:, None] - vehicle.axle_offsets_m[None, :]
    na = axle_x.shape[1]
    S = n + 1
    elev0, slope0 = surface.approach_road(axle_x[0])
    z0, _, ds0, P0 = initial.vehicle_state(vehicle)
    # u = z + d_P on the rigid approach
    zs = z0 - elev0
    start = _cs.Start(np.zeros(0), np.zeros(0), zs, -v * slope0, ds0, P0, zs + elev0)
    Bv = np.linalg.inv(vehicle.mass_coefficients) * G / vehicle.weight_N
    ct, cs = vehicle.tire_damping_N_s_m, vehicle.suspension_damping_N_s_m
    axles = _cs.Axles(
        Bv,
        vehicle.static_axle_loads_N,
        vehicle.tire_stiffness_N_m,
        vehicle.suspension_stiffness_N_m,
        vehicle.friction_limit_N,
        False,
        np.array(ct, dtype=float),
        np.array(cs, dtype=float),
        vehicle.damped,
    )
    dprof = np.ascontiguousarray(surface.elevation(axle_x))
    coupling = _cs.Coupling(np.zeros((S, 0, na)), np.zeros((S, na, 0)), np.zeros((S, na, na)), dprof)
    stepping = _cs.Stepping(float(dt), float(solver.tolerance), int(solver.max_iterations))
    out = _axle_histories(S, na)
    if not np.any(dprof) and not np.any(start.zd):
        # a level approach: the start is the static state, which the scheme keeps exactly; not
        # integrated, so that the round-off of the direct solution's small LU (not 0 when the
        # start's friction force is not) leaves the crossing bit for bit as without an approach
        status = 0
        _cs._initial_axle_state(start, axles, out)
        for arr in (out.Z, out.ZD, out.ZDD, out.P, out.DS, out.U):
            arr[1:] = arr[0]
    elif solver.step_solution == "iteration":
        bridge = _cs.NodalBridge(np.zeros(0), np.zeros(0), np.zeros((0, 0)))
        hist = _cs.BridgeHistories(np.zeros((S, 0)), np.zeros((S, 0)), np.zeros((S, 0)))
        status = _cs.integrate_crossing(stepping, bridge, coupling, axles, start, hist, out)
    else:
        bridge = _cs.ModalBridge(np.zeros(0), np.zeros(0))
        GQ = np.empty((S, 0, na))
        W = np.empty((S, na, na))
        _cs.modal_step_matrices(float(dt), bridge, coupling, Bv, GQ, W)
        hist = _cs.BridgeHistories(np.empty((S, 0)), np.empty((S, 0)), np.empty((S, 0)))
        steps_m = _cs.ModalSteps(GQ, coupling.H, W, dprof)
        status = _cs.integrate_crossing_modal(stepping, bridge, steps_m, axles, start, hist, out)
    if status != 0:
        raise ConvergenceError(f"approach_crossing: step {status} of {n} of the approach did not converge")
    return {
        "z": out.Z[-1].copy(),
        "zd": out.ZD[-1].copy(),
        "ds": out.DS[-1].copy(),
        "P": out.P[-1].copy(),
        "u": out.U[-1].copy(),
        "n_steps": int(n),
        "dt_s": float(dt),
        "time_s": dt * np.arange(S),
        "axle_x_m": axle_x,
        "Z": out.Z,
        "ZD": out.ZD,
        "P_N": out.P,
        "DS": out.DS,
    }


def _damped(traffic: Traffic) -> bool:
    """Whether some vehicle of the traffic has a damper that is not 0."""
    return any(isinstance(v, Vehicle) and v.damped for v in traffic.vehicles)


def _values_per_step(beam: ContinuousBeam, traffic) -> int:
    """The 8-byte values the arrays of a crossing hold per step, counted from
    :func:`prepare_crossing` and :func:`simulate_continuous` (one output section; a failed
    crossing's copies included), for the memory bound of :func:`~bridgevib.stepping.decide_steps`."""
    co = beam.coefficients
    nodes, n, sup, na = co.node_x_m.size, co.free.size, co.supports.size, traffic.n_axles
    prepare = 2 + 2 * na + 2 * nodes * na + 2 * n * na + na * na  # t, x, axle x, Q, G, QfB, HyB, Hpp, dprof
    # axle (and with dampers the dampers' force) and bridge histories, GQ, Wm, Y, A
    integrate = 6 * na + 1 + 3 * n + n * na + na * na + 2 * n + (2 * na if _damped(traffic) else 0)
    statics = n + 2 * nodes + 2 * sup + 2 * (n + sup) + na  # Yst, BM, Rs, moments at nodes+supports, P_st
    section = 2 * nodes + 4 + 2 * (2 * n + sup + 2) + 10 * na  # all-node deflections, sections, temporaries
    failed = 4 * n + 4 * sup + 2 * na + 4  # the NaN-padded copies of a crossing that did not converge
    return prepare + integrate + statics + section + failed


@dataclass(frozen=True)
class Crossing:
    """What the step kernels of one crossing see (:func:`prepare_crossing`), SI.

    Attributes
    ----------
    steps : TimeSteps
        The time axis.
    time_s, x_front_m : ndarray (S,)
        Time (from the first entry's time) and vehicle 1's front-axle position at every
        instant (S = N + 1).
    axle_x_m : ndarray (S, na)
        Every axle's position (vehicle 1's axles first, then vehicle 2's...).
    basis : {"modal", "nodal"}
        The bridge's coordinates: its mass-normalised modes (the direct solution) or its
        free nodes (the report's iteration; the plain-NumPy baseline of the benchmarks).
    stepping, bridge, coupling, axles, start
        The kernels' inputs (:mod:`bridgevib.continuous._kernels.step`): the step settings;
        the bridge (:class:`~bridgevib.continuous._kernels.step.NodalBridge` or
        :class:`~bridgevib.continuous._kernels.step.ModalBridge`); the axles' coupling to
        it at every step in ``basis`` coordinates; the axles; the state at t = 0.
    statics : StaticCoefficients
        The coefficients of the moments, reactions and static response at every instant.
    modes : ndarray (n, n) or None
        The mass-normalised mode shapes (columns) when ``basis`` is modal.
    kernels_s : float
        The time spent in the compiled kernels that built it, s.
    traffic : Traffic
        The vehicles (one for a single Vehicle or MovingForces).
    front_x_m : ndarray (S, n_vehicles)
        Every vehicle's front-axle position (column 0 is ``x_front_m``).
    approach : dict or None
        The vehicle's crossing of the approach (:func:`approach_crossing`), whose end state
        is ``start``'s vehicle state; None without an approach.
    """

    steps: TimeSteps
    time_s: np.ndarray
    x_front_m: np.ndarray
    axle_x_m: np.ndarray
    basis: str
    stepping: _cs.Stepping
    bridge: _cs.NodalBridge | _cs.ModalBridge
    coupling: _cs.Coupling
    axles: _cs.Axles
    start: _cs.Start
    statics: _cs.StaticCoefficients
    modes: np.ndarray | None
    kernels_s: float
    traffic: Traffic
    front_x_m: np.ndarray
    approach: dict | None = None


def prepare_crossing(
    beam: ContinuousBeam,
    vehicle: Vehicle | MovingForces | Traffic,
    surface: SurfaceProfile | None = None,
    initial: InitialConditions = SMOOTH,
    solver: SolverSettings | None = None,
    model: ModelOptions | None = None,
    steps: TimeSteps | None = None,
    basis: str | None = None,
    statics: bool = True,
) -> Crossing:
    """The arrays of one crossing, as the step kernels see them (no integration).

    Parameters
    ----------
    beam, vehicle, surface, initial, solver, model
        As in :func:`simulate_continuous`.
    steps : TimeSteps, optional
        The time steps decided by :func:`check_crossing` (a case carries them); decided here
        when omitted.
    basis : {"modal", "nodal"}, optional
        The bridge's coordinates; default modal for ``step_solution = "direct"`` and nodal
        for ``"iteration"``.  The nodal arrays are what the tests' slow reference solutions
        and the benchmarks' plain-NumPy loop integrate.
    statics : bool
        Whether the statics of every instant will be computed (``Crossing.statics``); False
        leaves out the load coefficients only they read (default True).

    Returns
    -------
    Crossing
    """
    solver = SolverSettings() if solver is None else solver
    model = COMPLETE if model is None else model
    traffic = as_traffic(vehicle, initial)
    if steps is None:
        steps = check_crossing(beam, traffic, solver, model)
    if basis is None:
        basis = "modal" if solver.step_solution == "direct" else "nodal"
    if basis not in ("modal", "nodal"):
        raise InputError("basis", basis, "'modal' or 'nodal'")
    surface = (surface or LevelSurface()).bind(beam.span_lengths_m)
    approach_m = check_approach(surface, traffic)
    rigid = traffic.rigid
    N, dt = steps.n_steps, steps.dt_s
    modal = basis == "modal"
    statics = statics or not beam.is_prismatic  # the members' path keeps Q and G always
    key = (id(beam), traffic, int(N), float(dt), modal, bool(model.axles_feel_nodal_deflections))
    computed = []

    def compute():
        computed.append(True)
        return beam, _crossing_arrays(beam, traffic, N, dt, modal, model.axles_feel_nodal_deflections, statics)

    entry = None if statics else _CROSSING_ARRAYS.peek((*key, True))  # one with the statics' serves
    ca = (entry if entry is not None else _CROSSING_ARRAYS.get((*key, statics), compute))[1]
    kernels_wall = ca.kernels_s if computed else 0.0
    z0, zd0, ds0, P0 = ca.z0, ca.zd0, ca.ds0, ca.P0
    approach = None
    if approach_m > 0 and not rigid:
        e = traffic.entries[0]
        approach = approach_crossing(e.vehicle, surface, e.initial, dt, solver)
        z0, zd0, ds0, P0 = approach["z"], approach["zd"], approach["ds"], approach["P"]
    out = ca.coefficients
    dprof = _profile_under_axles(surface, ca.axle_x_m, ca.positions)
    coupling = _cs.Coupling(out.QfB, out.HyB, out.Hpp, dprof)
    # the shortening of tire and suspension at t = 0, u = z + d_P - y_P (the bridge at rest)
    u0 = z0 + dprof[0] - out.Hpp[0] @ P0
    return Crossing(
        steps=steps,
        time_s=ca.time_s.copy(),  # the Result's own
        x_front_m=ca.front_x_m[:, 0],
        axle_x_m=ca.axle_x_m,
        basis=basis,
        stepping=_cs.Stepping(float(dt), float(solver.tolerance), int(solver.max_iterations)),
        bridge=ca.bridge,
        coupling=coupling,
        axles=ca.axles,
        start=_cs.Start(ca.q0, ca.q0, z0, zd0, ds0, P0, u0),
        statics=ca.statics,
        modes=ca.modes,
        kernels_s=kernels_wall,
        traffic=traffic,
        front_x_m=ca.front_x_m,
        approach=approach,
    )


class _CrossingArrays(NamedTuple):
    """The arrays of a crossing that depend on the beam, the vehicles (speeds, entries, springs,
    initial conditions), N, dt, the basis and the model alone, not on the road or the solver's
    tolerance (:func:`_crossing_arrays`)."""

    time_s: np.ndarray
    front_x_m: np.ndarray
    axle_x_m: np.ndarray
    positions: bytes
    axles: _cs.Axles
    z0: np.ndarray
    zd0: np.ndarray
    ds0: np.ndarray
    P0: np.ndarray
    q0: np.ndarray
    coefficients: _md.AxleCoefficients
    kernels_s: float
    bridge: _cs.ModalBridge | _cs.NodalBridge
    modes: np.ndarray | None
    statics: _cs.StaticCoefficients


def _step_positions(traffic: Traffic, N: int, dt: float, bridge_length_m: float):
    """(the front axles' positions (N + 1, n_vehicles), every axle's (N + 1, n_axles), the
    latter's bytes: the key of what the positions alone decide) at the steps, once per what
    decides them (:meth:`~bridgevib.continuous.traffic.Traffic.step_positions_key`: one
    vehicle's at any speed when the steps divide its crossing).  The arrays are shared: nothing
    downstream writes them."""

    def compute():
        fronts = traffic.step_front_positions_m(N, dt, bridge_length_m)
        axle_x = traffic.axle_positions_m(fronts)
        return fronts, axle_x, axle_x.tobytes()

    return _STEP_POSITIONS.get(traffic.step_positions_key(N, dt, bridge_length_m), compute)


def _crossing_arrays(
    beam, traffic: Traffic, N: int, dt: float, modal: bool, nodal_feel: bool, statics: bool = True
) -> _CrossingArrays:
    """The time axis, the axle positions, the vehicles' arrays at their axles and start state
    (before any approach), the load coefficients and the bridge's arrays of a crossing: once
    per beam, vehicles, N, dt, basis and model (:data:`_CROSSING_ARRAYS`), so that the cases of
    a sweep that differ in the road alone share them.  The arrays are shared: the kernels only
    read them, and the Result gets its own time axis.  ``statics`` False: the load
    coefficients without what only the statics read (:func:`_axle_coefficients`)."""
    # ------------------------------------------------------------- time axis
    # from the first entry; each vehicle's axles from its speed, direction and entry time
    rigid = traffic.rigid
    n_ax = traffic.n_axles
    elapsed = np.arange(N + 1) * dt
    t = traffic.first_entry_s + elapsed
    fronts, axle_x, positions = _step_positions(traffic, N, dt, beam.length_m)

    # ---------------------------------------------------- vehicle state at t=0
    if rigid:
        Pst = np.concatenate([np.array(v.forces_N, dtype=float) for v in traffic.vehicles])
        kt = np.ones(n_ax)
        ks = np.ones(n_ax)
        Fp = np.full(n_ax, np.inf)
        ct = np.zeros(n_ax)
        cs = np.zeros(n_ax)
        Bv = np.zeros((n_ax, n_ax))
        z0 = np.zeros(n_ax)
        zd0 = np.zeros(n_ax)
        ds0 = np.zeros(n_ax)
        P0 = Pst.copy()
    else:
        # the vehicles' equations stacked: each keeps its own mass matrix (a diagonal block
        # of B_v), springs, friction law and start state
        parts = [_vehicle_arrays(e.vehicle, e.initial) for e in traffic.entries]
        Pst, kt, ks, Fp = (np.concatenate([p[j] for p in parts]) for j in range(4))
        Bv = np.zeros((n_ax, n_ax))
        for sl, p in zip(traffic.axle_slices, parts, strict=True):
            Bv[sl, sl] = p[4]
        z0, zd0, ds0, P0 = (np.concatenate([p[5][j] for p in parts]) for j in range(4))
        ct = np.concatenate([np.array(e.vehicle.tire_damping_N_s_m, dtype=float) for e in traffic.entries])
        cs = np.concatenate([np.array(e.vehicle.suspension_damping_N_s_m, dtype=float) for e in traffic.entries])

    # ---------------------------------------------------- load coefficients
    co = beam.coefficients
    n = co.free.size
    out, kernels_wall = _axle_coefficients(beam, axle_x, modal, nodal_feel, positions, statics)
    if modal:
        # mass-normalised modes: Phi^T M Phi = I, Phi^T K Phi = diag(lam); the dashpots are
        # mass-proportional (c_r = 2 zeta omega_1 m_r), so Phi^T C Phi = 2 zeta omega_1 I
        # Qf and Hy are modal here: Qm = Phi^T Qf, Hm = Hy Phi
        f_hz, Phi = beam.modes
        bridge = _cs.ModalBridge(
            lam=(2.0 * np.pi * f_hz) ** 2, cm=np.full(n, 4.0 * np.pi * beam.damping_ratio * f_hz[0])
        )
    else:
        Phi = None
        bridge = _cs.NodalBridge(m=co.masses_kg, c=beam.dashpots_N_s_m, K=co.K)
    statics = _cs.StaticCoefficients(out.Q, out.G, co.free, co.supports, co.J, co.R, beam.stiffness_inverse)
    return _CrossingArrays(
        time_s=t,
        front_x_m=fronts,
        axle_x_m=axle_x,
        positions=positions,
        axles=_cs.Axles(Bv, Pst, kt, ks, Fp, bool(rigid), ct, cs, bool(np.any(ct) or np.any(cs))),
        z0=z0,
        zd0=zd0,
        ds0=ds0,
        P0=P0,
        q0=np.zeros(n),
        coefficients=out,
        kernels_s=kernels_wall,
        bridge=bridge,
        modes=Phi,
        statics=statics,
    )


#: The quantities the continuous engine reports (the names of its Result's histories), in
#: their order: what ``OutputRequest.quantities`` may ask for.
QUANTITIES = (
    "acceleration",
    "deflection",
    "static_deflection",
    "moment",
    "static_moment",
    "reaction",
    "static_reaction",
    "support_deflection",
    "static_support_deflection",
    "interacting_force",
    "static_interacting_force",
    "vehicle_displacement",
    "vehicle_acceleration",
    "tire_damper_force",
    "suspension_damper_force",
)
#: The quantities that need the statics of every instant (:func:`crossing_statics`); the
#: deflection at a section needs them too (the moments of its panel).
_BY_STATICS = frozenset(
    (
        "static_deflection",
        "moment",
        "static_moment",
        "reaction",
        "static_reaction",
        "support_deflection",
        "static_support_deflection",
    )
)


def simulate_continuous(
    beam: ContinuousBeam,
    vehicle: Vehicle | MovingForces | Traffic,
    surface: SurfaceProfile | None = None,
    initial: InitialConditions = SMOOTH,
    solver: SolverSettings | None = None,
    output: OutputRequest | None = None,
    model: ModelOptions | None = None,
    steps: TimeSteps | None = None,
    raise_on_failure: bool = True,
) -> Result:
    """Simulate one crossing of a continuous bridge.

    Parameters
    ----------
    beam : ContinuousBeam
        The bridge model (spans, panels, EI, mass, damping ratio c/c_r).
    vehicle : Vehicle, MovingForces or Traffic
        The load unit, entering at x = 0 at t = 0 and moving left to right at
        ``vehicle.speed_m_s``; or several (:class:`~bridgevib.continuous.traffic.Traffic`),
        each with its entry time, direction and initial conditions.  One Vehicle and a
        Traffic of that one vehicle give the same result, bit for bit.
    surface : SurfaceProfile, optional
        Road profile d_P (positive up); level if omitted.  A
        :class:`~bridgevib.surface.WithApproach` adds an approach (one vehicle, C_i = 0,
        :func:`check_approach`): the vehicle crosses it on rigid ground first
        (:func:`approach_crossing`) and enters in the state it reached; axles still before
        the bridge roll on the approach road; ``info`` holds ``approach_m``,
        ``approach_n_steps``, ``approach_dt_s`` and ``entry_state``.
    initial : InitialConditions
        Smooth or initially oscillating vehicle (eq. 4-2); with a Traffic, omitted (each
        entry carries its own).
    solver : SolverSettings
        N, tolerance, iterations, the step solution.
    output : OutputRequest
        Extra sections (x/L_b) for acceleration, deflection and moment.
    model : ModelOptions, optional
        The coupling of the axles to the bridge (default: complete).
    steps : TimeSteps, optional
        The time steps decided by :func:`check_crossing` (a case carries them, so that the
        checks run once); decided here when omitted, with the stability bound
        dt <= 0.389 T_min.
    raise_on_failure : bool
        Raise :class:`ConvergenceError` when a step does not converge (default); otherwise
        return a Result with ``success = False`` and the histories up to the failure.

    Returns
    -------
    Result
        Histories at the nodes ("node 1"...): acceleration, deflection, static_deflection,
        moment, static_moment; at the supports ("support 1"...): moment, static_moment,
        reaction, static_reaction; at each axle ("axle 1"..., or "vehicle 1 axle 1"... when
        several vehicles cross): interacting_force, static_interacting_force,
        vehicle_displacement, vehicle_acceleration (the sprung mass's z'' over the axle), and
        with dampers tire_damper_force and suspension_damper_force; at the requested sections: acceleration, deflection,
        static_deflection, moment, static_moment.  ``location_info`` says where each location
        is (:meth:`ContinuousBeam.location_info`).  ``time_s`` runs from the first entry's
        time; ``x_over_Lb`` is vehicle 1's front-axle position over L_b (its distance from the
        left end: it falls from 1 for a backward vehicle); with several vehicles
        ``front_axle_x_over_Lb`` (S, n_vehicles) holds every vehicle's, and ``info`` their
        number, entry times and directions.
    """
    solver = SolverSettings() if solver is None else solver
    output = OutputRequest() if output is None else output
    wanted = output.check_quantities(QUANTITIES)  # None: every quantity
    sections = output.sections_x_over_Lb
    with_statics = wanted is None or bool(wanted & _BY_STATICS) or ("deflection" in wanted and bool(sections))
    cr = prepare_crossing(beam, vehicle, surface, initial, solver, model, steps, statics=with_statics)
    N, dt = cr.steps.n_steps, cr.steps.dt_s
    t, x_front, axle_x = cr.time_s, cr.x_front_m, cr.axle_x_m
    traffic = cr.traffic
    Pst = cr.axles.Pst
    n_ax = traffic.n_axles
    co = beam.coefficients
    EI = beam.EI_N_m2
    Nn = co.node_x_m.size - 1
    S = N + 1
    free, sup = co.free, co.supports
    n = free.size
    kernels_wall = cr.kernels_s

    # ---------------------------------------------------------- integrate
    # outputs of the step kernels: every entry is written
    axle_out = _axle_histories(S, n_ax)
    if cr.basis == "nodal":
        hist_out = _cs.BridgeHistories(np.zeros((S, n)), np.zeros((S, n)), np.zeros((S, n)))
        t0 = _time.perf_counter()
        for _ in range(STEP_KERNEL_REPEATS):  # 1 but under the benchmark switch
            status = _cs.integrate_crossing(cr.stepping, cr.bridge, cr.coupling, cr.axles, cr.start, hist_out, axle_out)
        wall = _time.perf_counter() - t0
        Y, A = hist_out.q, hist_out.qdd
    else:
        hist_out = _cs.BridgeHistories(np.empty((S, n)), np.empty((S, n)), np.empty((S, n)))
        GQ, Wm, wall_m = _modal_step_matrices(dt, cr.bridge, cr.coupling, cr.axles.Bv)
        kernels_wall += wall_m
        steps_m = _cs.ModalSteps(GQ, cr.coupling.H, Wm, cr.coupling.dprof)
        t0 = _time.perf_counter()
        for _ in range(STEP_KERNEL_REPEATS):  # 1 but under the benchmark switch
            status = _cs.integrate_crossing_modal(
                cr.stepping, cr.bridge, steps_m, cr.axles, cr.start, hist_out, axle_out
            )
        wall = _time.perf_counter() - t0
        Phi = cr.modes
        # the nodal deflections only when something needs them (the statics, or deflection itself)
        t_k = _time.perf_counter()
        Y = None
        if with_statics or "deflection" in wanted:
            Y = np.empty((S, n))
            _cs.modal_to_nodal(hist_out.q, Phi, Y)
        A = np.empty((S, n))
        _cs.modal_to_nodal(hist_out.qdd, Phi, A)
        kernels_wall += _time.perf_counter() - t_k
    P, Z, iters = axle_out.P, axle_out.Z, axle_out.iters
    last = S if status == 0 else status
    message = "The crossing was integrated to the end."
    if status != 0:
        what = (
            "did not converge in {it} iterations to tolerance {tol:g}"
            if solver.step_solution == "iteration"
            else "did not converge: no stick/slip pattern of the axles was consistent in {it} trials "
            "(tolerance {tol:g})"
        )
        message = (
            f"Step {status} of {N} (t = {t[status]:.4g} s, x/L_b = "
            f"{x_front[status] / beam.length_m:.3f}) "
            + what.format(it=solver.max_iterations, tol=solver.tolerance)
            + "."
        )
        if raise_on_failure:
            raise ConvergenceError(message)

    # ------------------------------------------------------------ statics
    # the static axle loads at every instant: for their history, or the sections' static response
    need_pst = wanted is None or "static_interacting_force" in wanted or (with_statics and bool(sections))
    Pst_hist = None
    if need_pst:
        Pst_hist = np.empty((S, n_ax))
        for i in range(n_ax):  # a column at a time (a broadcast over rows of a few is slower)
            Pst_hist[:, i] = Pst[i]
    if with_statics:
        st = _cs.Statics(
            Yst=np.empty((S, n)),
            BM=np.empty((S, Nn + 1)),
            BM_st=np.empty((S, Nn + 1)),
            Rs=np.empty((S, sup.size)),
            Rs_st=np.empty((S, sup.size)),
        )
        computed = []

        def static_response():  # the whole kernel: the moments and reactions, and the static response
            computed.append(True)
            _cs.crossing_statics(cr.statics, Y, P, Pst, st, True)
            return cr.statics.Qall, st.Yst.copy(), st.BM_st.copy(), st.Rs_st.copy()

        t_k = _time.perf_counter()
        _, y_st, BM_st, Rs_st = _STATIC_RESPONSE.get((id(cr.statics.Qall), Pst.tobytes()), static_response)
        if not computed:  # the static response is known: the moments and reactions alone
            st = st._replace(Yst=y_st, BM_st=BM_st, Rs_st=Rs_st)
            _cs.crossing_statics(cr.statics, Y, P, Pst, st, False)
        kernels_wall += _time.perf_counter() - t_k
        # the moments in the order of the locations (free nodes, then supports), as the kernel
        # writes them; the Result's arrays are its own (the memo's stay unchanged; a new entry
        # holds copies)
        y_st, BM, BM_st, Rs, Rs_st = st.Yst, st.BM, st.BM_st, st.Rs, st.Rs_st
        if not computed:
            y_st, BM_st, Rs_st = y_st.copy(), BM_st.copy(), Rs_st.copy()
    node_lab, sup_lab = beam.node_labels, beam.support_labels
    if traffic.n_vehicles == 1:
        axle_lab = tuple(f"axle {i + 1}" for i in range(n_ax))
    else:
        axle_lab = tuple(
            f"vehicle {k + 1} axle {i + 1}" for k, e in enumerate(traffic.entries) for i in range(e.n_axles)
        )
    hist = {"acceleration": (node_lab, A)}
    if Y is not None:
        hist["deflection"] = (node_lab, Y)
    if with_statics:
        hist["static_deflection"] = (node_lab, y_st)
        hist["moment"] = (node_lab + sup_lab, BM)
        hist["static_moment"] = (node_lab + sup_lab, BM_st)
        hist["reaction"] = (sup_lab, Rs)
        hist["static_reaction"] = (sup_lab, Rs_st)
        if beam.support_stiffness_N_m:  # elastic supports: their deflections (spring force / k)
            hist["support_deflection"] = (sup_lab, beam.support_deflections_m(Rs))
            hist["static_support_deflection"] = (sup_lab, beam.support_deflections_m(Rs_st))
    hist["interacting_force"] = (axle_lab, P)
    if Pst_hist is not None:
        hist["static_interacting_force"] = (axle_lab, Pst_hist)
    if sections:
        xs = np.array(sections) * beam.length_m
        at_sections = {
            "acceleration": _section_acceleration(
                co, xs, A, beam.support_transform if beam.soft_supports.size else None
            )
        }
        if with_statics:  # deflection and moment by the statics of the panel (no deflection without them)
            yall = np.zeros((S, Nn + 1))
            yall[:, free] = Y
            qall = cr.statics.Qall  # the axle-coefficient entry: its id stands for the beam and positions
            key = (id(qall), sections)
            if not beam.is_prismatic:  # the supports' deflections (springs), the panels' EI
                yall[:, sup] = beam.support_deflections_m(Rs)
                _, geom = _SECTION_GEOMETRY.get(key, lambda: (qall, _member_section_geometry(beam, xs, axle_x)))
            else:
                _, geom = _SECTION_GEOMETRY.get(key, lambda: (qall, _section_geometry(co, EI, xs, axle_x)))
            col = np.argsort(co.free_then_supports)  # each node's column among the moments'
            dsec, msec = _sections_at(geom, yall, BM, col, P)

            def static_sections():
                yall_st = np.zeros((S, Nn + 1))
                yall_st[:, free] = y_st
                if not beam.is_prismatic:
                    yall_st[:, sup] = beam.support_deflections_m(Rs_st)
                return (qall, *_sections_at(geom, yall_st, BM_st, col, Pst_hist))

            _, dsec_st, msec_st = _STATIC_SECTIONS.get((*key, Pst.tobytes()), static_sections)
            at_sections.update(deflection=dsec, static_deflection=dsec_st, moment=msec, static_moment=msec_st)
        lab = tuple(f"section x/L_b={s:g}" for s in sections)
        for q, lab_v in at_sections.items():
            labels, vals = hist[q]
            hist[q] = (labels + lab, np.hstack([vals, lab_v]))
    hist["vehicle_displacement"] = (axle_lab, Z)
    # the sprung masses' vertical acceleration at the axles (the vehicle coordinates' z'')
    hist["vehicle_acceleration"] = (axle_lab, axle_out.ZDD)
    if cr.axles.damped:  # each dashpot's force: c times its elongation's change over the step / dt
        e = axle_out.U - axle_out.DS
        f_t = np.zeros((S, n_ax))
        f_s = np.zeros((S, n_ax))
        f_t[1:] = cr.axles.ct / dt * np.diff(e, axis=0)
        f_s[1:] = cr.axles.cs / dt * np.diff(axle_out.DS, axis=0)
        hist["tire_damper_force"] = (axle_lab, f_t)
        hist["suspension_damper_force"] = (axle_lab, f_s)
    if wanted is not None:  # the quantities asked for, in the engine's order
        hist = {q: v for q, v in hist.items() if q in wanted}
    if status != 0:  # nothing after the failure (the histories were not written there)
        hist = {q: (lab, v.copy()) for q, (lab, v) in hist.items()}
        for q in hist:
            hist[q][1][last:] = np.nan

    freqs = beam.frequencies_hz
    info = {
        "n_steps": int(N),
        "dt_s": float(dt),
        "crossing_time_s": float(cr.steps.duration_s),
        "bridge_length_m": beam.length_m,
        "frequencies_hz": freqs[: min(6, freqs.size)].tolist(),
        "fundamental_frequency_hz": float(freqs[0]),
        "shortest_period_s": float(cr.steps.shortest_period_s),
        "steps_required": int(cr.steps.steps_required),
        "iterations_max": int(iters.max()),
        # the mean of the integers as numpy's mean gives it (their sum is exact in float64)
        "iterations_mean": float(iters[1:last].sum()) / (last - 1) if last > 1 else 0.0,
        "kernel_wall_time_s": wall,  # the step loop
        "kernels_wall_time_s": kernels_wall + wall,  # every compiled kernel of the call
        "n_coordinates": int(n),
        "n_axles": int(n_ax),
        "static_axle_loads_N": [float(p) for p in Pst],
        "axles_feel_nodal_deflections": bool(model is None or model.axles_feel_nodal_deflections),
    }
    fronts = None
    if traffic.n_vehicles > 1:
        fronts = cr.front_x_m / beam.length_m
        info["n_vehicles"] = traffic.n_vehicles
        info["vehicle_n_axles"] = [e.n_axles for e in traffic.entries]
        info["vehicle_entry_times_s"] = [e.entry_time_s for e in traffic.entries]
        info["vehicle_directions"] = [e.direction for e in traffic.entries]
        info["vehicle_speeds_m_s"] = [e.speed_m_s for e in traffic.entries]
        info["n_steps_over"] = solver.n_steps_over
        T_n, k = traffic.steps_duration_s(beam.length_m, solver.n_steps_over)
        info["time_step_of"] = (
            "[solver] duration_s (n_steps over it)"
            if solver.duration_s is not None
            else f"vehicle {k + 1} alone (n_steps over its crossing of {T_n:.4g} s, the shortest of the vehicles')"
            if k >= 0
            else "the whole crossing (n_steps over it)"
        ) + f": dt = {dt:.4g} s, {N} steps over the crossing of {cr.steps.duration_s:.4g} s"
    if STEP_KERNEL_REPEATS != 1:
        info["step_kernel_repeats"] = STEP_KERNEL_REPEATS
    if cr.approach is not None:
        ap = cr.approach
        info["approach_m"] = float(-ap["axle_x_m"][0, 0])
        info["approach_n_steps"] = ap["n_steps"]
        info["approach_dt_s"] = ap["dt_s"]
        info["entry_state"] = {
            "z_m": ap["z"].tolist(),
            "z_rate_m_s": ap["zd"].tolist(),
            "suspension_deformation_m": ap["ds"].tolist(),
            "interacting_force_N": ap["P"].tolist(),
        }
    where = _location_info(beam, sections)
    if traffic.n_vehicles == 1:
        where.update({lab: {"location_label": f"{lab} of the vehicle (moves with it)"} for lab in axle_lab})
    else:
        where.update({lab: {"location_label": f"{lab} (moves with vehicle {lab.split()[1]})"} for lab in axle_lab})
    return Result(
        "continuous",
        t,
        x_front / beam.length_m,
        hist,
        info,
        int(status != 0),
        message,
        front_axle_x_over_Lb=fronts,
        location_info=where,
    )


def _section_acceleration(co, xs, A, transform=None):
    """Acceleration at fixed sections: linear between the two panel points that bound each
    section (exact at a panel point; docs/continuous_model.md, "Output sections").  On elastic
    supports (``transform``: :attr:`~bridgevib.continuous.beam.ContinuousBeam.support_transform`)
    a support's acceleration is the part that follows the free nodes' (T A)."""
    node_x = co.node_x_m
    N = node_x.size - 1
    aall = np.zeros((A.shape[0], N + 1))  # the supports do not move
    if transform is not None:
        aall[:] = A @ transform.T
    aall[:, co.free] = A
    out = np.empty((A.shape[0], xs.size))
    for k, x in enumerate(xs):
        p = int(np.clip(np.searchsorted(node_x, x, side="left"), 1, N))
        s = (x - node_x[p - 1]) / (node_x[p] - node_x[p - 1])
        out[:, k] = (1 - s) * aall[:, p - 1] + s * aall[:, p]
    return out


def _section_panel(node_x, x):
    """The panel p (1..N) that holds the section at x (m), its length h, the section's place
    s = a / h in it and its distance a from the panel's left node."""
    p = int(np.clip(np.searchsorted(node_x, x, side="left"), 1, node_x.size - 1))
    h = node_x[p] - node_x[p - 1]
    a = x - node_x[p - 1]
    return p, h, (x - node_x[p - 1]) / h, a


def _section_geometry(co, EI, xs, axle_x):
    """What the deflection and moment at fixed sections need of the beam and the axle
    positions alone (:func:`_sections_at`), per section: the panel p that holds it (of length
    h), the section's place s in it, h^2 / (6 EI), the end-moment weights 2s - 3s^2 + s^3 and
    s - s^3, and per axle (inside the panel at each instant, the simple-beam deflection at the
    section per unit load there, and the moment)."""
    node_x = co.node_x_m
    out = []
    for x in xs:
        p, h, s, a = _section_panel(node_x, x)
        axles = []
        for i in range(axle_x.shape[1]):
            xi = axle_x[:, i]
            inside = (xi > node_x[p - 1]) & (xi < node_x[p])
            c = xi - node_x[p - 1]
            # simple-beam deflection at a due to a unit load at c, and bending moment
            lo = np.minimum(a, c)
            hi = np.maximum(a, c)
            dfl = lo * (h - hi) * (h * h - (h - hi) ** 2 - lo**2) / (6 * h * EI)
            mm = lo * (h - hi) / h
            axles.append((inside, dfl, mm))
        out.append((p, s, h * h / (6 * EI), 2 * s - 3 * s * s + s**3, s - s**3, tuple(axles)))
    return tuple(out)


def _member_section_geometry(beam: ContinuousBeam, xs, axle_x):
    """:func:`_section_geometry` for a beam of piecewise EI: the end-moment weights are the
    integrals int m_a (1 - x/h) / EI and int m_a (x/h) / EI of the section's panel (with the
    factor 1 in place of h^2 / 6 EI), the simple-beam deflection per unit load at each axle
    int m_a m_c / EI, all exact (:func:`~bridgevib.continuous._kernels.moment_distribution.panel_integral`)."""
    co = beam.coefficients
    mb = beam.members
    node_x = co.node_x_m
    out = []
    for x in xs:
        p, h, s, a = _section_panel(node_x, x)
        wa = _md.panel_integral(mb.ptr, mb.x0, mb.x1, mb.inv, p, h, a, a, 2, 0)
        wb = _md.panel_integral(mb.ptr, mb.x0, mb.x1, mb.inv, p, h, a, a, 2, 1)
        axles = []
        for i in range(axle_x.shape[1]):
            xi = axle_x[:, i]
            inside = (xi > node_x[p - 1]) & (xi < node_x[p])
            c = np.ascontiguousarray(xi - node_x[p - 1])
            dfl = np.empty(c.size)
            _md.panel_influences(mb.ptr, mb.x0, mb.x1, mb.inv, p, h, a, c, inside, dfl)
            lo = np.minimum(a, c)
            hi = np.maximum(a, c)
            axles.append((inside, dfl, lo * (h - hi) / h))
        out.append((p, s, 1.0, wa, wb, tuple(axles)))
    return tuple(out)


def _sections_at(geometry, yall, BM, col, P):
    """Deflection and moment at fixed sections by statics of the panel that holds them
    (``geometry`` from :func:`_section_geometry`): the chord between the panel's end nodes,
    the bending by the nodal moments, and the loads of the axles inside the panel.  ``yall``
    (S, N+1) the deflections of every node; ``BM`` the nodal moments, node r's in column
    ``col[r]``."""
    S = yall.shape[0]
    defl = np.zeros((S, len(geometry)))
    mom = np.zeros((S, len(geometry)))
    for k, (p, s, c6, wa, wb, axles) in enumerate(geometry):
        m0, m1 = BM[:, col[p - 1]], BM[:, col[p]]
        defl[:, k] = (1 - s) * yall[:, p - 1] + s * yall[:, p] + c6 * (m0 * wa + m1 * wb)
        mom[:, k] = (1 - s) * m0 + s * m1
        for i, (inside, dfl, mm) in enumerate(axles):
            defl[:, k] += np.where(inside, dfl * P[:, i], 0.0)
            mom[:, k] += np.where(inside, mm * P[:, i], 0.0)
    return defl, mom
