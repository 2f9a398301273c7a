"""The time step of the linear-acceleration integration, shared by both engines.

Both engines integrate with the linear-acceleration method (report eqs. 2-49/2-50 and
2-79/2-80).  The report's iteration of a step converges for ``dt <= 0.389 T_min``, T_min
the shortest natural period of the coupled system (eq. 2-82: the fixed-point iteration of a
linear system converges while (omega dt)^2 / 6 < 1, i.e. dt / T < sqrt(6) / (2 pi) =
0.3898).  The engines keep that bound for their direct step solutions too, for accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import StabilityError

__all__ = ["STABILITY_RATIO", "steps_required", "TimeSteps", "decide_steps"]

#: dt <= STABILITY_RATIO x T_min (eq. 2-82).
STABILITY_RATIO = 0.389


def steps_required(duration_s: float, shortest_period_s: float) -> int:
    """The fewest steps over ``duration_s`` with dt <= STABILITY_RATIO x ``shortest_period_s``."""
    return int(math.ceil(duration_s / (STABILITY_RATIO * shortest_period_s)))


@dataclass(frozen=True)
class TimeSteps:
    """The time axis of one crossing, decided once (:func:`decide_steps`) and trusted after.

    Attributes
    ----------
    n_steps : int
        N, the steps over the crossing.
    dt_s : float
        The time step, s.
    duration_s : float
        The crossing's duration, s.
    shortest_period_s : float
        T_min, the shortest natural period of the coupled system, s.
    steps_required : int
        The fewest steps the bound dt <= 0.389 T_min allows.
    """

    n_steps: int
    dt_s: float
    duration_s: float
    shortest_period_s: float
    steps_required: int


def decide_steps(n_steps: int, auto_steps: bool, duration_s: float, shortest_period_s: float) -> TimeSteps:
    """The time steps of a crossing: ``n_steps``, or with ``auto_steps`` the fewest the bound
    allows when ``n_steps`` is fewer; otherwise a too long step is refused.

    Raises
    ------
    StabilityError
        ``n_steps`` gives dt > 0.389 T_min and ``auto_steps`` is false (the message names the
        steps needed).
    """
    need = steps_required(duration_s, shortest_period_s)
    N = int(n_steps)
    if need > N:
        if not auto_steps:
            raise StabilityError(
                "n_steps",
                N,
                f">= {need} for dt <= {STABILITY_RATIO} T_min = {STABILITY_RATIO * shortest_period_s:.4g} s "
                f"(crossing {duration_s:.4g} s, shortest period {shortest_period_s:.4g} s); "
                "or set auto_steps = true",
            )
        N = need
    return TimeSteps(N, duration_s / N, float(duration_s), float(shortest_period_s), need)
