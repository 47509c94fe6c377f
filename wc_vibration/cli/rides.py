"""Rides: profile (course bags and instrument files), analyze, exposure, compare."""

from __future__ import annotations

import argparse
import json

from . import sources
from .common import (catalog, chosen, cushion_set_option, day_label, library_option, occupant_of,
                     positive_float, print_table)
from .errors import CliError


def cmd_profile(args: argparse.Namespace) -> int:
    from ..core import cushions

    from pathlib import Path

    from ..core import profiles
    from ..offline.course_bag import write_profile_bag

    for kind, _ in args.export or []:
        if kind not in ("logger", "phone"):
            raise CliError(f"--export {kind!r}: valid: logger, phone")
    path = Path(args.course) if args.course else profiles.default_course_path()
    course = profiles.load_course(path).with_options(args.speed, args.rate, args.seed)
    profile = profiles.generate(course)
    table = catalog(args)
    cushion = cushions.get(args.cushion or cushions.default_preset(), table)
    if args.damping is not None or args.stiffness is not None:
        cushion = cushions.Cushion(name="custom", label=f"custom ({cushion.label} base)",
                                   damping=args.damping or cushion.damping, stiffness=args.stiffness or cushion.stiffness,
                                   mass=cushion.mass)
        cushion.parameters()  # the bounds, before anything is written
    person = occupant_of(args)
    ride = (f"course {course.name}, {course.length_m:g} m at {course.speed_m_s:g} m/s = {course.duration_s:.1f} s, "
            f"{course.rate_hz:g} Hz, seed {course.seed}; sensors on cushion {cushion.name} (c4 {cushion.damping:g} "
            f"N*s/m, k4 {cushion.stiffness:g} N/m)"
            + ("" if person is None else f", occupant {person.body_mass_kg:g} kg (the paper's body scaled)"))
    if not args.out and not args.export:
        raise CliError("give --out BAG, --export logger|phone FILE, or both")
    if args.out:
        counts = write_profile_bag(profile, args.out, args.storage, path.read_text(encoding="utf-8"), cushion,
                                   _body(args))
        print(f"wrote {args.out} ({args.storage}): {ride}")
        for topic, n in counts.items():
            print(f"  {topic}: {n} messages")
    for kind, file in args.export or []:
        from ..offline import course_files as export

        rows = export.write(kind, profile, file, cushion, _body(args))
        print(f"wrote {file} ({kind} export, {rows} rows): {ride}")
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..offline import analysis, comparison

    names = chosen(args, [args.cushion])
    recorded, = sources.records(args, args.source)
    how = comparison.drive(recorded, args.point, recorded.input_type, _recorded_on(args), placement=args.placement)
    exc, kind, point = how.excitation, how.input_type, how.point
    from contextlib import nullcontext

    from ..core.files import atomic_path

    out = Path(args.out) if args.out else None
    rows, predicted = [], None
    # --out is written under a hidden name and moved into place when complete: an interrupted or failed run
    # leaves nothing behind (and a rerun is not blocked by a half-filled folder)
    with atomic_path(out) if out is not None else nullcontext() as target:
        if target is not None:
            target.mkdir()
        for cushion in names:
            name = cushion.name
            segments, accel, restarts = analysis.integrate(exc, cushion, point, kind)
            summary = analysis.summarize(cushion, segments, exc.stamps_ns, accel)
            summary.update(comparison.iso_summary(exc, cushion, point, kind, args.hours))
            summary.update(point=point, recorded_on=how.recorded_on)
            summary["gap_restarts"] = restarts
            summary["rejected"] = dict(exc.rejected)
            if target is not None:
                bar = analysis.Progress(exc.stamps_ns.size, f"{name}: writing", force=args.progress)
                analysis.write_outputs_bag(target / f"{name}_outputs", segments, exc.stamps_ns, accel, args.storage,
                                           bar)
                from ..plots.model import plot_analysis

                plot_analysis(target / f"{name}.png", cushion, segments, exc, accel, summary)
            rows.append(summary)
        if rows and rows[0].get("seat_a_w") is not None:  # each cushion's interval and group (offline/predictions.py)
            args.input_type = recorded.input_type
            predicted = _predict(args, recorded, names)
            by_name = {r["cushion"]: r for r in predicted["rows"]}
            for r in rows:
                p = by_name[r["cushion"]]
                r.update(seat_vdv_ci=p["seat_vdv_ci"], seat_a_w_ci=p["seat_a_w_ci"], rank_group=p["rank_group"],
                         outside_validated_band=p["outside_validated_band"], cushion_set=args.cushion_set)
        if target is not None:
            analysis.write_csv(target / "summary.csv", rows)
    measured = _measured_triaxial(recorded, args.hours, point if how.recorded_on is None else "frame")
    if args.json:
        print(json.dumps([{**{k: v for k, v in r.items() if k != "estimate"}, "measured_triaxial": measured,
                           "drive_notes": list(how.notes)} for r in rows], indent=2))
        return 0
    print(f"{exc.source} ({kind} at {point}): {exc.stamps_ns.size} samples"
          + (f", dropped {dict(exc.rejected)}" if exc.rejected else ""))
    print("\n".join(sources.notes(recorded)))
    print("\n".join(f"  {line}" for line in how.notes))
    fmt = lambda v, f: "n/a" if v is None else format(v, f)  # noqa: E731
    table = [{**r, "est_f": fmt(r["est_f_res_hz"], ".2f"), "est_t": fmt(r["est_t_peak"], ".3f")} for r in rows]
    print_table(table, [("cushion", "cushion", "s"), ("seat rms", "seat_rms", ".3f"),
                         ("seat peak", "seat_peak", ".2f"), ("head rms", "head_rms", ".3f"),
                         ("head peak", "head_peak", ".2f"), ("est f_res [Hz]", "est_f", "s"),
                         ("est T_peak", "est_t", "s"), ("model f_res", "model_f_res_hz", ".2f"),
                         ("model T_peak", "model_t_peak", ".3f")])
    print("accelerations in m/s^2 (absolute, vertical)")
    if rows and rows[0].get("seat_a_w") is not None:
        print(f"ISO 2631-1 (Wk; health guidance: {day_label(args.hours)}):")
        print_table([{**r, "interval": f"{r['seat_vdv_ci'][0]:.2f}-{r['seat_vdv_ci'][1]:.2f}",
                      "group": "-" if r["rank_group"] is None else str(r["rank_group"])} for r in rows],
                    [("cushion", "cushion", "s"), ("group", "group", "s"), ("seat a_w", "seat_a_w", ".3f"),
                            ("seat MTVV", "seat_mtvv", ".3f"), ("seat VDV", "seat_vdv", ".2f"),
                            ("interval", "interval", "s"),
                            ("crest", "seat_crest_factor", ".2f"), ("head a_w", "head_a_w", ".3f"),
                            ("head VDV", "head_vdv", ".2f")])
        for r in rows:
            print(f"  {r['cushion']}: " + (r["assessment_note"] or r["seat_comfort"] + (
                f"; {r['health_zone']}" if r["health_zone"] else "")))
        if predicted is not None:
            from ..offline.predictions import describe

            print("\n".join(f"  {line}" for line in describe(predicted)))
    elif rows:
        print(f"ISO 2631-1 figures not computed: {rows[0]['exposure_note']}")
    _print_measured(measured, point if how.recorded_on is None else "frame")
    if out is not None:
        print(f"wrote {out}/summary.csv, {out}/<cushion>.png and {out}/<cushion>_outputs/ (bags)")
    return 0


