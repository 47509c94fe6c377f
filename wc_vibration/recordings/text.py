"""Text tables as loggers, vibration meters and phone apps write them.

Accepted: delimiters ``,`` ``;`` tab and runs of whitespace (sniffed from the header and the first data
row, or a ``sep=X`` first line as spreadsheet exports write it); quoted header cells; a second header row of
units; comment lines (``#``, ``%``, ``//``) before, between and after the data; decimal commas where the
delimiter is not a comma (European spreadsheet exports, phyphox's semicolon dialect); UTF-8 with or without
a byte-order mark, else Latin-1. Numbers, or ISO-8601 date-times in the time column.

The data rows are parsed by ``pyarrow.csv`` where the file allows it (one delimiter that is a single
character, no comment lines among the rows): only the columns asked for, typed as they are read, gathered
into numpy without an extra copy. Anything that path refuses — a ragged row, a cell that is no number, a
comment among the data, whitespace delimiters — is read again line by line, which names the line and the
column of the first bad cell in a :class:`~wc_vibration.recordings.errors.RecordError`. Both paths give the
same numbers (test/recordings/test_recordings.py).

One module of ~440 lines: the layout detection, the fast path and the line-by-line path must agree cell for
cell, and are kept side by side for that.
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import RecordError

COMMENT_PREFIXES = ("#", "%", "//")
DELIMITERS = ("\t", ";", ",")
WHITESPACE = " "  # stands for "runs of spaces or tabs"
_UNIT_IN_NAME = re.compile(r"^(?P<base>.*?)\s*[\(\[]\s*(?P<unit>[^\)\]]*?)\s*[\)\]]\s*$")
_UNIT_SUFFIX = re.compile(r"^(?P<base>.*?)[_ ](?P<unit>s|sec|ms|us|ns|g|mg|ms2|mps2|m_s2|m_s\^2)$", re.I)
_ISO = re.compile(r"^\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}")
#: A date-time cell of a data row (ISO-8601, or MetaWear's ``2022-08-05T15.26.13.153`` wall clock): no header cell
_DATE_CELL = re.compile(r"^\d{4}-\d{2}-\d{2}[T ]\d{2}[:.]\d{2}")


def normal_unit(text: str | None) -> str | None:
    """A unit as written in a header (``m/s^2``, ``m/s²``, ``(g)``, ``µs``, ``sec``) in the package's spelling:
    ``s``, ``ms``, ``us``, ``ns``, ``m/s2``, ``g``, ``mg``; None if it is none of these."""
    if not text:
        return None
    u = text.strip().lower().replace("µ", "u").replace("μ", "u").replace("²", "2").replace("^", "")
    u = u.replace(" ", "").replace("*", "").replace("·", "")
    table = {"s": "s", "sec": "s", "secs": "s", "second": "s", "seconds": "s", "ms": "ms", "msec": "ms",
             "millisecond": "ms", "milliseconds": "ms", "us": "us", "usec": "us", "microseconds": "us", "ns": "ns",
             "nanoseconds": "ns", "m/s2": "m/s2", "ms-2": "m/s2", "m/s/s": "m/s2", "mps2": "m/s2", "m_s2": "m/s2",
             "ms2": "m/s2", "m/sec2": "m/s2", "m/(s2)": "m/s2", "m/(s*s)": "m/s2", "m/ss": "m/s2", "g": "g",
             "gn": "g", "mg": "mg"}
    return table.get(u)


def split_name(name: str) -> tuple[str, str | None]:
    """(base name, unit) of a header cell: ``Acceleration x (m/s^2)`` -> (``Acceleration x``, ``m/s2``),
    ``time_ns`` -> (``time``, ``ns``); the unit is None where the name carries none."""
    m = _UNIT_IN_NAME.match(name)
    if m and normal_unit(m.group("unit")):
        return m.group("base").strip(), normal_unit(m.group("unit"))
    m = _UNIT_SUFFIX.match(name)
    if m and normal_unit(m.group("unit")):
        return m.group("base").strip(), normal_unit(m.group("unit"))
    return name.strip(), None


#: Bytes of a file's beginning decoded to find its layout (preamble, header, unit row, first data rows).
HEAD_BYTES = 1 << 20


@dataclass
class Layout:
    """How a text table is laid out: names and units per column, the delimiter, decimal comma, encoding,
    the 1-based line number of the first data row, and the file's bytes (decoded into lines only when the
    line-by-line path needs them)."""

    path: Path
    names: list[str]
    units: list[str | None]
    delimiter: str
    decimal_comma: bool
    encoding: str
    first_data_line: int
    _lines: list[str] | None = field(repr=False, default=None)
    #: columns whose cells in the first data rows are all whole numbers (a hint for the parser; checked by it)
    integer_columns: frozenset[int] = frozenset()
    #: the lines before the header row (comments, a LabVIEW header block, a meter's settings), stripped
    preamble: tuple[str, ...] = ()
    #: header rows after the names (Shimmer's CAL/RAW row, a unit row), as cells
    header_rows: tuple[tuple[str, ...], ...] = ()
    #: every row ends with a delimiter (Physics Toolbox, Shimmer): an empty last field that is no column
    trailing: bool = False

    def column_unit(self, k: int) -> str | None:
        """The unit of column ``k`` as the header gives it, in the package's spelling (None: none given)."""
        return self.units[k]

    def read_columns(self, time_col: int | None, value_cols: list[int]) -> tuple[np.ndarray | None, np.ndarray, bool]:
        """:func:`read_columns` of this table (``time_col`` None: the values alone)."""
        if time_col is None:
            return None, read_columns(self, value_cols[0], value_cols)[1], False
        return read_columns(self, time_col, value_cols)

    def where(self, row: int) -> str:
        """``line N`` of data row ``row`` (0-based), for an error message."""
        return f"line {data_line(self, row)}"

    @property
    def lines(self) -> list[str]:
        """Every line of the file (read and decoded once, on first use: the fast path never needs them)."""
        if self._lines is None:
            raw = _read(self.path, None)
            try:
                text_value = raw.decode("utf-8-sig" if self.encoding == "utf-8" else "latin-1")
            except UnicodeDecodeError:  # the head was UTF-8, a later line is not: a Latin-1 export after all
                self.encoding = "latin-1"
                text_value = raw.decode("latin-1")
            self._lines = text_value.splitlines()
        return self._lines

    @property
    def stem(self) -> str:
        """The file's name without its suffix (apps name their files by sensor)."""
        return self.path.stem

    def index(self, ref: str, what: str) -> int:
        """The 0-based column of ``ref``: a name (exactly, then ignoring case and unit) or a 1-based index."""
        return column_index(self.path, self.names, ref, what)


