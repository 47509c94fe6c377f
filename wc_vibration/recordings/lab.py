"""Lab formats, each through the library made for it: NI TDMS (npTDMS), WAV (scipy.io.wavfile) and Excel
workbooks (fastexcel, which reads into Arrow; openpyxl, pure Python, took 14x as long for a 60,000-row sheet
here). Each library is imported by the reader that needs it, when it runs.

- **TDMS**: the channels of every group; a waveform channel's ``wf_increment`` [s] is its clock and
  ``wf_start_time`` its start, ``unit_string`` its unit; a channel named like a time in the same group, or
  ``--rate``, where there is no ``wf_increment``. Channels are chosen as columns of a text file are
  (``--columns`` by name, ``group/name`` or 1-based index; default the only channel or one x/y/z triple).
- **WAV**: the file's rate; integer or float samples of 1 or 3 channels times ``--scale`` (the calibration
  factor from the raw value to ``--accel-unit``, default m/s^2), which meters and DAQs leave to the user.
- **Excel**: a sheet (``--sheet``, else the one an app's layout names, else the only one with a clock) read as a
  text table is: the header row found under any title rows, a unit row beside it, the same app layouts.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from . import apps, clocks, text
from .record import Record, RecordError


def _pick(spec, path: Path, names: list[str], aliases: list[str] | None = None) -> list[int]:
    """Channels by ``spec.columns`` (names, aliases or 1-based indices) or the engine's default rule."""
    if spec.columns:
        out = []
        for ref in spec.columns:
            if aliases is not None and ref in aliases:
                out.append(aliases.index(ref))
            else:
                out.append(text.column_index(path, names, ref, "--columns"))
        return out
    if len(names) == 1:
        return [0]
    from .columns import xyz_triple as _xyz_triple

    class _Names:
        pass

    holder = _Names()
    holder.names = names
    triple = _xyz_triple(holder, list(range(len(names))))
    if triple is not None:
        return triple
    raise RecordError(f"{path}: {len(names)} channels and no unmistakable x/y/z triple: choose with --columns A "
                      f"(vertical) or --columns X,Y,Z; channels: {', '.join(aliases or names)}")


def _finish(spec, source, stamps, readings, names, notes, warnings, scale) -> Record:
    from . import checks
    from .pipeline import finish

    warnings.extend(checks.recorded(readings, scale, names, source))
    if readings.shape[1] == 1:
        readings = readings * scale
        scale = 1.0
    return finish(spec, source, stamps, readings, names, Counter(), [], None, notes, warnings, kind="text",
                  scale=scale, vertical=spec.vertical)


def _open(path: Path, module: str, name: str, what: str, opener):
    """``opener(module)`` with the library imported here; RecordError naming the install, or the damage."""
    import importlib

    try:
        lib = importlib.import_module(module)
    except ImportError:
        raise RecordError(f"{path}: reading a {what} needs {name}: pip install {module} (or the package's 'lab' "
                          "extra)") from None
    try:
        return opener(lib)
    except Exception as err:  # each library raises its own errors (ValueError, struct.error ...) on a damaged file
        raise RecordError(f"{path}: not a readable {what} ({type(err).__name__}: {err})") from None


# -- TDMS ------------------------------------------------------------------------------------------------
def read_tdms(spec) -> Record:
    """The record of a TDMS file's channels."""
    return _finish(spec, *tdms_readings(spec))


