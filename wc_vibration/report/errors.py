"""The report's error: a page that cannot be made or written."""

from __future__ import annotations

from ..core.errors import WcVibrationError


class ReportError(WcVibrationError, ValueError):
    """A page that cannot be made or written: the reason, in one line."""
