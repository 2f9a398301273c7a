"""Case files: TOML (or a dict of the same content) -> a validated case -> Result.

One entry point for both engines.  ``build_case(d)`` checks every key and value before any
computing and raises :class:`bridgevib.schema.CaseError` naming the file, the table, the
key and the value as typed; ``run_case(d)`` builds and runs.  The ``engine`` key chooses
the physics: ``"continuous"`` (report section 2.3, :mod:`bridgevib.continuous.case`) or
``"plate"`` (section 2.2, :mod:`bridgevib.plate.case`).  Each engine describes its tables
declaratively (``TABLES``); a case object has ``.engine``, ``.steps`` (the time steps decided
when it was built), ``.run(raise_on_failure=True) -> Result`` and ``.parameters() -> dict``.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from .errors import InputError
from .examples import resolve_case_file
from .results import OutputRequest, Result
from .schema import Key, Table, Where, markdown

__all__ = [
    "load_case",
    "build_case",
    "validate_case",
    "rebuild_case",
    "reporting_only",
    "run_case",
    "ENGINES",
    "engine_tables",
    "top_keys",
    "case_files_markdown",
]

#: engine -> the module of its case tables (``TABLES``, ``build``)
ENGINES = {"continuous": "bridgevib.continuous.case", "plate": "bridgevib.plate.case"}

TOP = Table(
    "",
    (
        Key("engine", "the physics", type="text", choices=tuple(ENGINES), default="continuous"),
        Key("name", "a label", type="text"),
        Key("description", "free text", type="text"),
    ),
)


def _module(engine: str):
    """The engine's case module (imported when first needed)."""
    if engine == "continuous":
        from .continuous import case as module
    else:
        from .plate import case as module
    return module


def engine_tables(engine: str) -> tuple[Table, ...]:
    """The case tables of an engine (its declarative schema)."""
    return _module(engine).TABLES


def top_keys(engine: str) -> list[str]:
    """The keys a case file of this engine may hold at its top level."""
    return [k.name for k in TOP.keys] + [t.name for t in engine_tables(engine)]


