"""The direct step solution and the one-pass coefficient and statics kernels against the
report's iteration and the slow, obvious versions of the same sums."""

import numpy as np
import pytest

from bridgevib.continuous import MovingForces, simulate_continuous
from bridgevib.continuous._kernels import moment_distribution as md
from bridgevib.continuous.beam import ContinuousBeam, beam_preset
from bridgevib.continuous.initial import InitialConditions
from bridgevib.continuous.model import ModelOptions
from bridgevib.continuous.solver import SolverSettings
from bridgevib.continuous.vehicle import vehicle_preset
from bridgevib.surface import HalfSineProfile, LevelSurface
from bridgevib.units import IN

INF = float("inf")


def _histories(r, beam, n_ax):
    a = np.column_stack([r.history("acceleration", k) for k in beam.node_labels])
    P = np.column_stack([r.history("interacting_force", f"axle {i + 1}") for i in range(n_ax)])
    M = np.column_stack([r.history("moment", k) for k in beam.node_labels + beam.support_labels])
    return a, P, M


@pytest.mark.parametrize(
    "bridge,vehicle,mu,surface,C",
    [
        ("three-span 64-80-64", "HS20-44", 0.15, HalfSineProfile(7, 0.5 * IN), ()),
        ("three-span 64-80-64", "HS20-44", 0.0, LevelSurface(), (0.1,)),
        ("three-span 64-80-64", "HS20-44", INF, HalfSineProfile(3, 0.5 * IN), ()),
        ("two-span 60-60", "typical 2-axle", 0.15, HalfSineProfile(5, 0.25 * IN), (0.2,)),
        ("two-span 60-60", "typical 1-axle", 0.05, HalfSineProfile(2, 1.0 * IN), ()),
        ("two-span 60-60", "HS20-44", 0.15, LevelSurface(), (0.3,)),
    ],
)
def test_direct_solution_equals_the_report_iteration(bridge, vehicle, mu, surface, C):
    beam = beam_preset(bridge)
    v0 = vehicle_preset(vehicle)
    veh = vehicle_preset(vehicle, interleaf_friction=(mu,) * v0.n_axles)
    init = InitialConditions(C=C, theta_deg=(0.0,) if C else ())
    r = {
        m: simulate_continuous(beam, veh, surface, init, SolverSettings(step_solution=m))
        for m in ("direct", "iteration")
    }
    for x, ref in zip(
        _histories(r["direct"], beam, veh.n_axles), _histories(r["iteration"], beam, veh.n_axles), strict=True
    ):
        assert np.max(np.abs(x - ref)) < 1e-9 * np.max(np.abs(ref))
    assert r["direct"].info["iterations_max"] <= 3


def test_direct_solution_two_span_emulation_and_moving_forces():
    beam = beam_preset("two-span 60-60")
    veh = vehicle_preset("HS20-44")
    report_two_span = ModelOptions(axles_feel_nodal_deflections=False)
    for load, model in ((veh, report_two_span), (MovingForces((1e5, 2e5), (0.0, 6.0), 20.0), None)):
        r = {
            m: simulate_continuous(
                beam, load, HalfSineProfile(4, 0.5 * IN), solver=SolverSettings(step_solution=m), model=model
            )
            for m in ("direct", "iteration")
        }
        n_ax = load.n_axles
        for x, ref in zip(_histories(r["direct"], beam, n_ax), _histories(r["iteration"], beam, n_ax), strict=True):
            assert np.max(np.abs(x - ref)) < 1e-9 * np.max(np.abs(ref))


def _simple_beam(h, a, c):
    """Deflection at a of a simple beam of span h under a unit load at c (EI = 1)."""
    lo, hi = min(a, c), max(a, c)
    return lo * (h - hi) * (h * h - (h - hi) ** 2 - lo * lo) / (6 * h)


