"""Transmissibility estimation from measured (or streamed) input/output signals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from .errors import InputError


@dataclass(frozen=True)
class Estimate:
    """H1 transmissibility estimate: frequencies (Hz), |H1|, coherence and the reference's PSD G_xx
    [(unit)^2/Hz], each shape (nf,)."""

    frequency_hz: np.ndarray
    magnitude: np.ndarray
    coherence: np.ndarray
    reference_psd: np.ndarray | None = None
    #: (sum of the segments' reference power)^2 / sum of its squares: how many segments really carry the
    #: excitation (a single step or shock makes it ~1, and the coherence of one segment is always 1).
    effective_segments: float | None = None


#: Fewer effective segments than this and the coherence says nothing (see :attr:`Estimate.effective_segments`).
MIN_EFFECTIVE_SEGMENTS = 4.0
#: Below this r.m.s. [m/s^2] over the band the reference carries no excitation (numerical residue of a
#: constant input): far below any accelerometer's noise (~0.03 m/s^2 for a MEMS IMU at 500 Hz).
MIN_REFERENCE_RMS = 1e-4


@dataclass(frozen=True)
class EstimatedPeak:
    """The peak of an :class:`Estimate`, and whether there is one to report.

    ``valid`` needs a broadband, sustained reference: r.m.s. over the band at least
    :data:`MIN_REFERENCE_RMS`; at least half the bins both excited (reference PSD within 60 dB of its
    maximum: a sine excites a few bins only) and coherent (>= ``min_coherence``); and the excitation spread
    over at least :data:`MIN_EFFECTIVE_SEGMENTS` Welch segments. The peak is taken over those bins.
    ``coherence`` is the mean over the band; ``reason`` says why an estimate is not valid.
    """

    valid: bool
    f_res_hz: float | None
    t_peak: float | None
    coherence: float
    reason: str


def estimated_peak(est: Estimate, fmin_hz: float = 0.5, min_coherence: float = 0.9) -> EstimatedPeak:
    """f_res and T_peak of the coherent bins of ``est`` above ``fmin_hz``, if the estimate is valid."""
    band = est.frequency_hz >= fmin_hz
    if not np.any(band):
        return EstimatedPeak(False, None, None, 0.0, f"no bin above {fmin_hz:g} Hz")
    mean_coherence = float(np.mean(est.coherence[band]))
    if est.reference_psd is not None:
        df = float(est.frequency_hz[1] - est.frequency_hz[0]) if est.frequency_hz.size > 1 else 1.0
        rms = float(np.sqrt(np.sum(est.reference_psd[band]) * df))
        if rms < MIN_REFERENCE_RMS:
            return EstimatedPeak(False, None, None, mean_coherence,
                                 f"no excitation: reference r.m.s. {rms:.2g} m/s^2 over the band")
    if est.effective_segments is not None and est.effective_segments < MIN_EFFECTIVE_SEGMENTS:
        return EstimatedPeak(False, None, None, mean_coherence,
                             f"not sustained: the excitation is in {est.effective_segments:.1f} effective Welch "
                             f"segments (a transient), need {MIN_EFFECTIVE_SEGMENTS:g}")
    good = band & (est.coherence >= min_coherence)
    if est.reference_psd is not None:
        good &= est.reference_psd >= 1e-6 * float(np.max(est.reference_psd[band]))
    if np.count_nonzero(good) < 0.5 * np.count_nonzero(band):
        return EstimatedPeak(False, None, None, mean_coherence,
                             f"not broadband: {np.count_nonzero(good)} of {np.count_nonzero(band)} bins excited "
                             f"and coherent (>= {min_coherence:g})")
    i = int(np.argmax(np.where(good, est.magnitude, -np.inf)))
    return EstimatedPeak(True, float(est.frequency_hz[i]), float(est.magnitude[i]), mean_coherence, "")


def h1_transmissibility(
    reference: np.ndarray, response: np.ndarray, fs_hz: float, segment_s: float = 4.0,
    overlap: float = 0.5, fmax_hz: float | None = None, window: str = "hann",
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
    window : str
        Window name for ``scipy.signal.get_window`` (default Hann).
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
    f, gxx, gyy, gxy, _ = welch_spectra(x, y, fs_hz, segment_s, overlap, window)
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = np.where(gxx > 0, np.abs(gxy) / gxx, 0.0)
        coherence = np.where(gxx * gyy > 0, np.abs(gxy) ** 2 / (gxx * gyy), 0.0)
    keep = f <= fmax_hz if fmax_hz is not None else slice(None)
    return Estimate(f[keep], h1[keep], coherence[keep], gxx[keep])


def welch_spectra(x: np.ndarray, y: np.ndarray, fs_hz: float, segment_s: float, overlap: float,
                  window: str = "hann") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Welch auto- and cross-spectra of equally sampled x and y, and the number of segments averaged.

    Returns
    -------
    f (nf,), G_xx (nf,), G_yy (nf,), G_xy (nf,, complex), n_segments
        One-sided densities as ``scipy.signal.welch`` / ``csd`` give them (constant detrend per segment).
    """
    nperseg = int(round(segment_s * fs_hz))
    noverlap = int(overlap * nperseg)
    f, gxx = scipy.signal.welch(x, fs_hz, window=window, nperseg=nperseg, noverlap=noverlap)
    _, gyy = scipy.signal.welch(y, fs_hz, window=window, nperseg=nperseg, noverlap=noverlap)
    _, gxy = scipy.signal.csd(x, y, fs_hz, window=window, nperseg=nperseg, noverlap=noverlap)
    return f, gxx, gyy, gxy, 1 + (x.size - nperseg) // (nperseg - noverlap)


