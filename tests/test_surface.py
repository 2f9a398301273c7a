"""Road profiles shared by both engines."""

import numpy as np
import pytest

from bridgevib.errors import InputError
from bridgevib.surface import (
    ISO8608_GD_N0,
    HalfSineProfile,
    ISO8608Profile,
    LevelSurface,
    MeasuredProfile,
    surface_from_dict,
)


def test_half_sine_waves_per_span_first_wave_up_zero_at_supports():
    p = HalfSineProfile(3, 0.0127).bind([19.5, 24.4, 19.5])
    edges = np.array([0.0, 19.5, 43.9, 63.4])
    np.testing.assert_allclose(p.elevation(edges), 0.0, atol=1e-15)
    for a, L in zip(edges[:-1], [19.5, 24.4, 19.5], strict=True):
        assert p.elevation(a + L / 6) == pytest.approx(0.0127)  # crest of the first wave, upward
        assert p.elevation(a + L / 2) == pytest.approx(-0.0127)  # the second wave is downward
    assert p.elevation(-1.0) == 0.0 and p.elevation(70.0) == 0.0  # level approach
    # curvature = second derivative of the elevation
    x = np.linspace(1.0, 60.0, 50)
    h = 1e-4
    fd = (p.elevation(x + h) - 2 * p.elevation(x) + p.elevation(x - h)) / h**2
    np.testing.assert_allclose(p.curvature(x), fd, rtol=1e-4, atol=1e-6)


def test_measured_profile_spline_interpolates_and_reproduces_a_line():
    st = [0.0, 2.0, 5.0, 9.0, 10.0]
    el = [0.0, 0.004, -0.002, 0.003, 0.0]
    p = MeasuredProfile(tuple(st), tuple(el))
    np.testing.assert_allclose(p.elevation(st), el, atol=1e-15)
    line = MeasuredProfile((0.0, 1.0, 3.0, 4.0), (0.0, 0.001, 0.003, 0.004))
    np.testing.assert_allclose(line.elevation([0.5, 2.0, 3.5]), [0.0005, 0.002, 0.0035], atol=1e-15)
    np.testing.assert_allclose(line.curvature([0.5, 2.0]), 0.0, atol=1e-12)
    assert p.elevation(12.0) == 0.0


@pytest.mark.parametrize(
    "st,el,param",
    [
        ((0.0, 2.0, 2.0), (0.0, 0.0, 0.0), "stations_m"),
        ((0.0, 3.0, 1.0), (0.0, 0.0, 0.0), "stations_m"),
        ((0.0, 1.0), (0.0,), "elevations_m"),
    ],
)
def test_measured_profile_bad_tables(st, el, param):
    with pytest.raises(InputError, match=f"'{param}' parameter must be"):
        MeasuredProfile(st, el)


def test_iso8608_class_values_are_geometric_means():
    assert ISO8608_GD_N0["A"] == pytest.approx(16e-6)
    assert ISO8608_GD_N0["C"] == pytest.approx(256e-6)
    assert ISO8608_GD_N0["H"] == pytest.approx(262144e-6)


def test_iso8608_same_seed_same_profile_and_variance_matches_psd():
    L = 2000.0
    a = ISO8608Profile("C", seed=7, n_harmonics=800).bind([L])
    b = ISO8608Profile("C", seed=7, n_harmonics=800).bind([L])
    c = ISO8608Profile("C", seed=8, n_harmonics=800).bind([L])
    x = np.linspace(0, L, 40001)
    za, zb, zc = a.elevation(x), b.elevation(x), c.elevation(x)
    np.testing.assert_array_equal(za, zb)
    assert np.max(np.abs(za - zc)) > 1e-3
    assert za[0] == pytest.approx(0.0, abs=1e-15) and za[-1] == pytest.approx(0.0, abs=1e-12)
    # variance of the sum of cosines = integral of the one-sided PSD Gd(n) over the band; checked
    # on a band of short waves, where 2 km hold many cycles and many beats of neighbouring harmonics
    # (of the random process before the line through its values at the abutments is removed)
    band = ISO8608Profile("C", seed=7, n_min_cycles_m=0.5, n_max_cycles_m=2.83, n_harmonics=200).bind([L])
    n = np.geomspace(0.5, 2.83, 20001)
    expected = np.sum(0.5 * (band.psd(n[1:]) + band.psd(n[:-1])) * np.diff(n))
    raw = band._raw(x, 0, 0.0, L)  # summed as elevation() sums it (the abutments term by term)
    assert np.mean(raw**2) == pytest.approx(expected, rel=0.02)
    # on the deck the deviation is measured from the line through the abutments: raw minus a line
    diff = raw - band.elevation(x)
    np.testing.assert_allclose(np.diff(diff, 2), 0.0, atol=1e-15)
    # one class up: four times the PSD, twice the r.m.s.
    d = ISO8608Profile("D", seed=7, n_harmonics=800).bind([L])
    assert np.std(d.elevation(x)) == pytest.approx(2 * np.std(za), rel=1e-9)


