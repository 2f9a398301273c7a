"""Every bad input of the plate engine is rejected before computing, naming parameter, value, allowed."""

import math

import numpy as np
import pytest

from bridgevib.errors import ConvergenceError, InputError, StabilityError
from bridgevib.plate import (
    PlateBridge,
    PlateParameters,
    PlateSolver,
    PlateVehicle,
    bpr_bridge,
    five_girder_bridge,
    simulate_plate,
    standard_vehicle,
    static_response,
)
from bridgevib.plate.case import build

BR = dict(
    span_m=18.0,
    width_m=9.0,
    n_girders=5,
    slab_D_N_m=1e7,
    slab_mass_kg_m2=450.0,
    EI_interior_N_m2=1.2e9,
    mass_interior_kg_m=340.0,
)
VE = dict(axle_load_N=3.2e5, speed_m_s=26.8, wheel_eta=(0.0, 0.2))


def _msg(exc, *parts):
    m = str(exc.value)
    for p in parts:
        assert p in m, (p, m)


@pytest.mark.parametrize(
    "key,val,allowed",
    [
        ("span_m", 0.0, "> 0"),
        ("width_m", -1.0, "> 0"),
        ("n_girders", 16, "[1, 15]"),
        ("n_girders", 0, "[1, 15]"),
        ("n_girders", 2.5, "an integer"),
        ("slab_D_N_m", 0.0, "> 0"),
        ("slab_mass_kg_m2", -1.0, ">= 0"),
        ("EI_interior_N_m2", -5.0, "> 0"),
        ("EI_exterior_N_m2", 0.0, "> 0"),
        ("mass_interior_kg_m", 0.0, "> 0"),
        ("mass_exterior_kg_m", -2.0, "> 0"),
        ("GJ_interior_N_m2", -1.0, ">= 0"),
        ("span_m", float("nan"), "finite"),
    ],
)
def test_bad_bridge(key, val, allowed):
    with pytest.raises(InputError) as e:
        PlateBridge(**{**BR, key: val})
    assert e.value.parameter == key
    _msg(e, f"'{key}'", repr(val) if not (isinstance(val, float) and math.isnan(val)) else "nan", allowed)


@pytest.mark.parametrize(
    "key,val,allowed",
    [
        ("wheel_eta", (-0.1, 0.2), "[0, 1]"),
        ("wheel_eta", (0.5, 1.2), "[0, 1]"),
        ("wheel_eta", (0.4, 0.2), "increasing"),
        ("wheel_eta", (0.1, 0.2, 0.3), "one or two"),
        ("axle_load_N", 0.0, "> 0"),
        ("speed_m_s", -3.0, "> 0"),
        ("tire_stiffness_N_m", 0.0, "> 0"),
        ("unsprung_ratio", 1.0, "in [0, 1)"),
        ("roll_inertia_ratio", 0.0, "> 0"),
    ],
)
def test_bad_vehicle(key, val, allowed):
    with pytest.raises(InputError) as e:
        PlateVehicle(**{**VE, key: val})
    assert e.value.parameter == key
    _msg(e, f"'{key}'", repr(val), allowed)


@pytest.mark.parametrize(
    "key,val,allowed",
    [
        ("m0", 0, ">= 1"),
        ("m0", 100000, "[1, 200]"),
        ("n0", 0, "[1, 40]"),
        ("n1", 0, "[1, 40]"),
        ("n1", 500, "[1, 40]"),
        ("n2", 0, "[1, 40]"),
        ("n_steps", 0, "[1,"),
        ("tolerance", 0.0, "in (0, 0.01]"),
        ("max_iterations", 0, "[1,"),
        ("n1", 3.5, "an integer"),
    ],
)
def test_bad_solver(key, val, allowed):
    with pytest.raises(InputError) as e:
        PlateSolver(**{key: val})
    assert e.value.parameter == key
    _msg(e, f"'{key}'", repr(val), allowed.replace(">= 1", "[1, 200]") if key == "m0" and val == 0 else allowed)


