"""Case-file tables of the continuous engine (``engine = "continuous"``).

The tables are described once, declaratively (:data:`TABLES`, :mod:`bridgevib.schema`): the
parser, the unit conversion, the errors (file, table, key and value as typed) and the
documentation (docs/case_files.md) all come from that description.  :func:`build` turns a
case dict into a :class:`ContinuousCase`, validated once, with its time steps decided.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._memo import Memo
from ..errors import InputError
from ..results import Result
from ..schema import (
    CaseError,
    Key,
    Table,
    Values,
    Where,
    finite,
    nonnegative,
    positive,
    translated,
    typed_parameters,
    within,
)
from ..sections import STEEL_MODULUS_PA
from ..stepping import TimeSteps
from ..surface import SURFACE_TABLE, SurfaceProfile, surface_from_values
from ..units import FT, IN, KIP, MPH, G
from .beam import (
    BEAM_PRESETS,
    SPAN_RATIO,
    BeamSegment,
    ContinuousBeam,
    beam_preset,
    bpr_section_properties,
    shared_beam,
)
from .initial import SMOOTH, InitialConditions
from .model import ModelOptions
from .simulate import QUANTITIES, OutputRequest, check_approach, check_crossing, simulate_continuous
from .solver import SolverSettings
from .traffic import DIRECTIONS, Traffic, as_traffic, check_vehicle_tables, traffic_from_entries
from .vehicle import SPRUNG_MASS, VEHICLE_PRESETS, Vehicle, sprung_mass_vehicle, vehicle_preset

__all__ = ["ContinuousCase", "build", "TABLES"]

# ----------------------------------------------------------------------- the tables
BRIDGE = Table(
    "bridge",
    (
        Key(
            "preset",
            "a bridge of the report (Tables 4.3, 5.2); other keys override it",
            type="text",
            choices=tuple(BEAM_PRESETS),
        ),
        Key("name", "a label", type="text"),
        Key(
            "spans",
            "span lengths from the first abutment, any number of spans",
            dimension="length",
            many=None,
            check=positive(),
            field="ContinuousBeam.span_lengths_m",
            symbol="aL, L, aL",
        ),
        Key(
            "center_span",
            "the centre span of a three-span bridge a L, L, a L",
            dimension="length",
            check=positive(),
            symbol="L",
        ),
        Key(
            "span_ratio",
            "side span over centre span (three spans)",
            check=SPAN_RATIO,
            default="0.8 with center_span",
            symbol="a",
        ),
        Key(
            "panels",
            "equal panels per span: one integer for every span, or one per span",
            type="integer",
            many=None,
            check=ContinuousBeam.BOUNDS["panels_per_span"],
            default="the preset's, else 4",
            field="ContinuousBeam.panels_per_span",
            symbol="n, m",
        ),
        Key(
            "girder",
            "a WF section: six girders plus the 7.5 in deck, I = 6 I_g + 19 800 in^4, "
            "W_b = 6 w_g + 4.75 k/ft (every row of Tables 4.3 and 5.2)",
            type="text",
        ),
        Key(
            "n_girders",
            "girders of the section with `girder` (the deck's share scaled by n / 6)",
            type="integer",
            check=within(1, 30),
            default="6",
        ),
        Key("I", "moment of inertia of the whole section", dimension="second_moment", check=positive(), symbol="I"),
        Key("E", "Young's modulus (with I)", dimension="modulus", check=positive(), default="29 000 ksi", symbol="E"),
        Key(
            "EI",
            "flexural rigidity of the whole section: one for every span, or one per span",
            dimension="flexural_rigidity",
            many=None,
            check=positive(),
            field="ContinuousBeam.EI_N_m2",
            symbol="EI",
        ),
        Key(
            "weight",
            "weight per length of the whole section: one for every span, or one per span",
            dimension="force_per_length",
            many=None,
            check=positive(),
            symbol="W_b",
        ),
        Key(
            "mass",
            "mass per length of the whole section: one for every span, or one per span",
            dimension="mass_per_length",
            many=None,
            check=positive(),
            field="ContinuousBeam.mass_per_length_kg_m",
            symbol="W_b / g",
        ),
        Key(
            "damping_ratio",
            "viscous damping, a fraction of critical in the fundamental mode",
            check=ContinuousBeam.BOUNDS["damping_ratio"],
            default="the preset's, else 0.02",
            field="ContinuousBeam.damping_ratio",
            symbol="c/c_r",
        ),
        Key(
            "support_stiffness",
            'a vertical spring under each support (abutments and piers, left to right), "inf" for a '
            "rigid one; the reactions are then the springs' forces, and the supports' deflections "
            "are outputs (support_deflection)",
            dimension="stiffness",
            many=True,
            check=positive(),
            inf=True,
            default="rigid supports",
            field="ContinuousBeam.support_stiffness_N_m",
            symbol="k_s",
        ),
    ),
    doc="The continuous beam (report section 2.3): spans, panels, section, damping; elastic supports. "
    "Haunches and cover plates are `[[bridge.segments]]`, damage `[[bridge.damage]]` (arrays of tables "
    "under [bridge]; grid paths such as `bridge.damage.0.EI_factor` count from 0).",
)

_STRETCH_KEYS = (
    Key(
        "from",
        "where it starts, from the first abutment",
        dimension="length",
        check=nonnegative(),
        field="BeamSegment.from_m",
    ),
    Key(
        "to",
        "where it ends, from the first abutment (beyond from, at most the bridge's length)",
        dimension="length",
        check=positive(),
        field="BeamSegment.to_m",
    ),
)
#: ``[[bridge.segments]]``: haunches, cover plates.
SEGMENTS = Table(
    "bridge.segments",
    _STRETCH_KEYS
    + (
        Key(
            "EI",
            "its flexural rigidity (or EI_factor)",
            dimension="flexural_rigidity",
            check=positive(),
            field="BeamSegment.EI_N_m2",
        ),
        Key(
            "EI_factor",
            "its EI over the span's EI there (or EI_<unit>)",
            check=positive(),
            field="BeamSegment.EI_factor",
        ),
        Key(
            "mass_factor",
            "its mass per length over the span's there",
            check=positive(),
            default="1",
            field="BeamSegment.mass_factor",
        ),
    ),
    doc="Stretches of another section within the spans (an array of tables, `[[bridge.segments]]`): "
    "haunches, cover plates.  They may not overlap.  The flexibilities come from the piecewise EI "
    "exactly, also in a panel that a segment's end cuts; the masses stay lumped at the panel points, "
    "each the mass per length integrated over its half panels either side.",
)
#: ``[[bridge.damage]]``: damaged stretches (a segment by another name, for studies that sweep it).
DAMAGE = Table(
    "bridge.damage",
    _STRETCH_KEYS
    + (
        Key(
            "EI_factor",
            "the damaged EI over the EI there (a segment's included)",
            check=ContinuousBeam.BOUNDS["damage.EI_factor"],
            field="BeamSegment.EI_factor",
        ),
    ),
    doc="Damaged stretches (an array of tables, `[[bridge.damage]]`): the EI there times EI_factor, "
    "the mass unchanged.  They may not overlap one another; they may lie on segments.",
)

VEHICLE = Table(
    "vehicle",
    (
        Key(
            "preset",
            "a vehicle of Table 4.1 (required; the other keys override it)",
            type="text",
            choices=tuple(VEHICLE_PRESETS),
        ),
        Key("name", "a label", type="text", field="Vehicle.name"),
        Key(
            "speed",
            "constant speed",
            dimension="speed",
            check=positive(),
            default="60 mph",
            field="Vehicle.speed_m_s",
            symbol="v",
        ),
        Key("weight", "total weight", dimension="force", check=positive(), field="Vehicle.weight_N", symbol="W"),
        Key(
            "axle_spacings",
            "spacing of axles 1-2 (and 2-3)",
            dimension="length",
            many=None,
            check=positive(),
            field="Vehicle.axle_spacings_m",
            symbol="l1, l2",
        ),
        Key(
            "sprung_weight_ratios",
            "W1/W (and W2/W)",
            many=None,
            check=Vehicle.BOUNDS["sprung_weight_ratios"],
            field="Vehicle.sprung_weight_ratios",
            symbol="W1/W, W2/W",
        ),
        Key(
            "unsprung_weight_ratios",
            "unsprung weight of each axle over W",
            many=None,
            check=Vehicle.BOUNDS["unsprung_weight_ratios"],
            field="Vehicle.unsprung_weight_ratios",
            symbol="w_i/W",
        ),
        Key(
            "dynamic_indices",
            "dynamic index of the tractor (and trailer)",
            many=None,
            check=positive(),
            field="Vehicle.dynamic_indices",
            symbol="i1, i2",
        ),
        Key(
            "a1",
            "tractor centre of gravity a1 l1 ahead of axle 2",
            check=Vehicle.BOUNDS["a1"],
            field="Vehicle.a1",
            symbol="a1",
        ),
        Key("a3", "trailer centre of gravity ratio", check=Vehicle.BOUNDS["a3"], field="Vehicle.a3", symbol="a3"),
        Key(
            "a5", "fifth-wheel pivot a5 l1 ahead of axle 2", check=Vehicle.BOUNDS["a5"], field="Vehicle.a5", symbol="a5"
        ),
        Key(
            "tire_frequencies_hz",
            "axle pseudo-frequency on the tire spring, Hz (one, or one per axle)",
            many=None,
            check=positive(),
            field="Vehicle.tire_frequencies_hz",
            symbol="f_t,i",
        ),
        Key(
            "series_frequencies_hz",
            "axle pseudo-frequency on tire and suspension springs in series, Hz",
            many=None,
            check=positive(),
            field="Vehicle.series_frequencies_hz",
            symbol="f_ts,i",
        ),
        Key(
            "interleaf_friction",
            "coefficient of interleaf friction, F' = mu P_st (one, or one per axle)",
            many=None,
            check=nonnegative(),
            inf=True,
            default="0.15",
            field="Vehicle.interleaf_friction",
            symbol="mu_i",
        ),
        Key(
            "acceleration",
            "constant acceleration over the crossing, negative brakes (speed is then the entry speed; "
            "the longitudinal force is not modelled)",
            dimension="acceleration",
            check=finite(),
            default="0",
            field="Vehicle.acceleration_m_s2",
            symbol="a",
        ),
        Key(
            "tire_damping",
            "viscous damper in parallel with each tire spring (one, or one per axle)",
            dimension="damping",
            many=None,
            check=nonnegative(),
            default="0",
            field="Vehicle.tire_damping_N_s_m",
            symbol="c_t,i",
        ),
        Key(
            "suspension_damping",
            "viscous damper in parallel with each suspension spring and its interleaf friction (one, or one per axle)",
            dimension="damping",
            many=None,
            check=nonnegative(),
            default="0",
            field="Vehicle.suspension_damping_N_s_m",
            symbol="c_s,i",
        ),
        Key(
            "mass",
            "with preset = 'sprung mass': the mass on the one spring",
            dimension="mass",
            check=positive(),
            default="5750 kg",
            symbol="m_v",
        ),
        Key(
            "stiffness",
            "with preset = 'sprung mass': the one spring",
            dimension="stiffness",
            check=positive(),
            default="1595 kN/m",
            symbol="k_v",
        ),
        Key(
            "damping",
            "with preset = 'sprung mass': the one damper, beside the spring",
            dimension="damping",
            check=nonnegative(),
            default="0",
            symbol="c_v",
        ),
        Key(
            "frequency_ratio",
            "the rear axles' tire frequency over the bridge's fundamental frequency, the "
            "suspension locked (Tables 4.11, 5.7)",
            check=positive(),
            symbol="f_v/f_b",
        ),
    ),
    doc="The tractor-trailer unit of Fig. 2.11 and Table 4.1.",
)

INITIAL = Table(
    "initial",
    (
        Key(
            "C",
            "amplitude of the initial force variation (eq. 4-2): one value, or one per axle",
            many=None,
            check=nonnegative(),
            default="0 (smooth)",
            field="InitialConditions.C",
            symbol="C_i",
        ),
        Key(
            "theta_deg",
            "phase angle of the initial force variation, degrees",
            many=None,
            check=finite(),
            default="0",
            field="InitialConditions.theta_deg",
            symbol="theta_i",
        ),
        Key(
            "initial_friction_ratio",
            "F_i(0) / P_st,i within [-mu, mu], or inf: suspension locked",
            many=None,
            check=finite(),
            inf=True,
            default="0",
            field="InitialConditions.initial_friction_ratio",
            symbol="mu_i(0)",
        ),
    ),
    doc="The vehicle's state as its front axle enters the bridge (report Art. 4.5.1).",
)

SOLVER = Table(
    "solver",
    (
        Key(
            "n_steps",
            "integration steps over the crossing (front axle entering to last axle leaving)",
            type="integer",
            check=SolverSettings.BOUNDS["n_steps"],
            default="2000",
            field="SolverSettings.n_steps",
            symbol="N",
        ),
        Key(
            "tolerance",
            "relative tolerance of a step: on the accelerations' change between iterations (iteration), "
            "on the axle forces' agreement with the friction law (direct)",
            check=positive(),
            default="1e-10",
            field="SolverSettings.tolerance",
        ),
        Key(
            "max_iterations",
            "iterations (or stick/slip trials) allowed per step",
            type="integer",
            check=SolverSettings.BOUNDS["max_iterations"],
            default="200",
            field="SolverSettings.max_iterations",
        ),
        Key(
            "auto_steps",
            "take the fewest steps the bound dt <= 0.389 T_min allows when n_steps is fewer",
            type="bool",
            default="false",
            field="SolverSettings.auto_steps",
        ),
        Key(
            "duration",
            "how long to simulate, in place of the crossing (a braking vehicle that stops on the bridge "
            "then stands still while the bridge rings down)",
            dimension="time",
            check=positive(),
            default="the crossing: front axle entering to last axle leaving",
            field="SolverSettings.duration_s",
        ),
        Key(
            "step_solution",
            "how each step is solved: directly in the modes, or the report's iteration",
            type="text",
            choices=("direct", "iteration"),
            default="direct",
            field="SolverSettings.step_solution",
        ),
        Key(
            "n_steps_over",
            "with several vehicles, what n_steps divides: one vehicle's crossing alone, the shortest of "
            "theirs (their time step: more steps over the longer crossing), or the whole crossing; "
            "the same for one vehicle",
            type="text",
            choices=("vehicle", "crossing"),
            default="vehicle",
            field="SolverSettings.n_steps_over",
        ),
    ),
    doc="The step-by-step integration (report eqs. 2-79, 2-80).",
)

MODEL = Table(
    "model",
    (
        Key(
            "axles_feel_nodal_deflections",
            "false: the axles feel only the bending of the loaded panel under "
            "their own forces, not the nodal deflections (the report's two-span program; two spans only)",
            type="bool",
            default="true",
            field="ModelOptions.axles_feel_nodal_deflections",
        ),
    ),
    doc="Options of the model itself (docs/continuous_model.md).",
)

OUTPUT = Table(
    "output",
    (
        Key(
            "sections_x_over_Lb",
            "extra sections, as fractions of the bridge length",
            many=True,
            check=OutputRequest.BOUNDS["sections_x_over_Lb"],
            field="OutputRequest.sections_x_over_Lb",
            symbol="x/L_b",
        ),
        Key(
            "quantities",
            "the quantities reported (every one when omitted); the statics of every instant are "
            "skipped when none asked for needs them (accelerations, nodal deflections, axle forces "
            "and vehicle displacements need none)",
            type="text",
            many=True,
            choices=QUANTITIES,
            field="OutputRequest.quantities",
        ),
        Key("units", "units of the printed tables", type="text", choices=("us", "si"), default="us"),
    ),
    doc="What is reported: sections beyond the nodes, supports and axles, and which quantities.",
)

ENTRY_KEYS = (
    Key(
        "entry_time",
        "when the vehicle's front axle reaches its entry end (the crossing starts at the first entry)",
        dimension="time",
        check=nonnegative(),
        default="0",
        field="VehicleEntry.entry_time_s",
        symbol="t_entry",
    ),
    Key(
        "direction",
        "'forward' enters at the left end (x = 0) and moves right; 'backward' enters at the right end",
        type="text",
        choices=DIRECTIONS,
        default="forward",
        field="VehicleEntry.direction",
    ),
)

#: ``[[vehicles]]``: several vehicles at once, in place of ``[vehicle]`` (the documented keys:
#: an entry takes every key of [vehicle] too, and ``initial = {...}`` with the keys of [initial]).
VEHICLES = Table(
    "vehicles",
    ENTRY_KEYS,
    doc="Several vehicles at once, in place of [vehicle] (an array of tables, `[[vehicles]]`): each entry "
    "takes every key of [vehicle], the keys below, and an optional `initial = {...}` with the keys of "
    "[initial] (that vehicle's state at the start of the crossing).  Vehicles in one direction must never "
    "overlap.  Labels count vehicles from 1 (`vehicle 2 axle 1`); the array, and grid paths such as "
    "`vehicles.1.entry_time_s`, count from 0.",
)
_ENTRY = Table("vehicles", VEHICLE.keys + ENTRY_KEYS, doc=VEHICLES.doc)
_VEHICLE_KEY_NAMES = frozenset(k.name for k in VEHICLE.keys)

#: The continuous engine's case tables, in their order in a case file.
TABLES = (BRIDGE, SEGMENTS, DAMAGE, VEHICLE, VEHICLES, SURFACE_TABLE, INITIAL, SOLVER, MODEL, OUTPUT)
#: The arrays of tables under [bridge] (not tables of a case file's top level).
_BRIDGE_ARRAYS = {"segments": SEGMENTS, "damage": DAMAGE}
#: The tables that :func:`build` parses from a case dict's top level, in their order (the
#: arrays of tables are parsed entry by entry); picked by identity, once
_PARSED_TABLES = tuple(t for t in TABLES if not any(t is x for x in (VEHICLES, SEGMENTS, DAMAGE)))


# ----------------------------------------------------------------------- the case
@dataclass(frozen=True)
class ContinuousCase:
    """A validated continuous-bridge case, ready to run; built once by :func:`build`.

    ``steps`` holds the time steps that :func:`~bridgevib.continuous.check_crossing` decided
    (the stability bound), so that :meth:`run` does not check again; ``given`` holds every
    key as the user typed it (:meth:`parameters` reports them exactly).  A case of
    ``[[vehicles]]`` holds them in ``traffic``; ``vehicle`` and ``initial`` are then vehicle 1's."""

    beam: ContinuousBeam
    vehicle: Vehicle
    surface: SurfaceProfile
    initial: InitialConditions
    solver: SolverSettings
    output: OutputRequest
    model: ModelOptions
    steps: TimeSteps
    units: str = "us"
    given: tuple = ()
    engine: str = "continuous"
    traffic: Traffic | None = None
    #: the parts of :meth:`parameters` that the road does not change, made at its first call
    #: (not an input: :func:`dataclasses.replace` starts it empty; :meth:`with_surface` shares it)
    _fixed: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def run(self, raise_on_failure: bool = True) -> Result:
        if self.traffic is not None:
            load, initial = self.traffic, SMOOTH
        else:
            load, initial = self.vehicle, self.initial
        return simulate_continuous(
            self.beam,
            load,
            self.surface,
            initial,
            self.solver,
            self.output,
            self.model,
            self.steps,
            raise_on_failure=raise_on_failure,
        )

    def with_surface(self, raw: Any, where: Where | None = None) -> ContinuousCase | None:
        """This case on another road: ``raw``, a [surface] table, checked and built as
        :func:`build` checks and builds it (the same errors), the rest of the case this one's.
        The case :func:`build` makes of this case's dict with ``raw`` as its [surface], without
        checking its other tables again (a sweep over roads builds a case per road this way).
        None when ``raw`` is not a table, or this case or ``raw`` has no [surface] key (build
        the case then)."""
        where = where or Where()
        at = [i for i, (name, _) in enumerate(self.given) if name == "surface"]
        if not isinstance(raw, dict) or not raw or not at:
            return None
        surface, sv = _surface(raw, self.traffic if self.traffic is not None else self.vehicle, self.initial, where)
        if not len(sv):
            return None
        given = self.given[: at[0]] + (("surface", dict(sv)),) + self.given[at[0] + 1 :]
        case = replace(self, surface=surface, given=given)
        case._fixed.update(self._fixed)  # what parameters() keeps does not depend on the road
        return case

    def parameters(self) -> dict:
        """Flat canonical inputs, every key with its unit: the model's values in SI, and every
        key of the case file exactly as typed (``<table>_<key>``: ``vehicle_speed_mph = 60``).

        With ``[[vehicles]]``: ``n_vehicles``, and each vehicle's under ``vehicle_<k>_`` (k from 1,
        as in the labels: ``vehicle_2_speed_mph``, ``vehicle_2_entry_time_s``, ``vehicle_2_initial_C``)."""
        fixed = self._fixed
        if not fixed:
            fixed.update(self._fixed_parameters())
        p = dict(fixed["before_surface"])
        sd = self.surface.to_dict()
        p["surface_type"] = sd.pop("type")
        for k, val in sd.items():
            p[f"surface_{k}"] = val if not isinstance(val, list) else ",".join(f"{x:.6g}" for x in val)
        if p["surface_type"] == "half_sine":
            p["surface_amplitude_in"] = round(sd["amplitude_m"] / IN, 12)
        p.update(fixed["after_surface"])
        # the keys as typed, the tables in their order (the road's between the others)
        p.update(fixed["typed_before_surface"])
        p.update(typed_parameters(tuple(g for g in self.given if g[0] == "surface")))
        p.update(fixed["typed_after_surface"])
        return p

    def _fixed_parameters(self) -> dict:
        """The parts of :meth:`parameters` that do not depend on the road: the keys before the
        surface's, those after, and the keys as typed of the tables before and after [surface]."""
        b = self.beam
        bridge_weight = b.mass_per_length_kg_m * G * b.length_m if b.is_prismatic else b.total_mass_kg * G
        p: dict[str, Any] = {
            "engine": "continuous",
            "bridge_name": b.name,
            "bridge_n_spans": len(b.span_lengths_m),
            "bridge_length_m": b.length_m,
            "bridge_spans_m": ",".join(f"{L:.6g}" for L in b.span_lengths_m),
            "bridge_spans_ft": ",".join(f"{L / FT:.6g}" for L in b.span_lengths_m),
            "bridge_panels": ",".join(str(n) for n in b.panels_per_span),
            "bridge_EI_N_m2": _one_or_list(b.EI_N_m2),
            "bridge_mass_per_length_kg_m": _one_or_list(b.mass_per_length_kg_m),
            "bridge_weight_N": bridge_weight,
            "bridge_damping_ratio": b.damping_ratio,
            "bridge_fundamental_frequency_hz": b.fundamental_frequency_hz,
        }
        if self.traffic is None:
            p.update(_vehicle_parameters("vehicle_", self.vehicle))
            p["weight_ratio"] = self.vehicle.weight_N / bridge_weight
        else:
            p["n_vehicles"] = self.traffic.n_vehicles
            for k, e in enumerate(self.traffic.entries):
                pre = f"vehicle_{k + 1}_"
                p.update(_vehicle_parameters(pre, e.vehicle))
                p[pre + "entry_time_s"] = e.entry_time_s
                p[pre + "direction"] = e.direction
                p[pre + "weight_ratio"] = e.vehicle.weight_N / bridge_weight
                p.update(_initial_parameters(pre + "initial_", e.initial, e.vehicle))
                p[pre + "speed_parameter_alpha"] = _alpha(e.vehicle, b)
        q: dict[str, Any] = {}
        if self.traffic is None:
            q.update(_initial_parameters("initial_", self.initial, self.vehicle))
        q["solver_n_steps"] = self.solver.n_steps
        q["solver_tolerance"] = self.solver.tolerance
        q["solver_max_iterations"] = self.solver.max_iterations
        q["solver_auto_steps"] = self.solver.auto_steps
        q["solver_step_solution"] = self.solver.step_solution
        if self.traffic is not None:
            q["solver_n_steps_over"] = self.solver.n_steps_over
        q["model_axles_feel_nodal_deflections"] = self.model.axles_feel_nodal_deflections
        if self.traffic is None:
            # speed parameter of Chapter VI: alpha = v T_b / 2L, L = longest span
            q["speed_parameter_alpha"] = _alpha(self.vehicle, b)
        names = [name for name, _ in self.given]
        cut = names.index("surface") if "surface" in names else len(names)
        return {
            "before_surface": p,
            "after_surface": q,
            "typed_before_surface": typed_parameters(self.given[:cut]),
            "typed_after_surface": typed_parameters(self.given[cut + 1 :]),
        }