def _sum_of_cosines_numpy(profile, x, deriv=0):
    """The slow reference: every cosine at every position, in NumPy (an outer product of
    positions by harmonics, then cos)."""
    n, amp, phase = profile._components()
    arg = 2.0 * np.pi * np.multiply.outer(np.asarray(x, dtype=float), n) + phase
    if deriv == 0:
        return (amp * np.cos(arg)).sum(axis=-1)
    if deriv == 1:
        return (-(2.0 * np.pi * n) * amp * np.sin(arg)).sum(axis=-1)
    return (-((2.0 * np.pi * n) ** 2) * amp * np.cos(arg)).sum(axis=-1)


def _crossing_positions(L, n_steps, offsets, v_dt):
    front = v_dt * np.arange(n_steps + 1)
    return front[:, None] - np.asarray(offsets)[None, :]


@pytest.mark.parametrize("seed, n_harmonics", [(1, 400), (2, 400), (5, 100), (9, 1000)])
def test_iso8608_profile_equals_the_sum_of_cosines_term_by_term(seed, n_harmonics):
    p = ISO8608Profile("B", seed=seed, n_harmonics=n_harmonics).bind([19.5072, 24.384, 19.5072])
    L = p.length_m
    # the axles of a crossing (uniform steps, partly off the bridge), the plate's single wheel
    # line (uniform, clipped at the far abutment), scattered points, a short array, a scalar
    rng = np.random.default_rng(seed)
    xs = [
        _crossing_positions(L, 2000, [0.0, 3.6576, 12.8016], (L + 12.8016) / 2000),
        np.minimum(np.arange(401) * (L / 400.0) * 1.001, L),
        rng.uniform(-5.0, L + 5.0, (300, 2)),
        np.linspace(0.0, L, 7),
        np.array(31.7),
        # a crossing the other way (negative steps), and two vehicles of different steps (two grids)
        L - _crossing_positions(L, 2000, [0.0, -3.6576, -12.8016], (L + 12.8016) / 2000),
        np.stack([np.linspace(-2.0, L + 2.0, 1801), np.linspace(L + 7.0, -9.0, 1801) * 0.9], axis=1),
    ]
    r0, r1 = _sum_of_cosines_numpy(p, np.array([0.0, L]))
    for x in xs:
        on = (x >= 0) & (x <= L)
        ref = np.where(on, _sum_of_cosines_numpy(p, x) - (r0 + (r1 - r0) * x / L), 0.0)
        ref_c = np.where(on, _sum_of_cosines_numpy(p, x, 2), 0.0)
        ref_a = _sum_of_cosines_numpy(p, x) - (r0 + (r1 - r0) * x / L)
        ref_s = _sum_of_cosines_numpy(p, x, 1) - (r1 - r0) / L
        for got, want in (
            (p.elevation(x), ref),
            (p.curvature(x), ref_c),
            (p.approach_elevation(x), ref_a),
            (p.approach_slope(x), ref_s),
        ):
            assert got.shape == want.shape
            scale = np.max(np.abs(want))
            assert np.max(np.abs(got - want)) <= 1e-12 * scale
            assert np.all(got[~np.broadcast_to(on, want.shape)] == 0.0) or want is ref_a or want is ref_s


def _sum_of_cosines_long(profile, x):
    """The profile's sum of cosines in extended precision (np.longdouble: 64-bit significands on
    x86), to measure errors well below the float64 sum's own."""
    n, amp, phase = (np.asarray(a, dtype=np.longdouble) for a in profile._components())
    two_pi = 2 * np.longdouble("3.14159265358979323846264338327950288")
    arg = two_pi * np.multiply.outer(np.asarray(x, dtype=np.longdouble), n) + phase
    return (amp * np.cos(arg)).sum(axis=-1)


