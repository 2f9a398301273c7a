"""Non-prismatic spans, elastic supports and damage in the continuous beam, against
independent references: PyCBA's static and modal analyses, the closed-form frequency
equation of a beam on two springs, and an Euler-Bernoulli finite-element model with
consistent masses written here."""

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.optimize import brentq

from bridgevib.continuous.beam import BeamSegment, ContinuousBeam, three_span_bpr
from bridgevib.continuous.simulate import _axle_coefficients
from bridgevib.errors import InputError

INF = float("inf")

# a three-span bridge: EI and mass per span, a haunch over pier 1 (EI_factor and mass_factor,
# crossing the pier) and one over pier 2 (its own EI), springs under the piers; both haunches'
# ends cut panels (2 m panels with 10, 15, 10 panels: 17, 23, 46.5 and 53.5 m are inside panels)
SPANS = (20.0, 30.0, 20.0)
EI_SPANS = (2.0e9, 3.0e9, 2.2e9)
MASS_SPANS = (9000.0, 11000.0, 9500.0)
SEGMENTS = (BeamSegment(17.0, 23.0, EI_factor=1.6, mass_factor=1.3), BeamSegment(46.5, 53.5, EI_N_m2=4.5e9))
SPRINGS = (INF, 4.0e8, 6.0e8, INF)
AXLES = ((8.3, 35e3), (12.6, 140e3), (21.9, 140e3), (47.2, 140e3))  # (x m, load N): a truck's


