"""Command line: ``bridgevib run CASE.toml`` and ``bridgevib reproduce TABLE``.

Exit status: 0 done; 1 the crossing did not converge (``bridgevib run``; the histories up
to the failure are written); 2 bad input (a case file that does not exist, is a folder or is
invalid: nothing computed); 3 the machine refused (an output folder that cannot be made or
written, a full disk: one line ``bridgevib: error: PATH: cause``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import BridgevibError, InputError

__all__ = ["main"]


def _cmd_run(args) -> int:
    from .case import build_case, load_case

    if Path(args.case).is_dir():
        raise InputError("CASE", str(args.case), "a case file (TOML), not a folder")
    d = load_case(args.case)
    case = build_case(d, where=str(args.case))
    stem = Path(args.case).stem
    out = Path(args.out) if args.out else Path("bridgevib-output") / stem
    _output_folder(out)  # before computing: a misplaced --out is found at once
    res = case.run(raise_on_failure=False)
    units = args.units or getattr(case, "units", "us")
    meta = {"case_file": str(args.case), "parameters": case.parameters()}
    from ._version import __version__

    meta["bridgevib_version"] = __version__
    p1, p2 = res.to_parquet(out, stem=stem, units="si", metadata=meta)
    title = d.get("name") or stem
    print(f"{title}: {res.message}")
    qty = "acceleration" if "acceleration" in res.histories else next(iter(res.histories))
    print(res.peak_table(qty, units=units))
    if "interacting_force" in res.histories:
        print(res.peak_table("interacting_force", units=units))
    print(f"peaks:     {p1}\nhistories: {p2}")
    if args.plot:
        from . import plotting

        fig = plotting.plot_history(res, quantity="acceleration", units=units)
        paths = plotting.save_figure(fig, out / f"{stem}_acceleration")
        print("figure:   ", ", ".join(str(p) for p in paths))
    return 0 if res.success else 1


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
    from .reproduction import tables as rp

    tables = rp.TABLES if args.table == "all" else [args.table]
    if args.table != "all" and args.table not in rp.TABLES:
        raise InputError("table", args.table, "'all' or one of " + ", ".join(rp.TABLES))
    if args.report:
        from .reproduction.report import write_report

        path = write_report(tables, args.report, jobs=args.jobs)
        print(f"report: {path}")
        return 0
    first = True
    for t in tables:
        df = rp.compute_table(t, jobs=args.jobs)
        if args.format == "csv":
            df.to_csv(sys.stdout, index=False, header=first, float_format="%.6g")
            first = False
        else:
            print(rp.format_table(t, df))
    return 0


def _cmd_bench(args) -> int:
    from . import bench

    return bench.main(quick=args.quick, as_json=args.json, do_check=args.check, save=args.save_baseline)


def main(argv=None) -> int:
    import signal

    if hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    p = argparse.ArgumentParser(prog="bridgevib", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run one case file and write its histories and peaks (Parquet)")
    r.add_argument("case", help="case TOML file (schema in the README)")
    r.add_argument("--out", help="output directory (default bridgevib-output/<case stem>)")
    r.add_argument("--units", choices=["us", "si"], help="units of the printed table (default: the case's)")
    r.add_argument("--plot", action="store_true", help="also plot the acceleration histories (PNG, SVG)")
    r.set_defaults(func=_cmd_run)
    q = sub.add_parser("reproduce", help="compute a table of the report (or 'all')")
    q.add_argument("table", help="table number, e.g. 4.9, or 'all'")
    q.add_argument("--format", choices=["text", "csv"], default="text")
    q.add_argument("--jobs", type=int, default=1, help="parallel jobs (joblib)")
    q.add_argument("--report", help="write the reproduction report (Markdown + PNG) into this directory")
    q.set_defaults(func=_cmd_reproduce)
    b = sub.add_parser("bench", help="run the benchmark suite (benchmarks/) and report its ratios")
    b.add_argument("--quick", action="store_true", help="the quick suite (seconds; what CI checks)")
    b.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    b.add_argument(
        "--check",
        action="store_true",
        help="fail (exit 1) if a ratio regressed beyond its factor against benchmarks/baseline.json",
    )
    b.add_argument("--save-baseline", action="store_true", help="write the ratios as the new baseline")
    b.set_defaults(func=_cmd_bench)
    args = p.parse_args(argv)
    try:
        return args.func(args)
    except BridgevibError as e:
        print(f"bridgevib: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except OSError as e:  # the machine: a file or folder that cannot be read or written, a full disk
        where = f"{e.filename}: " if e.filename else ""
        print(f"bridgevib: error: {where}{e.strerror or ' '.join(str(e).split())}", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
