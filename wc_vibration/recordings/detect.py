"""What a recording's path holds, told by its content (magic bytes, a bag's metadata, a zip's members), not by
its name: the reader :func:`wc_vibration.recordings.read` hands it to.

Kinds: ``bag`` (a rosbag2 directory, an MCAP or SQLite 3 file), ``export`` (an app's folder or zip of CSVs:
Sensor Logger, phyphox), ``tdms`` (NI), ``wav``, ``excel`` (xlsx, xlsm, xls, ods), ``text`` (any other
file: a table for :mod:`.text`).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

EXCEL_SUFFIXES = (".xlsx", ".xlsm", ".xlsb", ".xls", ".ods")
KINDS = ("bag", "export", "tdms", "wav", "excel", "text")
_MAGIC = ((b"\x89MCAP", "bag"), (b"SQLite format 3\0", "bag"), (b"TDSm", "tdms"), (b"TDSh", "tdms"),
          (b"\xd0\xcf\x11\xe0", "excel"))


def is_bag_dir(path: Path) -> bool:
    """Whether a directory is a rosbag2 bag (its metadata.yaml, or the storage files of one)."""
    return (path / "metadata.yaml").is_file() or any(path.glob("*.mcap")) or any(path.glob("*.db3"))


def kind(path: str | Path) -> str:
    """The kind of ``path`` (one of :data:`KINDS`); a path that does not exist is judged by its suffix (a bag's
    ``.mcap`` / ``.db3``, else ``text``) so that the reader's error names it."""
    p = Path(path)
    if p.is_dir():
        return "bag" if is_bag_dir(p) else "export"
    if not p.is_file():
        return "bag" if p.suffix in (".mcap", ".db3") else "text"
    try:
        with open(p, "rb") as stream:
            head = stream.read(16)
    except OSError:
        return "text"  # the text reader names the error
    for magic, name in _MAGIC:
        if head.startswith(magic):
            return name
    if head[:4] in (b"RIFF", b"RF64") and head[8:12] == b"WAVE":
        return "wav"
    if head.startswith(b"PK\x03\x04"):
        try:
            with zipfile.ZipFile(p) as z:
                members = set(z.namelist())
        except (zipfile.BadZipFile, OSError):  # the reader says the zip is damaged
            return "excel" if p.suffix.lower() in EXCEL_SUFFIXES else "export"
        if "xl/workbook.xml" in members or "content.xml" in members and "mimetype" in members:
            return "excel"
        return "export"
    return "text"
