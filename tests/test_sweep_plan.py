"""Grid planner: expansion, ranges, identity, shipped-grid resolution, every bad-grid error."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import sweeps
from sweeps import GridError, canonical_json, case_id, expand_values, make_plan, resolve_grid

TOY = "sweeps.testing:build_case"


def write(tmp_path: Path, text: str, name: str = "grid.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


BASE = """
[base]
engine = "toy"
bridge = {span_ft = 60, beams = 2}
"""


# ---------------------------------------------------------------- expansion
def test_product_is_cartesian_first_axis_slowest(tmp_path):
    g = write(
        tmp_path,
        BASE
        + """
[product]
"vehicle.speed_mph" = [40, 50, 60]
surface.amplitude_in = [0.0, 0.5]
""",
    )
    p = sweeps.plan(g, builder=TOY)
    assert len(p) == 6
    got = [(c.overrides["vehicle.speed_mph"], c.overrides["surface.amplitude_in"]) for c in p.cases]
    assert got == [(40, 0.0), (40, 0.5), (50, 0.0), (50, 0.5), (60, 0.0), (60, 0.5)]
    assert [c.index for c in p.cases] == list(range(6))
    assert p.cases[3].case["vehicle"] == {"speed_mph": 50}
    assert p.cases[3].case["bridge"] == {"span_ft": 60, "beams": 2}
    assert p.cases[3].parameters["vehicle_speed_mph"] == 50.0
    assert {c.engine for c in p.cases} == {"toy"}


def test_zip_varies_together_and_cases_list_is_one_axis(tmp_path):
    g = write(
        tmp_path,
        BASE
        + """
[[zip]]
"surface.waves_per_span" = [3, 12]
"surface.amplitude_in" = {start = 0.25, stop = 0.5, num = 2}
[[cases]]
vehicle = {speed_mph = 40}
[[cases]]
"vehicle.speed_mph" = 70
"vehicle.weight_kips" = 30
""",
    )
    p = sweeps.plan(g, builder=TOY)
    assert len(p) == 4
    rows = [
        (
            c.case["surface"]["waves_per_span"],
            c.case["surface"]["amplitude_in"],
            c.case["vehicle"].get("speed_mph"),
            c.case["vehicle"].get("weight_kips"),
        )
        for c in p.cases
    ]
    assert rows == [(3, 0.25, 40, None), (3, 0.25, 70, 30), (12, 0.5, 40, None), (12, 0.5, 70, 30)]


def test_ranges_step_inclusive_linear_and_log():
    assert expand_values({"start": 0, "stop": 12, "step": 1}, "k", "f", "c") == list(range(13))
    assert expand_values({"start": 0.0, "stop": 1.0, "step": 0.25}, "k", "f", "c") == [0.0, 0.25, 0.5, 0.75, 1.0]
    v = expand_values({"start": 0, "stop": 0.3, "step": 0.1}, "k", "f", "c")
    assert v == [0.0, 0.1, 0.2, 0.3]  # rounded: 0.3, not 0.30000000000000004
    assert expand_values({"start": 60, "stop": 20, "step": -20}, "k", "f", "c") == [60, 40, 20]
    lin = expand_values({"start": 0, "stop": 1, "num": 5}, "k", "f", "c")
    assert lin == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert expand_values({"start": 0, "stop": 10, "num": 3}, "k", "f", "c") == [0, 5, 10]
    lg = expand_values({"start": 0.01, "stop": 100.0, "num": 5, "scale": "log"}, "k", "f", "c")
    assert lg == pytest.approx([0.01, 0.1, 1.0, 10.0, 100.0], rel=1e-12)
    assert lg[0] == 0.01 and lg[-1] == 100.0
    assert expand_values({"start": 2, "stop": 2, "num": 1}, "k", "f", "c") == [2]
    assert expand_values([1, "a", [60, 60]], "k", "f", "c") == [1, "a", [60, 60]]


def test_log_range_in_a_grid(tmp_path):
    g = write(
        tmp_path,
        BASE
        + """