def _reference_axle_coefficients(beam, axle_x, couple):
    """The slow path, in plain Python: one moment distribution per load position
    (unit_load_coefficients), then the chord, the end-moment bending of the loaded panel
    and the in-panel flexibility, summed with NumPy."""
    co = beam.coefficients
    h, x_n = co.panel_lengths_m, co.node_x_m
    S, na = axle_x.shape
    N = x_n.size - 1
    Q = np.zeros((S, N + 1, na))
    G = np.zeros((S, N + 1, na))
    Hp = np.zeros((S, na, na))
    Hm = np.zeros((S, na, N + 1))
    Lin = np.zeros((S, na, N + 1))
    g, q = np.empty(N + 1), np.empty(N + 1)
    for s in range(S):
        panel = [0] * na
        for i in range(na):
            x = axle_x[s, i]
            if not 0 < x < x_n[-1]:
                continue
            p = panel[i] = int(np.clip(np.searchsorted(x_n, x), 1, N))
            md.unit_load_coefficients(
                h, co.distribution_right, co.carry_over_left, co.carry_over_right, p, x - x_n[p - 1], g, q
            )
            G[s, :, i], Q[s, :, i] = g, q
            t = (x - x_n[p - 1]) / h[p]
            Lin[s, i, p - 1], Lin[s, i, p] = 1 - t, t
            Hm[s, i, p - 1] = h[p] ** 2 / 6 * (2 * t - 3 * t * t + t**3)
            Hm[s, i, p] = h[p] ** 2 / 6 * (t - t**3)
        for i in range(na):
            for k in range(na):
                p = panel[i]
                if p and panel[k] == p and axle_x[s, k] < x_n[p]:
                    Hp[s, i, k] = _simple_beam(h[p], axle_x[s, i] - x_n[p - 1], axle_x[s, k] - x_n[p - 1])
    Hy = (Lin + Hm @ (co.J / beam.EI_N_m2))[:, :, co.free] * couple
    Hpp = np.einsum("sir,srk->sik", Hm, G) + Hp
    return Q, G, Hy, Hpp


@pytest.mark.parametrize("modal", [False, True])
def test_axle_coefficients_equal_one_distribution_per_load(modal):
    beam = ContinuousBeam((9.0, 13.0, 7.0), (3, 5, 2), 3e9, 5000.0, 0.02)
    co = beam.coefficients
    rng = np.random.default_rng(3)
    front = np.sort(rng.uniform(-2.0, 40.0, 300))
    front = np.concatenate([front, co.node_x_m[1:-1]])  # axles exactly on panel points
    front.sort()
    axle_x = front[:, None] - np.array([0.0, 1.2, 4.0])[None, :]
    Q0, G0, Hy0, Hpp0 = _reference_axle_coefficients(beam, axle_x, 1.0)
    S, na = axle_x.shape
    N, n = co.node_x_m.size - 1, co.free.size
    Q = np.zeros((S, N + 1, na))
    G = np.zeros((S, N + 1, na))
    QfB = np.zeros((S, n, na))
    HyB = np.zeros((S, na, n))
    Hpp = np.zeros((S, na, na))
    basis = beam.modal_basis if modal else beam.nodal_basis
    B = basis.B
    md.crossing_axle_coefficients(
        md.Panels(co.panel_lengths_m, co.node_x_m),
        beam.panel_responses,
        basis,
        axle_x,
        True,
        md.AxleCoefficients(Q, G, QfB, HyB, Hpp),
    )
    Bf = B[co.free]
    np.testing.assert_allclose(Q, Q0, atol=1e-12)
    np.testing.assert_allclose(G, G0, atol=1e-12 * np.abs(G0).max())
    np.testing.assert_allclose(Hpp, Hpp0, atol=1e-12 * np.abs(Hpp0).max())
    np.testing.assert_allclose(QfB, np.einsum("rb,sri->sbi", Bf, Q0[:, co.free, :]), atol=1e-12 * np.abs(QfB).max())
    np.testing.assert_allclose(HyB, Hy0 @ Bf, atol=1e-12 * np.abs(HyB).max())


