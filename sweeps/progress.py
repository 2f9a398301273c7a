"""The sweep's progress bar (rate, ETA and failures), on stderr, through tqdm
(:func:`bridgevib.progress.progress_bar`).

Shown only when the stream is a terminal and the run is not ``--quiet``.
"""

from __future__ import annotations

from bridgevib.progress import progress_bar

__all__ = ["Progress"]

_FORMAT = "{desc}  {percentage:3.0f}% |{bar}| {n_fmt}/{total_fmt} cases  {rate_fmt}  ETA {remaining}{postfix}"


class Progress:
    """``label  42% |#####     | 50/120 cases  3.10 case/s  ETA 00:22, failed 1``.

    Parameters
    ----------
    total : int
        Cases in the sweep.
    done : int
        Cases already done before this run (resumed); not counted in the rate.
    enabled : bool
        False for --quiet; the bar also stays silent when ``stream`` is not a TTY.
    """

    def __init__(self, total: int, done: int = 0, label: str = "", enabled: bool = True, stream=None, force=False):
        self.total, self.done, self.failed = total, done, 0
        self._bar = progress_bar(
            total,
            desc=label,
            unit="case",
            enabled=enabled and total > 0,
            stream=stream,
            force=force,
            initial=done,
            bar_format=_FORMAT,
        )
        self.enabled = not self._bar.disable

    def update(self, n: int = 1, failed: int = 0) -> None:
        self.done += n
        self.failed += failed
        if failed:
            self._bar.set_postfix_str(f"failed {self.failed}", refresh=False)
        self._bar.update(n)

    def close(self) -> None:
        self._bar.close()
