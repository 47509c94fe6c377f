"""The checks every whole-record function of the core makes of its input, in one place: a 1-D record of enough
finite samples and a sampling rate that is a rate. Each raises InputError naming what it was given."""

from __future__ import annotations

import numpy as np

from .errors import InputError


def finite_record(values, what: str = "record", min_samples: int = 2) -> np.ndarray:
    """``values`` as a float array of shape (N,), N >= ``min_samples``, every sample finite.

    Raises
    ------
    InputError
        Naming ``what``, the shape given, or how many samples are not finite.
    """
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.size < min_samples:
        many = f"{min_samples} samples" if min_samples > 1 else "1 sample"
        raise InputError(f"{what} must be a 1-D array of at least {many}, got shape {x.shape}")
    finite_samples(x, what)
    return x


def finite_samples(x: np.ndarray, what: str = "record") -> np.ndarray:
    """``x`` (any shape) unchanged when every value is finite; InputError counting those that are not."""
    if not np.all(np.isfinite(x)):
        raise InputError(f"{what} holds {int(np.count_nonzero(~np.isfinite(x)))} non-finite samples")
    return x


def sample_rate(fs_hz: float) -> float:
    """``fs_hz`` when it is a finite rate > 0 [Hz]; InputError naming it otherwise."""
    if not (np.isfinite(fs_hz) and fs_hz > 0):
        raise InputError(f"sampling rate {fs_hz!r} Hz must be finite and > 0")
    return float(fs_hz)
