"""docs/case_files.md is generated from the case-file schema; it must match the schema as it is."""

from __future__ import annotations

from pathlib import Path

from bridgevib.case import CASE_FILES_COMMAND, ENGINES, TOP, case_files_markdown, engine_tables

DOC = Path(__file__).resolve().parents[1] / "docs" / "case_files.md"


def test_committed_case_files_doc_is_current():
    assert DOC.read_text() == case_files_markdown(), (
        f"docs/case_files.md is out of date with the schema; regenerate it with: {CASE_FILES_COMMAND}"
    )


def test_every_key_of_every_engine_is_documented():
    text = DOC.read_text()
    tables = [TOP] + [t for e in ENGINES for t in engine_tables(e)]
    for t in tables:
        if t.name:
            assert f"### `[{t.name}]`" in text
        for k in t.keys + tuple(k for ks in t.variants.values() for k in ks):
            spell = f"`{k.name}_<unit>`" if k.dimension else f"`{k.name}`"
            assert f"| {spell}" in text, (t.name, k.name)
    for engine in ENGINES:
        assert f"## `engine = {engine!r}`" in text