def test_bad_dimensionless():
    base = dict(
        n_girders=5,
        c=0.4,
        lam=12.5,
        k=0.0,
        gamma=0.05,
        rho=0.5,
        omega=0.0,
        alpha=0.15,
        nu=0.2,
        kappa=0.25,
        eta=(0.35, 0.65),
    )
    for key, val in (
        ("c", 0.0),
        ("lam", -1.0),
        ("alpha", 0.0),
        ("kappa", -0.1),
        ("omega", 1.0),
        ("gamma", 0.25),
        ("eta", (0.35, 1.65)),
        ("e", (0.1,)),
        ("m1", -1),
    ):
        with pytest.raises(InputError) as e:
            PlateParameters(**{**base, key: val})
        assert e.value.parameter == key, (key, e.value.parameter)
        assert repr(val) in str(e.value) or str(val) in str(e.value)


def test_too_long_time_step_rejected_before_computing():
    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875))
    with pytest.raises(StabilityError) as e:
        simulate_plate(br, veh, None, PlateSolver(n_steps=50, n1=6))
    assert e.value.parameter == "n_steps" and e.value.value == 50
    m = str(e.value)
    assert "'n_steps'" in m and ">= 103" in m and "0.389 T_min" in m
    assert isinstance(e.value, InputError)
    r = simulate_plate(br, veh, None, PlateSolver(n_steps=50, n1=6, auto_steps=True))
    # auto_steps takes the fewest steps the bound allows, in both engines (it took twice that in
    # the plate engine before the two engines' solver keys were given one meaning)
    assert r.info["n_steps"] == r.info["steps_required"] == 103
    # at the bound the step is accepted, but the iteration ratio (omega dt)^2/6 -> 0.996 there,
    # so 100 iterations of the report's iteration do not reach the tolerance; the direct
    # solution of the same step equations needs no convergence and integrates (linear
    # acceleration itself is stable up to omega dt = 2 sqrt(3), dt = 0.551 T)
    with pytest.raises(ConvergenceError):
        simulate_plate(br, veh, None, PlateSolver(n_steps=103, n1=6, step_solution="iteration"))
    r = simulate_plate(br, veh, None, PlateSolver(n_steps=103, n1=6))
    assert r.success and np.all(np.isfinite(r.history("acceleration", "beam 1")))


def test_non_converging_step_raises_convergence_error():
    br = five_girder_bridge()
    veh = standard_vehicle("HS20-44", (0.0, 0.1875))
    with pytest.raises(ConvergenceError) as e:
        simulate_plate(
            br, veh, None, PlateSolver(n_steps=400, max_iterations=2, tolerance=1e-12, step_solution="iteration")
        )
    assert "step" in str(e.value) and "x/L" in str(e.value)


def test_presets_reject_unknown():
    with pytest.raises(InputError) as e:
        bpr_bridge(30, 40)
    _msg(e, "'roadway_ft'", "30", "28 or 44")
    with pytest.raises(InputError) as e:
        bpr_bridge(28, 33)
    _msg(e, "'span_ft'", "33")
    with pytest.raises(InputError) as e:
        five_girder_bridge(width_ft=30.0)
    _msg(e, "'width_ft'", "30.0", "multiple of the 8 ft")
    with pytest.raises(InputError) as e:
        five_girder_bridge("36WF999")
    _msg(e, "'girder'", "36WF999")
    with pytest.raises(InputError) as e:
        standard_vehicle("HS25", (0.1, 0.2))
    _msg(e, "'loading'", "HS25")


def test_static_response_rejects_bad_load():
    br = five_girder_bridge()
    with pytest.raises(InputError) as e:
        static_response(br, [(1e5, 0.5, 1.3)])
    _msg(e, "'eta'", "1.3", "in [0, 1]")
    with pytest.raises(InputError) as e:
        static_response(br, [(1e5, 0.5, 0.5)], m0=0)
    _msg(e, "'m0'", "0")


