"""What the reproduction layer shares: the report's tables (the shipped reference CSVs of
``bridgevib/data/tables``, the withheld ones' row lists in ``tables/withheld``) and the
shipped grids that hold each table's runs (``sweeps/grids/table_4_09.toml`` ...), read
through the public sweep API."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pandas as pd

from ..errors import InputError

__all__ = [
    "TABLES",
    "PLATE_TABLES",
    "CONTINUOUS_TABLES",
    "reference_table",
    "table_grid",
    "table_cases",
    "run_table",
]

PLATE_TABLES = [f"3.{k}" for k in range(1, 14)]
#: Tables of Chapters IV and V computed from their shipped grids ``sweeps/grids/table_X_YY.toml``.
CONTINUOUS_TABLES = ["4.2"] + [f"4.{k}" for k in range(4, 18)] + [f"5.{k}" for k in range(1, 12)]
TABLES = PLATE_TABLES + ["4.3"] + CONTINUOUS_TABLES
TABLES = sorted(set(TABLES), key=lambda t: (int(t.split(".")[0]), int(t.split(".")[1])))


def _tables_dir():
    return resources.files("bridgevib") / "data" / "tables"


def _file_for(table: str):
    major, minor = table.split(".")
    name = f"table_{int(major)}_{int(minor):02d}.csv"
    d = _tables_dir()
    if (d / name).is_file():
        return d / name, False
    if (d / "withheld" / name).is_file():
        return d / "withheld" / name, True
    raise InputError("table", table, "one of " + ", ".join(TABLES))


def reference_table(table: str) -> pd.DataFrame:
    """The shipped reference CSV of a table (published values empty for withheld tables)."""
    path, withheld = _file_for(table)
    with path.open("r") as fh:
        df = pd.read_csv(fh, dtype=str, keep_default_na=False)
    df.attrs["withheld"] = withheld
    return df


def table_grid(table: str):
    """The shipped grid of a table (``sweeps/grids/table_4_09.toml`` for '4.9')."""
    from sweeps import resolve_grid

    major, minor = table.split(".")
    return resolve_grid(f"table_{int(major)}_{int(minor):02d}")


def _plan_of(table: str):
    """The plan of a table's grid, checked against the table's rows: (plan, row keys)."""
    import sweeps

    ref = reference_table(table)
    keys = list(dict.fromkeys(zip(ref["case"], ref["varied"], ref["varied_value"], strict=True)))
    plan = sweeps.plan(table_grid(table))
    if len(plan.cases) != len(keys) or plan.n_duplicates:
        raise InputError(
            "grid",
            str(plan.grid_path),
            f"{len(keys)} distinct cases in the order of table {table}'s rows "
            f"(it expands to {len(plan.cases)}, {plan.n_duplicates} duplicates)",
        )
    for (case, _, _), spec in zip(keys, plan.cases, strict=True):
        if case and spec.study and spec.study != case:
            raise InputError(
                "grid",
                str(plan.grid_path),
                f"its studies named and ordered like table {table}'s cases ({spec.study!r} where {case!r} is expected)",
            )
    return plan, keys


def run_table(table: str, jobs: int = 1, histories: bool = False, out=None) -> dict:
    """Run a table's grid through the public sweep API (:func:`sweeps.run_plan`, then
    :func:`sweeps.load`): ``{(case, varied, varied_value): (peaks, histories)}``, the case's rows
    of the sweep's dataset (one per location; a failed case has ``status == "failed"``) and,
    with ``histories``, its rows of the histories dataset.  ``out``: keep the sweep's folder
    there (default: a temporary folder)."""
    import tempfile

    import sweeps

    plan, keys = _plan_of(table)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(out) if out is not None else Path(tmp)
        sweeps.run_plan(plan, out=folder, jobs=jobs, histories=histories, quiet=True, overwrite=True)
        peaks = sweeps.load(folder)
        hist = sweeps.load(folder, histories=True) if histories else None
    by_case = dict(tuple(peaks.groupby("case_id", sort=False)))
    by_hist = dict(tuple(hist.groupby("case_id", sort=False))) if hist is not None else {}
    return {key: (by_case[spec.case_id], by_hist.get(spec.case_id)) for key, spec in zip(keys, plan.cases, strict=True)}


def table_cases(table: str) -> list[tuple[str, str, str, dict]]:
    """(case, varied, varied_value, case dict) for every distinct run of a table, from its grid.

    A table's grid holds exactly its runs in the order of the reference CSV (one study per
    sub-case, named after it); anything else is an error, not a silent mismatch.
    """
    plan, keys = _plan_of(table)
    return [(case, varied, value, spec.case) for (case, varied, value), spec in zip(keys, plan.cases, strict=True)]
