"""Bad input at the two command lines: exit status 2, one line on stderr that names the file,
the key as typed and its value, no traceback, nothing on stdout and nothing computed.

The commands' ``main`` in-process (the console scripts call it); tests/test_sweep_run.py runs
``python -m sweeps`` on a bad grid as a subprocess."""

from __future__ import annotations

import pytest

from bridgevib.cli import main as bridgevib_main
from sweeps.cli import main as sweep_main

CASE = '[bridge]\npreset = "three-span 64-80-64"\n[vehicle]\npreset = "HS20-44"\n'

SPRUNG = 'engine = "continuous"\n[bridge]\nspans_m = [20, 20]\npanels = 8\nEI_N_m2 = 2e9\nmass_kg_m = 9000\n'
TRUCK = '[vehicle]\npreset = "typical 2-axle"\n'
PLATE = (
    'engine = "plate"\n[bridge]\npreset = "five-girder-60ft"\n'
    '[vehicle]\npreset = "HS20-44"\nspeed_mph = 60\nwheel_positions_ft = [0, 6]\n'
)


def _stretch(what, lo, hi, factor):
    return f"[[bridge.{what}]]\nfrom_m = {lo}\nto_m = {hi}\n{factor}\n"


BAD_CASES = {
    "negative list item": (
        'engine = "continuous"\n[bridge]\nspans_ft = [64, -80, 64]\ngirder = "36WF170"\n'
        '[vehicle]\npreset = "HS20-44"\n',
        "[bridge] spans_ft[1] must be > 0; got -80.",
    ),
    "negative speed": (CASE + "speed_mph = -30\n", "[vehicle] speed_mph must be > 0; got -30."),
    "misspelled key": (
        CASE + "sped_mph = 50\n",
        "[vehicle] sped_mph is not a key of [vehicle]; did you mean 'speed_mph'?",
    ),
    "too few steps": (CASE + "[solver]\nn_steps = 100\n", "[solver] n_steps must be >= "),
    "unknown engine": ('engine = "beam"\n' + CASE, "engine must be one of 'continuous', 'plate'; got 'beam'."),
    "toml syntax": ('[bridge]\npreset = "two-span 60-60"\n[vehicle\n', "(at line 3, column 9)"),
    "negative damping": (CASE + "tire_damping_N_s_m = -5\n", "[vehicle] tire_damping_N_s_m must be >= 0; got -5."),
    "damping per axle, wrong count": (
        CASE + "suspension_damping_kN_s_m = [1, 2]\n",
        "[vehicle] suspension_damping_kN_s_m must be a list of 3 values for a 3-axle vehicle; got [1, 2].",
    ),
    "braking vehicle stops on the bridge": (
        CASE + "acceleration_m_s2 = -5\n",
        "[vehicle] acceleration_m_s2 must be such that the vehicle leaves the bridge, or [solver] duration_s to "
        "simulate it standing: it stops 71.94 m (236 ft) past its entry end",
    ),
    "plate misspelled key": (
        'engine = "plate"\n[bridge]\npreset = "five-girder-60ft"\n[vehicle]\npreset = "HS20-44"\nspeed_mph = 60\n'
        "[solver]\nm_0 = 15\n",
        "[solver] m_0 is not a key of [solver]; did you mean 'm0'?",
    ),
    "plate negative damping": (
        PLATE + "tire_damping_kip_s_in = -0.1\n",
        "[vehicle] tire_damping_kip_s_in must be >= 0; got -0.1.",
    ),
    "plate braking axle stops on the span": (
        PLATE + "acceleration_ft_s2 = -80\n",
        "[vehicle] acceleration_ft_s2 must be such that the axle leaves the span, or [solver] duration_s to "
        "simulate it standing: it stops 14.75 m (48.4 ft) past its entry, on the span (L = 18.29 m); got -80.",
    ),
    "plate duration zero": (PLATE + "[solver]\nduration_s = 0\n", "[solver] duration_s must be > 0; got 0."),
    "support stiffness zero": (
        SPRUNG + 'support_stiffness_kN_m = ["inf", 0, "inf"]\n' + TRUCK,
        '[bridge] support_stiffness_kN_m[1] must be > 0 or "inf"; got 0.',
    ),
    "supports' list too short": (
        SPRUNG + 'support_stiffness_kN_m = ["inf", 400000]\n' + TRUCK,
        "[bridge] support_stiffness_kN_m must be a list of 3 (one per support",
    ),
    "EI list against the spans": (
        SPRUNG.replace("EI_N_m2 = 2e9", "EI_N_m2 = [2e9, 1e9, 3e9]") + TRUCK,
        "[bridge] EI_N_m2 must be one value, or a list of 2 (one per span)",
    ),
    "weight list against the spans": (
        SPRUNG.replace("mass_kg_m = 9000", "weight_kN_m = [90, 80, 70]") + TRUCK,
        "[bridge] weight_kN_m must be one value, or a list of 2 (one per span); got [90, 80, 70].",
    ),
    "segments overlap": (
        SPRUNG
        + TRUCK
        + _stretch("segments", 17, 23, "EI_factor = 1.5")
        + _stretch("segments", 22, 25, "EI_factor = 2"),
        "[bridge.segments.1] from_m must be at least the end of segments entry 0 (to_m = 23): they may not overlap; "
        "got 22.",
    ),
    "segment past the bridge": (
        SPRUNG + TRUCK + _stretch("segments", 37, 43, "EI_factor = 1.5"),
        "[bridge.segments.0] to_m must be at most the bridge's length (40 m); got 43.",
    ),
    "segment factor zero": (
        SPRUNG + TRUCK + _stretch("segments", 7, 9, "EI_factor = 0"),
        "[bridge.segments.0] EI_factor must be > 0; got 0.",
    ),
    "damage factor above 1": (
        SPRUNG + TRUCK + _stretch("damage", 7, 9, "EI_factor = 1.2"),
        "[bridge.damage.0] EI_factor must be in (0, 1]; got 1.2.",
    ),
    "damage factor zero": (
        SPRUNG + TRUCK + _stretch("damage", 7, 9, "EI_factor = 0"),
        "[bridge.damage.0] EI_factor must be in (0, 1]; got 0.",
    ),
}

