"""The model on the command line: transmissibility, modes, cushions, weighting."""

from __future__ import annotations

import argparse
import csv
import json

import numpy as np

from .common import (catalog, check_band, cushion_set_option, library_option, nonnegative_float,
                     positive_float, print_table, selected_models)
from .errors import CliError


def cmd_transmissibility(args: argparse.Namespace) -> int:
    from ..core import cushions

    from ..core.frequency import find_peak, seat_transmissibility

    from ..core.cushion_sets import TOLERANCE_F_HZ, TOLERANCE_T
    from ..offline.calibration import paper_targets

    check_band(args.fmin, args.fmax, args.df)
    models = selected_models(args)
    targets = paper_targets()
    freqs = np.linspace(args.fmin, args.fmax, int(round((args.fmax - args.fmin) / args.df)) + 1)
    rows, curves = [], []
    for name, label, params in models:
        peak = find_peak(params, args.fmin, args.fmax, args.df)
        cushion = params.cushion
        rows.append({
            "cushion": name, "label": label, "damping": cushion["damping"], "stiffness": cushion["stiffness"],
            "mass": cushion["mass"], "f_res_hz": round(peak.f_res_hz, 4), "t_peak": round(peak.t_peak, 4),
            "group": cushions.group(cushion["damping"], cushion["stiffness"]), "cushion_set": args.cushion_set,
        })
        target = targets.get(name)  # Table 4's measured pair: presets only (not a custom or library cushion)
        rows[-1].update(measured_f_res_hz=None if target is None else float(target["f_res_hz"]),
                        measured_t_peak=None if target is None else float(target["t_peak"]),
                        reproduces_measured=None if target is None else bool(
                            abs(peak.f_res_hz - target["f_res_hz"]) <= TOLERANCE_F_HZ
                            and abs(peak.t_peak - target["t_peak"]) <= TOLERANCE_T))
        curves.append((label, freqs, seat_transmissibility(params, freqs)))
    if args.csv:
        from ..core.files import atomic_file

        with atomic_file(args.csv) as target, open(target, "w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow(["frequency_hz"] + [row["cushion"] for row in rows])
            for i, f in enumerate(freqs):
                writer.writerow([f"{f:.6g}"] + [f"{curve[2][i]:.6g}" for curve in curves])
    if args.plot:
        from ..plots.model import plot_transmissibility

        plot_transmissibility(curves, args.plot)
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        shown = [{**r, "mf": _opt(r["measured_f_res_hz"], ".2f"), "mt": _opt(r["measured_t_peak"], ".2f"),
                  "rep": {None: "-", True: "yes", False: "no"}[r["reproduces_measured"]]} for r in rows]
        print_table(shown, [("cushion", "cushion", "s"), ("label", "label", "s"), ("c4 [N*s/m]", "damping", ".0f"),
                            ("k4 [N/m]", "stiffness", ".0f"), ("m4 [kg]", "mass", ".2f"),
                            ("f_res [Hz]", "f_res_hz", ".2f"), ("T_peak", "t_peak", ".3f"), ("group", "group", "s"),
                            ("measured f_res", "mf", "s"), ("measured T_peak", "mt", "s"), ("reproduced", "rep", "s")])
        print(f"cushion set: {args.cushion_set}; measured: Table 4's measured columns (reproduced: within "
              f"{TOLERANCE_F_HZ:g} Hz and {TOLERANCE_T:g})")
        for path, what in ((args.csv, "curves"), (args.plot, "plot")):
            if path:
                print(f"wrote {what}: {path}")
    return 0


def _opt(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def cmd_modes(args: argparse.Namespace) -> int:
    from ..core import cushions

    from ..core.frequency import poles, undamped_modes

    if args.cushion == "all":
        raise CliError("modes are of one cushion: name it with --cushion (or give --damping and --stiffness)")
    if args.cushion is None and args.damping is None and args.stiffness is None and args.mass is None:
        args.cushion = cushions.default_preset()
    (name, label, params), = selected_models(args)
    undamped = [{"frequency_hz": m.frequency_hz, "shape": m.shape} for m in undamped_modes(params)]
    damped = [{"frequency_hz": p.frequency_hz, "damping_ratio": p.damping_ratio,
               "damped_frequency_hz": p.damped_frequency_hz, "real": p.real, "imag": p.imag,
               "overdamped": p.overdamped} for p in poles(params)]
    if args.json:
        print(json.dumps({"cushion": name, "undamped": undamped, "poles": damped}, indent=2))
        return 0
    print(f"cushion: {label}")
    print("undamped natural modes (shape normalised to max |component| = 1):")
    segments = list(undamped[0]["shape"])
    print(f"  {'f [Hz]':>8}  " + "  ".join(f"{s:>11}" for s in segments))
    for mode in undamped:
        print(f"  {mode['frequency_hz']:8.3f}  " + "  ".join(f"{mode['shape'][s]:11.3f}" for s in segments))
    print("poles of the damped system (complex pairs once):")
    print(f"  {'|lambda|/2pi [Hz]':>18}  {'zeta':>6}  {'f_d [Hz]':>9}")
    for pole in damped:
        note = "  overdamped (real pole)" if pole["overdamped"] else ""
        print(f"  {pole['frequency_hz']:18.3f}  {pole['damping_ratio']:6.3f}  {pole['damped_frequency_hz']:9.3f}{note}")
    return 0


def cmd_cushions(args: argparse.Namespace) -> int:
    from ..core import cushions

    rows = [{"cushion": c.name, "label": c.label, "damping": c.damping, "stiffness": c.stiffness, "mass": c.mass,
             "group": cushions.group(c.damping, c.stiffness), "source": c.source} for c in catalog(args).values()]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print_table(rows, [("cushion", "cushion", "s"), ("label", "label", "s"), ("c4 [N*s/m]", "damping", ".0f"),
                            ("k4 [N/m]", "stiffness", ".0f"), ("m4 [kg]", "mass", ".2f"), ("group", "group", "s"),
                            ("source", "source", "s")])
    return 0


def cmd_weighting(args: argparse.Namespace) -> int:
    from ..core import weighting as wt

    w = wt.get(args.weighting)
    top = min(80.0, 0.45 * args.rate)
    analog = wt.factor(w.name, wt.NOMINAL_HZ)
    inband = wt.NOMINAL_HZ <= top
    from ..core.exposure_live import EXACT_BELOW_HZ

    digital = np.full(wt.NOMINAL_HZ.size, np.nan)
    digital[inband] = np.abs(wt.digital_response(w.name, args.rate, wt.NOMINAL_HZ[inband]))
    fir = np.full(wt.NOMINAL_HZ.size, np.nan)
    fir[inband] = np.abs(wt.ExactStreamingWeighting(w.name, args.rate).response(wt.NOMINAL_HZ[inband]))
    pct = lambda v, a: None if np.isnan(v) else float(100 * (v / a - 1))  # noqa: E731
    rows = [{"frequency_hz": float(f), "analog": float(a), "digital": None if np.isnan(d) else float(d),
             "error_percent": pct(d, a), "exact_fir": None if np.isnan(x) else float(x),
             "exact_fir_error_percent": pct(x, a)}
            for f, a, d, x in zip(wt.NOMINAL_HZ, analog, digital, fir)]
    worst = 100 * wt.digital_error(w.name, args.rate)
    live = "exact_fir" if args.rate < EXACT_BELOW_HZ else "digital"
    if args.json:
        print(json.dumps({"weighting": w.name, "rate_hz": args.rate, "max_error_percent": worst,
                          "band_hz": [0.5, top], "live_node_uses": live, "factors": rows}, indent=2))
        return 0
    print(f"ISO 2631-1 weighting {w.name.upper()}: analog factor; digitally at {args.rate:g} Hz by second-order "
          "sections and by the exact FIR")
    print(f"{'f [Hz]':>7}  {'analog':>7}  {'sections':>8}  {'error':>9}  {'FIR':>7}  {'error':>8}")
    for r in rows:
        if r["digital"] is None:
            print(f"{r['frequency_hz']:7.2f}  {r['analog']:7.4f}  {'above 0.45 fs':>8}")
            continue
        print(f"{r['frequency_hz']:7.2f}  {r['analog']:7.4f}  {r['digital']:8.4f}  {r['error_percent']:+8.2f}%  "
              f"{r['exact_fir']:7.4f}  {r['exact_fir_error_percent']:+7.2f}%")
    print(f"largest error of the sections over 0.5-{top:g} Hz: {worst:.2f} %; the live node uses "
          f"{'the exact FIR' if live == 'exact_fir' else 'the sections'} at this rate; offline tools apply the "
          "analog response exactly")
    return 0


def _custom_cushion_options(parser) -> None:
    parser.add_argument("--damping", type=positive_float, help="cushion damping c4 [N*s/m]")
    parser.add_argument("--stiffness", type=positive_float, help="cushion stiffness k4 [N/m]")
    parser.add_argument("--mass", type=positive_float, help="cushion mass m4 [kg]")


def add_parsers(sub) -> None:
    """Register this family's sub-commands."""
    tr = sub.add_parser("transmissibility", help="seat transmissibility, resonance and peak per cushion")
    tr.add_argument("--cushion", help="preset name or 'all' (default: all unless a custom cushion is given)")
    _custom_cushion_options(tr)
    tr.add_argument("--fmin", type=nonnegative_float, default=0.1, help="lowest frequency [Hz] (default 0.1)")
    tr.add_argument("--fmax", type=positive_float, default=20.0, help="highest frequency [Hz] (default 20)")
    tr.add_argument("--df", type=positive_float, default=0.01, help="grid step [Hz] (default 0.01)")
    tr.add_argument("--json", action="store_true", help="print JSON")
    tr.add_argument("--csv", metavar="FILE", help="write T_seat curves (frequency_hz, one column per cushion)")
    tr.add_argument("--plot", metavar="FILE.png", help="write a Figure-2-style plot")
    cushion_set_option(tr)
    library_option(tr)
    tr.set_defaults(func=cmd_transmissibility)

    mo = sub.add_parser("modes", help="undamped natural modes and damped poles")
    mo.add_argument("--cushion", help="preset or library cushion (default: the config default)")
    _custom_cushion_options(mo)
    mo.add_argument("--json", action="store_true", help="print JSON")
    cushion_set_option(mo)
    library_option(mo)
    mo.set_defaults(func=cmd_modes)

    cu = sub.add_parser("cushions", help="list the cushion presets")
    cu.add_argument("--json", action="store_true", help="print JSON")
    cushion_set_option(cu)
    library_option(cu)
    cu.set_defaults(func=cmd_cushions)

    we = sub.add_parser("weighting", help="ISO 2631-1 weighting factors, analog and digital at a rate")
    we.add_argument("--weighting", default="wk", choices=["wk", "wd", "wc", "wb"], help="weighting (default wk)")
    we.add_argument("--rate", type=positive_float, default=1000.0, help="sampling rate [Hz] (default 1000)")
    we.add_argument("--json", action="store_true", help="print JSON")
    we.set_defaults(func=cmd_weighting)
