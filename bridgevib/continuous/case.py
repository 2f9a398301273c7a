"""Case-file tables of the continuous engine (``engine = "continuous"``).

See the README's "Case files" section for the schema and a complete example.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import InputError, check_choice, check_int, check_keys, check_positive, check_range
from ..results import Result
from ..sections import STEEL_MODULUS_PA
from ..stepping import TimeSteps
from ..surface import SurfaceProfile, surface_from_dict
from ..units import FT, IN, KIP, MPH, G, parse_quantities, parse_quantity, quantity_keys
from .beam import BEAM_PRESETS, ContinuousBeam, beam_preset, bpr_section_properties, shared_beam
from .initial import InitialConditions
from .model import ModelOptions
from .simulate import OutputRequest, check_crossing, simulate_continuous
from .solver import SolverSettings
from .vehicle import VEHICLE_PRESETS, Vehicle, vehicle_preset

__all__ = ["ContinuousCase", "build", "BRIDGE_KEYS", "VEHICLE_KEYS"]

BRIDGE_KEYS = (
    {"preset", "panels", "girder", "n_girders", "span_ratio", "damping_ratio", "name"}
    | set(quantity_keys("spans", "length"))
    | set(quantity_keys("center_span", "length"))
    | set(quantity_keys("I", "second_moment"))
    | set(quantity_keys("E", "modulus"))
    | set(quantity_keys("EI", "flexural_rigidity"))
    | set(quantity_keys("weight", "force_per_length"))
    | set(quantity_keys("mass", "mass_per_length"))
)
VEHICLE_KEYS = (
    {
        "preset",
        "n_axles",
        "sprung_weight_ratios",
        "unsprung_weight_ratios",
        "dynamic_indices",
        "a1",
        "a3",
        "a5",
        "tire_frequencies_hz",
        "series_frequencies_hz",
        "interleaf_friction",
        "frequency_ratio",
        "name",
    }
    | set(quantity_keys("speed", "speed"))
    | set(quantity_keys("weight", "force"))
    | set(quantity_keys("axle_spacings", "length"))
)
INITIAL_KEYS = {"C", "theta_deg", "initial_friction_ratio"}
SOLVER_KEYS = {"n_steps", "tolerance", "max_iterations", "auto_steps", "step_solution"}
MODEL_KEYS = {"axles_feel_nodal_deflections"}
OUTPUT_KEYS = {"sections_x_over_Lb", "units"}


def _inf(v):
    if isinstance(v, str) and v.lower() in ("inf", "infinity"):
        return float("inf")
    return v


def _list(v, n=None):
    if isinstance(v, (list, tuple)):
        return [_inf(x) for x in v]
    return [_inf(v)] * (n or 1)


def _build_beam(d: dict) -> ContinuousBeam:
    where = "[bridge]"
    check_keys(d, BRIDGE_KEYS, where)
    base = None
    if "preset" in d:
        if d["preset"] not in BEAM_PRESETS:
            raise InputError("preset", d["preset"], "one of " + ", ".join(repr(k) for k in BEAM_PRESETS), where)
        base = beam_preset(d["preset"])
    spans, _ = parse_quantity(d, "spans", "length", where, required=False)
    center, _ = parse_quantity(d, "center_span", "length", where, required=False)
    if spans is not None and center is not None:
        raise InputError("center_span", center, "omitted when spans are given", where)
    if center is not None:
        a = check_range("span_ratio", d.get("span_ratio", 0.8), 0.0, 10.0, lo_open=True)
        spans = [a * center, center, a * center]
    elif "span_ratio" in d:
        if base is None or len(base.span_lengths_m) != 3:
            raise InputError("span_ratio", d["span_ratio"], "used with center_span or a three-span preset", where)
        a = check_range("span_ratio", d["span_ratio"], 0.0, 10.0, lo_open=True)
        Lc = base.span_lengths_m[1]
        spans = [a * Lc, Lc, a * Lc]
    if spans is None:
        if base is None:
            raise InputError("spans", None, "given (spans_ft or spans_m, or a preset)", where)
        spans = list(base.span_lengths_m)
    if not isinstance(spans, list):
        spans = [spans]
    panels = d.get("panels", list(base.panels_per_span) if base and len(base.panels_per_span) == len(spans) else 4)
    panels = _list(panels, len(spans))
    if len(panels) != len(spans):
        raise InputError("panels", panels, f"one integer or a list of {len(spans)} (one per span)", where)
    for p in panels:
        check_int("panels", p, lo=1, hi=500)
    # section properties
    EI, _ = parse_quantity(d, "EI", "flexural_rigidity", where, required=False)
    I, _ = parse_quantity(d, "I", "second_moment", where, required=False)
    E, _ = parse_quantity(d, "E", "modulus", where, required=False)
    w, _ = parse_quantity(d, "weight", "force_per_length", where, required=False)
    mass, _ = parse_quantity(d, "mass", "mass_per_length", where, required=False)
    if "girder" in d:
        if EI is not None or I is not None or w is not None or mass is not None:
            raise InputError("girder", d["girder"], "not combined with EI, I, weight or mass", where)
        ng = check_int("n_girders", d.get("n_girders", 6), lo=1, hi=30)
        I_in4, w_k_ft = bpr_section_properties(d["girder"], ng)
        I, w = I_in4 * IN**4, w_k_ft * KIP / FT
    if EI is None:
        if I is not None:
            EI = (E if E is not None else STEEL_MODULUS_PA) * I
        elif base is not None:
            EI = base.EI_N_m2
        else:
            raise InputError("EI", None, "given (EI_*, or I_* with E_*, or girder, or a preset)", where)
    elif I is not None or E is not None:
        raise InputError("EI", EI, "not combined with I or E", where)
    if mass is None:
        if w is not None:
            mass = w / G
        elif base is not None:
            mass = base.mass_per_length_kg_m
        else:
            raise InputError("weight", None, "given (weight_k_per_ft, mass_kg_m, girder or a preset)", where)
    elif w is not None:
        raise InputError("mass", mass, "not combined with weight", where)
    zeta = d.get("damping_ratio", base.damping_ratio if base else 0.02)
    name = d.get("name") or (
        base.name
        if base and "girder" not in d and spans == list(base.span_lengths_m)
        else "-".join(f"{L / FT:g}" for L in spans) + " ft"
    )
    return shared_beam(ContinuousBeam(tuple(spans), tuple(panels), EI, mass, zeta, name))


def _build_vehicle(d: dict, beam: ContinuousBeam) -> Vehicle:
    where = "[vehicle]"
    check_keys(d, VEHICLE_KEYS, where)
    if "preset" not in d:
        raise InputError(
            "preset",
            None,
            "given (one of " + ", ".join(repr(k) for k in VEHICLE_PRESETS) + "); other keys override it",
            where,
        )
    if d["preset"] not in VEHICLE_PRESETS:
        raise InputError("preset", d["preset"], "one of " + ", ".join(repr(k) for k in VEHICLE_PRESETS), where)
    v = vehicle_preset(d["preset"])
    ch: dict[str, Any] = parse_quantities(
        d,
        {
            "speed": ("speed", "speed_m_s"),
            "weight": ("force", "weight_N"),
            "axle_spacings": ("length", "axle_spacings_m"),
        },
        where,
    )
    if "axle_spacings_m" in ch:
        ax = ch["axle_spacings_m"]
        ch["axle_spacings_m"] = tuple(ax if isinstance(ax, list) else [ax])
    n = v.n_axles
    for k in (
        "sprung_weight_ratios",
        "unsprung_weight_ratios",
        "dynamic_indices",
        "tire_frequencies_hz",
        "series_frequencies_hz",
        "interleaf_friction",
    ):
        if k in d:
            vals = d[k]
            size = n if k not in ("sprung_weight_ratios", "dynamic_indices") else len(getattr(v, k))
            ch[k] = tuple(_list(vals, size))
    for k in ("a1", "a3", "a5", "name"):
        if k in d:
            ch[k] = d[k]
    try:
        v = replace(v, **ch)
    except TypeError as e:  # pragma: no cover
        raise InputError("vehicle", ch, str(e), where) from None
    if "frequency_ratio" in d:
        # Tables 4.11 / 5.7: the tire frequency of the rear axles set to f_v = ratio x f_b,
        # the suspension locked (mu = inf); the front axle keeps its own data.
        r = check_positive("frequency_ratio", d["frequency_ratio"])
        fv = r * beam.fundamental_frequency_hz
        ft = list(v.tire_frequencies_hz)
        fts = list(v.series_frequencies_hz)
        for i in range(1 if n > 1 else 0, n):
            ft[i] = fv
            fts[i] = min(fts[i], 0.5 * fv)
        if "interleaf_friction" in d:
            raise InputError(
                "interleaf_friction",
                d["interleaf_friction"],
                "omitted with frequency_ratio (the suspension is locked, mu = inf)",
                where,
            )
        v = replace(
            v, tire_frequencies_hz=tuple(ft), series_frequencies_hz=tuple(fts), interleaf_friction=(float("inf"),) * n
        )
    return v


@dataclass(frozen=True)
class ContinuousCase:
    """A validated continuous-bridge case, ready to run."""

    beam: ContinuousBeam
    vehicle: Vehicle
    surface: SurfaceProfile
    initial: InitialConditions
    solver: SolverSettings
    output: OutputRequest
    model: ModelOptions
    steps: TimeSteps  # decided once, by check_crossing, when the case is built
    units: str = "us"
    engine: str = "continuous"

    def run(self, raise_on_failure: bool = True) -> Result:
        return simulate_continuous(
            self.beam,
            self.vehicle,
            self.surface,
            self.initial,
            self.solver,
            self.output,
            self.model,
            self.steps,
            raise_on_failure=raise_on_failure,
        )

    def parameters(self) -> dict:
        """Flat canonical inputs; every key carries its unit."""
        b, v = self.beam, self.vehicle
        p: dict[str, Any] = {
            "engine": "continuous",
            "bridge_name": b.name,
            "bridge_n_spans": len(b.span_lengths_m),
            "bridge_length_m": b.length_m,
            "bridge_spans_m": ",".join(f"{L:.6g}" for L in b.span_lengths_m),
            "bridge_spans_ft": ",".join(f"{L / FT:.6g}" for L in b.span_lengths_m),
            "bridge_panels": ",".join(str(n) for n in b.panels_per_span),
            "bridge_EI_N_m2": b.EI_N_m2,
            "bridge_mass_per_length_kg_m": b.mass_per_length_kg_m,
            "bridge_weight_N": b.mass_per_length_kg_m * G * b.length_m,
            "bridge_damping_ratio": b.damping_ratio,
            "bridge_fundamental_frequency_hz": b.fundamental_frequency_hz,
            "vehicle_name": v.name,
            "vehicle_n_axles": v.n_axles,
            "vehicle_weight_N": v.weight_N,
            "vehicle_speed_m_s": v.speed_m_s,
            "vehicle_speed_mph": v.speed_m_s / MPH,
            "vehicle_axle_spacings_m": ",".join(f"{s:.6g}" for s in v.axle_spacings_m),
            "vehicle_tire_frequencies_hz": ",".join(f"{f:.6g}" for f in v.tire_frequencies_hz),
            "vehicle_series_frequencies_hz": ",".join(f"{f:.6g}" for f in v.series_frequencies_hz),
            "vehicle_interleaf_friction": ",".join(f"{f:.6g}" for f in v.interleaf_friction),
            "weight_ratio": v.weight_N / (b.mass_per_length_kg_m * G * b.length_m),
        }
        sd = self.surface.to_dict()
        p["surface_type"] = sd.pop("type")
        for k, val in sd.items():
            p[f"surface_{k}"] = val if not isinstance(val, list) else ",".join(f"{x:.6g}" for x in val)
        if p["surface_type"] == "half_sine":
            p["surface_amplitude_in"] = round(sd["amplitude_m"] / IN, 12)
        C, th, mu0 = self.initial.per_axle(v.n_axles)
        p["initial_C"] = ",".join(f"{c:g}" for c in C)
        p["initial_theta_deg"] = ",".join(f"{np.rad2deg(t):g}" for t in th)
        p["initial_friction_ratio"] = ",".join(f"{m:g}" for m in mu0)
        p["solver_n_steps"] = self.solver.n_steps
        p["solver_tolerance"] = self.solver.tolerance
        p["solver_max_iterations"] = self.solver.max_iterations
        p["solver_auto_steps"] = self.solver.auto_steps
        p["model_axles_feel_nodal_deflections"] = self.model.axles_feel_nodal_deflections
        p["solver_step_solution"] = self.solver.step_solution
        # speed parameter of Chapter VI: alpha = v T_b / 2L, L = longest span
        p["speed_parameter_alpha"] = v.speed_m_s / b.fundamental_frequency_hz / (2 * max(b.span_lengths_m))
        return p


def _in_table(where: str, fn, *args):
    """Run a builder; an InputError that does not say where it arose gets the table's name."""
    try:
        return fn(*args)
    except InputError as e:
        if e.where is None:
            raise type(e)(e.parameter, e.value, e.allowed, where) from None
        raise


