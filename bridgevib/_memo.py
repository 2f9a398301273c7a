"""Values computed once per distinct input in a process (sweeps build many equal bridges and
vehicles): a bounded mapping from what a value depends on to the value."""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any


class Memo:
    """``get(key, compute)``: the value kept for ``key``, else ``compute()`` kept for it; the
    least recently used of more than ``max_kept`` values is dropped."""

    def __init__(self, max_kept: int = 256):
        self.max_kept = max_kept
        self._values: OrderedDict = OrderedDict()

    def get(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        if key in self._values:
            self._values.move_to_end(key)
            return self._values[key]
        value = self._values[key] = compute()
        while len(self._values) > self.max_kept:
            self._values.popitem(last=False)
        return value


def fields_except(obj, *names: str) -> tuple:
    """The values of a dataclass's fields, in order, but ``names``: a key for what depends on
    the other fields only."""
    return tuple(getattr(obj, f.name) for f in dataclasses.fields(obj) if f.name not in names)
