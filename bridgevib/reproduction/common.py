"""What the reproduction layer shares: the report's tables (the shipped reference CSVs of
``bridgevib/data/tables``, the withheld ones' row lists in ``tables/withheld``) and the
shipped grids that hold each table's runs (``sweeps/grids/table_4_09.toml`` ...), read
through the public sweep API."""

from __future__ import annotations

from importlib import resources

import pandas as pd

from ..errors import InputError

__all__ = ["TABLES", "PLATE_TABLES", "CONTINUOUS_TABLES", "reference_table", "table_grid", "table_cases"]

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


def table_cases(table: str) -> list[tuple[str, str, str, dict]]:
    """(case, varied, varied_value, case dict) for every distinct run of a table, from its grid.

    A table's grid holds exactly its runs in the order of the reference CSV (one study per
    sub-case, named after it); anything else is an error, not a silent mismatch.
    """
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
    out = []
    for (case, varied, value), spec in zip(keys, plan.cases, strict=True):
        if case and spec.study and spec.study != case:
            raise InputError(
                "grid",
                str(plan.grid_path),
                f"its studies named and ordered like table {table}'s cases ({spec.study!r} where {case!r} is expected)",
            )
        out.append((case, varied, value, spec.case))
    return out