def _case(**over):
    d = {
        "engine": "plate",
        "bridge": {"span_ft": 60, "width_ft": 32, "n_girders": 5, "slab_thickness_in": 7.5, "girder": "36WF230"},
        "vehicle": {"axle_load_kip": 72, "tire_stiffness_kip_in": 6, "speed_mph": 60, "wheel_positions_ft": [0, 6]},
    }
    for k, v in over.items():
        t, key = k.split("__")
        if v is None:
            d[t].pop(key)
        else:
            d.setdefault(t, {})[key] = v
    return d


@pytest.mark.parametrize(
    "over,param,table,allowed",
    [
        # the key as typed (with its list index), its table, and what is allowed
        ({"vehicle__sped_mph": 60}, "sped_mph", "[vehicle]", "is not a key of [vehicle]; did you mean 'speed_mph'?"),
        ({"bridge__spann_ft": 60}, "spann_ft", "[bridge]", "is not a key of [bridge]; did you mean 'span_ft'?"),
        ({"solver__steps": 400}, "steps", "[solver]", "is not a key of [solver]; did you mean 'n_steps'?"),
        ({"output__sections": [0.5]}, "sections", "[output]", "did you mean 'sections_x_over_Lb'?"),
        (
            {"vehicle__wheel_positions_ft": [30, 36]},
            "wheel_positions_ft",
            "[vehicle]",
            "[1] must be a position on the deck",
        ),
        ({"vehicle__wheel_positions_ft": [-1, 5]}, "wheel_positions_ft", "[vehicle]", "[0] must be >= 0; got -1."),
        ({"bridge__n_girders": 16}, "n_girders", "[bridge]", "must be in [1, 15]; got 16."),
        ({"bridge__girder_spacing_ft": 7.0}, "girder_spacing_ft", "[bridge]", "width / (n_girders - 1) = 8"),
        ({"bridge__girder": "36WF231"}, "girder", "[bridge]", "one of"),
        ({"bridge__concrete_modulus_ksi": -3}, "concrete_modulus_ksi", "[bridge]", "must be > 0; got -3."),
        ({"vehicle__tire_stiffness_kip_in": 0}, "tire_stiffness_kip_in", "[vehicle]", "must be > 0; got 0."),
        ({"vehicle__axle_load_kip": None}, "axle_load_<unit>", "[vehicle]", "must be given, as axle_load_N, "),
        ({"solver__n1": 0}, "n1", "[solver]", "must be in [1, 40]; got 0."),
        ({"solver__m0": 1000}, "m0", "[solver]", "must be in [1, 200]; got 1000."),
        ({"solver__n_steps": 20}, "n_steps", "[solver]", "must be >= 103"),
        ({"output__sections_x_over_Lb": [2.0]}, "sections_x_over_Lb", "[output]", "[0] must be in [0, 1]; got 2.0."),
        ({"surface__type": "bumpy"}, "type", "[surface]", "must be one of"),
        ({"surface__type": "half_sine", "surface__waves": 3}, "waves", "[surface]", "did you mean 'waves_per_span'?"),
    ],
)
def test_bad_case_keys(over, param, table, allowed):
    d = _case(**over)
    with pytest.raises(InputError) as e:
        build(d)
    assert e.value.parameter == param, str(e.value)
    _msg(e, f"{table} {param}", allowed)


def test_case_preset_rejects_geometry_keys():
    d = {
        "engine": "plate",
        "bridge": {"preset": "BPR-28", "span_ft": 40, "n_girders": 5},
        "vehicle": {"preset": "H15-44", "speed_mph": 60, "wheel_eta": [0.1, 0.3]},
    }
    with pytest.raises(InputError) as e:
        build(d)
    _msg(e, "[bridge] n_girders must be absent with preset 'BPR-28'")
    d["bridge"].pop("n_girders")
    d["vehicle"]["preset"] = "HS99"
    with pytest.raises(InputError) as e:
        build(d)
    _msg(e, "[vehicle] preset must be one of", "'HS99'")