def _measured_triaxial(exc, hours: float, point: str) -> dict | None:
    """The ISO 2631-1 figures of a measured tri-axial input (a sensor's readings aligned to gravity; seat
    weightings), which the vertical model takes only the z of; None for other records. A sensor on the frame
    measures the seat base, no support of the body: weighted figures without a band or zone."""
    from ..core import triaxial

    if exc.axes is None or exc.tilt_deg is None:
        return None
    return triaxial.exposure(exc.axes, exc.rate_hz, "seat", hours, exc.pieces(), at_support=point != "frame")


def _print_measured(three: dict | None, point: str) -> None:
    if three is None:
        return
    a = three["axes"]
    what = "measured seat base (frame), three axes" if point == "frame" else "measured input, three axes"
    line = ", ".join(f"{axis} a_w {a[axis]['a_w']:.3f} VDV {a[axis]['vdv']:.2f}" for axis in "xyz")
    print(f"{what} (seat weightings Wd, Wd, Wk): {line}; a_v {three['vector_sum']['a_v']:.3f}"
          + (f"; health on axis {three['health']['axis']}: {three['health']['zone']}" if "health" in three else ""))
    if point == "frame":
        print("  the seat base is weighted as the seat for SEAT %; it is no support of the body: no comfort band or "
              "health zone")
    print("  the model is vertical: it takes z alone, and its seat and head figures above are vertical only")