def _vehicle_parameters(pre: str, v: Vehicle) -> dict:
    return {
        pre + "name": v.name,
        pre + "n_axles": v.n_axles,
        pre + "weight_N": v.weight_N,
        pre + "speed_m_s": v.speed_m_s,
        pre + "speed_mph": v.speed_m_s / MPH,
        pre + "axle_spacings_m": ",".join(f"{s:.6g}" for s in v.axle_spacings_m),
        pre + "tire_frequencies_hz": ",".join(f"{f:.6g}" for f in v.tire_frequencies_hz),
        pre + "series_frequencies_hz": ",".join(f"{f:.6g}" for f in v.series_frequencies_hz),
        pre + "interleaf_friction": ",".join(f"{f:.6g}" for f in v.interleaf_friction),
    }


def _initial_parameters(pre: str, initial: InitialConditions, v: Vehicle) -> dict:
    C, th, mu0 = initial.per_axle(v.n_axles)
    return {
        pre + "C": ",".join(f"{c:g}" for c in C),
        pre + "theta_deg": ",".join(f"{np.rad2deg(t):g}" for t in th),
        # the single vehicle's column is "initial_friction_ratio" (not initial_initial_...)
        pre.removesuffix("initial_") + "initial_friction_ratio": ",".join(f"{m:g}" for m in mu0),
    }