def tdms_readings(spec) -> tuple:
    """(source, stamps (N,) [ns], readings (N, k) in the file's unit, channel names, notes, warnings, scale to
    m/s^2) of a TDMS file: what the record's common steps (:func:`_finish`) take."""
    import logging

    path = Path(spec.path)
    heard: list[str] = []

    class _Heard(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            heard.append(record.getMessage())

    logger = logging.getLogger("nptdms")
    handler, propagate = _Heard(logging.WARNING), logger.propagate
    logger.addHandler(handler)
    logger.propagate = False  # npTDMS's warnings become the record's, not lines on stderr
    try:
        tdms = _open(path, "nptdms", "npTDMS", "TDMS file", lambda lib: lib.TdmsFile.read(path))
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate
    channels = [c for g in tdms.groups() for c in g.channels()
                if len(c) and c.data.dtype.kind in "fiu" and not _is_time(c.name)]
    if not channels:
        raise RecordError(f"{path}: no numeric channel in the TDMS file")
    names = [c.name for c in channels]
    full = [f"{c.group_name}/{c.name}" for c in channels]
    picked = _pick(spec, path, names, full)
    chosen = [channels[k] for k in picked]
    n = len(chosen[0])
    if any(len(c) != n for c in chosen):
        raise RecordError(f"{path}: the chosen channels differ in length ({', '.join(f'{c.name} {len(c)}' for c in chosen)})")
    if heard:  # npTDMS reads a cut file on as best it can: what it fills in is no measurement
        raise RecordError(f"{path}: a truncated or damaged TDMS file (npTDMS: {heard[0]})")
    notes = [f"TDMS: channels {', '.join(full[k] for k in picked)}"]
    warnings: list[str] = []
    props = chosen[0].properties
    increment = props.get("wf_increment")
    if spec.rate is not None:
        stamps = clocks.uniform_ns(n, spec.rate_hz)
        notes.append(f"time: samples at {spec.rate_hz:g} Hz (as given, --rate)")
    elif increment:
        step = float(increment)
        start = props.get("wf_start_time")
        offset = 0
        if start is not None:
            try:
                offset = int(np.datetime64(start, "ns").astype(np.int64))
            except (TypeError, ValueError):
                offset = 0
        stamps = clocks.uniform_ns(n, 1.0 / step, offset)
        notes.append(f"time: wf_increment {step:g} s ({1 / step:g} Hz)" + (", from wf_start_time" if offset else ""))
    else:
        group = tdms[chosen[0].group_name]
        times = [c for c in group.channels() if _is_time(c.name) and len(c) == n]
        if not times:
            raise RecordError(f"{path}: channel {chosen[0].name!r} has no wf_increment and its group no time channel: "
                              "give the rate with --rate HZ")
        unit, how = clocks.time_unit(times[0].data, text.normal_unit(times[0].properties.get("unit_string")),
                                     f"{path}: channel {times[0].name!r}")
        stamps = clocks.to_ns(np.asarray(times[0].data), unit)
        notes.append(f"time: channel {times[0].name} in {unit} ({how})")
    readings = np.empty((n, len(chosen)), order="F")
    for j, c in enumerate(chosen):
        readings[:, j] = c.data
    source = f"{path} [{','.join(names[k] for k in picked)}]"
    if not np.isfinite(readings.sum()):
        row, col = (int(v) for v in np.argwhere(~np.isfinite(readings))[0])
        raise RecordError(f"{path}: channel {names[picked[col]]!r}, sample {row}: the value is not finite")
    units = [text.normal_unit(c.properties.get("unit_string")) for c in chosen]
    from .units import gravity_scale, stated_scale

    scale = stated_scale(spec, units, str(path), notes)
    if scale is None:
        scale = gravity_scale(readings, str(path), notes, warnings)
    return source, stamps, readings, [names[k] for k in picked], notes, warnings, scale


def _is_time(name: str) -> bool:
    from .columns import TIME_NAMES

    return bool(TIME_NAMES.match(text.split_name(name)[0]))


# -- WAV -------------------------------------------------------------------------------------------------
def read_wav(spec) -> Record:
    """The record of a WAV file's channels times ``--scale``."""
    return _finish(spec, *wav_readings(spec))


def wav_readings(spec) -> tuple:
    """What :func:`tdms_readings` gives, of a WAV file."""
    import scipy.io.wavfile

    path = Path(spec.path)
    try:
        rate, data = scipy.io.wavfile.read(path)
    except (ValueError, OSError, EOFError) as err:
        raise RecordError(f"{path}: not a readable WAV file ({err})") from None
    data = data.reshape(data.shape[0], -1)
    n, k = data.shape
    names = [f"channel {j + 1}" for j in range(k)]
    if spec.columns:
        picked = [_channel(path, ref, k) for ref in spec.columns]
    elif k in (1, 3):
        picked = list(range(k))
    else:
        raise RecordError(f"{path}: {k} channels: choose with --columns N (the vertical) or --columns X,Y,Z (1-based "
                          f"channel numbers, e.g. --columns 1,2,3)")
    if spec.scale is None:
        kind = f"{data.dtype.kind}{8 * data.dtype.itemsize}"
        raise RecordError(f"{path}: a WAV holds raw values ({kind}); give --scale FACTOR, the calibration factor from "
                          "one raw unit to --accel-unit (default m/s^2), e.g. --scale 0.001 for a channel in mm/s^2")
    from .units import ACCEL_SCALE

    unit = "m/s2" if spec.accel_unit == "auto" else spec.accel_unit
    scale = spec.scale_factor * ACCEL_SCALE[unit]
    readings = np.empty((n, len(picked)), order="F")
    for j, c in enumerate(picked):
        readings[:, j] = data[:, c]
    notes = [f"WAV: {k} channel(s) of {data.dtype}, {rate} Hz; channels {', '.join(str(c + 1) for c in picked)}"
             + (" as x, y, z (in channel order; --columns to choose)" if len(picked) == 3 and not spec.columns else ""),
             f"acceleration: raw x {spec.scale_factor:g} in {unit} (--scale)"]
    stamps = clocks.uniform_ns(n, rate)
    source = f"{path} [{','.join(names[c] for c in picked)}]"
    return source, stamps, readings, [names[c] for c in picked], notes, [], scale


def _channel(path: Path, ref: str, k: int) -> int:
    digits = ref.lower().replace("channel", "").replace("ch", "").strip()
    if digits.isdigit() and 1 <= int(digits) <= k:
        return int(digits) - 1
    raise RecordError(f"{path}: --columns: no channel {ref!r}; the file has channels 1 to {k}")


# -- Excel -----------------------------------------------------------------------------------------------
class Sheet:
    """A workbook's sheet laid out as the text engine lays out a table: ``names``, ``units``, ``preamble``
    (title rows above the header), and the columns read on demand."""

    def __init__(self, path: Path, name: str, reader, header_row: int, unit_rows: int, names: list[str],
                 units: list[str | None], preamble: tuple[str, ...]) -> None:
        self.path, self.sheet, self._reader = path, name, reader
        self.header_row, self.unit_rows = header_row, unit_rows
        self.names, self.units, self.preamble = names, units, preamble
        self.header_rows = ()

    @property
    def stem(self) -> str:
        return self.sheet

    def index(self, ref: str, what: str) -> int:
        return text.column_index(f"{self.path} sheet {self.sheet!r}", self.names, ref, what)

    def where(self, row: int) -> str:
        return f"sheet {self.sheet!r} row {self.header_row + self.unit_rows + row + 2}"

    def read_columns(self, time_col: int | None, value_cols: list[int]):
        import pyarrow as pa

        wanted = ([] if time_col is None else [time_col]) + list(value_cols)
        table = self._reader.load_sheet(self.sheet, header_row=self.header_row, skip_rows=self.unit_rows,
                                        use_columns=sorted(set(wanted)), column_names=None).to_arrow()
        by_index = {k: table.column(j) for j, k in enumerate(sorted(set(wanted)))}

        def numbers(k: int) -> np.ndarray:
            column = by_index[k]
            if pa.types.is_integer(column.type) or pa.types.is_floating(column.type):
                if column.null_count:
                    row = int(np.flatnonzero(column.is_null().to_numpy(zero_copy_only=False))[0])
                    raise RecordError(f"{self.path}: {self.where(row)}, column {self.names[k]!r}: an empty cell")
                return column.to_numpy().astype(np.float64 if k != time_col or pa.types.is_floating(column.type)
                                                else np.int64)
            if pa.types.is_timestamp(column.type) and k == time_col:
                return column.cast(pa.timestamp("ns")).to_numpy().astype("datetime64[ns]").astype(np.int64)
            cells = column.to_pylist()
            for row, cell in enumerate(cells):
                if not isinstance(cell, (int, float)) or cell is None:
                    raise RecordError(f"{self.path}: {self.where(row)}, column {self.names[k]!r}: {cell!r} is not a "
                                      "number")
            return np.asarray(cells, dtype=float)

        iso = time_col is not None and pa.types.is_timestamp(by_index[time_col].type)
        times = None if time_col is None else numbers(time_col)
        values = np.empty((table.num_rows, len(value_cols)), order="F")
        for j, k in enumerate(value_cols):
            values[:, j] = numbers(k)
        return times, values, iso


def _sheet_layout(path: Path, reader, name: str) -> Sheet | None:
    """The layout of sheet ``name`` (the first row of two or more text cells followed by numbers), or None."""
    head = reader.load_sheet(name, header_row=None, n_rows=40, dtypes="string").to_arrow()
    rows = list(zip(*(table_col.to_pylist() for table_col in head.columns))) if head.num_columns else []

    def is_number(cell) -> bool:
        return cell is not None and text.is_number(str(cell))

    for h, row in enumerate(rows):
        cells = [c for c in row if c not in (None, "")]
        if len(cells) < 2 or any(is_number(c) for c in cells):
            continue
        k = h + 1
        units_rows = 0
        while k < len(rows) and not any(is_number(c) for c in rows[k] if c not in (None, "")) and units_rows < 3:
            k += 1
            units_rows += 1
        if k >= len(rows):
            return None
        width = max(j for j, c in enumerate(row) if c not in (None, "")) + 1
        names = [str(c).strip() if c not in (None, "") else f"column {j + 1}" for j, c in enumerate(row[:width])]
        units = [text.split_name(n)[1] for n in names]
        for r in rows[h + 1:k]:
            units = [text.normal_unit(str(r[j]).strip("()[] ")) if j < len(r) and r[j] and
                     text.normal_unit(str(r[j]).strip("()[] ")) else units[j] for j in range(width)]
        preamble = tuple(" ".join(str(c) for c in r if c not in (None, "")) for r in rows[:h])
        return Sheet(path, name, reader, h, units_rows, names, units, tuple(p for p in preamble if p))
    return None


def read_excel(spec, finish) -> Record:
    """The record of a workbook's sheet (``finish``: :func:`~wc_vibration.recordings.source.from_table`)."""
    path = Path(spec.path)
    reader = _open(path, "fastexcel", "fastexcel", "workbook", lambda lib: lib.read_excel(path))
    sheets = list(reader.sheet_names)
    if spec.sheet is not None:
        if spec.sheet not in sheets:
            raise RecordError(f"{path}: --sheet: no sheet {spec.sheet!r}; sheets: {', '.join(sheets)}")
        lay = _sheet_layout(path, reader, spec.sheet)
        if lay is None:
            raise RecordError(f"{path}: sheet {spec.sheet!r} has no header row above rows of numbers")
        chosen = lay
    else:
        layouts = [lay for lay in (_sheet_layout(path, reader, s) for s in sheets) if lay is not None]
        plans = [(lay, apps.recognise(lay)) for lay in layouts]
        known = [(lay, p) for lay, p in plans if p is not None and p.columns is not None]
        if known:  # an app's workbook (phyphox): acceleration with gravity before linear
            chosen = sorted(known, key=lambda lp: lp[1].gravity == "linear")[0][0]
        elif len(layouts) == 1:
            chosen = layouts[0]
        else:
            raise RecordError(f"{path}: {len(layouts)} sheets hold tables: choose with --sheet NAME; sheets: "
                              f"{', '.join(sheets)}")
    record = finish(spec, chosen, None, f"{path} sheet {chosen.sheet!r}")
    record.notes.insert(0, f"workbook: sheet {chosen.sheet!r} of {len(sheets)} ({', '.join(sheets)})")
    return record
