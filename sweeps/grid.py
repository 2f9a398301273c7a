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

    [random]                        # Monte Carlo: random axes (sweeps.sampling), `samples` draws
    samples = 1000                  # per point of the other axes; each draw is a case
    seed = 2027
    "vehicle.speed_mph" = {distribution = "normal", mean = 60, std = 5, low = 40, high = 75}

    rows = "compact"                # one row per case (default with [random]) or "full"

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
(:func:`bridgevib.case.build_case`) before anything runs: an unknown key, a
value of the wrong type or out of range, an axis that names no input, all stop
the sweep with a :class:`GridError` that names the key and the grid file.

Columns: besides every entry of ``case.parameters()``, the dataset carries the
value of every path the grid varies or sets (``CaseSpec.values``) as
``<table>_<key>`` when the engine does not report it under that name.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .errors import GridError

__all__ = [
    "case_id",
    "canonical_json",
    "expand_values",
    "resolve_grid",
    "list_grids",
    "load_grid",
    "copy_tree",
    "DEFAULT_MAX_CASES",
]

DEFAULT_MAX_CASES = 10_000

TOP_KEYS = {
    "name",
    "description",
    "max_cases",
    "base",
    "set",
    "product",
    "zip",
    "cases",
    "random",
    "rows",
    "study",
    "report",
}
STUDY_KEYS = {"name", "description", "base", "set", "product", "zip", "cases", "random"}
REPORT_KEYS = {"group_by"}
_RANGE_KEYS = {"start", "stop", "step", "num", "scale"}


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
    return json.dumps(_normalise(d), sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=True)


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
        raise GridError(
            file,
            key,
            spec,
            "a list of values or a range table {start, stop, step} or {start, stop, num, scale}",
            context,
        )
    only = "absent: a range table has only start, stop, step, num and scale"
    _no_other_keys(file, spec, _RANGE_KEYS, key, only, context)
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
            raise GridError(file, f"{key}.scale", scale, "'linear' with step (use num for a log range)", context)
        if (
            isinstance(step, bool)
            or not isinstance(step, (int, float))
            or not math.isfinite(step)
            or step == 0
            or (stop - start) * step < 0
        ):
            raise GridError(file, f"{key}.step", step, "a finite number, not 0, of the sign of stop - start", context)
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
            vals = [math.exp(a + (b - a) * i / (num - 1)) if num > 1 else float(start) for i in range(num)]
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


def flatten(table: Mapping[str, Any], leaf=None, prefix: str = "") -> list[tuple[str, Any]]:
    """The leaves of nested tables as ``(dotted path, value)``, in file order: a table value
    is descended into unless it is empty or ``leaf(value)`` says it is a value itself (a
    range, a distribution).  ``{"vehicle": {"speed_mph": x}}`` and ``{"vehicle.speed_mph": x}``
    give the same entry."""
    out = []
    for k, v in table.items():
        path = f"{prefix}{k}"
        if isinstance(v, dict) and v and not (leaf is not None and leaf(v)):
            out.extend(flatten(v, leaf, path + "."))
        else:
            out.append((path, v))
    return out


