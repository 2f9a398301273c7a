"""The time step of the linear-acceleration integration, shared by both engines.

Both engines integrate with the linear-acceleration method (report eqs. 2-49/2-50 and
2-79/2-80).  The report's iteration of a step converges for ``dt <= 0.389 T_min``, T_min
the shortest natural period of the coupled system (eq. 2-82: the fixed-point iteration of a
linear system converges while (omega dt)^2 / 6 < 1, i.e. dt / T < sqrt(6) / (2 pi) =
0.3898).  The engines keep that bound for their direct step solutions too, for accuracy.

The memory of a case grows with its steps (every history, every coefficient table is
(N + 1) x something), so the steps are also bounded by a per-case memory budget
(:data:`CASE_MEMORY_BUDGET_BYTES`, 2 GiB): each engine counts the 8-byte values its arrays
hold per step, :data:`MEMORY_MARGIN` adds what a run holds beside them, and
:func:`decide_steps` refuses, before any computing, an ``n_steps`` whose estimate exceeds the
budget, naming the largest that fits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError, StabilityError

__all__ = [
    "STABILITY_RATIO",
    "CASE_MEMORY_BUDGET_BYTES",
    "steps_required",
    "memory_estimate_bytes",
    "TimeSteps",
    "decide_steps",
]

#: dt <= STABILITY_RATIO x T_min (eq. 2-82).
STABILITY_RATIO = 0.389

#: the memory one case may take while it is computed (histories, coefficient tables, its
#: peaks), bytes: 2 GiB, so that a few workers fit on an ordinary machine.
CASE_MEMORY_BUDGET_BYTES = 2 * 1024**3

#: factor on the engines' count of the values their arrays hold per step: what a run holds
#: beside them (its temporaries, the allocator's, and the tidy histories a sweep with
#: ``--histories`` writes, the largest: 1.7 times the count at 20000 steps of the three-span
#: case, against 0.7 for a sweep's batch and for ``bridgevib run`` with its Parquet files).
#: tests/test_faults.py measures the resident memory of the three against the estimate.
MEMORY_MARGIN = 2.5


def memory_estimate_bytes(n_steps: int, values_per_step: float, fixed_bytes: int = 0) -> int:
    """The memory of a case of ``n_steps`` steps whose arrays hold ``values_per_step``
    8-byte values per instant, with the margin :data:`MEMORY_MARGIN`, bytes."""
    return int(MEMORY_MARGIN * 8.0 * values_per_step * (int(n_steps) + 1)) + int(fixed_bytes)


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
    memory_bytes : int
        The estimated memory of the case, bytes (0 when not estimated).
    """

    n_steps: int
    dt_s: float
    duration_s: float
    shortest_period_s: float
    steps_required: int
    memory_bytes: int = 0


def decide_steps(
    n_steps: int,
    auto_steps: bool,
    duration_s: float,
    shortest_period_s: float,
    values_per_step: float | None = None,
    fixed_bytes: int = 0,
) -> TimeSteps:
    """The time steps of a crossing: ``n_steps``, or with ``auto_steps`` the fewest the bound
    allows when ``n_steps`` is fewer; otherwise a too long step is refused.  With
    ``values_per_step`` (the engine's count of the 8-byte values its arrays hold per step),
    steps whose memory estimate exceeds :data:`CASE_MEMORY_BUDGET_BYTES` are refused.

    Raises
    ------
    StabilityError
        ``n_steps`` gives dt > 0.389 T_min and ``auto_steps`` is false (the message names the
        steps needed).
    InputError
        The steps would need more memory than the per-case budget (the message names
        ``n_steps`` and the largest allowed).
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
    mem = 0
    if values_per_step is not None:
        mem = memory_estimate_bytes(N, values_per_step, fixed_bytes)
        if mem > CASE_MEMORY_BUDGET_BYTES:
            largest = int((CASE_MEMORY_BUDGET_BYTES - fixed_bytes) / (MEMORY_MARGIN * 8.0 * values_per_step)) - 1
            cost = (
                f"{N} steps would take about {mem / 2**30:.3g} GiB ({values_per_step:.0f} values per step), "
                f"more than the per-case memory budget of {CASE_MEMORY_BUDGET_BYTES / 2**30:g} GiB"
            )
            if largest < need:
                allowed = (
                    f"<= {largest} to fit the memory budget, but the stability bound needs >= {need}: "
                    f"this case does not fit ({cost})"
                )
            else:
                allowed = f"<= {largest} for this case ({cost})"
            raise InputError("n_steps", N, allowed)
    return TimeSteps(N, duration_s / N, float(duration_s), float(shortest_period_s), need, mem)
