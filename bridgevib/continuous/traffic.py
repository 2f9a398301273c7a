"""What crosses a continuous bridge: load units, and several of them at once.

A crossing carries one load unit, a :class:`~bridgevib.continuous.vehicle.Vehicle` (the
report's tractor-trailer, Fig. 2.11) or :class:`MovingForces` (constant forces, the
verification load), or a :class:`Traffic`: several of them, each a :class:`VehicleEntry`
with its own entry time, direction of travel and initial conditions.  Speeds may differ.

Conventions (SI):

* ``x`` is measured from the left end of the bridge (x = 0) to the right (x = L_b).  A
  ``"forward"`` vehicle enters at x = 0 and moves right, its front axle at
  ``x = v (t - t_entry)``, its other axles behind it (to the left); a ``"backward"`` vehicle
  enters at x = L_b and moves left, its front axle at ``x = L_b - v (t - t_entry)``, its
  other axles to the right of it.  An axle with x <= 0 or x >= L_b is off the bridge: on the
  level, rigid approach.
* x/L_b of a vehicle is its front axle's x over L_b, for either direction: it rises from 0
  for a forward vehicle and falls from 1 for a backward one (below 0 once its front axle
  has left at the left end, above 1 before it has entered at the right end).
* ``entry_time_s`` is when the vehicle's front axle reaches its entry end.  The crossing runs
  from the first entry (its time axis starts there: ``Result.time_s[0]`` is the earliest
  entry time) until the last axle of the last vehicle has left.
* A vehicle's :class:`~bridgevib.continuous.initial.InitialConditions` are its state at the
  start of the crossing.  For a vehicle that enters first that is its state at entry, as
  with one vehicle (eq. 4-2); a vehicle that enters later rolls on the level, rigid approach
  until it enters, under its own springs and friction, so a smooth vehicle (static
  equilibrium) is still at rest when it enters and an oscillating one has moved on.
* Vehicles that travel in the same direction share a lane: they must never overlap (an axle
  of one between the first and the last axle of the other, ends included) during the
  crossing, on the bridge or on the approaches.  :meth:`Traffic.check` refuses it, naming the
  two vehicles and the first time at which they overlap.  Vehicles in opposite directions
  pass each other freely.

Vehicles are numbered from 1 in labels and messages ("vehicle 2 axle 1"); in a case file's
``[[vehicles]]`` array, and in grid paths such as ``"vehicles.1.entry_time_s"``, positions
count from 0, as in every list of a case file, so vehicle 2 is ``vehicles.1``.  Errors name
both: ``vehicle 2 (vehicles.1): The 'entry_time_s' parameter must be >= 0 ...``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from .. import kinematics
from .._memo import Memo
from ..errors import InputError, check_int, check_nonnegative, check_positive
from .initial import SMOOTH, InitialConditions
from .vehicle import Vehicle

__all__ = [
    "MovingForces",
    "VehicleEntry",
    "Traffic",
    "DIRECTIONS",
    "ENTRY_KEYS",
    "INITIAL_KEYS",
    "platoon",
    "as_traffic",
    "traffic_from_entries",
    "check_vehicle_tables",
    "vehicle_where",
]

#: The directions of travel: "forward" enters at x = 0 and moves right; "backward" enters at
#: x = L_b and moves left.
DIRECTIONS = ("forward", "backward")
#: The keys an entry of ``[[vehicles]]`` takes beside the ``[vehicle]`` keys.
ENTRY_KEYS = ("entry_time_s", "direction", "initial")
#: The keys of an entry's ``initial = {...}`` table (those of ``[initial]``).
INITIAL_KEYS = ("C", "theta_deg", "initial_friction_ratio")


@dataclass(frozen=True)
class MovingForces:
    """Constant forces crossing at constant speed (no vehicle dynamics): a verification
    load (Fryba's moving-force problem).

    Parameters
    ----------
    forces_N : tuple of float
        The forces, N, front to back.
    offsets_m : tuple of float
        Each force's distance behind the front force, m (0 for the first).
    speed_m_s : float
        Constant speed v, m/s.
    """

    forces_N: tuple
    offsets_m: tuple
    speed_m_s: float

    def __post_init__(self):
        if len(self.forces_N) < 1 or len(self.forces_N) != len(self.offsets_m):
            raise InputError("offsets_m", self.offsets_m, f"a list of {len(self.forces_N)} offsets (one per force)")
        for o in self.offsets_m:
            check_nonnegative("offsets_m", o)
        check_positive("speed_m_s", self.speed_m_s)

    @property
    def n_axles(self):
        return len(self.forces_N)

    @property
    def axle_offsets_m(self):
        return np.array(self.offsets_m, dtype=float)

    @property
    def length_m(self):
        return float(max(self.offsets_m))


def vehicle_where(index: int) -> str:
    """How an error names the vehicle at position ``index`` (from 0) of a traffic:
    ``"vehicle 2 (vehicles.1)"``, its number in labels and its position in the case file."""
    return f"vehicle {index + 1} (vehicles.{index})"


@contextmanager
def _named(index: int):
    """Re-raise an InputError that does not say where it arose with the vehicle's name."""
    try:
        yield
    except InputError as e:
        if e.where is not None:
            raise
        raise type(e)(e.parameter, e.value, e.allowed, vehicle_where(index)) from None


#: the pairs (initial conditions, vehicle without its speed and name) found valid: a sweep
#: builds a Traffic of the same pair for every case, several times each (case, checks, run)
_VALID_INITIAL = Memo(max_kept=256)


def _check_initial(initial: InitialConditions, vehicle: Vehicle, prefix: str = "") -> None:
    """The initial conditions against the vehicle: one value or one per axle, |F(0)| <= F'
    (once per valid pair; an invalid one raises every time)."""

    def check():
        initial.per_axle(vehicle.n_axles)
        initial.vehicle_state(vehicle)
        return True

    try:
        _VALID_INITIAL.get((initial, vehicle.key_without_speed()), check)
    except InputError as e:
        if not prefix:
            raise
        raise InputError(prefix + e.parameter, e.value, e.allowed, e.where) from None


@dataclass(frozen=True)
class VehicleEntry:
    """One vehicle of a :class:`Traffic`.

    Parameters
    ----------
    vehicle : Vehicle or MovingForces
        The load unit, with its speed.
    entry_time_s : float
        When its front axle reaches its entry end, s (>= 0).
    direction : {"forward", "backward"}
        "forward": enters at the left end (x = 0) and moves right; "backward": enters at the
        right end (x = L_b) and moves left.
    initial : InitialConditions
        The vehicle's state at the start of the crossing (see the module's notes); smooth by
        default.  Its lists must have one value or one per axle; moving forces take none.
    """

    vehicle: Vehicle | MovingForces
    entry_time_s: float = 0.0
    direction: str = "forward"
    initial: InitialConditions = SMOOTH

    def __post_init__(self):
        v = self.vehicle
        if not isinstance(v, (Vehicle, MovingForces)):
            raise InputError("vehicle", type(v).__name__, "a Vehicle or MovingForces")
        if isinstance(self.entry_time_s, bool):
            raise InputError("entry_time_s", self.entry_time_s, ">= 0 (s, when its front axle reaches its entry end)")
        try:
            t = float(self.entry_time_s)
        except (TypeError, ValueError):
            t = float("nan")
        if not (math.isfinite(t) and t >= 0.0):
            raise InputError("entry_time_s", self.entry_time_s, ">= 0 (s, when its front axle reaches its entry end)")
        object.__setattr__(self, "entry_time_s", t)
        if self.direction not in DIRECTIONS:
            raise InputError(
                "direction",
                self.direction,
                "'forward' (enters at the left end, x = 0) or 'backward' (enters at the right end, x = L_b)",
            )
        ini = self.initial
        if not isinstance(ini, InitialConditions):
            raise InputError("initial", ini, "InitialConditions (or a table of C, theta_deg, initial_friction_ratio)")
        if isinstance(v, MovingForces):
            if ini != SMOOTH:
                raise InputError("initial", ini, "omitted for moving forces (they have no vehicle dynamics)")
        else:
            _check_initial(ini, v)

    @property
    def n_axles(self) -> int:
        return self.vehicle.n_axles

    @property
    def speed_m_s(self) -> float:
        return float(self.vehicle.speed_m_s)

    @property
    def length_m(self) -> float:
        return float(self.vehicle.length_m)

    @property
    def acceleration_m_s2(self) -> float:
        """The vehicle's constant acceleration (0 for moving forces), m/s^2."""
        return float(getattr(self.vehicle, "acceleration_m_s2", 0.0))

    def travel_time_s(self, bridge_length_m: float) -> float:
        """From its front axle entering to its last axle leaving, s: (L_b + length) / v; with
        an acceleration a, the root of v T + a T^2 / 2 = L_b + length (inf if it stops first)."""
        return kinematics.travel_time_s(
            bridge_length_m + self.vehicle.length_m, self.vehicle.speed_m_s, self.acceleration_m_s2
        )

    def stopping_distance_m(self) -> float:
        """How far the front axle travels past its entry end before it stops, m (inf unless it
        brakes): v^2 / (2 |a|)."""
        return kinematics.stopping_distance_m(self.vehicle.speed_m_s, self.acceleration_m_s2)

    def travelled_m(self, tau_s: np.ndarray) -> np.ndarray:
        """The front axle's distance past its entry end ``tau_s`` after it entered, m: v tau
        (before its entry too), with an acceleration v tau + a tau^2 / 2 from the entry on, and
        the stopping distance once a braking vehicle has stopped."""
        v, a = self.vehicle.speed_m_s, self.acceleration_m_s2
        if a == 0.0:
            return v * tau_s
        t = np.maximum(tau_s, 0.0)
        if a < 0.0:
            t = np.minimum(t, v / -a)
        return np.where(tau_s < 0.0, v * tau_s, v * t + 0.5 * a * t * t)


@dataclass(frozen=True)
class Traffic:
    """Several load units crossing at once (or one: the same result as the unit alone).

    Parameters
    ----------
    entries : tuple of VehicleEntry
        The vehicles, numbered from 1 in that order ("vehicle 1" ...).  Either every one a
        :class:`Vehicle` or every one :class:`MovingForces`.

    Notes
    -----
    Whether two vehicles in the same direction overlap depends on the bridge's length (the
    crossing's duration); :meth:`check` decides it, and
    :func:`~bridgevib.continuous.simulate.check_crossing` calls it before any computing.
    """

    entries: tuple

    def __post_init__(self):
        entries = self.entries
        if isinstance(entries, VehicleEntry) or not isinstance(entries, (tuple, list)):
            raise InputError("entries", entries, "a list of VehicleEntry (one per vehicle)")
        entries = tuple(entries)
        if not entries:
            raise InputError("entries", [], "a list of at least one VehicleEntry")
        for k, e in enumerate(entries):
            if not isinstance(e, VehicleEntry):
                raise InputError("entry", type(e).__name__, "a VehicleEntry", vehicle_where(k))
        rigid = [isinstance(e.vehicle, MovingForces) for e in entries]
        if any(rigid) and not all(rigid):
            k = rigid.index(not rigid[0])
            raise InputError(
                "vehicle",
                type(entries[k].vehicle).__name__,
                f"a {type(entries[0].vehicle).__name__} like vehicle 1 (a traffic is all Vehicles or all MovingForces)",
                vehicle_where(k),
            )
        object.__setattr__(self, "entries", entries)

    # ----------------------------------------------------------------- counts
    @property
    def n_vehicles(self) -> int:
        return len(self.entries)

    @property
    def vehicles(self) -> tuple:
        return tuple(e.vehicle for e in self.entries)

    @property
    def n_axles(self) -> int:
        """All axles of all vehicles."""
        return sum(e.n_axles for e in self.entries)

    @property
    def axle_slices(self) -> tuple:
        """Each vehicle's columns among all axles (vehicle 1's axles first)."""
        out, a = [], 0
        for e in self.entries:
            out.append(slice(a, a + e.n_axles))
            a += e.n_axles
        return tuple(out)

    @property
    def rigid(self) -> bool:
        """Moving forces (no vehicle dynamics)."""
        return isinstance(self.entries[0].vehicle, MovingForces)

    @property
    def first_entry_s(self) -> float:
        """The crossing's start: the earliest entry time, s."""
        return min(e.entry_time_s for e in self.entries)

    # ------------------------------------------------------------- kinematics
    def duration_s(self, bridge_length_m: float) -> float:
        """From the first entry until the last axle of the last vehicle has left, s."""
        t0 = self.first_entry_s
        return max((e.entry_time_s - t0) + e.travel_time_s(bridge_length_m) for e in self.entries)

    def steps_duration_s(self, bridge_length_m: float, n_steps_over: str = "vehicle") -> tuple[float, int]:
        """The duration that ``n_steps`` divides, s, and the vehicle it is of (from 0; -1: the
        whole crossing).

        ``"vehicle"``: the shortest crossing of one vehicle alone (:meth:`VehicleEntry.travel_time_s`):
        N steps over it give the time step that vehicle would get alone, the smallest of theirs;
        ``"crossing"``: :meth:`duration_s`.  One vehicle: its crossing, either way."""
        if n_steps_over == "crossing" or self.n_vehicles == 1:
            return self.duration_s(bridge_length_m), -1 if self.n_vehicles > 1 else 0
        alone = [e.travel_time_s(bridge_length_m) for e in self.entries]
        k = int(np.argmin(alone))
        return float(alone[k]), k

    def front_positions_m(self, elapsed_s: np.ndarray, bridge_length_m: float) -> np.ndarray:
        """Every vehicle's front-axle x at the times ``elapsed_s`` after the first entry,
        (S, n_vehicles), m from the left end (see the module's notes)."""
        t0 = self.first_entry_s
        out = np.empty((elapsed_s.size, self.n_vehicles))
        for k, e in enumerate(self.entries):
            travelled = e.travelled_m(elapsed_s - (e.entry_time_s - t0))
            out[:, k] = travelled if e.direction == "forward" else bridge_length_m - travelled
        return out

    def step_front_positions_m(self, n_steps: int, dt_s: float, bridge_length_m: float) -> np.ndarray:
        """Every vehicle's front-axle x at the N + 1 instants k dt (k = 0 .. N) after the first
        entry, (N + 1, n_vehicles), m: :meth:`front_positions_m` at those times.

        One vehicle at constant speed whose crossing the N steps divide (dt = (L_b + length) /
        (v N), the default time axis) travels (L_b + length) / N a step: its positions are
        k (L_b + length) / N, from the lengths alone, the same at every speed (they equal
        v k dt to rounding), so that crossings at different speeds share what the axle
        positions alone decide (the load coefficients).  Otherwise v k dt (and the rest of
        :meth:`front_positions_m`)."""
        N = int(n_steps)
        if self._steps_divide_the_crossing(N, dt_s, bridge_length_m):
            e = self.entries[0]
            L = float(bridge_length_m)
            travelled = np.arange(N + 1) * ((L + e.length_m) / N)
            return (travelled if e.direction == "forward" else L - travelled)[:, None]
        return self.front_positions_m(np.arange(N + 1) * dt_s, bridge_length_m)

    def _steps_divide_the_crossing(self, n_steps: int, dt_s: float, bridge_length_m: float) -> bool:
        """One vehicle at constant speed whose crossing N steps of dt divide."""
        if self.n_vehicles != 1:
            return False
        e = self.entries[0]
        return e.acceleration_m_s2 == 0.0 and dt_s == e.travel_time_s(float(bridge_length_m)) / int(n_steps)

    def step_positions_key(self, n_steps: int, dt_s: float, bridge_length_m: float) -> tuple:
        """What the axle positions at the steps (:meth:`step_front_positions_m`, then
        :meth:`axle_positions_m`) depend on: the lengths, N and each axle's offset and direction
        where the steps divide one vehicle's crossing (not its speed); else also dt and each
        vehicle's entry, speed and acceleration."""
        L = float(bridge_length_m)
        axles = tuple((e.direction, tuple(float(o) for o in e.vehicle.axle_offsets_m)) for e in self.entries)
        if self._steps_divide_the_crossing(n_steps, dt_s, L):
            return ("lengths", int(n_steps), L, self.entries[0].length_m, axles)
        motion = tuple((e.entry_time_s, e.speed_m_s, e.acceleration_m_s2) for e in self.entries)
        return ("times", int(n_steps), float(dt_s), L, self.first_entry_s, axles, motion)

    def axle_positions_m(self, fronts_m: np.ndarray) -> np.ndarray:
        """Every axle's x (S, n_axles) from the front axles' (S, n_vehicles): behind the front
        axle, to the left for a forward vehicle and to the right for a backward one."""
        cols = []
        for k, e in enumerate(self.entries):
            off = e.vehicle.axle_offsets_m
            x = fronts_m[:, k]
            cols.append(x[:, None] - off[None, :] if e.direction == "forward" else x[:, None] + off[None, :])
        return cols[0] if len(cols) == 1 else np.hstack(cols)

    # ----------------------------------------------------------------- checks
    def check(self, bridge_length_m: float) -> None:
        """Refuse vehicles in the same direction that overlap during the crossing.

        Two vehicles a, b in one direction, at distances s_a(t) = v_a (t - t_a) and
        s_b(t) = v_b (t - t_b) past their entry end, occupy [s - length, s]; they overlap when
        -length_b <= s_a - s_b <= length_a.  The difference is linear in time, so the first
        instant of overlap in the window (from the first entry until the later of the two
        has left the bridge) is found exactly.

        Raises
        ------
        InputError
            Naming the later vehicle, its entry time, the other vehicle and the time.
        """
        t0 = self.first_entry_s
        L = float(bridge_length_m)
        es = self.entries
        for k, e in enumerate(es):
            if len(es) > 1 and e.acceleration_m_s2 != 0.0:
                raise InputError(
                    "acceleration_m_s2",
                    e.acceleration_m_s2,
                    "0 with several vehicles (an accelerating or braking vehicle crosses alone)",
                    vehicle_where(k),
                )
        for b in range(1, len(es)):
            for a in range(b):
                ea, eb = es[a], es[b]
                if ea.direction != eb.direction:
                    continue
                t1 = max(ea.entry_time_s + ea.travel_time_s(L), eb.entry_time_s + eb.travel_time_s(L))
                t = _first_overlap(ea, eb, t0, t1)
                if t is None:
                    continue
                # name the vehicle that enters later (or the second one on a tie)
                later, other = (b, a) if eb.entry_time_s >= ea.entry_time_s else (a, b)
                el, eo = es[later], es[other]
                hint = ""
                if el.speed_m_s == eo.speed_m_s and el.entry_time_s >= eo.entry_time_s:
                    hint = (
                        f"; at equal speeds it must enter more than {eo.length_m / eo.speed_m_s:.4g} s after "
                        f"vehicle {other + 1} (the time that one takes to travel its own length, "
                        f"{eo.length_m:.4g} m)"
                    )
                raise InputError(
                    "entry_time_s",
                    el.entry_time_s,
                    f"such that vehicle {later + 1} never overlaps vehicle {other + 1}, which travels in the same "
                    f"direction ({el.direction}); they overlap at t = {t:.4g} s{hint}",
                    vehicle_where(later),
                )


def _first_overlap(ea: VehicleEntry, eb: VehicleEntry, t_from: float, t_to: float):
    """The first time in [t_from, t_to] at which two vehicles in one lane overlap, or None."""
    va, vb = ea.speed_m_s, eb.speed_m_s
    la, lb = ea.length_m, eb.length_m

    def d(t):  # front of a minus front of b, along the direction of travel
        return va * (t - ea.entry_time_s) - vb * (t - eb.entry_time_s)

    d0 = d(t_from)
    if -lb <= d0 <= la:
        return t_from
    rate = va - vb
    if rate == 0.0:
        return None
    target = la if d0 > la else -lb  # the boundary d moves toward, if it does
    t = t_from + (target - d0) / rate
    if t_from <= t <= t_to:
        return t
    return None


def as_traffic(vehicle, initial: InitialConditions = SMOOTH) -> Traffic:
    """A Traffic from what a crossing accepts: a Traffic as it is, or one Vehicle (with
    ``initial``) or MovingForces (``initial`` ignored: no vehicle dynamics), entering forward
    at t = 0."""
    if isinstance(vehicle, Traffic):
        if initial != SMOOTH:
            raise InputError(
                "initial", initial, "omitted with a Traffic (each VehicleEntry carries its initial conditions)"
            )
        return vehicle
    if isinstance(vehicle, MovingForces):
        return _ONE_VEHICLE.get((id(vehicle), None), lambda: (vehicle, None, Traffic((VehicleEntry(vehicle),))))[2]
    if isinstance(vehicle, Vehicle):
        return _ONE_VEHICLE.get(
            (id(vehicle), id(initial)), lambda: (vehicle, initial, Traffic((VehicleEntry(vehicle, initial=initial),)))
        )[2]
    raise InputError("vehicle", type(vehicle).__name__, "a Vehicle, MovingForces or Traffic")


# the Traffic of one vehicle (and its initial conditions), once per vehicle and initial objects:
# a case's checks and its crossing ask for it, and a sweep's cases share their vehicle objects
# (value: the vehicle and initial conditions, kept so that their ids stay theirs, then the
# Traffic, which is frozen)
_ONE_VEHICLE = Memo(max_kept=256)


def platoon(
    vehicle: Vehicle | MovingForces,
    n: int,
    headway_s: float,
    first_entry_time_s: float = 0.0,
    direction: str = "forward",
    initial: InitialConditions = SMOOTH,
) -> Traffic:
    """``n`` copies of a vehicle in one direction, one every ``headway_s`` seconds.

    The headway is the time between two front axles passing the same point (the traffic
    engineer's time headway); the gap between the last axle of one and the front axle of the
    next is ``v headway - length``, so the headway must exceed length / v.

    Parameters
    ----------
    vehicle : Vehicle or MovingForces
    n : int
        Vehicles in the platoon, >= 1.
    headway_s : float
        Time between the entries of two successive vehicles, s.
    first_entry_time_s : float
        Entry time of the first, s.
    direction : {"forward", "backward"}
    initial : InitialConditions
        Every vehicle's state at the start of the crossing.
    """
    n = check_int("n", n, lo=1, hi=1000)
    h = check_positive("headway_s", headway_s)
    if n > 1 and isinstance(vehicle, (Vehicle, MovingForces)):
        need = vehicle.length_m / vehicle.speed_m_s
        if not h > need:
            raise InputError(
                "headway_s",
                headway_s,
                f"> {need:.4g} s (the time the vehicle takes to travel its own length, {vehicle.length_m:.4g} m at "
                f"{vehicle.speed_m_s:.4g} m/s); closer, the vehicles overlap",
            )
    return Traffic(tuple(VehicleEntry(vehicle, first_entry_time_s + k * h, direction, initial) for k in range(n)))


def _inf(v):
    if isinstance(v, str) and v.strip().lower() in ("inf", "infinity"):
        return float("inf")
    return v


def _initial_from_table(table) -> InitialConditions:
    if isinstance(table, InitialConditions):
        return table
    if not isinstance(table, Mapping):
        raise InputError("initial", table, "a table of " + ", ".join(INITIAL_KEYS))
    for k in table:
        if k not in INITIAL_KEYS:
            raise InputError("initial." + str(k), table[k], "a key of initial (" + ", ".join(INITIAL_KEYS) + ")")
    values = {}
    for k, v in table.items():
        v = [_inf(x) for x in v] if isinstance(v, (list, tuple)) else [_inf(v)]
        try:
            values[k] = tuple(float(x) for x in v)
        except (TypeError, ValueError):
            raise InputError("initial." + k, table[k], "a number or a list of numbers (one per axle)") from None
    try:
        return InitialConditions(**values)
    except InputError as e:
        raise InputError("initial." + e.parameter, e.value, e.allowed) from None


def traffic_from_entries(
    vehicles: Sequence[Vehicle | MovingForces],
    entries: Sequence[Mapping],
    bridge_length_m: float | None = None,
) -> Traffic:
    """The Traffic of a case file's ``[[vehicles]]``: the vehicles already built from each
    entry's ``[vehicle]`` keys, and each entry's own keys.

    Parameters
    ----------
    vehicles : list of Vehicle or MovingForces
        One per entry, in the order of ``[[vehicles]]``.
    entries : list of dict
        Per entry, the keys of :data:`ENTRY_KEYS`, each optional: ``entry_time_s`` (s, >= 0,
        default 0), ``direction`` ("forward" or "backward", default "forward"),
        ``initial`` (a table of :data:`INITIAL_KEYS`, values a number or one per axle,
        "inf" accepted; default smooth).
    bridge_length_m : float, optional
        With it, vehicles in one direction that overlap are refused too (:meth:`Traffic.check`).

    Raises
    ------
    InputError
        Naming the vehicle (``where = "vehicle 2 (vehicles.1)"``), the key (``initial.C``
        for a key of its initial table), its value and what is allowed.
    """
    vehicles, entries = list(vehicles), list(entries)
    if not vehicles:
        raise InputError("vehicles", [], "a list of at least one vehicle", "[[vehicles]]")
    if len(entries) != len(vehicles):
        raise InputError("entries", len(entries), f"one per vehicle ({len(vehicles)})", "[[vehicles]]")
    built = []
    for k, (veh, keys) in enumerate(zip(vehicles, entries, strict=True)):
        with _named(k):
            if not isinstance(keys, Mapping):
                raise InputError("entry", keys, "a table")
            for key in keys:
                if key not in ENTRY_KEYS:
                    raise InputError(key, keys[key], "one of the entry keys " + ", ".join(ENTRY_KEYS))
            initial = _initial_from_table(keys["initial"]) if "initial" in keys else SMOOTH
            if isinstance(veh, Vehicle):
                _check_initial(initial, veh, "initial.")
            built.append(VehicleEntry(veh, keys.get("entry_time_s", 0.0), keys.get("direction", "forward"), initial))
    traffic = Traffic(tuple(built))
    if bridge_length_m is not None:
        traffic.check(bridge_length_m)
    return traffic


def check_vehicle_tables(case: Mapping) -> str:
    """Which table a case describes its vehicles with: ``"vehicle"`` (one) or ``"vehicles"``
    (the ``[[vehicles]]`` array); refuses both."""
    if "vehicle" in case and "vehicles" in case:
        raise InputError(
            "vehicles",
            f"[[vehicles]] of {len(case['vehicles']) if isinstance(case['vehicles'], list) else '?'} entries",
            "omitted when [vehicle] is given (a case takes [vehicle] for one vehicle or [[vehicles]] for several, "
            "not both)",
            "case",
        )
    if "vehicles" in case:
        if not isinstance(case["vehicles"], list) or not case["vehicles"]:
            raise InputError("vehicles", case["vehicles"], "an array of at least one table ([[vehicles]])", "case")
        return "vehicles"
    return "vehicle"
