"""One declarative description of a case file's tables, shared by both engines.

Each engine describes its case tables once, as :class:`Table` objects of :class:`Key`
entries: the key as the user types it, its physical dimension (then the key carries its
unit as a suffix, ``spans_ft`` or ``spans_m``), its type, the values it allows, its default,
the model field it sets and the report's symbol.  From that one description come

* the parser (:meth:`Table.parse`): unknown keys (with the nearest known key suggested),
  wrong types, values out of range, a quantity given in two units;
* the unit conversion to SI (:func:`bridgevib.units.UNITS`);
* the location of every error, as the user wrote it: the file, the table, the key as
  typed, the list index and the value as typed (:class:`CaseError`), also for the errors
  the models raise in SI terms (:meth:`Values.translate`);
* the documentation tables (:func:`markdown`, docs/case_files.md).

A parsed table is a :class:`Values`: for every key given, the key as typed, its unit, the
value as typed and the value in SI.  The engines' case builders read the SI values and the
exact typed values (``case.parameters()`` reports the inputs exactly as given, with no round
trip through SI).
"""

from __future__ import annotations

import copy
import difflib
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, NoReturn

from ._memo import Memo
from .errors import InputError, Interval, StabilityError
from .units import UNITS

#: tables parsed in this process, by table, place and content as typed (a sweep's cases repeat
#: most of their tables): a :class:`Values` is read-only
_PARSED = Memo(max_kept=1024)

__all__ = [
    "positive",
    "nonnegative",
    "finite",
    "within",
    "at_least",
    "Key",
    "Table",
    "Where",
    "Given",
    "Values",
    "CaseError",
    "markdown",
    "translated",
    "typed_parameters",
]

_MISSING = object()


# ----------------------------------------------------------------------- checks of one value
# A key's check is a bridgevib.errors.Interval, in the unit typed (the checks used are unit-independent).


def positive() -> Interval:
    return Interval(0.0, lo_open=True)


def nonnegative() -> Interval:
    return Interval(0.0)


def finite() -> Interval:
    return Interval()


