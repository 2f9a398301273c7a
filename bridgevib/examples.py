"""The example case files shipped with the package (``bridgevib/data/examples/*.toml``),
runnable by name from anywhere: ``bridgevib run three_span_rough`` (as ``sweep run roughness``
runs a shipped grid)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import InputError

__all__ = ["list_examples", "resolve_case_file"]


def _examples_dir() -> Path:
    return Path(str(resources.files("bridgevib") / "data" / "examples"))


def list_examples() -> list[Path]:
    """The shipped example case files."""
    return sorted(_examples_dir().glob("*.toml"))


def resolve_case_file(arg: str | Path) -> Path:
    """An existing file as given, else a shipped example by name: ``three_span_rough``,
    ``three_span_rough.toml`` and ``examples/three_span_rough.toml`` all name
    ``bridgevib/data/examples/three_span_rough.toml`` when no such file exists where you are."""
    p = Path(arg).expanduser()
    if p.is_file():
        return p
    parts = Path(str(arg).replace("\\", "/")).parts
    if parts and parts[0] == "examples":
        parts = parts[1:]
    if parts:
        cand = _examples_dir().joinpath(*parts)
        for c in (cand, cand.with_name(cand.name + ".toml")):
            if c.is_file():
                return c
    shipped = ", ".join(e.stem for e in list_examples()) or "none"
    raise InputError("case file", str(arg), f"an existing case file or the name of a shipped example ({shipped})")
