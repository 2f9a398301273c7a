"""The ``sweep`` command.

::

    sweep list                         the grids shipped in sweeps/grids/
    sweep plan GRID [--preview N] [--jobs N] [--no-time]
    sweep run GRID [--out DIR] [--jobs N] [--batch-size K] [--resume | --overwrite]
                   [--quiet] [--histories] [--backend loky|dask] [--scheduler ADDRESS]
    sweep report RESULTS [--out DIR]   figures and a summary page (sweeps.report)
    sweep assess RESULTS [--json] [--out DIR] [--by COLUMN ...] [--criterion NAME ...]
                                       probabilities of exceeding the comfort criteria (sweeps.assess)

GRID is a grid file, or the name of a shipped grid (``roughness``,
``roughness.toml`` or ``grids/roughness.toml`` all work from anywhere).

Exit status: 0 when every case ran; 1 when any case failed (the failures are
recorded in the dataset and listed); 2 for a bad grid or bad options (nothing
was computed).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tomllib

from bridgevib.errors import BridgevibError

from .errors import GridError, SweepError
from .execution import run_plan
from .grid import list_grids
from .planning import make_plan
from .storage import _fmt_s, default_out_dir


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sweep", description="Parameter sweeps of bridgevib cases.")
    from bridgevib._version import __version__ as bridgevib_version

    from ._version import __version__

    p.add_argument("--version", action="version", version=f"sweep {__version__} (bridgevib {bridgevib_version})")
    sub = p.add_subparsers(dest="cmd", required=True)

    sub.add_parser("list", help="list the grids shipped with the package")

    pp = sub.add_parser("plan", help="expand and validate a grid, preview it, estimate its run time")
    pp.add_argument("grid")
    pp.add_argument("--preview", type=int, default=10, metavar="N", help="cases to show (default 10)")
    pp.add_argument("--jobs", "-j", type=int, default=None, help="jobs for the estimate (default: cores)")
    pp.add_argument("--no-time", action="store_true", help="do not time a sample case")
    pp.add_argument("--max-cases", type=int, default=None, help="raise the grid's max_cases limit")
    pp.add_argument(
        "--builder", default=None, metavar="MODULE:FUNCTION", help="case builder (default bridgevib.case:build_case)"
    )

    pr = sub.add_parser("run", help="run a grid and write its Parquet dataset")
    pr.add_argument("grid")
    pr.add_argument(
        "--out", "-o", default=None, metavar="DIR", help="output folder (default ./sweep-results/<grid file stem>/)"
    )
    pr.add_argument(
        "--jobs",
        "-j",
        type=int,
        default=None,
        help="worker processes (default: every core, or this process alone when the cases would take under 3 s)",
    )
    pr.add_argument(
        "--batch-size", type=int, default=None, metavar="K", help="cases per task (default: about n/(8 jobs), 1 to 128)"
    )
    g = pr.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="run only the cases missing from DIR/parts")
    g.add_argument("--overwrite", action="store_true", help="delete earlier results in DIR first")
    pr.add_argument("--quiet", "-q", action="store_true", help="no progress bar, summary only")
    pr.add_argument("--histories", action="store_true", help="also write the full histories")
    pr.add_argument("--backend", choices=("loky", "dask"), default="loky")
    pr.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="Dask scheduler address (tcp://host:8786) for --backend dask",
    )
    pr.add_argument("--max-cases", type=int, default=None, help="raise the grid's max_cases limit")
    pr.add_argument(
        "--builder", default=None, metavar="MODULE:FUNCTION", help="case builder (default bridgevib.case:build_case)"
    )
    prp = sub.add_parser("report", help="figures and a summary page for a sweep's results")
    prp.add_argument("results", help="a sweep output folder or its results.parquet")
    prp.add_argument("--out", "-o", default=None, metavar="DIR", help="default RESULTS/report/")
    pa = sub.add_parser(
        "assess", help="probabilities of exceeding the comfort criteria, quantiles and sensitivity (Monte Carlo)"
    )
    pa.add_argument("results", help="a sweep output folder or a Parquet file (per-location rows or compact rows)")
    pa.add_argument("--json", action="store_true", help="print the probability records as JSON")
    pa.add_argument("--out", "-o", default=None, metavar="DIR", help="write the figures, CSV tables and index.md")
    pa.add_argument(
        "--by", nargs="+", action="extend", default=None, metavar="COLUMN", help="group by (default bridge_name)"
    )
    pa.add_argument(
        "--criterion",
        nargs="+",
        action="extend",
        default=None,
        metavar="NAME",
        help="criteria by name, family or part of a name (default: all the dataset allows)",
    )
    return p


def _cmd_assess(a) -> int:
    import json

    from .assess import ANYWHERE, assess_sweep, write_assessment

    res = assess_sweep(a.results, by=a.by, criteria=a.criterion)
    if a.json:
        print(json.dumps(res.records(), indent=1))
    else:
        d = res.probabilities
        d = d[(d["location"] == ANYWHERE)]
        w = max([len(str(g)) for g in d["group"]] + [5])
        wc = max([len(str(c)) for c in d["criterion"]] + [9])
        print(f"{'group':<{w}}  {'criterion':<{wc}}  {'n':>7}  {'exceed':>7}  {'p':>8}  95 % interval (Wilson)")
        for _, r in d.iterrows():
            print(
                f"{r['group']:<{w}}  {r['criterion']:<{wc}}  {r['n']:>7}  {r['exceedances']:>7}  {r['p']:>8.4f}  "
                f"[{r['ci_low']:.4f}, {r['ci_high']:.4f}]"
            )
        print(f"(anywhere on the bridge; per location: --json or --out; {len(res.probabilities)} records)")
        for nt in res.notes:
            print(f"note: {nt}")
    if a.out:
        page = write_assessment(res, a.out)
        print(f"assessment: {page}", file=sys.stderr if a.json else sys.stdout)
    return 0


def _cmd_report(a) -> int:
    from .report import write_sweep_report

    page = write_sweep_report(a.results, a.out)
    print(f"report: {page}")
    return 0


def _cmd_list() -> int:
    grids = list_grids()
    if not grids:
        print("no grids shipped")
        return 0
    w = max(len(g.stem) for g in grids)
    for g in grids:
        try:
            d = tomllib.loads(g.read_text())
            desc = str(d.get("description", "")).strip().splitlines()[0:1]
        except Exception:  # noqa: BLE001
            desc = ["(unreadable)"]
        print(f"{g.stem:<{w}}  {desc[0] if desc else ''}")
    print(f"\n(in {grids[0].parent}; run one with: sweep run NAME)")
    return 0


def _cmd_plan(a) -> int:
    import os

    plan = make_plan(a.grid, builder=a.builder, max_cases=a.max_cases)
    eng = ", ".join(f"{n} {e}" for e, n in plan.engines.items())
    print(f"grid {plan.name} ({plan.grid_path})")
    if plan.description:
        print(f"  {plan.description.strip().splitlines()[0]}")
    dup = f"; {plan.n_duplicates} duplicate(s) merged" if plan.n_duplicates else ""
    st = f" in {len(plan.studies)} studies" if plan.studies else ""
    print(f"{len(plan)} cases{st} ({eng}){dup}; every case validated; grid sha256 {plan.grid_sha256[:16]}")
    print(plan.preview(a.preview))
    if not a.no_time and len(plan):
        from .execution import AUTO_IN_PROCESS_S

        jobs = a.jobs or os.cpu_count() or 1
        est = plan.estimate(jobs=jobs, builder=a.builder)
        per = ", ".join(f"{e} {t:.3g} s" for e, t in est["per_engine_s"].items())
        if a.jobs is None and est["serial_s"] < AUTO_IN_PROCESS_S:
            # what `sweep run` without --jobs does with a sweep this short
            print(
                f"estimated run time: ~{_fmt_s(est['serial_s'])} in this process, too short to gain from "
                f"workers (one case measured per engine: {per})"
            )
        else:
            print(
                f"estimated run time: ~{_fmt_s(est['total_s'])} on {jobs} job(s) "
                f"({_fmt_s(est['serial_s'])} serial; one case measured per engine: {per})"
            )
        for e, msg in est["sample_failed"].items():
            print(f"  note: the sampled {e} case failed: {msg}")
    print(f"output would go to {default_out_dir(plan)}")
    return 0


def _cmd_run(a) -> int:
    plan = make_plan(a.grid, builder=a.builder, max_cases=a.max_cases)
    if not a.quiet:
        eng = ", ".join(f"{n} {e}" for e, n in plan.engines.items())
        print(f"{plan.name}: {len(plan)} cases ({eng}), all validated.", file=sys.stderr)
    s = run_plan(
        plan,
        out=a.out,
        jobs=a.jobs,
        batch_size=a.batch_size,
        resume=a.resume,
        overwrite=a.overwrite,
        histories=a.histories,
        backend=a.backend,
        scheduler=a.scheduler,
        quiet=a.quiet,
        builder=a.builder,
    )
    print(s.report())
    return 0 if s.ok else 1


def main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    try:
        if a.cmd == "list":
            return _cmd_list()
        if a.cmd == "plan":
            return _cmd_plan(a)
        if a.cmd == "report":
            return _cmd_report(a)
        if a.cmd == "assess":
            return _cmd_assess(a)
        return _cmd_run(a)
    except (GridError, SweepError, BridgevibError) as e:
        print(f"sweep: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `sweep plan GRID | head`
        with contextlib.suppress(Exception):
            sys.stdout = None
        return 0
    except KeyboardInterrupt:
        print("sweep: interrupted; finished batches are kept (sweep run --resume finishes the sweep)", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
