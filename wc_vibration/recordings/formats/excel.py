"""Excel and OpenDocument workbooks, through fastexcel (imported when a file is read), which reads into Arrow;
openpyxl, pure Python, took 14x as long for a 60,000-row sheet here.

A sheet (``--sheet``, else the one an app's layout names, else the only one with a table) read as a text table
is: the header row found under any title rows, a unit row beside it, the same app layouts (:mod:`..apps`), the
table reader's rules (:mod:`..table`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import apps, text
from ..channels import open_with
from ..probe import head, is_workbook_zip
from ..record import Record
from ..errors import RecordError
from ..table import from_table

NAME = "excel"


def is_format(path: Path) -> bool:
    """An xlsx/xlsm/ods workbook (a zip holding one), an xls (an OLE2 file), or a damaged zip named like one."""
    return head(path, 4) == b"\xd0\xcf\x11\xe0" or is_workbook_zip(path)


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


def read(spec) -> Record:
    """The record of a workbook's sheet."""
    path = Path(spec.path)
    reader = open_with(path, "fastexcel", "fastexcel", "workbook", lambda lib: lib.read_excel(path))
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
    record = from_table(spec, chosen, None, f"{path} sheet {chosen.sheet!r}")
    record.read_as = f"sheet {chosen.sheet!r}"
    record.notes.insert(0, f"workbook: sheet {chosen.sheet!r} of {len(sheets)} ({', '.join(sheets)})")
    return record
