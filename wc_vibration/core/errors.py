"""Exceptions of the numerical core.

Every exception subclasses a builtin so callers that only know ``ValueError`` still catch it,
and every message names the offending value.
"""

from __future__ import annotations


class WcVibrationError(Exception):
    """Base of all wc_vibration errors."""


class ModelError(WcVibrationError, ValueError):
    """A model parameter is missing, not finite, not positive or beyond its bound."""


class ConfigError(WcVibrationError, ValueError):
    """A configuration file cannot be found, read or understood."""


class UnknownCushionError(ConfigError, KeyError):
    """A cushion preset name that is not in config/cushions.yaml."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class InputError(WcVibrationError, ValueError):
    """An input sample or block that cannot be integrated (NaN, stamp order, shape)."""


class CalibrationError(WcVibrationError, ValueError):
    """Measurements or targets that cannot be calibrated against (too short, incoherent, unreachable)."""


class OutputError(WcVibrationError, ValueError):
    """An output that cannot be written where asked (it exists and must not be replaced, its folder is missing)."""