def within(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> Interval:
    return Interval(lo, hi, lo_open, hi_open)


def at_least(lo: float) -> Interval:
    return Interval(lo)


# ----------------------------------------------------------------------- keys and tables
@dataclass(frozen=True)
class Key:
    """One key of a case table.

    Parameters
    ----------
    name : str
        The key, or its stem when it has a dimension (``spans`` for ``spans_ft``, ``spans_m``).
    doc : str
        What it is, in the report's terms.
    dimension : str, optional
        A dimension of :data:`bridgevib.units.UNITS`; the key is then typed ``<name>_<unit>``.
    type : {"number", "integer", "bool", "text"}
    many : bool or None
        False: one value; True: a list; None: one value or a list.
    check : bridgevib.errors.Interval, optional
        The range of every number (in the unit typed; the checks used are unit-independent).
    choices : tuple, optional
        The allowed values (text keys).
    inf : bool
        ``"inf"`` is accepted for infinity.
    default : str
        The default, as documentation ("" when there is none or it depends on a preset).
    field : str
        The model field it sets (e.g. ``ContinuousBeam.span_lengths_m``); the model's errors
        that name this field are reported under the key as typed.
    symbol : str
        The report's symbol.
    """

    name: str
    doc: str
    dimension: str | None = None
    type: str = "number"
    many: bool | None = False
    check: Interval | None = None
    choices: tuple | None = None
    inf: bool = False
    default: str = ""
    field: str = ""
    symbol: str = ""

    def spellings(self) -> list[str]:
        """Every accepted spelling of the key."""
        if self.dimension is None:
            return [self.name]
        return [f"{self.name}_{u}" for u in UNITS[self.dimension]]

    def match(self, typed: str) -> str | None:
        """The unit suffix if ``typed`` spells this key (None if it does not; "" without unit)."""
        if self.dimension is None:
            return "" if typed == self.name else None
        prefix = self.name + "_"
        if typed.startswith(prefix) and typed[len(prefix) :] in UNITS[self.dimension]:
            return typed[len(prefix) :]
        return None

    @property
    def allowed(self) -> str:
        """What the key allows, in words (errors and documentation)."""
        what = self.one_allowed
        if self.many is True:
            return "a list, each " + what
        if self.type in ("bool", "text") or self.choices is not None:
            return what
        if self.many is None:
            return what + " (or a list of them)"
        return what

    @property
    def one_allowed(self) -> str:
        """What one value (one item of a list) allows."""
        if self.type == "bool":
            return "true or false"
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.type == "text":
            return "a string"
        what = "an integer" if self.type == "integer" else "a number"
        if self.check is not None and self.check.bounded:
            what += " " + self.check.allowed
        if self.inf:
            what += ' or "inf"'
        return what


@dataclass(frozen=True)
class Table:
    """A case table: its keys, and for a table whose keys depend on one of them (``by``, the
    surface's ``type``) the extra keys of each of its values (``variants``)."""

    name: str
    keys: tuple[Key, ...]
    doc: str = ""
    by: str | None = None
    variants: Mapping[str, tuple[Key, ...]] = field(default_factory=dict)

    def all_keys(self, variant: str | None = None) -> tuple[Key, ...]:
        if variant is None:
            return self.keys
        return self.keys + tuple(self.variants.get(variant, ()))

    def key(self, name: str) -> Key:
        for k in self.keys + tuple(k for ks in self.variants.values() for k in ks):
            if k.name == name:
                return k
        raise KeyError(name)

    def _spelled(self, variant: str | None) -> dict[str, tuple[Key, str]]:
        """Every spelling of the keys of ``variant`` -> (its key, the unit suffix, "" without
        one): the first key in order that spells it, as :meth:`Key.match` finds it (made once
        per variant; the table is frozen)."""
        kept = self.__dict__.setdefault("_spelled_kept", {})
        out = kept.get(variant)
        if out is None:
            out = {}
            for k in self.all_keys(variant):
                for s in k.spellings():
                    out.setdefault(s, (k, s[len(k.name) + 1 :] if k.dimension else ""))
            kept[variant] = out
        return out

    def parse_once(self, raw: Any, where: Where) -> Values:
        """:meth:`parse`, once per distinct table content (in its key order, with JSON's types:
        ``60`` and ``60.0`` differ) and place in a process; a table that JSON cannot hold as
        it is (a NumPy array, say) is parsed every time, and a bad table raises every time."""
        try:
            text = json.dumps(raw, allow_nan=True)
        except (TypeError, ValueError):
            return self.parse(raw, where)
        # the kept Values holds its own copy of the lists it was given
        return _PARSED.get((self.name, where.file, where.table, text), lambda: self.parse(copy.deepcopy(raw), where))

    def parse(self, raw: Any, where: Where) -> Values:
        """Check every key and value of ``raw`` (a table of a case file) and convert them to SI."""
        if raw is None:
            raw = {}
        if not isinstance(raw, Mapping):
            where.fail(None, raw, "a table")
        variant = None
        if self.by is not None:
            variant = raw.get(self.by, self.key(self.by).default or None)
            k = self.key(self.by)
            if variant not in self.variants:
                where.fail(self.by, variant, k.allowed)
        keys = self.all_keys(variant)
        spelled = self._spelled(variant)
        out: dict[str, Given] = {}
        for typed, value in raw.items():
            hit = spelled.get(str(typed))
            if hit is None:
                spellings = [s for k in keys for s in k.spellings()]
                other = [s for vk in self.variants.values() for k in vk for s in k.spellings() if s not in spellings]
                shown = [f"{k.name}_<unit>" if k.dimension else k.name for k in keys]
                where.fail_unknown(str(typed), value, spellings, other, variant, shown)
            k, unit = hit
            if k.name in out:
                where.fail(typed, value, f"given once, in one unit (also given as {out[k.name].key})")
            out[k.name] = _given(k, str(typed), unit, value, where)
        return Values(self, where, out, variant)


@dataclass(frozen=True)
class Given:
    """A key as given: its spelling and unit suffix, the value as typed and in SI, and the
    value as checked (a number key's value as a float, whether typed ``60`` or ``60.0``, so that
    a parameter column's type does not depend on how a literal was written)."""

    key: str
    unit: str
    typed: Any
    si: Any
    checked: Any = None


def _given(k: Key, typed: str, unit: str, value: Any, where: Where) -> Given:
    factor = UNITS[k.dimension][unit] if k.dimension else None

    def one(v, index=None):
        if k.type == "bool":
            if not isinstance(v, bool):
                where.fail(typed, v, k.one_allowed, index)
            return v
        if k.type == "text":
            if not isinstance(v, str) or (k.choices is not None and v not in k.choices):
                where.fail(typed, v, k.one_allowed, index)
            return v
        if k.inf and isinstance(v, str) and v.strip().lower() in ("inf", "infinity"):
            return float("inf")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            where.fail(typed, v, k.one_allowed, index)
        if k.type == "integer":
            if not (isinstance(v, int) or (math.isfinite(v) and float(v).is_integer())):
                where.fail(typed, v, k.one_allowed, index)
            v = int(v)
        x = float(v)
        if math.isinf(x) and k.inf and x > 0:
            return x
        if not math.isfinite(x) or (k.check is not None and not k.check.contains(x)):
            rng = k.check.allowed if k.check is not None and math.isfinite(x) else "a finite number"
            where.fail(typed, v, rng + (' or "inf"' if k.inf else ""), index)
        return x if k.type == "number" else v

    if isinstance(value, list):
        if k.many is False:
            where.fail(typed, value, k.allowed)
        if not value:
            where.fail(typed, value, "a non-empty list")
        checked = [one(v, i) for i, v in enumerate(value)]
    else:
        if k.many is True:
            where.fail(typed, value, k.allowed)
        checked = one(value)
    if factor is None:
        si = checked
    elif isinstance(checked, list):
        si = [float(v) * factor for v in checked]
    else:
        si = float(checked) * factor
    return Given(typed, unit, value, si, checked)


# ----------------------------------------------------------------------- errors and locations
class CaseError(InputError):
    """A case input is invalid, reported as the user wrote it: file, table, key as typed, list
    index and value as typed (``examples/x.toml: [bridge] spans_ft[1] must be > 0; got -80.``).

    Attributes ``file``, ``table``, ``key``, ``index``, ``suggestion``; ``parameter`` is the
    key as typed, ``value`` the value as typed and ``allowed`` what is allowed, as for every
    :class:`~bridgevib.errors.InputError`.
    """

    def __init__(
        self,
        file: str | None,
        table: str | None,
        key: str | None,
        value: Any,
        allowed: str,
        index: int | None = None,
        suggestion: str | None = None,
        message: str | None = None,
    ):
        self.file, self.table, self.key, self.index, self.suggestion = file, table, key, index, suggestion
        self.parameter, self.value, self.allowed = key or table or "case", value, allowed
        self.where = ((f"{file}: " if file else "") + (f"[{table}]" if table else "")).strip() or None
        if message is None:
            what = key or (f"[{table}]" if table else "the case")
            if index is not None:
                what += f"[{index}]"
            got = "nothing" if value is _MISSING else _toml(value)
            message = f"{what} must be {allowed}; got {got}."
            if suggestion:
                message += f" Did you mean {suggestion!r}?"
        prefix = (f"{file}: " if file else "") + (f"[{table}] " if table and key else "")
        Exception.__init__(self, prefix + message)


def _toml(v: Any) -> str:
    """A value as a case file spells it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


class CaseStabilityError(CaseError, StabilityError):
    """A case's time step is too long for the stability bound (a :class:`StabilityError`)."""


@dataclass(frozen=True)
class Where:
    """Where a table is: the file (or a description of the case) and the table's name
    (None for the top level of the case)."""

    file: str | None = None
    table: str | None = None

    def at(self, table: str | None) -> Where:
        return Where(self.file, table)

    def fail(self, key: str | None, value: Any, allowed: str, index: int | None = None) -> NoReturn:
        raise CaseError(self.file, self.table, key, value, allowed, index)

    def table_of(self, d: Mapping, name: str) -> Any:
        """The table ``name`` of the case ``d`` (empty when absent); refused if it is not a table."""
        t = d.get(name, {})
        if not isinstance(t, dict):
            self.at(name).fail(None, t, "a table")
        return t

    def missing(self, key: str, allowed: str) -> NoReturn:
        raise CaseError(self.file, self.table, key, _MISSING, allowed)

    def fail_unknown(
        self,
        typed: str,
        value: Any,
        known: list[str],
        other: Iterable[str] = (),
        variant: str | None = None,
        shown: list[str] | None = None,
    ) -> NoReturn:
        near = difflib.get_close_matches(typed, known, n=1, cutoff=0.6)
        if not near:  # a key cut short ("waves" for "waves_per_span")
            near = [k for k in known if k.startswith(typed) and len(typed) >= 3][:1]
        of = f"[{self.table}]" if self.table else "a case file"
        if variant is not None:
            of = f"a {variant!r} [{self.table}]"
        shown = shown or known
        allowed = f"a key of {of} (" + ", ".join(shown) + ")"
        msg = f"{typed} is not a key of {of}"
        if typed in set(other):
            msg += f": it belongs to another type of [{self.table}]"
        msg += f"; did you mean {near[0]!r}?" if near else "."
        msg += " Known keys: " + ", ".join(shown) + "."
        if any(k.endswith("_<unit>") for k in shown):
            msg += " (<unit>: a unit suffix such as m or ft; docs/case_files.md lists them.)"
        raise CaseError(self.file, self.table, typed, value, allowed, suggestion=near[0] if near else None, message=msg)


class Values(Mapping):
    """A parsed table: ``name -> Given`` for every key given (names are the key stems)."""

    def __init__(self, table: Table, where: Where, given: dict[str, Given], variant: str | None = None):
        self.table, self.where, self._given, self.variant = table, where, given, variant

    def __getitem__(self, name: str) -> Given:
        return self._given[name]

    def __iter__(self):
        return iter(self._given)

    def __len__(self) -> int:
        return len(self._given)

    def si(self, name: str, default: Any = None) -> Any:
        """The SI value of a key, or ``default`` when it is not given."""
        g = self._given.get(name)
        return default if g is None else g.si

    def typed(self, name: str, default: Any = None) -> Any:
        g = self._given.get(name)
        return default if g is None else g.typed

    def spelled(self, name: str) -> str:
        """The key as typed, or its first spelling when it was not given."""
        g = self._given.get(name)
        return g.key if g is not None else self.table.key(name).spellings()[0]

    def fail(self, name: str, allowed: str, index: int | None = None, value: Any = _MISSING) -> NoReturn:
        """Raise a :class:`CaseError` for key ``name``, with its value as typed."""
        g = self._given.get(name)
        if value is _MISSING and g is not None:
            value = g.typed if index is None or not isinstance(g.typed, list) else g.typed[index]
        raise CaseError(self.where.file, self.where.table, self.spelled(name), value, allowed, index)

    def require(self, name: str, allowed: str | None = None) -> Any:
        """The SI value of a key that must be given."""
        if name not in self._given:
            k = self.table.key(name)
            if k.dimension is not None:
                spell = f"{k.name}_<unit>"
                how = "given, as " + ", ".join(k.spellings()[:-1]) + " or " + k.spellings()[-1]
            else:
                spell, how = k.name, "given"
            raise CaseError(
                self.where.file, self.where.table, spell, _MISSING, how + (f": {allowed}" if allowed else "")
            )
        return self._given[name].si

    def translate(self, e: InputError, fields: Mapping[str, str] | None = None) -> CaseError:
        """A model's error in SI terms as the user wrote it: ``e.parameter`` (a model field,
        possibly with ``[i]``) mapped to the key typed in this table, its value as typed.

        ``fields`` maps more model names to key names (besides every key's ``field``)."""
        if isinstance(e, CaseError):
            return e
        cls = CaseStabilityError if isinstance(e, StabilityError) else CaseError
        name, _, idx = str(e.parameter).partition("[")
        index = int(idx.rstrip("]")) if idx.rstrip("]").isdigit() else None
        names = {k.field.rpartition(".")[2]: k.name for k in self.table.all_keys(self.variant) if k.field}
        names.update(fields or {})
        stem = names.get(name, name)
        try:
            self.table.key(stem)
        except KeyError:
            return cls(self.where.file, self.where.table, str(e.parameter), e.value, e.allowed)
        g = self._given.get(stem)
        if g is None:  # not typed: it came from a preset or a default
            key = self.spelled(stem) + " (from the preset or default)"
            return cls(self.where.file, self.where.table, key, e.value, e.allowed, index)
        value = g.typed
        if isinstance(value, list) and index is not None and index < len(value):
            value = value[index]
        elif index is not None and not isinstance(value, list):
            index = None  # one value for every axle
        return cls(self.where.file, self.where.table, g.key, value, e.allowed, index)


def translated(values: Values, fn, *args, fields: Mapping[str, str] | None = None, **kw):
    """Call ``fn`` (a model constructor or builder); an :class:`InputError` it raises is
    reported under the keys of ``values`` as typed."""
    try:
        return fn(*args, **kw)
    except CaseError:
        raise
    except InputError as e:
        raise values.translate(e, fields) from None


def typed_parameters(given: tuple) -> dict:
    """``<table>_<key as typed>`` for every key given (``given``: pairs of a table's name and
    its ``{name: Given}``): the value exactly as typed, a list as comma-separated values."""
    out = {}
    for table, values in given:
        for g in values.values():
            v = g.checked if g.checked is not None else g.typed
            if isinstance(v, list):
                v = ",".join(
                    f"{x:.6g}" if isinstance(x, (int, float)) and not isinstance(x, bool) else str(x) for x in v
                )
            out[f"{table}_{g.key}"] = v
    return out


# ----------------------------------------------------------------------- documentation
def markdown(tables: Iterable[Table], title: str = "", level: int = 2) -> str:
    """The documentation of a case file's tables (docs/case_files.md), a Markdown table of
    keys per case table: the key as typed (with its unit suffixes), what it is, the values it
    allows, its default, the report's symbol and the model field it sets.  ``title`` heads
    the tables at heading ``level``; each table is a heading one level below."""
    head = "#" * level
    lines = [f"{head} {title}", ""] if title else []
    for t in tables:
        lines += [f"{head}# `[{t.name}]`" if t.name else f"{head}# Top level", ""]
        if t.doc:
            lines += [t.doc, ""]
        groups = [(None, t.keys)] + [(v, ks) for v, ks in t.variants.items()]
        for variant, keys in groups:
            if variant is not None:
                lines += [f"With `{t.by} = {variant!r}`:", ""]
            if not keys:
                lines += ["(no other keys)", ""]
                continue
            lines += ["| key | meaning | allowed | default | symbol | sets |", "|---|---|---|---|---|---|"]
            for k in keys:
                spell = f"`{k.name}_<unit>`, unit " + ", ".join(UNITS[k.dimension]) if k.dimension else f"`{k.name}`"
                cells = (spell, k.doc, k.allowed, k.default, k.symbol, f"`{k.field}`" if k.field else "")
                lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
            lines.append("")
    return "\n".join(lines)
