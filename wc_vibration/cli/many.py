"""Several recordings at once: the sources of the arguments (files, export folders and zips, folders of them,
globs), one row each, a failure a row with its one line."""

from __future__ import annotations

import argparse
import csv
import glob
import json
from pathlib import Path
from typing import Callable

from ..core.errors import InputError
from .common import day_label, print_table
from .errors import CliError

_GLOB = set("*?[")


def expand(arguments: list[str]) -> tuple[list[str], list[tuple[str, str]]]:
    """(sources, failures): each argument a source, a glob's matches, or a folder that is no bag and no export
    taken entry by entry (its hidden files left out); a glob matching nothing or a missing path a failure."""
    from ..recordings import formats
    from ..recordings.formats import export

    paths: list[str] = []
    bad: list[tuple[str, str]] = []
    for arg in arguments:
        if not Path(arg).exists() and _GLOB & set(arg):
            matches = sorted(glob.glob(arg))
            if not matches:
                bad.append((arg, "no file matches the pattern"))
            paths.extend(matches)
        elif Path(arg).is_dir() and formats.kind(arg) == "export" and not export.is_export(Path(arg)):
            entries = sorted(str(p) for p in Path(arg).iterdir() if not p.name.startswith("."))
            if not entries:
                bad.append((arg, "an empty folder"))
            paths.extend(entries)
        else:
            paths.append(arg)
    return paths, bad


def _print_failures(failures: list[tuple[str, str]]) -> None:
    if failures:
        print("failed:")
        for source, reason in failures:
            print(f"  {source}: {reason}")


def _done(failures: list[tuple[str, str]]) -> int:
    """The pending warnings printed; the exit status: 1 when any source failed."""
    from . import sources

    sources.flush()
    return 1 if failures else 0


def failure(path: str, err: Exception) -> tuple[str, str]:
    """(source, its one-line reason without the path it starts with)."""
    reason = str(err).split("\n")[0]
    return path, reason[len(path) + 2:] if reason.startswith(f"{path}: ") else reason


def _write_csv(path: Path, rows: list[dict]) -> None:
    from ..core.files import atomic_file

    with atomic_file(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]) if rows else ["source", "error"])
        writer.writeheader()
        writer.writerows(rows)


def _read_what(record) -> str:
    """What was read, in a few words (:attr:`~wc_vibration.recordings.Record.read_as`), at most 40 characters."""
    text = record.read_as or record.reader or "-"
    return text if len(text) <= 40 else text[:37] + "..."


def row_of(out: dict, assessed) -> dict:
    """The table row of one source's exposure figures (``out``, and the
    :class:`~wc_vibration.offline.assessment.Assessment` they are made of)."""
    record, e, three, note = assessed.record, assessed.metrics, assessed.three, assessed.note
    health = three.get("health") if three is not None else None
    zone = (health["zone"] if health else e.health_zone["zone"] if e.health_zone else
            "n/a" if note or out["position"] != "seat" else "-")
    return {"source": out["source"], "read": _read_what(record), "duration_s": e.duration_s, "rate_hz": record.rate_hz,
            "tilt_deg": record.tilt_deg, "a_w_z": e.a_w, "vdv_z": e.vdv, "mtvv_z": e.mtvv,
            "a_v": three["vector_sum"]["a_v"] if three else None,
            "vdv_total": three["vector_sum"]["vdv"] if three else None, "health": zone,
            "warnings": len(record.warnings), "error": "", "note": note or ""}