def _one_or_list(v):
    """A per-span value as the parameters hold it: the number, or the values comma-separated."""
    return ",".join(f"{x:.6g}" for x in v) if isinstance(v, tuple) else v


def _alpha(v: Vehicle, b: ContinuousBeam) -> float:
    """The speed parameter of Chapter VI: alpha = v T_b / 2L, L the longest span."""
    return v.speed_m_s / b.fundamental_frequency_hz / (2 * max(b.span_lengths_m))


# ----------------------------------------------------------------------- building
_BUILT = Memo(max_kept=4096)


def _memo(what: str, raw: Any, *deps, compute):
    """A model object built once per distinct table content (and what it depends on)."""
    key = (what, json.dumps(raw, sort_keys=True, default=repr), *deps)
    return _BUILT.get(key, compute)


def _scalar_or_list(v, n):
    return list(v) if isinstance(v, list) else [v] * n


def _beam(v: Values, stretches: dict | None = None) -> ContinuousBeam:
    stretches = stretches or {}
    base = beam_preset(v.typed("preset")) if "preset" in v else None
    spans = v.si("spans")
    center = v.si("center_span")
    if spans is not None and center is not None:
        v.fail("center_span", "omitted when spans are given")
    if center is not None:
        a = v.si("span_ratio", 0.8)
        spans = [a * center, center, a * center]
    elif "span_ratio" in v:
        if base is None or len(base.span_lengths_m) != 3:
            v.fail("span_ratio", "used with center_span or a three-span preset")
        a = v.si("span_ratio")
        Lc = base.span_lengths_m[1]
        spans = [a * Lc, Lc, a * Lc]
    if spans is None:
        if base is None:
            v.require("spans", "or a preset")
        spans = list(base.span_lengths_m)
    if not isinstance(spans, list):
        spans = [spans]
    if "panels" in v:
        panels = _scalar_or_list(v.typed("panels"), len(spans))
        if len(panels) != len(spans):
            v.fail("panels", f"one integer or a list of {len(spans)} (one per span)")
    else:
        panels = list(base.panels_per_span) if base and len(base.panels_per_span) == len(spans) else [4] * len(spans)
    EI, I, E, w, mass = (v.si(k) for k in ("EI", "I", "E", "weight", "mass"))
    if "girder" in v:
        for k in ("EI", "I", "weight", "mass"):
            if k in v:
                v.fail("girder", f"not combined with {v.spelled(k)} (a girder gives I and the weight)")
        I_in4, w_k_ft = translated(v, bpr_section_properties, v.typed("girder"), v.typed("n_girders", 6))
        I, w = I_in4 * IN**4, w_k_ft * KIP / FT
    elif "n_girders" in v:
        v.fail("n_girders", "used with girder")
    if EI is None:
        if I is not None:
            EI = (E if E is not None else STEEL_MODULUS_PA) * I
        elif base is not None:
            EI = base.EI_N_m2
        else:
            v.require("EI", "or I_<unit> with E_<unit>, or girder, or a preset")
    elif I is not None or E is not None:
        v.fail("EI", f"not combined with {v.spelled('I' if I is not None else 'E')}")
    if mass is None:
        if w is not None:
            mass = [x / G for x in w] if isinstance(w, list) else w / G
        elif base is not None:
            mass = base.mass_per_length_kg_m
        else:
            v.require("weight", "or mass_kg_m, girder or a preset")
    elif w is not None:
        v.fail("mass", f"not combined with {v.spelled('weight')}")
    zeta = v.typed("damping_ratio", base.damping_ratio if base else 0.02)
    name = v.typed("name") or (
        base.name
        if base and "girder" not in v and spans == list(base.span_lengths_m)
        else "-".join(f"{L / FT:g}" for L in spans) + " ft"
    )
    n_spans = len(spans)
    for k, val in (("EI", EI), ("mass", mass)):
        if isinstance(val, list) and len(val) != n_spans:
            key = k if k in v else ("weight" if k == "mass" and "weight" in v else k)
            v.fail(key, f"one value, or a list of {n_spans} (one per span)")
    EI = tuple(EI) if isinstance(EI, list) else EI
    mass = tuple(mass) if isinstance(mass, list) else mass
    ks = v.si("support_stiffness")
    if ks is not None and len(ks) != n_spans + 1:
        v.fail("support_stiffness", f'a list of {n_spans + 1} (one per support, "inf" for a rigid one)')
    Lb = float(sum(spans))
    segments = _stretches(stretches.get("segments", ()), "segments", Lb)
    damage = _stretches(stretches.get("damage", ()), "damage", Lb)
    beam = translated(
        v,
        ContinuousBeam,
        tuple(spans),
        tuple(panels),
        EI,
        mass,
        zeta,
        name,
        segments,
        damage,
        tuple(ks) if ks is not None else (),
    )
    return shared_beam(beam)


