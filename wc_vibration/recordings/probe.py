"""What a path holds, told by its content (magic bytes, a bag's metadata, a zip's members), not by its name: the
small reads the formats' ``is_format`` make (:mod:`.formats`). No format library is imported here."""

from __future__ import annotations

import zipfile
from pathlib import Path

EXCEL_SUFFIXES = (".xlsx", ".xlsm", ".xlsb", ".xls", ".ods")
BAG_SUFFIXES = (".mcap", ".db3")
BAG_MAGIC = (b"\x89MCAP", b"SQLite format 3\0")


def head(path: Path, size: int = 16) -> bytes:
    """The first ``size`` bytes of a file; b"" for a folder, a missing or an unreadable file (its reader names
    the error)."""
    try:
        with open(path, "rb") as stream:
            return stream.read(size)
    except OSError:
        return b""


def is_bag_dir(path: Path) -> bool:
    """Whether a directory is a rosbag2 bag (its metadata.yaml, or the storage files of one)."""
    return (path / "metadata.yaml").is_file() or any(path.glob("*.mcap")) or any(path.glob("*.db3"))


def is_bag(path: str | Path) -> bool:
    """A rosbag2 directory, an MCAP or SQLite 3 file; a path that does not exist by its suffix (``.mcap``, ``.db3``),
    so that the bag reader's error names it."""
    p = Path(path)
    if p.is_dir():
        return is_bag_dir(p)
    if not p.exists():
        return p.suffix in BAG_SUFFIXES
    return head(p).startswith(BAG_MAGIC)


def zip_members(path: Path) -> set[str] | None:
    """The member names of a zip file; None for a file that is no zip or a damaged one."""
    if not head(path, 4).startswith(b"PK\x03\x04"):
        return None
    try:
        with zipfile.ZipFile(path) as z:
            return set(z.namelist())
    except (zipfile.BadZipFile, OSError):
        return None


def is_workbook_zip(path: Path) -> bool:
    """A zip that is a workbook (xlsx, ods), or a damaged zip named like one (the workbook reader says so)."""
    if not head(path, 4).startswith(b"PK\x03\x04"):
        return False
    members = zip_members(path)
    if members is None:
        return path.suffix.lower() in EXCEL_SUFFIXES
    return "xl/workbook.xml" in members or ("content.xml" in members and "mimetype" in members)
