"""The linter and formatter of pyproject.toml ([tool.ruff]) over the whole tree: a new finding
fails the suite, and so CI."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ruff() -> list[str]:
    exe = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    if not Path(exe).exists():
        pytest.fail("ruff is not installed: pip install -e '.[test]'")
    return [exe]


def test_ruff_check_finds_nothing():
    p = subprocess.run(_ruff() + ["check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-2000:]


def test_ruff_format_changes_nothing():
    p = subprocess.run(_ruff() + ["format", "--check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-2000:]


def test_the_lint_catches_a_finding(tmp_path):
    # the check can fail: an unused import in a file under the same configuration is reported
    (tmp_path / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text())
    (tmp_path / "bad.py").write_text("import os\n")
    p = subprocess.run(_ruff() + ["check", "--no-cache", "."], cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 1 and "F401" in p.stdout