def _stretch_values(raw, table: Table, where: Where) -> list:
    """The parsed entries of ``[[bridge.segments]]`` or ``[[bridge.damage]]`` (table
    ``bridge.segments.<i>``)."""
    name = table.name
    if not isinstance(raw, list):
        where.at("bridge").fail(name.split(".")[1], raw, "an array of tables ([[" + name + "]])")
    return [table.parse_once(r, where.at(f"{name}.{i}")) for i, r in enumerate(raw)]


def _stretches(entries: list, what: str, Lb: float) -> tuple:
    """The BeamSegments of parsed entries; refused (naming the key and value as typed): an end
    before its start or past the bridge, overlaps, neither or both of EI and EI_factor."""
    out = []
    for e in entries:
        lo, hi = e.require("from"), e.require("to")
        if hi <= lo:
            e.fail("to", f"beyond from ({e.spelled('from')} = {e.typed('from')})")
        if hi > Lb * (1 + 1e-12):
            e.fail("to", f"at most the bridge's length ({Lb:g} m)")
        if what == "segments":
            if "EI" in e and "EI_factor" in e:
                e.fail("EI_factor", f"not combined with {e.spelled('EI')}")
            if "EI" not in e:
                e.require("EI_factor", "or EI_<unit> (one of the two)")
            seg = translated(e, BeamSegment, lo, hi, e.si("EI"), e.si("EI_factor"), e.si("mass_factor", 1.0))
        else:
            seg = translated(e, BeamSegment, lo, hi, None, e.require("EI_factor"))
        out.append((seg, e))
    order = sorted(range(len(out)), key=lambda i: out[i][0].from_m)
    for i, j in zip(order, order[1:], strict=False):
        if out[j][0].from_m < out[i][0].to_m:
            e = out[j][1]
            prev = out[i][1]
            end = f"{prev.spelled('to')} = {prev.typed('to')}"
            e.fail("from", f"at least the end of {what} entry {i} ({end}): they may not overlap")
    return tuple(seg for seg, _ in out)


