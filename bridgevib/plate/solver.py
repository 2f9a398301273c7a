"""Solution parameters of the simple-span engine (the report's N, m0, n0, n1, n2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..errors import InputError, Interval, check_at, check_positive

__all__ = ["PlateSolver", "MAX_FUNCTIONS", "MAX_TERMS"]

#: Upper limits of the numbers of Y_n functions and of Levy terms (beyond them the
#: quadrature of the Y_n integrals and the conditioning are not checked).
MAX_FUNCTIONS = 40
MAX_TERMS = 200


# --------------------------------------------------------------------------- solver
@dataclass(frozen=True)
class PlateSolver:
    """Solution parameters of the plate engine (the report's N, m0, n0, n1, n2).

    Parameters
    ----------
    n_steps : int
        N, integration steps over the crossing 0 <= tau <= 1 (report: 400).
    m0 : int
        Levy terms of the static solutions (report: 15).
    n0 : int
        Y_n functions of the static solutions for the wheel loads (report: 8).
    n1 : int
        Y_n functions in the equations of motion (report: 6; 4 in Table 3.1).
    n2 : int, optional
        Y_n functions of the static solution for the bridge inertia loads
        (D^0_{i,s}); default n1, as the report's runs (n1 = n2 = 4 in Table 3.1, 6 later).
        (The text does not define n2; this is the reading adopted.)
    tolerance : float
        Relative tolerance of the iteration of a step (steps 1-5).
    max_iterations : int
        Iterations allowed per step; more raise ConvergenceError.
    auto_steps : bool
        Raise a too small n_steps to the fewest steps the stability bound dt <= 0.389 T_min
        allows (:func:`bridgevib.stepping.decide_steps`) instead of rejecting it.
    step_solution : {"direct", "iteration"}
        How each step's equations are solved: ``"iteration"`` is the report's steps 1-5
        (iterated to ``tolerance``); ``"direct"`` (default) solves the same linear step
        equations at once (one LU per step, docs/plate_derivation.md), the same histories
        to the tolerance.
    duration_s : float, optional
        How long to simulate, s, in place of the crossing (the axle's entry until it leaves the
        span), ``n_steps`` over it: needed for a braking axle that stops on the span (it then
        stands and the bridge rings down).  The stability bound and ``auto_steps`` apply to it.
    """

    n_steps: int = 400
    m0: int = 15
    n0: int = 8
    n1: int = 6
    n2: int | None = None
    tolerance: float = 1e-10
    max_iterations: int = 100
    auto_steps: bool = False
    step_solution: str = "direct"
    duration_s: float | None = None

    #: the bounds of the counts and the tolerance, once (the case table's keys read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {
        "n_steps": Interval(1, 10_000_000, integer=True),
        "m0": Interval(1, MAX_TERMS, integer=True),
        "n0": Interval(1, MAX_FUNCTIONS, integer=True),
        "n1": Interval(1, MAX_FUNCTIONS, integer=True),
        "n2": Interval(1, MAX_FUNCTIONS, integer=True),
        "max_iterations": Interval(1, 100000, integer=True),
        "tolerance": Interval(0.0, 1e-2, lo_open=True),
    }

    def __post_init__(self):
        w = "PlateSolver"
        if self.step_solution not in ("direct", "iteration"):
            raise InputError("step_solution", self.step_solution, "'direct' or 'iteration'", w)
        for k in ("n_steps", "m0", "n0", "n1", "max_iterations"):
            object.__setattr__(self, k, self.BOUNDS[k].check(k, getattr(self, k), w))
        if self.n2 is None:
            object.__setattr__(self, "n2", self.n1)
        object.__setattr__(self, "n2", self.BOUNDS["n2"].check("n2", self.n2, w))
        self.BOUNDS["tolerance"].check("tolerance", self.tolerance, w)
        if self.duration_s is not None:
            check_at(check_positive, "duration_s", self.duration_s, w)
            object.__setattr__(self, "duration_s", float(self.duration_s))
