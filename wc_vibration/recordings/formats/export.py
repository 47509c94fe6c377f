"""Apps' exports as a whole: the folder or zip an app writes, one CSV per sensor, read from the file that
carries the acceleration with gravity, or from linear acceleration with the export's own gravity or
orientation; which file was used is said.

- **Sensor Logger** (a folder or zip of ``Accelerometer.csv``, ``TotalAcceleration.csv``, ``Gravity.csv``,
  ``Orientation.csv``, ``Metadata.csv`` ...): ``TotalAcceleration.csv``; else ``Accelerometer.csv`` (linear)
  plus ``Gravity.csv``; else plus ``Orientation.csv`` (``qx, qy, qz, qw``: the device's axes into a z-up world
  frame, as Android's rotation vector); else ``Accelerometer.csv`` alone, in the sensor's axes.
- **phyphox** (a zip with ``Raw Data.csv`` or one CSV per sensor, ``meta/device.csv``, ``meta/time.csv``): the
  acceleration with gravity (``Raw Data.csv`` of an "Acceleration with g" experiment, ``Accelerometer.csv``),
  else linear acceleration ("Linear Acceleration", "without g"); the stamps put on the start's system time
  from ``meta/time.csv``.

Any other folder or zip holding exactly one table is read as that table.
"""

from __future__ import annotations

import csv
import io
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from .. import apps, text
from ..probe import head, is_bag_dir, is_workbook_zip
from ..record import Record
from ..errors import RecordError
from ..table import from_table

NAME = "export"

_TABLE_SUFFIXES = (".csv", ".txt", ".tsv", ".dat")


def _members(path: Path, into: Path) -> dict[str, Path]:
    """The export's files by their path inside it (``a/b.csv``), a zip's extracted under ``into``."""
    if path.is_dir():
        return {str(p.relative_to(path)): p for p in sorted(path.rglob("*")) if p.is_file()}
    try:
        with zipfile.ZipFile(path) as z:
            out = {}
            for info in z.infolist():
                if info.is_dir() or not info.filename.lower().endswith(_TABLE_SUFFIXES):
                    continue
                target = into / f"{len(out):04d}_{Path(info.filename).name}"
                with z.open(info) as src, open(target, "wb") as dst:
                    while block := src.read(1 << 20):
                        dst.write(block)
                out[info.filename] = target
            return out
    except zipfile.BadZipFile:
        raise RecordError(f"{path}: a damaged or truncated zip (not a readable export)") from None
    except (zipfile.LargeZipFile, OSError, EOFError) as err:
        raise RecordError(f"{path}: the zip cannot be read ({err})") from None


def _by_name(members: dict[str, Path]) -> dict[str, str]:
    """Member paths by their file name, lower case (an export's files are named by sensor)."""
    return {Path(k).name.lower(): k for k in members}


def is_format(path: Path) -> bool:
    """A folder that is no bag, or a zip that is no workbook (a damaged zip too: :func:`read` says so)."""
    if path.is_dir():
        return not is_bag_dir(path)
    return head(path, 4).startswith(b"PK\x03\x04") and not is_workbook_zip(path)


def read(spec) -> Record:
    """The record of the export at ``spec.path``; :attr:`Record.reader` names the app (``sensor_logger``,
    ``phyphox``) or ``export`` (a folder or zip of one table)."""
    path = Path(spec.path)
    with tempfile.TemporaryDirectory(prefix="wc_vibration_export_") as tmp:
        members = _members(path, Path(tmp))
        tables = {k: v for k, v in members.items() if k.lower().endswith(_TABLE_SUFFIXES)}
        names = _by_name(tables)
        sep = "!" if path.is_file() else "/"
        label = (lambda member: f"{path}{sep}{member}")
        if "totalacceleration.csv" in names or "accelerometer.csv" in names and _is_sensor_logger(tables[names["accelerometer.csv"]]):
            return _sensor_logger(spec, tables, names, label)
        if any(k.lower().startswith("meta/") for k in members) or "raw data.csv" in names:
            return _phyphox(spec, tables, names, label, members)
        data = [k for k in tables if not k.lower().startswith("meta/")]
        if len(data) == 1:
            record = from_table(spec, text.layout(tables[data[0]]), None, label(data[0]))
            record.path = str(path)
            record.reader = NAME
            return record
        listed = ", ".join(sorted(data)[:8]) + (" ..." if len(data) > 8 else "")
        raise RecordError(f"{path}: {'a folder' if path.is_dir() else 'a zip'} of {len(data)} tables and no known "
                          f"export (Sensor Logger, phyphox): give one of its files" + (f"; tables: {listed}" if data else
                                                                                       "; it holds none"))


def is_export(path: Path) -> bool:
    """Whether a folder is one app's export (Sensor Logger's or phyphox's files, or a single table and no
    subfolder) rather than a folder of recordings."""
    entries = [p for p in path.iterdir() if not p.name.startswith(".")]
    names = {p.name.lower() for p in entries}
    if {"totalacceleration.csv", "accelerometer.csv", "raw data.csv"} & names or (path / "meta").is_dir():
        return True
    tables = [p for p in entries if p.is_file() and p.suffix.lower() in _TABLE_SUFFIXES]
    return len(tables) == 1 and not any(p.is_dir() for p in entries)