@pytest.mark.skipif(np.finfo(np.longdouble).nmant < 60, reason="needs an extended-precision long double")
@pytest.mark.parametrize("seed", [3, 123456789])
def test_iso8608_profile_within_1e13_of_the_exact_sum(seed):
    """The NUFFT's own error, far inside the 1e-12 bound: each source is placed on the grid from
    theta = w h itself (2 pi - theta would carry 2 pi's rounding into the phase j theta, up to
    M/2 times: 2-4e-13 on 2000 steps, 1e-12 on 5000, as before), the Gaussian's half-width and
    the oversampling hold its truncation and aliasing below 1e-14 at the worst ratio of grid to
    run, 2 (M a power of 2), and at nearly 4 (one past it)."""
    p = ISO8608Profile("B", seed=seed, n_harmonics=400).bind([19.5072, 24.384, 19.5072])
    L = p.length_m
    for x in (
        _crossing_positions(L, 2000, [0.0, 3.6576, 12.8016], (L + 12.8016) / 2000),
        np.linspace(0.001, L - 0.001, 5000),
        np.arange(2048) / 32.0,  # an exact grid of M = 2048: N = 4096, ratio 2
        np.arange(2049) / 32.0,  # M = 2050: N = 8192, ratio 4.0
    ):
        want = _sum_of_cosines_long(p, x).astype(float)
        got = p._raw(x)
        assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(want))


def test_iso8608_a_narrower_gaussian_would_show():
    """The error the test above bounds is the spreading's when the Gaussian is too narrow: half
    the half-width errs by far more than 1e-12 (so the bound can fail)."""
    import bridgevib.surface as surface

    p = ISO8608Profile("B", seed=3, n_harmonics=400).bind([19.5072, 24.384, 19.5072])
    x = np.arange(2048) / 32.0
    want = _sum_of_cosines_numpy(p, x)
    hw = surface._NUFFT_HALF_WIDTH
    try:
        surface._NUFFT_HALF_WIDTH = hw // 2
        err = np.max(np.abs(p._raw(x) - want)) / np.max(np.abs(want))
    finally:
        surface._NUFFT_HALF_WIDTH = hw
    assert err > 1e-10


def test_iso8608_phases_are_numpys_default_rng():
    """The profile's phases are NumPy's default_rng(seed).uniform(0, 2 pi, n), bit for bit."""
    seeds = [0, 1, 7, 2**32, 2**64 + 3]
    seeds += [int(s) for s in np.random.default_rng(11).integers(0, 2**63, 20)]
    for seed in seeds:
        for n_harmonics in (1, 400):
            p = ISO8608Profile("B", seed=seed, n_harmonics=n_harmonics)
            np.testing.assert_array_equal(
                p._components()[2], np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, n_harmonics)
            )


def test_iso8608_bind_is_replace_of_the_length():
    from dataclasses import replace

    p = ISO8608Profile("C", seed=5, n_harmonics=300, gd_n0_m3=1e-4)
    b = p.bind([10.0, 20.0])
    assert b == replace(p, length_m=30.0) and hash(b) == hash(replace(p, length_m=30.0))
    assert p.length_m == 0.0  # unchanged
    with pytest.raises(InputError, match="'length_m' parameter must be >= 0"):
        p.bind([-50.0])


def test_iso8608_crossing_positions_take_the_fft_path():
    """The uniform run of each axle is found (else the sum would be taken term by term)."""
    from bridgevib._kernels.surface import cosine_sum_runs

    L = 63.3984
    x = np.ascontiguousarray(_crossing_positions(L, 2000, [0.0, 3.6576, 12.8016], (L + 12.8016) / 2000))
    start = np.zeros(3, dtype=np.int64)
    length = np.zeros(3, dtype=np.int64)
    cosine_sum_runs(x, 0.0, L, 64, start, length)
    on = (x >= 0) & (x <= L)
    np.testing.assert_array_equal(length, on.sum(axis=0))
    np.testing.assert_array_equal(start, np.argmax(on, axis=0))
    # a step that breaks the uniform spacing ends a run
    y = x.copy()
    y[1000, 1] += 1e-6
    cosine_sum_runs(y, 0.0, L, 64, start, length)
    assert length[1] < on[:, 1].sum() - 100 and length[0] == on[:, 0].sum()


