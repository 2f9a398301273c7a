"""Grid files: parse, expand and validate a sweep before any computing.

A grid is a TOML file holding a *base case* (the content of a case file) and the
*axes* to vary, each addressed by the dotted path of the case key it sets
(``vehicle.speed_mph``, ``surface.amplitude_in``, ``bridge.preset``, ...).
See ``sweeps/README.md`` for the full syntax; in short::

    name = "speeds"                 # optional; the default output folder uses the file stem
    description = "..."
    max_cases = 10000               # refuse to expand past this (default 10000)
    base = "cases/plate.toml"       # a case file, relative to the grid file ...

    [base]                          # ... or the case inline (not both)
    engine = "plate"
    bridge.preset = "..."

    [set]                           # fixed overrides applied on top of the base
    "solver.n_steps" = 400

    [product]                       # Cartesian product, one axis per key (first = slowest)
    "vehicle.speed_mph" = [40, 50, 60]
    "surface.amplitude_in" = {start = 0.0, stop = 1.0, step = 0.25}   # stop included
    "bridge.width_ft" = {start = 24, stop = 48, num = 4}               # linspace
    "initial.C" = {start = 0.01, stop = 1.0, num = 3, scale = "log"}   # geomspace

    [[zip]]                         # keys varied together (same lengths): one axis
    "surface.waves_per_span" = [3, 12]
    "surface.amplitude_in" = [0.5, 0.25]

    [[cases]]                       # an explicit list of overrides: one axis
    "vehicle.preset" = "HS20-44"
    [[cases]]
    "vehicle.preset" = "H15-44"

    [[study]]                       # several sub-grids in one file (union of studies)
    name = "table 3.12"
    base = {surface = {type = "half_sine", amplitude_in = 0.5}}   # merged over the top base
    product = {"surface.waves_per_span" = [0, 1, 3]}

    [report]
    group_by = ["study"]            # columns of the dataset to group the comfort summary by

Every axis of the grid (top level) is crossed with every axis of each study.
The expanded cases are de-duplicated by *case id* (the first 16 hex digits of
the SHA-256 of the canonical JSON of the fully expanded case dict, keys sorted),
so a case listed by two studies is run once and lists both studies.

Every expanded case is handed to the case builder
(:func:`bridgevib.casefile.build_case`) before anything runs: an unknown key, a
value of the wrong type or out of range, an axis that names no input, all stop
the sweep with a :class:`GridError` that names the key and the grid file.

Columns: besides every entry of ``case.parameters()``, the dataset carries the
value of every path the grid varies or sets (``CaseSpec.values``) as
``<table>_<key>`` when the engine does not report it under that name.
"""
from __future__ import annotations

import copy
import hashlib
import importlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from bridgevib.errors import BridgevibError, InputError

__all__ = [
    "GridError", "CaseSpec", "Plan", "load_grid", "make_plan", "case_id", "canonical_json",
    "expand_values", "resolve_grid", "list_grids", "DEFAULT_MAX_CASES", "resolve_builder",
]

DEFAULT_MAX_CASES = 10_000

_TOP_KEYS = {"name", "description", "max_cases", "base", "set", "product", "zip", "cases",
             "study", "report"}
_STUDY_KEYS = {"name", "description", "base", "set", "product", "zip", "cases"}
_REPORT_KEYS = {"group_by"}
_RANGE_KEYS = {"start", "stop", "step", "num", "scale"}


class GridError(InputError):
    """A grid is invalid; raised before any computing.

    The message names the grid file and the offending key; ``.file`` and
    ``.parameter`` (the key) are attributes, as is the underlying error in
    ``.__cause__`` when a case was rejected by the case builder.
    """

    def __init__(self, file: str | Path, parameter: str, value: Any = None, allowed: str = "",
                 context: str | None = None, message: str | None = None):
        self.file = str(file)
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        self.where = f"{file}" + (f": {context}" if context else "")
        if message is None:
            message = f"The '{parameter}' parameter must be {allowed}; got {value!r}."
        BridgevibError.__init__(self, f"{self.where}: {message}")