def load_case(path: str | Path) -> dict:
    """Read a case TOML file into a dict: a file's path, or the name of a shipped example
    (``load_case("three_span_rough")``, as ``bridgevib run`` finds it:
    :func:`bridgevib.examples.resolve_case_file`) when no such file exists where you are.

    Raises
    ------
    InputError
        The file is missing (and no example has that name: the message lists them), is a
        directory, cannot be read, or is not valid TOML (the message gives the line and column).
    """
    path = Path(path)
    if path.is_dir():
        raise InputError("case file", str(path), "a TOML file, not a directory")
    if not path.exists():
        path = resolve_case_file(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError("case file", str(path), "an existing file") from None
    except OSError as e:
        raise InputError("case file", str(path), f"a readable file ({e.strerror or e})") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise InputError("case file", str(path), f"UTF-8 text ({e})") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError("case file", str(path), f"valid TOML: {e}", where=str(path)) from None


def build_case(d: dict, source: str | None = None):
    """Validate a case dict and build the case (no computing).

    Parameters
    ----------
    d : dict
        The content of a case file.
    source : str, optional
        Where the case comes from, for the errors: the case file's path, or a description
        of a sweep's case.
    """
    where = Where(source)
    if not isinstance(d, dict):
        where.fail(None, type(d).__name__, "a table (dict)")
    engine = d.get("engine", "continuous")
    if engine not in ENGINES:
        where.fail("engine", engine, TOP.key("engine").allowed)
    known = top_keys(engine)
    for k in d:
        if k not in known:
            other = [t.name for e in ENGINES if e != engine for t in engine_tables(e)]
            if k in other:
                where.fail(k, d[k], f"absent with engine = {engine!r} (a table of another engine)")
            where.fail_unknown(k, d[k], known)
    TOP.parse({k: d[k] for k in ("engine", "name", "description") if k in d}, where)
    return _module(engine).build(d, where)


def validate_case(d: dict, source: str | None = None) -> None:
    """Check a case dict as :func:`build_case` does, keeping nothing (the parts of a case are
    built once per distinct table in a process, so that checking many cases that share
    their tables is cheap)."""
    build_case(d, source)


def rebuild_case(previous, previous_d: dict, d: dict, source: str | None = None):
    """The case :func:`build_case` makes of ``d``, made from ``previous`` (the case built of
    ``previous_d``) when the two dicts differ in their road alone (the [surface] table): only
    that table is checked and built (``previous.with_surface``), with the errors
    :func:`build_case` gives.  None when they differ in anything else (keys and values compared
    with their types and order, ``60`` is not ``60.0``), or ``previous`` cannot change its road:
    then build ``d`` with :func:`build_case`.  A sweep over roads builds its cases this way."""
    if not (isinstance(d, dict) and isinstance(previous_d, dict)) or "surface" not in d:
        return None
    if list(d) != list(previous_d) or any(k != "surface" and not _same(v, previous_d[k]) for k, v in d.items()):
        return None
    with_surface = getattr(previous, "with_surface", None)
    return None if with_surface is None else with_surface(d["surface"], Where(source))


def _same(a, b) -> bool:
    """The same content, typed alike: equal values of the same types, tables with the same keys
    in the same order (what a case dict's parse and its "as typed" columns see)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(v, b[k]) for k, v in a.items())
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    try:  # a value whose == is not one bool (an array) is not taken for the same
        return (a == b) is True
    except Exception:  # noqa: BLE001
        return False


def reporting_only(case, quantities: tuple):
    """``case`` reporting only ``quantities`` (names of its Result's histories) when its
    [output] asks for every quantity: the engine then skips what only the others need (the
    continuous engine's statics of every instant for a compact row's accelerations and
    deflections).  The case itself when its [output] names its quantities (the user's choice
    stands) or it has no such request; its numbers are the same either way."""
    out = getattr(case, "output", None)
    if not isinstance(out, OutputRequest) or out.quantities:
        return case
    return dataclasses.replace(case, output=dataclasses.replace(out, quantities=tuple(quantities)))


# The protocol of a case builder that the sweep planner reads (sweeps.planning): how to check
# a case without keeping it, and the tables whose validity depends on no other table; and the
# ones a sweep's worker reads (sweeps.rows): how to build a case from the one before it, and
# how to make a case report only the quantities its rows keep.
build_case.validate = validate_case
build_case.independent_tables = ("surface", "output")
build_case.rebuild = rebuild_case
build_case.reporting_only = reporting_only


def run_case(d: dict, raise_on_failure: bool = True) -> Result:
    """Build and run a case dict."""
    return build_case(d).run(raise_on_failure=raise_on_failure)


#: The command that writes docs/case_files.md (tests/test_case_files_doc.py checks it is current).
CASE_FILES_COMMAND = (
    "python -c \"import bridgevib.case as c; print(c.case_files_markdown(), end='')\" > docs/case_files.md"
)


def case_files_markdown() -> str:
    """docs/case_files.md: every key of a case file, for both engines, from their schemas
    (:data:`TOP` and each engine's ``TABLES``, through :func:`bridgevib.schema.markdown`)."""
    intro = f"""# Case files: every key

<!-- Generated from the schema (bridgevib/case.py, bridgevib/continuous/case.py,
bridgevib/plate/case.py); do not edit by hand. Regenerate with
{CASE_FILES_COMMAND}
tests/test_case_files_doc.py fails when this file is out of date. -->

A case file is a TOML file of tables.  Its top-level `engine` key chooses the physics:
`"continuous"` (the continuous beam of report section 2.3, tractor-trailer vehicles) or
`"plate"` (the simple-span slab on girders of section 2.2, one axle).  Each engine's tables
are listed below, in their order in a case file.

- **Units.** A key with a physical dimension carries its unit as a suffix, and any of the
  listed units may be used: `spans_ft = [64, 80, 64]` and `spans_m = [19.5072, 24.384, 19.5072]`
  are the same bridge.  A quantity is given in one unit only.  Ranges (the *allowed* column)
  hold in any unit.
- **Presets.** `preset` picks a bridge or vehicle of the report; any other key of the table
  overrides the preset's value.
- **Defaults.** An empty *default* means the key has no value of its own: a preset or
  another key of the table gives it, or it is optional; a missing key that the case needs is
  named in the error.
- **Lists.** "(or a list of them)": one value for all (spans, axles, wheels), or one each.
- **symbol** is the report's symbol; **sets** is the model field (`Class.field`) or the
  builder's argument that the key sets; a model's error about it is reported under the key
  as typed.
- **Errors** name the file, the table, the key and the value as typed, and what is allowed,
  for example `case.toml: [bridge] spans_ft[1] must be > 0; got -80.`; a misspelled key gets
  the nearest known key.

"""
    parts = [intro.rstrip("\n"), "", markdown([TOP], "Both engines")]
    for engine in ENGINES:
        parts.append(markdown(engine_tables(engine), f"`engine = {engine!r}`"))
    return "\n".join(parts).rstrip("\n") + "\n"
