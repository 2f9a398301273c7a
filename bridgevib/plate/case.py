"""Case-file tables of the plate engine (``engine = "plate"``).

The tables are described once, declaratively (:data:`TABLES`, :mod:`bridgevib.schema`):
``[bridge]`` and ``[vehicle]`` (dimensional, unit-suffixed keys, or a ``preset``), or instead a
``[dimensionless]`` table of the report's parameters; ``[surface]``, ``[solver]``,
``[output]``.  The parser, the unit conversion, the errors (file, table, key and value as
typed) and the documentation (docs/case_files.md) come from that description; a complete
example is in docs/plate_case.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from .._memo import Memo
from ..errors import InputError
from ..results import OutputRequest, Result
from ..schema import Key, Table, Values, Where, finite, nonnegative, positive, translated, typed_parameters, within
from ..sections import section
from ..stepping import TimeSteps
from ..surface import SURFACE_TABLE, SurfaceProfile, surface_from_values
from ..units import FT, IN, KIP, MPH
from .bridge import PlateBridge, bpr_bridge, five_girder_bridge
from .dimensionless import PlateParameters
from .simulate import QUANTITIES, check_crossing, simulate_plate
from .solver import PlateSolver
from .vehicle import TIRE_STIFFNESS_N_M, PlateVehicle

__all__ = ["PlateCase", "build", "TABLES", "BRIDGE_PRESETS", "VEHICLE_PRESETS"]

#: Bridge presets: name -> (description, the keys allowed with it besides preset, name and materials)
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

_MATERIALS = ("concrete_modulus", "steel_modulus", "steel_shear_modulus", "concrete_unit_weight", "concrete_poisson")

# ----------------------------------------------------------------------- the tables
BRIDGE = Table(
    "bridge",
    (
        Key(
            "preset",
            "a bridge of the report: " + "; ".join(f"{k}: {v[0]}" for k, v in BRIDGE_PRESETS.items()),
            type="text",
            choices=tuple(BRIDGE_PRESETS),
        ),
        Key("name", "a label", type="text"),
        Key("span", "span", dimension="length", check=positive(), field="PlateBridge.span_m", symbol="L"),
        Key(
            "width",
            "slab width between the exterior girders",
            dimension="length",
            check=positive(),
            field="PlateBridge.width_m",
            symbol="b",
        ),
        Key(
            "n_girders",
            "girders, uniformly spaced b / p",
            type="integer",
            check=PlateBridge.BOUNDS["n_girders"],
            field="PlateBridge.n_girders",
            symbol="p + 1",
        ),
        Key(
            "girder_spacing",
            "girder spacing (instead of, or agreeing with, the width)",
            dimension="length",
            check=positive(),
            symbol="b / p",
        ),
        Key("slab_thickness", "slab thickness", dimension="length", check=positive(), symbol="h"),
        Key("girder", "WF section of the (interior) girders", type="text"),
        Key(
            "exterior_girder",
            "WF section of the exterior girders (default: as the interior)",
            type="text",
        ),
        Key(
            "interior_I",
            "moment of inertia of an interior girder (instead of girder)",
            dimension="second_moment",
            check=positive(),
            field="interior_I_m4",
            symbol="I_b",
        ),
        Key(
            "exterior_I",
            "moment of inertia of an exterior girder",
            dimension="second_moment",
            check=positive(),
            field="exterior_I_m4",
        ),
        Key(
            "interior_weight",
            "weight per length of an interior girder",
            dimension="force_per_length",
            check=positive(),
            field="interior_weight_N_m",
        ),
        Key(
            "exterior_weight",
            "weight per length of an exterior girder",
            dimension="force_per_length",
            check=positive(),
            field="exterior_weight_N_m",
        ),
        Key(
            "interior_GJ",
            "torsional rigidity of an interior girder",
            dimension="flexural_rigidity",
            check=nonnegative(),
            default="0",
            field="interior_GJ_N_m2",
            symbol="(G_b J_b)_i",
        ),
        Key(
            "exterior_GJ",
            "torsional rigidity of an exterior girder",
            dimension="flexural_rigidity",
            check=nonnegative(),
            field="exterior_GJ_N_m2",
        ),
        Key(
            "interior_J",
            "St-Venant torsion constant of an interior girder (GJ = G_b J)",
            dimension="second_moment",
            check=nonnegative(),
            field="interior_J_m4",
        ),
        Key(
            "exterior_J",
            "St-Venant torsion constant of an exterior girder",
            dimension="second_moment",
            check=nonnegative(),
            field="exterior_J_m4",
        ),
        Key(
            "concrete_modulus",
            "slab's Young's modulus",
            dimension="modulus",
            check=positive(),
            default="4350 ksi",
            field="concrete_modulus_Pa",
            symbol="E_c",
        ),
        Key(
            "steel_modulus",
            "girders' Young's modulus",
            dimension="modulus",
            check=positive(),
            default="29 000 ksi",
            field="steel_modulus_Pa",
            symbol="E_b",
        ),
        Key(
            "steel_shear_modulus",
            "girders' shear modulus (with J)",
            dimension="modulus",
            check=positive(),
            default="11 200 ksi",
            field="steel_shear_modulus_Pa",
            symbol="G_b",
        ),
        Key(
            "concrete_unit_weight",
            "slab's unit weight",
            dimension="weight_density",
            check=positive(),
            default="150 pcf",
            field="concrete_unit_weight_N_m3",
        ),
        Key(
            "concrete_poisson",
            "slab's Poisson ratio",
            check=PlateBridge.BOUNDS["concrete_poisson"],
            default="0.15",
            field="concrete_poisson",
            symbol="nu",
        ),
    ),
    doc="The simple-span slab on girders (report section 2.2); or give a [dimensionless] table instead.",
)

VEHICLE = Table(
    "vehicle",
    (
        Key(
            "preset",
            "a single axle of the report: H15-44 (30 kip) or HS20-44 (72 kip)",
            type="text",
            choices=tuple(VEHICLE_PRESETS),
        ),
        Key("name", "a label", type="text"),
        Key(
            "axle_load",
            "total weight W = (M + 2 m) g",
            dimension="force",
            check=positive(),
            default="the preset's",
            field="PlateVehicle.axle_load_N",
            symbol="W",
        ),
        Key(
            "speed",
            "speed (with an acceleration, at the entry)",
            dimension="speed",
            check=positive(),
            field="PlateVehicle.speed_m_s",
            symbol="v",
        ),
        Key(
            "tire_stiffness",
            "tire spring of each wheel",
            dimension="stiffness",
            check=positive(),
            default="6 kip/in",
            field="PlateVehicle.tire_stiffness_N_m",
            symbol="k",
        ),
        Key(
            "tire_damping",
            "viscous damper in parallel with each wheel's tire spring",
            dimension="damping",
            check=nonnegative(),
            default="0",
            field="PlateVehicle.tire_damping_N_s_m",
            symbol="c",
        ),
        Key(
            "acceleration",
            "constant acceleration over the crossing, negative brakes (speed is then the entry speed; "
            "the longitudinal force is not modelled)",
            dimension="acceleration",
            check=finite(),
            default="0",
            field="PlateVehicle.acceleration_m_s2",
            symbol="a",
        ),
        Key(
            "wheel_positions",
            "wheel positions across the deck from beam 1 (the left slab edge)",
            dimension="length",
            many=None,
            check=nonnegative(),
            symbol="y_j",
        ),
        Key(
            "wheel_eta",
            "wheel positions as y / b (instead of wheel_positions)",
            many=None,
            check=PlateVehicle.BOUNDS["wheel_eta"],
            field="PlateVehicle.wheel_eta",
            symbol="eta_j",
        ),
        Key("n_wheels", "1 or 2 (equal to the number of positions)", type="integer", check=within(1, 2)),
        Key(
            "unsprung_ratio",
            "unsprung over total weight",
            check=PlateVehicle.BOUNDS["unsprung_ratio"],
            default="0",
            field="PlateVehicle.unsprung_ratio",
            symbol="omega",
        ),
        Key(
            "roll_inertia_ratio",
            "J / (M b1^2)",
            check=positive(),
            default="0.5",
            field="PlateVehicle.roll_inertia_ratio",
            symbol="rho",
        ),
    ),
    doc="The single axle of Fig. 2.2: a sprung mass with bounce and roll on one or two wheels.",
)

DIMENSIONLESS = Table(
    "dimensionless",
    (
        Key("n_girders", "girders", type="integer", check=PlateParameters.BOUNDS["n_girders"], symbol="p + 1"),
        Key("c", "b / L", check=positive(), symbol="c"),
        Key("lambda", "girder over slab rigidity, (E_b I_b)_i / (D b)", check=positive(), field="lam", symbol="lambda"),
        Key("lambda_exterior", "the same for the exterior girders", check=positive(), field="lam_exterior"),
        Key("k", "(G_b J_b)_i / (D b)", check=nonnegative(), symbol="k"),
        Key("k_exterior", "the same for the exterior girders", check=nonnegative()),
        Key("gamma", "weight of a girder over the bridge's", check=nonnegative(), symbol="gamma"),
        Key("gamma_exterior", "the same for the exterior girders", check=nonnegative()),
        Key("rho", "J / (M b1^2)", check=positive(), symbol="rho"),
        Key("omega", "unsprung over total vehicle weight", check=PlateParameters.BOUNDS["omega"], symbol="omega"),
        Key("alpha", "speed parameter v T_b / (2 L)", check=positive(), symbol="alpha"),
        Key("nu", "vehicle over bridge weight (printed mu in Table 3.1)", check=positive(), symbol="nu"),
        Key("kappa", "(f_v / f_b)^2", check=positive(), symbol="kappa"),
        Key("eta", "wheel positions y / b", many=None, check=PlateParameters.BOUNDS["eta"], symbol="eta_j"),
        Key(
            "e", "roughness amplitudes of w0 e_j sin(m1 pi xi), positive down", many=None, check=finite(), symbol="e_j"
        ),
        Key(
            "m1",
            "half-sine waves of the roughness",
            type="integer",
            check=PlateParameters.BOUNDS["m1"],
            default="0",
            symbol="m1",
        ),
    ),
    doc="The report's dimensionless inputs (eqs. 2-1, 2-17, 2-24, 2-43, 2-44), instead of [bridge], [vehicle] "
    "and [surface].",
)

SOLVER = Table(
    "solver",
    (
        Key(
            "n_steps",
            "integration steps over the crossing",
            type="integer",
            check=PlateSolver.BOUNDS["n_steps"],
            default="400",
            field="PlateSolver.n_steps",
            symbol="N",
        ),
        Key(
            "m0",
            "Levy terms of the static solutions",
            type="integer",
            check=PlateSolver.BOUNDS["m0"],
            default="15",
            field="PlateSolver.m0",
            symbol="m0",
        ),
        Key(
            "n0",
            "Y_n functions of the static solutions for the wheel loads",
            type="integer",
            check=PlateSolver.BOUNDS["n0"],
            default="8",
            field="PlateSolver.n0",
            symbol="n0",
        ),
        Key(
            "n1",
            "Y_n functions in the equations of motion",
            type="integer",
            check=PlateSolver.BOUNDS["n1"],
            default="6",
            field="PlateSolver.n1",
            symbol="n1",
        ),
        Key(
            "n2",
            "Y_n functions of the static solution for the inertia loads",
            type="integer",
            check=PlateSolver.BOUNDS["n2"],
            default="n1",
            field="PlateSolver.n2",
            symbol="n2",
        ),
        Key(
            "tolerance",
            "relative tolerance of a step's iteration (step_solution = 'iteration'; the direct solution has none)",
            check=PlateSolver.BOUNDS["tolerance"],
            default="1e-10",
            field="PlateSolver.tolerance",
        ),
        Key(
            "max_iterations",
            "iterations allowed per step (step_solution = 'iteration')",
            type="integer",
            check=PlateSolver.BOUNDS["max_iterations"],
            default="100",
            field="PlateSolver.max_iterations",
        ),
        Key(
            "auto_steps",
            "take the fewest steps the bound dt <= 0.389 T_min allows when n_steps is fewer",
            type="bool",
            default="false",
            field="PlateSolver.auto_steps",
        ),
        Key(
            "step_solution",
            "how each step is solved: one LU, or the report's iteration",
            type="text",
            choices=("direct", "iteration"),
            default="direct",
            field="PlateSolver.step_solution",
        ),
        Key(
            "duration",
            "how long to simulate, in place of the crossing (a braking axle that stops on the span "
            "then stands still while the bridge rings down)",
            dimension="time",
            check=positive(),
            default="the crossing: the axle's entry until it leaves the span",
            field="PlateSolver.duration_s",
        ),
    ),
    doc="The step-by-step integration (report sec. 2.2.3) and the series' sizes.",
)

OUTPUT = Table(
    "output",
    (
        Key(
            "sections_x_over_Lb",
            "sections at which the girders are reported, as x / L",
            many=True,
            check=OutputRequest.BOUNDS["sections_x_over_Lb"],
            default="[0.5]",
            field="OutputRequest.sections_x_over_Lb",
            symbol="xi",
        ),
        Key(
            "quantities",
            "the quantities reported (every one when omitted; acceleration_dimensionless with "
            "a [dimensionless] table only)",
            type="text",
            many=True,
            choices=QUANTITIES,
            field="OutputRequest.quantities",
        ),
        Key("units", "units of the printed tables", type="text", choices=("us", "si"), default="us"),
    ),
    doc="Where the girders are reported, and which quantities.",
)

#: The plate engine's case tables, in their order in a case file.
TABLES = (BRIDGE, VEHICLE, DIMENSIONLESS, SURFACE_TABLE, SOLVER, OUTPUT)


# ----------------------------------------------------------------------- the case
@dataclass(frozen=True)
class PlateCase:
    """A validated plate case, ready to run (:meth:`run`, :meth:`parameters`); built once by
    :func:`build`, its time steps decided (``steps``) and its keys as typed kept (``given``)."""

    bridge: PlateBridge
    vehicle: PlateVehicle
    surface: SurfaceProfile | tuple
    solver: PlateSolver
    steps: TimeSteps
    output: OutputRequest = OutputRequest((0.5,))
    dimensionless: PlateParameters | None = None
    units: str = "us"
    name: str = ""
    given: tuple = ()
    engine: str = "plate"

    def run(self, raise_on_failure: bool = True) -> Result:
        """Simulate the crossing; with ``raise_on_failure=False`` a failed step gives a Result
        with status 1 and the message instead of a ConvergenceError."""
        if self.dimensionless is not None:
            return simulate_plate(
                self.dimensionless,
                solver=self.solver,
                output=self.output,
                steps=self.steps,
                raise_on_failure=raise_on_failure,
            )
        return simulate_plate(
            self.bridge,
            self.vehicle,
            self.surface,
            self.solver,
            output=self.output,
            steps=self.steps,
            raise_on_failure=raise_on_failure,
        )

    def parameters(self) -> dict:
        """Flat canonical inputs (SI; the unit in every key), JSON-serialisable scalars, and every
        key of the case file exactly as typed (``<table>_<key>``)."""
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
        p["bridge_fundamental_frequency_hz"] = b.beam_frequency_Hz  # f_b, eq. 2-44
        p["vehicle_name"] = v.name
        p["vehicle_axle_load_N"] = v.axle_load_N
        p["vehicle_speed_m_s"] = v.speed_m_s
        p["vehicle_n_wheels"] = v.n_wheels
        p["vehicle_wheel_eta"] = ",".join(f"{e:.9g}" for e in v.wheel_eta)
        p["vehicle_wheel_positions_m"] = ",".join(f"{e * b.width_m:.9g}" for e in v.wheel_eta)
        p["vehicle_tire_stiffness_N_m"] = v.tire_stiffness_N_m
        p["vehicle_unsprung_ratio"] = v.unsprung_ratio
        p["vehicle_roll_inertia_ratio"] = v.roll_inertia_ratio
        p["vehicle_frequency_hz"] = v.frequency_Hz
        if v.acceleration_m_s2 != 0.0:
            p["vehicle_acceleration_m_s2"] = v.acceleration_m_s2
        dp = self.dimensionless or _from_dimensional(b, v)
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
        for k in ("n_steps", "m0", "n0", "n1", "n2", "tolerance", "max_iterations", "auto_steps", "step_solution"):
            p[f"solver_{k}"] = getattr(s, k)
        if s.duration_s is not None:
            p["solver_duration_s"] = s.duration_s
        p["output_sections_x_over_Lb"] = ",".join(f"{x:g}" for x in self.output.sections_x_over_Lb)
        p.update(typed_parameters(self.given))
        return p


_CONVERSIONS = Memo(max_kept=1024)


def _from_dimensional(bridge: PlateBridge, vehicle: PlateVehicle) -> PlateParameters:
    """The dimensionless parameters of a dimensional system, once per distinct system."""
    return _CONVERSIONS.get(("from", bridge, vehicle), lambda: PlateParameters.from_dimensional(bridge, vehicle))


# ----------------------------------------------------------------------- building
_BUILT = Memo(max_kept=4096)


def _memo(what: str, raw: Any, *deps, compute):
    key = (what, json.dumps(raw, sort_keys=True, default=repr), *deps)
    return _BUILT.get(key, compute)


def _materials(v: Values) -> dict:
    kw = {}
    for name in _MATERIALS:
        if name in v:
            kw[v.table.key(name).field] = v.si(name)
    return kw


def _span_ft(v: Values, name: str) -> float:
    """A length in feet, exactly as typed when typed in feet (no round trip through SI)."""
    g = v[name]
    if g.unit == "ft":
        return float(g.typed)
    x = g.si / FT
    return float(round(x)) if abs(x - round(x)) < 1e-9 else x


def _bridge(v: Values) -> PlateBridge:
    name = str(v.typed("name", ""))
    kw = _materials(v)
    for key in ("girder", "exterior_girder"):
        if key in v:
            translated(v, section, v.typed(key), fields={"girder": key})
    if "preset" in v:
        preset = v.typed("preset")
        extra = BRIDGE_PRESETS[preset][1]
        for k in v:
            if k not in {"preset", "name", *_MATERIALS, *extra}:
                v.fail(k, f"absent with preset {preset!r} (with it: preset, name, materials, " + ", ".join(extra) + ")")
        girder = v.typed("girder")
        if preset.startswith("BPR"):
            v.require("span")
            return translated(v, bpr_bridge, 28 if preset == "BPR-28" else 44, _span_ft(v, "span"), girder, **kw)
        width_ft = round(_span_ft(v, "width"), 9) if "width" in v else 32.0
        return translated(v, five_girder_bridge, girder or "36WF230", width_ft=width_ft, **kw)
    span = v.require("span")
    h = v.require("slab_thickness")
    ng = v.typed("n_girders")
    if ng is None:
        v.require("n_girders", "1 to 15")
    sp = v.si("girder_spacing")
    width = v.si("width")
    if sp is None and width is None:
        v.require("width", "or girder_spacing_<unit>")
    if sp is not None:
        if ng < 2:
            v.fail("girder_spacing", "absent for a single girder")
        if width is None:
            width = sp * (ng - 1)
        elif abs(width - sp * (ng - 1)) > 1e-9 * width:
            v.fail(
                "girder_spacing",
                f"width / (n_girders - 1) = {width / (ng - 1) / FT:.6g} ft "
                f"({v.spelled('width')} = {v.typed('width')!r}, n_girders = {ng}): the exterior girders lie on the "
                "slab edges",
            )
    gi = {}
    for which in ("interior", "exterior"):
        sec_key = "girder" if which == "interior" else "exterior_girder"
        if sec_key in v:
            if f"{which}_I" in v or f"{which}_weight" in v:
                v.fail(sec_key, f"given either as a section or as {which}_I_<unit> and {which}_weight_<unit>, not both")
            gi[f"{which}_section"] = v.typed(sec_key)
        else:
            I, wt = v.si(f"{which}_I"), v.si(f"{which}_weight")
            if which == "interior" and (I is None or wt is None):
                v.require("girder", "a WF section name, or interior_I_<unit> and interior_weight_<unit>")
            if (I is None) != (wt is None):
                v.fail(
                    f"{which}_I" if I is not None else f"{which}_weight",
                    f"given together with the other of {which}_I_<unit> and {which}_weight_<unit>",
                )
            if I is not None:
                gi[f"{which}_I_m4"] = I
                gi[f"{which}_weight_N_m"] = wt
        for t in ("GJ", "J"):
            if f"{which}_{t}" in v:
                gi[v.table.key(f"{which}_{t}").field] = v.si(f"{which}_{t}")
    return translated(v, PlateBridge.from_dimensions, span, width, ng, h, name=name, **gi, **kw)


def _vehicle(v: Values, bridge: PlateBridge) -> PlateVehicle:
    preset = v.typed("preset")
    if "axle_load" in v:
        W = v.si("axle_load")
    elif preset is not None:
        W = VEHICLE_PRESETS[preset] * KIP
    else:
        W = v.require("axle_load", "or a preset")
    speed = v.require("speed")
    k = v.si("tire_stiffness", TIRE_STIFFNESS_N_M)
    has_pos = "wheel_positions" in v
    if has_pos == ("wheel_eta" in v):
        v.fail(
            "wheel_positions" if has_pos else "wheel_eta",
            "given once: wheel_positions_<unit> (from beam 1, the left slab edge) or wheel_eta (y/b)",
            value=None if not has_pos else v.typed("wheel_positions"),
        )
    if has_pos:
        pos = v.si("wheel_positions")
        pos = pos if isinstance(pos, list) else [pos]
        b = bridge.width_m
        for i, p in enumerate(pos):
            if not 0.0 <= p <= b * (1 + 1e-12):
                v.fail(
                    "wheel_positions",
                    f"a position on the deck, from 0 to the slab width {b:.6g} m",
                    index=i if len(pos) > 1 else None,
                )
        eta = tuple(min(p / b, 1.0) for p in pos)
    else:
        e = v.typed("wheel_eta")
        eta = tuple(e) if isinstance(e, list) else (e,)
    if "n_wheels" in v and v.typed("n_wheels") != len(eta):
        v.fail("n_wheels", f"equal to the number of wheel positions ({len(eta)})")
    return translated(
        v,
        PlateVehicle,
        axle_load_N=W,
        speed_m_s=speed,
        wheel_eta=eta,
        tire_stiffness_N_m=k,
        tire_damping_N_s_m=v.si("tire_damping", 0.0),
        acceleration_m_s2=v.si("acceleration", 0.0),
        unsprung_ratio=v.typed("unsprung_ratio", 0.0),
        roll_inertia_ratio=v.typed("roll_inertia_ratio", 0.5),
        name=str(v.typed("name", preset or "")),
    )


def _dimensionless(v: Values) -> PlateParameters:
    for k in ("n_girders", "c", "lambda", "k", "gamma", "rho", "omega", "alpha", "nu", "kappa", "eta"):
        if k not in v:
            v.require(k)
    kw = {(v.table.key(k).field or k): v.typed(k) for k in v}
    for k in ("eta", "e"):
        if k in kw and not isinstance(kw[k], (list, tuple)):
            kw[k] = (kw[k],)
        elif k in kw:
            kw[k] = tuple(kw[k])
    return translated(v, PlateParameters, **kw)


def build(d: dict, where: Where | None = None) -> PlateCase:
    """Validate the tables of a plate case dict and build the case (no computing).

    Raises
    ------
    CaseError
        A bad key or value, named as typed: file, table, key, list index and value.
    """
    where = where or Where()
    if "initial" in d:
        where.fail("initial", d["initial"], "absent: the plate engine starts from static equilibrium")
    if "model" in d:
        where.fail("model", d["model"], "absent: the plate engine has no model options")
    raws = {t.name: where.table_of(d, t.name) for t in TABLES}
    vals = {
        t.name: t.parse_once(raws[t.name], where.at(t.name)) for t in TABLES if t.name in d or t.name != "dimensionless"
    }
    sv = vals["solver"]
    solver_kw = {k: sv.typed(k) for k in sv if k != "duration"}
    if "duration" in sv:
        solver_kw["duration_s"] = sv.si("duration")
    solver = translated(sv, PlateSolver, **solver_kw)
    ov = vals["output"]
    output = translated(
        ov, OutputRequest, tuple(ov.si("sections_x_over_Lb", (0.5,))), tuple(ov.typed("quantities", ()))
    )
    units = ov.typed("units", "us")
    name = str(d.get("name", ""))
    if "dimensionless" in d:
        for t in ("bridge", "vehicle", "surface"):
            if t in d:
                where.fail(t, d[t], "absent when a [dimensionless] table is given (its roughness is e and m1)")
        dv = vals["dimensionless"]
        dp = _memo("dimensionless", raws["dimensionless"], compute=lambda: _dimensionless(dv))
        bridge, vehicle, surface, _ = _memo("to_dimensional", raws["dimensionless"], compute=dp.to_dimensional)
    else:
        for t in ("bridge", "vehicle"):
            if t not in d:
                where.fail(t, None, f"a [{t}] table (or a [dimensionless] table)")
        bridge = _memo("bridge", raws["bridge"], compute=lambda: _bridge(vals["bridge"]))
        vehicle = _memo("vehicle", raws["vehicle"], bridge, compute=lambda: _vehicle(vals["vehicle"], bridge))
        surface = _memo("surface", raws["surface"], compute=lambda: surface_from_values(vals["surface"]))
        dp = None
    try:
        steps = check_crossing(bridge, vehicle, solver)
    except InputError as e:
        if e.parameter == "acceleration_m_s2" and "vehicle" in vals:
            raise vals["vehicle"].translate(e) from None
        raise sv.translate(e) from None
    given = tuple((n, dict(v)) for n, v in vals.items() if len(v))
    return PlateCase(bridge, vehicle, surface, solver, steps, output, dp, units, name, given)
