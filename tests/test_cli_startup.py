"""The commands start at once for --version and --help (the heavy libraries are imported by the
commands that use them), and every command and argument says what it is."""

try:  # the package may not be installed in the venv: fall back to the source tree
    import bridgevib  # noqa: F401
except ModuleNotFoundError:  # pragma: no cover
    import sys as _sys
    from pathlib import Path as _Path

    _sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numba", "pandas", "pyarrow", "joblib", "matplotlib", "scipy")


@pytest.mark.parametrize(
    "module,argv",
    [
        ("bridgevib.cli", ["--version"]),
        ("bridgevib.cli", ["--help"]),
        ("bridgevib.cli", ["run", "--help"]),
        ("sweeps.cli", ["--version"]),
        ("sweeps.cli", ["--help"]),
        ("sweeps.cli", ["run", "--help"]),
    ],
)
def test_version_and_help_import_no_heavy_library(module, argv):
    code = (
        "import sys\n"
        f"from {module} import main\n"
        "try:\n"
        f"    main({argv!r})\n"
        "except SystemExit as e:\n"
        "    assert e.code in (0, None), e.code\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=str(ROOT))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]", r.stdout[-500:]


def test_the_flat_apis_give_every_name():
    import bridgevib
    import sweeps

    for pkg in (bridgevib, sweeps):
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None, name
            assert name in dir(pkg)
        with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
            _ = pkg.not_a_name
    assert bridgevib.beam_preset is __import__("bridgevib.continuous", fromlist=["x"]).beam_preset
    assert bridgevib.case.load_case is bridgevib.load_case  # submodules as attributes, as before
    assert sweeps.make_plan is __import__("sweeps.planning", fromlist=["x"]).make_plan


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            yield from action.choices.items()


@pytest.mark.parametrize(
    "module,commands",
    [("bridgevib.cli", ("run", "examples", "reproduce", "bench")), ("sweeps.cli", ("list", "plan", "run"))],
)
def test_the_commands_have_a_description_and_their_arguments_a_help(module, commands):
    parser = __import__(module, fromlist=["_parser"])._parser()
    subs = dict(_subparsers(parser))
    assert set(commands) <= set(subs)
    for name, sp in ((c, subs[c]) for c in commands):
        assert sp.description and len(sp.description) > 30, f"{module} {name}: no description"
        for action in sp._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if not action.option_strings:  # positional
                assert action.help, f"{module} {name} {action.dest}: no help"
    grid = [a for a in subs["run"]._actions if a.dest == "grid"] if module == "sweeps.cli" else []
    if grid:
        assert "shipped grid" in grid[0].help