[product]
"vehicle.speed_mph" = {start = 10, stop = 1000, num = 3, scale = "log"}
""",
    )
    p = sweeps.plan(g, builder=TOY)
    assert [c.overrides["vehicle.speed_mph"] for c in p.cases] == pytest.approx([10, 100, 1000])


def test_case_id_stable_under_key_order_and_int_float():
    a = {"engine": "toy", "bridge": {"span_ft": 60, "beams": 2}, "vehicle": {"speed_mph": 60.0}}
    b = {"vehicle": {"speed_mph": 60}, "bridge": {"beams": 2, "span_ft": 60.0}, "engine": "toy"}
    assert case_id(a) == case_id(b)
    assert len(case_id(a)) == 16 and int(case_id(a), 16) >= 0
    assert canonical_json(a) == canonical_json(b)
    c = {"engine": "toy", "bridge": {"span_ft": 60, "beams": 2}, "vehicle": {"speed_mph": 60.5}}
    assert case_id(c) != case_id(a)
    import hashlib

    assert case_id(a) == hashlib.sha256(canonical_json(a).encode()).hexdigest()[:16]


def test_ids_same_whatever_the_order_of_keys_in_the_grid(tmp_path):
    g1 = write(
        tmp_path,
        BASE
        + """
[product]
"vehicle.speed_mph" = [40, 60]
""",
        "g1.toml",
    )
    g2 = write(
        tmp_path,
        """
[base]
bridge = {beams = 2, span_ft = 60.0}
engine = "toy"
[product]
vehicle = {speed_mph = [40.0, 60.0]}
""",
        "g2.toml",
    )
    p1, p2 = sweeps.plan(g1, builder=TOY), sweeps.plan(g2, builder=TOY)
    assert p1.case_ids == p2.case_ids
    assert p1.grid_sha256 != p2.grid_sha256


def test_studies_union_dedup_and_base_merge(tmp_path):
    g = write(
        tmp_path,
        BASE
        + """