class StreamingH1:
    """:func:`h1_transmissibility` over a sliding window of a stream, updated one Welch segment at a time.

    Samples are pushed as they come; each time a segment of ``segment_s`` is complete its Hann-windowed
    spectra are computed once (constant detrend, as ``scipy.signal.welch``) and kept while the segment
    lies within the last ``window_s``; :meth:`estimate` averages the kept spectra. The work is one FFT pair
    per segment step instead of a whole-window Welch per publication, so a live node never stalls on it.

    Stamps may jitter: each segment is read off the stream by linear interpolation on a uniform grid whose
    spacing is the median interval of the first segment. For uniformly stamped samples the grid falls on
    the samples, and the result equals :func:`h1_transmissibility` of the same window. A segment whose own
    median interval differs from that spacing by more than 5 % (the rate changed) restarts the estimate.

    Parameters
    ----------
    segment_s, overlap, fmax_hz
        As for :func:`h1_transmissibility`.
    window_s : float
        Length of the sliding window (s), at least one segment.
    """

    def __init__(self, segment_s: float = 4.0, overlap: float = 0.5, window_s: float = 30.0,
                 fmax_hz: float | None = None) -> None:
        if not 0.0 <= overlap < 1.0:
            raise InputError(f"overlap {overlap!r} must be in [0, 1)")
        if not (segment_s > 0 and window_s >= segment_s):
            raise InputError(f"window_s {window_s!r} must be at least segment_s {segment_s!r} > 0")
        self.segment_s, self.overlap, self.window_s, self.fmax_hz = segment_s, overlap, window_s, fmax_hz
        self.reset()

    def reset(self) -> None:
        """Forget every sample and segment (e.g. after a gap or a model switch)."""
        self._t: list[int] = []
        self._x: list[float] = []
        self._y: list[float] = []
        self._dt_ns: float | None = None
        self._start_ns: float | None = None
        self._segments: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []  # (end_ns, Pxx, Pyy, Pxy)

    @property
    def segments(self) -> int:
        """Number of segments in the current window."""
        return len(self._segments)

    def push(self, t_ns: int, x: float, y: float) -> None:
        """Add one sample (stamp in ns, reference, response)."""
        self._t.append(t_ns)
        self._x.append(x)
        self._y.append(y)
        if self._dt_ns is None or t_ns >= self._start_ns + (self._nperseg() - 1) * self._dt_ns:
            self._take_due()

    def push_block(self, t_ns: np.ndarray, x: np.ndarray, y: np.ndarray) -> None:
        """Add samples, shapes (N,)."""
        self._t.extend(np.asarray(t_ns, dtype=np.int64).tolist())
        self._x.extend(np.asarray(x, dtype=float).tolist())
        self._y.extend(np.asarray(y, dtype=float).tolist())
        self._take_due()

    def _take_due(self) -> None:
        while True:
            if self._dt_ns is None:
                if len(self._t) > 16 and self._t[-1] - self._t[0] >= self.segment_s * 1e9:
                    self._dt_ns = float(np.median(np.diff(self._t)))
                    self._start_ns = float(self._t[0])
                else:
                    return
            if self._t[-1] < self._start_ns + (self._nperseg() - 1) * self._dt_ns:
                return
            self._take_segment()

    def _nperseg(self) -> int:
        return int(round(self.segment_s * 1e9 / self._dt_ns))

    def _take_segment(self) -> None:
        n = self._nperseg()
        t = np.asarray(self._t, dtype=np.int64)
        grid = self._start_ns + self._dt_ns * np.arange(n)
        inside = (t >= grid[0]) & (t <= grid[-1])
        own = float(np.median(np.diff(t[inside]))) if np.count_nonzero(inside) > 2 else np.inf
        if abs(own - self._dt_ns) > 0.05 * self._dt_ns:  # start again from the end of this segment
            first = int(np.searchsorted(t, grid[-1]))
            kept = self._t[first:], self._x[first:], self._y[first:]
            self.reset()
            self._t, self._x, self._y = (list(k) for k in kept)
            return
        x = np.interp(grid, t, self._x)
        y = np.interp(grid, t, self._y)
        window = scipy.signal.get_window("hann", n)
        fx = np.fft.rfft((x - x.mean()) * window)
        fy = np.fft.rfft((y - y.mean()) * window)
        end = float(grid[-1])
        self._segments.append((end, (fx.conj() * fx).real, (fy.conj() * fy).real, fx.conj() * fy))
        self._segments = [s for s in self._segments if s[0] > end - self.window_s * 1e9 + self.segment_s * 1e9 - 1]
        step = n - int(self.overlap * n)
        self._start_ns += step * self._dt_ns
        first = int(np.searchsorted(t, self._start_ns, side="right")) - 1
        if first > 0:
            del self._t[:first], self._x[:first], self._y[:first]

    def estimate(self) -> Estimate | None:
        """The H1 estimate over the window, or None before the first segment is complete."""
        if not self._segments:
            return None
        gxx = sum(s[1] for s in self._segments)
        gyy = sum(s[2] for s in self._segments)
        gxy = sum(s[3] for s in self._segments)
        f = np.fft.rfftfreq(self._nperseg(), self._dt_ns / 1e9)
        with np.errstate(divide="ignore", invalid="ignore"):
            h1 = np.where(gxx > 0, np.abs(gxy) / gxx, 0.0)
            coherence = np.where(gxx * gyy > 0, np.abs(gxy) ** 2 / (gxx * gyy), 0.0)
        keep = f <= self.fmax_hz if self.fmax_hz is not None else slice(None)
        # the same one-sided density scaling as scipy.signal.welch (Hann window power, fs)
        n = self._nperseg()
        window = scipy.signal.get_window("hann", n)
        scale = 2.0 * (self._dt_ns / 1e9) / (np.sum(window ** 2) * len(self._segments))
        power = np.array([float(np.sum(s[1])) for s in self._segments])
        effective = float(power.sum() ** 2 / np.sum(power ** 2)) if np.any(power > 0) else 0.0
        return Estimate(f[keep], h1[keep], coherence[keep], gxx[keep] * scale, effective)
