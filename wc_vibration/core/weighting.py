"""ISO 2631-1 / ISO 8041 frequency weightings Wk, Wd, Wc, Wb: analog response and digital filters.

The analog weighting is the product of four stages (ISO 2631-1 Annex A),
``H = Hh Hl Ht Hs`` with ``Q1 = Q2 = 1/sqrt(2)``::

    Hh = 1 / (1 + w1/(Q1 s) + (w1/s)^2)                       band limit, high pass at f1
    Hl = 1 / (1 + s/(Q2 w2) + (s/w2)^2)                       band limit, low pass at f2
    Ht = K (1 + s/w3) / (1 + s/(Q4 w4) + (s/w4)^2)            acceleration-velocity transition
    Hs = (w5/w6)^2 (1 + s/(Q5 w5) + (s/w5)^2) / (1 + s/(Q6 w6) + (s/w6)^2)   upward step

Digitally each stage is its own second-order section, obtained by the bilinear transform pre-warped at
that stage's own corner frequency, so each corner lands where the standard puts it whatever the rate.
One high-order transfer function is not used (its coefficients lose all precision at kHz rates), nor a
single un-warped bilinear transform (57 % low at 80 Hz when sampling at 256 Hz). A stage whose corner
lies above 0.45 of the sampling rate (the 100 Hz band limit at 100-200 Hz sampling) cannot be placed and
is left out; its effect below Nyquist is then the error :func:`digital_error` reports. For offline work
:func:`apply_exact` applies the analog response itself in the frequency domain.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.fft
import scipy.signal

from .errors import InputError
from .records import finite_record

Q_BAND = 1 / np.sqrt(2)


@dataclass(frozen=True)
class Weighting:
    """Parameters of one ISO 2631-1 weighting (frequencies in Hz); ``f5 is None`` means no upward step."""

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float | None = None
    q5: float | None = None
    f6: float | None = None
    q6: float | None = None
    k: float = 1.0


# ISO 2631-1:1997 Table A.2 (as quoted in the issue): Wk vertical seated, Wd horizontal, Wc the backrest's
# fore-aft axis, Wb (ISO 2631-4).
WEIGHTINGS: dict[str, Weighting] = {
    "wk": Weighting("wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1.0),
    "wd": Weighting("wd", 0.4, 100.0, 2.0, 2.0, 0.63),
    "wc": Weighting("wc", 0.4, 100.0, 8.0, 8.0, 0.63),
    "wb": Weighting("wb", 0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.9, 4.0, 0.95, 1.024),
}

# One-third-octave nominal frequencies 0.5-80 Hz (ISO 2631-1 Table 3 rows).
NOMINAL_HZ = np.array([0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0,
                       20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0])


def get(name: str) -> Weighting:
    """The weighting called ``name`` (wk, wd, wc, wb); InputError listing the valid names otherwise."""
    try:
        return WEIGHTINGS[name.lower()]
    except KeyError:
        raise InputError(f"unknown weighting {name!r}; valid: {', '.join(WEIGHTINGS)}") from None


def _stages(w: Weighting) -> list[tuple[str, list[float], list[float], float]]:
    """Analog stages as (name, numerator, denominator in s, highest-order first; corner in Hz)."""
    w1, w2, w3, w4 = (2 * np.pi * f for f in (w.f1, w.f2, w.f3, w.f4))
    stages = [
        ("high_pass", [1.0, 0.0, 0.0], [1.0, w1 / Q_BAND, w1 ** 2], w.f1),
        ("low_pass", [w2 ** 2], [1.0, w2 / Q_BAND, w2 ** 2], w.f2),
        ("transition", [w.k * w4 ** 2 / w3, w.k * w4 ** 2], [1.0, w4 / w.q4, w4 ** 2], w.f4),
    ]
    if w.f5 is not None:
        w5, w6 = 2 * np.pi * w.f5, 2 * np.pi * w.f6
        # (w5/w6)^2 (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) = (s^2 + w5/Q5 s + w5^2)/(s^2 + ...)
        stages.append(("step", [1.0, w5 / w.q5, w5 ** 2], [1.0, w6 / w.q6, w6 ** 2], np.sqrt(w.f5 * w.f6)))
    return stages


def analog_response(weighting: str | Weighting, f_hz: np.ndarray) -> np.ndarray:
    """Complex analog weighting at frequencies ``f_hz`` (Hz), shape as ``f_hz``."""
    w = get(weighting) if isinstance(weighting, str) else weighting
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    num_all, den_all = np.ones(1), np.ones(1)
    for _, num, den, _ in _stages(w):  # one rational function: two polynomial evaluations, not one per stage
        num_all, den_all = np.polymul(num_all, num), np.polymul(den_all, den)
    return np.polyval(num_all, s) / np.polyval(den_all, s)


def factor(weighting: str, f_hz: np.ndarray) -> np.ndarray:
    """|W(f)|: the weighting factor of ISO 2631-1 Table 3 at ``f_hz``."""
    return np.abs(analog_response(weighting, f_hz))


def sos(weighting: str | Weighting, fs_hz: float) -> np.ndarray:
    """Second-order sections of the digital weighting at ``fs_hz``, shape (n_stages, 6).

    Each analog stage is mapped by the bilinear transform pre-warped at its corner frequency; a stage
    whose corner is above 0.45 fs is omitted (see the module docstring).
    """
    w = get(weighting) if isinstance(weighting, str) else weighting
    if not (np.isfinite(fs_hz) and fs_hz > 0):
        raise InputError(f"sampling rate {fs_hz!r} Hz must be finite and > 0")
    sections = []
    for _, num, den, corner in _stages(w):
        if corner >= 0.45 * fs_hz:
            continue
        # Pre-warp: scale s so that the analog corner maps exactly onto the digital one.
        wc = 2 * np.pi * corner
        scale = wc / np.tan(wc / (2 * fs_hz)) / (2 * fs_hz)  # bilinear uses s = 2 fs (z-1)/(z+1); this scales it
        b, a = scipy.signal.bilinear(np.asarray(num, dtype=float), np.asarray(den, dtype=float), fs_hz * scale)
        b, a = np.pad(b, (3 - len(b), 0)), np.pad(a, (3 - len(a), 0))
        sections.append(np.concatenate([b / a[0], a / a[0]]))
    return np.array(sections)


def digital_response(weighting: str, fs_hz: float, f_hz: np.ndarray) -> np.ndarray:
    """Complex response of :func:`sos` at ``f_hz`` (Hz)."""
    _, h = scipy.signal.sosfreqz(sos(weighting, fs_hz), worN=np.asarray(f_hz, dtype=float), fs=fs_hz)
    return h


def digital_error(weighting: str, fs_hz: float, f_hz: np.ndarray | None = None) -> float:
    """Largest relative magnitude error of the digital weighting over 0.5 Hz .. min(80 Hz, 0.45 fs)."""
    if f_hz is None:
        f_hz = np.geomspace(0.5, min(80.0, 0.45 * fs_hz), 400)
    return float(np.max(np.abs(np.abs(digital_response(weighting, fs_hz, f_hz)) / factor(weighting, f_hz) - 1)))


def apply(weighting: str, signal: np.ndarray, fs_hz: float) -> np.ndarray:
    """Weighted signal by the digital sections (causal, as a logger would), shape as ``signal``."""
    x = finite_record(signal, "signal", min_samples=1)
    return scipy.signal.sosfilt(sos(weighting, fs_hz), x)


def apply_exact(weighting: str, signal: np.ndarray, fs_hz: float) -> np.ndarray:
    """Weighted signal by the analog response applied in the frequency domain (offline).

    The record is zero-padded to at least twice its length, so the filter's response does not wrap around,
    and on to the next length ``scipy.fft`` transforms fast (``next_fast_len``): a record of N = k·rate + 1
    samples (every course bag) or a prime N otherwise costs several times an N log N transform. The
    transforms use every core (``workers=-1``): pass channels as columns (N, channels) to weight them at once.
    """
    x = np.asarray(signal, dtype=float)
    if x.ndim not in (1, 2) or x.shape[0] == 0:
        raise InputError(f"signal must be a non-empty array of shape (N,) or (N, channels), got {x.shape}")
    size = x.shape[0]
    n = scipy.fft.next_fast_len(2 * size, real=True)
    h = _response_on_grid(get(weighting).name, n, float(fs_hz))
    spectrum = scipy.fft.rfft(x, n, axis=0, workers=-1) * (h if x.ndim == 1 else h[:, None])
    return scipy.fft.irfft(spectrum, n, axis=0, workers=-1)[:size]


@functools.lru_cache(maxsize=4)
def _response_on_grid(weighting: str, n: int, fs_hz: float) -> np.ndarray:
    """The analog response on the rfft grid of an n-point transform (cached: comparing cushions weights
    records of one length many times, and evaluating the response costs more than the transforms)."""
    h = analog_response(weighting, scipy.fft.rfftfreq(n, 1 / fs_hz))
    h.flags.writeable = False
    return h


class StreamingWeighting:
    """The digital weighting applied sample by sample or block by block, keeping the filter state."""

    def __init__(self, weighting: str, fs_hz: float) -> None:
        self.sos = sos(weighting, fs_hz)
        self.zi = np.zeros((self.sos.shape[0], 2))

    def block(self, x: np.ndarray) -> np.ndarray:
        """Weighted samples of ``x``, shape (N,)."""
        y, self.zi = scipy.signal.sosfilt(self.sos, np.asarray(x, dtype=float), zi=self.zi)
        return y

    def reset(self) -> None:
        self.zi[:] = 0.0

    def drain(self) -> np.ndarray:
        """End of a record: nothing is held back (the sections have no lag); restarts the filter."""
        self.reset()
        return np.empty(0)


class ExactStreamingWeighting:
    """The analog weighting applied to a stream as exactly as :func:`apply_exact` applies it offline.

    The filter is the discrete impulse response of the analog response sampled up to Nyquist (the inverse
    FFT of H on a fine grid), kept from ``-lead_s`` to ``history_s``: its band-limiting ringing reaches
    both ways, so outputs come ``lead_s`` late. :meth:`block` convolves by FFT (overlap-add) and returns
    only final samples, i.e. the weighted signal up to ``lead_s`` before the newest input. Unlike the
    second-order sections this has no frequency warping at low rates (the live node's choice).

    Parameters
    ----------
    weighting : str
    fs_hz : float
    history_s, lead_s : float
        Causal and non-causal lengths kept [s]; the defaults leave < 1e-4 of the response's energy out.
    """

    def __init__(self, weighting: str, fs_hz: float, history_s: float = 20.0, lead_s: float = 2.0) -> None:
        if not (np.isfinite(fs_hz) and fs_hz > 0):
            raise InputError(f"sampling rate {fs_hz!r} Hz must be finite and > 0")
        causal, lead = max(int(round(history_s * fs_hz)), 1), max(int(round(lead_s * fs_hz)), 1)
        n_fft = 1 << int(np.ceil(np.log2(4 * (causal + lead))))
        h = np.fft.irfft(analog_response(weighting, np.fft.rfftfreq(n_fft, 1 / fs_hz)), n_fft)
        self.taps = np.concatenate([h[-lead:], h[:causal]])  # taps[j] is the response at lag j - lead
        self.delay = lead
        self.fs_hz = float(fs_hz)
        self.reset()

    def response(self, f_hz: np.ndarray) -> np.ndarray:
        """Complex frequency response of the FIR at ``f_hz`` (Hz), the ``lead_s`` delay taken out."""
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        lags = np.arange(self.taps.size) - self.delay
        return np.exp(-2j * np.pi * np.outer(f, lags) / self.fs_hz) @ self.taps

    def reset(self) -> None:
        self._carry = np.zeros(self.taps.size - 1)
        self._skip = self.delay  # the first outputs belong to times before the stream began

    def drain(self) -> np.ndarray:
        """End of a record: the weighted samples still held back (the last ``delay`` inputs, or all of them
        if fewer came), as if the record were followed by zeros, as :func:`apply_exact` treats its ends.
        Restarts the filter."""
        out = self._carry[self._skip:self.delay].copy()
        self.reset()
        return out

    def block(self, x: np.ndarray) -> np.ndarray:
        """Weighted samples that became final with ``x`` (N,): those of inputs up to ``delay`` samples before
        the last one; fewer than N at the start, N in the steady state."""
        x = np.asarray(x, dtype=float)
        if x.size == 0:
            return x
        full = scipy.signal.oaconvolve(x, self.taps)
        full[: self._carry.size] += self._carry
        out, self._carry = full[: x.size], full[x.size:]
        if self._skip:
            cut = min(self._skip, out.size)
            out, self._skip = out[cut:], self._skip - cut
        return out
