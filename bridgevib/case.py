"""Case files: TOML (or a dict of the same content) -> a validated case -> Result.

``build_case(d)`` checks every key and value before any computing and raises
:class:`bridgevib.errors.InputError` naming the key and the table; ``run_case(d)`` builds
and runs.  The ``engine`` key chooses the physics: ``"continuous"`` (report section 2.3,
module :mod:`bridgevib.continuous.case`) or ``"plate"`` (section 2.2,
:mod:`bridgevib.plate.case`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import InputError
from .results import Result

__all__ = ["load_case", "build_case", "run_case", "ENGINES", "TOP_KEYS"]

ENGINES = ("continuous", "plate")
TOP_KEYS = {
    "engine",
    "model",
    "name",
    "description",
    "bridge",
    "vehicle",
    "surface",
    "initial",
    "solver",
    "output",
    "dimensionless",
}


def load_case(path: str | Path) -> dict:
    """Read a case TOML file into a dict."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise InputError("case file", str(path), "an existing file") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError("case file", str(path), f"valid TOML ({e})") from None


def build_case(d: dict, where: str = "case"):
    """Validate a case dict and return a case object (``.run()``, ``.parameters()``)."""
    if not isinstance(d, dict):
        raise InputError("case", type(d).__name__, "a table (dict)", where)
    for k in d:
        if k not in TOP_KEYS:
            raise InputError(k, d[k], "a known top-level key (" + ", ".join(sorted(TOP_KEYS)) + ")", where)
    engine = d.get("engine", "continuous")
    if engine not in ENGINES:
        raise InputError("engine", engine, "one of " + ", ".join(repr(e) for e in ENGINES), where)
    try:
        if engine == "continuous":
            from .continuous import case as mod

            if "dimensionless" in d:
                raise InputError("dimensionless", d["dimensionless"], "used only with engine = 'plate'")
        else:
            from .plate import case as mod
        return mod.build(d)
    except InputError as e:
        if e.where is None or not e.where.startswith(where):
            prefix = f"{where}: " if where else ""
            e.args = (prefix + str(e),)
        raise


def run_case(d: dict, raise_on_failure: bool = True) -> Result:
    """Build and run a case dict."""
    return build_case(d).run(raise_on_failure=raise_on_failure)
