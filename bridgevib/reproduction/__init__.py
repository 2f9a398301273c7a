"""Reproduction of the report's tables (Chapters III to V): a layer above :mod:`sweeps`.

The runs of every table are its shipped grid (``sweeps/grids/table_*.toml``), planned and run
through the public sweep API; :mod:`.tables` computes a table in the reference CSV's long
format and its agreement with the published numbers, :mod:`.plate` the Chapter III tables,
:mod:`.report` the reproduction page (``bridgevib reproduce all --report DIR``).  Nothing in
the engines imports this package.
"""

from .common import CONTINUOUS_TABLES, PLATE_TABLES, TABLES, reference_table, table_cases
from .tables import agreement, compute_table, format_table

__all__ = [
    "TABLES",
    "PLATE_TABLES",
    "CONTINUOUS_TABLES",
    "reference_table",
    "table_cases",
    "compute_table",
    "agreement",
    "format_table",
]
