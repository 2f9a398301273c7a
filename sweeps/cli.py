"""The ``sweep`` command.

::

    sweep list                         the grids shipped in sweeps/grids/
    sweep plan GRID [--preview N] [--jobs N] [--no-time]
    sweep run GRID [--out DIR] [--jobs N] [--batch-size K] [--resume [--retry-failed] | --overwrite]
                   [--quiet] [--histories] [--backend loky|dask] [--scheduler ADDRESS]
    sweep report RESULTS [--out DIR] [--location PLACE]
                                       figures and a summary page (sweeps.report)
    sweep assess RESULTS [--json] [--out DIR] [--by COLUMN ...] [--criterion NAME ...]
                                       probabilities of exceeding the comfort criteria (sweeps.assess)

GRID is a grid file, or the name of a shipped grid (``roughness``,
``roughness.toml`` or ``grids/roughness.toml`` all work from anywhere).

Exit status (sweeps/README.md, "Faults"):

* 0 every case ran;
* 1 one or more cases failed (recorded in the dataset and listed);
* 2 a bad grid or bad options: nothing was computed;
* 3 the machine stopped the sweep: a full disk, a folder that cannot be written, an
  ``--out`` that is a file, a scheduler that cannot be reached, a lock held or
  unreadable, a damaged file (one line ``sweep: error: PATH: cause; how to recover``);
* 128 + the signal number when interrupted: 130 SIGINT, 143 SIGTERM, 129 SIGHUP (the
  workers are stopped, finished batches kept, the lock released; ``--resume`` finishes).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tomllib
from pathlib import Path

from bridgevib.errors import BridgevibError, InputError

from .errors import EnvironmentFault, GridError, SweepError, SweepInterrupted

# the sweep's modules (pandas, joblib, pyarrow) are imported by the commands that use them, so
# that `sweep --version` and `sweep --help` start at once

#: exit statuses
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_ENVIRONMENT = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors on one line (``sweep run: error: ...``) and exit status 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


_GRID_HELP = (
    "a grid file (TOML), or the name of a shipped grid (sweep list): roughness, roughness.toml and "
    "grids/roughness.toml all name sweeps/grids/roughness.toml from any folder"
)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="sweep", description="Parameter sweeps of bridgevib cases.")
    from bridgevib._version import __version__ as bridgevib_version

    from ._version import __version__

    p.add_argument("--version", action="version", version=f"sweep {__version__} (bridgevib {bridgevib_version})")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    sub.add_parser(
        "list",
        help="list the grids shipped with the package",
        description="List the grids shipped with the package (sweeps/grids/), each with its description; "
        "run one by name from any folder: sweep run NAME.",
    )

    pp = sub.add_parser(
        "plan",
        help="expand and validate a grid, preview it, estimate its run time",
        description="Expand and validate every case of a grid (nothing is written), preview the first cases "
        "and estimate the run time from one case per engine.",
    )
    pp.add_argument("grid", help=_GRID_HELP)
    pp.add_argument("--preview", type=int, default=10, metavar="N", help="cases to show (default 10)")
    pp.add_argument(
        "--jobs", "-j", type=int, default=None, help="jobs for the estimate (default: cores; negative: cores + 1 + N)"
    )
    pp.add_argument("--no-time", action="store_true", help="do not time a sample case")
    pp.add_argument("--max-cases", type=int, default=None, help="raise the grid's max_cases limit")
    pp.add_argument(
        "--builder", default=None, metavar="MODULE:FUNCTION", help="case builder (default bridgevib.case:build_case)"
    )

    pr = sub.add_parser(
        "run",
        help="run a grid and write its Parquet dataset",
        description="Run every case of a grid, on all cores when it gains from them, writing part files as "
        "batches finish, then one results.parquet (one row per case and location) and a comfort summary.",
    )
    pr.add_argument("grid", help=_GRID_HELP)
    pr.add_argument(
        "--out", "-o", default=None, metavar="DIR", help="output folder (default ./sweep-results/<grid file stem>/)"
    )
    pr.add_argument(
        "--jobs",
        "-j",
        type=int,
        default=None,
        help="worker processes, >= 1 or negative (-1 = every core) (default: every core, or this process alone "
        "when the cases would take under 3 s)",
    )
    pr.add_argument(
        "--batch-size",
        type=int,
        default=None,
        metavar="K",
        help="cases per task (default: about n/(8 jobs), 1 to 128, the last tasks smaller on several jobs)",
    )
    g = pr.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="run only the cases missing from DIR/parts")
    g.add_argument("--overwrite", action="store_true", help="delete earlier results in DIR first")
    pr.add_argument(
        "--retry-failed",
        action="store_true",
        help="with --resume (implied): also run again the cases that failed before (WorkerCrashed included)",
    )
    pr.add_argument(
        "--resume-other-grid",
        action="store_true",
        help="with --resume: accept a folder whose sweep was of another grid file",
    )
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
    prp = sub.add_parser(
        "report",
        help="figures and a summary page for a sweep's results",
        description="Draw, per study and bridge, each input's effect on the peak acceleration (the worst "
        "and the median over the other inputs) and the design charts, and write a Markdown page with the "
        "comfort summary against 100 in/s^2; --location names the place the summary answers for.",
    )
    prp.add_argument("results", help="a sweep output folder or its results.parquet")
    prp.add_argument("--out", "-o", default=None, metavar="DIR", help="default RESULTS/report/")
    prp.add_argument(
        "--location",
        default=None,
        metavar="PLACE",
        help="the place asked about: a location label ('span 2 midspan'), a name ('node 5') or x/L_b (0.5); "
        "the summary gives its answer",
    )
    pa = sub.add_parser(
        "assess",
        help="probabilities of exceeding the comfort criteria, quantiles and sensitivity (Monte Carlo)",
        description="From a Monte Carlo sweep's results: per bridge, the probability that a crossing exceeds "
        "each comfort criterion (with its interval), the distribution over the comfort bands, quantiles of the "
        "peaks, and the inputs ranked by their first-order Sobol' index; a Markdown page and figures with --out.",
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

    from .assess import assess_sweep, terminal_summary, write_assessment

    res = assess_sweep(a.results, by=a.by, criteria=a.criterion)
    if a.json:
        print(json.dumps(res.records(), indent=1))
    else:
        print(terminal_summary(res))
    if a.out:
        page = write_assessment(res, a.out)
        print(f"assessment: {page}", file=sys.stderr if a.json else sys.stdout)
    return 0


def _cmd_report(a) -> int:
    from bridgevib.io import DamagedFileError

    from .report import write_sweep_report
    from .storage import rebuild_hint

    try:
        page = write_sweep_report(a.results, a.out, a.location)
    except DamagedFileError as e:
        p = Path(a.results)
        raise DamagedFileError(e.path, e.reason, rebuild_hint(p if p.is_dir() else p.parent)) from None
    head = page.read_text().split("\n## ", 1)[0].splitlines()[1:]  # the summary, before the first section
    print("\n".join(line for line in head if line.strip()))
    print(f"report: {page}")
    return 0


def _cmd_list() -> int:
    from .grid import list_grids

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

    from .execution import check_run_options
    from .planning import make_plan
    from .storage import default_out_dir, format_seconds

    check_run_options(jobs=a.jobs, max_cases=a.max_cases, cli=True)
    if a.preview < 0:
        raise InputError("--preview", a.preview, "an integer >= 0")
    plan = make_plan(a.grid, builder=a.builder, max_cases=a.max_cases, progress=True)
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
                f"estimated run time: ~{format_seconds(est['serial_s'])} in this process, too short to gain from "
                f"workers (one case measured per engine: {per})"
            )
        else:
            print(
                f"estimated run time: ~{format_seconds(est['total_s'])} on {jobs} job(s) "
                f"({format_seconds(est['serial_s'])} serial; one case measured per engine: {per})"
            )
        for e, msg in est["sample_failed"].items():
            print(f"  note: the sampled {e} case failed: {msg}")
    print(f"output would go to {default_out_dir(plan)}")
    return 0


def _cmd_run(a) -> int:
    from .execution import check_run_options, run_plan
    from .planning import make_plan

    check_run_options(
        a.jobs, a.batch_size, a.max_cases, a.backend, a.scheduler, a.resume, a.overwrite, a.retry_failed, cli=True
    )
    from bridgevib.cli import first_run, notice_and_compile

    here = not (a.backend == "dask" and a.scheduler)  # a Dask cluster's workers compile their own
    with first_run(here) as warm:  # a first run: the step kernels compile while the plan validates the cases
        plan = make_plan(a.grid, builder=a.builder, max_cases=a.max_cases, progress=not a.quiet)
        if not a.quiet:
            eng = ", ".join(f"{n} {e}" for e, n in plan.engines.items())
            print(f"{plan.name}: {len(plan)} cases ({eng}), all validated.", file=sys.stderr)
        notice_and_compile([(e, "direct") for e in plan.engines], quiet=a.quiet, warm=warm, here=here)  # and compiling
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
        retry_failed=a.retry_failed,
        other_grid=a.resume_other_grid,
    )
    print(s.report())
    return EXIT_OK if s.ok else EXIT_FAILED


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split())


def main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    from bridgevib.io import DamagedFileError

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
    except (EnvironmentFault, DamagedFileError) as e:
        print(f"sweep: error: {_one_line(e)}", file=sys.stderr)
        return EXIT_ENVIRONMENT
    except (GridError, SweepError, BridgevibError) as e:
        print(f"sweep: error: {_one_line(e)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # e.g. `sweep plan GRID | head`
        with contextlib.suppress(Exception):
            sys.stdout = None
        return 0
    except OSError as e:  # the machine: a file that cannot be read or written
        where = f"{e.filename}: " if e.filename else ""
        print(f"sweep: error: {where}{e.strerror or _one_line(e)}", file=sys.stderr)
        return EXIT_ENVIRONMENT
    except KeyboardInterrupt as e:
        sig = e.signum if isinstance(e, SweepInterrupted) else 2
        name = e.name if isinstance(e, SweepInterrupted) else "SIGINT"
        again = "sweep run GRID --resume"
        if a.cmd == "run":
            again = f"sweep run {a.grid}" + (f" --out {a.out}" if a.out else "") + " --resume"
        print(
            f"sweep: interrupted by {name}; the workers are stopped and the finished batches kept "
            f"({again} finishes the sweep)",
            file=sys.stderr,
        )
        return 128 + sig


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