def _is_sensor_logger(path: Path) -> bool:
    try:
        names = [n.lower() for n in text.layout(path).names]
    except RecordError:
        return False
    return names[:2] == ["time", "seconds_elapsed"]


def _sensor_logger(spec, tables, names, label) -> Record:
    used = None
    companion = None
    if "totalacceleration.csv" in names:
        used = names["totalacceleration.csv"]
        why = "TotalAcceleration.csv (acceleration with gravity)"
    elif "gravity.csv" in names:
        used = names["accelerometer.csv"]
        companion = _vectors(tables[names["gravity.csv"]], ("x", "y", "z"), label(names["gravity.csv"]), "gravity")
        why = "Accelerometer.csv (linear) with Gravity.csv"
    elif "orientation.csv" in names:
        used = names["accelerometer.csv"]
        companion = _vectors(tables[names["orientation.csv"]], ("qx", "qy", "qz", "qw"),
                             label(names["orientation.csv"]), "orientation")
        why = "Accelerometer.csv (linear) with Orientation.csv"
    else:
        used = names["accelerometer.csv"]
        why = "Accelerometer.csv (linear acceleration; the export has no TotalAcceleration, Gravity or Orientation)"
    record = from_table(spec, text.layout(tables[used]), companion, label(used))
    record.reader = "sensor_logger"
    others = sorted(Path(k).name for k in tables if k != used and (companion is None or label(k) != companion.source))
    record.read_as = f"Sensor Logger: {why.split(' (')[0]}"
    record.notes.insert(0, f"export: Sensor Logger; read {why}" + (f"; also in it: {', '.join(others)}" if others else ""))
    record.path = str(Path(spec.path))
    return record


def _vectors(path: Path, columns: tuple[str, ...], source: str, what: str):
    """A Sensor Logger file's ``columns`` on its own clock, as a :class:`~..pipeline.Companion`."""
    from ..pipeline import Companion

    lay = text.layout(path)
    lower = [n.lower() for n in lay.names]
    missing = [c for c in columns if c not in lower]
    if missing or "time" not in lower:
        raise RecordError(f"{source}: no column {', '.join(missing or ['time'])}; columns: {', '.join(lay.names)}")
    t, v, _ = text.read_columns(lay, lower.index("time"), [lower.index(c) for c in columns])
    keep = np.any(v != 0.0, axis=1)  # the app's first row of zeros
    t, v = t[keep], v[keep]
    if t.size < 2:
        raise RecordError(f"{source}: fewer than 2 rows of {what}")
    from ..clocks import time_unit, to_ns

    unit, _ = time_unit(t, None, source)
    stamps = to_ns(t, unit)
    if what == "gravity":
        return Companion(stamps, gravity=v, source=source)
    return Companion(stamps, orientation=v, source=source)


def _phyphox(spec, tables, names, label, members) -> Record:
    candidates = []
    for key, file in tables.items():
        if key.lower().startswith("meta/"):
            continue
        try:
            lay = text.layout(file)
            plan = apps.recognise(lay)
        except RecordError:
            continue
        if plan is not None and plan.app == "phyphox":
            candidates.append((plan.gravity == "linear", key != names.get("raw data.csv"), key, lay))
    if not candidates:
        raise RecordError(f"{spec.path}: a phyphox export without acceleration (no Raw Data.csv or Accelerometer.csv "
                          f"with x, y, z in m/s^2); tables: {', '.join(sorted(tables))}")
    candidates.sort(key=lambda c: c[:3])
    linear, _, used, lay = candidates[0]
    record = from_table(spec, lay, None, label(used))
    record.reader, record.read_as = "phyphox", f"phyphox: {Path(used).name}"
    start = _phyphox_start(tables, names)
    note = f"export: phyphox; read {Path(used).name} ({'linear acceleration' if linear else 'acceleration with g'})"
    if start is not None:
        record.stamps_ns = record.stamps_ns + start
        note += "; stamps on the start's system time (meta/time.csv)"
    others = sorted(Path(k).name for k in tables if k != used and not k.lower().startswith("meta/"))
    record.notes.insert(0, note + (f"; also in it: {', '.join(others)}" if others else ""))
    record.path = str(Path(spec.path))
    return record


def _phyphox_start(tables, names) -> int | None:
    """The start's system time [ns since the epoch] from meta/time.csv (its START event), or None."""
    key = next((k for k in tables if k.lower() == "meta/time.csv"), None)
    if key is None:
        return None
    try:
        body = tables[key].read_text(encoding="utf-8-sig")
        first = body.split("\n", 1)[0]
        delimiter = "\t" if "\t" in first else ";" if ";" in first else ","
        rows = list(csv.reader(io.StringIO(body), delimiter=delimiter))
    except (OSError, UnicodeDecodeError):
        return None
    for row in rows[1:]:
        if row and row[0].strip().strip('"').upper() == "START" and len(row) >= 3:
            try:
                experiment, system = float(row[1].replace(",", ".")), float(row[2].replace(",", "."))
            except ValueError:
                return None
            return int(round((system - experiment) * 1e9))
    return None
