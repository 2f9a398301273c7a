"""Continuous-beam coefficients against independent references (closed forms, beam elements)."""

import numpy as np
import pytest
from fe_reference import condensed_translational_stiffness, element_moments, static_solution

from bridgevib.continuous.beam import ContinuousBeam, beam_preset, three_span_bpr
from bridgevib.errors import InputError

EI = 7.3e9
MASS = 8000.0


def make(spans, panels):
    return ContinuousBeam(tuple(spans), tuple(panels), EI, MASS, 0.02)


@pytest.mark.parametrize(
    "spans,panels",
    [
        ((20.0, 25.0), (3, 5)),
        ((15.0, 30.0, 17.0), (4, 7, 3)),
        ((10.0, 12.0, 14.0, 9.0, 11.0), (2, 3, 4, 5, 3)),
    ],
)
def test_reaction_deflection_equals_condensed_element_stiffness(spans, panels):
    b = make(spans, panels)
    c = b.coefficients
    Kfe = condensed_translational_stiffness(c.node_x_m, EI)
    # R is the upward reaction per unit downward deflection: R = -K (all panel points)
    scale = np.abs(Kfe).max()
    inner = slice(1, c.node_x_m.size - 1)  # the model never deflects the two abutments
    np.testing.assert_allclose(-c.R[:, inner], Kfe[:, inner], rtol=0, atol=1e-9 * scale)
    # restricted to the deflecting nodes it is the model's stiffness
    np.testing.assert_allclose(c.K, Kfe[np.ix_(c.free, c.free)], rtol=0, atol=1e-9 * scale)


def test_moment_deflection_coefficients_against_elements():
    b = make((15.0, 30.0, 17.0), (4, 7, 3))
    c = b.coefficients
    x = c.node_x_m
    for j in [1, 5, 9, 12]:
        # unit deflection of node j, every other panel point held: solve rotations
        from fe_reference import assemble

        K = assemble(x, EI)
        n = x.size
        u = np.zeros(2 * n)
        u[2 * j] = 1.0
        r = np.arange(1, 2 * n, 2)
        u[r] = -np.linalg.solve(K[np.ix_(r, r)], K[np.ix_(r, [2 * j])][:, 0])
        M = element_moments(x, EI, u)
        np.testing.assert_allclose(c.J[:, j], M, rtol=0, atol=1e-9 * np.abs(M).max())