def column_index(path, names: list[str], ref: str, what: str) -> int:
    """The 0-based column of ``ref`` among ``names``: a name (exactly, then ignoring case and unit) or a 1-based
    index; RecordError naming ``what`` (the option) and listing the columns."""
    ref = ref.strip()
    if ref in names:
        return names.index(ref)
    folded = [n.lower() for n in names]
    if ref.lower() in folded:
        return folded.index(ref.lower())
    bases = [split_name(n)[0].lower() for n in names]
    if bases.count(ref.lower()) == 1:
        return bases.index(ref.lower())
    if ref.isdigit() and 1 <= int(ref) <= len(names):
        return int(ref) - 1
    raise RecordError(f"{path}: {what}: no column {ref!r}; columns: {', '.join(names)}")


def _cells(line: str, delimiter: str) -> list[str]:
    if delimiter == WHITESPACE:
        return line.split()
    return next(csv.reader([line], delimiter=delimiter))


def _is_comment(line: str) -> bool:
    return line.lstrip().startswith(COMMENT_PREFIXES)


def is_number(text: str) -> bool:
    """Whether ``text`` (a table cell) reads as a float."""
    return _number(text, False) is not None


def _number(cell: str, decimal_comma: bool) -> float | None:
    text = cell.strip().replace(",", ".") if decimal_comma else cell.strip()
    try:
        return float(text)
    except ValueError:
        return None


def _numeric_row(cells: list[str], decimal_comma: bool) -> bool:
    """Whether a row is data: every cell a number or a date-time (an empty trailing cell allowed)."""
    cells = cells[:-1] if cells and not cells[-1].strip() else cells
    return bool(cells) and all(_number(c, decimal_comma) is not None or _DATE_CELL.match(c.strip()) for c in cells)


