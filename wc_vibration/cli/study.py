"""study and study-plot: cushions x occupants x excitations on Dask."""

from __future__ import annotations

import argparse
import sys

from ..exits import EXIT_INTERRUPTED
from .common import count_type
from .errors import CliError


def _study_best(table) -> list[str]:
    """One line per (set, occupant): the cushion with the lowest mean seat VDV that meets the deflection limit."""
    from ..offline.design_map import best_cushions

    lines = []
    for b in best_cushions(table):
        note = ""
        if b["at_limit"]:
            note = f"; held at the {1e3 * b['limit_m']:g} mm static deflection limit"
        elif b["on_edge"]:
            note = "; on the grid's edge: the best may lie outside it, widen the grid"
        excluded = f" ({b['excluded']} cushion(s) sink too far and were left out)" if b["excluded"] else ""
        lines.append(f"  {b['set']}, occupant {b['occupant']}: lowest mean seat VDV {b['seat_vdv']:.3f} m/s^1.75 "
                     f"with {b['cushion']} (c4 {b['damping']:.0f} N*s/m, k4 {b['stiffness']:.0f} N/m{note}){excluded}")
    return lines


def cmd_study(args: argparse.Namespace) -> int:
    import os
    import signal
    import threading

    from ..offline import results, study_file

    if args.scheduler and args.workers is not None:
        raise CliError("--scheduler uses the cluster's workers: give --scheduler or --workers, not both")
    spec = study_file.load(args.study)
    if args.force and args.resume:
        raise CliError("--force replaces the results, --resume goes on with them: give one")
    store = results.ResultStore(args.out, spec, args.resume, args.force)
    from ..offline import study  # the computation's libraries (scipy, Dask) once the arguments hold
    from ..offline.analysis import Progress
    bars: dict[int, Progress] = {}

    def progress(done: int, total: int, failed: int) -> None:
        bars.setdefault(total, Progress(total, f"{total} cases"))(done)

    print(f"study {spec.name}: {study_file.describe(spec)}")
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    stop = threading.Event()

    def on_sigint(signum, frame) -> None:  # Ctrl-C: raise in the main thread, and leave a flag the run checks
        stop.set()
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        if workers == 0 and not args.scheduler:
            print("running serially in this process (--workers 0)")
            summary = study.run(spec, store, study.run_serial, progress, stop)
        else:
            with study.dask_client(args.scheduler, workers) as client:
                n = study.check_workers(client, spec)
                where = (f"the Dask cluster at {args.scheduler}" if args.scheduler
                         else "a local Dask cluster on 127.0.0.1")
                print(f"running on {n} worker(s) of {where}")
                summary = study.run(spec, store, lambda tasks: study.run_on(client, tasks), progress, stop)
                if summary.interrupted:
                    study.quiet_dask()  # the cluster closes with tasks in flight: no lost-data tracebacks
    finally:
        signal.signal(signal.SIGINT, previous)
    print(f"{summary.total} cases: {summary.written} run now, {summary.skipped} already in {args.out}, "
          f"{summary.failed} failed; {summary.seconds:.1f} s")
    if summary.interrupted:
        print(f"interrupted: what finished is in {args.out}; the same command with --resume goes on", file=sys.stderr)
        return EXIT_INTERRUPTED
    for line in summary.errors[:10]:
        print(f"  failed: {line}")
    if len(summary.errors) > 10:
        print(f"  ... and {len(summary.errors) - 10} more (the 'error' column of {args.out})")
    table = results.read(args.out)
    for line in _study_best(table):
        print(line)
    if args.plot:
        _plot_study(table, args.plot)
    return 1 if summary.failed else 0


def _plot_study(table, out_dir: str) -> None:
    from ..plots.study import plot_study

    for path in plot_study(table, out_dir):
        print(f"wrote plot: {path}")


def cmd_study_plot(args: argparse.Namespace) -> int:
    from ..offline import results

    table = results.read(args.results)
    for line in _study_best(table):
        print(line)
    _plot_study(table, args.out)
    return 0


def add_parsers(sub) -> None:
    """Register this family's sub-commands."""
    st = sub.add_parser("study", help="cushions x occupants x excitations of a study file, on Dask (or serially)")
    st.add_argument("study", metavar="STUDY.yaml", help="study file (config/study.yaml is a commented example)")
    st.add_argument("--out", required=True, metavar="RESULTS.parquet",
                    help="results folder of Parquet part files (read with pyarrow.parquet.read_table)")
    st.add_argument("--scheduler", metavar="ADDRESS", help="an existing dask.distributed scheduler, "
                    "e.g. tcp://10.0.0.5:8786 (default: a local cluster on 127.0.0.1)")
    st.add_argument("--workers", type=count_type, metavar="N", help="local cluster worker processes (default: one per "
                    "core); 0 runs serially in this process")
    st.add_argument("--resume", action="store_true", help="go on with the cases not yet in --out (failed ones rerun)")
    st.add_argument("--force", action="store_true", help="replace the results already in --out (a corrected study)")
    st.add_argument("--plot", metavar="DIR", help="write the design maps and summaries into DIR")
    st.set_defaults(func=cmd_study)

    sp = sub.add_parser("study-plot", help="design maps and summaries of a study's results")
    sp.add_argument("results", metavar="RESULTS.parquet", help="results folder written by 'study'")
    sp.add_argument("--out", required=True, metavar="DIR", help="folder for the figures")
    sp.set_defaults(func=cmd_study_plot)
