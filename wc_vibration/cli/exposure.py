"""exposure: the ISO 2631-1 figures of a recording, and the day they make (Directive 2002/44/EC)."""

from __future__ import annotations

import argparse
import json

from . import sources
from .common import positive_float, print_table
from .errors import CliError


def _exposure(args: argparse.Namespace, path: str):
    """The ISO 2631-1 figures of one source: (the ``--json`` dict, the :class:`~wc_vibration.offline.assessment.
    Assessment` it is made of); InputError or CliError where it cannot be read or assessed."""
    from ..core import exposure as ex
    from ..offline.assessment import assess

    record, = sources.records(args, path)
    fs = record.rate_hz
    values = record.values
    duration = values.size / fs
    if duration < ex.MIN_RECORD_S:
        raise CliError(f"{path}: a record of {duration:.3g} s ({values.size} samples at {fs:g} Hz) is shorter than "
                       f"the {ex.MIN_RECORD_S:g} s running r.m.s. window every ISO 2631-1 figure here needs")
    a = assess(record, args.position, args.hours, args.weighting, mtvv=args.mtvv)
    e, k, note, three, seat = a.metrics, a.k, a.note, a.three, args.position == "seat"
    out = {"source": str(path), "signal": record.source, "rate_hz": fs, **e.to_dict(), "position": args.position,
           "k": k, "k_a_w": k * e.a_w, "comfort": None if note else ex.comfort_band(k * e.a_w),
           "record": {"notes": record.notes, "warnings": record.warnings, "tilt_deg": record.tilt_deg}}
    if note or not seat:
        out.update(health_zone=None, daily_vdv=None, notes={"comfort": note, "health_zone": note if seat else
                                                            no_health(args.position)})
    if three is not None:
        out.update({k_: three[k_] for k_ in ("position", "axes", "vector_sum")},
                   health=three.get("health"), vector_sum_health=three.get("vector_sum_health"))
    out["record"]["checks"] = a.checks
    out["daily"] = a.day
    if a.day is not None:
        out.update({key: a.day[key] for key in ("a8", "vdv_day", "exposure_points", "health_axis", "time_to_eav_h",
                                                 "time_to_elv_h", "time_to_vdv_eav_h", "time_to_vdv_elv_h")})
    return out, a


def no_health(position: str) -> str:
    """Why a position other than the seat has no health guidance."""
    return f"none: ISO 2631-1 gives health guidance for the seat surface only, not the {position}"


#: What a part of a day file may hold beside ``source`` and ``hours``: the source options, by their names.
PART_OPTIONS = ("topic", "columns", "input_type", "time", "time_unit", "accel_unit", "resample", "rate", "forward",
                "vertical", "scale", "sheet", "start", "end")


def _day(args: argparse.Namespace) -> int:
    """``exposure --day FILE.yaml``: each part's figures, and the day they make (core/daily.py)."""
    day, outs, parts = day_of(args, args.day)
    if args.json:
        print(json.dumps({"day": day, "parts": outs}, indent=2))
        return 0
    print(f"a day of {len(parts)} part(s) ({args.day}): A(8) by energy, VDV by the fourth power, per axis, then the "
          "highest axis (Directive 2002/44/EC, as the HSE calculator combines them)")
    print_table(day_rows(day, outs, parts), [("part", "part", "d"), ("source", "source", "s"), ("hours", "hours", "g"),
                                            ("recorded [s]", "duration", ".1f"),
                                            (f"k a_w {day['health_axis']}", "k_a_w", ".3f"),
                                            (f"k VDV {day['vdv_axis']}", "k_vdv", ".3f")])
    from ..core import daily

    for line in daily.describe(day):
        print(f"  {line}")
    return 0


def day_rows(day: dict, outs: list[dict], parts: list[dict]) -> list[dict]:
    """A row per part of a day: its source, hours, span and its k a_w and k VDV on the day's axes."""
    return [{"part": i + 1, "source": o["signal"], "hours": p["hours"], "k_a_w": p["axes"][day["health_axis"]][0],
             "k_vdv": p["axes"][day["vdv_axis"]][1], "duration": p["duration_s"]}
            for i, (o, p) in enumerate(zip(outs, parts))]