def _vehicle(v: Values, beam: ContinuousBeam) -> Vehicle:
    if "preset" not in v:
        v.require("preset", "one of " + ", ".join(repr(k) for k in VEHICLE_PRESETS) + "; the other keys override it")
    veh = vehicle_preset(v.typed("preset"))
    if v.typed("preset") == "sprung mass":
        if "mass" in v and "weight" in v:
            v.fail("mass", f"not combined with {v.spelled('weight')}")
        if "damping" in v and "tire_damping" in v:
            v.fail("damping", f"not combined with {v.spelled('tire_damping')} (the one damper)")
        mass = v.si("mass", SPRUNG_MASS["mass_kg"])
        veh = sprung_mass_vehicle(
            mass if "weight" not in v else v.si("weight") / G,
            v.si("stiffness", SPRUNG_MASS["stiffness_N_m"]),
            v.si("damping", SPRUNG_MASS["damping_N_s_m"]),
        )
    else:
        for k in ("mass", "stiffness", "damping"):
            if k in v:
                v.fail(k, "used with preset = 'sprung mass' only")
    n = veh.n_axles
    ch: dict[str, Any] = {}
    for name, attr in (("speed", "speed_m_s"), ("weight", "weight_N"), ("acceleration", "acceleration_m_s2")):
        if name in v:
            ch[attr] = v.si(name)
    if "axle_spacings" in v:
        ax = v.si("axle_spacings")
        ch["axle_spacings_m"] = tuple(ax if isinstance(ax, list) else [ax])
    for k in (
        "sprung_weight_ratios",
        "unsprung_weight_ratios",
        "dynamic_indices",
        "tire_frequencies_hz",
        "series_frequencies_hz",
        "interleaf_friction",
        "tire_damping",
        "suspension_damping",
    ):
        if k in v:
            size = n if k not in ("sprung_weight_ratios", "dynamic_indices") else len(getattr(veh, k))
            attr = k + "_N_s_m" if k.endswith("_damping") else k
            ch[attr] = tuple(_scalar_or_list(v.si(k), size))
    for k in ("a1", "a3", "a5", "name"):
        if k in v:
            ch[k] = v.typed(k)
    veh = translated(v, replace, veh, **ch)
    if "frequency_ratio" in v:
        # Tables 4.11 / 5.7: the tire frequency of the rear axles set to f_v = ratio x f_b,
        # the suspension locked (mu = inf); the front axle keeps its own data.
        if "interleaf_friction" in v:
            v.fail("interleaf_friction", "omitted with frequency_ratio (the suspension is locked, mu = inf)")
        fv = v.typed("frequency_ratio") * beam.fundamental_frequency_hz
        ft = list(veh.tire_frequencies_hz)
        fts = list(veh.series_frequencies_hz)
        for i in range(1 if n > 1 else 0, n):
            ft[i] = fv
            fts[i] = min(fts[i], 0.5 * fv)
        veh = translated(
            v,
            replace,
            veh,
            tire_frequencies_hz=tuple(ft),
            series_frequencies_hz=tuple(fts),
            interleaf_friction=(float("inf"),) * n,
        )
    return veh


