"""The ``bridgevib`` command: ``run``, ``examples``, ``reproduce`` and ``bench``.

Exit status: 0 done; 1 the crossing did not converge (``bridgevib run``; no numbers are shown
for it, its rows are NaN with status 'failed'); 2 bad input (a case file that does not exist, is
a folder or is invalid: nothing computed); 3 the machine refused (an output folder that cannot
be made or written, a full disk: one line ``bridgevib: error: PATH: cause``).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from .errors import BridgevibError, InputError

__all__ = ["main", "compile_notice", "first_run", "notice_and_compile"]

_DESCRIPTION = "Simulate highway bridges crossed by vehicles (after Aramraks, Purdue 1975)."
_EPILOG = """examples:
  bridgevib run three_span_rough            a shipped example case, by name
  bridgevib run my_case.toml --plot         a case file of yours, with its figure
  bridgevib examples                        the shipped example cases
  bridgevib reproduce 4.9                   a table of the report, computed beside published
  bridgevib reproduce 4.9 --format csv --with-published
  bridgevib reproduce all --report report/  every table and figure, Markdown + PNG

Exit status: 0 on success; 1 when a crossing failed (no numbers are shown for it); 2 for bad
input (nothing was computed); 3 when the machine refused (an output folder that cannot be made
or written, a full disk).  Parameter sweeps: the sweep command (sweep --help)."""


def _engine_kernels(engine: str, step_solution: str = "direct") -> tuple:
    """The compiled kernels that every crossing of ``engine`` calls with that step solution."""
    from ._kernels import peaks

    if engine == "plate":
        from .plate._kernels import step

        k = step.integrate_plate_direct if step_solution == "direct" else step.integrate_plate
        return (k, peaks.signed_peaks)
    from .continuous._kernels import moment_distribution as md
    from .continuous._kernels import step as cs

    k = (
        (cs.modal_step_matrices, cs.integrate_crossing_modal, cs.modal_to_nodal)
        if step_solution == "direct"
        else (cs.integrate_crossing,)
    )
    return (md.crossing_axle_coefficients, *k, cs.crossing_statics, peaks.signed_peaks)


def compile_notice(engine: str, step_solution: str = "direct") -> str | None:
    """The one-line notice of a first run when a crossing of ``engine`` would compile its
    kernels (none in Numba's cache for the current source), else None."""
    from ._kernels import COMPILE_NOTICE, compiled

    if engine not in ("plate", "continuous"):
        return None
    return None if compiled(*_engine_kernels(engine, step_solution)) else COMPILE_NOTICE


@contextlib.contextmanager
def first_run(here: bool = True):
    """A first run's compiling of the continuous kernels (the kernels missing from Numba's
    cache), started as the block starts, before its cases are built: its child compiles the
    step kernels while they are (:func:`bridgevib.continuous._kernels.warmup.start`).  Yields
    it (None when there is nothing to compile, or not ``here``: the crossings run elsewhere);
    :func:`notice_and_compile` finishes it, and the block's end stops what nothing finished (an error
    while building, an engine without it)."""
    from .continuous._kernels.warmup import start

    warm = start() if here else None
    try:
        yield warm
    finally:
        if warm is not None:
            warm.cancel()


def notice_and_compile(engines_solutions, quiet: bool = False, warm=None, here: bool = True) -> None:
    """On a first run (kernels missing from Numba's cache): print the notice on stderr, once
    (not when ``quiet``), and compile the kernels now, on two cores where it can: the
    continuous engine's with the direct step solution (``warm``, from :func:`first_run`, or
    :func:`bridgevib.continuous._kernels.warmup.warm_up`); the others compile at their first
    call.  Not ``here`` (the crossings run on other machines: a Dask cluster): nothing
    compiles here."""
    printed = quiet
    for engine, solution in engines_solutions:
        msg = compile_notice(engine, solution)
        if msg and not printed:
            print(msg, file=sys.stderr, flush=True)
            printed = True
        if msg and here and engine == "continuous" and solution == "direct":
            if warm is not None:
                warm.finish()
                warm = None
            else:
                from .continuous._kernels.warmup import warm_up

                warm_up()
    if warm is not None:  # no continuous crossing to compile for
        warm.cancel()


def _cmd_run(args) -> int:
    from ._version import __version__
    from .case import build_case, load_case
    from .examples import resolve_case_file

    if Path(args.case).is_dir():
        raise InputError("CASE", str(args.case), "a case file (TOML), not a folder")
    with first_run() as warm:  # a first run: the step kernels compile while the case is built
        path = resolve_case_file(args.case)
        d = load_case(path)
        case = build_case(d, str(path))
        stem = path.stem
        out = Path(args.out) if args.out else Path("bridgevib-output") / stem
        _output_folder(out)  # before computing: a misplaced --out is found at once
        notice_and_compile([(case.engine, getattr(case.solver, "step_solution", "direct"))], warm=warm)
    res = case.run(raise_on_failure=False)
    units = args.units or getattr(case, "units", "us")
    meta = {"case_file": str(path), "parameters": case.parameters(), "bridgevib_version": __version__}
    p1, p2 = res.to_parquet(out, stem=stem, units=units, metadata=meta)
    title = d.get("name") or stem
    if not res.success:
        print(f"{title}\nstatus: failed; the crossing did not finish, and no peaks are shown.")
        print(f"reason: {res.message}")
        print(f"peaks:     {p1} (NaN, status 'failed')\nhistories: {p2} (NaN)")
        if args.plot:
            print("figure:    none (a failed crossing is not plotted)")
        return 1
    print(f"{title}\nstatus: ok; {res.message}")
    qty = "acceleration" if "acceleration" in res.histories else next(iter(res.histories))
    print()
    print(res.peak_table(qty, units=units))
    for q in ("interacting_force", "vehicle_acceleration", "tire_damper_force", "suspension_damper_force"):
        if q in res.histories:
            print()
            print(res.peak_table(q, units=units))
    print(f"\npeaks:     {p1}\nhistories: {p2}")
    if args.plot:
        from . import plotting

        fig = plotting.plot_history(res, quantity=qty, units=units)
        paths = plotting.save_figure(fig, out / f"{stem}_{qty}")
        print("figure:   ", ", ".join(str(p) for p in paths))
    return 0


def _cmd_examples(args) -> int:
    import tomllib

    from .examples import list_examples

    ex = list_examples()
    w = max((len(e.stem) for e in ex), default=0)
    for e in ex:
        name = tomllib.loads(e.read_text()).get("name", "")
        print(f"{e.stem:<{w}}  {name}")
    if ex:
        print(f"\n(in {ex[0].parent}; run one with: bridgevib run NAME)")
    return 0


def _output_folder(out: Path) -> None:
    """Make the output folder; an OSError names it and says what is wrong."""
    import os

    if out.exists() and not out.is_dir():
        raise FileExistsError(17, "exists and is not a folder (--out must name a folder)", str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OSError(e.errno, f"cannot make the output folder ({e.strerror})", str(out)) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise PermissionError(13, "the output folder is not writable", str(out))


def _cmd_reproduce(args) -> int:
    from .progress import progress_bar
    from .reproduction import tables as rp

    tables = rp.TABLES if args.table == "all" else [args.table]
    if args.table != "all" and args.table not in rp.TABLES:
        raise InputError("table", args.table, "'all' or one of " + ", ".join(rp.TABLES))
    plate = any(t in rp.PLATE_TABLES for t in tables) or args.report
    cont = any(t in rp.CONTINUOUS_TABLES for t in tables) or args.report
    notice_and_compile(([("plate", "direct")] if plate else []) + ([("continuous", "direct")] if cont else []))
    if args.report:
        from .reproduction.report import write_report

        path = write_report(tables, args.report, jobs=args.jobs, progress=not args.quiet)
        print(f"report: {path}")
        return 0
    first = True
    by_case = len(tables) == 1 and tables[0] in rp.CONTINUOUS_TABLES  # one table: its runs counted
    bar = progress_bar(
        0 if by_case else len(tables),
        desc=f"table {tables[0]}",
        unit="run" if by_case else "table",
        enabled=not args.quiet,
    )
    try:
        for t in tables:
            bar.set_description_str(f"table {t}")
            df = rp.compute_table(t, jobs=args.jobs, progress=bar if by_case else None)
            if not by_case:
                bar.update(1)
            if args.format == "csv":
                if "value" in df:  # the unit of value and published, after the table's columns
                    df = df.assign(value_unit=rp.value_unit(t))
                if args.with_published:
                    df = rp.with_published(t, df)
                df.to_csv(sys.stdout, index=False, header=first, float_format="%.6g")
                first = False
            else:
                bar.clear()
                print(rp.format_table(t, df), flush=True)
    finally:
        bar.close()
    return 0


def _cmd_bench(args) -> int:
    from . import bench

    return bench.main(quick=args.quick, as_json=args.json, do_check=args.check, save=args.save_baseline, only=args.only)


def _parser() -> argparse.ArgumentParser:
    from ._version import __version__

    p = argparse.ArgumentParser(
        prog="bridgevib",
        description=_DESCRIPTION,
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"bridgevib {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    r = sub.add_parser(
        "run",
        help="run one case and write its histories and peaks (Parquet)",
        description="Run one case file (or a shipped example, by name) and print its peaks, "
        "location by location with where each location is.",
    )
    r.add_argument("case", help="a case TOML file, or the name of a shipped example (bridgevib examples)")
    r.add_argument("--out", help="output directory (default bridgevib-output/<case name>)")
    r.add_argument(
        "--units",
        choices=["us", "si"],
        help="us: every quantity in SI and in the report's US units; si: SI only (default: the case's)",
    )
    r.add_argument(
        "--plot",
        action="store_true",
        help="also plot the acceleration histories (PNG, SVG; the first quantity reported when the case asks for "
        "no acceleration)",
    )
    r.set_defaults(func=_cmd_run)
    e = sub.add_parser(
        "examples",
        help="list the example cases shipped with the package",
        description="List the example case files shipped with the package (bridgevib/data/examples/), each "
        "with its name; run one by name from any folder: bridgevib run NAME (in Python: "
        "bridgevib.load_case(NAME)).",
    )
    e.set_defaults(func=_cmd_examples)
    q = sub.add_parser(
        "reproduce",
        help="compute a table of the report (or 'all')",
        description="Compute a table of the report's Chapters III to V beside the published numbers. "
        "In the CSV, x_over_Lb is the front axle's position over the bridge length when the peak "
        "occurs (not the location's position), or the given position in the convergence tables "
        "3.1-3.3, 4.2 and 5.1; value_unit is the unit of value and published (in/s^2, or dimensionless in "
        "Tables 3.1-3.3: acceleration over w0 (v/L)^2).",
    )
    q.add_argument("table", help="table number, e.g. 4.9, or 'all'")
    q.add_argument("--format", choices=["text", "csv"], default="text")
    q.add_argument(
        "--with-published",
        action="store_true",
        help="CSV: add the columns published (in value_unit), deviation (|computed|/|published| - 1), "
        "signed_deviation (computed/published - 1: below -1 where the signs differ) and sign_agrees after the "
        "others",
    )
    q.add_argument("--jobs", type=int, default=1, help="parallel jobs (joblib)")
    q.add_argument("--report", help="write the reproduction report (Markdown + PNG) into this directory")
    q.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    q.set_defaults(func=_cmd_reproduce)
    b = sub.add_parser(
        "bench",
        help="run the benchmark suite (benchmarks/) and report its ratios",
        description="Run the benchmark suite (benchmarks/, pytest-benchmark) and print its figures as ratios "
        "of timings made in the same run (kernels against their floating-point bound, the sweep's overhead, "
        "workers' speedup, memory); docs/performance.md explains each.",
    )
    b.add_argument("--quick", action="store_true", help="the quick suite (seconds; what CI checks)")
    b.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    b.add_argument(
        "--check",
        action="store_true",
        help="fail (exit 1) if a ratio regressed beyond its factor against benchmarks/baseline.json",
    )
    b.add_argument("--save-baseline", action="store_true", help="write the ratios as the new baseline")
    b.add_argument(
        "--only",
        action="append",
        metavar="RATIO",
        help="run only the benchmarks that measure this checked ratio (repeatable; see docs/performance.md)",
    )
    b.set_defaults(func=_cmd_bench)
    return p


def main(argv=None) -> int:
    import signal
    import threading

    # a closed pipe (`bridgevib reproduce all --format csv | head`) ends the command quietly, as
    # for any Unix tool; the process's own disposition is put back on return, so that a caller
    # in the same process (a test, a notebook, a Dask client) keeps Python's (ignored: EPIPE)
    previous = None
    if hasattr(signal, "SIGPIPE") and threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    try:
        args = _parser().parse_args(argv)
        return args.func(args)
    except BridgevibError as e:
        print(f"bridgevib: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except OSError as e:  # the machine: a file or folder that cannot be read or written, a full disk
        where = f"{e.filename}: " if e.filename else ""
        print(f"bridgevib: error: {where}{e.strerror or ' '.join(str(e).split())}", file=sys.stderr)
        return 3
    finally:
        if previous is not None:
            signal.signal(signal.SIGPIPE, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