def day_of(args: argparse.Namespace, file: str) -> tuple[dict, list[dict], list[dict]]:
    """The day of a day file (``parts: [{source, hours, ...source options}]``): the combined figures
    (:func:`~wc_vibration.core.daily.day`), each part's exposure figures and the parts as combined; CliError
    naming the file and the part for anything wrong."""
    import copy
    from pathlib import Path

    from ..core import daily, fields
    from ..core.config import read_mapping
    from ..core.errors import ConfigError

    where = Path(file)
    raw = read_mapping(where, ConfigError, f"day file {where}")
    unknown = sorted(set(raw) - {"parts"})
    if unknown or not isinstance(raw.get("parts"), list) or not raw["parts"]:
        raise CliError(f"{where}: a day file holds 'parts', a list of {{source, hours, ...}}"
                       + (f" (unknown key {unknown[0]!r})" if unknown else ""))
    outs, parts = [], []
    for i, part in enumerate(raw["parts"]):
        place = f"{where}: parts[{i}]"
        if not isinstance(part, dict) or "source" not in part or "hours" not in part:
            raise CliError(f"{place}: needs source and hours")
        fields.known_keys(part, ("source", "hours", *PART_OPTIONS), place, CliError)
        hours = fields.number(part["hours"], f"{place}: hours", low=0.0, error=CliError)
        one = copy.copy(args)
        one.hours = hours
        for key in PART_OPTIONS:
            if key in part:
                value = part[key]
                setattr(one, key, float(value) if key in ("start", "end") else str(value))
        source = Path(str(part["source"])).expanduser()
        source = source if source.is_absolute() else where.resolve().parent / source
        try:
            out, assessed = _exposure(one, str(source))
        except CliError as err:
            raise CliError(f"{place}: {err}") from None
        if out["daily"] is None:
            raise CliError(f"{place}: a day is assessed at the seat (--position seat, Wk)")
        outs.append(out)
        parts.append({"axes": assessed.health_axes, "duration_s": assessed.metrics.duration_s, "hours": hours})
    if len({tuple(p["axes"]) for p in parts}) > 1:
        raise CliError(f"{where}: every part must be tri-axial, or every part vertical only, to be combined per axis")
    return daily.day(parts, f"the parts' hours in {where.name}"), outs, parts


def cmd_exposure(args: argparse.Namespace) -> int:
    from .many import expand, exposure_table

    if args.day:
        if args.files:
            raise CliError("give SOURCE files or --day FILE.yaml (whose parts name their sources), not both")
        return _day(args)
    if not args.files:
        raise CliError("give a SOURCE (a recording, several, or a folder) or --day FILE.yaml")
    paths, bad = expand(args.files)
    if bad or len(paths) != 1 or args.csv:
        if args.plot:
            raise CliError("--plot draws one record: give one source")
        return exposure_table(args, paths, bad, _exposure)
    out, assessed = _exposure(args, paths[0])
    record, e, three, note, k = assessed.record, assessed.metrics, assessed.three, assessed.note, assessed.k
    fs, values, name = record.rate_hz, record.values, record.source
    if args.plot:
        if three is None:
            raise CliError("--plot draws the three axes of a tri-axial record; this one has one channel")
        from ..plots.triaxial import plot_triaxial

        plot_triaxial(args.plot, assessed.weighted_axes, fs, three, args.hours, f"{args.position}", provenance=record)
    seat = args.position == "seat"
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    comfort = note or out["comfort"]
    zone = e.health_zone
    print(f"{name}: {values.size} samples at {fs:g} Hz ({e.duration_s:.1f} s), weighting {e.weighting.upper()}"
          + (f", k {k:g} ({args.position})" if k != 1.0 else ""))
    print("\n".join(sources.notes(record)))
    lines = [("a_w (weighted r.m.s.)", f"{e.a_w:.3f} m/s^2"),
             (f"MTVV (max running r.m.s., {e.mtvv_method} 1 s)", f"{e.mtvv:.3f} m/s^2"),
             ("VDV", f"{e.vdv:.3f} m/s^1.75"), ("crest factor", f"{e.crest_factor:.2f}"),
             ("eVDV (1.4 a_w T^1/4)", f"{e.evdv:.3f} m/s^1.75"),
             ("MTVV / a_w, VDV / (a_w T^1/4)", f"{e.mtvv_ratio:.2f} (limit 1.5), {e.vdv_ratio:.2f} (limit 1.75)"),
             ("r.m.s. method sufficient", "yes" if e.rms_sufficient else "no: use VDV / MTVV (ISO 2631-1 6.3.3)")]
    if k != 1.0:
        lines.append((f"k a_w (k {k:g} at the {args.position})", f"{k * e.a_w:.3f} m/s^2"))
    lines.append((f"comfort (Annex C{', on k a_w' if k != 1.0 else ''})", comfort))
    if not seat:
        lines.append(("health guidance (Annex B)", no_health(args.position)))
    elif args.hours is None:
        lines.append(("health guidance zone (Annex B)", "none: no daily exposure time given (--hours H)"))
    else:
        lines.append((f"health guidance zone, {args.hours:g} h/day (Annex B)", note or
                      f"{zone['zone']} (r.m.s. rule: {zone['rms_rule']}, {zone['rms_limits'][0]:.2f}-"
                      f"{zone['rms_limits'][1]:.2f} m/s^2; VDV rule: {zone['vdv_rule']}, daily VDV {zone['daily_vdv']:.1f})"))
    width = max(len(k_) for k_, _ in lines)
    if three is not None:
        print(f"vertical channel ({e.weighting.upper()}{f', k {k:g}' if k != 1.0 else ''}):")
    for key, value in lines:
        print(f"  {key.ljust(width)}  {value}")
    if three is not None:
        _print_triaxial(three, args.hours)
    _print_daily(out)
    if args.plot:
        print(f"wrote plot: {args.plot}")
    return 0