def _initial(v: Values, vehicle: Vehicle) -> InitialConditions:
    initial = translated(v, InitialConditions, **{k: tuple(_scalar_or_list(v.si(k), 1)) for k in v})
    translated(v, initial.per_axle, vehicle.n_axles)  # checks the lengths
    translated(v, initial.vehicle_state, vehicle, fields={"initial_friction_ratio": "initial_friction_ratio"})
    return initial


def _surface(raw: dict, load, initial: InitialConditions, where: Where, parsed: Values | None = None):
    """The road of a [surface] table ``raw`` (its keys parsed, ``parsed``, unless given), checked
    against the load (a Vehicle or a Traffic) and the initial conditions: approach_<unit> with
    C_i, several vehicles (:func:`check_approach`).  Returns (surface, parsed keys)."""
    sv = SURFACE_TABLE.parse_once(raw, where.at("surface")) if parsed is None else parsed
    surface = _memo("surface", raw, compute=lambda: surface_from_values(sv))
    translated(sv, check_approach, surface, load, initial)
    return surface, sv


def build(d: dict, where: Where | None = None) -> ContinuousCase:
    """Validate the tables of a continuous case dict and build the case (no computing).

    Raises
    ------
    CaseError
        A bad key or value, named as typed: file, table, key, list index and value (for an
        entry of ``[[vehicles]]`` the table is ``vehicles.<i>``, its position from 0).
    """
    where = where or Where()
    try:
        several = check_vehicle_tables(d) == "vehicles"
    except InputError as e:
        raise CaseError(where.file, None, e.parameter, e.value, e.allowed) from None
    if several and "initial" in d:
        where.fail(
            "initial",
            d["initial"],
            "omitted with [[vehicles]] (each entry takes its own initial = {...})",
        )
    tables = [t for t in _PARSED_TABLES if not (several and t.name in ("vehicle", "initial"))]
    raws = {t.name: where.table_of(d, t.name) for t in tables}
    bridge_raw = raws["bridge"]
    stretches = {}
    if any(k in bridge_raw for k in _BRIDGE_ARRAYS):
        raws["bridge"] = {k: v for k, v in bridge_raw.items() if k not in _BRIDGE_ARRAYS}
        stretches = {
            name: _stretch_values(bridge_raw[name], t, where)
            for name, t in _BRIDGE_ARRAYS.items()
            if name in bridge_raw
        }
    vals = {t.name: t.parse_once(raws[t.name], where.at(t.name)) for t in tables}
    beam = _memo("beam", bridge_raw, compute=lambda: _beam(vals["bridge"], stretches))
    traffic = None
    if several:
        traffic, given_vehicles = _traffic(d["vehicles"], beam, where)
        vehicle, initial = traffic.entries[0].vehicle, traffic.entries[0].initial
    else:
        vehicle = _memo("vehicle", raws["vehicle"], beam, compute=lambda: _vehicle(vals["vehicle"], beam))
        initial = _memo("initial", raws["initial"], vehicle, compute=lambda: _initial(vals["initial"], vehicle))
    surface, _ = _surface(raws["surface"], traffic if several else vehicle, initial, where, vals["surface"])
    sv = vals["solver"]
    solver_kw = {k: sv.typed(k) for k in sv if k != "duration"}
    if "duration" in sv:
        solver_kw["duration_s"] = sv.si("duration")
    solver = translated(sv, SolverSettings, **solver_kw)
    model = translated(vals["model"], ModelOptions, **{k: vals["model"].typed(k) for k in vals["model"]})
    ov = vals["output"]
    output = translated(ov, OutputRequest, tuple(ov.si("sections_x_over_Lb", ())), tuple(ov.typed("quantities", ())))
    units = ov.typed("units", "us")
    # one vehicle: the Traffic its crossing will use (with its initial conditions, checked
    # above), so that the run finds it built
    load = traffic if several else as_traffic(vehicle, initial)
    try:
        steps = check_crossing(beam, load, solver, model)
    except InputError as e:
        if several and e.where is not None and _entry_index(e.where) is not None:
            raise given_vehicles[_entry_index(e.where)].translate(e) from None
        if e.parameter == "axles_feel_nodal_deflections":
            raise vals["model"].translate(e) from None
        if e.parameter == "acceleration_m_s2" and not several:
            raise vals["vehicle"].translate(e) from None
        raise vals["solver"].translate(e) from None
    given = []
    for name, v in vals.items():
        if several and name == "surface":  # the vehicles' keys where [vehicle]'s would be
            for k, gv in enumerate(given_vehicles):
                given.append((f"vehicle_{k + 1}", {n: g for n, g in gv.items()}))
                if len(gv.initial):
                    given.append((f"vehicle_{k + 1}_initial", dict(gv.initial)))
        if len(v):
            given.append((name, dict(v)))
        if name == "bridge":  # the entries of [[bridge.segments]] and [[bridge.damage]]
            for what, entries in stretches.items():
                for i, e in enumerate(entries):
                    given.append((f"bridge_{what}_{i}", dict(e)))
    return ContinuousCase(
        beam, vehicle, surface, initial, solver, output, model, steps, units, tuple(given), traffic=traffic
    )


