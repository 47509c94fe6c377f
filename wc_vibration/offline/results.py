"""The results of a study: a folder of Parquet part files (a pyarrow dataset), one file per finished task.

``pyarrow.parquet.read_table(folder)`` (or pandas' ``read_parquet``) reads them as one table. A part is written
to a hidden temporary file and renamed, so a folder never holds half a part: an interrupted study leaves only
complete parts behind. Every row carries the study file's SHA-256; a folder is only ever continued by the same
study file.
"""

from __future__ import annotations

import time
import uuid
from pathlib import Path
from typing import Any

from ..core.files import atomic_file
from .study_file import TEXT_METRICS, Study
from .errors import ResultsError

#: Column types of every row; the metrics a study asks for follow (text for zones and bands, else float64).
BASE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("case_id", "string"), ("status", "string"), ("error", "string"), ("set", "string"), ("excitation", "string"),
    ("kind", "string"), ("path", "string"), ("topic", "string"), ("input_type", "string"), ("point", "string"),
    ("recorded_on", "string"), ("course", "string"), ("speed_m_s", "float64"), ("seed", "int64"), ("samples", "int64"),
    ("duration_s", "float64"), ("occupant", "string"), ("seated_mass_kg", "float64"), ("body_mass_kg", "float64"),
    ("occupant_scale", "float64"), ("cushion", "string"), ("cushion_label", "string"), ("cushion_kind", "string"),
    ("damping", "float64"), ("stiffness", "float64"), ("mass", "float64"), ("hours", "float64"),
    ("gap_restarts", "int64"), ("max_static_deflection_m", "float64"))
TAIL_COLUMNS: tuple[tuple[str, str], ...] = (("package_version", "string"), ("study_sha256", "string"))


def schema(metrics: tuple[str, ...]):
    """The pyarrow schema of a study's rows."""
    import pyarrow as pa

    types = {"string": pa.string(), "float64": pa.float64(), "int64": pa.int64()}
    columns = list(BASE_COLUMNS) + [(m, "string" if m in TEXT_METRICS else "float64") for m in metrics] \
        + list(TAIL_COLUMNS)
    return pa.schema([(name, types[kind]) for name, kind in columns])


def read(path: str | Path):
    """Every row of a results folder as one pyarrow Table, sorted by case id; ResultsError if unreadable."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    parts = sorted(path.glob("part-*.parquet")) if path.is_dir() else []
    if not parts:
        raise ResultsError(f"{path}: no study results (a folder of part-*.parquet files) here")
    tables = []
    for part in parts:
        try:
            tables.append(pq.read_table(part))
        except (OSError, pa.ArrowException) as err:
            raise ResultsError(f"{part}: not a readable Parquet file ({err})") from None
    table = pa.concat_tables(tables, promote_options="default")
    return table.sort_by("case_id")


class ResultStore:
    """Writes a study's rows as part files into ``path`` (a folder) and knows which cases are done.

    Without ``resume`` the folder must not hold results yet. With it, the rows there must come from the same
    study file; the cases that failed are taken out (their part files rewritten) so that they run again.
    """

    def __init__(self, path: str | Path, study: Study, resume: bool, force: bool = False) -> None:
        self.path = Path(path)
        self.study = study
        self.schema = schema(study.metrics)
        if self.path.exists() and not self.path.is_dir():
            raise ResultsError(f"{self.path}: exists and is not a results folder")
        parts = sorted(self.path.glob("part-*.parquet")) if self.path.is_dir() else []
        if force and parts:
            others = [p.name for p in self.path.iterdir() if not (p.name.startswith("part-") or
                                                                  p.name.startswith(".part-"))]
            if others:
                raise ResultsError(f"{self.path}: --force replaces a results folder, but this one also holds "
                                   f"{others[0]!r}: remove it yourself")
            for part in parts:
                part.unlink()
            parts = []
        if parts and not resume:
            raise ResultsError(f"{self.path}: holds results already; add --resume to go on, --force to replace them, "
                               "or choose another --out")
        self.path.mkdir(parents=True, exist_ok=True)
        for stale in self.path.glob(".part-*.partial-*"):
            stale.unlink()  # a part an interrupted run had not finished writing
        if parts:
            self._check_and_drop_failures(parts)

    def _check_and_drop_failures(self, parts: list[Path]) -> None:
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        for part in parts:
            table = pq.read_table(part)
            shas = set(table.column("study_sha256").to_pylist())
            if shas != {self.study.sha256}:
                raise ResultsError(f"{self.path}: was written by a different study file (SHA-256 "
                                   f"{sorted(shas)[0][:12]}..., this one {self.study.sha256[:12]}...); resume with the "
                                   "file that wrote it, --force to replace its results, or another --out")
            failed = pc.equal(table.column("status"), "error")
            if pc.any(failed).as_py():
                kept = table.filter(pc.invert(failed))
                if kept.num_rows:
                    self._write_table(kept, part.name)
                else:
                    part.unlink()

    def done(self) -> set[str]:
        """Case ids already in the folder."""
        import pyarrow.parquet as pq

        ids: set[str] = set()
        for part in self.path.glob("part-*.parquet"):
            ids.update(pq.read_table(part, columns=["case_id"]).column("case_id").to_pylist())
        return ids

    def read(self):
        """Every row so far (a pyarrow Table), or None when there is none."""
        try:
            return read(self.path)
        except ResultsError:
            return None

    def write(self, rows: list[dict[str, Any]]) -> None:
        """Rows of one finished task as a new part file."""
        import pyarrow as pa

        if rows:
            self._write_table(pa.Table.from_pylist(rows, schema=self.schema), new_part_name())

    def _write_table(self, table, name: str) -> None:
        import pyarrow.parquet as pq

        metadata = {b"wc_vibration.study": self.study.text.encode(), b"wc_vibration.study_file":
                    str(self.study.path).encode()}
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **metadata})
        with atomic_file(self.path / name) as partial:
            pq.write_table(table, partial)


def new_part_name() -> str:
    """A unique part file name (parts written by several runs never collide)."""
    return f"part-{time.strftime('%Y%m%dT%H%M%S')}-{uuid.uuid4().hex[:12]}.parquet"