def _comparison_excitation(args: argparse.Namespace):
    from pathlib import Path

    from ..offline import comparison
    from ..core import profiles

    if args.source:
        if args.course:
            raise CliError("give a SOURCE or --course, not both")
        exc, = sources.records(args, args.source)
        args.input_type = exc.input_type
        return exc, exc.source
    path = Path(args.course) if args.course else profiles.default_course_path()
    course = profiles.load_course(path)
    args.input_type = "accel"
    return comparison.course_excitation(course), f"course {course.name} ({path.name})"


def _recorded_on(args: argparse.Namespace):
    """The cushion of ``--recorded-on`` (presets and libraries), or None."""
    from ..core import cushions

    name = getattr(args, "recorded_on", None)
    return None if name is None else cushions.get(name, catalog(args))


def cmd_compare(args: argparse.Namespace) -> int:
    names = chosen(args, args.cushions)
    args.source = None
    if args.sources:
        from .many import compare_table, expand

        paths, bad = expand(args.sources)
        if bad or len(paths) != 1 or args.csv:
            if args.plot or args.course:
                raise CliError("--plot and --course take one source; several are compared as a table")
            return compare_table(args, paths, bad, lambda path: _compare_rows(args, path, names))
        args.source = paths[0]
    recorded, source = _comparison_excitation(args)
    result = _predict(args, recorded, names)
    rows = result["rows"]
    if args.plot:
        from ..plots.comparison import plot_comparison

        by_name = {c.name: c for c in names}
        driven = (f"ground from the frame, recorded on {result['recorded_on']}" if result["recorded_on"]
                  else f"{args.input_type} at the {result['point']}")
        plot_comparison([{**r, "cushion_object": by_name[r["cushion"]], "model_overrides": _body(args)} for r in rows],
                        args.plot, f"{source}, input {driven}; ISO 2631-1 Wk weighting (exact); "
                        f"health guidance: {day_label(args.hours)}; {args.cushion_set} cushion set")
    measured = _measured_triaxial(recorded, args.hours, "seat" if args.placement == "seat" else
                                  result["point"] if result["recorded_on"] is None else "frame")
    if args.json:
        print(json.dumps([{**{k: v for k, v in r.items() if k not in ("seat", "head")}, "point": result["point"],
                           "recorded_on": result["recorded_on"], "drive_notes": result["notes"],
                           "band": result["band"], "uncertainty": result["uncertainty"],
                           "measured_triaxial": measured} for r in rows], indent=2))
        return 0
    print(f"{source}: {recorded.stamps_ns.size} samples; every cushion on the same excitation, ranked by seat VDV")
    if recorded.notes:
        print("\n".join(sources.notes(recorded)))
    print("\n".join(f"  {line}" for line in result["notes"]))
    print_predictions(result)
    from ..core.daily import said_hours

    for r in rows:
        verdict = (f"; health guidance ({day_label(args.hours)}): {r['health_zone']}" if r["health_zone"] else
                   f"; the VDV action value after {said_hours(r['time_to_vdv_eav_h'])} a day at this level")
        print(f"  {r['cushion']}: " + (r["assessment_note"] or r["comfort"] + verdict))
    _print_measured(measured, "seat" if args.placement == "seat" else
                    result["point"] if result["recorded_on"] is None else "frame")
    if args.plot:
        print(f"wrote plot: {args.plot}")
    return 0