class _EntryValues(Values):
    """The parsed keys of one entry of ``[[vehicles]]`` (table ``vehicles.<i>``), with its
    ``initial`` table's."""

    initial: Values


def _entry_index(where: str) -> int | None:
    """The position in [[vehicles]] of an error's ``where`` ("vehicle 2 (vehicles.1)")."""
    head, _, tail = str(where).partition("(vehicles.")
    idx = tail.rstrip(")")
    return int(idx) if head.startswith("vehicle ") and idx.isdigit() else None


def _traffic(entries: list, beam: ContinuousBeam, where: Where) -> tuple[Traffic, list]:
    """The Traffic of ``[[vehicles]]``: each entry's vehicle built by the [vehicle] builder, its
    initial conditions by the [initial] builder, then :func:`traffic_from_entries` (directions,
    entry times, initial lists against the axle counts; overlaps are checked with the crossing)."""
    vehicles, keys, parsed = [], [], []
    for i, raw in enumerate(entries):
        at = where.at(f"vehicles.{i}")
        if not isinstance(raw, dict):
            at.fail(None, raw, "a table of [vehicle] keys, entry_time_s, direction and initial = {...}")
        raw = dict(raw)
        ini_raw = raw.pop("initial", {})
        if not isinstance(ini_raw, dict):
            at.fail("initial", ini_raw, "a table of " + ", ".join(k.name for k in INITIAL.keys))
        v = _ENTRY.parse(raw, at)
        vv = Values(VEHICLE, at, {n: g for n, g in v.items() if n in _VEHICLE_KEY_NAMES})
        veh_raw = {k: x for k, x in raw.items() if not any(e.match(str(k)) is not None for e in ENTRY_KEYS)}
        vehicle = _memo("vehicle", veh_raw, beam, compute=lambda vv=vv: _vehicle(vv, beam))
        iv = INITIAL.parse(ini_raw, where.at(f"vehicles.{i}.initial"))
        initial = _memo("initial", ini_raw, vehicle, compute=lambda iv=iv, vehicle=vehicle: _initial(iv, vehicle))
        ev = _EntryValues(_ENTRY, at, dict(v.items()))
        ev.initial = iv
        vehicles.append(vehicle)
        keys.append({"entry_time_s": v.si("entry_time", 0.0), "direction": v.typed("direction", "forward")})
        keys[-1]["initial"] = initial
        parsed.append(ev)
    try:
        traffic = traffic_from_entries(vehicles, keys)
    except InputError as e:
        k = _entry_index(e.where) if e.where is not None else None
        if k is None:
            raise CaseError(where.file, "vehicles", e.parameter, e.value, e.allowed) from None
        raise parsed[k].translate(e) from None
    return traffic, parsed
