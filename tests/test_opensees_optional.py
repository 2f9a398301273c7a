"""The continuous engine against OpenSeesPy (optional: skipped without openseespy).

Both solve the same discrete equations: lumped masses at the panel points, exact
Euler-Bernoulli stiffness with massless rotations, the moving forces as consistent nodal
loads (OpenSees) or held-beam nodal reactions (ours, the same after static condensation
of the rotations), mass-proportional damping from the lumped model's omega_1, and the
linear-acceleration method.  For moving forces our kernel solves each step directly, so
the two histories differ by round-off only: measured with openseespy 3.7.1.2 (Linux wheel)
1e-13 of the peak deflection and 1.4e-12 to 3.7e-12 of the peak acceleration, growing with
the number of steps (1.3e-12 of the peak deflection at N = 20000).  The tolerances are 1e-10
and 1e-9: loose enough for another BLAS or CPU, and still round-off level.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from bridgevib import beam_preset, simulate_continuous
from bridgevib.continuous import MovingForces
from bridgevib.continuous.beam import ContinuousBeam
from bridgevib.continuous.solver import SolverSettings

_PATH = Path(__file__).parents[1] / "benchmarks" / "opensees_crossing.py"
_spec = importlib.util.spec_from_file_location("opensees_crossing", _PATH)
opensees_crossing = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(opensees_crossing)

if not opensees_crossing.available():
    pytest.skip("openseespy is not importable (or BRIDGEVIB_NO_OPENSEES is set)", allow_module_level=True)

HS20 = MovingForces(forces_N=(35.6e3, 142.3e3, 142.3e3), offsets_m=(0.0, 4.267, 13.411), speed_m_s=26.82)

# (beam, loads, N, deflection tolerance, acceleration tolerance); tolerances are max |diff|
# over all nodes and steps, relative to the peak |value| of our engine.
CASES = {
    # measured: deflection 1.2e-13, acceleration 1.4e-12
    "three-span 64-80-64": (beam_preset("three-span 64-80-64"), HS20, 2000, 1e-10, 1e-9),
    # unequal panels (5.0 m and 4.4 m), 5 % damping, two forces; measured 1.0e-13, 3.7e-12
    "two-span 3+5 panels": (
        ContinuousBeam((15.0, 22.0), (3, 5), 4.0e9, 7000.0, 0.05),
        MovingForces((100e3, 200e3), (0.0, 3.1), 17.0),
        1500,
        1e-10,
        1e-9,
    ),
}


@pytest.fixture(scope="module", params=list(CASES))
def pair(request):
    """Our result and the OpenSees result of one case, with its tolerances."""
    beam, loads, n_steps, tol_w, tol_a = CASES[request.param]
    ours = simulate_continuous(beam, loads, solver=SolverSettings(n_steps=n_steps))
    theirs = opensees_crossing.run(
        beam.span_lengths_m,
        beam.panels_per_span,
        beam.EI_N_m2,
        beam.mass_per_length_kg_m,
        beam.damping_ratio,
        loads.forces_N,
        loads.offsets_m,
        loads.speed_m_s,
        n_steps,
    )
    return beam, ours, theirs, tol_w, tol_a


def _ours(beam, result, quantity):
    return np.column_stack([result.history(quantity, lab) for lab in beam.node_labels])


def test_same_nodes_time_axis_and_frequency(pair):
    beam, ours, theirs, _, _ = pair
    np.testing.assert_allclose(theirs["node_x_m"], beam.coefficients.node_x_m[beam.free_nodes], rtol=0, atol=1e-12)
    np.testing.assert_allclose(theirs["time_s"], ours.time_s, rtol=0, atol=1e-12)
    assert theirs["frequency_1_hz"] == pytest.approx(beam.fundamental_frequency_hz, rel=1e-9)
    assert theirs["wall_time_s"] > 0 and theirs["build_time_s"] > 0


def test_deflections_agree(pair):
    beam, ours, theirs, tol_w, _ = pair
    w = _ours(beam, ours, "deflection")
    peak = np.abs(w).max()
    assert peak > 1e-4  # a real crossing, positive downward in both
    assert np.abs(np.asarray(theirs["deflection_m"]) - w).max() <= tol_w * peak


def test_accelerations_agree(pair):
    beam, ours, theirs, _, tol_a = pair
    a = _ours(beam, ours, "acceleration")
    peak = np.abs(a).max()
    assert np.abs(np.asarray(theirs["acceleration_m_s2"]) - a).max() <= tol_a * peak
