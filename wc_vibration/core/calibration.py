"""Measured seat transmissibility and the calibration of model parameters against it (Sec. 4.1).

Three pieces, all numpy/scipy:

- :func:`measured_transmissibility`: T_seat measured from a frame (seat-base) and a seat-pad acceleration
  record, H1 = G_xy / G_xx with coherence (Welch), the ISO 10326-1 set-up.
- :func:`deviation_percent`: the paper's "weighted RMS error" between model and measurement, defined here
  (the paper gives no weights) as ``100 sqrt(sum w (T_model - T_meas)^2 / sum w T_meas^2)`` over the band,
  with ``w`` = coherence where it is at least ``min_coherence`` (0 elsewhere), or 1 for a curve given without
  coherence.
- :func:`fit_curve` (bounded least squares on that same sum, log-scaled parameters, several starts) and
  :func:`fit_peak` (c4/k4 whose model peak equals a measured f_res / T_peak pair, as Table 4 gives them).

Parameters are named as the node names them: ``damping``, ``stiffness``, ``mass`` (the cushion's c4, k4, m4)
and any Table 1 symbol (``c5``, ``k5``, ``m5``, ...).

One module of ~530 lines: the three pieces share the Deviation's weights and the parameters' names and bounds,
and the fits are defined by that one sum.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import scipy.stats

from .errors import CalibrationError  # noqa: F401 - calibration's error, under this name too
from .frequency import find_peak, seat_transmissibility
from .model import DAMPING_SYMBOLS, MASS_SYMBOLS, STIFFNESS_SYMBOLS, ModelParameters
from .spectral import welch_spectra

#: Node-parameter names of the cushion's own values.
CUSHION_NAMES = {"damping": "c4", "stiffness": "k4", "mass": "m4"}
DEFAULT_FIT = ("damping", "stiffness")
DEFAULT_BAND_HZ = (0.5, 20.0)
DEFAULT_MIN_COHERENCE = 0.8
#: A fitted value whose 95 % interval spans more than this factor (high / low) is reported as not identifiable.
MAX_INTERVAL_RATIO = 10.0
#: ... as is one correlated with another fitted value beyond this |correlation|.
MAX_CORRELATION = 0.99
#: A fitted value within this factor of a bound counts as "at the bound".
BOUND_MARGIN = 1.01
#: A peak-target solution more than this factor outside the presets' range is flagged as implausible.
PLAUSIBLE_FACTOR = 3.0
#: Relative mismatch of f_res and T_peak below which a peak target counts as reached.
PEAK_TOLERANCE = 1e-3


def symbol(name: str) -> str:
    """Model symbol of a fit parameter name (``damping`` -> ``c4``, ``c5`` -> ``c5``)."""
    if name in CUSHION_NAMES:
        return CUSHION_NAMES[name]
    if name in MASS_SYMBOLS + DAMPING_SYMBOLS + STIFFNESS_SYMBOLS and name not in CUSHION_NAMES.values():
        return name
    known = list(CUSHION_NAMES) + [s for s in MASS_SYMBOLS + DAMPING_SYMBOLS + STIFFNESS_SYMBOLS
                                   if s not in CUSHION_NAMES.values()]
    raise CalibrationError(f"cannot fit {name!r}; valid: {', '.join(known)}")


def unit(name: str) -> str:
    """SI unit of a fit parameter."""
    return {"m": "kg", "c": "N*s/m", "k": "N/m"}[symbol(name)[0]]


@dataclass(frozen=True)
class MeasuredCurve:
    """A measured T_seat: frequency (Hz), |T| (-) and coherence (-, or None), each shape (nf,)."""

    frequency_hz: np.ndarray
    magnitude: np.ndarray
    coherence: np.ndarray | None = None
    segments: int = 0
    source: str = ""

    def peak(self, fmin: float = DEFAULT_BAND_HZ[0], fmax: float = DEFAULT_BAND_HZ[1],
             min_coherence: float = DEFAULT_MIN_COHERENCE) -> tuple[float, float] | None:
        """(f_res, T_peak) of the bins that count (:func:`weights`), or None when none does."""
        w = weights(self, fmin, fmax, min_coherence)
        if not np.any(w > 0):
            return None
        i = int(np.argmax(np.where(w > 0, self.magnitude, -np.inf)))
        return float(self.frequency_hz[i]), float(self.magnitude[i])


def _runs(t_ns: np.ndarray, valid: np.ndarray, max_gap_ns: float) -> list[slice]:
    """Runs of valid samples of ``t_ns`` with no interval longer than ``max_gap_ns`` (or not increasing)."""
    d = np.diff(t_ns)
    cut = (d > max_gap_ns) | (d <= 0) | ~valid[1:] | ~valid[:-1]
    edges = np.concatenate([[0], np.flatnonzero(cut) + 1, [t_ns.size]])
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if valid[a]]


def measured_transmissibility(
    frame_t_ns: np.ndarray, frame: np.ndarray, seat_t_ns: np.ndarray, seat: np.ndarray, *,
    segment_s: float = 4.0, overlap: float = 0.5, window: str = "hann",
    band_hz: tuple[float, float] = DEFAULT_BAND_HZ, max_gap_s: float = 0.1, source: str = "",
) -> MeasuredCurve:
    """T_seat = |H1| of seat-pad over frame (seat-base) acceleration, with coherence.

    The frame stamps set the time base: the seat series, which may come from another sensor on another
    clock, is interpolated linearly onto them. A gap (an interval longer than ``max_gap_s`` in either
    series) ends a piece; Welch spectra are taken per piece (each at least one segment long) and averaged
    over all segments of all pieces, so a gap restarts the estimate instead of bridging it.

    Parameters
    ----------
    frame_t_ns, frame : ndarray, shape (N,)
        Frame stamps [ns] and acceleration [m/s^2] (a constant offset such as gravity or bias is removed by
        the per-segment detrend).
    seat_t_ns, seat : ndarray, shape (M,)
        Seat-pad stamps [ns] and acceleration [m/s^2].
    segment_s, overlap, window
        Welch segment length [s], overlap fraction and window (scipy.signal name).
    band_hz : (float, float)
        Frequencies kept [Hz].

    Raises
    ------
    CalibrationError
        If the records do not overlap in time or no piece is as long as one segment.
    """
    frame_t = np.asarray(frame_t_ns, dtype=np.int64)
    seat_t = np.asarray(seat_t_ns, dtype=np.int64)
    x_all, y_all = np.asarray(frame, dtype=float), np.asarray(seat, dtype=float)
    if frame_t.shape != x_all.shape or seat_t.shape != y_all.shape or frame_t.ndim != 1:
        raise CalibrationError(f"stamps and values must be equal 1-D arrays: frame {frame_t.shape} vs "
                               f"{x_all.shape}, seat {seat_t.shape} vs {y_all.shape}")
    if frame_t.size < 2 or seat_t.size < 2:
        raise CalibrationError(f"need at least 2 samples of each record (frame {frame_t.size}, seat {seat_t.size})")
    totals, nseg, f, fs_used, longest = None, 0, None, None, 0.0
    for fs, xp, yp in resampled_runs(frame_t, x_all, seat_t, y_all, max_gap_s):
        longest = max(longest, xp.size / fs)
        if xp.size < int(round(segment_s * fs)):
            continue
        if fs_used is not None and abs(fs - fs_used) > 0.01 * fs_used:
            raise CalibrationError(f"the frame sampling rate changes from {fs_used:g} Hz to {fs:g} Hz; "
                                   "calibrate each part on its own")
        f, gxx, gyy, gxy, k = welch_spectra(xp, yp, fs, segment_s, overlap, window)
        fs_used = fs
        part = np.stack([gxx * k, gyy * k, gxy * k])
        totals = part if totals is None else totals + part
        nseg += k
    if totals is None:
        raise CalibrationError(
            f"no stretch of overlapping frame and seat data without a gap (> {max_gap_s:g} s) is one Welch "
            f"segment ({segment_s:g} s) long; the longest is {longest:.2f} s: record longer or use a shorter "
            "--segment")
    gxx, gyy, gxy = totals.real[0], totals.real[1], totals[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = np.where(gxx > 0, np.abs(gxy) / gxx, 0.0)
        coherence = np.where(gxx * gyy > 0, np.abs(gxy) ** 2 / (gxx * gyy), 0.0)
    keep = (f >= band_hz[0]) & (f <= band_hz[1])
    if not np.any(keep):
        raise CalibrationError(f"no frequency bin in {band_hz[0]:g}-{band_hz[1]:g} Hz at {1 / segment_s:g} Hz "
                               "resolution")
    return MeasuredCurve(f[keep], h1[keep], coherence[keep], nseg, source)


def resampled_runs(frame_t_ns: np.ndarray, frame: np.ndarray, seat_t_ns: np.ndarray, seat: np.ndarray,
                   max_gap_s: float = 0.1) -> Iterator[tuple[float, np.ndarray, np.ndarray]]:
    """(rate [Hz], frame (n,), seat (n,)) of each run of at least 16 frame samples without a gap in either
    record, on a uniform grid at the run's median frame interval (the seat interpolated linearly onto it).

    ``frame_t_ns`` and ``seat_t_ns`` are int64 stamps [ns]; non-finite seat samples are holes in the seat
    record, non-finite frame samples end a run.
    """
    frame_t = np.asarray(frame_t_ns, dtype=np.int64)
    seat_t = np.asarray(seat_t_ns, dtype=np.int64)
    x_all, y_all = np.asarray(frame, dtype=float), np.asarray(seat, dtype=float)
    seat_ok = np.isfinite(y_all)
    seat_t, y_all = seat_t[seat_ok], y_all[seat_ok]
    if seat_t.size < 2:
        raise CalibrationError("the seat record has fewer than 2 finite samples")
    max_gap_ns = max_gap_s * 1e9
    # a frame sample counts where the seat record brackets it without a gap of its own
    j = np.clip(np.searchsorted(seat_t, frame_t), 1, seat_t.size - 1)
    valid = ((frame_t >= seat_t[0]) & (frame_t <= seat_t[-1]) & (seat_t[j] - seat_t[j - 1] <= max_gap_ns)
             & np.isfinite(x_all))
    for run in _runs(frame_t, valid, max_gap_ns):
        t, x = frame_t[run], x_all[run]
        if t.size < 16:
            continue
        dt = float(np.median(np.diff(t)))
        grid = t[0] + dt * np.arange(int((t[-1] - t[0]) // dt) + 1)
        xp, yp = np.interp(grid, t, x), np.interp(grid, seat_t, y_all)
        if np.all(np.isfinite(yp)):
            yield 1e9 / dt, xp, yp


def curve(frequency_hz: Sequence[float], magnitude: Sequence[float], coherence: Sequence[float] | None = None,
          source: str = "", lines: Sequence[int] | None = None) -> MeasuredCurve:
    """A measured curve given as numbers; CalibrationError naming the first bad one (by its point number, or
    by ``lines[i]``, the line of a file it was read from)."""
    f = np.asarray(frequency_hz, dtype=float)
    m = np.asarray(magnitude, dtype=float)
    c = None if coherence is None else np.asarray(coherence, dtype=float)
    if f.ndim != 1 or f.shape != m.shape or (c is not None and c.shape != f.shape):
        raise CalibrationError("frequency, magnitude (and coherence) must be equal 1-D arrays")
    if f.size < 3:
        raise CalibrationError(f"a measured curve needs at least 3 points, got {f.size}")

    def where(i: int) -> str:
        return f"line {lines[i]}" if lines is not None else f"point {i + 1}"

    for name, values, low, high in (("frequency_hz", f, 0.0, math.inf), ("magnitude", m, 0.0, math.inf),
                                    ("coherence", c, 0.0, 1.0)):
        if values is None:
            continue
        bad = np.flatnonzero(~np.isfinite(values) | (values < low) | (values > high))
        if bad.size:
            raise CalibrationError(f"{name} {float(values[bad[0]]):g} at {where(int(bad[0]))} is not in "
                                   f"[{low:g}, {high:g}]")
    if np.any(np.diff(f) <= 0):
        raise CalibrationError(f"frequencies must increase ({where(int(np.flatnonzero(np.diff(f) <= 0)[0]) + 1)})")
    return MeasuredCurve(f, m, c, 0, source)


def weights(measured: MeasuredCurve, fmin: float = DEFAULT_BAND_HZ[0], fmax: float = DEFAULT_BAND_HZ[1],
            min_coherence: float = DEFAULT_MIN_COHERENCE) -> np.ndarray:
    """Weight of each bin in :func:`deviation_percent` and the fit, shape (nf,)."""
    f = measured.frequency_hz
    band = (f >= fmin) & (f <= fmax)
    if measured.coherence is None:
        return band.astype(float)
    c = measured.coherence
    return np.where(band & (c >= min_coherence), c, 0.0)


def _checked_weights(measured: MeasuredCurve, fmin: float, fmax: float, min_coherence: float) -> np.ndarray:
    w = weights(measured, fmin, fmax, min_coherence)
    if np.count_nonzero(w) < 3:
        best = float(np.max(measured.coherence)) if measured.coherence is not None and measured.coherence.size else 0
        raise CalibrationError(
            f"no coherent band: {np.count_nonzero(w)} bins in {fmin:g}-{fmax:g} Hz have coherence >= "
            f"{min_coherence:g} (highest {best:.2f}); need at least 3 (broadband excitation, a longer record, or "
            "a lower --min-coherence)")
    return w


def deviation_percent(params: ModelParameters, measured: MeasuredCurve, fmin: float = DEFAULT_BAND_HZ[0],
                      fmax: float = DEFAULT_BAND_HZ[1], min_coherence: float = DEFAULT_MIN_COHERENCE) -> float:
    """Deviation [%] of the model's T_seat from a measured curve (the definition in the module docstring)."""
    w = _checked_weights(measured, fmin, fmax, min_coherence)
    model = seat_transmissibility(params, measured.frequency_hz)
    return float(100.0 * np.sqrt(np.sum(w * (model - measured.magnitude) ** 2) / np.sum(w * measured.magnitude ** 2)))