def flatten_axes(table: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """The axes of a [product] or [[zip]] table: a range table is one value."""
    return flatten(table, _is_range)


def flatten_set(table: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """The leaves of nested override tables (nested tables merge key by key)."""
    return flatten(table)


def set_path(d: dict, path: str, value: Any, file: str, context: str) -> None:
    parts = path.split(".")
    if any(p == "" for p in parts):
        raise GridError(file, path, value, "a dotted path of case keys such as 'vehicle.speed_mph'", context)
    cur: Any = d
    for i, p in enumerate(parts[:-1]):
        where = ".".join(parts[: i + 1])
        if isinstance(cur, dict):
            nxt = cur.get(p)
            if nxt is None:
                nxt = cur[p] = {}
            cur = nxt
        elif isinstance(cur, list):
            if not p.isdigit() or int(p) >= len(cur):
                raise GridError(
                    file,
                    path,
                    value,
                    f"a path that names an input (the list '{'.'.join(parts[:i])}' has {len(cur)} items)",
                    context,
                )
            cur = cur[int(p)]
        else:
            raise GridError(
                file,
                path,
                value,
                f"a path that names an input ('{'.'.join(parts[:i])}' is a value, not a table)",
                context,
            )
        if not isinstance(cur, (dict, list)):
            raise GridError(
                file, path, value, f"a path that names an input ('{where}' is a value, not a table)", context
            )
    last = parts[-1]
    if isinstance(cur, list):
        if not last.isdigit() or int(last) >= len(cur):
            raise GridError(file, path, value, "a path that names an input (list index out of range)", context)
        cur[int(last)] = copy_tree(value)
    else:
        cur[last] = copy_tree(value)


def get_path(d: Any, path: str) -> tuple[bool, Any]:
    cur = d
    for p in path.split("."):
        if isinstance(cur, dict) and p in cur:
            cur = cur[p]
        elif isinstance(cur, list) and p.isdigit() and int(p) < len(cur):
            cur = cur[int(p)]
        else:
            return False, None
    return True, cur


def deep_merge(base: dict, over: Mapping[str, Any]) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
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
    for c in [cand, cand.with_name(cand.name + ".toml")] if cand is not None else []:
        if c.is_file():
            return c.resolve()
    shipped = ", ".join(g.stem for g in list_grids()) or "none"
    raise GridError(
        arg,
        "GRID",
        str(arg),
        f"an existing grid file or the name of a shipped grid ({shipped})",
        message=f"no such grid file, and no shipped grid of that name (shipped grids: {shipped}).",
    )


def read_toml(path: Path, what: str = "grid") -> dict:
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise GridError(
            path,
            "file",
            str(path),
            f"a readable {what} file",
            message=f"cannot read the {what} file: {e.strerror or e}.",
        ) from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise GridError(path, "file", str(path), "valid TOML", message=f"invalid TOML: {e}.") from None


def load_grid(path: str | Path | Mapping) -> tuple[Path, dict, bytes]:
    """Read a grid file (``path`` resolved as by :func:`resolve_grid`), or take a grid given as
    a dict (the content of a grid file): its path is then ``<name>.toml`` in the current folder
    (a file that need not exist: it names the grid, its default output folder, and is where
    relative paths in it start), its bytes for the grid's hash are its canonical JSON."""
    if isinstance(path, Mapping):
        data = copy_tree(dict(path))
        name = data.get("name")
        stem = name if isinstance(name, str) and name and "/" not in name and "\\" not in name else "grid"
        return Path.cwd() / f"{stem}.toml", data, canonical_json(data).encode()
    p = resolve_grid(path)
    data = read_toml(p)
    return p, data, p.read_bytes()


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


# ---------------------------------------------------------------------- the grid's own tables
def _no_other_keys(file: str, table: Mapping, known: set, prefix: str, allowed: str, context: str | None = None):
    """A GridError naming the first key of ``table`` (in sorted order) that is not ``known``."""
    bad = sorted(set(table) - known)
    if bad:
        raise GridError(file, f"{prefix}.{bad[0]}", table[bad[0]], allowed, context)


def check_table(file: str, key: str, value: Any, context: str | None = None) -> dict:
    """``value`` if it is a table, else a GridError naming ``key``."""
    if not isinstance(value, dict):
        raise GridError(file, key, value, "a table", context)
    return value


def grid_settings(data: Mapping[str, Any], file: str, max_cases: int | None = None) -> tuple[str, str, int, dict]:
    """The grid's own keys checked (every top-level key known, the nearest suggested for one
    that is not): ``(name, description, max_cases, report)``; ``max_cases`` raises the grid's."""
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        k = unknown[0]
        near = difflib.get_close_matches(k, sorted(TOP_KEYS), n=1, cutoff=0.6)
        raise GridError(
            file,
            k,
            data[k],
            "absent: a grid's keys are " + ", ".join(sorted(TOP_KEYS)) + " (case keys go in [base], [set] or an axis)",
            message=f"{k!r} is not a key of a grid"
            + (f"; did you mean {near[0]!r}?" if near else ".")
            + " A grid's keys are "
            + ", ".join(sorted(TOP_KEYS))
            + " (case keys go in [base], [set] or an axis).",
        )
    name = data.get("name", Path(file).stem)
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
    report = check_table(file, "report", data.get("report", {}))
    _no_other_keys(file, report, REPORT_KEYS, "report", "absent: [report] has only group_by")
    gb = report.get("group_by", None)
    if gb is not None:
        if isinstance(gb, str):
            gb = [gb]
        if not isinstance(gb, list) or not gb or not all(isinstance(x, str) for x in gb):
            raise GridError(file, "report.group_by", report["group_by"], "a column name or a list of them")
        report = {"group_by": gb}
    return name, desc, limit, report


def study_tables(data: Mapping[str, Any], file: str) -> list[tuple[str, str, dict]] | None:
    """The grid's ``[[study]]`` tables checked for their own keys (a unique name, known keys,
    a text description): ``(name, context for messages, table)`` each; None without studies."""
    studies_raw = data.get("study", None)
    if studies_raw is None:
        return None
    if isinstance(studies_raw, dict):
        studies_raw = [studies_raw]
    if not isinstance(studies_raw, list) or not studies_raw or not all(isinstance(s, dict) for s in studies_raw):
        raise GridError(file, "study", studies_raw, "a non-empty array of tables ([[study]])")
    out = []
    seen = set()
    for j, s in enumerate(studies_raw):
        sname = s.get("name", f"study {j + 1}")
        ctx = f"[[study]] '{sname}'"
        if not isinstance(sname, str) or not sname:
            raise GridError(file, "study.name", sname, "a non-empty string", f"[[study]] #{j + 1}")
        if sname in seen:
            raise GridError(file, "study.name", sname, "unique among the studies", ctx)
        seen.add(sname)
        _no_other_keys(file, s, STUDY_KEYS, "study", "absent: a study's keys are " + ", ".join(sorted(STUDY_KEYS)), ctx)
        if not isinstance(s.get("description", ""), str):
            raise GridError(file, "study.description", s["description"], "a string", ctx)
        out.append((sname, ctx, s))
    return out
