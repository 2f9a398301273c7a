"""Case-file tables of the plate engine (``engine = "plate"``).

Schema and a complete example: ``docs/plate_case.md``.  Tables: ``[bridge]`` and
``[vehicle]`` (dimensional, unit-suffixed keys, or ``preset``), or instead a
``[dimensionless]`` table of the report's parameters; ``[surface]``
(:func:`bridgevib.surface.surface_from_dict`), ``[solver]``, ``[output]``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from ..errors import InputError, check_choice, check_keys
from ..results import Result
from ..stepping import TimeSteps
from ..surface import SurfaceProfile, surface_from_dict
from ..units import FT, IN, KIP, MPH, parse_quantities, parse_quantity, quantity_keys
from .bridge import PlateBridge, bpr_bridge, five_girder_bridge
from .dimensionless import PlateParameters
from .simulate import check_crossing, simulate_plate
from .solver import PlateSolver
from .vehicle import TIRE_STIFFNESS_N_M, PlateVehicle

__all__ = [
    "PlateCase",
    "build",
    "BRIDGE_KEYS",
    "VEHICLE_KEYS",
    "DIMENSIONLESS_KEYS",
    "SOLVER_KEYS",
    "OUTPUT_KEYS",
    "BRIDGE_PRESETS",
    "VEHICLE_PRESETS",
]

_Q = quantity_keys
_MATERIAL_KEYS = (
    set(_Q("concrete_modulus", "modulus"))
    | set(_Q("steel_modulus", "modulus"))
    | set(_Q("steel_shear_modulus", "modulus"))
    | set(_Q("concrete_unit_weight", "weight_density"))
    | {"concrete_poisson"}
)
BRIDGE_KEYS = (
    {"preset", "name", "n_girders", "girder", "exterior_girder"}
    | set(_Q("span", "length"))
    | set(_Q("width", "length"))
    | set(_Q("girder_spacing", "length"))
    | set(_Q("slab_thickness", "length"))
    | set(_Q("interior_I", "second_moment"))
    | set(_Q("exterior_I", "second_moment"))
    | set(_Q("interior_weight", "force_per_length"))
    | set(_Q("exterior_weight", "force_per_length"))
    | set(_Q("interior_GJ", "flexural_rigidity"))
    | set(_Q("exterior_GJ", "flexural_rigidity"))
    | set(_Q("interior_J", "second_moment"))
    | set(_Q("exterior_J", "second_moment"))
    | _MATERIAL_KEYS
)
VEHICLE_KEYS = (
    {"preset", "name", "wheel_eta", "unsprung_ratio", "roll_inertia_ratio", "n_wheels"}
    | set(_Q("axle_load", "force"))
    | set(_Q("tire_stiffness", "stiffness"))
    | set(_Q("speed", "speed"))
    | set(_Q("wheel_positions", "length"))
)
DIMENSIONLESS_KEYS = {
    "n_girders",
    "c",
    "lambda",
    "lambda_exterior",
    "k",
    "k_exterior",
    "gamma",
    "gamma_exterior",
    "rho",
    "omega",
    "alpha",
    "nu",
    "kappa",
    "eta",
    "e",
    "m1",
}
SOLVER_KEYS = {"n_steps", "m0", "n0", "n1", "n2", "tolerance", "max_iterations", "auto_steps", "step_solution"}
OUTPUT_KEYS = {"section_x_over_L", "units"}

#: Bridge presets: name -> (description, extra keys allowed with it)
BRIDGE_PRESETS = {
    "BPR-28": (
        "B.P.R. 28 ft roadway, 4 girders, 7 in slab (Table 3.4); needs span_*; girder "
        "optional (Table 3.4's for the span)",
        {"span", "girder"},
    ),
    "BPR-44": (
        "B.P.R. 44 ft roadway, 6 girders, 7.5 in slab (Table 3.4); needs span_*; girder optional",
        {"span", "girder"},
    ),
    "five-girder-60ft": (
        "60 ft span, 8 ft spacing, 7.5 in slab (Tables 3.6-3.13); girder "
        "(default 36WF230) and width_* (24, 32 or 40 ft; default 32) optional",
        {"girder", "width"},
    ),
}
#: Vehicle presets: name -> axle load (kip); tire 6 kip/in per wheel, no unsprung weight.
VEHICLE_PRESETS = {"H15-44": 30.0, "HS20-44": 72.0}


def _has(d: dict, name: str, dim: str) -> bool:
    return any(k in d for k in _Q(name, dim))


def _num(d, key, where, default=None):
    if key not in d:
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(key, v, "a number", where)
    return float(v)


def _materials(d: dict, where: str) -> dict:
    kw = parse_quantities(
        d,
        {
            "concrete_modulus": ("modulus", "concrete_modulus_Pa"),
            "steel_modulus": ("modulus", "steel_modulus_Pa"),
            "steel_shear_modulus": ("modulus", "steel_shear_modulus_Pa"),
            "concrete_unit_weight": ("weight_density", "concrete_unit_weight_N_m3"),
        },
        where,
    )
    nu = _num(d, "concrete_poisson", where)
    if nu is not None:
        kw["concrete_poisson"] = nu
    return kw


def _build_bridge(d: dict, where: str = "[bridge]") -> PlateBridge:
    d = check_keys(d, BRIDGE_KEYS, where)
    name = str(d.get("name", ""))
    kw = _materials(d, where)
    preset = d.get("preset")
    if preset is not None:
        if preset not in BRIDGE_PRESETS:
            raise InputError("preset", preset, "one of " + ", ".join(repr(p) for p in BRIDGE_PRESETS), where)
        extra = BRIDGE_PRESETS[preset][1]
        ok = {"preset", "name"} | _MATERIAL_KEYS
        if "girder" in extra:
            ok.add("girder")
        for e in ("span", "width"):
            if e in extra:
                ok |= set(_Q(e, "length"))
        for k in d:
            if k not in ok:
                raise InputError(
                    k, d[k], f"not given with preset {preset!r} (allowed: " + ", ".join(sorted(ok)) + ")", where
                )
        girder = d.get("girder")
        if preset.startswith("BPR"):
            span, _ = parse_quantity(d, "span", "length", where)
            span_ft = span / FT
            if abs(span_ft - round(span_ft)) < 1e-9:
                span_ft = float(round(span_ft))
            try:
                return bpr_bridge(28 if preset == "BPR-28" else 44, span_ft, girder, **kw)
            except InputError as e:
                raise InputError(e.parameter, e.value, e.allowed, where) from None
        width, _ = parse_quantity(d, "width", "length", where, default=32.0 * FT, required=False)
        try:
            return five_girder_bridge(girder or "36WF230", width_ft=round(width / FT, 9), **kw)
        except InputError as e:
            raise InputError(e.parameter, e.value, e.allowed, where) from None
    span, _ = parse_quantity(d, "span", "length", where)
    h, _ = parse_quantity(d, "slab_thickness", "length", where)
    if "n_girders" not in d:
        raise InputError("n_girders", None, "given (1 to 15)", where)
    ng = d["n_girders"]
    if isinstance(ng, bool) or not isinstance(ng, int) or not 1 <= ng <= 15:
        raise InputError("n_girders", ng, "an integer in [1, 15]", where)
    sp, sp_key = parse_quantity(d, "girder_spacing", "length", where, required=False)
    width, w_key = parse_quantity(d, "width", "length", where, required=sp is None)
    if sp is not None:
        if ng < 2:
            raise InputError(sp_key, d[sp_key], "absent for a single girder", where)
        if not sp > 0:
            raise InputError(sp_key, d[sp_key], "> 0", where)
        if width is None:
            width = sp * (ng - 1)
        elif abs(width - sp * (ng - 1)) > 1e-9 * width:
            raise InputError(
                sp_key,
                d[sp_key],
                f"width / (n_girders - 1) = {width / (ng - 1) / FT:.6g} ft "
                f"({w_key} = {d[w_key]!r}, n_girders = {ng}): the exterior girders lie on the "
                f"slab edges",
                where,
            )
    gi = {}
    for which in ("interior", "exterior"):
        sec_key = "girder" if which == "interior" else "exterior_girder"
        if sec_key in d:
            if _has(d, f"{which}_I", "second_moment") or _has(d, f"{which}_weight", "force_per_length"):
                raise InputError(
                    sec_key,
                    d[sec_key],
                    f"given either as a section or as {which}_I_* and {which}_weight_*, not both",
                    where,
                )
            gi[f"{which}_section"] = d[sec_key]
        else:
            I, _ = parse_quantity(d, f"{which}_I", "second_moment", where, required=False)
            wt, _ = parse_quantity(d, f"{which}_weight", "force_per_length", where, required=False)
            if which == "interior" and (I is None or wt is None):
                raise InputError("girder", None, "a WF section name, or interior_I_* and interior_weight_*", where)
            if (I is None) != (wt is None):
                raise InputError(f"{which}_I", I, f"given together with {which}_weight_*", where)
            if I is not None:
                gi[f"{which}_I_m4"] = I
                gi[f"{which}_weight_N_m"] = wt
        GJ, _ = parse_quantity(d, f"{which}_GJ", "flexural_rigidity", where, required=False)
        if GJ is not None:
            gi[f"{which}_GJ_N_m2"] = GJ
        J, _ = parse_quantity(d, f"{which}_J", "second_moment", where, required=False)
        if J is not None:
            gi[f"{which}_J_m4"] = J
    try:
        return PlateBridge.from_dimensions(span, width, ng, h, name=name, **gi, **kw)
    except InputError as e:
        raise InputError(e.parameter, e.value, e.allowed, where) from None


def _build_vehicle(d: dict, bridge: PlateBridge, where: str = "[vehicle]") -> PlateVehicle:
    d = check_keys(d, VEHICLE_KEYS, where)
    preset = d.get("preset")
    if preset is not None and preset not in VEHICLE_PRESETS:
        raise InputError("preset", preset, "one of " + ", ".join(repr(p) for p in VEHICLE_PRESETS), where)
    W, _ = parse_quantity(
        d,
        "axle_load",
        "force",
        where,
        required=preset is None,
        default=VEHICLE_PRESETS[preset] * KIP if preset else None,
    )
    v, _ = parse_quantity(d, "speed", "speed", where)
    k, _ = parse_quantity(d, "tire_stiffness", "stiffness", where, required=False, default=TIRE_STIFFNESS_N_M)
    has_pos = _has(d, "wheel_positions", "length")
    if has_pos == ("wheel_eta" in d):
        raise InputError(
            "wheel_positions",
            None,
            "given once: wheel_positions_<unit> (from beam 1, the left slab edge) or wheel_eta (y/b)",
            where,
        )
    if has_pos:
        pos, key = parse_quantity(d, "wheel_positions", "length", where)
        pos = pos if isinstance(pos, list) else [pos]
        b = bridge.width_m
        for p in pos:
            if not 0.0 <= p <= b * (1 + 1e-12):
                raise InputError(key, d[key], f"positions on the deck, from 0 to the slab width {b:.6g} m", where)
        eta = tuple(min(p / b, 1.0) for p in pos)
    else:
        e = d["wheel_eta"]
        eta = tuple(e) if isinstance(e, (list, tuple)) else (e,)
    if "n_wheels" in d and d["n_wheels"] != len(eta):
        raise InputError("n_wheels", d["n_wheels"], f"equal to the number of wheel positions ({len(eta)})", where)
    try:
        return PlateVehicle(
            axle_load_N=W,
            speed_m_s=v,
            wheel_eta=eta,
            tire_stiffness_N_m=k,
            unsprung_ratio=d.get("unsprung_ratio", 0.0),
            roll_inertia_ratio=d.get("roll_inertia_ratio", 0.5),
            name=str(d.get("name", preset or "")),
        )
    except InputError as e:
        raise InputError(e.parameter, e.value, e.allowed, where) from None


def _build_dimensionless(d: dict, where: str = "[dimensionless]") -> PlateParameters:
    d = check_keys(d, DIMENSIONLESS_KEYS, where)
    required = ["n_girders", "c", "lambda", "k", "gamma", "rho", "omega", "alpha", "nu", "kappa", "eta"]
    for k in required:
        if k not in d:
            raise InputError(k, None, "given", where)
    kw = {("lam" if k == "lambda" else "lam_exterior" if k == "lambda_exterior" else k): v for k, v in d.items()}
    for k in ("eta", "e"):
        if k in kw and not isinstance(kw[k], (list, tuple)):
            kw[k] = (kw[k],)
    try:
        return PlateParameters(**kw)
    except InputError as e:
        raise InputError("lambda" if e.parameter == "lam" else e.parameter, e.value, e.allowed, where) from None
    except TypeError as e:
        raise InputError("dimensionless", d, f"valid parameters ({e})", where) from None


@dataclass(frozen=True)
class PlateCase:
    """A validated plate case, ready to run (:meth:`run`, :meth:`parameters`)."""

    bridge: PlateBridge
    vehicle: PlateVehicle
    surface: SurfaceProfile | tuple
    solver: PlateSolver
    steps: TimeSteps  # decided once, by check_crossing, when the case is built
    dimensionless: PlateParameters | None = None
    units: str = "us"
    name: str = ""
    engine: str = "plate"

    def run(self, raise_on_failure: bool = True) -> Result:
        """Simulate the crossing; with ``raise_on_failure=False`` a failed step gives a Result
        with status 1 and the message instead of a ConvergenceError."""
        if self.dimensionless is not None:
            return simulate_plate(
                self.dimensionless, solver=self.solver, steps=self.steps, raise_on_failure=raise_on_failure
            )
        return simulate_plate(
            self.bridge, self.vehicle, self.surface, self.solver, steps=self.steps, raise_on_failure=raise_on_failure
        )

    def parameters(self) -> dict:
        """Flat canonical inputs (SI; the unit in every key), JSON-serialisable scalars."""
        b, v, s = self.bridge, self.vehicle, self.solver
        p: dict[str, Any] = {
            "engine": "plate",
            "name": self.name,
            "bridge_name": b.name,
            "input_form": "dimensionless" if self.dimensionless is not None else "dimensional",
        }
        for k, val in b.to_dict().items():
            p[f"bridge_{k}"] = val
        p["bridge_girder_spacing_m"] = b.spacing_m
        p["bridge_weight_N"] = b.weight_N
        p["bridge_beam_frequency_Hz"] = b.beam_frequency_Hz
        p["vehicle_name"] = v.name
        p["vehicle_axle_load_N"] = v.axle_load_N
        p["vehicle_speed_m_s"] = v.speed_m_s
        p["vehicle_n_wheels"] = v.n_wheels
        p["vehicle_wheel_eta"] = ",".join(f"{e:.9g}" for e in v.wheel_eta)
        p["vehicle_wheel_positions_m"] = ",".join(f"{e * b.width_m:.9g}" for e in v.wheel_eta)
        p["vehicle_tire_stiffness_N_m"] = v.tire_stiffness_N_m
        p["vehicle_unsprung_ratio"] = v.unsprung_ratio
        p["vehicle_roll_inertia_ratio"] = v.roll_inertia_ratio
        p["vehicle_frequency_Hz"] = v.frequency_Hz
        dp = self.dimensionless or PlateParameters.from_dimensional(b, v)
        for k in (
            "c",
            "lam",
            "lam_exterior",
            "k",
            "k_exterior",
            "gamma",
            "gamma_exterior",
            "rho",
            "omega",
            "alpha",
            "nu",
            "kappa",
            "m1",
        ):
            p[f"dimensionless_{k.replace('lam', 'lambda')}"] = getattr(dp, k)
        p["dimensionless_e"] = ",".join(f"{e:.9g}" for e in dp.e)
        # the same names as the continuous engine, for analyses across both engines
        p["speed_parameter_alpha"] = dp.alpha
        p["weight_ratio"] = dp.nu
        p["vehicle_speed_mph"] = v.speed_m_s / MPH
        surfs = self.surface if isinstance(self.surface, tuple) else (self.surface,)
        sd = surfs[0].to_dict()
        p["surface_type"] = sd.pop("type")
        for k, val in sd.items():
            p[f"surface_{k}"] = val if not isinstance(val, list) else ",".join(f"{x:.9g}" for x in val)
        if "amplitude_m" in sd:
            p["surface_amplitude_in"] = round(sd["amplitude_m"] / IN, 12)
        if len(surfs) > 1:
            p["surface_per_wheel_json"] = json.dumps([x.to_dict() for x in surfs])
        for k in (
            "n_steps",
            "m0",
            "n0",
            "n1",
            "n2",
            "tolerance",
            "max_iterations",
            "auto_steps",
            "section_x_over_L",
            "step_solution",
        ):
            p[f"solver_{k}"] = getattr(s, k)
        return p


def build(d: dict, where: str = "case") -> PlateCase:
    """Validate the tables of a plate case dict and build the case (no computing).

    Raises
    ------
    InputError
        An unknown or misspelled key (naming it and its table), a missing key, or a bad value.
    """
    if not isinstance(d, dict):
        raise InputError("case", type(d).__name__, "a table (dict)", where)
    if "initial" in d:
        raise InputError("initial", d["initial"], "absent: the plate engine starts from static equilibrium", where)
    sol = check_keys(d.get("solver", {}), SOLVER_KEYS, "[solver]")
    out = check_keys(d.get("output", {}), OUTPUT_KEYS, "[output]")
    units = check_choice("units", out.get("units", "us"), ["us", "si"])
    sx = _num(out, "section_x_over_L", "[output]", 0.5)
    try:
        solver = PlateSolver(section_x_over_L=sx, **sol)
    except InputError as e:
        raise InputError(
            e.parameter, e.value, e.allowed, "[output]" if e.parameter == "section_x_over_L" else "[solver]"
        ) from None
    except TypeError as e:
        raise InputError("solver", sol, f"valid solver keys ({e})", "[solver]") from None
    name = str(d.get("name", ""))
    if "dimensionless" in d:
        for t in ("bridge", "vehicle", "surface"):
            if t in d:
                raise InputError(
                    t, d[t], "absent when a [dimensionless] table is given (its roughness is e and m1)", where
                )
        dp = _build_dimensionless(d["dimensionless"])
        bridge, vehicle, surface, _ = dp.to_dimensional()
    else:
        for t in ("bridge", "vehicle"):
            if t not in d:
                raise InputError(t, None, f"a [{t}] table (or a [dimensionless] table)", where)
        bridge = _build_bridge(d["bridge"])
        vehicle = _build_vehicle(d["vehicle"], bridge)
        surface = surface_from_dict(dict(d.get("surface", {"type": "level"})))
        dp = None
    try:
        steps = check_crossing(bridge, vehicle, solver)
    except InputError as e:
        raise type(e)(e.parameter, e.value, e.allowed, "[solver]") from None
    return PlateCase(bridge, vehicle, surface, solver, steps, dp, units, name)
