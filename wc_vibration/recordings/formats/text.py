"""Text tables: any file no other format claims (CSV, TSV, whitespace or semicolon separated, with or without a
header, units and title rows), laid out by the one text engine (:mod:`..text`) and read by the table reader
(:mod:`..table`); the columns of one file are read in one pass (:func:`read_all`)."""

from __future__ import annotations

from pathlib import Path

from .. import text
from ..record import Record
from ..spec import Spec
from ..table import from_table

NAME = "text"


def is_format(path: Path) -> bool:
    """Every path: the last format asked (a missing file or a binary one is refused by the engine, naming it)."""
    return True


def read(spec: Spec) -> Record:
    """The record of a text table's columns."""
    return read_all([spec])[0]


def read_all(specs: list[Spec]) -> list[Record]:
    """The records of several column choices of one file, its layout found once."""
    lay = text.layout(specs[0].path)
    return [from_table(spec, lay) for spec in specs]