@dataclass(frozen=True)
class FitResult:
    """A calibration: fitted values (SI), their 95 % intervals, correlation, and how well the model agrees.

    ``correlation`` is a (p, p) list of lists in the order of ``fitted``; ``identifiable`` says per value
    whether the data pin it down (see :data:`MAX_INTERVAL_RATIO`, :data:`MAX_CORRELATION`, bounds).
    """

    fitted: dict[str, float]
    ci95: dict[str, tuple[float, float]]
    correlation: list[list[float]]
    identifiable: dict[str, bool]
    notes: dict[str, str]
    start: str
    params: ModelParameters
    start_params: ModelParameters
    deviation_percent_before: float
    deviation_percent_after: float
    f_res_hz: float
    t_peak: float
    measured_peak: tuple[float, float] | None
    band_hz: tuple[float, float]
    min_coherence: float
    bins: int
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON form (``calibrate --json``)."""
        return {
            "start": self.start, "fitted": self.fitted,
            "ci95": {k: list(v) for k, v in self.ci95.items()}, "correlation": self.correlation,
            "identifiable": self.identifiable, "notes": self.notes,
            "deviation_percent_before": self.deviation_percent_before,
            "deviation_percent_after": self.deviation_percent_after,
            "f_res_hz": self.f_res_hz, "t_peak": self.t_peak,
            "measured": (None if self.measured_peak is None else
                         {"f_res_hz": self.measured_peak[0], "t_peak": self.measured_peak[1]}),
            "band_hz": list(self.band_hz), "min_coherence": self.min_coherence, "bins": self.bins, **self.extra,
        }


def log_bounds(params: ModelParameters, symbols: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    pairs = [params.bounds.for_symbol(s) for s in symbols]
    return np.log([p[0] for p in pairs]), np.log([p[1] for p in pairs])


def with_values(params: ModelParameters, symbols: Sequence[str], x: np.ndarray) -> ModelParameters:
    return params.replace(**{s: float(v) for s, v in zip(symbols, np.exp(x))})


def intervals(names: Sequence[str], log_values: np.ndarray, cov: np.ndarray, dof: int, start: ModelParameters,
              singular: bool = False) -> tuple[dict, dict, list, dict, dict]:
    """What a fit reports of its solution ``log_values`` (p,) (the log of each value of ``names``) and their
    covariance ``cov`` (p, p): fitted values, 95 % intervals (Student t, ``dof``), the correlation (p x p
    lists), and per value whether it is identifiable, with the reasons where not (see the thresholds above)."""
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    tq = float(scipy.stats.t.ppf(0.975, dof))
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov / np.outer(sd, sd)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    fitted, ci, ok, notes = {}, {}, {}, {}
    for i, name in enumerate(names):
        value = float(math.exp(log_values[i]))
        fitted[name] = value
        ci[name] = (float(math.exp(log_values[i] - tq * sd[i])), float(math.exp(log_values[i] + tq * sd[i])))
        reasons = []
        low, high = start.bounds.for_symbol(symbol(name))
        if value <= low * BOUND_MARGIN or value >= high / BOUND_MARGIN:
            reasons.append(f"at the bound [{low:g}, {high:g}] {unit(name)}")
        if singular or not np.isfinite(sd[i]) or ci[name][1] / ci[name][0] > MAX_INTERVAL_RATIO:
            reasons.append("95 % interval spans more than a factor "
                           f"{MAX_INTERVAL_RATIO:g}" if not singular else "the data do not constrain it")
        others = [names[j] for j in range(len(names)) if j != i and abs(corr[i, j]) > MAX_CORRELATION]
        if others:
            reasons.append(f"|correlation| > {MAX_CORRELATION} with {', '.join(others)}")
        ok[name] = not reasons
        if reasons:
            notes[name] = "; ".join(reasons)
    return fitted, ci, corr.tolist(), ok, notes


def fit_curve(measured: MeasuredCurve, start: ModelParameters, *, start_name: str = "start",
              fit: Sequence[str] = DEFAULT_FIT, fmin: float = DEFAULT_BAND_HZ[0], fmax: float = DEFAULT_BAND_HZ[1],
              min_coherence: float = DEFAULT_MIN_COHERENCE,
              other_starts: Iterable[ModelParameters] = ()) -> FitResult:
    """Fit ``fit`` (parameter names) so the model's T_seat matches ``measured`` (minimum Deviation).

    Bounded least squares (``scipy.optimize.least_squares``, trust-region reflective) on the log of each
    value, within the bounds of ``config/model.yaml``, from ``start`` and from each of ``other_starts``
    (e.g. every preset); the best solution is kept. The 95 % intervals come from the Jacobian at the
    solution and the residuals (a heteroscedasticity-consistent HC3 covariance, Student t with bins -
    parameters degrees of freedom), taken in log space so they stay positive; Welch bins of overlapping
    segments are not independent, so read them as approximate.

    Raises
    ------
    CalibrationError
        For an unknown parameter name, or fewer than 3 weighted bins (no coherent band), or fewer bins than
        parameters.
    """
    names = list(dict.fromkeys(fit))
    if not names:
        raise CalibrationError("nothing to fit: name at least one parameter")
    symbols = [symbol(n) for n in names]
    w = _checked_weights(measured, fmin, fmax, min_coherence)
    used = w > 0
    f, target, sw = measured.frequency_hz[used], measured.magnitude[used], np.sqrt(w[used])
    norm = math.sqrt(float(np.sum(w[used] * target ** 2)))
    if f.size <= len(names):
        raise CalibrationError(f"{f.size} weighted bins cannot determine {len(names)} parameters")
    lo, hi = log_bounds(start, symbols)

    def residuals(x: np.ndarray) -> np.ndarray:
        return sw * (seat_transmissibility(with_values(start, symbols, x), f) - target) / norm

    best = None
    starts = [start, *other_starts]
    for candidate in starts:
        x0 = np.clip(np.log([candidate[s] for s in symbols]), lo + 1e-9, hi - 1e-9)
        result = scipy.optimize.least_squares(residuals, x0, bounds=(lo, hi), method="trf", x_scale=1.0,
                                              xtol=1e-10, ftol=1e-12, gtol=1e-12)
        if best is None or result.cost < best.cost:
            best = result
    params = with_values(start, symbols, best.x)
    dof = f.size - len(names)
    jac, res = best.jac, best.fun
    jtj = jac.T @ jac
    bread = np.linalg.pinv(jtj)
    # Heteroscedasticity-consistent (HC3 "sandwich") covariance: the error of a measured transmissibility
    # grows with its magnitude and with 1 - coherence, so one residual variance for every bin would
    # understate the uncertainty where it matters (the resonance). HC3 divides each residual by
    # 1 - its leverage; it covered best of plain, HC1 and HC3 in simulations of relative errors.
    leverage = np.clip(np.einsum("ij,jk,ik->i", jac, bread, jac), 0.0, 0.99)
    cov = bread @ (jac.T * (res / (1.0 - leverage)) ** 2) @ jac @ bread
    singular = np.linalg.matrix_rank(jtj) < len(names)
    fitted, ci, corr, ok, notes = intervals(names, best.x, cov, dof, start, singular)
    peak = find_peak(params)
    return FitResult(
        fitted=fitted, ci95=ci, correlation=corr, identifiable=ok, notes=notes, start=start_name,
        params=params, start_params=start,
        deviation_percent_before=deviation_percent(start, measured, fmin, fmax, min_coherence),
        deviation_percent_after=float(100.0 * math.sqrt(2.0 * best.cost)),
        f_res_hz=peak.f_res_hz, t_peak=peak.t_peak, measured_peak=measured.peak(fmin, fmax, min_coherence),
        band_hz=(fmin, fmax), min_coherence=min_coherence, bins=int(f.size),
    )


@dataclass(frozen=True)
class PeakFit:
    """c4/k4 whose model peak equals a target (f_res [Hz], T_peak [-]), or why none does."""

    target: tuple[float, float]
    reached: bool
    reason: str
    damping: float | None
    stiffness: float | None
    f_res_hz: float | None
    t_peak: float | None
    plausible: bool
    params: ModelParameters | None

    def to_dict(self) -> dict:
        return {"measured": {"f_res_hz": self.target[0], "t_peak": self.target[1]}, "reached": self.reached,
                "reason": self.reason, "fitted": ({"damping": self.damping, "stiffness": self.stiffness}
                                                  if self.damping is not None else None),
                "f_res_hz": self.f_res_hz, "t_peak": self.t_peak, "plausible": self.plausible}


def _peak_of(params: ModelParameters, fmax: float) -> tuple[float, float]:
    peak = find_peak(params, 0.1, fmax, 0.05)
    return peak.f_res_hz, peak.t_peak


def fit_peak(f_res_hz: float, t_peak: float, base: ModelParameters, starts: Mapping[str, ModelParameters],
             fmax: float = DEFAULT_BAND_HZ[1]) -> PeakFit:
    """Fit the cushion's c4 and k4 so that the model's f_res and T_peak equal a measured pair.

    ``base`` gives every other value (m4 and Table 1); ``starts`` are the cushions to start from (the
    presets), whose range also decides plausibility (:data:`PLAUSIBLE_FACTOR`).

    Raises
    ------
    CalibrationError
        If the target is unreachable in principle: T_peak below 1 (T_seat(0) = 1 for every positive cushion,
        so the peak is never below 1) or f_res outside (0.1 Hz, fmax).
    """
    if not (math.isfinite(f_res_hz) and 0.1 < f_res_hz < fmax):
        raise CalibrationError(f"f_res {f_res_hz:g} Hz is outside the model's search band 0.1-{fmax:g} Hz")
    if not math.isfinite(t_peak) or t_peak < 1.0:
        raise CalibrationError(f"T_peak {t_peak:g} is unreachable: T_seat(0) = 1 for every positive cushion, "
                               "so no cushion has a peak below 1")
    symbols = ["c4", "k4"]
    lo, hi = log_bounds(base, symbols)
    target = np.array([f_res_hz, t_peak])

    def residuals(x: np.ndarray) -> np.ndarray:
        return (np.array(_peak_of(with_values(base, symbols, x), fmax)) - target) / target

    ranked = sorted(starts.values(), key=lambda p: float(np.sum(((np.array(_peak_of(p, fmax)) - target)
                                                                 / target) ** 2)))
    best = None
    for candidate in ranked[:3]:
        x0 = np.clip(np.log([candidate["c4"], candidate["k4"]]), lo + 1e-9, hi - 1e-9)
        result = scipy.optimize.least_squares(residuals, x0, bounds=(lo, hi), method="trf",
                                              diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12)
        if best is None or result.cost < best.cost:
            best = result
        if np.max(np.abs(result.fun)) < PEAK_TOLERANCE:
            break
    params = with_values(base, symbols, best.x)
    f_fit, t_fit = _peak_of(params, fmax)
    damping, stiffness = float(params["c4"]), float(params["k4"])
    reached = bool(np.max(np.abs(best.fun)) < PEAK_TOLERANCE)
    reasons = []
    if not reached:
        reasons.append(f"no cushion in the bounds reaches it; the closest gives f_res {f_fit:.3f} Hz, "
                       f"T_peak {t_fit:.3f}")
    c_range = [p["c4"] for p in starts.values()]
    k_range = [p["k4"] for p in starts.values()]
    outside = []
    for name, value, values, sym in (("c4", damping, c_range, "c4"), ("k4", stiffness, k_range, "k4")):
        low, high = base.bounds.for_symbol(sym)
        if value <= low * BOUND_MARGIN or value >= high / BOUND_MARGIN:
            outside.append(f"{name} {value:.4g} at its bound")
        elif value < min(values) / PLAUSIBLE_FACTOR or value > max(values) * PLAUSIBLE_FACTOR:
            outside.append(f"{name} {value:.4g} is more than {PLAUSIBLE_FACTOR:g}x outside the presets' "
                           f"{min(values):.4g}-{max(values):.4g}")
    plausible = not outside
    if outside:
        reasons.append("implausible: " + "; ".join(outside))
    return PeakFit((f_res_hz, t_peak), reached, "; ".join(reasons), damping, stiffness, f_fit, t_fit, plausible,
                   params)


class SampleWindow:
    """The last ``window_s`` of a sampled stream of ``channels`` values, in blocks of numpy arrays: O(1) per
    sample, one stamp per sample, cheap snapshots.

    Parameters
    ----------
    window_s : float
        How much of the stream to keep [s] (older blocks are dropped as new ones fill).
    block : int
        Samples per block.
    channels : int
        Values per sample (1: :meth:`snapshot` gives them as (N,)).
    """

    def __init__(self, window_s: float, block: int = 1024, channels: int = 1) -> None:
        if not window_s > 0:
            raise CalibrationError(f"window_s {window_s!r} must be > 0")
        self.window_ns = int(window_s * 1e9)
        self._size = block
        self.channels = channels
        self.clear()

    def clear(self) -> None:
        """Forget every sample."""
        self._blocks: list[tuple[np.ndarray, np.ndarray]] = []
        self._t = np.empty(self._size, dtype=np.int64)
        self._v = np.empty((self._size, self.channels))
        self._n = 0

    def push(self, t_ns: int, *values: float) -> None:
        """Add one sample (stamp [ns], its ``channels`` values)."""
        self._t[self._n] = t_ns
        self._v[self._n] = values
        self._n += 1
        if self._n == self._size:
            self._blocks.append((self._t, self._v))
            self._t, self._v = np.empty(self._size, dtype=np.int64), np.empty((self._size, self.channels))
            self._n = 0
            while len(self._blocks) > 1 and self._blocks[1][0][0] < t_ns - self.window_ns:
                self._blocks.pop(0)

    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the stamps [ns] (N,) and values (N,) or (N, channels) within the window (oldest first)."""
        parts = self._blocks + [(self._t[:self._n], self._v[:self._n])]
        t = np.concatenate([p[0] for p in parts])
        v = np.concatenate([p[1] for p in parts])
        if t.size:
            keep = t >= t[-1] - self.window_ns
            t, v = t[keep], v[keep]
        return t, (v[:, 0] if self.channels == 1 else v)