@pytest.mark.parametrize("couple_nodes", [False, True])
def test_axle_coefficients_write_every_entry(couple_nodes):
    """The axle-coefficient kernel writes every entry of its outputs (0 for an axle off the
    bridge, and HyB without node coupling), so that the caller passes them uninitialised:
    outputs filled with NaN first come out bit for bit as outputs filled with zeros."""
    beam = ContinuousBeam((9.0, 13.0, 7.0), (3, 5, 2), 3e9, 5000.0, 0.02)
    co = beam.coefficients
    front = np.linspace(-3.0, 36.0, 200)  # every axle off the bridge, before and after
    axle_x = front[:, None] - np.array([0.0, 1.2, 4.0])[None, :]
    S, na = axle_x.shape
    N, n = co.node_x_m.size - 1, co.free.size
    shapes = ((S, N + 1, na), (S, N + 1, na), (S, n, na), (S, na, n), (S, na, na))
    got = []
    for fill in (0.0, np.nan):
        out = md.AxleCoefficients(*(np.full(sh, fill) for sh in shapes))
        md.crossing_axle_coefficients(
            md.Panels(co.panel_lengths_m, co.node_x_m),
            beam.panel_responses,
            beam.modal_basis,
            axle_x,
            couple_nodes,
            out,
        )
        got.append(out)
    for a, b in zip(*got, strict=True):
        assert np.array_equal(a.view(np.int64), b.view(np.int64))
    assert not got[1].HyB.any() if not couple_nodes else got[1].HyB.any()


@pytest.mark.parametrize("modal", [False, True])
def test_axle_coefficients_without_the_statics_loads_are_the_same(modal):
    """Q and G of shape (S, 0, na) (a crossing without statics): the kernel keeps neither, and
    writes every other output bit for bit as with them (axles on and off the bridge, on panel
    points, two axles in one panel)."""
    beam = ContinuousBeam((9.0, 13.0, 7.0), (3, 5, 2), 3e9, 5000.0, 0.02)
    co = beam.coefficients
    front = np.concatenate([np.linspace(-3.0, 36.0, 301), co.node_x_m[1:-1]])
    front.sort()
    axle_x = front[:, None] - np.array([0.0, 1.2, 4.0])[None, :]
    S, na = axle_x.shape
    N, n = co.node_x_m.size - 1, co.free.size
    basis = beam.modal_basis if modal else beam.nodal_basis
    got = []
    for kept in (N + 1, 0):
        shapes = ((S, kept, na), (S, kept, na), (S, n, na), (S, na, n), (S, na, na))
        out = md.AxleCoefficients(*(np.full(sh, np.nan) for sh in shapes))
        md.crossing_axle_coefficients(
            md.Panels(co.panel_lengths_m, co.node_x_m), beam.panel_responses, basis, axle_x, True, out
        )
        got.append(out)
    full, lean = got
    assert lean.Q.shape == lean.G.shape == (S, 0, na)
    for a, b in zip(full[2:], lean[2:], strict=True):
        assert np.array_equal(a.view(np.int64), b.view(np.int64))
    assert np.abs(full.Hpp).max() > 0


def test_a_crossing_without_statics_has_the_same_accelerations_and_deflections():
    """A crossing asked for accelerations and deflections alone (no statics: the load
    coefficients without Q and G) gives them bit for bit as a crossing of every quantity,
    whichever runs first (an entry with the statics' coefficients serves one without)."""
    from bridgevib.continuous import simulate as sim
    from bridgevib.results import OutputRequest

    beam = beam_preset("three-span 64-80-64")
    veh = vehicle_preset("HS20-44", speed_m_s=24.0)
    surf = HalfSineProfile(3, 0.01)
    solver = SolverSettings(n_steps=400)
    lean = OutputRequest(quantities=("acceleration", "deflection"))
    for order in ((None, lean), (lean, None)):
        sim._CROSSING_ARRAYS.clear()
        sim._AXLE_COEFFICIENTS.clear()
        res = [simulate_continuous(beam, veh, surf, solver=solver, output=o) for o in order]
        for q in ("acceleration", "deflection"):
            a, b = (r.histories[q][1] for r in res)
            assert np.array_equal(a, b) and np.abs(a).max() > 0
    assert len(sim._AXLE_COEFFICIENTS._values) == 2  # the lean entry, then the full one


