"""Solver settings of the step-by-step integration (report eqs. 2-49/2-50, 2-79/2-80)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..errors import InputError, Interval, check_positive

__all__ = ["SolverSettings"]


@dataclass(frozen=True)
class SolverSettings:
    """Settings of the iterated linear-acceleration integration.

    Parameters
    ----------
    n_steps : int
        N, the number of integration steps for the whole crossing (front axle entering to
        last axle leaving). The report uses 2000 (Chapters IV-V) and 400 (Chapter III).
    tolerance : float
        ``step_solution = "iteration"``: tolerance on the change of every acceleration
        between two iterations of a step (step 5), relative to max(|acceleration|,
        0.01 m/s^2).  ``"direct"``: tolerance on the axle forces' agreement with the
        friction law, relative to the largest static axle load.
    max_iterations : int
        Iterations allowed per step before the step is declared non-convergent (for
        ``"direct"``: trials of the axles' stick/slip pattern).
    auto_steps : bool
        If the stability bound dt <= 0.389 T_min (:mod:`bridgevib.stepping`) asks for more
        steps than ``n_steps``, use the fewest it allows instead of raising.
    duration_s : float, optional
        How long to simulate, s, in place of the crossing (front axle entering to last axle
        leaving): needed for a braking vehicle that stops on the bridge (it then stands
        still and the bridge rings down).  The steps' bound and ``auto_steps`` apply to it.
    step_solution : {"direct", "iteration"}
        Continuous engine: how each step's equations are solved.  ``"iteration"`` is the
        report's procedure (steps 1-5: the nodes, then the axles, one at a time with the
        latest values, until nothing changes).  ``"direct"`` (default) solves the same
        equations in the bridge's modes, with the axles' stick/slip pattern found by trial
        (docs/continuous_model.md); it gives the same histories to the tolerance, about 8
        times faster (docs/performance.md).
    n_steps_over : {"vehicle", "crossing"}
        What ``n_steps`` divides with several vehicles (:class:`~bridgevib.continuous.traffic.Traffic`).
        ``"vehicle"`` (default): the crossing of one vehicle of the list alone, the shortest of
        theirs, so that several vehicles take the time step the fastest of them would get
        alone, over their longer crossing (more steps than ``n_steps``).  ``"crossing"``: the
        whole crossing, from the first entry until the last axle of the last vehicle has left.
        The same for one vehicle.
    """

    n_steps: int = 2000
    tolerance: float = 1e-10
    max_iterations: int = 200
    auto_steps: bool = False
    step_solution: str = "direct"
    n_steps_over: str = "vehicle"
    duration_s: float | None = None

    #: the bounds of the counts, once (the case table's keys read them)
    BOUNDS: ClassVar[dict[str, Interval]] = {
        "n_steps": Interval(10, 5_000_000, integer=True),
        "max_iterations": Interval(1, 100000, integer=True),
    }

    def __post_init__(self):
        if self.duration_s is not None:
            check_positive("duration_s", self.duration_s)
        self.BOUNDS["n_steps"].check("n_steps", self.n_steps)
        check_positive("tolerance", self.tolerance)
        self.BOUNDS["max_iterations"].check("max_iterations", self.max_iterations)
        if not isinstance(self.auto_steps, bool):
            raise InputError("auto_steps", self.auto_steps, "true or false")
        if self.step_solution not in ("direct", "iteration"):
            raise InputError("step_solution", self.step_solution, "'direct' or 'iteration'")
        if self.n_steps_over not in ("vehicle", "crossing"):
            raise InputError("n_steps_over", self.n_steps_over, "'vehicle' or 'crossing'")