def test_angle_coefficients_are_effective_flexibilities():
    # theta_r = 1/S_L + 1/S_R: rotation jump of a hinge at r under a unit moment pair,
    # checked by assembling the beam with a hinge at r and two unit opposite moments.
    b = make((15.0, 30.0, 17.0), (4, 7, 3))
    c = b.coefficients
    x = c.node_x_m
    n = x.size
    from fe_reference import element_stiffness

    for r in [3, 6, 10]:
        # dofs: y_k, theta_k, plus an extra rotation for the right side of node r
        ndof = 2 * n + 1
        K = np.zeros((ndof, ndof))
        for e in range(n - 1):
            h = x[e + 1] - x[e]
            left_rot = 2 * e + 1 if e != r else 2 * n
            idx = [2 * e, left_rot, 2 * e + 2, 2 * e + 3]
            K[np.ix_(idx, idx)] += element_stiffness(EI, h)
        F = np.zeros(ndof)
        F[2 * r + 1] = -1.0  # unit moment pair opening the hinge
        F[2 * n] = 1.0
        free = [k for k in range(ndof) if not (k % 2 == 0 and k < 2 * n)]
        u = np.zeros(ndof)
        u[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
        jump = u[2 * n] - u[2 * r + 1]
        assert c.angle[r] == pytest.approx(jump, rel=1e-9)


def test_static_influence_lines_match_exact_beam_theory():
    # two equal spans: support moment M_B = -P a (L^2 - a^2) / (4 L^2) for a load at a in span 1
    L = 20.0
    b = make((L, L), (8, 8))
    for a in [2.5, 5.0, 10.0, 15.0, 17.5]:
        Q, G = b.load_coefficients(a)
        c = b.coefficients
        mid_support = 8
        # with every panel point held the nodal moments are not the beam's: solve the
        # lumped statics K y = Q_free and add J y
        y = np.linalg.solve(c.K, Q[c.free])
        yall = np.zeros(c.node_x_m.size)
        yall[c.free] = y
        M = c.J @ yall + G
        assert M[mid_support] == pytest.approx(-a * (L**2 - a**2) / (4 * L**2), rel=1e-9)
    # three unequal spans against a fine element model (exact for nodal loads)
    b = make((15.0, 30.0, 17.0), (4, 6, 3))
    c = b.coefficients
    xfine = np.unique(np.concatenate([c.node_x_m, np.linspace(0, 62, 125)]))
    supports = [int(np.argmin(abs(xfine - s))) for s in (0.0, 15.0, 45.0, 62.0)]
    for xl in [3.75, 20.0, 40.0, 52.0]:
        Q, G = b.load_coefficients(xl)
        y = np.linalg.solve(c.K, Q[c.free])
        yall = np.zeros(c.node_x_m.size)
        yall[c.free] = y
        M = c.J @ yall + G
        k = int(np.argmin(abs(xfine - xl)))
        assert abs(xfine[k] - xl) < 1e-12
        u = static_solution(xfine, EI, supports, {k: 1.0})
        Mfe = element_moments(xfine, EI, u)
        idx = [int(np.argmin(abs(xfine - xn))) for xn in c.node_x_m]
        np.testing.assert_allclose(yall, u[2 * np.array(idx)], rtol=0, atol=1e-9 * np.abs(y).max())
        np.testing.assert_allclose(M, Mfe[idx], rtol=0, atol=1e-9 * np.abs(M).max())


def test_frequencies_converge_to_exact_continuous_beam():
    L = 25.0
    f_exact1 = np.pi / (2 * L**2) * np.sqrt(EI / MASS)  # lambda_1 = pi
    f_exact2 = 3.9266**2 / (2 * np.pi * L**2) * np.sqrt(EI / MASS)  # clamped-pinned root
    errs = []
    for n in [2, 4, 8, 16, 32]:
        f = make((L, L), (n, n)).frequencies_hz
        errs.append(abs(f[0] / f_exact1 - 1))
        if n == 32:
            assert f[1] == pytest.approx(f_exact2, rel=2e-3)
    assert all(e2 < e1 for e1, e2 in zip(errs, errs[1:], strict=False))
    assert errs[-1] < 1e-3
    # single span
    f = make((L,), (32,)).frequencies_hz[0]
    assert f == pytest.approx(f_exact1, rel=1e-3)


@pytest.mark.parametrize(
    "name,f_pub",
    [
        ("three-span 40-50-40", 5.81),
        ("three-span 48-60-48", 4.48),
        ("three-span 56-70-56", 3.75),
        ("three-span 64-80-64", 3.00),
        ("three-span 72-90-72", 2.65),
        ("three-span 80-100-80", 2.20),
        ("two-span 60-60", 3.53),
        ("two-span 80-80", 2.36),
        ("two-span 100-100", 1.73),
    ],
)
def test_report_frequencies_from_section_data(name, f_pub):
    # Tables 4.3 and 5.2: the lumped n = m = 4 model from I, W_b and E = 29000 ksi
    assert beam_preset(name).fundamental_frequency_hz == pytest.approx(f_pub, rel=0.01)


@pytest.mark.parametrize("a,lam", [(0.6, 3.84), (0.7, 3.70), (0.8, 3.54), (1.0, 3.16)])
def test_table_45_frequency_coefficients(a, lam):
    # lambda_1 read off Figure 4.1 (a few per cent): f = lambda^2/(2 pi L^2) sqrt(EI/m)
    b = three_span_bpr(80.0, a, "36WF170", n=16, m=16)
    L = 80 * 0.3048
    lam_model = np.sqrt(b.fundamental_frequency_hz * 2 * np.pi * L**2 / np.sqrt(b.EI_N_m2 / b.mass_per_length_kg_m))
    assert lam_model == pytest.approx(lam, rel=0.02)


def test_damping_ratio_in_fundamental_mode():
    b = beam_preset("three-span 64-80-64")
    f, V = b.modes
    c = b.dashpots_N_s_m
    v = V[:, 0]
    zeta = (v @ (c * v)) / (2 * 2 * np.pi * f[0] * (v @ (b.coefficients.masses_kg * v)))
    assert zeta == pytest.approx(0.02, rel=1e-12)


def test_lumped_masses_sum_to_beam_mass_minus_supports():
    b = make((15.0, 30.0, 17.0), (4, 6, 3))
    h = np.diff(b.node_x_m)
    total = MASS * b.length_m
    # the masses dropped at the supports are half a panel either side of each support
    dropped = MASS * (h[0] / 2 + h[3] / 2 + h[4] / 2 + h[9] / 2 + h[10] / 2 + h[-1] / 2)
    assert b.coefficients.masses_kg.sum() == pytest.approx(total - dropped, rel=1e-12)


@pytest.mark.parametrize(
    "kw,param",
    [
        (dict(span_lengths_m=(0.0, 10.0)), "span_lengths_m"),
        (dict(span_lengths_m=(-5.0,), panels_per_span=(4,)), "span_lengths_m"),
        (dict(panels_per_span=(0, 4)), "panels_per_span"),
        (dict(panels_per_span=(4,)), "panels_per_span"),
        (dict(EI_N_m2=0.0), "EI_N_m2"),
        (dict(mass_per_length_kg_m=-1.0), "mass_per_length_kg_m"),
        (dict(damping_ratio=1.0), "damping_ratio"),
        (dict(damping_ratio=-0.1), "damping_ratio"),
    ],
)
def test_bad_beam_input(kw, param):
    args = dict(
        span_lengths_m=(10.0, 10.0),
        panels_per_span=(4, 4),
        EI_N_m2=1e9,
        mass_per_length_kg_m=1000.0,
        damping_ratio=0.02,
    )
    args.update(kw)
    with pytest.raises(InputError, match=f"'{param}' parameter must be"):
        ContinuousBeam(**args)


def test_unknown_preset():
    with pytest.raises(InputError, match="'preset' parameter must be one of"):
        beam_preset("three-span 1-2-1")
