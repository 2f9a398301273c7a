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

import tomllib
from pathlib import Path

from .errors import InputError
from .results import Result
from .schema import Key, Table, Where

__all__ = ["load_case", "build_case", "validate_case", "run_case", "ENGINES", "engine_tables", "top_keys"]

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
    """Read a case TOML file into a dict.

    Raises
    ------
    InputError
        The file is missing, is a directory, cannot be read, or is not valid TOML (the
        message gives the line and column).
    """
    path = Path(path)
    if path.is_dir():
        raise InputError("case file", str(path), "a TOML file, not a directory")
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


# The protocol of a case builder that the sweep planner reads (sweeps.planning): how to check
# a case without keeping it, and the tables whose validity depends on no other table.
build_case.validate = validate_case
build_case.independent_tables = ("surface", "output")


def run_case(d: dict, raise_on_failure: bool = True) -> Result:
    """Build and run a case dict."""
    return build_case(d).run(raise_on_failure=raise_on_failure)