def test_statics_kernel_equals_numpy():
    from bridgevib.continuous._kernels.step import StaticCoefficients, Statics, crossing_statics

    beam = beam_preset("three-span 64-80-64")
    co = beam.coefficients
    rng = np.random.default_rng(1)
    S, na, N, n = 50, 3, co.node_x_m.size - 1, co.free.size
    Q = rng.normal(size=(S, N + 1, na))
    G = rng.normal(size=(S, N + 1, na))
    Y = rng.normal(size=(S, n))
    P = rng.normal(size=(S, na))
    Pst = rng.normal(size=na)
    out = [
        np.empty((S, n)),
        np.empty((S, N + 1)),
        np.empty((S, N + 1)),
        np.empty((S, co.supports.size)),
        np.empty((S, co.supports.size)),
    ]
    coeffs = StaticCoefficients(Q, G, co.free, co.supports, co.J, co.R, beam.stiffness_inverse)
    crossing_statics(coeffs, Y, P, Pst, Statics(*out))
    Yst = np.linalg.solve(co.K, (Q[:, co.free, :] @ Pst).T).T
    yall = np.zeros((S, N + 1))
    yall[:, co.free] = Y
    yst = np.zeros((S, N + 1))
    yst[:, co.free] = Yst
    at = co.free_then_supports  # the moments come in the order of the locations
    ref = [
        Yst,
        (yall @ co.J.T + np.einsum("srk,sk->sr", G, P))[:, at],
        (yst @ co.J.T + G @ Pst)[:, at],
        (yall @ co.R.T + np.einsum("srk,sk->sr", Q, P))[:, co.supports],
        (yst @ co.R.T + Q @ Pst)[:, co.supports],
    ]
    for x, r in zip(out, ref, strict=True):
        np.testing.assert_allclose(x, r, rtol=1e-9, atol=1e-9 * np.abs(r).max())


@pytest.mark.parametrize("S", [1, 4, 7, 50])
def test_statics_kernel_sums_in_its_stated_order(S):
    """Every moment, reaction and static deflection of crossing_statics is its sum started from
    0.0, terms added in the order its docstring states, bit for bit (a slow, obvious loop in
    Python), whether the instants run four at a time or one at a time (S = 1, 4, 7, 50), the
    moments in the order of the locations (free nodes, then supports); and with_static=False
    leaves the static outputs as they were."""
    from bridgevib.continuous._kernels.step import StaticCoefficients, Statics, crossing_statics

    beam = beam_preset("three-span 64-80-64")
    co = beam.coefficients
    rng = np.random.default_rng(S)
    na, N1, n = 3, co.node_x_m.size, co.free.size
    Q, G = rng.normal(size=(S, N1, na)), rng.normal(size=(S, N1, na))
    Y, P, Pst = rng.normal(size=(S, n)), rng.normal(size=(S, na)), rng.normal(size=na)
    J, R, Kinv, free, sup = co.J, co.R, beam.stiffness_inverse, co.free, co.supports
    coeffs = StaticCoefficients(Q, G, free, sup, J, R, Kinv)

    def total(terms):
        v = 0.0
        for t in terms:
            v += t
        return v

    def static_deflection(s, a):
        f = [total(Q[s, free[b], i] * Pst[i] for i in range(na)) for b in range(n)]
        return total(Kinv[a, b] * f[b] for b in range(n))

    def entry(A, C, p, y, s, r):  # held-node part (axles), then the nodal deflections' part
        return total([*(A[s, r, i] * p[s, i] for i in range(na)), *(C[r, free[a]] * y[s, a] for a in range(n))])

    def moments(p, y):  # in the order of the locations: the free nodes, then the supports
        return np.array([[entry(G, J, p, y, s, r) for r in (*free, *sup)] for s in range(S)])

    def reactions(p, y):
        return np.array([[entry(Q, R, p, y, s, r) for r in sup] for s in range(S)])

    Yst = np.array([[static_deflection(s, a) for a in range(n)] for s in range(S)])
    Pst_s = np.tile(Pst, (S, 1))
    ref = [Yst, moments(P, Y), moments(Pst_s, Yst), reactions(P, Y), reactions(Pst_s, Yst)]
    out = Statics(*(np.full_like(r, 7.0) for r in ref))
    crossing_statics(coeffs, Y, P, Pst, out)
    for x, r in zip(out, ref, strict=True):
        assert np.array_equal(x.view(np.int64), r.view(np.int64))
    out = Statics(*(np.full_like(r, 7.0) for r in ref))
    crossing_statics(coeffs, Y, P, Pst, out, False)
    assert np.array_equal(out.BM, ref[1]) and np.array_equal(out.Rs, ref[3])
    assert all((x == 7.0).all() for x in (out.Yst, out.BM_st, out.Rs_st))