[set]
"vehicle.weight_kips" = 50
[[study]]
name = "waves"
base = {surface = {type = "half_sine", amplitude_in = 0.5}}
product = {"surface.waves_per_span" = [1, 3]}
[[study]]
name = "amplitude"
set = {"surface.type" = "half_sine", "surface.waves_per_span" = 3}
product = {"surface.amplitude_in" = [0.0, 0.5]}
""",
    )
    p = sweeps.plan(g, builder=TOY)
    # (3 waves, 0.5 in) is in both studies: run once, listed in both
    assert p.n_expanded == 4 and len(p) == 3 and p.n_duplicates == 1
    assert [c.study for c in p.cases] == ["waves", "waves,amplitude", "amplitude"]
    assert all(c.case["vehicle"]["weight_kips"] == 50 for c in p.cases)
    assert p.cases[0].case["bridge"] == {"span_ft": 60, "beams": 2}  # top base inherited
    assert p.studies == ["waves", "amplitude"]
    f = p.frame()
    assert list(f["case_index"]) == [0, 1, 2] and "surface.waves_per_span" in f


def test_base_from_a_case_file_relative_to_the_grid(tmp_path):
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / "b.toml").write_text('engine = "toy"\n[bridge]\nspan_ft = 80\n')
    g = write(tmp_path, 'base = "cases/b.toml"\n[product]\n"vehicle.speed_mph" = [30, 40]\n')
    p = sweeps.plan(g, builder=TOY)
    assert [c.case["bridge"]["span_ft"] for c in p.cases] == [80, 80]
    # a case from a file and the same case inline have the same id
    g2 = write(
        tmp_path,
        BASE.replace("span_ft = 60, beams = 2", "span_ft = 80") + '[product]\n"vehicle.speed_mph" = [30, 40]\n',
        "inline.toml",
    )
    assert sweeps.plan(g2, builder=TOY).case_ids == p.case_ids


def test_plan_preview_and_estimate(tmp_path):
    g = write(tmp_path, BASE + '[product]\n"vehicle.speed_mph" = {start = 10, stop = 100, step = 10}\n')
    p = sweeps.plan(g, builder=TOY)
    text = p.preview(3)
    assert "vehicle.speed_mph=10" in text and "and 7 more" in text
    est = p.estimate(jobs=2)
    assert est["per_engine_s"]["toy"] > 0
    assert est["total_s"] == pytest.approx(est["serial_s"] / 2 + 2.0)
    assert est["serial_s"] == pytest.approx(10 * est["per_engine_s"]["toy"])


# ---------------------------------------------------------------- shipped grids
def test_resolve_shipped_grid_by_name_from_anywhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    want = (Path(sweeps.__file__).parent / "grids" / "roughness.toml").resolve()
    for arg in ("roughness", "roughness.toml", "grids/roughness.toml", "sweeps/grids/roughness.toml"):
        assert resolve_grid(arg) == want
    assert want in sweeps.list_grids()
    local = write(tmp_path, BASE, "roughness.toml")  # an existing path wins
    assert resolve_grid("roughness.toml") == local.resolve()
    with pytest.raises(GridError, match="no shipped grid") as e:
        resolve_grid("no-such-grid")
    assert "roughness" in str(e.value)


# ---------------------------------------------------------------- bad grids
BAD = [
    # (grid text, key named in the message, a fragment of the message)
    ('nme = "x"\n' + BASE, "nme", "grid's keys are"),
    (BASE + '[product]\n"vehicle.speed_mph" = 60\n', "vehicle.speed_mph", "a list of values or a range"),
    (BASE + '[product]\n"vehicle.speed_mph" = []\n', "vehicle.speed_mph", "non-empty list"),
    (
        BASE + '[product]\n"vehicle.speed_mph" = {start = 1, stop = 5, stpe = 1}\n',
        "vehicle.speed_mph.stpe",
        "range table has only",
    ),
    (
        BASE + '[product]\n"vehicle.speed_mph" = {start = 1, stop = 5}\n',
        "vehicle.speed_mph",
        "exactly one of step or num",
    ),
    (
        BASE + '[product]\n"vehicle.speed_mph" = {start = 1, stop = 5, step = -1}\n',
        "vehicle.speed_mph.step",
        "sign of stop - start",
    ),
    (
        BASE + '[product]\n"vehicle.speed_mph" = {start = "a", stop = 5, step = 1}\n',
        "vehicle.speed_mph.start",
        "a finite number",
    ),
    (
        BASE + '[product]\n"vehicle.speed_mph" = {start = 0, stop = 5, num = 3, scale = "log"}\n',
        "vehicle.speed_mph",
        "start > 0",
    ),
    (
        BASE + '[product]\n"vehicle.speed_mph" = {start = 1, stop = 5, num = 0}\n',
        "vehicle.speed_mph.num",
        "an integer >= 1",
    ),
    (
        BASE + '[product]\n"vehicle.speed_mph" = {start = 1, stop = 5, num = 3, scale = "cubic"}\n',
        "vehicle.speed_mph.scale",
        "'linear', 'log'",
    ),
    (
        BASE + '[[zip]]\n"vehicle.speed_mph" = [1, 2]\n"surface.amplitude_in" = [0.1]\n',
        "vehicle.speed_mph",
        "one length",
    ),
    ("max_cases = 0\n" + BASE, "max_cases", "an integer >= 1"),
    ('max_cases = "many"\n' + BASE, "max_cases", "an integer >= 1"),
    ("name = 3\n" + BASE, "name", "a non-empty string"),
    (BASE + '[report]\ngroup = "study"\n', "report.group", "only group_by"),
    (BASE + '[[study]]\nname = "a"\nproduct = {"vehicle.speed_mph" = [1]}\nseed = 3\n', "study.seed", "a study's keys"),
    (BASE + '[[study]]\nname = "a"\n[[study]]\nname = "a"\n', "study.name", "unique"),
    (BASE + "[report]\ngroup_by = 5\n", "report.group_by", "a column name or a list"),
    ("description = 5\n" + BASE, "description", "a string"),
    ("product = 3\n" + BASE, "product", "a table"),
    ("set = [1]\n" + BASE, "set", "a table"),
    ("zip = 3\n" + BASE, "zip", "an array of tables"),
    ("cases = [1, 2]\n" + BASE, "cases", "a non-empty array of tables"),
    ("study = 3\n" + BASE, "study", "a non-empty array of tables"),
    (
        BASE + '[[study]]\nname = "a"\nproduct = {"vehicle.speed_mph" = 60}\n',
        "vehicle.speed_mph",
        "a list of values or a range",
    ),
    ('base = "missing.toml"\n', "base", "existing case file"),
    ("base = 3\n", "base", "a case file path or a table"),
    (BASE + '[product]\n"engine.speed" = ["a"]\n', "engine.speed", "is a value, not a table"),
    (BASE + '[product]\n"vehicle..speed" = [1]\n', "vehicle..speed", "dotted path"),
    # the case builder rejects expanded cases: the error names the key, the case and the file
    (BASE + '[product]\n"vehicle.sped_mph" = [40, 50]\n', "sped_mph", "a known key of [vehicle]"),
    (BASE + '[product]\n"vehicel.speed_mph" = [40, 50]\n', "vehicel", "a known table"),
    (BASE + '[product]\n"vehicle.speed_mph" = [40, -5]\n', "speed_mph", "> 0"),
    (BASE + '[product]\n"surface.waves_per_span" = [1, 2.5]\n', "waves_per_span", "an integer"),
    (BASE + '[product]\n"surface.amplitude_in" = [0.5, "big"]\n', "amplitude_in", ">= 0"),
    (BASE + '[[cases]]\n"control.fail" = "sometimes"\n', "fail", "one of 'none'"),
]


@pytest.mark.parametrize("text,key,fragment", BAD)
def test_bad_grid_is_rejected_naming_key_and_file(tmp_path, text, key, fragment):
    g = write(tmp_path, text, "bad_grid.toml")
    with pytest.raises(GridError) as e:
        make_plan(g, builder=TOY)
    msg = str(e.value)
    assert str(g) in msg, msg
    assert f"'{key}'" in msg, msg
    assert fragment in msg, msg
    assert e.value.file == str(g)


def test_builder_rejection_says_which_case(tmp_path):
    g = write(tmp_path, BASE + '[product]\n"vehicle.speed_mph" = [40, 50, -5]\n', "bad.toml")
    with pytest.raises(GridError) as e:
        make_plan(g, builder=TOY)
    assert "case 2" in str(e.value) and "vehicle.speed_mph=-5" in str(e.value)
    assert e.value.parameter == "speed_mph"
    assert e.value.__cause__ is not None


def test_max_cases_limit_checked_before_expanding(tmp_path):
    calls = []

    def counting_builder(d, where="case"):
        calls.append(1)
        from sweeps.testing import build_case

        return build_case(d)

    g = write(
        tmp_path,
        BASE
        + """