def _build_initial(ini: dict, vehicle) -> InitialConditions:
    check_keys(ini, INITIAL_KEYS, "[initial]")
    initial = InitialConditions(**{k: tuple(_list(v)) for k, v in ini.items()})
    initial.per_axle(vehicle.n_axles)  # checks the lengths
    initial.vehicle_state(vehicle)  # checks the friction bounds
    return initial


def _build_model(m: dict) -> ModelOptions:
    check_keys(m, MODEL_KEYS, "[model]")
    return ModelOptions(**m)


def _build_solver(sol: dict) -> SolverSettings:
    check_keys(sol, SOLVER_KEYS, "[solver]")
    return SolverSettings(**sol)


def build(d: dict, where: str = "case") -> ContinuousCase:
    """Validate the tables of a continuous case dict and build the case (no computing)."""
    beam = _in_table("[bridge]", _build_beam, dict(d.get("bridge", {})))
    vehicle = _in_table("[vehicle]", _build_vehicle, dict(d.get("vehicle", {})), beam)
    surface = _in_table("[surface]", surface_from_dict, dict(d.get("surface", {"type": "level"})))
    initial = _in_table("[initial]", _build_initial, dict(d.get("initial", {})), vehicle)
    solver = _in_table("[solver]", _build_solver, dict(d.get("solver", {})))
    out = dict(d.get("output", {}))
    check_keys(out, OUTPUT_KEYS, "[output]")
    units = check_choice("units", out.pop("units", "us"), ["us", "si"])
    output = OutputRequest(tuple(out.get("sections_x_over_Lb", ())))
    model = _in_table("[model]", _build_model, dict(d.get("model", {})))
    try:
        steps = check_crossing(beam, vehicle, solver, model)
    except InputError as e:
        where = "[model]" if e.parameter in MODEL_KEYS else "[solver]"
        raise type(e)(e.parameter, e.value, e.allowed, where) from None
    return ContinuousCase(beam, vehicle, surface, initial, solver, output, model, steps, units)
