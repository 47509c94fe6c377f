"""The table reader: a laid-out table (a text file's :class:`~.text.Layout`, a workbook's sheet, an export's CSV)
read into a :class:`Record`, by the app's layout where one fits (:mod:`.apps`), else by the engine's rules: the
clock's column (named like a time, ``--time``, or rows at ``--rate``), the channels (``--columns``, the only one,
or one unmistakable x/y/z triple), the time unit and the acceleration unit, an export's companion gravity or
orientation, then the steps every source goes through (:func:`~.pipeline.finish`).

Refused (RecordError, one line naming the file, the line and the column): a missing column, a value that is not
finite, a time that does not increase, an ambiguous choice of columns, a record under 4 samples.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from ..core.units import ACCEL_SCALE
from . import apps, checks, clocks, text
from .columns import TIME_NAMES, xyz_triple
from .pipeline import Companion, finish
from .record import Record
from .errors import RecordError
from .spec import Spec
from .units import gravity_scale, stated_scale


def _time_column(spec: Spec, lay, plan: apps.Plan | None) -> int | None:
    """The clock's column, or None where the rows are samples at a rate (``--rate`` or the header's)."""
    if spec.time is not None:
        return lay.index(spec.time, "--time")
    if spec.rate is not None:
        return None
    if plan is not None and (plan.time is not None or plan.rate_hz is not None):
        return plan.time
    found = [k for k, name in enumerate(lay.names) if TIME_NAMES.match(text.split_name(name)[0])]
    if not found:
        raise RecordError(f"{lay.path}: no column is named like a time (time, timestamp, t, ...) and the header "
                          "states no rate: name the clock with --time COL, or give the rate with --rate HZ; columns: "
                          f"{', '.join(lay.names)}")
    return found[0]


def _value_columns(spec: Spec, lay, time_col: int | None, plan: apps.Plan | None, notes: list[str]) -> list[int]:
    if spec.columns:
        cols = [lay.index(c, "--columns") for c in spec.columns]
        if time_col in cols:
            raise RecordError(f"{lay.path}: column {lay.names[time_col]!r} is the time column, not a channel")
        return cols
    if plan is not None and plan.columns is not None:
        notes.append(f"channels: {', '.join(lay.names[k] for k in plan.columns)} as "
                     f"{'x, y, z' if len(plan.columns) == 3 else 'the vertical'} (the layout's; --columns to choose)")
        return plan.columns
    candidates = [k for k in range(len(lay.names)) if k != time_col
                  and not TIME_NAMES.match(text.split_name(lay.names[k])[0]) and not apps.is_counter(lay.names[k])]
    if len(candidates) == 1:
        notes.append(f"channel: {lay.names[candidates[0]]} (the only column beside the time)")
        return candidates
    triple = xyz_triple(lay, candidates)
    if triple is not None:
        notes.append(f"channels: {', '.join(lay.names[k] for k in triple)} as x, y, z (the one x/y/z triple; "
                     "--columns to choose)")
        return triple
    example = ",".join(lay.names[k] for k in candidates[:3])
    raise RecordError(f"{lay.path}: {len(candidates)} candidate columns and no unmistakable x/y/z triple: choose "
                      f"with --columns A (vertical) or --columns X,Y,Z (e.g. --columns '{example}'); columns: "
                      f"{', '.join(lay.names[k] for k in candidates)}")


def _accel_scale(spec: Spec, lay, cols: list[int], values: np.ndarray, plan: apps.Plan | None,
                 notes: list[str], warnings: list[str]) -> float:
    app = (plan.app, plan.accel_unit) if plan is not None and plan.accel_unit is not None and spec.columns is None \
        else None
    scale = stated_scale(spec, [lay.units[k] for k in cols], str(lay.path), notes, app)
    return gravity_scale(values, str(lay.path), notes, warnings) if scale is None else scale


def _ticks_ns(raw: np.ndarray, tick_s: float, wrap: int) -> np.ndarray:
    """A wrapping tick counter (N,) as ns from its first value, unwrapped."""
    d = np.diff(raw.astype(np.int64))
    d[d < 0] += wrap
    out = np.empty(raw.size, dtype=np.int64)
    out[0] = 0
    np.cumsum(d, out=out[1:])
    return np.round(out * (tick_s * 1e9)).astype(np.int64)


def _on_stamps(companion: Companion, stamps_ns: np.ndarray) -> np.ndarray:
    """The companion's vectors (gravity or quaternions) linearly interpolated at ``stamps_ns`` (held at the ends)."""
    values = companion.gravity if companion.gravity is not None else companion.orientation
    t = (companion.stamps_ns - stamps_ns[0]).astype(np.float64)
    at = (stamps_ns - stamps_ns[0]).astype(np.float64)
    out = np.column_stack([np.interp(at, t, values[:, j]) for j in range(values.shape[1])])
    if companion.orientation is not None:
        out /= np.linalg.norm(out, axis=1, keepdims=True)
    return out


