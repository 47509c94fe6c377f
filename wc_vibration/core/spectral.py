"""Transmissibility estimation from measured (or streamed) input/output signals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from .errors import InputError


@dataclass(frozen=True)
class Estimate:
    """H1 transmissibility estimate: frequencies (Hz), |H1| and coherence, each shape (nf,)."""

    frequency_hz: np.ndarray
    magnitude: np.ndarray
    coherence: np.ndarray


def h1_transmissibility(
    reference: np.ndarray, response: np.ndarray, fs_hz: float, segment_s: float = 4.0,
    overlap: float = 0.5, fmax_hz: float | None = None,
) -> Estimate:
    """``H1 = G_xy / G_xx`` and coherence between ``reference`` x and ``response`` y (Welch, Hann).

    Parameters
    ----------
    reference, response : ndarray, shape (N,)
        Equally sampled signals, e.g. frame and seat acceleration (m/s^2).
    fs_hz : float
        Sampling rate.
    segment_s : float
        Welch segment length (s); 4 s resolves 0.25 Hz.
    overlap : float
        Segment overlap fraction in [0, 1).
    fmax_hz : float, optional
        Keep bins up to this frequency.
    """
    x = np.asarray(reference, dtype=float)
    y = np.asarray(response, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise InputError(f"reference and response must be equal 1-D arrays, got {x.shape} and {y.shape}")
    if not 0.0 <= overlap < 1.0:
        raise InputError(f"overlap {overlap!r} must be in [0, 1)")
    nperseg = int(round(segment_s * fs_hz))
    if nperseg < 8 or nperseg > x.size:
        raise InputError(f"segment of {segment_s:g} s at {fs_hz:g} Hz needs {nperseg} samples; have {x.size}")
    noverlap = int(overlap * nperseg)
    f, gxx = scipy.signal.welch(x, fs_hz, window="hann", nperseg=nperseg, noverlap=noverlap)
    _, gyy = scipy.signal.welch(y, fs_hz, window="hann", nperseg=nperseg, noverlap=noverlap)
    _, gxy = scipy.signal.csd(x, y, fs_hz, window="hann", nperseg=nperseg, noverlap=noverlap)
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = np.where(gxx > 0, np.abs(gxy) / gxx, 0.0)
        coherence = np.where(gxx * gyy > 0, np.abs(gxy) ** 2 / (gxx * gyy), 0.0)
    keep = f <= fmax_hz if fmax_hz is not None else slice(None)
    return Estimate(f[keep], h1[keep], coherence[keep])
