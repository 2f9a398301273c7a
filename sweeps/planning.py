"""A plan: a grid expanded into its cases, validated before anything runs (:func:`make_plan`);
the grid syntax is in :mod:`sweeps.grid`.

A plan is lazy.  It keeps each study's base case and its axes, and makes a case
(:class:`CaseSpec`: index, id, study, axis values) only when asked for it: case ``i`` of a
study is a mixed-radix number over its axes, the first axis slowest.  When a case can occur
twice (several studies, or axes that repeat a value or overlap), the plan computes every
case's id once and keeps each case once, its studies merged.

Validation does not build every case.  The planner validates each *distinct sub-case* once:
a case's tables fall into groups that are checked together (for the engines of bridgevib, the
bridge, the vehicle, the initial conditions, the solver and the model options belong together,
while the surface and the output request stand alone); the planner checks every distinct
combination of the values that the grid gives each group, the other groups at their first
value.  A case builder may say how (``builder.validate(case_dict)``, and
``builder.independent_tables``); :func:`bridgevib.case.build_case` does, and so does the
toy engine of :mod:`sweeps.testing`.  A builder that says nothing has its cases checked by
the engines' own checks when they are bridgevib cases, and only when it builds them otherwise.
The builder itself runs once per case, in the worker.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from bridgevib.errors import InputError, Interval

from .errors import GridError
from .grid import (
    canonical_json,
    case_id,
    check_table,
    copy_tree,
    deep_merge,
    expand_values,
    flatten_axes,
    flatten_set,
    get_path,
    grid_settings,
    load_grid,
    read_toml,
    set_path,
    study_tables,
)
from .rows import DEFAULT_BUILDER, ROWS_MODES, builder_name, resolve_builder, run_batch, spec_dict
from .sampling import SETTINGS as _RANDOM_SETTINGS
from .sampling import RandomSpec, draw, parse_random

__all__ = ["CaseSpec", "Plan", "make_plan"]


@dataclass
class Axis:
    kind: str  # "product", "zip" or "cases"
    keys: list[str]
    rows: list[dict]  # one dict path -> value per position
    context: str

    @property
    def tables(self) -> set[str]:
        """The top-level keys of the case that this axis sets."""
        return {k.split(".", 1)[0] for k in self.keys}


class _Study:
    """One study of a plan: its base case (the grid's and the study's [set] applied), its axes,
    and the paths whose values the dataset carries.

    With random axes (``random``, a :class:`~sweeps.sampling.RandomSpec`) the study's
    combination ``k`` is sample ``k // n_points`` at point ``k % n_points`` of the other axes
    (the sample slowest): the cases of a shorter run are the first cases of a longer one."""

    __slots__ = (
        "name",
        "base",
        "axes",
        "sizes",
        "n",
        "paths",
        "builder",
        "random",
        "n_samples",
        "n_points",
        "rows",
        "_blocks",
    )

    def __init__(
        self,
        name: str,
        base: dict,
        axes: list[Axis],
        paths: list[str],
        builder: Callable,
        random: RandomSpec | None = None,
        n_samples: int = 0,
    ):
        self.name, self.base, self.axes, self.paths, self.builder = name, base, axes, paths, builder
        self.sizes = [len(ax.rows) for ax in axes]
        n = 1
        for k in self.sizes:
            n *= k
        self.n_points = n
        self.random = random
        self.n_samples = int(n_samples) if random is not None else 1
        self.n = n * self.n_samples
        self.rows = "full"
        self._blocks: dict = {}

    def digits(self, k: int) -> list[int]:
        """The row of every axis of this study's ``k``-th combination (first axis slowest)."""
        k = k % self.n_points
        out = [0] * len(self.sizes)
        for j in range(len(self.sizes) - 1, -1, -1):
            k, out[j] = divmod(k, self.sizes[j])
        return out

    def sample_of(self, k: int) -> int | None:
        """The draw index of combination ``k`` (None without random axes)."""
        return None if self.random is None else k // self.n_points

    def point_key(self, k: int) -> str | None:
        """The stable key of the point of the other axes (its study and axis values): the draws
        of a point do not change when points are added (ignored with common random numbers)."""
        if self.random is None or self.random.common_random_numbers:
            return None
        fixed: dict[str, Any] = {}
        for ax, r in zip(self.axes, self.digits(k), strict=True):
            fixed.update(ax.rows[r])
        return canonical_json({"study": self.name, "point": fixed})

    def drawn(self, k: int) -> dict:
        """The random axes' values of combination ``k`` (path -> value), from its block of
        draws (a block is drawn once and kept; a few blocks are kept)."""
        spec = self.random
        s = k // self.n_points
        pk = self.point_key(k)
        b = s // spec.block_size
        key = (pk, b)
        block = self._blocks.get(key)
        if block is None:
            if len(self._blocks) >= 16:
                self._blocks.clear()
            start = b * spec.block_size
            block = {p: v.tolist() for p, v in draw(spec, start, start + spec.block_size, pk).items()}
            self._blocks[key] = block
        j = s - b * spec.block_size
        return {p: copy_tree(v[j]) for p, v in block.items()}

    def overrides(self, k: int) -> dict:
        out: dict[str, Any] = {}
        for ax, r in zip(self.axes, self.digits(k), strict=True):
            out.update(ax.rows[r])
        if self.random is not None:
            out.update(self.drawn(k))
        return out

    def case_dict(self, overrides: Mapping[str, Any]) -> dict:
        d = copy_tree(self.base)
        for p, v in overrides.items():
            set_path(d, p, v, "", "")
        return d

    def ident(self, k: int, d: Mapping[str, Any]) -> str:
        """The id of combination ``k`` whose case dict is ``d``: its hash; a draw's id also
        holds its sample index, so that two draws that happen to give the same case (discrete
        axes) stay two cases of the Monte Carlo estimate."""
        if self.random is None:
            return case_id(d)
        return case_id({"case": d, "sample": k // self.n_points})

    def duplicate_free(self) -> bool:
        """True when no two combinations can make the same case: every axis's rows are distinct
        and no two axes set the same path (or a path inside another's)."""
        paths = [k for ax in self.axes for k in ax.keys]
        for a, b in itertools.combinations(paths, 2):
            if a == b or a.startswith(b + ".") or b.startswith(a + "."):
                return False
        return all(len({canonical_json(r) for r in ax.rows}) == len(ax.rows) for ax in self.axes)


class CaseSpec:
    """One case of a plan, made when asked for.

    The index, id, study, engine and the axis values (``overrides``); the full case dict,
    its ``values`` and its ``parameters()`` are made from the study's base when asked for.
    ``case`` is kept once read (so that it can be edited before a run); the runner reads
    :meth:`case_dict`, which does not keep it.
    """

    __slots__ = (
        "index",
        "study",
        "overrides",
        "engine",
        "_study",
        "_case",
        "_parameters",
        "_id",
        "_kept",
        "_sample",
        "_ids",
    )

    def __init__(
        self,
        index: int,
        study: str,
        overrides: dict,
        owner: _Study,
        engine: str,
        cid: str | None = None,
        kept: dict | None = None,
        sample: int | None = None,
        ids: _IdCache | None = None,
    ):
        self.index, self.study, self.overrides, self.engine = index, study, overrides, engine
        self._study, self._case, self._parameters, self._id, self._kept = owner, None, None, cid, kept
        self._sample, self._ids = sample, ids

    @property
    def case_id(self) -> str:
        """The case's identity: the hash of its canonical JSON (:func:`sweeps.grid.case_id`;
        with the draw index for a random draw)."""
        if self._id is None:
            d = self.case_dict()
            s = self.sample
            self._id = case_id(d) if s is None else case_id({"case": d, "sample": s})
            if self._ids is not None and self._case is None:  # the plan's own case: the plan keeps its id
                self._ids.put(self.index, self._id)
        return self._id

    @property
    def sample(self) -> int | None:
        """The draw index of a Monte Carlo case (its ``sample`` column), None otherwise."""
        return self._sample

    def case_dict(self) -> dict:
        """The full case dict (a fresh copy unless :attr:`case` was read and kept)."""
        if self._case is not None:
            return self._case
        return self._study.case_dict(self.overrides)

    @property
    def case(self) -> dict:
        """The case dict, kept with this case (edits to it are what the run uses)."""
        if self._case is None:
            self._case = self.case_dict()
            if self._ids is not None:  # its id is the hash of this dict, as it may be edited
                self._id = None
            if self._kept is not None:  # the plan hands out this object from now on
                self._kept[self.index] = self
        return self._case

    @property
    def values(self) -> dict:
        """The value of every path the grid varies or sets, read back from this case."""
        return self.values_in(self.case_dict())

    def values_in(self, d: Mapping[str, Any]) -> dict:
        """:attr:`values` read from ``d``, this case's dict (:meth:`case_dict`) when the caller
        has it already (made once, not twice); the values are copies, not parts of ``d``."""
        out = {}
        for p in self._study.paths:
            ok, v = get_path(d, p)
            if ok:
                out[p] = copy_tree(v)
        return out

    @property
    def parameters(self) -> dict:
        """``case.parameters()`` of the built case (built on first use; not part of a run)."""
        if self._parameters is None:
            self._parameters = dict(self._study.builder(self.case_dict()).parameters())
        return self._parameters

    def __repr__(self) -> str:
        return (
            f"CaseSpec(index={self.index}, case_id={self.case_id[:12]!r}, study={self.study!r}, "
            f"overrides={self.overrides!r})"
        )


def _engine_of(d: Mapping[str, Any]) -> str:
    e = d.get("engine", "continuous")
    return e if isinstance(e, str) else str(e)


class _IdCache:
    """The case ids computed so far, by case index: a case id is 16 hex digits, kept as a
    64-bit integer with a bitmap of the ids known (9 bytes per case; the pages of cases never
    asked for are never touched).  A sweep asks for every id at dispatch and again to
    consolidate; each is hashed once."""

    def __init__(self, n: int):
        self.ids = np.zeros(n, dtype=np.uint64)
        self.known = np.zeros(n, dtype=bool)

    def get(self, i: int) -> str | None:
        return f"{int(self.ids[i]):016x}" if self.known[i] else None

    def put(self, i: int, cid: str) -> None:
        if len(cid) == 16:
            self.ids[i] = int(cid, 16)
            self.known[i] = True


class _Cases(Sequence):
    """The cases of a plan, made on demand (a sequence of :class:`CaseSpec`)."""

    def __init__(self, studies: list[_Study], unique: tuple | None):
        self._studies = studies
        self._offsets = list(itertools.accumulate([0] + [s.n for s in studies]))
        # unique: None (every combination is a case) or (study index, combination, id, studies) per case
        self._unique = unique
        self._kept: dict[int, CaseSpec] = {}  # the cases whose dict was read (and may be edited)
        self._ids = _IdCache(len(self)) if unique is None else None

    def ids_uint64(self) -> np.ndarray:
        """Every case's id as a 64-bit integer, by case index (each hashed once per plan)."""
        if self._ids is None:
            return np.fromiter((int(c.case_id, 16) for c in self), dtype=np.uint64, count=len(self))
        for i in np.flatnonzero(~self._ids.known):
            self._make(int(i)).case_id  # noqa: B018 - computes and keeps the id
        kept = [i for i in self._kept if self._kept[i]._case is not None]
        out = self._ids.ids.copy()
        for i in kept:  # a case read (and perhaps edited) has the id it was given
            out[i] = int(self._kept[i].case_id, 16)
        return out

    def __len__(self) -> int:
        return len(self._unique[0]) if self._unique is not None else self._offsets[-1]

    def _make(self, i: int) -> CaseSpec:
        kept = self._kept.get(i)
        if kept is not None:
            return kept
        if self._unique is not None:
            si, k, cid, names = (col[i] for col in self._unique)
            st = self._studies[si]
            ov = st.overrides(k)
            engine = _engine_of(st.case_dict(ov)) if "engine" in ov else _engine_of(st.base)
            return CaseSpec(i, names, ov, st, engine, cid, self._kept, st.sample_of(k))
        si = 0
        while i >= self._offsets[si + 1]:
            si += 1
        st = self._studies[si]
        k = i - self._offsets[si]
        ov = st.overrides(k)
        engine = _engine_of(st.case_dict(ov)) if any(p.split(".")[0] == "engine" for p in ov) else _engine_of(st.base)
        cid = self._ids.get(i)
        return CaseSpec(i, st.name, ov, st, engine, cid, self._kept, st.sample_of(k), self._ids)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self._make(j) for j in range(*i.indices(len(self)))]
        n = len(self)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(i)
        return self._make(i)

    def __iter__(self):
        for i in range(len(self)):
            yield self._make(i)


@dataclass
class Plan:
    """A validated, expanded grid: the cases to run, in order (made on demand)."""

    grid_path: Path
    grid_sha256: str
    name: str
    description: str
    cases: Sequence[CaseSpec]
    max_cases: int
    report: dict = field(default_factory=dict)
    studies: list[str] = field(default_factory=list)
    n_expanded: int = 0
    builder: str = DEFAULT_BUILDER
    solver_settings: list = field(default_factory=list)  # distinct [solver] tables
    structure_sha256: str = ""  # the plan's identity: its studies' bases and axes
    engine_counts: dict = field(default_factory=dict)
    n_validated: int = 0  # sub-cases validated before any run
    random: RandomSpec | None = None  # the [random] settings (the axes of every study)
    n_samples: int = 0  # draws per point of the other axes (Monte Carlo plans)
    rows: str = "full"  # "full": one row per case and location; "compact": one row per case
    remake: Callable | None = field(default=None, repr=False)  # n_samples -> the plan with that many draws

    @property
    def monte_carlo(self) -> bool:
        """Whether the plan has random axes."""
        return self.random is not None

    def with_samples(self, n: int) -> Plan:
        """The same grid with ``n`` draws per point: its first cases are this plan's (the draws
        are fixed by the seed); only the new draws are validated."""
        if self.remake is None:
            raise InputError("plan", self.name, "a Monte Carlo plan (a grid with [random])")
        return self.remake(int(n))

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
        """Every case's id, in order (computed on demand: one hash per case)."""
        return [c.case_id for c in self.cases]

    @property
    def plan_sha256(self) -> str:
        """The plan's identity, from its structure (the studies' bases and axes, how duplicates
        were merged), not from its cases one by one: the same grid gives the same plan."""
        return self.structure_sha256

    @property
    def engines(self) -> dict[str, int]:
        return dict(self.engine_counts)

    def frame(self):
        """The cases as a DataFrame: index, case_id, study, engine and the axis values."""
        import pandas as pd

        rows = [
            {
                "case_index": c.index,
                "case_id": c.case_id,
                "study": c.study,
                "engine": c.engine,
                **({"sample": c.sample} if c.sample is not None else {}),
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
            if c.sample is not None:
                st += f"sample {c.sample}: "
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
                peaks, _ = run_batch([spec_dict(spec)], build)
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


def _parse_axes(tbl: Mapping[str, Any], file: str, ctx: str) -> list[Axis]:
    axes: list[Axis] = []
    if "product" in tbl:
        prod = check_table(file, "product", tbl["product"], ctx or None)
        for path, spec in flatten_axes(prod):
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
            items = flatten_axes(z)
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
        rows = [dict(flatten_set(x)) for x in cases]
        keys: list[str] = []
        for r in rows:
            keys += [k for k in r if k not in keys]
        axes.append(Axis("cases", keys, rows, c))
    return axes


# ---------------------------------------------------------------------- random axes
def _key_range(key) -> Interval | frozenset | None:
    """What a schema :class:`~bridgevib.schema.Key` allows, as a sampling range (None: text
    without choices, not checked)."""
    if key.type == "bool":
        return frozenset({True, False})
    if key.choices is not None:
        return frozenset(key.choices)
    if key.type == "text":
        return None
    import math

    c = key.check or Interval()
    return replace(c, hi=math.inf if key.inf else c.hi, integer=key.type == "integer")


def _schema_ranges(base: dict, paths: Sequence[str], file: str, ctx: str, specs: Mapping | None = None) -> dict:
    """The allowed range of every random path, from the engine's case schema
    (:mod:`bridgevib.schema`); a path that names no key is refused."""
    from bridgevib.case import ENGINES, TOP, engine_tables

    engine = _engine_of(base)
    tables = {t.name: t for t in engine_tables(engine)} if engine in ENGINES else {}
    out: dict = {}
    for path in paths:
        parts = path.split(".")
        if len(parts) >= 4 and f"{parts[0]}.{parts[1]}" in tables and parts[2].isdigit():
            # a key of an entry of an array of tables within a table (bridge.damage.0.EI_factor)
            parts = [f"{parts[0]}.{parts[1]}", *parts[3:]]
        entries = base.get(parts[0])
        if len(parts) > 2 and parts[1].isdigit() and isinstance(entries, list) and parts[0] in tables:
            # an entry of an array of tables ([[vehicles]]): its own keys, those of the table it
            # stands for ([vehicle]), and its nested tables (initial = {...}) by their own keys
            if int(parts[1]) >= len(entries):
                raise GridError(
                    file,
                    path,
                    (specs or {}).get(path),
                    f"a path to an entry of [[{parts[0]}]], which has {len(entries)} (counted from 0)",
                    ctx,
                )
            rest = parts[2:]
            if len(rest) > 1 and rest[0] in tables and tables[rest[0]].by is None:
                t = tables[rest[0]]
                tname, keys, typed, index = f"{parts[0]}.{parts[1]}.{t.name}", t.keys, rest[1], rest[2:]
            else:
                tname = f"{parts[0]}.{parts[1]}"
                single = tables.get(parts[0][:-1])
                keys = tables[parts[0]].keys + (single.keys if single is not None else ())
                typed, index = rest[0], rest[1:]
            out.update(_key_range_of(path, tname, keys, typed, index, file, ctx))
            continue
        if len(parts) == 1:
            keys, tname = TOP.keys, None
        else:
            t = tables.get(parts[0])
            if t is None:
                raise GridError(
                    file,
                    path,
                    (specs or {}).get(path),
                    f"a path that names an input: {parts[0]!r} is not a table of a {engine!r} case "
                    f"({', '.join(tables)})",
                    ctx,
                )
            tname = t.name
            variant = None
            if t.by is not None:
                sub = base.get(t.name) if isinstance(base.get(t.name), dict) else {}
                variant = sub.get(t.by, t.key(t.by).default or None)
            keys = t.all_keys(variant if variant in t.variants else None)
        typed = parts[0] if tname is None else parts[1]
        index = parts[2:] if tname is not None else parts[1:]
        out.update(_key_range_of(path, tname, keys, typed, index, file, ctx))
    return out


def _key_range_of(path, tname, keys, typed, index, file, ctx) -> dict:
    """``{path: range}`` of the key ``typed`` among ``keys`` (of table ``tname``; ``index``:
    the path's parts after the key, one item of a list at most); {} for a key without one."""
    hit = next((k for k in keys if k.match(typed) is not None), None)
    if hit is None or (index and (not index[0].isdigit() or len(index) > 1 or hit.many is False)):
        shown = ", ".join(f"{k.name}_<unit>" if k.dimension else k.name for k in keys)
        where = f"[{tname}]" if tname else "the top level"
        if hit is None:  # a misspelled key: the nearest, as a case file's unknown key gets
            spellings = [sp for k in keys for sp in k.spellings()]
            near = difflib.get_close_matches(typed, spellings, n=1, cutoff=0.6)
            head = path[: len(path) - len(".".join([typed, *index]))]
            hint = f"; did you mean {head + '.'.join([near[0], *index])!r}?" if near else ""
            why = f"{typed} is not a key of {where}{hint}"
        else:
            why = f"{hit.name} takes {'no item index' if hit.many is False else 'one item index, from 0'}"
        raise GridError(
            file,
            path,
            path,
            f"a path that names an input: a key of {where} ({shown})",
            ctx,
            message=f"{path!r} names no input: {why}{'' if why.endswith('?') else '.'} Known keys of {where}: {shown}.",
        )
    r = _key_range(hit)
    return {} if r is None else {path: r}


def _random_table(tbl: Any, file: str, ctx: str, settings: bool) -> dict:
    """A [random] table checked for its place: a study's holds random axes only."""
    tbl = check_table(file, "random", tbl, ctx or None)
    if not settings:
        bad = [k for k in tbl if k in _RANDOM_SETTINGS]
        if bad:
            raise GridError(
                file,
                f"random.{bad[0]}",
                tbl[bad[0]],
                "given in the top-level [random] table: a study's [random] holds random axes only "
                "(the draws' settings are the grid's)",
                ctx,
            )
    return tbl


def _merge_random(top: dict | None, study: dict | None) -> dict | None:
    """The [random] table of a study: the grid's settings and axes, the study's axes added (a
    path the study gives again replaces the grid's)."""
    if top is None and study is None:
        return None
    from .sampling import axis_entries as _random_axes

    out = {k: v for k, v in (top or {}).items() if k in _RANDOM_SETTINGS}
    for p, v in _random_axes(top or {}) + _random_axes(study or {}):
        out.pop(p, None)
        out[p] = v
    return out


def _resolve_base(value: Any, file: str, grid_dir: Path, ctx: str | None, inherited: dict | None) -> dict:
    if isinstance(value, str):
        p = (grid_dir / value).expanduser()
        if not p.is_file():
            raise GridError(file, "base", value, "the path of an existing case file (relative to the grid)", ctx)
        return read_toml(p, "case")
    if isinstance(value, dict):
        return deep_merge(inherited or {}, value)
    raise GridError(file, "base", value, "a case file path or a table of case keys", ctx)


def _component_combos(st: _Study, groups: list[set[str]]):
    """For each group of tables that is validated together, every distinct combination of the
    rows of the axes that touch it (the other axes at their first row): ``(rows, combination
    number k)`` pairs, the first combination of the study that has those rows."""
    for group in groups:
        idx = [j for j, ax in enumerate(st.axes) if ax.tables & group]
        if not idx and group is not groups[0]:
            continue
        for rows in itertools.product(*[range(st.sizes[j]) for j in idx]):
            digits = [0] * len(st.axes)
            for j, r in zip(idx, rows, strict=True):
                digits[j] = r
            k = 0
            for j, size in enumerate(st.sizes):
                k = k * size + digits[j]
            yield k


def _groups(st: _Study, independent: tuple) -> list[set[str]]:
    """The tables validated together: the independent tables alone, everything else together;
    an axis that sets several tables joins them."""
    tables = set(st.base) | {t for ax in st.axes for t in ax.tables}
    groups = [{t} for t in sorted(tables) if t in independent]
    rest = {t for t in tables if t not in independent}
    groups = [rest] + groups
    changed = True
    while changed:  # an axis across groups merges them
        changed = False
        for ax in st.axes:
            hit = [g for g in groups if g & ax.tables]
            if len(hit) > 1:
                merged = set().union(*hit)
                groups = [g for g in groups if g not in hit]
                groups.insert(0, merged)
                changed = True
    return groups


def _validator(build: Callable, builder: Callable | str | None, studies: list[_Study]):
    """How the planner validates a case: (function, independent tables) or None."""
    fn = getattr(build, "validate", None)
    if fn is not None:
        return fn, tuple(getattr(build, "independent_tables", ()))
    from bridgevib.case import ENGINES, build_case

    if all(_engine_of(st.base) in ENGINES for st in studies):  # bridgevib cases: the engines' own checks
        return build_case.validate, tuple(build_case.independent_tables)
    return None


def _validation_bar(progress, objs, how, validate_from):
    """The validation's progress bar (see :func:`make_plan`): of the draws when every study is
    a Monte Carlo one (each draw is validated), else a count and a rate."""
    from bridgevib.progress import progress_bar

    total = None
    if how and all(st.random is not None for st in objs):
        total = sum(st.n - validate_from * st.n_points for st in objs)
    if progress is True or progress is False:
        return progress_bar(total, desc="validating", unit="case", enabled=bool(progress), delay=2.0)
    return progress_bar(total, desc="validating", unit="case", stream=progress, force=True)


def _validate_studies(objs, how, file, cases, unique, index_of, offsets, validate_from, bar):
    """Each distinct sub-case validated once: (number validated, the distinct solver tables,
    cases per engine)."""
    solver_settings: dict[str, dict] = {}
    n_validated = 0
    engine_counts: dict[str, int] = {}
    for si, st in enumerate(objs):
        seen: set[int] = set()
        groups = _groups(st, how[1] if how else ())
        if st.random is not None:  # every draw is a distinct sub-case: each is checked (once)
            combos = range(validate_from * st.n_points, st.n) if how else ()
        else:
            combos = _component_combos(st, groups) if how else ()
        for k in combos:
            if k in seen:
                continue
            seen.add(k)
            ov = st.overrides(k)
            d = st.case_dict(ov)
            idx = index_of.get((si, k), offsets[si] + k) if unique is not None else offsets[si] + k
            what = ", ".join(f"{p}={_show(v)}" for p, v in ov.items()) or "base case"
            if st.random is not None:
                what = f"sample {st.sample_of(k)}: {what}"
            ctx = f"case {idx}" + (f" of study '{st.name}'" if st.name else "") + f" ({what})"
            try:
                how[0](d, f"{file}: {ctx}")
            except GridError:
                raise
            except InputError as e:
                msg = str(e)
                if msg.startswith(f"{file}: "):
                    msg = msg[len(file) + 2 :]
                if msg.startswith(f"{ctx}: "):
                    msg = msg[len(ctx) + 2 :]
                raise GridError(
                    file,
                    getattr(e, "parameter", "?"),
                    getattr(e, "value", None),
                    getattr(e, "allowed", ""),
                    ctx,
                    message=msg,
                ) from e
            except Exception as e:  # noqa: BLE001 - any rejection stops the sweep before computing
                raise GridError(
                    file, "case", None, "", ctx, message=f"the case builder rejected the case: {type(e).__name__}: {e}"
                ) from e
            n_validated += 1
            bar.update(1)
            sol = d.get("solver")
            if isinstance(sol, dict):
                solver_settings.setdefault(json.dumps(sol, sort_keys=True, default=str), sol)
        # cases per engine (the engine is the base's unless an axis sets it)
        eng_axes = [j for j, ax in enumerate(st.axes) if "engine" in ax.tables]
        if not eng_axes:
            n_st = st.n if unique is None else sum(1 for x in unique[0] if x == si)
            engine_counts[_engine_of(st.base)] = engine_counts.get(_engine_of(st.base), 0) + n_st
        else:
            for c in cases:
                if c._study is st:
                    engine_counts[c.engine] = engine_counts.get(c.engine, 0) + 1
    return n_validated, solver_settings, engine_counts


def make_plan(
    grid: str | Path,
    builder: Callable | str | None = None,
    max_cases: int | None = None,
    samples: int | None = None,
    validate_from: int = 0,
    progress=False,
) -> Plan:
    """Read, expand and validate a grid; nothing is computed.

    Parameters
    ----------
    grid : path or name
        A grid file, or the name of a shipped grid (see :func:`resolve_grid`).
    builder : callable or "module:function", optional
        Case builder ``builder(case_dict) -> case`` (default
        :func:`bridgevib.case.build_case`).  The plan validates every distinct sub-case
        once (see the module's docstring); the builder runs once per case, in the worker.
    max_cases : int, optional
        Raise the grid's ``max_cases`` limit (default 10000) without editing it.
    samples : int, optional
        Draws per point of a Monte Carlo grid (default its ``[random] samples``): the rounds
        of an adaptive run.
    validate_from : int
        Validate the draws from this index on only (the earlier ones were validated by the
        plan this one extends).
    progress : bool or stream
        True: a progress bar of the validation on stderr (a terminal only) once it has taken
        more than 2 s; a stream: drawn on it at once (tests).
    """
    path, data, raw = load_grid(grid)
    file = str(path)
    name, desc, limit, report = grid_settings(data, file, max_cases)
    top_random = _random_table(data["random"], file, "", True) if "random" in data else None
    rows = data.get("rows", "compact" if top_random is not None or _any_study_random(data) else "full")
    if rows not in ROWS_MODES:
        raise GridError(file, "rows", rows, "one of " + ", ".join(repr(m) for m in ROWS_MODES))

    grid_dir = path.parent
    top_base = _resolve_base(data.get("base", {}), file, grid_dir, None, None)
    top_set = flatten_set(check_table(file, "set", data.get("set", {})))
    top_axes = _parse_axes(data, file, "")

    studies = _studies(data, file, grid_dir, top_base, top_random)

    build = resolve_builder(builder)
    specs = _random_specs(studies, top_set, top_axes, build, builder, file, grid_dir)
    bad_samples = isinstance(samples, bool) or not isinstance(samples, int) or samples < 1
    if samples is not None and any(sp is not None for sp in specs) and bad_samples:
        raise InputError("samples", samples, "an integer >= 1")
    n_samples = samples if samples is not None else next((sp.samples for sp in specs if sp is not None), 0)

    _check_count(studies, specs, top_axes, n_samples, limit, file)  # before expanding

    objs = _study_objects(studies, specs, top_set, top_axes, build, n_samples, rows, file)

    unique = _each_case_once(objs)
    cases = _Cases(objs, unique)
    n_expanded = sum(st.n for st in objs)

    # validation: each distinct sub-case once
    index_of: dict[tuple[int, int], int] = {}
    if unique is not None:
        index_of = {(si, k): i for i, (si, k) in enumerate(zip(unique[0], unique[1], strict=True))}
    offsets = cases._offsets
    how = _validator(build, builder, objs)
    bar = _validation_bar(progress, objs, how, validate_from)
    try:
        n_validated, solver_settings, engine_counts = _validate_studies(
            objs, how, file, cases, unique, index_of, offsets, validate_from, bar
        )
    finally:
        bar.close()
    structure = json.dumps(
        [[st.name, st.base, [[ax.kind, ax.keys, ax.rows] for ax in st.axes]] for st in objs]
        + [unique is not None]
        + [[_random_identity(st.random), st.n_samples] for st in objs if st.random is not None],
        sort_keys=True,
        default=str,
    )
    random_all = _random_of_all(specs)
    if random_all is not None:

        def remake(n: int, _grid=path, _builder=builder, _max=max_cases, _from=n_samples) -> Plan:
            return make_plan(_grid, builder=_builder, max_cases=_max, samples=n, validate_from=min(_from, n))

    else:
        remake = None
    return Plan(
        grid_path=path,
        grid_sha256=hashlib.sha256(raw).hexdigest(),
        name=name,
        description=desc,
        cases=cases,
        max_cases=limit,
        report=report,
        studies=[s[0] for s in studies if s[0]],
        n_expanded=n_expanded,
        builder=builder_name(builder),
        solver_settings=list(solver_settings.values()),
        structure_sha256=hashlib.sha256(structure.encode()).hexdigest(),
        engine_counts=engine_counts,
        n_validated=n_validated,
        random=random_all,
        n_samples=n_samples if random_all is not None else 0,
        rows=rows,
        remake=remake,
    )


def _studies(data: Mapping[str, Any], file: str, grid_dir: Path, top_base: dict, top_random) -> list[tuple]:
    """Each study as (name or None, base, set entries, axes, its [random] table): the grid's
    [[study]] tables (:func:`~sweeps.grid.study_tables`), or the grid itself as one."""
    tables = study_tables(data, file)
    if tables is None:
        return [(None, top_base, [], [], top_random)]
    studies = []
    for sname, ctx, s in tables:
        sbase = _resolve_base(s["base"], file, grid_dir, ctx, top_base) if "base" in s else top_base
        sset = flatten_set(check_table(file, "set", s.get("set", {}), ctx))
        srandom = _random_table(s["random"], file, ctx, False) if "random" in s else None
        studies.append((sname, sbase, sset, _parse_axes(s, file, ctx), _merge_random(top_random, srandom)))
    return studies


def _random_specs(studies, top_set, top_axes, build, builder, file: str, grid_dir: Path) -> list:
    """The random axes of each study (a :class:`~sweeps.sampling.RandomSpec` or None),
    checked against what the inputs allow (the case schema) and against the other axes."""
    specs: list[RandomSpec | None] = []
    for sname, sbase, sset, saxes, srand in studies:
        ctx = f"[[study]] '{sname}' [random]" if sname else "[random]"
        if srand is None:
            if any(st[4] is not None for st in studies):
                raise GridError(
                    file, "random", None, "random axes in every study of a Monte Carlo grid", f"[[study]] '{sname}'"
                )
            specs.append(None)
            continue
        from .sampling import axis_entries as _random_axes

        rentries = dict(_random_axes(srand))
        rpaths = list(rentries)
        probe_base = copy.deepcopy(sbase)
        for p, v in top_set + list(sset):
            set_path(probe_base, p, v, file, "[set]")
        ranges_of = getattr(build, "random_ranges", None)
        if ranges_of is not None:
            ranges = ranges_of(probe_base, rpaths)
        elif _engine_of(probe_base) in _bridgevib_engines() and builder_name(builder) == DEFAULT_BUILDER:
            ranges = _schema_ranges(probe_base, rpaths, file, ctx, rentries)
        else:
            ranges = {}
        spec = parse_random(srand, ranges, file=file, grid_dir=grid_dir)
        for ax in top_axes + saxes:
            for k in ax.keys:
                for p in rpaths:
                    if k == p or k.startswith(p + ".") or p.startswith(k + "."):
                        raise GridError(file, p, k, f"a path that no other axis sets (also set by {ax.context})", ctx)
        specs.append(spec)
    return specs


def _check_count(studies, specs, top_axes, n_samples: int, limit: int, file: str) -> None:
    """Refuse a grid of more than ``limit`` cases, counted before anything is expanded."""
    total = 0
    for (_, _, _, saxes, _), sp in zip(studies, specs, strict=True):
        n = 1 if sp is None else n_samples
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


def _study_objects(studies, specs, top_set, top_axes, build, n_samples: int, rows: str, file: str) -> list:
    """Each study's :class:`_Study`: its base with the [set] entries, its axes, its draws; every
    axis path checked on the base; the value of every path the grid varies or sets is read
    back from each case."""
    paths: list[str] = [p for p, _ in top_set]
    for (_, _, sset, saxes, _), sp in zip(studies, specs, strict=True):
        paths += [p for p, _ in sset]
        for ax in top_axes + saxes:
            paths += ax.keys
        paths += list(sp.paths) if sp is not None else []
    paths = list(dict.fromkeys(paths))
    objs: list[_Study] = []
    for (sname, sbase, sset, saxes, _), sp in zip(studies, specs, strict=True):
        base = copy.deepcopy(sbase)
        for p, v in top_set:
            set_path(base, p, v, file, "[set]")
        for p, v in sset:
            set_path(base, p, v, file, f"[[study]] '{sname}' set")
        axes = top_axes + saxes
        # every axis path must name an input of the base (checked on the first row of each axis)
        probe = copy_tree(base)
        for ax in axes:
            for p, v in ax.rows[0].items():
                set_path(probe, p, v, file, ax.context)
        st = _Study(sname or "", base, axes, paths, build, sp, n_samples)
        st.rows = rows
        if sp is not None:
            for p, v in st.drawn(0).items():
                set_path(probe, p, v, file, "[random]")
        objs.append(st)
    if not any(st.base for st in objs) and not any(st.axes for st in objs):
        raise GridError(
            file,
            "base",
            {},
            "a table of case keys ([base]) or axes",
            message="the grid has no [base] and no axes: it describes no case; put the case's keys in "
            '[base] (or base = "case.toml").',
        )
    return objs


def _each_case_once(objs: list) -> tuple | None:
    """With several studies or cases that can repeat: (study, index, case id, studies) of
    each distinct case, in plan order, a case found again adding its study; else None."""
    unique = None
    if len(objs) > 1 or not all(st.duplicate_free() for st in objs):
        si_col, k_col, id_col, names_col = [], [], [], []
        first: dict[str, int] = {}
        for si, st in enumerate(objs):
            for k in range(st.n):
                cid = st.ident(k, st.case_dict(st.overrides(k)))
                j = first.get(cid)
                if j is not None:
                    if st.name and st.name not in names_col[j].split(","):
                        names_col[j] = f"{names_col[j]},{st.name}" if names_col[j] else st.name
                    continue
                first[cid] = len(id_col)
                si_col.append(si)
                k_col.append(k)
                id_col.append(cid)
                names_col.append(st.name)
        unique = (si_col, k_col, id_col, names_col)
    return unique


def _random_of_all(specs: list):
    """The Monte Carlo settings and every study's random axes, in one RandomSpec (None
    without [random])."""
    if not any(sp is not None for sp in specs):
        return None
    import dataclasses

    axes_all: dict = {}
    for sp in specs:
        if sp is None:
            continue
        for a in sp.axes:
            axes_all.setdefault(a.path, a)
    first_spec = next(sp for sp in specs if sp is not None)
    return dataclasses.replace(first_spec, axes=tuple(axes_all.values()))


def _any_study_random(data: Mapping[str, Any]) -> bool:
    st = data.get("study")
    st = [st] if isinstance(st, dict) else st
    return isinstance(st, list) and any(isinstance(s, dict) and "random" in s for s in st)


def _bridgevib_engines() -> tuple:
    from bridgevib.case import ENGINES

    return tuple(ENGINES)


def _random_identity(spec: RandomSpec) -> dict:
    """What fixes a study's draws (the settings and axes, not the library versions)."""
    d = spec.describe()
    for k in ("numpy", "scipy", "samples", "target_ci_halfwidth", "max_samples"):
        d.pop(k, None)
    return d