def _compare_rows(args: argparse.Namespace, path: str, names) -> list[dict]:
    """The ranked rows of every cushion on the recording at ``path`` (as ``compare SOURCE`` prints them)."""
    recorded, = sources.records(args, path)
    args.input_type = recorded.input_type
    result = _predict(args, recorded, names)
    driven = f"ground (recorded on {result['recorded_on']})" if result["recorded_on"] else result["point"]
    return [{**r, "driven_at": driven, "band": result["band"]} for r in result["rows"]]


def _body(args: argparse.Namespace) -> dict | None:
    person = occupant_of(args)
    return None if person is None else (person.overrides() or None)


def _predict(args: argparse.Namespace, recorded, names) -> dict:
    """:func:`~wc_vibration.offline.predictions.predict` as the options ask."""
    from ..offline import predictions

    return predictions.predict(recorded, names, args.point, args.input_type, args.hours,
                               recorded_on=_recorded_on(args), occupant=occupant_of(args),
                               cushion_set=args.cushion_set, placement=getattr(args, "placement", "unknown"))


def print_predictions(result: dict) -> None:
    """The ranked table of :func:`_predict` with each row's interval and rank group, and what they span."""
    from ..offline.predictions import describe

    rows = result["rows"]
    shown = [{**r, "vdv_ci": f"{r['seat_vdv_ci'][0]:.2f}-{r['seat_vdv_ci'][1]:.2f}",
              "group_s": "-" if r["rank_group"] is None else str(r["rank_group"]),
              "t4": "-" if r["table4"] is None else f"{r['table4']['measured']['f_res_hz']:.2f} / "
                                                    f"{r['table4']['measured']['t_peak']:.2f}"} for r in rows]
    print_table(shown, [("cushion", "cushion", "s"), ("group", "group_s", "s"), ("seat VDV", "seat_vdv", ".2f"),
                        ("interval", "vdv_ci", "s"), ("seat a_w", "seat_a_w", ".3f"), ("head a_w", "head_a_w", ".3f"),
                        ("SEAT %", "seat_percent", ".1f"), ("model f_res", "f_res_hz", ".2f"),
                        ("model T_peak", "t_peak", ".3f"), ("Table 4 measured f/T", "t4", "s")])
    print("a_w in m/s^2 and VDV in m/s^1.75, weighted Wk; SEAT % = seat a_w / seat-base (frame) a_w")
    for line in describe(result):
        print(f"  {line}")


def _point_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--point", choices=["auto", "ground", "frame"], default="auto",
                        help="where the input acts (default auto, by the source: a recorded acceleration drives the "
                        "frame; a displacement, a course or a topic stamped in frame 'ground' the tire contacts)")
    parser.add_argument("--placement", choices=["unknown", "frame", "seat"], default="unknown",
                        help="where the sensor was: frame (under the cushion), seat (a seat pad: turned into the ground "
                        "excitation through --recorded-on) or unknown (default: assumed by the source, and said)")
    parser.add_argument("--recorded-on", metavar="CUSHION",
                        help="the cushion a frame recording was made on: every cushion is then driven at the ground "
                        "with the tire-contact excitation that this cushion's frame response implies")


