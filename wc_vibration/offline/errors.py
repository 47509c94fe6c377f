"""The offline workflows' errors: a study that cannot run as asked, a results folder that cannot be used."""

from __future__ import annotations

from ..core.errors import WcVibrationError


class StudyError(WcVibrationError, ValueError):
    """A study that cannot run as asked (results of another study, workers that cannot see a bag, ...)."""


class ResultsError(WcVibrationError, ValueError):
    """A results folder that cannot be used (another study's, unreadable, or present without --resume)."""