def _sniff(header: str, data: str) -> tuple[str, bool]:
    """The delimiter and whether decimals are written with commas, from the header and a data row."""
    for d in DELIMITERS:
        n = len(_cells(data, d))
        if n > 1 and n == len(_cells(header, d)):
            return d, d != "," and any("," in c for c in _cells(data, d))
    n = len(data.split())
    if n > 1 and n == len(header.split()):
        return WHITESPACE, "," in data
    raise RecordError("cannot tell the delimiter: the header and the first data row split into different "
                      "numbers of fields by ',', ';', tab and spaces: give the file one header cell per data column "
                      "(e.g. 'time_s,a_x,a_y,a_z'), or a first line 'sep=;' naming the delimiter")


def _read(path: Path, size: int | None) -> bytes:
    """The first ``size`` bytes of the file (None: all of them)."""
    try:
        with open(path, "rb") as stream:
            raw = stream.read(-1 if size is None else size)
    except FileNotFoundError:
        raise RecordError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise RecordError(f"{path}: a directory, not a text file (a bag needs --topic)") from None
    except OSError as err:
        raise RecordError(f"{path}: cannot be read ({err.strerror or err})") from None
    if b"\0" in raw[:4096]:
        raise RecordError(f"{path}: a binary file, not a text table")
    return raw


#: Data rows :func:`layout` looks at for whole-number columns, and what a whole number looks like there.
INTEGER_SAMPLE_ROWS = 200
_INTEGER = re.compile(r"\s*[+-]?\d{1,19}\s*$")


def layout(path: str | Path) -> Layout:
    """Read the preamble and header of a text table (not its data).

    RecordError naming the file and line for an empty file, a file without a header row (a first row of
    numbers), or a header whose fields do not match the data rows.
    """
    path = Path(path)
    raw = _read(path, HEAD_BYTES + 1)
    cut = len(raw) > HEAD_BYTES
    raw = raw[:HEAD_BYTES]
    try:  # UTF-8 (with or without a byte-order mark), else Latin-1; a character cut at the end is no error
        head, encoding = raw.decode("utf-8-sig", errors="strict" if not cut else "ignore"), "utf-8"
        if cut and raw[:-4].decode("utf-8-sig", errors="replace").count("\ufffd"):
            raise UnicodeDecodeError("utf-8", raw, 0, 1, "not UTF-8")
    except UnicodeDecodeError:
        head, encoding = raw.decode("latin-1"), "latin-1"
    lines = head.splitlines()
    if cut:
        lines = lines[:-1]  # the last may be cut
    i, delimiter = 0, None
    if lines and lines[0].startswith("LabVIEW Measurement"):  # LVM: a header block (and one per segment) first
        ends = [k for k, line in enumerate(lines) if line.strip().startswith("***End_of_Header***")]
        if not ends:
            raise RecordError(f"{path}: a LabVIEW measurement file without '***End_of_Header***'")
        i, delimiter = ends[-1] + 1, "\t"
    while i < len(lines) and (not lines[i].strip() or _is_comment(lines[i])):
        i += 1
    if i < len(lines) and lines[i].strip().strip('"').lower().startswith("sep="):  # Excel's hint, maybe quoted
        delimiter = lines[i].strip().strip('"')[4:5] or ("\t" if "\t" in lines[i] else None)
        delimiter = "\t" if delimiter == "\\" else delimiter
        i += 1
    while i < len(lines) and (not lines[i].strip() or _is_comment(lines[i])):
        i += 1
    if i >= len(lines):
        raise RecordError(f"{path}: empty file (no header, no data)")
    header_at = i
    j = i + 1
    while j < len(lines) and (not lines[j].strip() or _is_comment(lines[j])):
        j += 1
    if j >= len(lines):
        raise RecordError(f"{path}: line {header_at + 1}: a header but no data rows")
    try:
        if delimiter is None:
            delimiter, comma = _sniff(lines[header_at], lines[j])
        # decimal commas: a comma inside a cell of any of the first rows (their first may be a whole number)
        sample = [line for line in lines[j:j + 50] if line.strip() and not _is_comment(line)]
        comma = delimiter not in (",",) and any("," in c for line in sample for c in _cells(line, delimiter))
    except RecordError as err:
        raise RecordError(f"{path}: line {header_at + 1}: {err}") from None
    names = [c.strip().strip('"').strip() for c in _cells(lines[header_at], delimiter)]
    if names and not names[-1] and len(names) > 1:
        names = names[:-1]  # a trailing delimiter
    if _numeric_row(names, comma):
        raise RecordError(f"{path}: line {header_at + 1} holds numbers, not a header: name the columns, e.g. "
                          f"'time_s,{','.join(f'accel_{k}' for k in range(1, len(names)))}'")
    if len(names) < 2:
        raise RecordError(f"{path}: line {header_at + 1}: expected a header row 'time, <acceleration columns...>', "
                          f"got {lines[header_at][:60]!r}")
    units = [split_name(n)[1] for n in names]
    extra: list[tuple[str, ...]] = []
    while not _numeric_row(_cells(lines[j], delimiter), comma):  # more header rows: units, CAL/RAW (Shimmer)
        if len(extra) == 3:
            raise RecordError(f"{path}: line {j + 1}: four rows after the header that are not numbers: "
                              f"{lines[j][:60]!r} is no data row")
        row = [c.strip().strip('"') for c in _cells(lines[j], delimiter)]
        extra.append(tuple(row))
        units = [normal_unit(row[k].strip("()[] ")) if k < len(row) and normal_unit(row[k].strip("()[] "))
                 else units[k] for k in range(len(names))]
        j += 1
        while j < len(lines) and (not lines[j].strip() or _is_comment(lines[j])):
            j += 1
        if j >= len(lines):
            raise RecordError(f"{path}: line {header_at + 2}: header rows but no data rows")
    rows = [_cells(line, delimiter) for line in lines[j:j + INTEGER_SAMPLE_ROWS] if line.strip() and not _is_comment(line)]
    whole = frozenset(k for k in range(len(names)) if rows and all(k < len(r) and _INTEGER.match(r[k]) for r in rows))
    trailing = bool(rows) and all(len(r) == len(names) + 1 and not r[-1].strip() for r in rows[:20])
    preamble = tuple(line.strip() for line in lines[:header_at] if line.strip())
    return Layout(path, names, units, delimiter, comma, encoding, j + 1, None if cut else lines, whole, preamble,
                  tuple(extra), trailing)


