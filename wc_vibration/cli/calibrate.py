"""calibrate: a cushion (or any model value) fitted to a measured transmissibility."""

from __future__ import annotations

import argparse
import json

import numpy as np

from . import sources
from .common import (catalog, fraction, library_option, nonnegative_float, occupant_of, positive_float,
                     unit_interval)
from .errors import CliError


def _fit_names(text: str) -> list[str]:
    from ..core import calibration as cal

    names = [n.strip() for n in text.split(",") if n.strip()]
    for name in names:
        cal.symbol(name)  # CalibrationError lists the valid names
    return names


def _print_fit(result, start_label: str) -> None:
    from ..core import calibration as cal

    if "method" in result.extra:
        print(f"start: {start_label}; band {result.band_hz[0]:g}-{result.band_hz[1]:g} Hz, fitted to the records: "
              f"{result.bins} DFT bins of the frame-driven model against the seat (no Welch resolution bias)")
    else:
        print(f"start: {start_label}; band {result.band_hz[0]:g}-{result.band_hz[1]:g} Hz, {result.bins} bins with "
              f"coherence >= {result.min_coherence:g}")
    if result.extra.get("model_adequate") is False:
        print("  (the model is not adequate, below: these values and intervals are this fit's, not the cushion's)")
    print(f"  {'parameter':<10} {'start':>12} {'fitted':>12} {'95 % interval':>27}  identifiable")
    for name, value in result.fitted.items():
        low, high = result.ci95[name]
        sym = cal.symbol(name)
        note = "yes" if result.identifiable[name] else f"no: {result.notes[name]}"
        print(f"  {name:<10} {result.start_params[sym]:12.5g} {value:12.5g} {low:12.5g} - {high:<12.5g}  "
              f"{note}   [{cal.unit(name)}]")
    names = list(result.fitted)
    if len(names) > 1:
        pairs = [f"{names[i]}/{names[j]} {result.correlation[i][j]:+.3f}"
                 for i in range(len(names)) for j in range(i + 1, len(names))]
        print("  correlation: " + ", ".join(pairs))
    print(f"Deviation from the Welch curve: {result.deviation_percent_before:.2f} % (start) -> "
          f"{result.deviation_percent_after:.2f} % (fitted); 100 sqrt(sum w (T_model - T_meas)^2 / sum w T_meas^2), "
          "w = coherence")
    measured = ("n/a" if result.measured_peak is None else
                f"f_res {result.measured_peak[0]:.2f} Hz, T_peak {result.measured_peak[1]:.3f}")
    print(f"peak: measured {measured}; fitted model f_res {result.f_res_hz:.2f} Hz, T_peak {result.t_peak:.3f}")
    check = result.extra.get("adequacy")
    if check is not None and result.extra.get("model_adequate") is None:
        print(f"model adequate: not tested ({check['reason']})")
    elif check is not None:
        verdict = result.extra["model_adequate"]
        print(f"model adequate: {'yes' if verdict else 'no'} (residual / noise {check['statistic']:.3f}, limit "
              f"{check['limit']:.3f}; noise by the {check['noise']})")
        if not verdict:
            print(f"  {check['reason']}")
    held = result.extra.get("held_out")
    if held is not None:
        if "error" in held:
            print(f"held-out check: none ({held['error']})")
        else:
            print(f"held-out check: fitted on the first {held['fit_s']:.0f} s, the seat of the last {held['held_out_s']:.0f}"
                  f" s predicted from its frame: a_w {held['seat_a_w']['predicted']:.3f} against {held['seat_a_w']['measured']:.3f}"
                  f" m/s^2 ({held['seat_a_w']['error_percent']:+.1f} %), VDV {held['seat_vdv']['predicted']:.3f} against "
                  f"{held['seat_vdv']['measured']:.3f} ({held['seat_vdv']['error_percent']:+.1f} %)")