[product]
"vehicle.speed_mph" = {start = 1, stop = 200, step = 1}
"vehicle.weight_kips" = {start = 1, stop = 100, step = 1}
""",
        "big.toml",
    )
    with pytest.raises(GridError) as e:
        make_plan(g, builder=counting_builder)
    assert "20000 cases" in str(e.value) and "max_cases = 10000" in str(e.value)
    assert "'max_cases'" in str(e.value) and str(g) in str(e.value)
    assert calls == []  # nothing built, nothing computed
    g2 = write(tmp_path, "max_cases = 5\n" + BASE + '[product]\n"vehicle.speed_mph" = [1, 2, 3, 4, 5, 6]\n', "six.toml")
    with pytest.raises(GridError, match="6 cases, more than max_cases = 5"):
        make_plan(g2, builder=TOY)
    assert len(make_plan(g2, builder=TOY, max_cases=6)) == 6  # raised by the user


def test_invalid_toml_names_the_file(tmp_path):
    g = write(tmp_path, "[base\nengine = 1\n", "broken.toml")
    with pytest.raises(GridError, match="invalid TOML") as e:
        make_plan(g, builder=TOY)
    assert str(g) in str(e.value)


def test_nan_never_silently_accepted(tmp_path):
    g = write(tmp_path, BASE + '[product]\n"vehicle.speed_mph" = [nan]\n', "nan.toml")
    with pytest.raises(GridError, match="speed_mph"):
        make_plan(g, builder=TOY)
    assert math.isnan(float("nan"))


# ---------------------------------------------------------------- each case built once
class _Counting:
    """A case builder that counts its calls (bridgevib's own builder underneath), in a file,
    so that calls in the worker processes (in-process cases run in a forked copy) count too.
    Without a file it counts in memory (the plan's calls, in this process)."""

    def __init__(self, path=None):
        self.path = path
        self._calls = 0

    @property
    def calls(self):
        if self.path is None:
            return self._calls
        return len(self.path.read_text()) if self.path.exists() else 0

    def __call__(self, d):
        from bridgevib.case import build_case

        if self.path is None:
            self._calls += 1
        else:
            with open(self.path, "a") as f:
                f.write("x")
        return build_case(d)


FORTY = """
name = "forty"
[base]
engine = "continuous"
bridge = {preset = "two-span 60-60"}
vehicle = {preset = "HS20-44", speed_mph = 60}
surface = {type = "half_sine", waves_per_span = 2, amplitude_in = 0.5}
solver = {n_steps = 400}
[product]
"vehicle.speed_mph" = [30, 40, 50, 60]
"surface.waves_per_span" = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
"""


def test_a_40_case_sweep_builds_each_case_once(tmp_path):
    g = write(tmp_path, FORTY)
    count = _Counting(tmp_path / "builds.txt")
    p = sweeps.plan(g, builder=count)
    assert len(p) == 40 and count.calls == 0  # planning validated without the builder
    # each distinct sub-case once: 4 speeds with the first surface, 10 surfaces with the first speed
    assert p.n_validated == 4 + 10 - 1
    s = sweeps.run_plan(p, out=tmp_path / "out", jobs=1, builder=count)
    assert s.ok and s.n_cases == 40
    assert count.calls == 40  # one build per case, in the worker


def test_the_plan_keeps_the_grids_description(tmp_path):
    """Validating the sub-cases leaves the grid's description as written (it once became the
    last validated case's axis values)."""
    p = sweeps.plan(write(tmp_path, BASE + '[product]\n"vehicle.speed_mph" = [1, 2]\n'), builder=TOY)
    assert p.n_validated == 2 and p.description == ""
    text = 'description = "two speeds"\n' + BASE + '[product]\n"vehicle.speed_mph" = [1, 2]\n'
    assert sweeps.plan(write(tmp_path, text, "d.toml"), builder=TOY).description == "two speeds"


def test_a_bad_sub_case_is_found_before_any_run(tmp_path):
    g = write(tmp_path, FORTY.replace("[30, 40, 50, 60]", "[30, 40, -50, 60]"))
    count = _Counting()
    with pytest.raises(GridError) as e:
        sweeps.plan(g, builder=count)
    assert count.calls == 0
    msg = str(e.value)
    assert "case 20 (vehicle.speed_mph=-50, surface.waves_per_span=0)" in msg
    assert "[vehicle] speed_mph must be > 0; got -50." in msg and str(g) in msg


def test_a_plan_of_ten_million_cases_is_made_and_validated_at_once(tmp_path):
    import time

    g = write(
        tmp_path,
        "max_cases = 10000000\n"
        + BASE
        + """
[product]
"vehicle.speed_mph" = {start = 1, stop = 1000, step = 1}
"bridge.span_ft" = {start = 1, stop = 100, step = 1}
"surface.amplitude_in" = {start = 0.01, stop = 1.0, num = 100}
""",
    )
    t = time.perf_counter()
    p = sweeps.plan(g, builder=TOY)
    took = time.perf_counter() - t
    assert len(p) == 10_000_000 and p.n_duplicates == 0
    assert p.n_validated == 1000 + 100 + 100 - 2  # the distinct tables, not ten million cases
    last = p.cases[-1]
    assert last.index == 9_999_999 and last.overrides == {
        "vehicle.speed_mph": 1000,
        "bridge.span_ft": 100,
        "surface.amplitude_in": 1.0,
    }
    assert took < 30.0, took  # a generous bound for a busy machine; it takes well under a second


def test_an_empty_grid_says_it_has_no_base(tmp_path):
    g = write(tmp_path, 'name = "nothing"\n')
    with pytest.raises(GridError, match=r"no \[base\] and no axes"):
        sweeps.plan(g, builder=TOY)


def test_a_grid_toml_syntax_error_gives_line_and_column(tmp_path):
    g = write(tmp_path, '[base]\nengine = "toy"\nbridge = {span_ft = 60\n')
    with pytest.raises(GridError) as e:
        sweeps.plan(g, builder=TOY)
    assert "line 3, column" in str(e.value) and str(g) in str(e.value)


def test_a_misspelled_grid_key_gets_the_nearest(tmp_path):
    g = write(tmp_path, BASE + '[prodcut]\n"vehicle.speed_mph" = [1, 2]\n')
    with pytest.raises(GridError, match="did you mean 'product'"):
        sweeps.plan(g, builder=TOY)