def from_table(spec: Spec, lay, companion: Companion | None = None, label: str | None = None) -> Record:
    """The record of a table laid out by the text engine (a text :class:`~.text.Layout` or a workbook's sheet):
    the app's layout if one fits (:mod:`.apps`), else the engine's rules. ``companion``: an export's gravity or
    orientation for linear acceleration; ``label``: how the source is named (default its path)."""
    notes: list[str] = []
    warnings: list[str] = []
    plan = apps.recognise(lay)
    if plan is not None:
        notes.extend(plan.notes)
    time_col = _time_column(spec, lay, plan)
    cols = _value_columns(spec, lay, time_col, plan, notes)
    raw_t, raw_v, iso = lay.read_columns(time_col, cols)
    where = label or f"{lay.path}"
    if raw_v.shape[0] < 4:
        raise RecordError(f"{where}: {raw_v.shape[0]} data rows; a record needs at least 4")
    bad = None if np.isfinite(raw_v.sum()) else ~np.isfinite(raw_v)  # one pass; an overflow is checked cell by cell
    if bad is not None and np.any(bad):
        row, col = (int(v) for v in np.argwhere(bad)[0])
        raise RecordError(f"{where}: {lay.where(row)}, column {lay.names[cols[col]]!r}: the value is not finite")
    keep = None
    if plan is not None and plan.drop_zero_rows:
        zero = ~np.any(raw_v != 0.0, axis=1)
        lead = int(np.argmax(~zero)) if not zero.all() else zero.size
        if lead:
            keep = np.arange(lead, raw_v.shape[0])
            notes.append(f"dropped the first {lead} row(s): every channel exactly 0 (the app's start)")
    if plan is not None and plan.events:
        changed = np.ones(raw_v.shape[0], dtype=bool)
        changed[1:] = np.any(raw_v[1:] != raw_v[:-1], axis=1)
        if keep is not None:
            changed[:keep[0]] = False
        notes.append(f"the accelerometer's own rows: {int(changed.sum())} of {changed.size} (the others hold its "
                     "last values while another sensor reports)")
        keep = np.flatnonzero(changed)
    if keep is not None:
        raw_v = raw_v[keep]
        raw_t = None if raw_t is None else raw_t[keep]
        if raw_v.shape[0] < 4:
            raise RecordError(f"{where}: {raw_v.shape[0]} samples after dropping held and empty rows; a record "
                              "needs at least 4")
    rate = spec.rate_hz if spec.rate is not None else (plan.rate_hz if plan is not None and time_col is None else None)
    if time_col is None:
        stamps = clocks.uniform_ns(raw_v.shape[0], rate)
        notes.append(f"time: rows at {rate:g} Hz ({'as given, --rate' if spec.rate is not None else 'the header'}"
                     f"{'; the file has no clock' if spec.rate is None else ''})")
        tname = "row"
    else:
        tname = lay.names[time_col]
        if iso:
            stamps = raw_t
            notes.append(f"time: {tname}, ISO-8601 date-times (naive ones taken as UTC)")
        elif plan is not None and plan.tick_s is not None and spec.time is None and spec.time_unit == "auto":
            if raw_t.dtype.kind not in "iu":
                raise RecordError(f"{where}: column {tname!r}: a tick counter must hold whole numbers")
            stamps = _ticks_ns(raw_t, plan.tick_s, plan.wrap)
            wraps = int(np.count_nonzero(np.diff(raw_t.astype(np.int64)) < 0))
            notes.append(f"time: {tname} in ticks of {plan.tick_s:g} s" + (f", unwrapped {wraps} time(s)" if wraps else ""))
        else:
            if raw_t.dtype.kind == "f" and not np.all(np.isfinite(raw_t)):
                row = int(np.flatnonzero(~np.isfinite(raw_t))[0])
                raise RecordError(f"{where}: {lay.where(row)}, column {tname!r}: the time is not finite")
            declared = None if spec.time_unit == "auto" else spec.time_unit
            how = None
            if declared is None and lay.units[time_col] in clocks.SCALE_S:
                declared, how = lay.units[time_col], "from the header"
            elif declared is None and plan is not None and plan.time_unit is not None and plan.time == time_col:
                declared, how = plan.time_unit, f"{plan.app}'s"
            unit, found = clocks.time_unit(raw_t, declared, f"{where}: column {tname!r}")
            notes.append(f"time: {tname} in {unit} ({how or found})")
            stamps = clocks.to_ns(raw_t, unit, overwrite=True)  # the parsed column is this record's own
    d = np.diff(stamps)
    if d.min() <= 0:
        row = int(np.flatnonzero(d <= 0)[0]) + 1
        row_in_file = row if keep is None else int(keep[row])
        raise RecordError(f"{where}: {lay.where(row_in_file)}, column {tname!r}: the time "
                          f"{'repeats' if d[row - 1] == 0 else 'goes backwards'} (rows must be in time order)")
    scale = _accel_scale(spec, lay, cols, raw_v, plan, notes, warnings)
    names = [lay.names[k] for k in cols]
    source = f"{where} [{','.join(names)}]"
    warnings.extend(checks.recorded(raw_v, scale, names, source))
    gravity = None if plan is None else {"total": True, "linear": False}.get(plan.gravity)
    orientation = None
    if len(cols) == 3 and gravity is False and companion is not None:
        on = _on_stamps(companion, stamps)
        if companion.gravity is not None:
            raw_v = raw_v * scale + on
            scale = 1.0
            notes.append(f"linear acceleration + gravity from {companion.source} (interpolated onto its clock): "
                         "the readings with gravity, aligned as a sensor's")
        else:
            orientation = on
            notes.append(f"linear acceleration turned by the orientation of {companion.source} (interpolated onto "
                         "its clock)")
        gravity = True
    readings = raw_v if scale == 1.0 or len(cols) == 3 else raw_v * scale  # three axes: scaled as they are rotated
    if len(cols) == 1:
        others = {}
        for k, name in enumerate(lay.names):
            unit = lay.units[k]
            if k not in (time_col, *cols) and (unit in ACCEL_SCALE or unit is None) and \
                    not TIME_NAMES.match(text.split_name(name)[0]) and not apps.is_counter(name):
                others[name] = k
        means = {}
        if others and time_col is not None and keep is None:
            try:
                extra = lay.read_columns(time_col, list(others.values()))[1] * scale
                means = dict(zip(others, extra.mean(axis=0)))
            except RecordError:
                means = {}
        warnings.extend(checks.single_channel_gravity(float(np.mean(readings[:, 0])), means, names[0], where))
    vertical = plan.vertical if plan is not None and plan.vertical is not None else spec.vertical
    record = finish(spec, source, stamps, readings, names, Counter(), [], orientation, notes, warnings, kind="text",
                     gravity=gravity, scale=scale if len(cols) == 3 else 1.0, intervals=d, vertical=vertical)
    record.read_as = plan.app if plan is not None else f"columns {','.join(names)}"
    return record
