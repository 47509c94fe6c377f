"""The command line's error: a bad combination of arguments."""

from __future__ import annotations

from ..core.errors import WcVibrationError


class CliError(WcVibrationError, ValueError):
    """A bad combination of command-line arguments."""