def exposure_table(args: argparse.Namespace, paths: list[str], bad: list[tuple[str, str]],
                   figures: Callable[[argparse.Namespace, str], tuple]) -> int:
    """One row per source (its figures or its failure); exit 1 when any failed."""
    from . import sources

    rows, outs = [], []
    failures = list(bad)
    for path in paths:
        try:
            out, assessed = figures(args, path)
        except (InputError, CliError, OSError) as err:
            failures.append(failure(path, err))
            sources.PENDING.clear()
            continue
        rows.append(row_of(out, assessed))
        outs.append(out)
    order = {p: k for k, p in enumerate(paths)}
    for source, reason in failures:
        rows.append({"source": source, "read": "-", "duration_s": None, "rate_hz": None, "tilt_deg": None,
                     "a_w_z": None, "vdv_z": None, "mtvv_z": None, "a_v": None, "vdv_total": None, "health": "-",
                     "warnings": 0, "error": reason, "note": ""})
        outs.append({"source": source, "error": reason})
    rows.sort(key=lambda r: order.get(r["source"], -1))
    outs.sort(key=lambda o: order.get(o["source"], -1))
    if args.csv:
        _write_csv(Path(args.csv), rows)
    if args.json:
        print(json.dumps(outs, indent=2))
    else:
        shown = [{**r, **{k: ("-" if r[k] is None else r[k]) for k in r},
                  "name": _short(r["source"])} for r in rows]
        numeric = lambda key, fmt: (lambda r: "-" if r[key] is None else format(r[key], fmt))  # noqa: E731
        for r in shown:
            for key, fmt in (("duration_s", ".1f"), ("rate_hz", ".4g"), ("tilt_deg", ".1f"), ("a_w_z", ".3f"),
                             ("vdv_z", ".3f"), ("a_v", ".3f")):
                r[key] = numeric(key, fmt)(next(x for x in rows if x["source"] == r["source"]))
        ok = [r for r in shown if not r["error"]]
        print(f"{len(paths) + len(bad)} source(s): {len(ok)} read, {len(failures)} failed; ISO 2631-1 at the "
              f"{args.position}, {day_label(args.hours)} (a_w and VDV of the vertical, Wk; a_v of the three axes)")
        if ok:
            print_table(ok, [("source", "name", "s"), ("read", "read", "s"), ("s", "duration_s", "s"),
                             ("Hz", "rate_hz", "s"), ("tilt", "tilt_deg", "s"), ("a_w z", "a_w_z", "s"),
                             ("VDV z", "vdv_z", "s"), ("a_v", "a_v", "s"), ("health guidance", "health", "s")])
        notes = sorted({r["note"] for r in ok if r["note"]})
        for note in notes:
            print(f"  {note}")
        if args.position != "seat":
            print(f"  n/a: ISO 2631-1 gives health guidance for the seat surface only, not the {args.position}")
        _print_failures(failures)
        if args.csv:
            print(f"wrote {args.csv}")
    return _done(failures)


def _short(path: str, width: int = 40) -> str:
    """A source's name for a table column: its last parts, shortened in the middle beyond ``width``."""
    parts = Path(path).parts
    text = str(Path(*parts[-2:])) if len(parts) > 1 else path
    return text if len(text) <= width else text[:12] + "..." + text[-(width - 15):]


def compare_table(args: argparse.Namespace, paths: list[str], bad: list[tuple[str, str]],
                  ranked: Callable[[str], list[dict]]) -> int:
    """Every cushion on each source: a row per source and cushion; a failed source one row with its reason;
    exit 1 when any failed."""
    from . import sources

    rows: list[dict] = []
    failures = list(bad)
    listed = []
    for path in paths:
        try:
            ranking = ranked(path)
        except (InputError, CliError, OSError) as err:
            failures.append(failure(path, err))
            sources.PENDING.clear()
            continue
        listed.append({"source": path, "cushions": [{k: v for k, v in r.items() if k not in ("seat", "head")}
                                                     for r in ranking]})
        for r in ranking:
            rows.append({"source": path, "driven_at": r["driven_at"], "cushion": r["cushion"], "rank": r["rank"],
                         "rank_group": r["rank_group"], "seat_a_w": r["seat_a_w"], "seat_vdv": r["seat_vdv"],
                         "seat_vdv_low": r["seat_vdv_ci"][0], "seat_vdv_high": r["seat_vdv_ci"][1],
                         "head_a_w": r["head_a_w"], "seat_percent": r["seat_percent"],
                         "outside_validated_band": r["outside_validated_band"], "error": ""})
    for source, reason in failures:
        rows.append({"source": source, "driven_at": "-", "cushion": "-", "rank": None, "rank_group": None, "seat_a_w": None,
                     "seat_vdv": None, "seat_vdv_low": None, "seat_vdv_high": None, "head_a_w": None,
                     "seat_percent": None, "outside_validated_band": None, "error": reason})
        listed.append({"source": source, "error": reason})
    if args.csv:
        _write_csv(Path(args.csv), rows)
    if args.json:
        print(json.dumps(listed, indent=2))
    else:
        ok = [{**r, "name": _short(r["source"]), "group": "-" if r["rank_group"] is None else str(r["rank_group"]),
               "interval": f"{r['seat_vdv_low']:.2f}-{r['seat_vdv_high']:.2f}"} for r in rows if not r["error"]]
        print(f"{len(paths) + len(bad)} source(s): {len(paths) + len(bad) - len(failures)} compared, {len(failures)} "
              f"failed; every cushion on each recording by seat VDV, in groups its intervals cannot tell apart (- : "
              "outside the model's validated band, not ranked; Wk; a_w in m/s^2, VDV in m/s^1.75)")
        if ok:
            print_table(ok, [("source", "name", "s"), ("input at", "driven_at", "s"), ("cushion", "cushion", "s"),
                             ("group", "group", "s"), ("seat a_w", "seat_a_w", ".3f"),
                             ("seat VDV", "seat_vdv", ".2f"), ("interval", "interval", "s"),
                             ("head a_w", "head_a_w", ".3f"), ("SEAT %", "seat_percent", ".1f")])
        _print_failures(failures)
        if args.csv:
            print(f"wrote {args.csv}")
    return _done(failures)
