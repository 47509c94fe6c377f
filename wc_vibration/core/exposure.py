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

import copy
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from . import weighting as wt
from .config import load_yaml
from .errors import InputError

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
    x = np.asarray(weighted, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise InputError(f"an exposure needs a 1-D record of at least 2 samples, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(f"record holds {int(np.count_nonzero(~np.isfinite(x)))} non-finite samples")
    if not (np.isfinite(fs_hz) and fs_hz > 0):
        raise InputError(f"sampling rate {fs_hz!r} Hz must be finite and > 0")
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
    if not np.all(np.isfinite(x)):
        raise InputError(f"record holds {int(np.count_nonzero(~np.isfinite(x)))} non-finite samples")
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
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise InputError(f"an exposure needs a 1-D record of at least 2 samples, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(f"record holds {int(np.count_nonzero(~np.isfinite(x)))} non-finite samples")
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


class Accumulator:
    """Exposure sums of an already weighted stream, fed block by block; :meth:`figures` reads them out."""

    def __init__(self, fs_hz: float) -> None:
        self.fs_hz = float(fs_hz)
        self._window = max(int(round(RUNNING_TAU_S * fs_hz)), 1)
        self.reset()

    def reset(self) -> None:
        self.n = 0
        self.missed = 0  # samples lost on the way within the record (counted by the feeder); in the span
        self.sum2 = self.sum4 = 0.0
        self.peak = 0.0
        self.mtvv = 0.0
        self.running = 0.0
        self._recent: deque = deque()  # squared weighted samples covering the last window, in blocks
        self._recent_n = 0

    def add(self, weighted: np.ndarray) -> None:
        """Accumulate weighted samples (N,)."""
        x = np.asarray(weighted, dtype=float)
        if x.size == 0:
            return
        sq = x * x
        self.n += x.size
        self.sum2 += float(np.sum(sq))
        self.sum4 += float(np.sum(sq * sq))
        self.peak = max(self.peak, float(np.max(np.abs(x))))
        # running r.m.s. at every new sample, its window reaching back into earlier blocks
        history = np.concatenate(list(self._recent) + [sq]) if self._recent else sq
        energy = np.concatenate([[0.0], np.cumsum(history)])
        ends = np.arange(history.size - x.size + 1, history.size + 1)
        window = np.maximum(energy[ends] - energy[np.maximum(ends - self._window, 0)], 0.0) / self._window
        self.mtvv = max(self.mtvv, float(np.sqrt(window.max())))
        self.running = float(np.sqrt(window[-1]))
        self._recent.append(sq)
        self._recent_n += sq.size
        while self._recent and self._recent_n - self._recent[0].size >= self._window:
            self._recent_n -= self._recent.popleft().size

    def figures(self, daily_hours: float | None = None, at_support: bool = True) -> dict:
        """a_w, 1 s running r.m.s., MTVV, VDV, crest factor, and the comfort band (and health zone) where they
        apply (:func:`assessment`: ``comfort`` None and ``note`` why not), as a dict."""
        if self.n == 0:
            return {"samples": 0}
        duration = (self.n + self.missed) / self.fs_hz  # the span: lost samples take their time too
        a_w = float(np.sqrt(self.sum2 / self.n))
        vdv = float((self.sum4 / self.fs_hz) ** 0.25)
        note = assessment(duration, self.fs_hz, at_support)
        out = {"samples": self.n, "samples_missed": self.missed, "duration_s": duration,
               "running_a_w": self.running, "a_w": a_w,
               "mtvv": self.mtvv, "vdv": vdv, "crest_factor": self.peak / a_w if a_w > 0 else float("nan"),
               "comfort": None if note else comfort_band(a_w), "note": note}
        if daily_hours is not None and note is None:
            out["health_zone"] = health_zone(a_w, vdv, duration, daily_hours)
        return out


class RunningExposure(Accumulator):
    """An :class:`Accumulator` with the digital weighting in front: fed unweighted blocks.

    Parameters
    ----------
    fs_hz : float
        Sampling rate; the digital weighting is designed for it.
    weighting : str
    """

    def __init__(self, fs_hz: float, weighting: str = "wk") -> None:
        self.weighting = weighting
        self.filter = wt.StreamingWeighting(weighting, fs_hz)
        super().__init__(fs_hz)

    def reset(self) -> None:
        self.filter.reset()
        super().reset()

    def add(self, samples: np.ndarray) -> None:  # type: ignore[override]
        """Weight and accumulate a block of unweighted samples (N,)."""
        super().add(self.filter.block(np.asarray(samples, dtype=float)))


#: The live rate: a flush whose mean interval differs from the record's rate by more than this fraction is
#: out of line; RATE_CHANGE_FLUSHES such flushes in a row are a change of rate (the figures restart, said in
#: ``rate_change``). A sensor stamped on receipt jitters by a tenth of its interval from sample to sample
#: (0.5 ms at 200 Hz), which moves a 1 s flush's mean interval by well under 1 %; a rate that really changes
#: (a driver reconfigured, 200 -> 400 Hz) moves it by tens of per cent.
RATE_TOLERANCE = 0.05
RATE_CHANGE_FLUSHES = 2
#: The rate is fixed on the first stamps that span this long [s] (or hold RATE_MIN_SAMPLES): the mean interval of
#: n jittered stamps is off by up to (jitter span) / (n - 1), 2 % for the 50 samples a first flush can catch at
#: 200 Hz with +-0.5 ms, 0.05 % for the 400 of 2 s. The figures wait for them (a record that ends sooner is
#: weighed at once).
RATE_MIN_SPAN_S = 2.0
RATE_MIN_SAMPLES = 1000

#: Below this rate the live weighting is the exact FIR (:class:`~wc_vibration.core.weighting.ExactStreamingWeighting`,
#: figures 2 s late); at and above it the second-order sections (error <= 1.4 % to 80 Hz, 0.06 % to 20 Hz at
#: 1 kHz; cheaper: the FIR of a 1 kHz stream has 22,000 taps).
EXACT_BELOW_HZ = 999.0


def stream_rate_hz(intervals_ns: np.ndarray, max_gap_ns: int) -> float:
    """The sample rate [Hz] a live stream's stamp intervals (N,) show: the mean of the intervals within 1.5x their
    median (gaps beyond ``max_gap_ns`` and intervals that miss samples, lost on the way, left out; stamp jitter
    of up to a quarter interval averaged away)."""
    steady = intervals_ns[intervals_ns <= max_gap_ns]
    steady = steady if steady.size else intervals_ns
    core = steady[steady < 1.5 * float(np.median(steady))]
    return 1e9 / float(np.mean(core if core.size else steady))


class ExposureTracker:
    """Live exposure of several body segments: cumulative and per cushion (the node's bookkeeping).

    Samples are buffered by :meth:`push` (cheap, per sample) and weighted in blocks by :meth:`flush`. The
    sampling rate is taken from the stamps: the mean interval of the first 2 s (:data:`RATE_MIN_SPAN_S`), then
    kept; jittered stamps
    (a sensor stamped on receipt) leave it be. Only :data:`RATE_CHANGE_FLUSHES` flushes in a row whose mean
    interval is more than :data:`RATE_TOLERANCE` off it are a change of rate: the figures restart (they are
    only defined for one rate), ``rate_changes`` counts it and ``rate_change`` says from what to what. A gap (``gap=True`` at the next flush)
    ends a record: the samples the weighting still holds are weighted (as if zeros followed, as offline) and
    counted, then the filters restart; the sums go on. :meth:`flush` with ``end=True`` does the same when the
    input has stopped, so the last samples of a record are not left waiting for inputs that do not come.
    Below :data:`EXACT_BELOW_HZ` the weighting is exact; ``method`` and ``weighting_error`` say which and how
    far the sections are from the analog weighting.

    Parameters
    ----------
    segments : sequence of str
    weighting : str
    """

    def __init__(self, segments, weighting: str = "wk", max_gap_s: float = 0.1) -> None:
        self.segments = tuple(segments)
        self.max_gap_ns = int(max_gap_s * 1e9)
        self.weighting = wt.get(weighting).name
        self.fs_hz: float | None = None
        self.rate_changes = 0
        self.rate_change = ""  # the last change of rate, as text ("200.0 Hz -> 400.0 Hz")
        self._off_rate = 0  # flushes in a row whose rate is out of line
        self.cushion: str = ""
        self._stamps: list[int] = []
        self._values: list[tuple] = []
        self._blocks: list[tuple[np.ndarray, np.ndarray]] = []
        self.buffered = 0  # samples pushed in blocks since the last flush
        self.filters: dict = {}
        self.method = "sections"
        self.weighting_error = float("nan")
        self._last_stamp: int | None = None
        self.ended: tuple[str, ExposureTracker] | None = None  # (why, snapshot) of the last rate change's record
        self.reset()

    def reset(self) -> None:
        """Forget every accumulated figure and restart the weighting (samples not yet weighted are dropped)."""
        self.total = {s: Accumulator(self.fs_hz) for s in self.segments} if self.fs_hz else {}
        self.per_cushion: dict[str, dict[str, Accumulator]] = {}
        for f in self.filters.values():
            f.reset()
        self._unweighted = np.empty(0, dtype=np.int64)  # stamps pushed into the filters, not yet out of them
        self._record_end_ns: int | None = None  # the newest stamp flushed since the reset
        self._switches: list[tuple[int, str]] = [(-1, self.cushion)]  # (first stamp, cushion)

    def snapshot(self) -> "ExposureTracker":
        """The figures as they stand, for good: :meth:`figures` of the copy are those of now, whatever this
        tracker takes afterwards. Weighted samples only: :meth:`end_record` first for a record's final figures."""
        frozen = copy.copy(self)
        frozen.total, frozen.per_cushion = copy.deepcopy(self.total), copy.deepcopy(self.per_cushion)
        frozen.ended = None
        return frozen

    @property
    def newest_stamp_ns(self) -> int | None:
        """Stamp [ns] of the newest sample pushed since the last :meth:`reset` (an ended record's too), or None."""
        stamp = self._newest_stamp()
        return self._record_end_ns if stamp < 0 else stamp

    def _newest_stamp(self) -> int:
        if self._stamps:
            return int(self._stamps[-1])
        if self._blocks:
            return int(self._blocks[-1][0][-1])
        return -1 if self._last_stamp is None else self._last_stamp

    def set_cushion(self, name: str, reset: bool = False) -> None:
        """Samples after the newest one pushed belong to cushion ``name``; ``reset`` restarts every figure."""
        self.cushion = name
        if reset:
            self.flush()
            self.reset()
        else:
            self._switches.append((self._newest_stamp() + 1, name))

    def push(self, t_ns: int, values: tuple) -> None:
        """One sample per segment (in ``segments`` order) at stamp ``t_ns``."""
        self._stamps.append(t_ns)
        self._values.append(values)

    def _pending_block(self) -> None:
        if self._stamps:
            self._blocks.append((np.asarray(self._stamps, dtype=np.int64),
                                 np.asarray(self._values, dtype=float).reshape(len(self._stamps), -1)))
            self._stamps, self._values = [], []

    def push_block(self, stamps_ns: np.ndarray, values: np.ndarray) -> None:
        """Samples (N,) stamps and (N, segments) values at once."""
        self._pending_block()
        self._blocks.append((np.asarray(stamps_ns, dtype=np.int64), np.asarray(values, dtype=float)))
        self.buffered += len(stamps_ns)

    def _restart(self, fs: float) -> None:
        self.fs_hz = fs
        exact = fs < EXACT_BELOW_HZ
        self.method = "exact" if exact else "sections"
        make = wt.ExactStreamingWeighting if exact else wt.StreamingWeighting
        self.filters = {s: make(self.weighting, fs) for s in self.segments}
        self.weighting_error = 0.0 if exact else wt.digital_error(self.weighting, fs)
        self.reset()

    @property
    def held(self) -> int:
        """Samples pushed into the weighting whose weighted values have not come out yet."""
        return int(self._unweighted.size)

    def flush(self, end: bool = False) -> None:
        """Weight and accumulate the buffered samples, each for the cushion in use at its stamp.

        A stamp interval longer than ``max_gap_s`` ends a record there (see the class docstring); ``end``
        ends the record after the last buffered sample (the input stopped).
        """
        self._pending_block()
        if self.fs_hz is None and not end and self._blocks:
            first = np.concatenate([b[0] for b in self._blocks])
            if first.size < RATE_MIN_SAMPLES and first[-1] - first[0] < RATE_MIN_SPAN_S * 1e9:
                return  # too few stamps yet to fix the rate on: jitter would move it (see RATE_MIN_SPAN_S)
        if self._blocks:
            stamps = np.concatenate([b[0] for b in self._blocks])
            values = np.concatenate([b[1] for b in self._blocks]).reshape(stamps.size, len(self.segments))
            self._blocks = []
            self.buffered = 0
            previous = self._last_stamp
            d = np.diff(stamps if previous is None else np.concatenate([[previous], stamps]))
            self._last_stamp = self._record_end_ns = int(stamps[-1])
            offset = 0 if previous is None else 1  # d[i] ends at stamps[i + 1 - offset]
            cuts = [int(i) + 1 - offset for i in np.flatnonzero(d > self.max_gap_ns)]
            missed = 0
            if d.size:
                fs = stream_rate_hz(d, self.max_gap_ns)
                within = d[d <= self.max_gap_ns]
                missed = int(np.maximum(np.rint(within * fs / 1e9) - 1, 0).sum())
                off = self.fs_hz is not None and abs(fs / self.fs_hz - 1) > RATE_TOLERANCE
                self._off_rate = self._off_rate + 1 if off else 0
                if self.fs_hz is None or self._off_rate >= RATE_CHANGE_FLUSHES:
                    if self.fs_hz is not None:
                        self.rate_changes += 1
                        self.rate_change = f"{self.fs_hz:.1f} Hz -> {fs:.1f} Hz"
                        self.ended = (f"input rate changed ({self.rate_change})", self.snapshot())
                    self._off_rate = 0
                    switches = self._switches
                    self._restart(fs)
                    self._switches = switches
            if self.fs_hz is None:
                return  # one sample so far: the rate is not known yet (it is dropped)
            for acc in self.total.values():
                acc.missed += missed
            lo = 0
            for cut in cuts + [stamps.size]:
                if cut > lo:
                    self._weigh(stamps[lo:cut], values[lo:cut])
                if cut < stamps.size:
                    self._end_record()  # a gap before stamps[cut]
                lo = cut
        if end and self.fs_hz is not None:
            self._end_record()

    def end_record(self) -> None:
        """End the record after the last sample pushed whatever stamp comes next (the model was reset): the
        buffered samples are weighted and the weighting drained; the figures go on."""
        self.flush(end=True)
        end = self._newest_stamp()
        if end >= 0:  # the record's last stamp stays known (newest_stamp_ns) after its samples are gone
            self._record_end_ns = end
        self._last_stamp = None
        self._switches = [(-1, self.cushion)]

    def new_record(self) -> None:
        """Start over on another timeline (a clock that jumped back, a bag replayed after live data):
        :meth:`end_record`, then every figure is forgotten."""
        self.end_record()
        self.reset()

    def _end_record(self) -> None:
        """Weigh what the filters still hold, then restart them (the next sample starts a new record)."""
        if not self.filters:
            return
        tails = [self.filters[s].drain() for s in self.segments]
        if tails[0].size:
            self._accumulate(self._unweighted[:tails[0].size], tails)
        self._unweighted = self._unweighted[:0]

    def _weigh(self, stamps: np.ndarray, values: np.ndarray) -> None:
        weighted = [self.filters[s].block(values[:, j]) for j, s in enumerate(self.segments)]
        queue = np.concatenate([self._unweighted, stamps])
        done, self._unweighted = queue[:weighted[0].size], queue[weighted[0].size:]
        self._accumulate(done, weighted)

    def _accumulate(self, done: np.ndarray, weighted: list[np.ndarray]) -> None:
        """Add weighted samples (stamps ``done``) to the totals and to the cushion in use at each stamp."""
        for j, s in enumerate(self.segments):
            self.total[s].add(weighted[j])
        # split what came out by the cushion in use at each sample's stamp
        starts = np.array([b for b, _ in self._switches], dtype=np.int64)
        owner = np.searchsorted(starts, done, side="right") - 1
        for k in np.unique(owner):
            name = self._switches[k][1]
            acc = self.per_cushion.setdefault(name, {s: Accumulator(self.fs_hz) for s in self.segments})
            mask = owner == k
            for j, s in enumerate(self.segments):
                acc[s].add(weighted[j][mask])
        if self._unweighted.size:  # switches no sample still waiting can belong to are no longer needed
            keep = max(int(np.searchsorted(starts, self._unweighted[0], side="right")) - 1, 0)
            self._switches = self._switches[keep:]
        else:
            self._switches = self._switches[-1:]

    def figures(self, segment: str, daily_hours: float | None = None, at_support: bool = True) -> dict:
        """Cumulative figures of ``segment`` plus ``per_cushion`` {cushion: {a_w, vdv, duration_s}}."""
        if segment not in self.total:
            return {"samples": 0}
        out = self.total[segment].figures(daily_hours, at_support)
        out["per_cushion"] = {name: {k: v for k, v in acc[segment].figures().items()
                                     if k in ("a_w", "vdv", "duration_s")}
                              for name, acc in self.per_cushion.items() if acc[segment].n}
        return out