def add_parsers(sub) -> None:
    """Register this family's sub-commands."""
    pr = sub.add_parser("profile", help="generate a WRC-like course: a rosbag2 bag and/or instrument files")
    pr.add_argument("--out", metavar="BAG", help="bag to write (must not exist)")
    pr.add_argument("--export", nargs=2, action="append", metavar=("logger|phone", "FILE"),
                    help="also write the ride as an instrument would (logger: frame and seat-pad tri-axial in g, "
                    "ms epoch clock; phone: frame only, ns clock jittered +-20 %%, m/s^2); repeatable")
    pr.add_argument("--course", metavar="FILE", help="course YAML (default: the shipped config/course.yaml)")
    pr.add_argument("--speed", type=positive_float, help="propulsion speed [m/s] (default: the course's, 1.0)")
    pr.add_argument("--rate", type=positive_float, help="sampling rate [Hz] (default: the course's, 1000)")
    pr.add_argument("--seed", type=int, help="random seed (default: the course's)")
    pr.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap", help="storage (default mcap)")
    pr.add_argument("--cushion", help="cushion the frame and seat IMUs ride on (default: the config default)")
    pr.add_argument("--occupant-mass", type=positive_float, metavar="KG", help="the occupant's body mass [kg] the "
                    "frame and seat sensors ride with (the paper's body scaled; default the paper's occupant)")
    pr.add_argument("--damping", type=positive_float, help="a custom cushion's c4 [N*s/m] (on --cushion's base)")
    pr.add_argument("--stiffness", type=positive_float, help="a custom cushion's k4 [N/m] (on --cushion's base)")
    library_option(pr)
    pr.set_defaults(func=cmd_profile)

    an = sub.add_parser("analyze", help="run the model over a recorded excitation offline, per cushion")
    an.add_argument("source", metavar="SOURCE", help="bag (directory, .mcap, .db3) or text file (CSV, TSV, ...)")
    sources.add_source_options(an)
    _point_options(an)
    an.add_argument("--cushion", default="all", help="preset name or 'all' (default all)")
    an.add_argument("--out", metavar="DIR", help="write per-cushion output bags, summary.csv and plots here")
    an.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap", help="storage of output bags")
    an.add_argument("--hours", type=positive_float, help="the daily exposure time [h] for the ISO 2631-1 "
                    "health guidance zone (default none: no daily verdict)")
    cushion_set_option(an)
    an.add_argument("--json", action="store_true", help="print JSON")
    an.add_argument("--progress", action="store_true", help="show the progress bar even when not a terminal")
    library_option(an)
    an.set_defaults(func=cmd_analyze)


    co = sub.add_parser("compare", help="all cushions on one excitation, ranked by ISO 2631-1 seat VDV")
    co.add_argument("sources", nargs="*", metavar="SOURCE", help="recording or bag with the excitation (default: the "
                    "default course); several (files, folders, globs): a table, a row per source and cushion")
    sources.add_source_options(co)
    _point_options(co)
    co.add_argument("--course", metavar="FILE", help="course YAML to generate instead of a bag")
    co.add_argument("--cushions", nargs="+", default=["all"], help="preset names or 'all' (default all)")
    co.add_argument("--hours", type=positive_float, help="the daily exposure time [h] (default none: no daily "
                    "verdict, the times at each cushion's level to the Directive's values instead)")
    co.add_argument("--occupant-mass", type=positive_float, metavar="KG", help="the occupant's body mass [kg]: the "
                    "paper's body scaled to it (default the paper's occupant, with the population range in the "
                    "intervals)")
    cushion_set_option(co)
    co.add_argument("--json", action="store_true", help="print JSON")
    co.add_argument("--plot", metavar="FILE.png", help="write the ranking and T_seat curves (one source)")
    co.add_argument("--csv", metavar="FILE", help="several sources: write their table (a row per source and cushion)")
    library_option(co)
    co.set_defaults(func=cmd_compare)