BASE = '[base]\nengine = "continuous"\nbridge = {preset = "two-span 60-60"}\nvehicle = {preset = "HS20-44"}\n'

BAD_GRIDS = {
    "misspelled case key": (
        BASE + '[product]\n"vehicle.sped_mph" = [40, 50]\n',
        "case 0 (vehicle.sped_mph=40): [vehicle] sped_mph is not a key of [vehicle]; did you mean 'speed_mph'?",
    ),
    "value out of range": (
        BASE + '[product]\n"vehicle.speed_mph" = [40, -50]\n',
        "case 1 (vehicle.speed_mph=-50): [vehicle] speed_mph must be > 0; got -50.",
    ),
    "too few steps": (
        BASE.replace('"HS20-44"}', '"HS20-44"}\nsolver = {n_steps = 100}') + '[product]\n"vehicle.speed_mph" = [40]\n',
        "case 0 (vehicle.speed_mph=40): [solver] n_steps must be >= ",
    ),
    "misspelled grid key": (BASE + '[prodcut]\n"vehicle.speed_mph" = [40]\n', "did you mean 'product'?"),
    "empty grid": ('name = "x"\n', "the grid has no [base]"),
    "toml syntax": (BASE + "[product\n", "line 5"),
}


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("name", list(BAD_CASES))
def test_bridgevib_run_bad_case_is_one_line_exit_2(name, tmp_path, capsys):
    text, said = BAD_CASES[name]
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert bridgevib_main(["run", str(f), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    line = _one_line(captured.err)
    assert line.startswith(f"bridgevib: error: {f}: ") and said in line, line
    assert captured.out == "" and not out.exists()


@pytest.mark.parametrize("command", ["plan", "run"])
@pytest.mark.parametrize("name", list(BAD_GRIDS))
def test_sweep_bad_grid_is_one_line_exit_2(name, command, tmp_path, capsys):
    text, said = BAD_GRIDS[name]
    g = tmp_path / "bad.toml"
    g.write_text(text)
    out = tmp_path / "out"
    args = [command, str(g), "--no-time"] if command == "plan" else [command, str(g), "--out", str(out), "--quiet"]
    assert sweep_main(args) == 2
    captured = capsys.readouterr()
    line = _one_line(captured.err)
    assert line.startswith(f"sweep: error: {g}: ") and said in line, line
    assert captured.out == "" and not out.exists()


@pytest.mark.parametrize("argv", [["examples"], ["run", "no-such-case.toml"], ["--no-such-option"]])
def test_the_command_leaves_the_processes_sigpipe_as_it_was(argv, capsys):
    # `bridgevib ... | head` ends quietly (SIGPIPE at its default while the command runs), but
    # a caller in the same process (this test run, a notebook, a Dask client) keeps its own
    # disposition: left at the default, a write to a closed socket would kill it
    import contextlib
    import signal

    before = signal.getsignal(signal.SIGPIPE)
    with contextlib.suppress(SystemExit):  # argparse's own exit on a bad option
        bridgevib_main(argv)
    assert signal.getsignal(signal.SIGPIPE) == before
    assert before == signal.SIG_IGN  # what Python sets at start-up
