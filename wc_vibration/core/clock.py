"""The sensor's sample clock, recovered from the stamps a stream arrives with.

Why: USB and serial IMUs are usually stamped when their data reaches the host, and a USB serial adapter's
latency timer hands samples over in bursts (at 200 Hz: three samples within microseconds, then 15 ms of
nothing). Stepping the model by those stamps squeezes the input in time within every burst (the seat output
was 10 % r.m.s. off), and every distinct interval costs a matrix exponential. A sensor samples on its own
steady clock, so each sample has a place ``t_k = a + T k`` on it; this module finds ``T`` (the period) and
``a`` (the phase) and gives every sample that place.

**Method** (device-to-host time translation, as ethz-asl's cuckoo_time_translator's convex-hull estimator and
the linear-programming skew estimators do): an arrival stamp is never earlier than the sample it carries,
``r_k >= t_k``, so the sensor's clock lies *under* the points ``(k, r_k)`` and touches them at the samples that
came with the least latency. The estimate is the supporting line below all points that minimises the summed
distance to them: the edge of their lower convex hull that spans the mean index (:func:`lower_support_line`).
The index ``k`` is the sample's count since the clock settled, plus the samples counted lost.

- **Settling**: the first samples of a timeline are held until the line is fitted: after
  :data:`SETTLE_MIN_SAMPLES` when every interval is already a whole number of one period (a sensor's own
  clock, stamps within a quarter period) that arrived over at least :data:`SETTLE_EARLY_MIN_S`, else after
  ``settle_s`` of arrivals (bursts, jitter) — the held
  samples are then released together, each at its place.
- **Per sample**: the place on the line. A sample that arrives earlier than its place by more than
  :data:`PHASE_TOLERANCE` periods moves the line down to it (it cannot have been made later than it came: a
  *phase step*). With timely stamps (every residual within a quarter period over the last second), a sample
  later than its place by more than half a period is held for one sample: if the next one is late by as much,
  samples were lost on the way and both move on by that count; if not, it was only late (a stalled callback).
- **Every** :data:`BLOCK_S`: the smallest residual of the block is kept (the envelope). When the envelope of
  the last :data:`ENVELOPE_S` has risen above the line by whole periods (within :data:`LOSS_TOLERANCE`), that
  many samples were lost (bursty stamps cannot show a loss sooner); any other rise beyond the tolerance is a
  host that became later, and moves the phase up, by at most :data:`PHASE_STEP_UP` of a period a block. The
  period is refitted on the envelope points of the last ``window_s``, so a sensor clock that drifts against
  ROS time is followed. Two blocks in a row in which most samples needed a correction are a change of rate:
  the clock starts over and settles on what comes next.
- **Stalls**: :meth:`SampleClock.is_stall` tells a silence of the host's (a stalled receipt-stamping callback,
  whose queued samples then catch up) from a pause of the sensor's, for the caller that found the silence.

Output stamps are the recovered places (integer ns, rounded). The model is integrated on them, so a stream
has one or two distinct intervals per rate (the period rounded down and up), whatever its stamps do. The
recovered places lag the sensor's true sampling instants by the smallest latency seen, which no host can
know; it is constant, and the same for every output. A gap, a jump and a second timeline are the stamp
gate's (:mod:`.timeline`) to find, before this clock sees the samples.

One class of ~450 lines: settling, releasing and re-phasing are one state machine over the held samples.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

#: Samples a stream of timely stamps settles on (all intervals a whole number of one period within 1/4 period).
SETTLE_MIN_SAMPLES = 10
#: ... arriving over at least this long [s]: a driver's first samples published at once (seen here with `rclpy`
#: warming up: a dozen 50 us apart) would otherwise look like a fast sensor's steady clock.
SETTLE_EARLY_MIN_S = 0.05
#: Arrivals [s] a stream of bursty or jittered stamps settles on: long enough for tens of bursts.
SETTLE_S = 1.0
#: Samples held at most while settling (a fast stream settles on this many even before SETTLE_S).
SETTLE_MAX_SAMPLES = 4000
#: Length [s] of the blocks whose smallest residual makes the envelope.
BLOCK_S = 0.25
#: The envelope [s] whose rise above the line is a loss or a phase that drifted up (its last blocks).
ENVELOPE_S = 1.0
ENVELOPE_BLOCKS = round(ENVELOPE_S / BLOCK_S)
#: Envelope points [s] the period is refitted on.
WINDOW_S = 10.0
#: A residual within this share of a period is no reason to move the line.
PHASE_TOLERANCE = 0.05
#: An envelope risen by whole periods within this share of one is a loss; by any other amount it is a host that
#: became later (a loaded machine stamping on receipt), and the phase follows it.
LOSS_TOLERANCE = 0.25
#: The phase moves up by at most this share of a period per block, so that no output interval comes out 1.5
#: periods long (which the exposure would count as a sample missed) for a host that was only late.
PHASE_STEP_UP = 0.25
#: Residuals within this share of a period over the envelope make stamps *timely* (per-sample loss check).
TIMELY_SPREAD = 0.25
#: ... and a stream settles early (after SETTLE_MIN_SAMPLES) only when its intervals are within this share.
SETTLE_EARLY_SPREAD = 0.02
#: Timely stamps: at most this many samples lost in a row, and at least TIMELY_SINGLE of the intervals single.
TIMELY_MAX_SKIP = 4
TIMELY_SINGLE = 0.9
#: A stamp within this [ns] of its place is its own place (the ns rounding of a grid, e.g. 300 Hz, kept exact).
SNAP_NS = 1
#: The shortest period [ns] a fit may give (100 kHz); a shorter one is stamps that do not advance.
PERIOD_MIN_NS = 10_000
#: Envelope [s] a refit needs at least.
REFIT_MIN_S = 1.0
#: A refitted period further than this from the one in use is not taken (the rate-change rule decides).
REFIT_LIMIT = 0.05

SETTLING, RUNNING = "settling", "running"


def lower_support_line(k: np.ndarray, r: np.ndarray) -> tuple[float, float]:
    """The line ``r = a + T k`` under every point that minimises the summed distance to them.

    It is the edge of the points' lower convex hull that spans the mean of ``k`` (the linear-programming
    solution of ``min sum(r - a - T k)`` subject to ``r >= a + T k``).

    Parameters
    ----------
    k : ndarray, shape (N,)
        Sample indices, strictly increasing (N >= 2).
    r : ndarray, shape (N,)
        Arrival stamps [ns].

    Returns
    -------
    (a, T) : (float, float)
        Intercept [ns] at ``k = 0`` and slope [ns per sample].
    """
    k = np.asarray(k, dtype=float)
    r = np.asarray(r, dtype=float)
    if k.size < 2 or np.any(np.diff(k) <= 0):
        raise ValueError(f"lower_support_line needs >= 2 points with increasing indices, got {k.size}")
    hull: list[int] = []
    for i in range(k.size):  # monotone chain, lower hull
        while len(hull) >= 2:
            i0, i1 = hull[-2], hull[-1]
            if (k[i1] - k[i0]) * (r[i] - r[i0]) - (r[i1] - r[i0]) * (k[i] - k[i0]) <= 0:
                hull.pop()
            else:
                break
        hull.append(i)
    mean = float(k.mean())
    for i0, i1 in zip(hull, hull[1:]):
        if k[i1] >= mean:
            break
    slope = (r[i1] - r[i0]) / (k[i1] - k[i0])
    return float(r[i0] - slope * k[i0]), float(slope)


class SampleClock:
    """Recovers a stream's sample clock from its arrival stamps (see the module docstring).

    Parameters
    ----------
    settle_s : float
        Arrivals [s] a stream whose stamps are not timely settles on.
    window_s : float
        Envelope [s] the period is refitted on.

    Attributes
    ----------
    period_ns : float or None
        The recovered period [ns per sample], None until settled.
    lost : int
        Samples counted lost on the way (the line moved on by them); ``losses`` the times it happened.
    phase_steps : int
        Times the phase moved (by more than the tolerance) without a loss.
    rate_changes : int
        Times the clock started over on a change of rate.
    timely : bool
        Whether the stamps are timely (residuals within a quarter period): losses are then told per sample.
    """

    def __init__(self, settle_s: float = SETTLE_S, window_s: float = WINDOW_S) -> None:
        if not (np.isfinite(settle_s) and settle_s > 0):
            raise ValueError(f"settle_s {settle_s!r} must be finite and > 0")
        if not (np.isfinite(window_s) and window_s > 0):
            raise ValueError(f"window_s {window_s!r} must be finite and > 0")
        self.settle_ns = int(settle_s * 1e9)
        self.window_s = float(window_s)
        self.block_ns = int(BLOCK_S * 1e9)
        self.lost = self.losses = self.phase_steps = self.rate_changes = 0
        self.state = SETTLING
        self._pending: tuple[int, Any, float] | None = None
        self._last_out: int | None = None
        #: Every time inside is relative to this stamp [ns] (the timeline's first): ns since the epoch, 1.8e18,
        #: would leave float64 a resolution of 256 ns.
        self._base: int | None = None
        self._settle_anew()

    # -- state ------------------------------------------------------------------------------------------
    def restart(self) -> list[tuple[int, Any]]:
        """Forget the clock (a new timeline): what comes next settles anew and may be earlier than anything
        released so far. Returns the sample still pending, at its place (as merely late)."""
        released = self._absolute(self._settle_anew())
        self._last_out = None
        self._base = None  # the next timeline's first stamp
        return released

    def _settle_anew(self) -> list[tuple[int, Any]]:
        """Forget the period and phase (a change of rate): what comes next settles anew, after what went out."""
        released = self._release_pending()
        self.state = SETTLING
        self.period_ns: float | None = None
        self.timely = False
        self._held: list[tuple[int, Any]] = []
        self._irregular = False
        self._clear_envelope()
        return released

    def resume(self) -> list[tuple[int, Any]]:
        """The stream paused (a gap): keep the period, take the phase anew from the next sample. Returns the
        samples this releases (the pending one; or the held ones, settled on what there is)."""
        if self.state == SETTLING:
            return self._absolute(self._settle()) if len(self._held) >= 2 else self.flush()
        released = self._absolute(self._release_pending())
        self._anchor_t = None  # set by the next sample
        self._clear_envelope()
        return released

    def is_stall(self, last_ns: int, held_ns: list[int]) -> bool:
        """Whether a silence of the stamps longer than a gap (from ``last_ns`` to the first of ``held_ns`` [ns],
        the samples that came after it) was the host's and not the sensor's: on a loaded machine a receipt-
        stamping callback stalls, and the samples queued meanwhile then arrive at once, ahead of the clock by
        about as many as the silence would have held. It is a stall when, at some point of the run, at least half
        of those have arrived ahead of the recovered period. After a real pause the stream starts again at its
        own spacing (ahead by a USB adapter's burst, 3 or 4), and a sensor's own clock never crowds its stamps,
        so their gaps stay gaps."""
        if self.settled:
            period = self.period_ns
        elif len(self._held) >= 2:  # still settling: the mean interval of what it holds
            period = (self._held[-1][0] - self._held[0][0]) / (len(self._held) - 1)
        else:
            return False
        if len(held_ns) < 2 or not period > 0:
            return False
        last_ns -= self._base or 0  # held_ns and last_ns are absolute; the settling buffer is relative
        held_rel = [t - (self._base or 0) for t in held_ns]
        # the most samples that arrived ahead of the clock at any point of the run: a catch-up that comes in
        # several chunks (a busy machine) still shows, a second stall later in the run does not hide it
        start = held_rel[0]
        excess = max(k + 1 - (t - start) / period for k, t in enumerate(held_rel))
        return excess >= 0.5 * (start - last_ns) / period

    @property
    def settled(self) -> bool:
        """True once the period is known."""
        return self.state == RUNNING

    @property
    def held(self) -> int:
        """Samples held now (settling, or the one whose lateness the next sample decides)."""
        return len(self._held) + (self._pending is not None)

    # -- samples ----------------------------------------------------------------------------------------
    def push(self, r_ns: int, payload: Any = None) -> list[tuple[int, Any]]:
        """One sample arrived with stamp ``r_ns`` [ns] (later than the last one pushed, or behind it by jitter);
        the samples released now, each ``(recovered stamp [ns], payload)``, in order of their places."""
        if self._base is None:
            self._base = int(r_ns)
        return self._absolute(self._take(int(r_ns) - self._base, payload))

    def _take(self, r: int, payload: Any) -> list[tuple[int, Any]]:
        """:meth:`push` with the stamp relative to the base; the places released, relative too."""
        if self.state == SETTLING:
            self._held.append((r, payload))
            return self._settle() if self._ready_to_settle() else []
        return self._run(r, payload)

    def _absolute(self, released: list[tuple[int, Any]]) -> list[tuple[int, Any]]:
        base = self._base or 0
        return [(base + t, payload) for t, payload in released]

    def flush(self) -> list[tuple[int, Any]]:
        """The input went quiet: settle on what is held (a lone sample goes out at its stamp) and release the
        pending sample as late."""
        if self.state == RUNNING:
            return self._absolute(self._release_pending())
        if len(self._held) >= 2:
            return self._absolute(self._settle())
        out = [(self._after_last(r), p) for r, p in self._held]
        self._held = []
        return self._absolute(out)

    # -- settling ---------------------------------------------------------------------------------------
    def _ready_to_settle(self) -> bool:
        held = self._held
        n = len(held)
        if n >= SETTLE_MAX_SAMPLES or held[-1][0] - held[0][0] >= self.settle_ns:
            return n >= 2
        if n < SETTLE_MIN_SAMPLES or held[-1][0] - held[0][0] < SETTLE_EARLY_MIN_S * 1e9:
            return False
        return timely_indices(np.array([r for r, _ in held], dtype=np.int64), SETTLE_EARLY_SPREAD) is not None

    def _settle(self) -> list[tuple[int, Any]]:
        held, self._held = self._held, []
        r = np.array([s for s, _ in held], dtype=np.int64)
        k = timely_indices(r)
        self.timely = k is not None
        if k is None:
            k = np.arange(r.size, dtype=np.int64)
        a, period = lower_support_line(k, r - r[0])
        if not period >= PERIOD_MIN_NS:  # stamps that do not advance: the mean interval, under every point
            period = max(float(r[-1] - r[0]) / max(int(k[-1]), 1), float(PERIOD_MIN_NS))
            a = float(np.min(r - r[0] - period * k))
        skipped = int(k[-1]) + 1 - r.size
        if skipped:
            self.lost += skipped
            self.losses += int(np.count_nonzero(np.diff(k) > 1))
        self.period_ns = period
        self.state = RUNNING
        self._anchor_k, self._anchor_t = 0, float(r[0]) + a
        self._k = int(k[-1])
        self._clear_envelope()
        # the settle window's envelope seeds the refits: each block's earliest arrival against the line
        residual = r - r[0] - (a + period * k)
        block = (r - r[0]) // self.block_ns
        for b in np.unique(block):
            i = np.flatnonzero(block == b)
            i = int(i[np.argmin(residual[i])])
            self._history.append((int(k[i]), int(r[i])))
        out = []
        for (stamp, payload), i in zip(held, k):
            place = int(round(self._place(int(i))))
            out.append((self._after_last(stamp if abs(stamp - place) <= SNAP_NS else place), payload))
        return out

    # -- running ----------------------------------------------------------------------------------------
    def _clear_envelope(self) -> None:
        # (k, r, spread) of the last blocks' smallest residuals
        self._recent: deque[tuple[int, int, float]] = deque(maxlen=ENVELOPE_BLOCKS)
        self._history: deque[tuple[int, int]] = deque()  # envelope points (k, r) the period is refitted on
        self._block_start: int | None = None
        self._b_n = self._b_fix = self._b_max_n = 0
        self._b_min = self._b_max = 0.0
        self._b_min_k = self._b_min_r = -1

    def _place(self, k: int) -> float:
        return self._anchor_t + self.period_ns * (k - self._anchor_k)

    def _after_last(self, t: int) -> int:
        if self._last_out is not None and t <= self._last_out:
            t = self._last_out + 1
        self._last_out = t
        return t

    def _run(self, r: int, payload: Any) -> list[tuple[int, Any]]:
        out: list[tuple[int, Any]] = []
        if self._anchor_t is None:  # the first sample after a gap sets the phase
            self._anchor_t, self._anchor_k = float(r), self._k + 1
        if self._block_start is None:
            self._block_start = r
        elif r - self._block_start >= self.block_ns:
            out += self._end_block(r)
            if self.state == SETTLING:  # a change of rate: this sample begins the new settling
                return out + self._take(r, payload)
        period = self.period_ns
        k = self._k + 1
        residual = r - self._place(k)
        if self._pending is not None:
            pr, pp, p_res = self._pending
            self._pending = None
            # late by as much as the one before, one period after it: samples were lost (a stalled callback's
            # catch-up comes at once, not a period apart)
            if abs(residual - p_res) < TIMELY_SPREAD * period and abs(r - pr - period) < TIMELY_SPREAD * period:
                n = max(int(round(p_res / period)), 1)
                self.lost += n
                self.losses += 1
                self._b_fix += 1
                self._k += n
                k += n
                residual -= n * period
                p_res -= n * period
            self._note(self._k, pr, p_res)  # what it turned out to be: on its place, or late
            out.append((self._after_last(int(round(self._place(self._k)))), pp))
        self._b_n += 1
        if residual < -PHASE_TOLERANCE * period:  # earlier than its place: the clock is later, move it down
            # (never by more than half a period past the last place: a stamp behind the last one is jitter)
            low = -np.inf if self._last_out is None else self._last_out + 0.5 * period
            self._anchor_k, self._anchor_t = k, max(float(r), low)
            self.phase_steps += 1
            self._b_fix += 1
            residual = 0.0
        self._k = k
        if self.timely and residual > 0.5 * period:  # the next sample tells a loss from a late one
            self._pending = (r, payload, residual)
            return out
        self._note(k, r, residual)
        place = int(round(self._place(k)))
        out.append((self._after_last(r if abs(r - place) <= SNAP_NS else place), payload))
        return out

    def _note(self, k: int, r: int, residual: float) -> None:
        """The block's earliest arrival (against the line) and its spread of residuals."""
        if self._b_min_k < 0 or residual < self._b_min:
            self._b_min, self._b_min_k, self._b_min_r = residual, k, r
        if self._b_max_n == 0 or residual > self._b_max:
            self._b_max = residual
        self._b_max_n += 1

    def _release_pending(self) -> list[tuple[int, Any]]:
        if self._pending is None:
            return []
        _, payload, _ = self._pending
        self._pending = None
        return [(self._after_last(int(round(self._place(self._k)))), payload)]

    def _end_block(self, r: int) -> list[tuple[int, Any]]:
        """The block ended with the arrival ``r``: envelope, losses, phase, period, change of rate."""
        period = self.period_ns
        n, fixes = self._b_n, self._b_fix
        if n:
            self._recent.append((self._b_min_k, self._b_min_r, self._b_max - self._b_min))
            self._history.append((self._b_min_k, self._b_min_r))
        self._block_start = r
        self._b_n = self._b_fix = self._b_max_n = 0
        self._b_min_k = -1
        irregular = n >= 4 and fixes > n / 2
        if irregular and self._irregular:  # two blocks in a row: the sensor changed its rate
            self.rate_changes += 1
            return self._settle_anew()
        self._irregular = irregular
        while self._history and self._history[0][0] < self._k - self.window_s * 1e9 / period:
            self._history.popleft()
        if not self._recent:
            return []
        self.timely = max(spread for *_, spread in self._recent) < TIMELY_SPREAD * period
        rises = [rr - self._place(kk) for kk, rr, _ in self._recent]  # against the line as it is now
        floor = min(rises)
        full = len(self._recent) == ENVELOPE_BLOCKS
        out: list[tuple[int, Any]] = []
        if full and len(rises) >= 3 and all(b - a > 0.5 * period for a, b in zip(rises, rises[1:])):
            self.rate_changes += 1  # later every block: the sensor is slower than the clock
            return self._settle_anew()
        whole = int(round(floor / period))
        if full and whole >= 1 and abs(floor - whole * period) <= LOSS_TOLERANCE * period:
            # the envelope rose by whole periods: samples were lost
            out = self._release_pending()
            lost = whole
            self.lost += lost
            self.losses += 1
            self._k += lost
            floor -= lost * period
            self._recent.clear()  # the points before the loss carry other indices
            self._history.clear()
        if full and floor > PHASE_TOLERANCE * period:  # the envelope drifted up: so does the phase, by steps
            # no output interval can absorb whole (a host late for a while is not a loss)
            self._anchor_k, self._anchor_t = self._k, self._place(self._k) + min(floor, PHASE_STEP_UP * period)
            self.phase_steps += 1
        if len(self._history) >= 4 and self._history[-1][0] - self._history[0][0] >= REFIT_MIN_S * 1e9 / period:
            k = np.array([kk for kk, _ in self._history], dtype=np.int64)
            rr = np.array([x for _, x in self._history], dtype=np.int64)
            a, slope = lower_support_line(k - k[0], rr - rr[0])
            if abs(slope / period - 1) <= REFIT_LIMIT:  # the line of the last window_s: period and phase
                fitted = rr[0] + a + slope * (self._k - k[0])
                if abs(fitted - self._place(self._k)) <= PHASE_TOLERANCE * period:
                    self._anchor_t = fitted
                else:  # a larger move is the envelope rules' to make
                    self._anchor_t = self._place(self._k)
                self._anchor_k = self._k
                self.period_ns = slope
        return out


def timely_indices(r: np.ndarray, spread: float = TIMELY_SPREAD) -> np.ndarray | None:
    """Sample indices of stamps (N,) [ns] that sit on one period within ``spread`` of it (a skipped index for
    each lost sample), or None when they do not (bursts, jitter beyond that, many samples lost)."""
    d = np.diff(r).astype(float)
    if d.size == 0:
        return None
    med = float(np.median(d))
    if med <= 0:
        return None
    steps = np.rint(d / med)
    if (np.any(steps < 1) or np.any(steps > TIMELY_MAX_SKIP + 1) or np.mean(steps == 1) < TIMELY_SINGLE
            or np.any(np.abs(d / med - steps) > spread)):
        return None
    return np.concatenate([[0], np.cumsum(steps)]).astype(np.int64)