def _iso_ns(cell: str) -> int:
    text = cell.strip().replace("Z", "+00:00")
    stamp = _dt.datetime.fromisoformat(text)
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=_dt.timezone.utc)  # only differences matter
    whole = int(stamp.replace(microsecond=0).timestamp())
    frac = re.search(r"\.(\d+)", text.split("+")[0].split(" ")[-1])
    nanos = int((frac.group(1) + "000000000")[:9]) if frac else 0
    return whole * 1_000_000_000 + nanos


def read_columns(lay: Layout, time_col: int, value_cols: list[int]) -> tuple[np.ndarray, np.ndarray, bool]:
    """The time column (N,) and value columns (N, k) of the data rows.

    Returns (times, values, iso): numeric times as read (int64 where the column holds integers, else float64)
    or, for ISO-8601 date-times (``iso`` True), int64 ns since the epoch. RecordError naming the line and
    column of the first bad cell.
    """
    fast = _read_fast(lay, time_col, value_cols)
    if fast is not None:
        return fast
    return _read_slow(lay, time_col, value_cols)


def _read_fast(lay: Layout, time_col: int, value_cols: list[int]):
    """pyarrow's parser; None wherever it cannot be sure to give what the line-by-line path gives."""
    if lay.delimiter == WHITESPACE or len(lay.names) != len(set(lay.names)):
        return None
    # A comment among the rows needs no search: pyarrow refuses such a row (too few fields, or text in a
    # float column or in the time column, which then reads as strings), and the slow path takes the file.
    try:
        import pyarrow as pa
        import pyarrow.csv as pc
    except ImportError:
        return None
    names = [f"c{k}" for k in range(len(lay.names))] + (["trailing"] if lay.trailing else [])
    wanted = [names[time_col]] + [names[k] for k in value_cols]
    include = list(dict.fromkeys(wanted))  # the time may be a value column too (rows without a clock)
    types = {names[k]: pa.float64() for k in value_cols}
    # A time column of whole numbers in the first rows is parsed as int64 without inference (10 % of the parse
    # of an hour at 1 kHz); if a later cell is not one, the parse fails and runs again with inference.
    hints = [{names[time_col]: pa.int64()}] if time_col in lay.integer_columns and time_col not in value_cols else []
    for hint in hints + [{}]:
        try:
            table = pc.read_csv(
                lay.path,
                read_options=pc.ReadOptions(skip_rows=lay.first_data_line - 1, column_names=names,
                                            encoding="utf8" if lay.encoding == "utf-8" else "latin1"),
                parse_options=pc.ParseOptions(delimiter=lay.delimiter, ignore_empty_lines=True),
                convert_options=pc.ConvertOptions(include_columns=include, column_types={**types, **hint},
                                                  decimal_point="," if lay.decimal_comma else ".",
                                                  strings_can_be_null=False, quoted_strings_can_be_null=False))
            break
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, UnicodeDecodeError):
            if not hint:
                return None
    n = table.num_rows
    values = np.empty((n, len(value_cols)), order="F")  # each channel one contiguous run
    for j, name in enumerate(wanted[1:]):
        column = table.column(name)
        if column.null_count:
            return None
        offset = 0
        for chunk in column.chunks:
            part = chunk.to_numpy(zero_copy_only=False)
            values[offset:offset + part.size, j] = part
            offset += part.size
    times = table.column(wanted[0])
    if times.null_count:
        return None
    kind = times.type
    if pa.types.is_timestamp(kind):
        t = times.cast(pa.timestamp("ns")).to_numpy().astype("datetime64[ns]").astype(np.int64)
        return t, values, True
    if pa.types.is_integer(kind):
        return times.to_numpy().astype(np.int64, copy=False), values, False
    if pa.types.is_floating(kind):
        return times.to_numpy().astype(np.float64, copy=False), values, False
    return None  # strings: date-times pyarrow does not know, or bad cells; the slow path says which


