"""The recordings package's error: a recording that cannot be read into a record."""

from __future__ import annotations

from ..core.errors import InputError


class RecordError(InputError):
    """A recording that cannot be read into a record: one line naming the file, the line and the column."""
