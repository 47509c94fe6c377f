"""ISO 2631-1 exposure figures of a weighted acceleration: a_w, running r.m.s., MTVV, VDV, crest factor,
eVDV, the ratio rules, the Annex C comfort band and the Annex B health guidance caution zone; SEAT %.

All accelerations in m/s², VDV in m/s^1.75, durations in s unless named ``_hours``. The signal passed to
:func:`exposure` is unweighted; it is weighted here (exactly in the frequency domain by default, or by the
digital sections as a streaming logger would).

What these figures mean and what they do not (README, "ISO 2631-1 exposure"): they describe the vibration
reaching a seated person through the seat in the vertical axis. The comfort bands are the standard's
indicative reactions of passengers, not a diagnosis; the health guidance zone (Annex B) is based on
seated, healthy adults exposed daily, and says nothing certain about wheelchair users, whose tolerance is
not established; the standard itself gives no limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from . import weighting as wt
from .config import load_yaml
from .errors import InputError
from .records import finite_record, finite_samples, sample_rate

_ISO = load_yaml("iso2631.yaml")

#: Shortest record for any figure [s]: one complete 1 s running r.m.s. window (MTVV). Our choice, like the
#: next: ISO 2631-1 asks for records long enough to be typical of the exposure and names no single number.
MIN_RECORD_S = 1.0
#: Shortest record for the comfort band and the health guidance zone [s]: they characterise an exposure,
#: not an event, so a record of a few seconds gets the figures but no assessment. One rule for every command,
#: the studies and the node: :func:`assessable`.
MIN_ASSESSMENT_S = 60.0
#: Why a point that is not a support of the body gets weighted figures but no band or zone.
NOT_A_SUPPORT = ("ISO 2631-1 defines its weightings' comfort bands and health guidance for the vibration "
                 "entering the body at its supports (seat surface, backrest, feet); here the figures are "
                 "weighted for comparison only")

#: ISO 2631-1 Annex C: indicative comfort reactions (lower, upper bound of a_w in m/s²). The ranges overlap.
COMFORT_BANDS: tuple[tuple[str, float, float], ...] = (
    ("not uncomfortable", 0.0, 0.315),
    ("a little uncomfortable", 0.315, 0.63),
    ("fairly uncomfortable", 0.5, 1.0),
    ("uncomfortable", 0.8, 1.6),
    ("very uncomfortable", 1.25, 2.5),
    ("extremely uncomfortable", 2.0, np.inf),
)
#: ISO 2631-1 Annex B (Figure B.1) health guidance caution zone for 8 h a day, r.m.s. rule (eq. B.1) [m/s²],
#: and for the daily VDV (eq. B.2) [m/s^1.75]: config/iso2631.yaml says which reading of the standard these are.
CAUTION_RMS_8H: tuple[float, float] = tuple(_ISO["health_guidance"]["rms_8h_m_s2"])  # type: ignore[assignment]
CAUTION_VDV: tuple[float, float] = tuple(_ISO["health_guidance"]["vdv_m_s175"])  # type: ignore[assignment]
#: ISO 2631-1 6.3.3: when a ratio exceeds these, the r.m.s. method underestimates and VDV or MTVV is used.
MTVV_RATIO_LIMIT = 1.5
VDV_RATIO_LIMIT = 1.75
CREST_FACTOR_LIMIT = 9.0
#: Integration time of the running r.m.s. (ISO 2631-1 6.3.1, "slow" = 1 s) [s].
RUNNING_TAU_S = 1.0
#: The running r.m.s. of ISO 2631-1 6.3.1 by which the MTVV is taken: ``linear`` integration over the last
#: second (eq. 2, the default: the MTVV is then the r.m.s. of the worst second) or ``exponential`` averaging with
#: a 1 s time constant (eq. 3: the "slow" detector of a meter, ISO 8041, which reads a shock lower).
MTVV_METHODS = ("linear", "exponential")
DEFAULT_MTVV = "linear"


@dataclass(frozen=True)
class Exposure:
    """ISO 2631-1 figures of one weighted acceleration record; see :func:`exposure`."""

    weighting: str
    duration_s: float
    a_w: float
    mtvv: float
    vdv: float
    crest_factor: float
    peak: float
    evdv: float
    mtvv_ratio: float
    vdv_ratio: float
    rms_sufficient: bool
    comfort: str | None
    daily_hours: float | None
    daily_vdv: float | None
    health_zone: dict | None
    #: why ``comfort`` and ``health_zone`` are None (a record under a minute, a point that is no support)
    note: str | None = None
    #: the running r.m.s. the MTVV was taken by (:data:`MTVV_METHODS`)
    mtvv_method: str = DEFAULT_MTVV

    def to_dict(self) -> dict:
        return asdict(self)


def assessable(duration_s: float, fs_hz: float) -> bool:
    """The 60 s rule (:data:`MIN_ASSESSMENT_S`), the record's span counted to within a sample: ``duration_s``
    is samples / rate, so a 60 s ride sampled at its median rate (59.998 s at 200 Hz) is a minute."""
    return duration_s + 1.0 / fs_hz >= MIN_ASSESSMENT_S * (1.0 - 1e-9)


def short_note(duration_s: float) -> str:
    """What stands in place of a band or a zone for a record shorter than the 60 s rule."""
    return (f"n/a: a record of {duration_s:.1f} s is shorter than the {MIN_ASSESSMENT_S:g} s asked for an "
            "assessment (docs/exposure.md)")


def assessment(duration_s: float, fs_hz: float, at_support: bool = True) -> str | None:
    """None where a comfort band and a health zone apply, else why not (:func:`short_note`, :data:`NOT_A_SUPPORT`)."""
    if not at_support:
        return NOT_A_SUPPORT
    return None if assessable(duration_s, fs_hz) else short_note(duration_s)


def comfort_band(a_w: float) -> str:
    """The Annex C reaction(s) whose range holds ``a_w`` (two joined by " to " where the ranges overlap)."""
    names = [name for name, lo, hi in COMFORT_BANDS if lo <= a_w < hi or (hi == np.inf and a_w >= lo)]
    return " to ".join(names) if len(names) > 1 else names[0]


def _zone(value: float, lower: float, upper: float) -> str:
    if value < lower:
        return "below caution zone"
    return "caution zone" if value <= upper else "above caution zone"


def health_zone(a_w: float, vdv: float, duration_s: float, daily_hours: float) -> dict:
    """The Annex B health guidance zone for ``daily_hours`` of exposure like the measured one.

    The r.m.s. rule (eq. B.1, a_w T^1/2 constant) scales the 8 h zone 0.45-0.9 m/s² to the daily duration;
    the VDV rule (eq. B.2) extrapolates the measured VDV to the day, ``VDV (T_day / T_meas)^1/4``, and
    compares it with 8.5-17 m/s^1.75. ``zone`` is the more severe of the two.
    """
    if not (np.isfinite(daily_hours) and daily_hours > 0):
        raise InputError(f"daily exposure {daily_hours!r} h must be a finite number > 0")
    scale = np.sqrt(8.0 / daily_hours)
    rms_limits = (CAUTION_RMS_8H[0] * scale, CAUTION_RMS_8H[1] * scale)
    daily_vdv = vdv * (daily_hours * 3600.0 / duration_s) ** 0.25
    by_rms = _zone(a_w, *rms_limits)
    by_vdv = _zone(daily_vdv, *CAUTION_VDV)
    order = ["below caution zone", "caution zone", "above caution zone"]
    return {"zone": max(by_rms, by_vdv, key=order.index), "rms_rule": by_rms, "vdv_rule": by_vdv,
            "rms_limits": [float(v) for v in rms_limits], "vdv_limits": list(CAUTION_VDV),
            "daily_vdv": float(daily_vdv), "a8": float(a_w * np.sqrt(daily_hours / 8.0))}


def running_rms(weighted: np.ndarray, fs_hz: float, tau_s: float = RUNNING_TAU_S,
                method: str = DEFAULT_MTVV) -> np.ndarray:
    """Running r.m.s. of ``weighted`` (N,), shape (N,): ``linear`` integration over the last ``tau_s`` (ISO 2631-1
    eq. 2) or ``exponential`` averaging with time constant ``tau_s`` (eq. 3), ``y[n] = a y[n-1] + (1 - a) x[n]^2``,
    ``a = exp(-1 / (tau fs))``, the exact average of a signal held over each sample.

    Before the first sample counts as zero, so the first ``tau_s`` read low (as a logger's).
    """
    if method not in MTVV_METHODS:
        raise InputError(f"running r.m.s. method {method!r} unknown; valid: {', '.join(MTVV_METHODS)}")
    x = np.asarray(weighted, dtype=float)
    if method == "exponential":
        import scipy.signal

        a = float(np.exp(-1.0 / (tau_s * fs_hz)))
        return np.sqrt(np.maximum(scipy.signal.lfilter([1.0 - a], [1.0, -a], x * x), 0.0))
    n = max(int(round(tau_s * fs_hz)), 1)
    energy = np.cumsum(x * x)
    window = energy.copy()
    window[n:] -= energy[:-n]  # the energy of the last n samples (all of them for the first n)
    return np.sqrt(np.maximum(window, 0.0) / n)


def metrics(weighted: np.ndarray, fs_hz: float, weighting: str = "wk", daily_hours: float | None = None,
            at_support: bool = True, mtvv_method: str = DEFAULT_MTVV) -> Exposure:
    """Exposure figures of an already weighted acceleration ``weighted`` (N,) sampled at ``fs_hz``.

    The comfort band and (with ``daily_hours``) the health zone are given for a record of at least a minute
    (:func:`assessable`) at a support of the body (``at_support``); otherwise they are None and ``note``
    says why."""
    x = finite_record(weighted, "an exposure's record")
    sample_rate(fs_hz)
    duration = x.size / fs_hz
    x2 = x * x
    a_w = float(np.sqrt(np.mean(x2)))
    mtvv = float(np.max(running_rms(x, fs_hz, method=mtvv_method)))
    vdv = float((np.dot(x2, x2) / fs_hz) ** 0.25)
    peak = float(np.max(np.abs(x)))
    crest = peak / a_w if a_w > 0 else float("nan")
    mtvv_ratio = mtvv / a_w if a_w > 0 else float("nan")
    vdv_ratio = vdv / (a_w * duration ** 0.25) if a_w > 0 else float("nan")
    sufficient = bool(a_w > 0 and crest <= CREST_FACTOR_LIMIT and mtvv_ratio <= MTVV_RATIO_LIMIT
                      and vdv_ratio <= VDV_RATIO_LIMIT)
    note = assessment(duration, fs_hz, at_support)
    zone = health_zone(a_w, vdv, duration, daily_hours) if daily_hours is not None and note is None else None
    return Exposure(weighting, duration, a_w, mtvv, vdv, crest, peak, 1.4 * a_w * duration ** 0.25, mtvv_ratio,
                    vdv_ratio, sufficient, None if note else comfort_band(a_w), daily_hours,
                    zone["daily_vdv"] if zone else None, zone, note, mtvv_method)


def exposures(signals: np.ndarray, fs_hz: float, weighting: str = "wk", daily_hours: float | None = None,
              at_support: Sequence[bool] | None = None) -> list[Exposure]:
    """:func:`exposure` (exact weighting) of each column of ``signals`` (N, channels), weighted in one go;
    ``at_support`` per column (default all)."""
    x = np.asarray(signals, dtype=float)
    if x.ndim != 2 or x.shape[0] < 2:
        raise InputError(f"exposures need records of shape (N >= 2, channels), got {x.shape}")
    finite_samples(x)
    wt.get(weighting)
    weighted = wt.apply_exact(weighting, x - np.mean(x, axis=0), fs_hz)
    support = [True] * x.shape[1] if at_support is None else list(at_support)
    return [metrics(np.ascontiguousarray(weighted[:, j]), fs_hz, weighting, daily_hours, support[j])
            for j in range(x.shape[1])]


def exposure(signal: np.ndarray, fs_hz: float, weighting: str = "wk", daily_hours: float | None = None,
             method: str = "exact") -> Exposure:
    """ISO 2631-1 figures of an unweighted acceleration ``signal`` (N,) [m/s²] sampled at ``fs_hz``.

    Parameters
    ----------
    weighting : {"wk", "wd", "wc", "wb"}
    daily_hours : float, optional
        Daily exposure duration for the health guidance zone; None leaves it out.
    method : {"exact", "digital"}
        ``exact`` applies the analog weighting in the frequency domain (offline); ``digital`` the second-order
        sections, as the live node does.
    """
    x = finite_record(signal, "an exposure's record")
    wt.get(weighting)
    x = x - np.mean(x)  # gravity or a sensor offset: the weighting's high pass removes it anyway
    if method == "exact":
        weighted = wt.apply_exact(weighting, x, fs_hz)
    elif method == "digital":
        weighted = wt.apply(weighting, x, fs_hz)
    else:
        raise InputError(f"weighting method {method!r} unknown; valid: exact, digital")
    return metrics(weighted, fs_hz, weighting, daily_hours)


def seat_percent(seat_a_w: float, base_a_w: float) -> float:
    """SEAT % (ISO 10326-1): 100 a_w(seat) / a_w(seat base)."""
    if not base_a_w > 0:
        raise InputError(f"SEAT %: the seat-base a_w {base_a_w!r} must be > 0")
    return 100.0 * seat_a_w / base_a_w
