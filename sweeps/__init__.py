"""sweeps: parameter sweeps of bridgevib cases, run in parallel, written as Parquet.

A *grid* (TOML) holds a base case and the axes to vary; it expands to cases that
are all validated before anything runs, then run in batches on every core
(joblib/loky, or a Dask cluster) and written incrementally and atomically as a
Parquet dataset, one row per case and output location.  See ``sweeps/README.md``
for the grid syntax and the dataset schema.

Python API::

    import sweeps
    p = sweeps.plan("roughness")          # or a path; validated, nothing computed
    print(len(p), p.preview())
    s = sweeps.run("roughness", jobs=2)   # -> SweepSummary; s.ok, s.report()
    df = sweeps.load(s.out_dir)           # DataFrame, one row per case and location

Command line: ``sweep list``, ``sweep plan GRID``, ``sweep run GRID``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from bridgevib._lazy import lazy_names

from ._version import __version__

#: The API, each name from its module, imported at first use (``sweep --version`` and ``--help``
#: then load neither pandas nor joblib).
_FROM = {
    ".errors": ("GridError", "SweepError"),
    ".execution": ("run", "run_plan"),
    ".grid": ("DEFAULT_MAX_CASES", "canonical_json", "case_id", "expand_values", "list_grids", "resolve_grid"),
    ".planning": ("CaseSpec", "Plan", "make_plan"),
    ".storage": ("SweepSummary", "default_out_dir", "load"),
}
__getattr__, __dir__ = lazy_names(__name__, globals(), _FROM)

if TYPE_CHECKING:  # the same names, for type checkers and editors
    from .errors import GridError, SweepError
    from .execution import run, run_plan
    from .grid import DEFAULT_MAX_CASES, canonical_json, case_id, expand_values, list_grids, resolve_grid
    from .planning import CaseSpec, Plan
    from .storage import SweepSummary, default_out_dir, load


def plan(grid_path, builder=None, max_cases=None) -> Plan:
    """Read, expand and validate a grid (a file, a shipped grid's name or a dict; nothing is
    computed); see :func:`sweeps.planning.make_plan`."""
    from .planning import make_plan

    return make_plan(grid_path, builder=builder, max_cases=max_cases)


__all__ = [
    "plan",
    "run",
    "load",
    "Plan",
    "CaseSpec",
    "SweepSummary",
    "GridError",
    "SweepError",
    "case_id",
    "canonical_json",
    "expand_values",
    "list_grids",
    "resolve_grid",
    "run_plan",
    "default_out_dir",
    "DEFAULT_MAX_CASES",
    "__version__",
]