def _print_daily(out: dict) -> None:
    from ..core import daily

    for line in out["record"]["checks"]:
        print(f"  check: {line}")
    if out["daily"] is not None:
        print("daily exposure (Directive 2002/44/EC; A(8) on the highest k a_w axis, ISO 2631-1 7.2.3):")
        for line in daily.describe(out["daily"]):
            print(f"  {line}")


def _print_triaxial(three: dict, hours: float) -> None:
    """The per-axis table and the totals of a tri-axial assessment (x fore-aft, y lateral, z vertical)."""
    rows = [{"axis": axis, **a, "k_h": "-" if a["k_health"] is None else f"{a['k_health']:g}",
             "k_c": f"{a['k_comfort']:g}", "w": a["weighting"].upper()} for axis, a in three["axes"].items()]
    print(f"three axes at the {three['position']} (ISO 2631-1; x fore-aft, y lateral, z vertical, aligned to gravity):")
    print_table(rows, [("axis", "axis", "s"), ("weighting", "w", "s"), ("k health", "k_h", "s"),
                       ("k comfort", "k_c", "s"), ("a_w", "a_w", ".3f"), ("VDV", "vdv", ".3f"), ("MTVV", "mtvv", ".3f"),
                       ("crest", "crest_factor", ".2f"), ("peak", "peak", ".2f")])
    total = three["vector_sum"]
    print(f"  point vibration total value a_v = sqrt(sum (k a_w)^2): {total['a_v']:.3f} m/s^2; total VDV "
          f"(sum (k VDV)^4)^1/4: {total['vdv']:.3f} m/s^1.75")
    print(f"  comfort on a_v (Annex C): {three['note'] or total['comfort']}")
    health = three.get("health")
    if health is None:
        why = three["note"] or (f"ISO 2631-1 gives health factors for the seat surface only, not the "
                                f"{three['position']}" if three["position"] != "seat" else "no daily exposure time "
                                "given (--hours H)")
        print(f"  health guidance: {why}")
        return
    print(f"  health guidance ({hours:g} h/day, Annex B) on the dominant axis {health['axis']}: k a_w "
          f"{health['k_a_w']:.3f} m/s^2, k VDV {health['k_vdv']:.3f}: {health['zone']}")
    both = three.get("vector_sum_health")
    if both is not None:
        from ..core.triaxial import comparable_fraction

        print(f"  {', '.join(health['comparable'])} comparable (>= {100 * comparable_fraction():.0f} % of it): on the vector sum of "
              f"the k-weighted axes, a_v {both['a_v']:.3f} m/s^2, VDV {both['vdv']:.3f}: {both['zone']}")


def add_parsers(sub) -> None:
    """Register this family's sub-commands."""
    ex = sub.add_parser("exposure", help="ISO 2631-1 figures of an acceleration record (text file or bag topic)")
    ex.add_argument("files", nargs="*", metavar="SOURCE", help="a recording (a logger's, meter's or phone's file, an "
                    "app's export folder or zip, TDMS, WAV, Excel) or a bag with --topic; several (files, folders of "
                    "them, globs): one table, a row each")
    sources.add_source_options(ex, what="acceleration")
    ex.add_argument("--column", dest="columns", help="alias of --columns for one channel")
    ex.add_argument("--position", choices=["seat", "back", "feet"], default="seat",
                    help="where a tri-axial sensor measured (its weightings and k factors; default seat)")
    ex.add_argument("--plot", metavar="FILE.png", help="a tri-axial record's figure: weighted axes, running r.m.s. "
                    "and MTVV, k a_w and k VDV per axis beside the vector sum, the Annex B chart")
    ex.add_argument("--weighting", choices=["wk", "wd", "wc", "wb"], help="weighting of the vertical channel "
                    "(default the position's: Wk at the seat and the feet, Wd at the backrest, with its k)")
    ex.add_argument("--hours", type=positive_float, help="the daily exposure time [h]: the health zone, A(8) and "
                    "the day's VDV (default none: no daily verdict, the times at this level to each value instead)")
    ex.add_argument("--day", metavar="FILE.yaml", help="a day of several rides: parts [{source, hours, and any "
                    "source option}], combined as the Directive combines them (docs/exposure.md)")
    ex.add_argument("--mtvv", choices=["linear", "exponential"], default="linear", help="the running r.m.s. of the "
                    "MTVV: linear over the last second (default, ISO 2631-1 eq. 2) or exponential, 1 s (eq. 3, a "
                    "meter's slow detector)")
    ex.add_argument("--json", action="store_true", help="print JSON (several sources: a list)")
    ex.add_argument("--csv", metavar="FILE", help="write the table of the sources (one row each) as CSV")
    ex.set_defaults(func=cmd_exposure)
