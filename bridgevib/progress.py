"""Progress bars of the long commands (``bridgevib reproduce``, ``sweep run``), through tqdm.

A bar is drawn on stderr only when that stream is a terminal (or when forced, for tests) and
the command is not quiet, so that logs and pipes stay clean; stdout (the tables, the CSV)
never carries it.
"""

from __future__ import annotations

import sys

__all__ = ["progress_bar", "is_terminal"]


def is_terminal(stream) -> bool:
    """Whether ``stream`` is a terminal (False when it cannot tell)."""
    try:
        return bool(getattr(stream, "isatty", lambda: False)())
    except Exception:  # noqa: BLE001
        return False


def progress_bar(
    total: int,
    desc: str = "",
    unit: str = "case",
    enabled: bool = True,
    stream=None,
    force: bool = False,
    initial: int = 0,
    bar_format: str | None = None,
    delay: float = 0.0,
):
    """A :class:`tqdm.tqdm` bar of ``total`` items (None: a count and a rate) on ``stream``
    (default stderr), disabled unless ``enabled`` and the stream is a terminal (or ``force``);
    drawn only once ``delay`` seconds have passed (work that ends sooner shows nothing)."""
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    on = bool(enabled) and (force or is_terminal(stream))
    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        unit=unit,
        file=stream,
        disable=not on,
        dynamic_ncols=True,
        mininterval=0.1,
        leave=True,
        bar_format=bar_format,
        delay=delay,
    )