def _save_cushion(args: argparse.Namespace, damping: float, stiffness: float, mass: float,
                  provenance: dict) -> None:
    from ..core import cushions

    from ..offline import calibration as offline

    library = args.cushion_library[-1]
    cushion = cushions.Cushion(name=args.save, label=args.save, damping=damping, stiffness=stiffness, mass=mass,
                               source=str(library), provenance=offline.provenance(**provenance))
    replaced = cushions.save_to_library(library, cushion, force=args.force)
    print(f"{'replaced' if replaced else 'saved'} cushion {args.save!r} in {library}")


def _calibrate_paper(args: argparse.Namespace) -> int:
    from ..offline import calibration as offline

    if args.write_set:
        from ..offline import cushion_sets

        data = cushion_sets.write(args.write_set)["presets"]
        kept = sum(1 for c in data.values() if c["provenance"]["reproduces_measured"])
        print(f"wrote {args.write_set}: the measured set, {kept} of {len(data)} cushions reproduce Table 4's measured "
              "pair (the others carry the nearest reachable values, flagged)")
        return 0
    rows = offline.paper(args.fmax)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print("Table 4 measured peaks against the model: Table 2's c4/k4, and the c4/k4 that reproduce each measured "
          "pair (m4 and Table 1 unchanged)")
    print(f"{'cushion':<36} {'Table 2 c4':>10} {'k4':>8} {'f_res':>6} {'T_peak':>6} | {'measured':>8} {'T_peak':>6} "
          f"| {'fitted c4':>10} {'k4':>9} {'f_res':>6} {'T_peak':>6}")
    for r in rows:
        t2, m = r["table2"], r["measured"]
        head = (f"{r['label']:<36} {t2['damping']:10.0f} {t2['stiffness']:8.0f} {t2['f_res_hz']:6.2f} "
                f"{t2['t_peak']:6.3f} | {m['f_res_hz']:8.2f} {m['t_peak']:6.2f} | ")
        if r["fitted"] is None:
            print(head + f"none: {r['reason']}")
            continue
        f = r["fitted"]
        print(head + f"{f['damping']:10.0f} {f['stiffness']:9.0f} {r['f_res_hz']:6.2f} {r['t_peak']:6.3f}"
              + (f"  ({r['reason']})" if r["reason"] else ""))
    print("c4 in N*s/m, k4 in N/m, f_res in Hz; f_res/T_peak of the model's T_seat over 0.1-20 Hz")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from ..core import cushions

    from ..core import calibration as cal
    from ..offline import calibration as offline

    modes = [m for m, given in (("SOURCE", args.source), ("--curve", args.curve), ("--f-res/--t-peak",
             args.f_res is not None or args.t_peak is not None), ("--paper", args.paper)) if given]
    if len(modes) != 1:
        raise CliError("give one of SOURCE, --curve, --f-res with --t-peak, or --paper"
                       + (f" (got {', '.join(modes)})" if modes else ""))
    if args.fmin >= args.fmax:
        raise CliError(f"--fmin {args.fmin:g} must be below --fmax {args.fmax:g}")
    if args.save and not args.cushion_library:
        raise CliError("--save NAME needs --cushion-library FILE.yaml (the library to write)")
    if args.plot and (args.paper or args.f_res is not None or args.t_peak is not None):
        raise CliError("--plot draws a measured curve against the model; --paper and --f-res/--t-peak fit peak "
                       "pairs, with no curve to draw: leave out --plot (the printed table has the figures)")
    if args.save and args.paper:
        raise CliError("--save takes one fitted cushion; --paper fits seven")
    if args.write_set and not args.paper:
        raise CliError("--write-set writes the measured set, which --paper derives: give --paper")
    if args.paper:
        return _calibrate_paper(args)
    table = catalog(args)
    start = cushions.get(args.start_cushion or cushions.default_preset(), table)
    fit = _fit_names(args.fit)
    person = occupant_of(args)
    body = person.overrides() if person is not None else {}
    assumed = (f"occupant assumed: {person.body_mass_kg:g} kg (the paper's body scaled by {person.scale:.3f})"
               if person is not None else "occupant assumed: the paper's (Table 1; --occupant-mass to state one)")
    cushion_only = set(fit) <= set(cal.CUSHION_NAMES)
    if args.save and not cushion_only:
        raise CliError(f"--save writes a cushion (damping, stiffness, mass); --fit also names "
                       f"{', '.join(n for n in fit if n not in cal.CUSHION_NAMES)}")
    if args.f_res is not None or args.t_peak is not None:
        if args.f_res is None or args.t_peak is None:
            raise CliError("a peak target needs both --f-res and --t-peak")
        if set(fit) != {"damping", "stiffness"}:
            raise CliError("a peak pair determines two values: --fit damping,stiffness")
        result = cal.fit_peak(args.f_res, args.t_peak, start.parameters(body),
                              {c.name: c.parameters(body) for c in table.values()}, args.fmax)
        if args.json:
            print(json.dumps({"start": start.name, **result.to_dict()}, indent=2))
        elif result.reached:
            print(f"c4 {result.damping:.6g} N*s/m, k4 {result.stiffness:.6g} N/m (m4 {start.mass:g} kg, start "
                  f"{start.name}): f_res {result.f_res_hz:.3f} Hz, T_peak {result.t_peak:.4f}"
                  + (f"; {result.reason}" if result.reason else ""))
        if not result.reached:
            raise cal.CalibrationError(f"target f_res {args.f_res:g} Hz, T_peak {args.t_peak:g}: {result.reason}")
        if args.save:
            _save_cushion(args, result.damping, result.stiffness, start.mass,
                          {"target": {"f_res_hz": args.f_res, "t_peak": args.t_peak}, "start": start.name,
                           "plausible": result.plausible})
        return 0
    if args.source:
        from ..recordings import is_bag_path

        pair = ("--frame-topic", "--seat-topic") if is_bag_path(args.source) else ("--frame-columns", "--seat-columns")
        if is_bag_path(args.source) and not (args.frame_topic and args.seat_topic):
            raise CliError(f"a bag needs {pair[0]} and {pair[1]}")
        if not is_bag_path(args.source) and not (args.frame_columns and args.seat_columns):
            raise CliError(f"a text file needs {pair[0]} and {pair[1]} (frame and seat-pad channels)")
        frame, seat = read = sources.records(args, args.source, ("frame", "seat"))
        measured = offline.measured_from_records(frame, seat, segment_s=args.segment, overlap=args.overlap,
                                                 band_hz=(args.fmin, args.fmax))
    else:
        read = ()
        measured = offline.read_curve_csv(args.curve)
    others = [c.parameters(body) for c in table.values() if c.name != start.name]
    if read:  # the records themselves: no Welch resolution bias (core/transfer_fit.py)
        from ..core.transfer_fit import fit_records, held_out

        options = dict(fmin=args.fmin, fmax=args.fmax, other_starts=others, min_coherence=args.min_coherence)
        result = fit_records(frame.stamps_ns, frame.values, seat.stamps_ns, seat.values, start.parameters(body),
                             start_name=start.name, fit=fit, measured=measured, **options)
        try:
            result.extra["held_out"] = held_out(frame.stamps_ns, frame.values, seat.stamps_ns, seat.values,
                                                start.parameters(body), fit, **options)
        except cal.CalibrationError as err:
            result.extra["held_out"] = {"error": str(err)}
    else:
        result = cal.fit_curve(measured, start.parameters(body), start_name=start.name, fit=fit, fmin=args.fmin,
                               fmax=args.fmax, min_coherence=args.min_coherence, other_starts=others)
        result.extra.update(model_adequate=None, adequacy={"statistic": None, "reason": "a curve holds no record to "
                                                           "estimate the noise from: adequacy is not tested"})
    result.extra["occupant"] = (None if person is None else {"body_mass_kg": person.body_mass_kg,
                                                             "seated_mass_kg": person.seated_mass_kg,
                                                             "scale": person.scale})
    if args.plot:
        from ..core.frequency import seat_transmissibility
        from ..plots.calibration import plot_calibration

        model_f = np.linspace(0.0, args.fmax, int(args.fmax / 0.05) + 1)
        plot_calibration(args.plot, measured.frequency_hz, measured.magnitude, measured.coherence, model_f,
                         (start.label, seat_transmissibility(start.parameters(body), model_f)),
                         ("fitted: " + ", ".join(f"{k} {v:.4g}" for k, v in result.fitted.items()),
                          seat_transmissibility(result.params, model_f)),
                         f"{measured.source}: Deviation {result.deviation_percent_before:.1f} % -> "
                         f"{result.deviation_percent_after:.1f} %", args.min_coherence
                         if measured.coherence is not None else None)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(assumed)
        print(f"{measured.source}: {measured.frequency_hz.size} bins"
              + (f", {measured.segments} Welch segments of {args.segment:g} s" if measured.segments else ""))
        for record in read:
            print("\n".join([f"  {record.source}:"] + [f"  {line}" for line in sources.notes(record)]))
        _print_fit(result, start.label)
        if args.plot:
            print(f"wrote plot: {args.plot}")
    if args.save:
        values = {**start.as_mapping(), **result.fitted}
        _save_cushion(args, values["damping"], values["stiffness"], values["mass"], {
            "source": measured.source, "band_hz": list(result.band_hz), "min_coherence": result.min_coherence,
            "fitted": result.fitted, "ci95": {k: list(v) for k, v in result.ci95.items()},
            "deviation_percent": result.deviation_percent_after, "start": start.name,
            "occupant_body_mass_kg": None if person is None else person.body_mass_kg,
            "model_adequate": result.extra.get("model_adequate")})
    return 0


