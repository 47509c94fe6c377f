"""Clocks of recordings: time units, jitter and gaps, and resampling onto a uniform grid.

Time columns come as seconds from the start, as s / ms / us / ns since the Unix epoch, or as ISO-8601
date-times (converted before they reach here). :func:`time_unit` decides a numeric column's unit: the one
the header names, else the one whose epoch magnitude fits (a value above 1e8 can only be a time since the
epoch), else the one that puts the median interval at a plausible accelerometer rate. What was decided is
always said (``notes``).

Phones and some loggers do not hold their rate: intervals vary by tens of percent. :func:`resample` puts
each piece of a record (between gaps) on a uniform grid by piecewise-cubic Hermite interpolation with
three-point (parabolic) slopes: exact for quadratics, local (a sample affects four intervals), and a
fraction of the cost of a global spline. Measured on the ISO figures (docs/recordings.md, ``test_clocks``):
a road-course record sampled at 200 Hz on a +-20 % jittered clock and resampled gives the seat a_w and VDV
of the uniformly sampled record within 0.1 %. The grid's interval is a whole number of nanoseconds (every
interval equal: the integrator's vectorised path). A target rate below the median first puts the record on a
uniform grid at the median rate and low-passes it (zero-phase 8th-order Butterworth at 0.4 x the target), so
nothing aliases. A gap (an interval above
``GAP_FACTOR`` medians) is never interpolated across: each piece gets its own grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from .checks import MIN_RATE_HZ
from .record import GAP_FACTOR, UNIFORM_TOLERANCE
from .errors import RecordError

#: Seconds per unit of a numeric time column.
SCALE_S = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: Rates [Hz] an accelerometer record plausibly has: a unit putting the median interval outside is refused
#: (below the lowest rate any ISO 2631-1 figure can use, :data:`checks.MIN_RATE_HZ`, or above 100 kHz).
PLAUSIBLE_RATE_HZ = (MIN_RATE_HZ, 100_000.0)
#: Rates preferred when a unit is guessed from the intervals alone (loggers, meters and phones).
TYPICAL_RATE_HZ = (20.0, 20_000.0)
#: A first time value above this can only be a time since the Unix epoch (1e8 s is 1973).
EPOCH_S = 1e8
#: Jitter (largest |interval / median - 1| of the 99th percentile) above which ``--resample auto`` resamples.
RESAMPLE_ABOVE = 0.01


@dataclass(frozen=True)
class Clock:
    """What a record's stamps look like: median rate [Hz], jitter (99th percentile of |d/median - 1|),
    the largest interval deviation, and the gaps as (index of the sample after the gap, length [s])."""

    rate_hz: float
    jitter: float
    worst: float
    gaps: tuple[tuple[int, float], ...]

    def describe(self) -> str:
        gaps = (f"; {len(self.gaps)} gap(s), longest {max(g for _, g in self.gaps):.3g} s" if self.gaps else "")
        return f"median rate {self.rate_hz:.6g} Hz, jitter +-{100 * self.jitter:.2g} % (p99){gaps}"


def time_unit(raw: np.ndarray, declared: str | None, where: str) -> tuple[str, str]:
    """The unit of numeric time values ``raw`` (N,) and how it was decided.

    ``declared`` is the unit given (``--time-unit``) or read from the header, or None. RecordError when the
    declared unit puts the rate outside :data:`PLAUSIBLE_RATE_HZ`, naming the unit that would fit.
    """
    step_rows = max(raw.size // 100_000, 1)  # the unit needs the typical interval only: a sample of them
    d = np.diff(raw[:(raw.size // step_rows) * step_rows].reshape(-1, step_rows)[:, :2], axis=1).ravel() \
        if step_rows > 1 else np.diff(raw)
    d = d.astype(np.float64)
    positive = d[d > 0]
    if positive.size == 0:
        raise RecordError(f"{where}: the time does not increase")
    step = float(np.median(positive))
    fits = [u for u, s in SCALE_S.items() if PLAUSIBLE_RATE_HZ[0] <= 1.0 / (step * s) <= PLAUSIBLE_RATE_HZ[1]]
    if declared is not None:
        rate = 1.0 / (step * SCALE_S[declared])
        if declared not in fits:
            better = [u for u in fits if TYPICAL_RATE_HZ[0] <= 1.0 / (step * SCALE_S[u]) <= TYPICAL_RATE_HZ[1]]
            hint = f"; --time-unit {better[0]} gives {1.0 / (step * SCALE_S[better[0]]):.4g} Hz" if better else ""
            raise RecordError(f"{where}: in {declared} the median interval {step:g} is {rate:.4g} Hz, not an "
                              f"accelerometer's rate{hint}")
        return declared, "as given"
    first = abs(float(raw[0]))
    if first >= EPOCH_S:  # since the epoch: the magnitude tells the unit (2026 is 1.8e9 s, 1.8e18 ns)
        for unit, low in (("ns", 1e17), ("us", 1e14), ("ms", 1e11), ("s", EPOCH_S)):
            if first >= low and unit in fits:
                return unit, "since the epoch, by magnitude"
    typical = [u for u in fits if TYPICAL_RATE_HZ[0] <= 1.0 / (step * SCALE_S[u]) <= TYPICAL_RATE_HZ[1]]
    if typical:
        return typical[0], "by the median interval"
    if fits:
        return fits[0], "by the median interval"
    raise RecordError(f"{where}: no time unit puts the median interval {step:g} at an accelerometer's rate "
                      f"({PLAUSIBLE_RATE_HZ[0]:g}-{PLAUSIBLE_RATE_HZ[1]:g} Hz)")


def to_ns(raw: np.ndarray, unit: str, overwrite: bool = False) -> np.ndarray:
    """Numeric times ``raw`` (N,) in ``unit`` as int64 ns (integers multiplied exactly, floats rounded);
    ``overwrite``: an int64 ``raw`` the caller no longer needs may hold the result."""
    if raw.dtype.kind in "iu":
        factor = round(SCALE_S[unit] * 1e9)
        into = raw if overwrite and raw.dtype == np.int64 and raw.flags.writeable else None
        return np.multiply(raw, np.int64(factor), dtype=np.int64, out=into)
    return np.round(raw.astype(np.float64) * (SCALE_S[unit] * 1e9)).astype(np.int64)


def uniform_ns(n: int, rate_hz: float, start_ns: int = 0) -> np.ndarray:
    """Stamps [ns] (n,) of ``n`` samples at ``rate_hz`` from ``start_ns`` (rows with no clock of their own)."""
    step = 1e9 / rate_hz
    if step == round(step):  # a whole number of ns (1 kHz, 2 kHz, 100 Hz ...): integer arithmetic, no rounding
        out = np.arange(n, dtype=np.int64)
        out *= int(step)
        out += start_ns
        return out
    return start_ns + np.round(np.arange(n) * step).astype(np.int64)


def clock(stamps_ns: np.ndarray, intervals: np.ndarray | None = None) -> Clock:
    """The :class:`Clock` of increasing stamps (N >= 2,) [ns]; ``intervals``: their ``np.diff`` when the caller
    has it already."""
    d = np.diff(stamps_ns) if intervals is None else intervals
    if d.size and d.min() == d.max():  # a logger's exact clock: every interval the same, no median to sort for
        return Clock(1e9 / float(d[0]), 0.0, 0.0, ())
    median = float(np.median(d))
    gap = d > GAP_FACTOR * median
    gaps = tuple((int(i) + 1, float(d[i]) * 1e-9) for i in np.flatnonzero(gap))
    kept = d[~gap] if gaps else d
    if kept.size == 0:
        return Clock(1e9 / median, 0.0, 0.0, gaps)
    worst = max(float(kept.max()) / median - 1.0, 1.0 - float(kept.min()) / median)
    if worst <= UNIFORM_TOLERANCE * 1e-3:  # a steady clock (every interval within 0.005 %): no percentile needed
        return Clock(1e9 / median, worst, worst, gaps)
    dev = np.abs(kept / median - 1.0)
    return Clock(1e9 / median, float(np.quantile(dev, 0.99)), worst, gaps)


def needs_resampling(c: Clock) -> bool:
    """Whether ``--resample auto`` resamples a record with clock ``c`` (jitter above :data:`RESAMPLE_ABOVE`)."""
    return c.jitter > RESAMPLE_ABOVE or c.worst > UNIFORM_TOLERANCE


#: Grid points per pass of :func:`_hermite` (each pass's arrays stay in the cache).
HERMITE_CHUNK = 16_384


def _hermite(t: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Piecewise-cubic Hermite interpolation of ``y`` (N, k) at ``t`` (N,) onto ``grid`` (M,), slopes from the
    parabola through each sample and its neighbours (one-sided at the ends); column by column, in Horner form.

    Done in passes of :data:`HERMITE_CHUNK` grid points, each on the samples it needs (and one more on each
    side for the slopes), so every step works on cache-resident arrays; the result is the same as in one pass.
    """
    n = t.size
    starts = np.arange(0, grid.size, HERMITE_CHUNK)
    ends = np.minimum(starts + HERMITE_CHUNK, grid.size)
    # the interval of each pass's first and last grid point; inside a pass, the search runs on its samples only
    first, last = (np.clip(np.searchsorted(t, grid[k], side="right") - 1, 0, n - 2) for k in (starts, ends - 1))
    out = np.empty((grid.size, y.shape[1]), order="F")
    for g0, g1, i0, i1 in zip(starts.tolist(), ends.tolist(), first.tolist(), last.tolist()):
        a0, a1 = max(i0 - 1, 0), min(i1 + 3, n)  # the samples used, and a neighbour on each side
        tt = t[a0:a1]
        h = np.diff(tt)
        i = np.clip(np.searchsorted(tt, grid[g0:g1], side="right") + (a0 - 1), 0, n - 2) - a0
        s = (grid[g0:g1] - tt[i]) / h[i]
        hw = h[:-1] + h[1:]
        for j in range(y.shape[1]):
            yy = y[a0:a1, j]
            step = np.diff(yy)
            secant = step / h
            slope = np.empty(tt.size)
            slope[1:-1] = (secant[:-1] * h[1:] + secant[1:] * h[:-1]) / hw
            slope[0], slope[-1] = secant[0], secant[-1]  # the record's ends; elsewhere a neighbour nobody uses
            m0, m1 = h * slope[:-1], h * slope[1:]  # slopes per interval, in units of the interval
            c2 = 3 * step - 2 * m0 - m1
            c3 = m0 + m1 - 2 * step
            column = out[g0:g1, j]
            np.multiply(c3[i], s, out=column)
            column += c2[i]
            column *= s
            column += m0[i]
            column *= s
            column += yy[:-1][i]
    return out


