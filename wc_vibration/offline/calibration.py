"""Calibration workflows (``wc-vibration calibrate``): measured curves from bags and CSV files, the paper's
Table 4, and cushions saved with their provenance."""

from __future__ import annotations

import csv
import datetime as _dt
from pathlib import Path
from typing import Any

import numpy as np

from ..core import calibration as cal
from ..core import cushions
from ..core.config import load_yaml
from ..core.frequency import find_peak
from ..recordings import Record
from ..recordings.text import is_number

CURVE_COLUMNS = ("frequency_hz", "magnitude", "coherence")


def measured_from_records(frame: Record, seat: Record, *, segment_s: float = 4.0, overlap: float = 0.5,
                          window: str = "hann", band_hz: tuple[float, float] = cal.DEFAULT_BAND_HZ) -> cal.MeasuredCurve:
    """T_seat measured from a frame (seat-base) and a seat-pad record (each a bag topic or text columns).

    Both are read as :mod:`wc_vibration.recordings` reads every source: the vertical channel (a tri-axial
    sensor's projection on gravity), bad samples dropped, jittered clocks resampled.
    """
    if frame.source == seat.source:
        raise cal.CalibrationError(f"the frame and the seat record are both {frame.source!r}")
    same = frame.path and frame.path == seat.path and frame.source.startswith(frame.path) \
        and seat.source.startswith(seat.path)
    source = (f"{frame.source} -> {seat.source[len(seat.path):].strip()}" if same
              else f"{frame.source} -> {seat.source}")  # one file or bag: named once
    return cal.measured_transmissibility(frame.stamps_ns, frame.values, seat.stamps_ns, seat.values,
                                         segment_s=segment_s, overlap=overlap, window=window, band_hz=band_hz,
                                         source=source)


def read_curve_csv(path: str | Path) -> cal.MeasuredCurve:
    """A measured curve from a CSV with a header ``frequency_hz, magnitude[, coherence]``.

    Raises
    ------
    CalibrationError
        Naming the file and its line number for a missing header, a ragged row or a bad number.
    """
    path = Path(path)
    try:
        with open(path, encoding="utf-8-sig", newline="") as stream:
            rows = list(csv.reader(stream))
    except FileNotFoundError:
        raise cal.CalibrationError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise cal.CalibrationError(f"{path}: cannot be read as text ({err})") from None
    if not rows:
        raise cal.CalibrationError(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    if len(header) == 2 and header[0] == CURVE_COLUMNS[0] and header[1] != CURVE_COLUMNS[1]:
        header = list(CURVE_COLUMNS[:2])  # one curve of `transmissibility --csv`: frequency_hz,<cushion>
    if header[:2] != list(CURVE_COLUMNS[:2]) or len(header) > 3 or header[2:] not in ([], ["coherence"]):
        several = (f" (`transmissibility --csv` of {len(header) - 1} cushions: write one cushion's curve)"
                   if header[:1] == [CURVE_COLUMNS[0]] and len(header) > 2 else "")
        raise cal.CalibrationError(f"{path}: line 1 must be the header 'frequency_hz,magnitude[,coherence]' or "
                                   f"'frequency_hz,<one curve>', got {','.join(header)!r}{several}")
    values, lines = [], []
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        lines.append(line)
        if len(row) != len(header):
            raise cal.CalibrationError(f"{path}: line {line} has {len(row)} fields, the header {len(header)}")
        try:
            values.append([float(cell) for cell in row])
        except ValueError:
            bad = next(c for c in row if not is_number(c))
            raise cal.CalibrationError(f"{path}: line {line}: {bad.strip()!r} is not a number") from None
    data = np.asarray(values, dtype=float).reshape(-1, len(header))
    try:
        return cal.curve(data[:, 0], data[:, 1], data[:, 2] if len(header) == 3 else None, str(path), lines)
    except cal.CalibrationError as err:
        raise cal.CalibrationError(f"{path}: {err}") from None


def paper_targets() -> dict[str, dict[str, float]]:
    """Table 4's measured f_res [Hz], T_peak and Deviation [%] per cushion (config/reference.yaml)."""
    return load_yaml("reference.yaml")["table4_measured"]


def paper(fmax: float = cal.DEFAULT_BAND_HZ[1]) -> list[dict[str, Any]]:
    """Every Table 4 cushion fitted to its measured peak pair: Table 2 c4/k4 and their peak, and the c4/k4
    that reproduce the measurement (or why none can) with their peak."""
    starts = {c.name: c.parameters() for c in cushions.presets().values()}
    rows = []
    for name, target in paper_targets().items():
        cushion = cushions.get(name)
        table2 = find_peak(cushion.parameters())
        row: dict[str, Any] = {
            "cushion": name, "label": cushion.label,
            "table2": {"damping": cushion.damping, "stiffness": cushion.stiffness,
                       "f_res_hz": table2.f_res_hz, "t_peak": table2.t_peak},
            "measured": {"f_res_hz": target["f_res_hz"], "t_peak": target["t_peak"]},
            "paper_deviation_percent": target.get("deviation_percent"),
        }
        try:
            fit = cal.fit_peak(target["f_res_hz"], target["t_peak"], cushion.parameters(), starts, fmax)
        except cal.CalibrationError as err:
            row.update(reached=False, plausible=False, reason=str(err), fitted=None, f_res_hz=None, t_peak=None)
        else:
            row.update(fit.to_dict())
            row["measured"] = {"f_res_hz": target["f_res_hz"], "t_peak": target["t_peak"]}
        rows.append(row)
    return rows


def provenance(**items: Any) -> dict[str, Any]:
    """Provenance of a saved cushion: what it was fitted to, how well, and when (UTC)."""
    return {"calibrated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"), **items}
