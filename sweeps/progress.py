"""A small progress bar with rate and ETA, on stderr (no dependency).

Shown only when the stream is a terminal and the run is not ``--quiet``;
redrawn at most ten times a second.
"""

from __future__ import annotations

import sys
import time

__all__ = ["Progress", "format_eta"]


def format_eta(seconds: float) -> str:
    if seconds != seconds or seconds == float("inf"):
        return "--:--"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """``label  42% |#########-----------| 50/120 cases  3.1 case/s  ETA 00:22  failed 1``.

    Parameters
    ----------
    total : int
        Cases in the sweep.
    done : int
        Cases already done before this run (resumed); not counted in the rate.
    enabled : bool
        False for --quiet; the bar also stays silent when ``stream`` is not a TTY.
    """

    def __init__(
        self,
        total: int,
        done: int = 0,
        label: str = "",
        enabled: bool = True,
        stream=None,
        width: int = 28,
        force: bool = False,
    ):
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)
        try:
            tty = bool(isatty())
        except Exception:  # noqa: BLE001
            tty = False
        self.enabled = bool(enabled) and (tty or force)
        self.total, self.start_done, self.done = total, done, done
        self.failed = 0
        self.label, self.width = label, width
        self.t0 = time.perf_counter()
        self._last = 0.0
        self._drawn = False
        if self.enabled and total:
            self._draw(force=True)

    @property
    def rate(self) -> float:
        dt = time.perf_counter() - self.t0
        n = self.done - self.start_done
        return n / dt if dt > 0 and n > 0 else 0.0

    def text(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        fill = int(round(frac * self.width))
        bar = "#" * fill + "-" * (self.width - fill)
        r = self.rate
        eta = (self.total - self.done) / r if r > 0 else float("nan")
        fail = f"  failed {self.failed}" if self.failed else ""
        return (
            f"{self.label}  {frac * 100:3.0f}% |{bar}| {self.done}/{self.total} cases  "
            f"{r:.2f} case/s  ETA {format_eta(eta)}{fail}"
        )

    def _draw(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._last < 0.1:
            return
        self._last = now
        self.stream.write("\r" + self.text() + "\x1b[K")
        self.stream.flush()
        self._drawn = True

    def update(self, n: int = 1, failed: int = 0) -> None:
        self.done += n
        self.failed += failed
        if self.enabled:
            self._draw(force=self.done >= self.total)

    def close(self) -> None:
        if self.enabled and self._drawn:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False
