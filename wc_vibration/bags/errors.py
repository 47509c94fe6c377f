"""The bags package's errors: a bag that cannot be read or written, a CDR buffer that is not a message, a replay
that cannot run as asked."""

from __future__ import annotations

from ..core.errors import WcVibrationError


class BagError(WcVibrationError, ValueError):
    """A bag that is missing, unreadable, truncated, lacks a topic or cannot be written."""


class CdrError(WcVibrationError, ValueError):
    """A buffer that is not a complete CDR message of the expected layout."""


class ReplayError(BagError):
    """Bad replay options or a bag that cannot be replayed as asked."""