def _read_slow(lay: Layout, time_col: int, value_cols: list[int]) -> tuple[np.ndarray, np.ndarray, bool]:
    """Line by line: every row checked, the first bad one named by its line and column."""
    width = len(lay.names)
    times: list = []
    values: list[list[float]] = []
    iso = None
    for number, line in enumerate(lay.lines[lay.first_data_line - 1:], start=lay.first_data_line):
        if not line.strip() or _is_comment(line):
            continue
        cells = _cells(line, lay.delimiter)
        if len(cells) == width + 1 and not cells[-1].strip():
            cells = cells[:-1]
        if len(cells) != width:
            raise RecordError(f"{lay.path}: line {number} has {len(cells)} fields, the header {width}")
        cell = cells[time_col].strip()
        if iso is None:
            iso = bool(_ISO.match(cell))
        if iso:
            try:
                times.append(_iso_ns(cell))
            except ValueError:
                raise RecordError(f"{lay.path}: line {number}, column {lay.names[time_col]!r}: {cell!r} is not an "
                                  "ISO-8601 date-time") from None
        else:
            t = _number(cell, lay.decimal_comma)
            if t is None:
                raise RecordError(f"{lay.path}: line {number}, column {lay.names[time_col]!r}: {cell!r} is not a "
                                  "number")
            times.append(int(cell) if re.fullmatch(r"-?\d+", cell) else t)
        row = []
        for k in value_cols:
            v = _number(cells[k], lay.decimal_comma)
            if v is None:
                raise RecordError(f"{lay.path}: line {number}, column {lay.names[k]!r}: {cells[k].strip()!r} is not "
                                  "a number")
            row.append(v)
        values.append(row)
    if iso:
        t_arr = np.asarray(times, dtype=np.int64)
    elif times and all(isinstance(t, int) for t in times):
        t_arr = np.asarray(times, dtype=np.int64)
    else:
        t_arr = np.asarray(times, dtype=np.float64)
    return t_arr, np.asarray(values, dtype=float).reshape(-1, len(value_cols)), bool(iso)


def data_line(lay: Layout, row: int) -> int:
    """The 1-based line number of data row ``row`` (0-based), skipping blank and comment lines."""
    k = -1
    for number, line in enumerate(lay.lines[lay.first_data_line - 1:], start=lay.first_data_line):
        if not line.strip() or _is_comment(line):
            continue
        k += 1
        if k == row:
            return number
    return lay.first_data_line + row


def write_table(stream: io.TextIOBase, header: list[str], columns: list[np.ndarray], formats: list[str],
                delimiter: str = ",", decimal_comma: bool = False, preamble: list[str] = ()) -> None:
    """Write columns (each (N,)) as a text table, in blocks (an hour at 1 kHz in a few seconds)."""
    for line in preamble:
        stream.write(line + "\n")
    stream.write(delimiter.join(header) + "\n")
    fmt = delimiter.join(formats) + "\n"
    n = columns[0].size
    for lo in range(0, n, 100_000):
        hi = min(lo + 100_000, n)
        rows = zip(*(c[lo:hi].tolist() for c in columns))
        block = "".join(fmt % row for row in rows)
        stream.write(block.replace(".", ",") if decimal_comma else block)