def bridge(n=10, segments=SEGMENTS, springs=SPRINGS):
    return ContinuousBeam(
        SPANS, (n, n * 3 // 2, n), EI_SPANS, MASS_SPANS, 0.02, "test", segments=segments, support_stiffness_N_m=springs
    )


def _pycba_model(loads, extra_cuts=()):
    """The same bridge in PyCBA: every span split into prismatic members at the haunches' ends
    (and at ``extra_cuts``, nodes where its results are wanted exactly)."""
    import pycba

    cuts = sorted({0.0, 20.0, 50.0, 70.0, 17.0, 23.0, 46.5, 53.5} | {float(c) for c in extra_cuts})
    mid = 0.5 * (np.array(cuts[:-1]) + np.array(cuts[1:]))
    EI, mass = [], []
    for x in mid:
        k = 0 if x < 20 else (1 if x < 50 else 2)
        e, m = EI_SPANS[k], MASS_SPANS[k]
        for s in SEGMENTS:
            if s.from_m < x < s.to_m:
                e = s.EI_N_m2 if s.EI_N_m2 is not None else s.EI_factor * e
                m *= s.mass_factor
        EI.append(e)
        mass.append(m)
    springs = {0.0: -1, 20.0: SPRINGS[1], 50.0: SPRINGS[2], 70.0: -1}
    R = []
    for c in cuts:
        R += [springs.get(c, 0), 0]
    LM = []
    for x, P in loads:
        i = int(np.searchsorted(cuts, x)) - 1
        LM.append([i + 1, 2, P, x - cuts[i]])
    ba = pycba.BeamAnalysis(np.diff(cuts), EI, R, LM)
    return pycba, ba, mass


def _static_response(beam, loads):
    """Nodal moments, support reactions and free-node deflections of ``beam`` under point loads,
    from its coefficients (the statics the crossing uses: K^-1, J, R and the load coefficients)."""
    c = beam.coefficients
    Q = sum(P * beam.load_coefficients(x)[0] for x, P in loads)
    G = sum(P * beam.load_coefficients(x)[1] for x, P in loads)
    y = beam.stiffness_inverse @ Q[c.free]
    BM = G + c.J[:, c.free] @ y
    Rs = Q[c.supports] + c.R[np.ix_(c.supports, c.free)] @ y
    return BM, Rs, y


def _prismatic_on_both_paths(damping_ratio=None):
    """The report's 64-80-64 ft beam, and the same beam sent down the members' path by a
    segment of EI_factor 1."""
    b = three_span_bpr()
    g = ContinuousBeam(
        b.span_lengths_m,
        b.panels_per_span,
        b.EI_N_m2,
        b.mass_per_length_kg_m,
        b.damping_ratio if damping_ratio is None else damping_ratio,
        "g",
        (BeamSegment(1.0, 3.0, EI_factor=1.0),),
    )
    return b, g


def test_general_path_equals_the_prismatic_kernels_on_a_prismatic_rigid_bridge():
    """The members' kernels and the condensation on a prismatic beam on rigid supports (a
    segment of EI_factor 1 sends it down that path) give the report kernels' coefficients to
    round-off; the prismatic beam itself stays on the report's kernels."""
    b, g = _prismatic_on_both_paths(0.02)
    assert b.is_prismatic and not g.is_prismatic
    cb, cg = b.coefficients, g.coefficients
    for f in (
        "effective_stiffness_left",
        "effective_stiffness_right",
        "carry_over_left",
        "carry_over_right",
        "K",
        "masses_kg",
    ):
        a, z = getattr(cb, f), getattr(cg, f)
        assert np.max(np.abs(a - z)) <= 1e-14 * np.max(np.abs(a)), f
    for f in ("J", "R"):  # the free nodes' columns (the statics read those)
        a, z = getattr(cb, f)[:, cb.free], getattr(cg, f)[:, cg.free]
        assert np.max(np.abs(a - z)) <= 1e-14 * np.max(np.abs(a)), f
    np.testing.assert_allclose(g.frequencies_hz, b.frequencies_hz, rtol=1e-13)
    x = np.linspace(-1.0, b.length_m + 1.0, 41)[:, None] - np.array([0.0, 4.27, 9.1])[None, :]
    o1, _ = _axle_coefficients(b, x, False, True)
    o2 = g.member_axle_coefficients(x, False, True)
    for f in o1._fields:
        a, z = getattr(o1, f), getattr(o2, f)
        assert np.max(np.abs(a - z)) <= 1e-13 * np.max(np.abs(a)), f


def test_statics_equal_pycba_with_haunches_springs_and_per_span_sections():
    """Reactions (rigid abutments and the piers' spring forces) and the moments at every panel
    point under a truck's axle loads equal PyCBA's to 1e-9 relative."""
    _, ba, _ = _pycba_model(AXLES)
    ba.analyze()
    res = ba.beam_results
    beam = bridge(10)
    BM, Rs, y = _static_response(beam, AXLES)
    theirs = np.array([res.R[0], res.Rs[0], res.Rs[1], res.R[1]])  # upward
    np.testing.assert_allclose(Rs, theirs, rtol=1e-9)
    assert abs(Rs.sum() - sum(P for _, P in AXLES)) <= 1e-9 * Rs.sum()
    M = np.interp(beam.coefficients.node_x_m, res.results.x, res.results.M)
    assert np.max(np.abs(BM - M)) <= 1e-9 * np.max(np.abs(M))
    # the springs' deflections are their forces over their stiffnesses (PyCBA: upward negative)
    sup_defl = beam.support_deflections_m(Rs[None, :])[0]
    np.testing.assert_allclose(sup_defl[1:3], -res.D[[4, 10]], rtol=1e-9)
    assert sup_defl[0] == 0.0 and sup_defl[3] == 0.0


def test_frequencies_equal_pycba_modal_analysis():
    """The first five frequencies of the lumped beam (20, 30, 20 panels) agree with PyCBA's
    consistent-mass modal analysis (the prismatic members refined 16 times) within 0.5 %."""
    pycba, ba, mass = _pycba_model(AXLES)
    from pycba.modal import solve_modal

    theirs = solve_modal(ba.beam, mass, n_modes=5, nseg=16).f
    ours = bridge(20).frequencies_hz[:5]
    np.testing.assert_allclose(ours, theirs, rtol=5e-3)
    # and they converge on them with the panels
    coarse = bridge(10).frequencies_hz[:5]
    assert np.all(np.abs(ours / theirs - 1) < np.abs(coarse / theirs - 1) + 1e-5)


def _spring_frequencies(EI, m, L, k, n_roots):
    """The closed form: a simple span on two equal springs k (ends free to rotate), modes
    W = A sin u + B cos u + C sinh u + D cosh u, u = lambda x / L; W''(0) = W''(L) = 0,
    lambda^3 W'''(0) + kappa W(0) = 0, -lambda^3 W'''(L) + kappa W(L) = 0, kappa = k L^3 / EI;
    f = lambda^2 / (2 pi L^2) sqrt(EI / m), the roots of the determinant by brentq."""
    kappa = k * L**3 / EI

    def det(lam):
        s, c, sh, ch = np.sin(lam), np.cos(lam), np.sinh(lam), np.cosh(lam)
        l3 = lam**3
        M = np.array(
            [
                [0.0, -1.0, 0.0, 1.0],  # W''(0)
                [-s, -c, sh, ch],  # W''(L)
                [-l3 + 0.0, kappa, l3, kappa],  # l^3 W'''(0) + kappa W(0)
                [l3 * c + kappa * s, -l3 * s + kappa * c, -l3 * ch + kappa * sh, -l3 * sh + kappa * ch],
            ]
        )
        M[1] /= ch
        M[3] /= ch * max(l3, kappa)
        return np.linalg.det(M)

    grid = np.linspace(0.05, 4.0 * (n_roots + 1), 4000)
    vals = [det(g) for g in grid]
    roots = [brentq(det, a, b) for a, b, fa, fb in zip(grid, grid[1:], vals, vals[1:], strict=False) if fa * fb < 0]
    return np.array(roots[:n_roots]) ** 2 / (2 * np.pi * L**2) * np.sqrt(EI / m)


def test_one_span_on_two_springs_against_the_closed_form():
    EI, m, L, k = 3.0e9, 10000.0, 25.0, 1.0e8  # kappa = k L^3 / EI = 520.8
    ref = _spring_frequencies(EI, m, L, k, 3)
    rigid = np.array([1, 4, 9]) * np.pi / (2 * L**2) * np.sqrt(EI / m)
    assert np.all(ref < rigid * 0.999)  # the springs matter
    beam = ContinuousBeam((L,), (240,), EI, m, 0.02, "sprung", support_stiffness_N_m=(k, k))
    ours = beam.frequencies_hz[:3]
    np.testing.assert_allclose(ours, ref, rtol=5e-3)
    # the supports carry no mass (their tributary half panels are dropped, as at a rigid
    # support): the error falls as 1 / panels, halving when the panels double
    half = ContinuousBeam((L,), (120,), EI, m, 0.02, "sprung", support_stiffness_N_m=(k, k)).frequencies_hz[:3]
    ratio = (half / ref - 1) / (ours / ref - 1)
    assert np.all((ratio > 1.8) & (ratio < 2.2))
    # a very stiff spring is the rigid support
    stiff = ContinuousBeam((L,), (80,), EI, m, 0.02, "stiff", support_stiffness_N_m=(1e16, 1e16))
    rigid_beam = ContinuousBeam((L,), (80,), EI, m, 0.02, "rigid")
    np.testing.assert_allclose(stiff.frequencies_hz[:3], rigid_beam.frequencies_hz[:3], rtol=1e-7)


def _fe_frequencies(x, EI_el, m_el, n):
    """Euler-Bernoulli elements (consistent masses) on simple supports at the ends of a
    two-span beam; x the element nodes, per element EI and mass per length; pier at the
    node x = 30."""
    nn = x.size
    K = np.zeros((2 * nn, 2 * nn))
    M = np.zeros((2 * nn, 2 * nn))
    for e in range(nn - 1):
        h = x[e + 1] - x[e]
        k = (
            EI_el[e]
            / h**3
            * np.array(
                [
                    [12, 6 * h, -12, 6 * h],
                    [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                    [-12, -6 * h, 12, -6 * h],
                    [6 * h, 2 * h * h, -6 * h, 4 * h * h],
                ]
            )
        )
        mm = (
            m_el[e]
            * h
            / 420
            * np.array(
                [
                    [156, 22 * h, 54, -13 * h],
                    [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                    [54, 13 * h, 156, -22 * h],
                    [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
                ]
            )
        )
        idx = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
        K[np.ix_(idx, idx)] += k
        M[np.ix_(idx, idx)] += mm
    fixed = {0, 2 * (nn - 1), 2 * int(np.argmin(np.abs(x - 30.0)))}
    keep = [i for i in range(2 * nn) if i not in fixed]
    w2 = eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)[:n]
    return np.sqrt(w2) / (2 * np.pi)


def test_damage_lowers_the_frequencies_as_a_finite_element_model():
    """20 % less EI over a tenth of span 2 of a 30 + 30 m bridge (27 to 30 m along span 2,
    ends inside panels): the frequencies, damaged and intact, agree with the FE model within
    0.5 %, and so do their shifts (within 0.05 % of the frequency)."""
    EI, m = 2.5e9, 10000.0
    lo, hi = 30.0 + 13.7, 30.0 + 16.7
    intact = ContinuousBeam((30.0, 30.0), (24, 24), EI, m, 0.02, "intact")
    damaged = ContinuousBeam(
        (30.0, 30.0), (24, 24), EI, m, 0.02, "damaged", damage=(BeamSegment(lo, hi, EI_factor=0.8),)
    )
    x = np.unique(np.concatenate([np.linspace(0, 60, 241), [lo, hi]]))
    mid = 0.5 * (x[:-1] + x[1:])
    EI_el = np.where((mid > lo) & (mid < hi), 0.8 * EI, EI)
    fe_i = _fe_frequencies(x, np.full(mid.size, EI), np.full(mid.size, m), 4)
    fe_d = _fe_frequencies(x, EI_el, np.full(mid.size, m), 4)
    ours_i, ours_d = intact.frequencies_hz[:4], damaged.frequencies_hz[:4]
    np.testing.assert_allclose(ours_i, fe_i, rtol=5e-3)
    np.testing.assert_allclose(ours_d, fe_d, rtol=5e-3)
    assert np.all(fe_d < fe_i) and np.all(ours_d < ours_i)
    np.testing.assert_allclose(ours_d / ours_i, fe_d / fe_i, atol=5e-4)


def test_a_cut_panel_integrates_the_piecewise_EI_exactly():
    """A segment that ends inside a panel: the panel's flexibilities are the integrals of its
    two pieces (closed form), and the masses take the segment's mass_factor by length."""
    L, n, EI, m = 10.0, 5, 1.0e9, 1000.0  # 2 m panels; the segment from 3.5 m cuts panel 2 (2-4 m)
    b = ContinuousBeam(
        (L,), (n,), EI, m, 0.02, "cut", segments=(BeamSegment(3.5, 10.0, EI_factor=2.0, mass_factor=3.0),)
    )
    mb = b.members
    h, e = 2.0, 1.5  # panel 2: EI from 0 to 1.5 m, 2 EI from 1.5 to 2 m

    def integral(f, a, c, ei):
        t = np.linspace(a, c, 20001)
        w = f(t) / ei
        return np.sum((w[1:] + w[:-1]) * np.diff(t)) / 2  # trapezoid of a smooth quadratic

    F11 = integral(lambda t: (1 - t / h) ** 2, 0, e, EI) + integral(lambda t: (1 - t / h) ** 2, e, h, 2 * EI)
    F12 = integral(lambda t: (1 - t / h) * t / h, 0, e, EI) + integral(lambda t: (1 - t / h) * t / h, e, h, 2 * EI)
    F22 = integral(lambda t: (t / h) ** 2, 0, e, EI) + integral(lambda t: (t / h) ** 2, e, h, 2 * EI)
    np.testing.assert_allclose([mb.F11[2], mb.F12[2], mb.F22[2]], [F11, F12, F22], rtol=1e-7)
    # an exact polynomial integral: two-point Gauss on each piece, against the closed form
    F22_exact = (e**3 / 3) / h**2 / EI + ((h**3 - e**3) / 3) / h**2 / (2 * EI)
    assert mb.F22[2] == pytest.approx(F22_exact, rel=1e-14)
    assert mb.F11[1] == pytest.approx(h / (3 * EI), rel=1e-14)  # an uncut panel: prismatic
    # node 2 (x = 4 m) has 1 m either side: 0.5 m at m, 1.5 m at 3 m
    np.testing.assert_allclose(
        b.coefficients.masses_kg, [2 * m, 0.5 * m + 1.5 * 3 * m, 2 * 3 * m, 2 * 3 * m], rtol=1e-14
    )


@pytest.mark.parametrize(
    "kw, key",
    [
        (
            {"segments": (BeamSegment(2.0, 6.0, EI_factor=2.0), BeamSegment(5.0, 8.0, EI_factor=2.0))},
            "segments[1].from_m",
        ),
        ({"segments": (BeamSegment(2.0, 26.0, EI_factor=2.0),)}, "segments[0].to_m"),
        ({"damage": (BeamSegment(2.0, 6.0, EI_factor=1.2),)}, "damage[0].EI_factor"),
        ({"support_stiffness_N_m": (1e8, 0.0)}, "support_stiffness_N_m[1]"),
        ({"support_stiffness_N_m": (1e8, 1e8, 1e8)}, "support_stiffness_N_m"),
        ({"EI_N_m2": (1e9, 2e9)}, "EI_N_m2"),
    ],
)
def test_bad_model_inputs(kw, key):
    args = {"EI_N_m2": 1e9}
    args.update(kw)
    with pytest.raises(InputError) as e:
        ContinuousBeam((25.0,), (10,), mass_per_length_kg_m=1000.0, **args)
    assert e.value.parameter == key


CASE = """engine = "continuous"
[bridge]
spans_m = [20, 20]
panels = 8
EI_N_m2 = [2e9, 2.5e9]
weight_kN_m = [88.26, 93.16]
support_stiffness_kN_m = ["inf", 400000, "inf"]
[[bridge.segments]]
from_m = 17.0
to_m = 23.0
EI_factor = 1.5
mass_factor = 1.2
[[bridge.damage]]
from_m = 27
to_m = 29
EI_factor = 0.8
[vehicle]
preset = "typical 2-axle"
speed_m_s = 12
[solver]
n_steps = 900
"""


def test_a_case_file_builds_the_beam_and_reports_the_supports_deflections(tmp_path):
    """The case keys give the same beam as the model built directly (SI, lists per span,
    segments, damage, springs); the supports' deflections are the reactions over the springs,
    in SI and US columns."""
    import tomllib

    from bridgevib.case import build_case, run_case
    from bridgevib.units import IN

    d = tomllib.loads(CASE)
    case = build_case(d)
    g = 9.80665
    direct = ContinuousBeam(
        (20.0, 20.0),
        (8, 8),
        (2e9, 2.5e9),
        (88.26e3 / g, 93.16e3 / g),
        0.02,
        case.beam.name,
        (BeamSegment(17.0, 23.0, EI_factor=1.5, mass_factor=1.2),),
        (BeamSegment(27.0, 29.0, EI_factor=0.8),),
        (INF, 4e8, INF),
    )
    np.testing.assert_allclose(case.beam.frequencies_hz, direct.frequencies_hz, rtol=1e-13)
    p = case.parameters()
    assert p["bridge_damage_0_EI_factor"] == 0.8 and p["bridge_segments_0_mass_factor"] == 1.2
    assert p["bridge_support_stiffness_kN_m"] == "inf,400000,inf"
    r = run_case(d)
    lab, Rs = r.histories["reaction"]
    _, ys = r.histories["support_deflection"]
    np.testing.assert_array_equal(ys[:, [0, 2]], 0.0)
    np.testing.assert_allclose(ys[:, 1], Rs[:, 1] / 4e8, rtol=1e-14)
    assert ys[:, 1].max() > 1e-4  # the pier settles under the truck
    peaks = r.peaks("us").set_index("location")
    assert peaks.loc["support 2", "support_deflection_in"] == pytest.approx(
        peaks.loc["support 2", "support_deflection_m"] / IN, rel=1e-12
    )


def test_a_crossing_on_the_members_path_equals_the_prismatic_crossing():
    """A whole crossing (a vehicle, sections inside panels) on the members' kernel of a
    prismatic rigid beam: every history equals the report kernels' to 1e-12 of its peak."""
    from bridgevib.continuous.simulate import simulate_continuous
    from bridgevib.continuous.vehicle import vehicle_preset
    from bridgevib.results import OutputRequest

    b, g = _prismatic_on_both_paths()
    v = vehicle_preset("HS20-44")
    out = OutputRequest((0.3, 0.5))
    r1 = simulate_continuous(b, v, output=out)
    r2 = simulate_continuous(g, v, output=out)
    assert r1.histories.keys() == r2.histories.keys()
    for q, (lab, a) in r1.histories.items():
        lab2, z = r2.histories[q]
        assert lab == lab2
        assert np.max(np.abs(a - z)) <= 1e-12 * max(np.max(np.abs(a)), 1e-30), q


def test_deflections_under_axles_in_cut_panels_equal_pycba():
    """The deflection under each axle, H_y y + H_P P, with axles inside panels that a haunch's
    end cuts (two of them in one such panel, the cut between them): PyCBA's nodal deflections
    (a node at every axle) to 1e-9 of the largest."""
    loads = ((16.3, 100e3), (17.6, 120e3), (23.4, 90e3), (47.2, 140e3))
    import pycba

    _, ba0, _ = _pycba_model(loads)
    # the same members, split again at the axles so that PyCBA gives their deflections exactly
    cuts = sorted({0.0, 20.0, 50.0, 70.0, 17.0, 23.0, 46.5, 53.5} | {x for x, _ in loads})
    mid = 0.5 * (np.array(cuts[:-1]) + np.array(cuts[1:]))
    old_cuts = np.concatenate([[0.0], np.cumsum(ba0.beam.mbr_lengths)])
    EI = [float(ba0.beam.mbr_EIs[int(np.searchsorted(old_cuts, x)) - 1]) for x in mid]
    springs = {0.0: -1, 20.0: SPRINGS[1], 50.0: SPRINGS[2], 70.0: -1}
    R = []
    for c in cuts:
        R += [springs.get(c, 0), 0]
    LM = [[cuts.index(x), 2, P, x - cuts[cuts.index(x) - 1]] for x, P in loads]  # at each member's end
    ba = pycba.BeamAnalysis(np.diff(cuts), EI, R, LM)
    ba.analyze()
    theirs = np.array([-ba.beam_results.D[2 * cuts.index(x)] for x, _ in loads])  # downward
    beam = bridge(10)
    xs = np.array([[x for x, _ in loads]])
    P = np.array([P for _, P in loads])
    out = beam.member_axle_coefficients(xs, False, True)
    y = beam.stiffness_inverse @ (out.QfB[0] @ P)
    ours = out.HyB[0] @ y + out.Hpp[0] @ P
    assert np.max(np.abs(ours - theirs)) <= 1e-9 * np.max(np.abs(theirs))


def test_a_crossings_static_response_on_springs_equals_pycba():
    """Moving forces over the three-span bridge with haunches and springs: at instants with
    the forces on the bridge, the crossing's static reactions (spring forces), its supports'
    static deflections and its static moments at the panel points and at a section inside a
    cut panel equal PyCBA's static analysis of the forces there to 1e-9."""
    from bridgevib.continuous.simulate import simulate_continuous
    from bridgevib.continuous.traffic import MovingForces
    from bridgevib.results import OutputRequest

    beam = bridge(10)
    forces = MovingForces((35e3, 140e3, 140e3), (0.0, 4.3, 13.6), 20.0)
    r = simulate_continuous(beam, forces, output=OutputRequest((16.9 / 70.0,)))
    _, Rs = r.histories["static_reaction"]
    _, ys = r.histories["static_support_deflection"]
    labels, M = r.histories["static_moment"]
    x_front = r.x_over_Lb * beam.length_m
    co = beam.coefficients
    at = np.concatenate([co.node_x_m[co.free_then_supports], [16.9]])
    checked = 0
    for s in np.flatnonzero((x_front > 14.0) & (x_front < 69.0))[::40]:
        loads = [(x_front[s] - o, P) for P, o in zip(forces.forces_N, forces.offsets_m, strict=True)]
        loads = [(x, P) for x, P in loads if 0.0 < x < beam.length_m]
        extra = [c for c in at if all(abs(c - x) > 1e-6 for x, _ in loads)]
        _, ba, _ = _pycba_model(loads, extra)
        ba.analyze()
        res = ba.beam_results
        theirs_R = np.array([res.R[0], res.Rs[0], res.Rs[1], res.R[1]])
        np.testing.assert_allclose(Rs[s], theirs_R, rtol=1e-9, atol=1e-9 * np.abs(theirs_R).max())
        cuts = np.concatenate([[0.0], np.cumsum(ba.beam.mbr_lengths)])
        piers = [2 * int(np.argmin(np.abs(cuts - x))) for x in (20.0, 50.0)]
        np.testing.assert_allclose(ys[s, 1:3], -res.D[piers], rtol=1e-9)
        theirs_M = np.interp(at, res.results.x, res.results.M)
        assert np.max(np.abs(M[s] - theirs_M)) <= 1e-9 * np.max(np.abs(theirs_M))
        checked += 1
    assert checked >= 5