def add_parsers(sub) -> None:
    """Register this family's sub-commands."""
    ca = sub.add_parser("calibrate", help="fit the cushion (or any model value) to a measured transmissibility")
    ca.add_argument("source", nargs="?", metavar="SOURCE", help="a bag with a frame (seat-base) and a seat-pad topic, "
                    "or a text file with frame and seat-pad columns")
    sources.add_source_options(ca, ("frame", "seat"), what="acceleration")
    ca.add_argument("--curve", metavar="FILE.csv", help="a measured curve: frequency_hz,magnitude[,coherence]")
    ca.add_argument("--f-res", type=positive_float, metavar="HZ", help="a measured resonance frequency [Hz]")
    ca.add_argument("--t-peak", type=positive_float, metavar="T", help="a measured peak transmissibility [-]")
    ca.add_argument("--paper", action="store_true", help="fit every cushion to the paper's measured Table 4 pair")
    ca.add_argument("--write-set", metavar="FILE.yaml", help="with --paper: write the measured cushion set (the form "
                    "of config/cushions_measured.yaml, which it made) to FILE.yaml")
    ca.add_argument("--start-cushion", dest="start_cushion", metavar="CUSHION", help="cushion to start from (default: the config default); "
                    "every other preset is tried as a start too")
    ca.add_argument("--fit", default="damping,stiffness",
                    help="comma-separated values to fit: damping, stiffness, mass, or Table 1 symbols (c5, k5, ...)")
    ca.add_argument("--occupant-mass", type=positive_float, metavar="KG", help="the occupant's body mass [kg] the "
                    "record was made with: the fit uses the paper's body scaled to it (default the paper's occupant)")
    ca.add_argument("--fmin", type=nonnegative_float, default=0.5, help="band start [Hz] (default 0.5)")
    ca.add_argument("--fmax", type=positive_float, default=20.0, help="band end [Hz] (default 20)")
    ca.add_argument("--min-coherence", type=unit_interval, default=0.8,
                    help="bins below this coherence get no weight (default 0.8)")
    ca.add_argument("--segment", type=positive_float, default=4.0, help="Welch segment [s] (default 4)")
    ca.add_argument("--overlap", type=fraction, default=0.5, help="Welch overlap (default 0.5)")
    ca.add_argument("--json", action="store_true", help="print JSON")
    ca.add_argument("--plot", metavar="FILE.png", help="measured vs start and fitted model, coherence below")
    ca.add_argument("--save", metavar="NAME", help="save the fitted cushion as NAME in the --cushion-library file")
    ca.add_argument("--force", action="store_true", help="with --save: replace an existing entry")
    library_option(ca)
    ca.set_defaults(func=cmd_calibrate)
