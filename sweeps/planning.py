"""A plan: a grid expanded into its cases, each validated by the case builder before anything
runs (:func:`make_plan`); the grid syntax is in :mod:`sweeps.grid`."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bridgevib.errors import InputError

from .errors import GridError
from .grid import (
    _REPORT_KEYS,
    _STUDY_KEYS,
    _TOP_KEYS,
    DEFAULT_MAX_CASES,
    _deep_merge,
    _flatten_axes,
    _flatten_set,
    _get_path,
    _read_toml,
    _set_path,
    case_id,
    copy_tree,
    expand_values,
    load_grid,
)
from .rows import _param_row, builder_name, resolve_builder, run_batch, spec_dict

__all__ = ["CaseSpec", "Plan", "make_plan"]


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

    def __init__(self, index: int, case_id: str, study: str, overrides: dict, shared: _Shared, engine: str = ""):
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
        return (
            f"CaseSpec(index={self.index}, case_id={self.case_id[:12]!r}, study={self.study!r}, "
            f"overrides={self.overrides!r})"
        )


@dataclass
class Axis:
    kind: str  # "product", "zip" or "cases"
    keys: list[str]
    rows: list[dict]  # one dict path -> value per position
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
    builder: str = "bridgevib.case:build_case"
    param_columns: list[str] = field(default_factory=list)  # input columns, in order
    solver_parameters: dict = field(default_factory=dict)  # distinct values of solver_*
    solver_settings: list = field(default_factory=list)  # distinct [solver] tables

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

        rows = [
            {
                "case_index": c.index,
                "case_id": c.case_id,
                "study": c.study,
                "engine": c.engine,
                **{k: _cell(v) for k, v in c.overrides.items()},
            }
            for c in self.cases
        ]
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

    def estimate(self, jobs: int = 1, builder: Callable | str | None = None, repeat: bool = True) -> dict:
        """Time one case per engine in this process and extrapolate.

        The first case of each engine is run through the sweep's own row builder
        (build, run, peaks, comfort bands) once, which also compiles or loads the
        Numba kernels, and, when that took less than 20 s, once more to time it
        warm.  Returns ``{"per_engine_s", "serial_s", "total_s", "jobs",
        "sample_failed"}``; the total assumes the cases of an engine cost alike,
        ``jobs`` workers that really run in parallel, and about 2 s to start them.
        """
        import time

        build = builder if builder is not None else self.builder
        per: dict[str, float] = {}
        failed: dict[str, str] = {}
        for eng in self.engines:
            spec = next(c for c in self.cases if c.engine == eng)
            times = []
            for _ in range(2 if repeat else 1):
                t0 = time.perf_counter()
                peaks, _ = run_batch([spec_dict(spec)], build, as_table=True)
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
        return {
            "per_engine_s": per,
            "serial_s": serial,
            "total_s": serial / par + (2.0 if par > 1 else 0.0),
            "jobs": jobs,
            "sample_failed": failed,
        }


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
                raise GridError(file, next(iter(cols)), lengths, f"lists of one length in a zip group ({desc})", c)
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


def _resolve_base(value: Any, file: str, grid_dir: Path, ctx: str | None, inherited: dict | None) -> dict:
    if isinstance(value, str):
        p = (grid_dir / value).expanduser()
        if not p.is_file():
            raise GridError(file, "base", value, "the path of an existing case file (relative to the grid)", ctx)
        return _read_toml(p, "case")
    if isinstance(value, dict):
        return _deep_merge(inherited or {}, value)
    raise GridError(file, "base", value, "a case file path or a table of case keys", ctx)


def make_plan(grid: str | Path, builder: Callable | str | None = None, max_cases: int | None = None) -> Plan:
    """Read, expand and validate a grid; nothing is computed.

    Parameters
    ----------
    grid : path or name
        A grid file, or the name of a shipped grid (see :func:`resolve_grid`).
    builder : callable or "module:function", optional
        Case builder ``builder(case_dict) -> case`` (default
        :func:`bridgevib.case.build_case`); every expanded case is built once
        here to validate it and read its ``parameters()``.
    max_cases : int, optional
        Raise the grid's ``max_cases`` limit (default 10000) without editing it.
    """
    path, data, raw = load_grid(grid)
    file = str(path)
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        k = unknown[0]
        raise GridError(
            file,
            k,
            data[k],
            "absent: a grid's keys are " + ", ".join(sorted(_TOP_KEYS)) + " (case keys go in [base], [set] or an axis)",
        )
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
        if not isinstance(studies_raw, list) or not studies_raw or not all(isinstance(s, dict) for s in studies_raw):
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
                raise GridError(
                    file,
                    f"study.{bad[0]}",
                    s[bad[0]],
                    "absent: a study's keys are " + ", ".join(sorted(_STUDY_KEYS)),
                    ctx,
                )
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
        raise GridError(
            file,
            "max_cases",
            limit,
            f">= {total} to run this grid",
            message=f"the grid expands to {total} cases, more than max_cases = {limit}; "
            f"raise 'max_cases' in the grid (or pass --max-cases) to run it.",
        )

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
    param_columns: dict[str, None] = {}  # ordered union of the dataset's input columns
    solver_parameters: dict[str, list] = {}  # distinct values of every solver_* parameter
    solver_settings: dict[str, dict] = {}  # distinct [solver] tables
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
            for ax, row in zip(axes, combo, strict=True):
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
                raise GridError(
                    file, key, getattr(e, "value", None), getattr(e, "allowed", ""), ctx, message=f"{e}"
                ) from e
            except Exception as e:  # noqa: BLE001 - any rejection stops the sweep before computing
                raise GridError(
                    file, "case", None, "", ctx, message=f"the case builder rejected the case: {type(e).__name__}: {e}"
                ) from e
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

    return Plan(
        grid_path=path,
        grid_sha256=hashlib.sha256(raw).hexdigest(),
        name=name,
        description=desc,
        cases=specs,
        max_cases=limit,
        report=report,
        studies=[s[0] for s in studies if s[0]],
        n_expanded=n_expanded,
        builder=builder_name(builder),
        param_columns=[k for k in param_columns if k],
        solver_parameters=solver_parameters,
        solver_settings=list(solver_settings.values()),
    )
