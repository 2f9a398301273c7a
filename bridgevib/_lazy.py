"""A package's names imported at their first use (PEP 562), so that importing the package, and
its command's ``--version`` and ``--help``, load none of the heavy libraries (numba, pandas)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from importlib import import_module

__all__ = ["lazy_names"]


def lazy_names(package: str, namespace: dict, names_of: Mapping[str, tuple[str, ...]]) -> tuple[Callable, Callable]:
    """The ``__getattr__`` and ``__dir__`` of ``package`` whose names ``names_of`` lists by module
    (``{".case": ("build_case", ...)}``): a name is imported from its module at its first use and
    kept in ``namespace`` (the package's globals); any other name is tried as a submodule."""
    module_of = {name: module for module, names in names_of.items() for name in names}

    def __getattr__(name: str):
        module = module_of.get(name)
        if module is not None:
            value = getattr(import_module(module, package), name)
            namespace[name] = value
            return value
        if not name.startswith("__"):
            try:
                return import_module(f".{name}", package)
            except ModuleNotFoundError as e:
                if e.name != f"{package}.{name}":
                    raise
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(module_of))

    return __getattr__, __dir__
