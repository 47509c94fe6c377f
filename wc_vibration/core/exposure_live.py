"""Live ISO 2631-1 exposure, for a stream fed sample by sample or block by block (the node's bookkeeping): the
sums a record's figures are read from (:class:`Accumulator`), the running r.m.s. and MTVV kept as it goes
(:class:`RunningExposure`), and the tracker of several body segments with its rate, its records and its
per-cushion figures (:class:`ExposureTracker`). The figures and rules themselves are the whole record's
(:mod:`.exposure`): a stream gives the figures its record would.
"""

from __future__ import annotations

import copy
from collections import deque

import numpy as np

from . import weighting as wt
from .exposure import RUNNING_TAU_S, assessment, comfort_band, health_zone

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
