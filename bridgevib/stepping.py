"""The time step of the linear-acceleration integration, shared by both engines.

Both engines integrate with the linear-acceleration method (report eqs. 2-49/2-50 and
2-79/2-80).  The report's iteration of a step converges for ``dt <= 0.389 T_min``, T_min
the shortest natural period of the coupled system (eq. 2-82: the fixed-point iteration of a
linear system converges while (omega dt)^2 / 6 < 1, i.e. dt / T < sqrt(6) / (2 pi) =
0.3898).  The engines keep that bound for their direct step solutions too, for accuracy.
"""

from __future__ import annotations

import math

__all__ = ["STABILITY_RATIO", "steps_required"]

#: dt <= STABILITY_RATIO x T_min (eq. 2-82).
STABILITY_RATIO = 0.389


def steps_required(duration_s: float, shortest_period_s: float) -> int:
    """The fewest steps over ``duration_s`` with dt <= STABILITY_RATIO x ``shortest_period_s``."""
    return int(math.ceil(duration_s / (STABILITY_RATIO * shortest_period_s)))
