"""report: one person's recording in; a page to hand over out (docs/report.md)."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from . import sources
from .common import catalog, chosen, cushion_set_option, library_option, occupant_of, positive_float
from .errors import CliError


def _settings(args: argparse.Namespace):
    from ..core import cushions
    from ..offline.report import Settings

    table = catalog(args)
    current = cushions.get(args.current, table) if args.current else None
    occupant = occupant_of(args)
    command = "wc-vibration " + " ".join(shlex.quote(str(a)) for a in getattr(args, "argv", ["report"]))
    return Settings(hours=args.hours, cushions=chosen(args, args.cushions), current=current, occupant=occupant,
                    point=args.point, command=command, cushion_set=args.cushion_set, placement=args.placement,
                    mtvv=args.mtvv)


def _one(args: argparse.Namespace, path: str, settings) -> dict:
    from ..offline import report

    if args.placement == "seat" and (args.seat_columns or args.seat_topic):
        raise CliError("--placement seat names where a single recording was; a seat pad beside the frame is given "
                       "with --seat-columns/--seat-topic (no --placement)")
    if args.frame_columns or args.frame_topic:
        frame, seat = sources.records(args, path, ("frame", "seat")) if (args.seat_columns or args.seat_topic) \
            else (*sources.records(args, path, ("frame",)), None)
    else:
        frame, = sources.records(args, path)
        seat = None
    data = report.ride(frame, seat, settings)
    if args.day:  # the user's day of several rides, this one among them or not: its own section
        import copy

        from .exposure import day_of, day_rows

        one = copy.copy(args)
        one.position, one.weighting, one.hours = "seat", None, None
        day, outs, parts = day_of(one, args.day)
        data["day"] = {"file": str(args.day), "figures": day, "parts": day_rows(day, outs, parts)}
        from ..core import daily

        data["day"]["described"] = daily.describe(day)
    return data


def _write(path: Path, text: str) -> None:
    from ..core.files import atomic_file

    try:
        with atomic_file(path) as tmp, open(tmp, "w", encoding="utf-8") as stream:
            stream.write(text)
    except OSError as err:
        raise CliError(f"{path}: cannot be written ({err.strerror or err})") from None


def cmd_report(args: argparse.Namespace) -> int:
    from ..offline import report
    from ..report import page as pages
    from .many import failure, expand

    paths, bad = expand(args.sources)
    out = Path(args.out) if args.out else None
    many = len(paths) + len(bad) > 1
    if out is None and not args.json:
        raise CliError("give --out FILE.html (one recording) or --out DIR (several), or --json")
    if many and out is not None and out.suffix.lower() in (".html", ".htm"):
        raise CliError(f"--out {out}: several recordings write a page each and an index: give a folder")
    if out is not None and not many and out.is_dir():
        raise CliError(f"--out {out}: a folder; one recording writes one page: give FILE.html")
    settings = _settings(args)
    if not many:
        if bad:
            raise CliError(f"{bad[0][0]}: {bad[0][1]}")
        data = _one(args, paths[0], settings)
        if args.json:
            print(json.dumps(report.public(data), indent=2))
        if out is not None:
            _write(out, pages.render(data, pages.figures(data)))
            print(f"wrote {out}", file=sys.stderr if args.json else sys.stdout)
        sources.flush()
        return 0
    results: list[tuple[str, dict | None, str | None]] = []
    failures = list(bad)
    done = []
    for k, path in enumerate(paths):
        try:
            data = _one(args, path, settings)
        except Exception as err:  # one recording's failure is its row; the others still get their pages
            from ..core.errors import InputError, WcVibrationError

            if not isinstance(err, (InputError, WcVibrationError, CliError, OSError)):
                raise
            failures.append(failure(path, err))
            results.append((path, None, failures[-1][1]))
            sources.PENDING.clear()
            continue
        page = f"{k + 1:02d}_{Path(path).stem or 'recording'}.html"
        results.append((page, data, None))
        done.append(data)
    for source, reason in bad:
        results.append((source, None, reason))
    if args.json:
        print(json.dumps([report.public(d) for d in done] + [{"source": s, "error": e} for s, e in failures], indent=2))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for page, data, _ in results:
            if data is not None:
                _write(out / page, pages.render(data, pages.figures(data)))
        _write(out / "index.html", pages.render_index(results, settings.command))
        print(f"wrote {out}/index.html and {len(done)} page(s)" + (f"; {len(failures)} failed:" if failures else ""),
              file=sys.stderr if args.json else sys.stdout)
    for source, reason in failures:
        print(f"  {source}: {reason}", file=sys.stderr if args.json else sys.stdout)
    sources.flush()
    return 1 if failures else 0


def add_parsers(sub) -> None:
    rp = sub.add_parser("report", help="a ride report to hand over: what was read, the measured exposure and each "
                        "cushion's predicted seat exposure, as one self-contained HTML page")
    rp.add_argument("sources", nargs="+", metavar="SOURCE", help="a recording of the frame (a phone or logger under "
                    "the chair), or a file with frame and seat-pad channels (--frame-columns/--seat-columns); "
                    "several: a page each and an index")
    sources.add_source_options(rp, ("", "frame", "seat"), input_type=True, what="acceleration")
    rp.add_argument("--cushions", nargs="+", default=["all"], help="preset or library names, or 'all' (default all)")
    rp.add_argument("--current", metavar="CUSHION", help="the cushion the ride was recorded on: every other "
                    "cushion's prediction goes through the excitation it implies (as compare --recorded-on)")
    rp.add_argument("--occupant-mass", type=positive_float, metavar="KG", help="the occupant's body mass [kg]: the "
                    "paper's body scaled to it (config/model.yaml's rule; default the paper's occupant)")
    rp.add_argument("--hours", type=positive_float, help="the daily exposure time [h] (default none: no daily "
                    "verdict, the times at this ride's level to the Directive's values instead)")
    rp.add_argument("--placement", choices=["unknown", "frame", "seat"], default="unknown",
                    help="where a single recording's sensor was: frame (under the cushion), seat (assessed as the seat, "
                    "and turned into the ground excitation through --current) or unknown (default: assumed at the "
                    "frame, and said)")
    rp.add_argument("--mtvv", choices=["linear", "exponential"], default="linear", help="the running r.m.s. of the "
                    "measured MTVV (default linear, 1 s; exponential: a meter's 1 s slow detector)")
    rp.add_argument("--day", metavar="FILE.yaml", help="the day of several rides (exposure --day's file): a section "
                    "of its own, combined as the Directive combines them")
    rp.add_argument("--out", metavar="FILE.html|DIR", help="the page to write (several recordings: a folder)")
    rp.add_argument("--json", action="store_true", help="print the report's figures as JSON")
    _point_options_only(rp)
    cushion_set_option(rp)
    library_option(rp)
    rp.set_defaults(func=cmd_report)


def _point_options_only(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--point", choices=["auto", "ground", "frame"], default="auto",
                        help="where the recording drives the model (default auto: a recorded acceleration drives "
                        "the frame)")