def resample(stamps_ns: np.ndarray, values: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """``values`` (N, k) at ``stamps_ns`` (N,) put on a uniform grid at ``rate_hz``, piece by piece.

    Each piece between gaps starts at its first stamp and ends at or before its last; a piece of fewer than
    4 samples is dropped. Returns (stamps [ns] (M,), values (M, k)).
    """
    from .record import pieces

    dt_ns = int(round(1e9 / rate_hz))  # whole nanoseconds: every interval equal, the integrator's fast path
    out_t, out_y = [], []
    parts = pieces(stamps_ns)
    for part in parts:
        t_ns, y = stamps_ns[part], values[part]
        if t_ns.size < 4:
            continue
        t = (t_ns - t_ns[0]).astype(np.float64)
        median = float(np.median(np.diff(t)))
        if dt_ns > 1.01 * median:  # a lower rate: uniform at the median rate first, filtered below the target's Nyquist
            fine = np.arange(int(np.floor(t[-1] / median + 1e-9)) + 1) * median
            sos = scipy.signal.butter(8, 0.4 * 1e9 / dt_ns, fs=1e9 / median, output="sos")
            t, y = fine, scipy.signal.sosfiltfilt(sos, _hermite(t, y, fine), axis=0)
        grid = np.arange(int(t[-1] // dt_ns) + 1, dtype=np.int64) * dt_ns
        out_t.append(t_ns[0] + grid)
        out_y.append(_hermite(t, y, grid.astype(np.float64)))
    if not out_t:
        raise RecordError("no piece of the record between gaps has 4 samples to resample")
    if len(out_t) == 1:
        return out_t[0], out_y[0]
    return np.concatenate(out_t), np.concatenate(out_y)