@pytest.mark.parametrize("S,n,m", [(1, 1, 1), (2, 4, 3), (7, 9, 9), (50, 6, 5), (11, 13, 8)])
def test_modal_to_nodal_sums_in_its_stated_order(S, n, m):
    """Each nodal value of modal_to_nodal is its sum from 0.0, the terms k = 0, 1, ... added by
    one fused multiply-add each (rounded once: the exact value of a * b + c, rounded), bit for
    bit (a slow loop in exact rational arithmetic), whatever the instants and nodes left over
    from its blocks of two and four; and within a few units in the last place of NumPy's
    product (whose order its BLAS decides)."""
    from fractions import Fraction

    from bridgevib.continuous._kernels.step import modal_to_nodal

    rng = np.random.default_rng(S * 100 + n)
    q, Phi = rng.normal(size=(S, m)), rng.normal(size=(n, m))

    def fma(a, b, c):
        return float(Fraction(a) * Fraction(b) + Fraction(c))

    ref = np.empty((S, n))
    for s in range(S):
        for j in range(n):
            v = 0.0
            for k in range(m):
                v = fma(q[s, k], Phi[j, k], v)
            ref[s, j] = v
    out = np.full((S, n), 7.0)
    modal_to_nodal(q, Phi, out)
    assert np.array_equal(out.view(np.int64), ref.view(np.int64))
    np.testing.assert_allclose(out, q @ Phi.T, rtol=0, atol=4 * m * np.finfo(float).eps * np.abs(ref).max())


def test_bad_step_solution_is_named():
    from bridgevib.errors import InputError

    with pytest.raises(InputError, match="'step_solution' parameter must be 'direct' or 'iteration'; got 'newton'"):
        SolverSettings(step_solution="newton")


@pytest.mark.parametrize(
    "wheels,surface",
    [
        ([0.0, 6.0], {"type": "level"}),
        ([0.0, 6.0], {"type": "half_sine", "waves_per_span": 7, "amplitude_in": 0.5}),
        ([3.0], {"type": "half_sine", "waves_per_span": 3, "amplitude_in": 1.0}),
        ([10.0, 16.0], {"type": "iso8608", "road_class": "C", "seed": 3}),
    ],
)
def test_plate_direct_solution_equals_the_report_iteration(wheels, surface):
    from bridgevib.plate.case import build

    d = {
        "engine": "plate",
        "bridge": {"preset": "five-girder-60ft", "girder": "36WF230"},
        "vehicle": {"preset": "HS20-44", "wheel_positions_ft": wheels, "speed_mph": 50.0},
        "surface": surface,
        "solver": {"n_steps": 400, "m0": 15, "n0": 8, "n1": 6},
    }
    res = {}
    for m in ("direct", "iteration"):
        dd = dict(d, solver=dict(d["solver"], step_solution=m))
        res[m] = build(dd).run()
    for q in ("acceleration", "deflection", "moment", "interacting_force"):
        labs = res["iteration"].locations(q)
        a = np.column_stack([res["direct"].history(q, k) for k in labs])
        ref = np.column_stack([res["iteration"].history(q, k) for k in labs])
        assert np.max(np.abs(a - ref)) < 1e-9 * np.max(np.abs(ref)), q
    assert res["direct"].info["iterations_max"] == 1
