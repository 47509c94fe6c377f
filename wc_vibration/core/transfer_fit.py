"""Cushion values fitted to a frame and a seat-pad record directly: the model driven by the recorded frame.

A Welch estimate of T_seat averages ratios over segments: its bins are 1/segment_s wide and leak, so near the
resonance the measured curve is biased by the segment length, and a fit to it moves with ``--segment`` (c4
828 to 901 N*s/m for a true 834 between 16 s and 2 s segments) while its interval, which knows nothing of that
bias, misses the truth. Here the fit takes every DFT bin of the records themselves instead: with the frame as
the input, the seat's spectrum is ``Y(f) = H(f) X(f) + E(f)``, ``H = Z4/Z3`` the model's complex frame-to-seat
transfer (masses 4-8 see only z3), so no ratio is averaged and no resolution bias arises. The bins of a
record's DFT are nearly independent, each with the residual's own variance, which is estimated from the
residuals of a first fit (their periodogram averaged over :data:`SMOOTH_BINS` bins) and used to weight the
second; the 95 % intervals come from that weighted Jacobian (Student t), widened by the taper's correlation of
neighbouring bins. Over seeded rides on every preset the intervals hold the truth at about their nominal rate
(bench/bench_calibration.py prints the coverage).

Each run between gaps is transformed on its own (mean removed; the seat interpolated onto the frame's
stamps, as :func:`~wc_vibration.core.calibration.measured_transmissibility` does); only the calibration band
is fitted.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import scipy.optimize

from .calibration import (DEFAULT_BAND_HZ, DEFAULT_FIT, DEFAULT_MIN_COHERENCE, CalibrationError, FitResult,
                          MeasuredCurve, deviation_percent, intervals, log_bounds, resampled_runs, symbol, with_values)
from .fit_checks import adequacy, local_noise, predict_seat
from .frequency import find_peak, frame_to_seat
from .model import ModelParameters

#: Bins over which the residual periodogram is averaged to estimate each bin's variance (the weights).
SMOOTH_BINS = 41
#: How many of the starts (the start cushion and the others given), the best by their initial cost, are solved.
SOLVED_STARTS = 2
#: Each end of a run is tapered over this long [s] (a Tukey window): a record cut out of a ride starts and
#: ends in motion, and the jump of its periodic extension would put a term in Y - H X that is no noise
#: (twice the noise on the default ride). The model's memory is a fraction of a second, so a taper this slow
#: keeps Y = H X to well below the noise.
TAPER_S = 2.0


def record_spectra(frame_t_ns: np.ndarray, frame: np.ndarray, seat_t_ns: np.ndarray, seat: np.ndarray,
                   band_hz: tuple[float, float] = DEFAULT_BAND_HZ,
                   max_gap_s: float = 0.1) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """The DFT bins in ``band_hz`` of every gap-free run of the two records: frequencies [Hz], frame X and seat
    Y (complex, [m/s^2 s]), each shape (nb,), the taper's variance inflation ``n sum w^4 / (sum w^2)^2``
    (its neighbouring bins are correlated: a parameter's variance grows by this factor, 1.04 for a minute), and
    each bin's noise variance E|Y - H X|^2 estimated from the records alone
    (:func:`~wc_vibration.core.fit_checks.local_noise`), shape (nb,)."""
    import scipy.signal

    f_all, x_all, y_all, inflation, weights, noise_all = [], [], [], 0.0, 0, []
    for fs, x, y in resampled_runs(frame_t_ns, frame, seat_t_ns, seat, max_gap_s):
        f = np.fft.rfftfreq(x.size, 1.0 / fs)
        keep = (f >= band_hz[0]) & (f <= band_hz[1])
        taper = scipy.signal.windows.tukey(x.size, min(1.0, 2 * TAPER_S * fs / x.size))
        inflation += x.size * np.sum(taper ** 4) / np.sum(taper ** 2) ** 2 * np.count_nonzero(keep)
        weights += np.count_nonzero(keep)
        f_all.append(f[keep])
        x_full = np.fft.rfft((x - x.mean()) * taper) / fs
        y_full = np.fft.rfft((y - y.mean()) * taper) / fs
        x_all.append(x_full[keep])
        y_all.append(y_full[keep])
        noise_all.append(local_noise(x_full, y_full, np.flatnonzero(keep)))
    if not f_all or sum(a.size for a in f_all) < 8:
        raise CalibrationError(f"the records hold too few DFT bins in {band_hz[0]:g}-{band_hz[1]:g} Hz to fit")
    return (np.concatenate(f_all), np.concatenate(x_all), np.concatenate(y_all), inflation / weights,
            np.concatenate(noise_all))


def _smoothed(power: np.ndarray) -> np.ndarray:
    kernel = np.ones(SMOOTH_BINS) / SMOOTH_BINS
    padded = np.pad(power, SMOOTH_BINS // 2, mode="edge")
    return np.maximum(np.convolve(padded, kernel, mode="valid"), np.finfo(float).tiny)


def fit_records(frame_t_ns: np.ndarray, frame: np.ndarray, seat_t_ns: np.ndarray, seat: np.ndarray,
                start: ModelParameters, *, start_name: str = "start", fit: Sequence[str] = DEFAULT_FIT,
                fmin: float = DEFAULT_BAND_HZ[0], fmax: float = DEFAULT_BAND_HZ[1],
                other_starts: Iterable[ModelParameters] = (), measured: MeasuredCurve | None = None,
                min_coherence: float = DEFAULT_MIN_COHERENCE, max_gap_s: float = 0.1) -> FitResult:
    """Fit ``fit`` (parameter names) so the model driven by the recorded frame gives the recorded seat.

    Parameters
    ----------
    frame_t_ns, frame : ndarray, shape (N,)
        Frame (seat-base) stamps [ns] and vertical acceleration [m/s^2].
    seat_t_ns, seat : ndarray, shape (M,)
        Seat-pad stamps [ns] and vertical acceleration [m/s^2].
    start, other_starts
        The model to start from (its other values are kept) and further starts (e.g. every preset).
    measured : MeasuredCurve, optional
        The Welch curve of the same records: Deviation before and after and the measured peak are reported
        against it (bins of at least ``min_coherence``), as for :func:`~wc_vibration.core.calibration.fit_curve`.

    Returns
    -------
    FitResult
        ``extra`` says the method and the number of DFT bins fitted.
    """
    names = list(dict.fromkeys(fit))
    if not names:
        raise CalibrationError("nothing to fit: name at least one parameter")
    symbols = [symbol(n) for n in names]
    f, x, y, inflation, noise = record_spectra(frame_t_ns, frame, seat_t_ns, seat, (fmin, fmax), max_gap_s)
    if f.size <= 2 * len(names):
        raise CalibrationError(f"{f.size} DFT bins cannot determine {len(names)} parameters")
    lo, hi = log_bounds(start, symbols)
    scale = np.ones(f.size) / max(float(np.sqrt(np.mean(np.abs(y) ** 2))), np.finfo(float).tiny)

    def residuals(v: np.ndarray) -> np.ndarray:
        r = (y - frame_to_seat(with_values(start, symbols, v), f) * x) * scale
        return np.concatenate([r.real, r.imag])

    def solve(x0s: list[np.ndarray]):
        best = None
        for x0 in x0s:
            result = scipy.optimize.least_squares(residuals, x0, bounds=(lo, hi), method="trf", x_scale=1.0,
                                                  xtol=1e-12, ftol=1e-12, gtol=1e-12)
            if best is None or result.cost < best.cost:
                best = result
        return best

    starts = [np.clip(np.log([p[s] for s in symbols]), lo + 1e-9, hi - 1e-9) for p in [start, *other_starts]]
    # the problem is smooth (c4 and k4 enter as k4 + j w c4): solving from the SOLVED_STARTS starts of least
    # cost found the optimum of all of them on every preset's ride, at a fraction of the time
    starts.sort(key=lambda v: float(np.sum(residuals(v) ** 2)))
    first = solve(starts[:SOLVED_STARTS])
    r = first.fun[:f.size] + 1j * first.fun[f.size:]
    # each bin weighted by the inverse of the residual's variance there (real and imaginary parts: half each)
    scale = scale * np.sqrt(2.0 / _smoothed(np.abs(r) ** 2))
    best = solve([first.x])
    params = with_values(start, symbols, best.x)
    dof = 2 * f.size - len(names)
    chi2 = float(np.sum(best.fun ** 2))
    jac = best.jac
    cov = np.linalg.pinv(jac.T @ jac) * max(chi2 / dof, 1e-300) * inflation
    fitted, ci, corr, ok, notes = intervals(names, best.x, cov, dof, start)
    residual = y - frame_to_seat(params, f) * x
    check = adequacy(np.abs(residual) ** 2, noise)
    peak = find_peak(params)
    before = after = float("nan")
    measured_peak = None
    if measured is not None:
        before = deviation_percent(start, measured, fmin, fmax, min_coherence)
        after = deviation_percent(params, measured, fmin, fmax, min_coherence)
        measured_peak = measured.peak(fmin, fmax, min_coherence)
    return FitResult(
        fitted=fitted, ci95=ci, correlation=corr, identifiable=ok, notes=notes, start=start_name,
        params=params, start_params=start, deviation_percent_before=before, deviation_percent_after=after,
        f_res_hz=peak.f_res_hz, t_peak=peak.t_peak, measured_peak=measured_peak, band_hz=(fmin, fmax),
        min_coherence=min_coherence, bins=int(f.size),
        extra={"method": "records: every DFT bin of the frame-driven model against the seat record",
               "reduced_chi2": chi2 / dof, **check})


def held_out(frame_t_ns: np.ndarray, frame: np.ndarray, seat_t_ns: np.ndarray, seat: np.ndarray,
             start: ModelParameters, fit: Sequence[str], fraction: float = 0.7, **options) -> dict:
    """Fit ``fit`` on the first ``fraction`` of the ride (by time), predict the seat of the rest from its frame,
    and compare the Wk-weighted a_w and VDV with the measured seat's.

    Returns
    -------
    dict
        ``fit_s`` and ``held_out_s`` [s], ``fitted`` (the part's values), ``seat_a_w`` and ``seat_vdv``:
        ``{"measured", "predicted", "error_percent"}`` each.

    Raises
    ------
    CalibrationError
        If the held-out part has no run long enough to assess.
    """
    from . import exposure as ex
    from . import weighting as wt

    t = np.asarray(frame_t_ns, dtype=np.int64)
    cut = int(t[0] + fraction * (t[-1] - t[0]))
    first, rest = t <= cut, t > cut
    seat_t = np.asarray(seat_t_ns, dtype=np.int64)
    part = fit_records(t[first], frame[first], seat_t[seat_t <= cut], seat[seat_t <= cut], start, fit=fit, **options)
    measured, predicted = [], []
    fs_used = None
    for fs, x, y in resampled_runs(t[rest], frame[rest], seat_t[seat_t > cut], seat[seat_t > cut]):
        if x.size < int(fs * ex.MIN_RECORD_S) or (fs_used is not None and abs(fs - fs_used) > 0.01 * fs_used):
            continue
        fs_used = fs
        measured.append(wt.apply_exact("wk", y - y.mean(), fs))
        predicted.append(wt.apply_exact("wk", predict_seat(part.params, fs, x), fs))
    if not measured:
        raise CalibrationError("the held-out part of the ride has no gap-free run to predict")
    figures = {}
    for key, of in (("seat_a_w", lambda e: e.a_w), ("seat_vdv", lambda e: e.vdv)):
        m = of(ex.metrics(np.concatenate(measured), fs_used, "wk"))
        p = of(ex.metrics(np.concatenate(predicted), fs_used, "wk"))
        figures[key] = {"measured": m, "predicted": p, "error_percent": 100.0 * (p / m - 1.0)}
    return {"fit_s": (cut - t[0]) / 1e9, "held_out_s": (t[-1] - cut) / 1e9, "fitted": part.fitted, **figures}