# ---------------------------------------------------------------------- identity
def _normalise(obj: Any) -> Any:
    """JSON-ready copy; integral floats become ints so that 60 and 60.0 hash alike."""
    if isinstance(obj, Mapping):
        return {str(k): _normalise(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_normalise(v) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        if math.isfinite(obj) and obj.is_integer() and abs(obj) < 2**53:
            return int(obj)
        return float(obj)
    if hasattr(obj, "item"):  # numpy scalar
        return _normalise(obj.item())
    if hasattr(obj, "isoformat"):  # TOML dates and times
        return obj.isoformat()
    raise TypeError(f"cannot put {type(obj).__name__} {obj!r} in a case")


def canonical_json(d: Mapping[str, Any]) -> str:
    """Canonical JSON of a case dict: keys sorted, no spaces, integral floats as ints."""
    return json.dumps(_normalise(d), sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      allow_nan=True)


def case_id(d: Mapping[str, Any]) -> str:
    """Identity of a fully expanded case: sha256 of its canonical JSON, 16 hex digits."""
    return hashlib.sha256(canonical_json(d).encode()).hexdigest()[:16]


# ---------------------------------------------------------------------- values
def _round(v: float) -> float:
    return float(f"{v:.12g}")


def expand_values(spec: Any, key: str, file: str, context: str) -> list:
    """Values of one axis: a list as given, or a range table expanded.

    ``{start, stop, step}`` runs from start to stop **inclusive** by step;
    ``{start, stop, num}`` gives ``num`` values evenly spaced (``scale = "linear"``,
    the default) or evenly spaced on a log scale (``scale = "log"``), both ends
    included.  Values are rounded to 12 significant digits (so that a step of 0.1
    gives 0.3, not 0.30000000000000004) and are integers when start, stop (and
    step) are integers and every value is integral.
    """
    if isinstance(spec, list):
        if not spec:
            raise GridError(file, key, spec, "a non-empty list of values or a range table", context)
        return list(spec)
    if not isinstance(spec, dict):
        raise GridError(file, key, spec,
                        "a list of values or a range table {start, stop, step} or "
                        "{start, stop, num, scale}", context)
    unknown = sorted(set(spec) - _RANGE_KEYS)
    if unknown:
        raise GridError(file, f"{key}.{unknown[0]}", spec[unknown[0]],
                        "absent: a range table has only start, stop, step, num and scale", context)
    for k in ("start", "stop"):
        if k not in spec:
            raise GridError(file, f"{key}.{k}", None, "given (a range needs start and stop)", context)
        v = spec[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise GridError(file, f"{key}.{k}", v, "a finite number", context)
    start, stop = spec["start"], spec["stop"]
    has_step, has_num = "step" in spec, "num" in spec
    if has_step == has_num:
        raise GridError(file, key, spec, "a range with exactly one of step or num", context)
    scale = spec.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise GridError(file, f"{key}.scale", scale, "one of 'linear', 'log'", context)
    ints = isinstance(start, int) and isinstance(stop, int)
    if has_step:
        step = spec["step"]
        if scale != "linear":
            raise GridError(file, f"{key}.scale", scale, "'linear' with step (use num for a log range)",
                            context)
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not math.isfinite(step) \
                or step == 0 or (stop - start) * step < 0:
            raise GridError(file, f"{key}.step", step,
                            "a finite number, not 0, of the sign of stop - start", context)
        ints = ints and isinstance(step, int)
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > 10_000_000:
            raise GridError(file, key, spec, "a range of at most 10,000,000 values", context)
        vals = [start + i * step for i in range(n)]
    else:
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise GridError(file, f"{key}.num", num, "an integer >= 1", context)
        if num > 10_000_000:
            raise GridError(file, f"{key}.num", num, "an integer <= 10000000", context)
        if scale == "log":
            if not (start > 0 and stop > 0):
                raise GridError(file, key, spec, "a log range with start > 0 and stop > 0", context)
            a, b = math.log(start), math.log(stop)
            vals = [math.exp(a + (b - a) * i / (num - 1)) if num > 1 else float(start)
                    for i in range(num)]
            vals[0] = float(start)
            if num > 1:
                vals[-1] = float(stop)
        else:
            vals = [start + (stop - start) * i / (num - 1) if num > 1 else start for i in range(num)]
    vals = [_round(float(v)) for v in vals]
    if ints and all(float(v).is_integer() for v in vals):
        vals = [int(v) for v in vals]
    return vals


# ---------------------------------------------------------------------- paths
def _is_range(d: Any) -> bool:
    return isinstance(d, dict) and ("start" in d or "stop" in d)


def _flatten_axes(table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """``{"vehicle": {"speed_mph": [..]}}`` and ``{"vehicle.speed_mph": [..]}`` alike."""
    out = []
    for k, v in table.items():
        path = f"{prefix}{k}"
        if isinstance(v, dict) and not _is_range(v):
            if not v:
                out.append((path, v))
            else:
                out.extend(_flatten_axes(v, path + "."))
        else:
            out.append((path, v))
    return out


def _flatten_set(table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """Leaves of nested override tables (nested tables merge key by key)."""
    out = []
    for k, v in table.items():
        path = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.extend(_flatten_set(v, path + "."))
        else:
            out.append((path, v))
    return out


def _set_path(d: dict, path: str, value: Any, file: str, context: str) -> None:
    parts = path.split(".")
    if any(p == "" for p in parts):
        raise GridError(file, path, value, "a dotted path of case keys such as 'vehicle.speed_mph'",
                        context)
    cur: Any = d
    for i, p in enumerate(parts[:-1]):
        where = ".".join(parts[:i + 1])
        if isinstance(cur, dict):
            nxt = cur.get(p)
            if nxt is None:
                nxt = cur[p] = {}
            cur = nxt
        elif isinstance(cur, list):
            if not p.isdigit() or int(p) >= len(cur):
                raise GridError(file, path, value,
                                f"a path that names an input (the list '{'.'.join(parts[:i])}' has "
                                f"{len(cur)} items)", context)
            cur = cur[int(p)]
        else:
            raise GridError(file, path, value,
                            f"a path that names an input ('{'.'.join(parts[:i])}' is a value, not a table)",
                            context)
        if not isinstance(cur, (dict, list)):
            raise GridError(file, path, value,
                            f"a path that names an input ('{where}' is a value, not a table)", context)
    last = parts[-1]
    if isinstance(cur, list):
        if not last.isdigit() or int(last) >= len(cur):
            raise GridError(file, path, value, "a path that names an input (list index out of range)",
                            context)
        cur[int(last)] = copy_tree(value)
    else:
        cur[last] = copy_tree(value)


def _get_path(d: Any, path: str) -> tuple[bool, Any]:
    cur = d
    for p in path.split("."):
        if isinstance(cur, dict) and p in cur:
            cur = cur[p]
        elif isinstance(cur, list) and p.isdigit() and int(p) < len(cur):
            cur = cur[int(p)]
        else:
            return False, None
    return True, cur


def _deep_merge(base: dict, over: Mapping[str, Any]) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


# ---------------------------------------------------------------------- grid files
def _grids_dir() -> Path:
    return Path(__file__).resolve().parent / "grids"


def list_grids() -> list[Path]:
    """The grids shipped with the package (``sweeps/grids/*.toml``)."""
    return sorted(_grids_dir().glob("*.toml"))


def resolve_grid(arg: str | Path) -> Path:
    """An existing path as given, else a shipped grid by name.

    ``roughness``, ``roughness.toml`` and ``grids/roughness.toml`` all name
    ``sweeps/grids/roughness.toml`` when no such file exists where you are.
    """
    p = Path(arg).expanduser()
    if p.is_file():
        return p.resolve()
    name = Path(str(arg).replace("\\", "/"))
    parts = name.parts
    if parts and parts[0] in ("grids", "sweeps"):
        parts = parts[1:]
        if parts and parts[0] == "grids":
            parts = parts[1:]
    cand = _grids_dir().joinpath(*parts) if parts else None
    for c in ([cand, cand.with_name(cand.name + ".toml")] if cand is not None else []):
        if c.is_file():
            return c.resolve()
    shipped = ", ".join(g.stem for g in list_grids()) or "none"
    raise GridError(arg, "GRID", str(arg),
                    f"an existing grid file or the name of a shipped grid ({shipped})",
                    message=f"no such grid file, and no shipped grid of that name "
                            f"(shipped grids: {shipped}).")


def _read_toml(path: Path, what: str = "grid") -> dict:
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise GridError(path, "file", str(path), f"a readable {what} file",
                        message=f"cannot read the {what} file: {e.strerror or e}.") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise GridError(path, "file", str(path), "valid TOML",
                        message=f"invalid TOML: {e}.") from None


def load_grid(path: str | Path) -> tuple[Path, dict, bytes]:
    """Read a grid file (``path`` resolved as by :func:`resolve_grid`)."""
    p = resolve_grid(path)
    data = _read_toml(p)
    return p, data, p.read_bytes()


# ---------------------------------------------------------------------- builder
def resolve_builder(builder: Callable | str | None) -> Callable:
    """The case builder: a callable, a ``"module:function"`` string, or the default
    :func:`bridgevib.casefile.build_case`."""
    if builder is None:
        builder = "bridgevib.casefile:build_case"
    if callable(builder):
        return builder
    mod, _, fn = str(builder).partition(":")
    if not fn:
        raise InputError("builder", builder, "of the form 'module:function'")
    try:
        return getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as e:
        raise InputError("builder", builder, f"an importable function ({e})") from None


def builder_name(builder: Callable | str | None) -> str:
    if builder is None:
        return "bridgevib.casefile:build_case"
    if isinstance(builder, str):
        return builder
    return f"{getattr(builder, '__module__', '?')}:{getattr(builder, '__qualname__', repr(builder))}"


# ---------------------------------------------------------------------- plan
def copy_tree(x: Any) -> Any:
    """A deep copy of a TOML-like tree (dicts, lists, scalars): the same result as
    ``copy.deepcopy`` for such data, several times faster (it runs several times per case)."""
    if isinstance(x, dict):
        return {k: copy_tree(v) for k, v in x.items()}
    if isinstance(x, list):
        return [copy_tree(v) for v in x]
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    return copy.deepcopy(x)


class _Shared:
    """What the cases of one study share: the base case (set paths applied), the paths whose
    values the dataset carries, and the builder.  Held once, referenced by every case."""

    __slots__ = ("base", "paths", "builder")

    def __init__(self, base: dict, paths: list, builder: Callable):
        self.base, self.paths, self.builder = base, paths, builder


class CaseSpec:
    """One expanded, validated case of a plan.

    Only the index, id, study, engine and the axis values (``overrides``) are stored per
    case; the full case dict, its ``values`` and its ``parameters()`` are rebuilt from the
    study's shared base when asked for, so that a plan of 100 000 cases stays small.
    ``case`` is kept once read (so that it can be edited before a run); the runner reads
    :meth:`case_dict`, which does not keep it.
    """

    __slots__ = ("index", "case_id", "study", "overrides", "engine", "_shared", "_case", "_parameters")

    def __init__(self, index: int, case_id: str, study: str, overrides: dict, shared: _Shared,
                 engine: str = ""):
        self.index, self.case_id, self.study, self.overrides = index, case_id, study, overrides
        self.engine, self._shared, self._case, self._parameters = engine, shared, None, None

    def case_dict(self) -> dict:
        """The full case dict (a fresh copy unless :attr:`case` was read and kept)."""
        if self._case is not None:
            return self._case
        d = copy_tree(self._shared.base)
        for p, v in self.overrides.items():
            _set_path(d, p, v, "", "")
        return d

    @property
    def case(self) -> dict:
        if self._case is None:
            self._case = self.case_dict()
        return self._case

    @property
    def values(self) -> dict:
        """The value of every path the grid varies or sets, read back from this case."""
        d = self.case_dict()
        out = {}
        for p in self._shared.paths:
            ok, v = _get_path(d, p)
            if ok:
                out[p] = v
        return out

    @property
    def parameters(self) -> dict:
        """``case.parameters()`` of the built case (built on first use)."""
        if self._parameters is None:
            self._parameters = dict(self._shared.builder(self.case_dict()).parameters())
        return self._parameters

    def __repr__(self) -> str:
        return f"CaseSpec(index={self.index}, case_id={self.case_id[:12]!r}, study={self.study!r}, " \
               f"overrides={self.overrides!r})"


@dataclass
class Axis:
    kind: str                       # "product", "zip" or "cases"
    keys: list[str]
    rows: list[dict]                # one dict path -> value per position
    context: str


@dataclass
class Plan:
    """A validated, expanded grid: the cases to run, in order."""

    grid_path: Path
    grid_sha256: str
    name: str
    description: str
    cases: list[CaseSpec]
    max_cases: int
    report: dict = field(default_factory=dict)
    studies: list[str] = field(default_factory=list)
    n_expanded: int = 0
    builder: str = "bridgevib.casefile:build_case"
    param_columns: list[str] = field(default_factory=list)      # input columns, in order
    solver_parameters: dict = field(default_factory=dict)       # distinct values of solver_*
    solver_settings: list = field(default_factory=list)         # distinct [solver] tables

    def __len__(self) -> int:
        return len(self.cases)

    @property
    def stem(self) -> str:
        return self.grid_path.stem

    @property
    def n_duplicates(self) -> int:
        return self.n_expanded - len(self.cases)

    @property
    def case_ids(self) -> list[str]:
        return [c.case_id for c in self.cases]

    @property
    def plan_sha256(self) -> str:
        return hashlib.sha256("\n".join(self.case_ids).encode()).hexdigest()

    @property
    def engines(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self.cases:
            out[c.engine] = out.get(c.engine, 0) + 1
        return out

    def frame(self):
        """The cases as a DataFrame: index, case_id, study, engine and the axis values."""
        import pandas as pd
        rows = [{"case_index": c.index, "case_id": c.case_id, "study": c.study, "engine": c.engine,
                 **{k: _cell(v) for k, v in c.overrides.items()}} for c in self.cases]
        return pd.DataFrame(rows)

    def preview(self, n: int = 10) -> str:
        lines = []
        for c in self.cases[:n]:
            ov = ", ".join(f"{k}={_show(v)}" for k, v in c.overrides.items()) or "(base case)"
            st = f"[{c.study}] " if c.study else ""
            lines.append(f"  {c.index:>5}  {c.case_id}  {c.engine:<10} {st}{ov}")
        if len(self.cases) > n:
            lines.append(f"  ... and {len(self.cases) - n} more")
        return "\n".join(lines)

    def estimate(self, jobs: int = 1, builder: Callable | str | None = None,
                 repeat: bool = True) -> dict:
        """Time one case per engine in this process and extrapolate.

        The first case of each engine is run through the sweep's own row builder
        (build, run, peaks, comfort bands) once, which also compiles or loads the
        Numba kernels, and, when that took less than 20 s, once more to time it
        warm.  Returns ``{"per_engine_s", "serial_s", "total_s", "jobs",
        "sample_failed"}``; the total assumes the cases of an engine cost alike,
        ``jobs`` workers that really run in parallel, and about 2 s to start them.
        """
        import time
        from .runner import run_batch, _spec_dict
        build = builder if builder is not None else self.builder
        per: dict[str, float] = {}
        failed: dict[str, str] = {}
        for eng in self.engines:
            spec = next(c for c in self.cases if c.engine == eng)
            times = []
            for k in range(2 if repeat else 1):
                t0 = time.perf_counter()
                peaks, _ = run_batch([_spec_dict(spec)], build, as_table=True)
                times.append(time.perf_counter() - t0)
                status = peaks.column("status").to_pylist()
                if any(st != "ok" for st in status):
                    failed[eng] = f"{peaks.column('error_type')[0].as_py()}: {peaks.column('error')[0].as_py()}"
                if times[0] > 20.0:
                    break
            per[eng] = times[-1]
        serial = sum(per[e] * n for e, n in self.engines.items())
        jobs = max(1, int(jobs))
        par = min(jobs, max(1, len(self.cases)))
        return {"per_engine_s": per, "serial_s": serial,
                "total_s": serial / par + (2.0 if par > 1 else 0.0), "jobs": jobs,
                "sample_failed": failed}


def _cell(v: Any) -> Any:
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    return v


def _show(v: Any) -> str:
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    return repr(v) if isinstance(v, str) else str(v)


def _check_table(file: str, key: str, value: Any, context: str | None = None) -> dict:
    if not isinstance(value, dict):
        raise GridError(file, key, value, "a table", context)
    return value


def _parse_axes(tbl: Mapping[str, Any], file: str, ctx: str) -> list[Axis]:
    axes: list[Axis] = []
    if "product" in tbl:
        prod = _check_table(file, "product", tbl["product"], ctx or None)
        for path, spec in _flatten_axes(prod):
            c = f"{ctx + ' ' if ctx else ''}[product]"
            vals = expand_values(spec, path, file, c)
            axes.append(Axis("product", [path], [{path: v} for v in vals], c))
    if "zip" in tbl:
        zips = tbl["zip"]
        if isinstance(zips, dict):
            zips = [zips]
        if not isinstance(zips, list) or not all(isinstance(z, dict) for z in zips):
            raise GridError(file, "zip", zips, "an array of tables ([[zip]])", ctx or None)
        for j, z in enumerate(zips):
            c = f"{ctx + ' ' if ctx else ''}[[zip]] #{j + 1}"
            items = _flatten_axes(z)
            if not items:
                raise GridError(file, "zip", z, "a table of at least one key", c)
            cols = {path: expand_values(spec, path, file, c) for path, spec in items}
            lengths = {p: len(v) for p, v in cols.items()}
            if len(set(lengths.values())) > 1:
                desc = ", ".join(f"{p}: {n}" for p, n in lengths.items())
                raise GridError(file, next(iter(cols)), lengths,
                                f"lists of one length in a zip group ({desc})", c)
            n = next(iter(lengths.values()))
            axes.append(Axis("zip", list(cols), [{p: cols[p][i] for p in cols} for i in range(n)], c))
    if "cases" in tbl:
        cases = tbl["cases"]
        c = f"{ctx + ' ' if ctx else ''}[[cases]]"
        if not isinstance(cases, list) or not cases or not all(isinstance(x, dict) for x in cases):
            raise GridError(file, "cases", cases, "a non-empty array of tables ([[cases]])", ctx or None)
        rows = [dict(_flatten_set(x)) for x in cases]
        keys: list[str] = []
        for r in rows:
            keys += [k for k in r if k not in keys]
        axes.append(Axis("cases", keys, rows, c))
    return axes


def _resolve_base(value: Any, file: str, grid_dir: Path, ctx: str | None,
                  inherited: dict | None) -> dict:
    if isinstance(value, str):
        p = (grid_dir / value).expanduser()
        if not p.is_file():
            raise GridError(file, "base", value, "the path of an existing case file (relative to the grid)",
                            ctx)
        return _read_toml(p, "case")
    if isinstance(value, dict):
        return _deep_merge(inherited or {}, value)
    raise GridError(file, "base", value, "a case file path or a table of case keys", ctx)


def make_plan(grid: str | Path, builder: Callable | str | None = None,
              max_cases: int | None = None) -> Plan:
    """Read, expand and validate a grid; nothing is computed.

    Parameters
    ----------
    grid : path or name
        A grid file, or the name of a shipped grid (see :func:`resolve_grid`).
    builder : callable or "module:function", optional
        Case builder ``builder(case_dict) -> case`` (default
        :func:`bridgevib.casefile.build_case`); every expanded case is built once
        here to validate it and read its ``parameters()``.
    max_cases : int, optional
        Raise the grid's ``max_cases`` limit (default 10000) without editing it.
    """
    path, data, raw = load_grid(grid)
    file = str(path)
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        k = unknown[0]
        raise GridError(file, k, data[k], "absent: a grid's keys are " + ", ".join(sorted(_TOP_KEYS))
                        + " (case keys go in [base], [set] or an axis)")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise GridError(file, "name", name, "a non-empty string")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise GridError(file, "description", desc, "a string")
    limit = data.get("max_cases", DEFAULT_MAX_CASES)
    if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
        raise GridError(file, "max_cases", limit, "an integer >= 1")
    if max_cases is not None:
        limit = max(limit, int(max_cases))
    report = _check_table(file, "report", data.get("report", {}))
    bad = sorted(set(report) - _REPORT_KEYS)
    if bad:
        raise GridError(file, f"report.{bad[0]}", report[bad[0]], "absent: [report] has only group_by")
    gb = report.get("group_by", None)
    if gb is not None:
        if isinstance(gb, str):
            gb = [gb]
        if not isinstance(gb, list) or not gb or not all(isinstance(x, str) for x in gb):
            raise GridError(file, "report.group_by", report["group_by"], "a column name or a list of them")
        report = {"group_by": gb}

    grid_dir = path.parent
    top_base = _resolve_base(data.get("base", {}), file, grid_dir, None, None)
    top_set = _flatten_set(_check_table(file, "set", data.get("set", {})))
    top_axes = _parse_axes(data, file, "")

    studies_raw = data.get("study", None)
    if studies_raw is None:
        studies = [(None, top_base, [], [])]
    else:
        if isinstance(studies_raw, dict):
            studies_raw = [studies_raw]
        if not isinstance(studies_raw, list) or not studies_raw or \
                not all(isinstance(s, dict) for s in studies_raw):
            raise GridError(file, "study", studies_raw, "a non-empty array of tables ([[study]])")
        studies = []
        seen = set()
        for j, s in enumerate(studies_raw):
            sname = s.get("name", f"study {j + 1}")
            ctx = f"[[study]] '{sname}'"
            if not isinstance(sname, str) or not sname:
                raise GridError(file, "study.name", sname, "a non-empty string", f"[[study]] #{j + 1}")
            if sname in seen:
                raise GridError(file, "study.name", sname, "unique among the studies", ctx)
            seen.add(sname)
            bad = sorted(set(s) - _STUDY_KEYS)
            if bad:
                raise GridError(file, f"study.{bad[0]}", s[bad[0]],
                                "absent: a study's keys are " + ", ".join(sorted(_STUDY_KEYS)), ctx)
            if not isinstance(s.get("description", ""), str):
                raise GridError(file, "study.description", s["description"], "a string", ctx)
            sbase = _resolve_base(s["base"], file, grid_dir, ctx, top_base) if "base" in s else top_base
            sset = _flatten_set(_check_table(file, "set", s.get("set", {}), ctx))
            studies.append((sname, sbase, sset, _parse_axes(s, file, ctx)))

    # count before expanding
    total = 0
    for _, _, _, saxes in studies:
        n = 1
        for ax in top_axes + saxes:
            n *= len(ax.rows)
        total += n
    if total > limit:
        raise GridError(file, "max_cases", limit, f">= {total} to run this grid",
                        message=f"the grid expands to {total} cases, more than max_cases = {limit}; "
                                f"raise 'max_cases' in the grid (or pass --max-cases) to run it.")

    from .runner import _param_row   # the dataset's column naming (runner imports this module)

    build = resolve_builder(builder)
    # the value of every path the grid varies or sets, read back from each case
    paths: list[str] = []
    for p, _ in top_set:
        paths.append(p)
    for _, _, sset, saxes in studies:
        paths += [p for p, _ in sset]
        for ax in top_axes + saxes:
            paths += ax.keys
    paths = list(dict.fromkeys(paths))

    specs: list[CaseSpec] = []
    by_id: dict[str, CaseSpec] = {}
    n_expanded = 0
    param_columns: dict[str, None] = {}          # ordered union of the dataset's input columns
    solver_parameters: dict[str, list] = {}      # distinct values of every solver_* parameter
    solver_settings: dict[str, dict] = {}        # distinct [solver] tables
    engines: dict[str, str] = {}
    for sname, sbase, sset, saxes in studies:
        base = copy.deepcopy(sbase)
        for p, v in top_set:
            _set_path(base, p, v, file, "[set]")
        for p, v in sset:
            _set_path(base, p, v, file, f"[[study]] '{sname}' set")
        shared = _Shared(base, paths, build)
        axes = top_axes + saxes
        for combo in itertools.product(*[ax.rows for ax in axes]):
            n_expanded += 1
            d = copy_tree(base)
            overrides: dict[str, Any] = {}
            for ax, row in zip(axes, combo):
                for p, v in row.items():
                    _set_path(d, p, v, file, ax.context)
                    overrides[p] = v
            cid = case_id(d)
            if cid in by_id:
                prev = by_id[cid]
                if sname and sname not in prev.study.split(","):
                    prev.study = f"{prev.study},{sname}" if prev.study else sname
                continue
            spec = CaseSpec(len(specs), cid, sname or "", overrides, shared)
            # validate the case with the builder before anything runs
            ov = ", ".join(f"{k}={_show(v)}" for k, v in overrides.items()) or "base case"
            ctx = f"case {spec.index}" + (f" of study '{sname}'" if sname else "") + f" ({ov})"
            try:
                case = build(copy_tree(d))
                params = case.parameters()
                engine = getattr(case, "engine", None) or d.get("engine", "")
            except InputError as e:
                key = getattr(e, "parameter", "?")
                raise GridError(file, key, getattr(e, "value", None), getattr(e, "allowed", ""), ctx,
                                message=f"{e}") from e
            except Exception as e:  # noqa: BLE001 - any rejection stops the sweep before computing
                raise GridError(file, "case", None, "", ctx,
                                message=f"the case builder rejected the case: {type(e).__name__}: {e}") from e
            if not isinstance(params, dict):
                raise GridError(file, "parameters", params, "a dict from case.parameters()", ctx)
            spec.engine = engines.setdefault(str(engine), str(engine))
            values = {}
            for p in paths:
                ok, v = _get_path(d, p)
                if ok:
                    values[p] = v
            for k in _param_row(params, values):
                param_columns.setdefault(k, None)
            for k, v in params.items():
                if k.startswith("solver"):
                    vals = solver_parameters.setdefault(k, [])
                    if v not in vals:
                        vals.append(v)
            sol = d.get("solver")
            if isinstance(sol, dict):
                solver_settings.setdefault(json.dumps(sol, sort_keys=True, default=str), sol)
            by_id[cid] = spec
            specs.append(spec)

    return Plan(grid_path=path, grid_sha256=hashlib.sha256(raw).hexdigest(), name=name,
                description=desc, cases=specs, max_cases=limit, report=report,
                studies=[s[0] for s in studies if s[0]], n_expanded=n_expanded,
                builder=builder_name(builder), param_columns=[k for k in param_columns if k],
                solver_parameters=solver_parameters, solver_settings=list(solver_settings.values()))