def test_surface_from_dict_units_and_errors():
    p = surface_from_dict({"type": "half_sine", "waves_per_span": 4, "amplitude_in": 0.5})
    assert p.amplitude_m == pytest.approx(0.0127)
    assert isinstance(surface_from_dict({}), LevelSurface)
    with pytest.raises(InputError, match=r"\[surface\] type must be one of 'level', .*; got 'bumpy'"):
        surface_from_dict({"type": "bumpy"})
    with pytest.raises(InputError, match=r"\[surface\] road_class must be one of 'A', .*; got 'Z'"):
        surface_from_dict({"type": "iso8608", "road_class": "Z"})
    with pytest.raises(InputError, match=r"\[surface\] waves is not a key of a 'half_sine' \[surface\]; did you mean"):
        surface_from_dict({"type": "half_sine", "waves": 4, "amplitude_in": 0.5})


def test_iso8608_layout_kept_is_the_one_computed_afresh():
    """The layout of positions (their runs and grids) and the sources' windows are kept for
    the next call at the same positions; a kept one is used only for the same positions bit
    for bit, whatever array holds them: positions written in place, a copy, another profile
    of other frequencies, give what a fresh evaluation gives."""
    import bridgevib.surface as surface

    spans = [19.5072, 24.384, 19.5072]
    p = ISO8608Profile("B", seed=4, n_harmonics=400).bind(spans)
    q = ISO8608Profile("C", seed=9, n_harmonics=100, n_max_cycles_m=2.0).bind(spans)
    L = p.length_m

    def fresh(profile, x):
        kept = dict(surface._LAYOUTS), dict(surface._LAYOUT_OF_ARRAY)
        surface._LAYOUTS.clear()
        surface._LAYOUT_OF_ARRAY.clear()
        try:
            return profile.elevation(x), profile.curvature(x)
        finally:
            surface._LAYOUTS.clear()
            surface._LAYOUT_OF_ARRAY.clear()
            surface._LAYOUTS.update(kept[0])
            surface._LAYOUT_OF_ARRAY.update(kept[1])

    x = _crossing_positions(L, 2000, [0.0, 3.6576, 12.8016], (L + 12.8016) / 2000)
    first = p.elevation(x), p.curvature(x)
    n_kept = len(surface._LAYOUTS)
    for want, got in zip(fresh(p, x), (p.elevation(x), p.curvature(x)), strict=True):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(p.elevation(x.copy()), first[0])  # another array, the same bits
    assert len(surface._LAYOUTS) == n_kept  # the same layout found for both
    for want, got in zip(fresh(q, x), (q.elevation(x), q.curvature(x)), strict=True):  # other frequencies
        np.testing.assert_array_equal(got, want)
    # written in place: a slower vehicle (another step) and one position moved off its grid
    x[:] = _crossing_positions(L, 2000, [0.0, 3.6576, 12.8016], 0.9 * (L + 12.8016) / 2000)
    x[700, 1] += 1e-7
    got = p.elevation(x), p.curvature(x)
    assert np.max(np.abs(got[0] - first[0])) > 1e-4
    for want, g in zip(fresh(p, x), got, strict=True):
        np.testing.assert_array_equal(g, want)
    r0, r1 = _sum_of_cosines_numpy(p, np.array([0.0, L]))
    ref = np.where((x >= 0) & (x <= L), _sum_of_cosines_numpy(p, x) - (r0 + (r1 - r0) * x / L), 0.0)
    assert np.max(np.abs(got[0] - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_iso8608_many_harmonics_spread_in_blocks():
    """More sources than the windows kept: spread a block at a time, in the same order (the
    same numbers as with the windows of all of them at once)."""
    import bridgevib.surface as surface

    p = ISO8608Profile("B", seed=2, n_harmonics=3000).bind([30.0])
    x = np.linspace(0.0, 30.0, 1201)
    kept, block = surface._WINDOWS_KEPT, surface._WINDOWS_BLOCK
    try:
        surface._WINDOWS_KEPT = 10**6
        whole = p.elevation(x)
        surface._WINDOWS_KEPT, surface._WINDOWS_BLOCK = 100, 7
        blocks = p.elevation(x)
    finally:
        surface._WINDOWS_KEPT, surface._WINDOWS_BLOCK = kept, block
    np.testing.assert_array_equal(blocks, whole)
    ref = _sum_of_cosines_numpy(p, x)
    r0, r1 = ref[0], ref[-1]
    ref = ref - (r0 + (r1 - r0) * x / 30.0)
    assert np.max(np.abs(whole - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_positions_fingerprint_and_same_bits():
    from bridgevib._kernels.surface import positions_fingerprint, same_bits

    rng = np.random.default_rng(1)
    x = rng.uniform(-5.0, 70.0, (2001, 3))
    words = x.reshape(-1).view(np.uint64).copy()
    assert same_bits(x, words)
    assert positions_fingerprint(x) == positions_fingerprint(x.copy())
    for i in (0, 3000, x.size - 1):
        y = x.copy()
        y.flat[i] = np.nextafter(y.flat[i], np.inf)  # one bit of one position
        assert not same_bits(y, words)
        assert positions_fingerprint(y) != positions_fingerprint(x)
    assert not same_bits(np.zeros(3), np.zeros(4, dtype=np.uint64))  # another size
    assert not same_bits(np.array([0.0]), np.array([-0.0]).view(np.uint64))  # 0 and -0 differ in bits


def test_iso8608_arrays_kept_on_the_bound_profile_not_pickled_nor_bound_again():
    import pickle

    p = ISO8608Profile("B", seed=3, n_harmonics=200).bind([10.0, 20.0])
    x = np.linspace(0.0, 30.0, 500)
    z = p.elevation(x)
    assert "_kept" in p.__dict__
    q = pickle.loads(pickle.dumps(p))
    assert "_kept" not in q.__dict__ and q == p and hash(q) == hash(p)
    np.testing.assert_array_equal(q.elevation(x), z)
    # bound to other spans: the line through its own abutments, not the kept one's
    r = p.bind([10.0, 25.0])
    zr = r.elevation(x)
    assert zr[0] == 0.0 and abs(r.elevation(np.array([35.0]))[0]) < 1e-15
    np.testing.assert_array_equal(zr, ISO8608Profile("B", seed=3, n_harmonics=200).bind([10.0, 25.0]).elevation(x))


def test_bound_length_is_numpys_sum_of_the_spans():
    """bind() sums a few spans in Python: the same float as np.sum, bit for bit."""
    from bridgevib.surface import _span_sum

    rng = np.random.default_rng(5)
    for n in range(0, 12):
        for _ in range(2000):
            v = [float(a) for a in rng.uniform(0.1, 100.0, n) * rng.choice([1.0, 0.3048, 1.0 / 3.0])]
            want = float(np.sum(v))
            assert _span_sum(v) == want and _span_sum(tuple(v)) == want and _span_sum(np.array(v)) == want
    assert _span_sum([19, 24.384]) == float(np.sum([19, 24.384]))  # not all floats: NumPy's


def test_iso8608_checks_still_name_the_bad_value():
    for kw, name in (
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": True}, "seed"),
        ({"n_harmonics": 0}, "n_harmonics"),
        ({"n_harmonics": 100001}, "n_harmonics"),
        ({"n_min_cycles_m": 0.0}, "n_min_cycles_m"),
        ({"n_min_cycles_m": float("nan")}, "n_min_cycles_m"),
        ({"n_min_cycles_m": float("inf")}, "n_min_cycles_m"),
        ({"seed": np.int64(3)}, "seed"),  # (as before the checks were skipped for plain values)
    ):
        with pytest.raises(InputError, match=f"'{name}' parameter must be"):
            ISO8608Profile("B", **kw)
    assert ISO8608Profile("B", n_harmonics=4.0, n_min_cycles_m=1, n_max_cycles_m=np.float64(3.0)).n_harmonics == 4.0


def test_irfft_rows_is_numpys_irfft_bit_for_bit():
    """The inverse real FFT of the spread grids: NumPy's ufunc called directly where NumPy has
    it, np.fft.irfft otherwise; the same bits either way (and the same profile)."""
    import bridgevib.surface as surface

    rng = np.random.default_rng(3)
    for G, N in ((1, 4096), (3, 2048), (2, 8192), (1, 128)):
        a = rng.standard_normal((G, N // 2 + 1)) + 1j * rng.standard_normal((G, N // 2 + 1))
        np.testing.assert_array_equal(surface._irfft_rows(a, N), np.fft.irfft(a, n=N, axis=1))
    p = ISO8608Profile("B", seed=8, n_harmonics=400).bind([19.5072, 24.384, 19.5072])
    x = _crossing_positions(p.length_m, 2000, [0.0, 3.6576, 12.8016], (p.length_m + 12.8016) / 2000)
    fast = p.elevation(x)
    kept = surface._IRFFT_UFUNC
    try:
        surface._IRFFT_UFUNC = False  # NumPy without the ufunc, or giving other bits
        np.testing.assert_array_equal(p.elevation(x), fast)
    finally:
        surface._IRFFT_UFUNC = kept


def test_a_numpy_without_the_private_irfft_ufunc_degrades_to_np_fft_irfft(monkeypatch):
    """The private name (numpy.fft._pocketfft_umath.irfft) is looked up once: a NumPy that
    lacks it, or whose call fails or gives other bits, leaves np.fft.irfft in its place."""
    import sys

    import bridgevib.surface as surface

    monkeypatch.setitem(sys.modules, "numpy.fft._pocketfft_umath", None)  # the import fails
    monkeypatch.delattr(np.fft, "_pocketfft_umath", raising=False)
    assert surface._irfft_ufunc() is False
    monkeypatch.setattr(surface, "_IRFFT_UFUNC", None)
    a = np.random.default_rng(1).standard_normal((2, 2049)) + 0j
    np.testing.assert_array_equal(surface._irfft_rows(a, 4096), np.fft.irfft(a, n=4096, axis=1))
    assert surface._IRFFT_UFUNC is False


def test_iso8608_layouts_kept_within_their_budget():
    """The kept layouts and windows stay within their bytes (the least recently used
    forgotten), and a forgotten one is made again with the same numbers."""
    import bridgevib.surface as surface

    p = ISO8608Profile("B", seed=6, n_harmonics=400).bind([30.0])
    xs = [np.linspace(0.0, 30.0, 1001 + 10 * i) for i in range(12)]
    first = [p.elevation(x) for x in xs]
    budget = surface._LAYOUTS_BYTES
    try:
        surface._LAYOUTS_BYTES = 3 * surface._LAYOUTS[next(reversed(surface._LAYOUTS))].nbytes
        for x in xs:
            p.elevation(x)
            assert sum(v.nbytes for v in surface._LAYOUTS.values()) <= surface._LAYOUTS_BYTES
            assert set(map(id, surface._LAYOUT_OF_ARRAY.values())) <= set(map(id, surface._LAYOUTS.values()))
        for x, want in zip(xs, first, strict=True):
            np.testing.assert_array_equal(p.elevation(x.copy()), want)
    finally:
        surface._LAYOUTS_BYTES = budget


def test_spread_checks_the_bits_its_windows_were_made_of():
    import bridgevib.surface as surface
    from bridgevib._kernels.surface import cosine_sum_spread_grid

    p = ISO8608Profile("B", seed=1, n_harmonics=50).bind([30.0])
    x = np.linspace(0.0, 30.0, 801).reshape(-1, 1)
    n, omega, amp, phase, _, _ = p._arrays()
    lay = surface._layout(x, 0.0, 30.0)
    win = surface._windows(lay, omega)
    ow = omega.view(np.uint64).copy()
    args = (*win, omega, amp, phase, 0, lay.N)
    assert cosine_sum_spread_grid(x, lay.words, ow, *args).shape == (lay.n_grids, 2 * (lay.N // 2 + 1))
    y = x.copy()
    y[400, 0] = np.nextafter(y[400, 0], 1.0)
    assert cosine_sum_spread_grid(y, lay.words, ow, *args).shape == (0, 0)
    ow2 = ow.copy()
    ow2[7] ^= np.uint64(1)
    assert cosine_sum_spread_grid(x, lay.words, ow2, *args).shape == (0, 0)
    no = np.zeros(0, dtype=np.uint64)
    np.testing.assert_array_equal(
        cosine_sum_spread_grid(y, no, no, *args), cosine_sum_spread_grid(x, lay.words, ow, *args)
    )
