"""Values computed once per distinct input in a process (sweeps build many equal bridges and
vehicles): a bounded mapping from what a value depends on to the value."""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any


class Memo:
    """``get(key, compute)``: the value kept for ``key``, else ``compute()`` kept for it (and
    ``peek(key)``: the value kept, or None); the
    least recently used of more than ``max_kept`` values is dropped.

    With ``max_bytes``, the least recently used values are also dropped while the values kept
    hold more than ``max_bytes`` (``size_of(value)``, bytes), but the newest is always kept:
    a memo of per-step arrays stays bounded however many steps a crossing has."""

    def __init__(self, max_kept: int = 256, max_bytes: int | None = None, size_of: Callable[[Any], int] | None = None):
        self.max_kept = max_kept
        self.max_bytes = max_bytes
        self.size_of = size_of
        self._values: OrderedDict = OrderedDict()
        self._sizes: dict = {}

    def get(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        if key in self._values:
            self._values.move_to_end(key)
            return self._values[key]
        value = self._values[key] = compute()
        if self.max_bytes is not None:
            self._sizes[key] = int(self.size_of(value)) if self.size_of is not None else 0
        while len(self._values) > self.max_kept or (
            self.max_bytes is not None and len(self._values) > 1 and self.nbytes > self.max_bytes
        ):
            old, _ = self._values.popitem(last=False)
            self._sizes.pop(old, None)
        return value

    def peek(self, key: Hashable) -> Any:
        """The value kept for ``key`` (now the most recently used), or None: nothing computed."""
        if key in self._values:
            self._values.move_to_end(key)
            return self._values[key]
        return None

    @property
    def nbytes(self) -> int:
        """The bytes the values kept hold (with ``max_bytes``; 0 otherwise)."""
        return sum(self._sizes.values())

    def clear(self) -> None:
        self._values.clear()
        self._sizes.clear()


def arrays_nbytes(*arrays) -> int:
    """The bytes of NumPy arrays (and of the arrays in tuples of them): a memo's ``size_of``."""
    total = 0
    for a in arrays:
        if isinstance(a, tuple):
            total += arrays_nbytes(*a)
        elif hasattr(a, "nbytes"):
            total += int(a.nbytes)
    return total


def fields_except(obj, *names: str) -> tuple:
    """The values of a dataclass's fields, in order, but ``names``: a key for what depends on
    the other fields only."""
    return tuple(getattr(obj, f.name) for f in dataclasses.fields(obj) if f.name not in names)
