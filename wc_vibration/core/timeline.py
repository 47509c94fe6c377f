"""Which live samples continue the stream's timeline: a lone stamp out of line is refused, a jump is taken once
the stream goes on from it.

A sample is *in line* when its stamp is later than the last one taken by at most ``max_gap_ns``. A sample
earlier than the last one by no more than ``max_gap_ns`` (or equal to it) is refused at once (a repeated or
reordered stamp). Any other sample — earlier by more than ``max_gap_ns`` (a clock that jumped back, another
publisher's clock) or later by more (a clock that jumped ahead, a sensor that paused) — is held. Held samples
become the stream's timeline when ``confirm`` of them follow one another in line; they are then handed over
in order (a *jump* back, or a *gap* ahead), so that nothing of a real jump is lost. A sample in line with the
old timeline in the meantime refuses the held ones (a glitch), and a held sample that the next one does not
continue is refused in its turn. Two publishers interleaving two clocks therefore never make a timeline of the
other's samples: every other sample is refused, and counted. When the stream stops with samples held,
:meth:`settle` decides them: held samples ahead of the timeline are a gap (nothing came to contradict them),
held samples behind it are refused.

Stamps taken by the node on receipt (``input.stamp_source: receipt``) come from a clock that only goes forward,
so a stamp ahead is never a glitch: the host stalled. For such a ``monotonic`` gate every later sample continues
the held run, however long the silence before it: a callback that stalls again before the run is confirmed
(two stalls around one sample) loses nothing.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .units import NS_PER_S

#: Samples in a row, in line with each other, that make a stamp out of line a new timeline.
CONFIRM_SAMPLES = 10
#: ... and for how long they must have kept coming [s] (the node passes arrival times).
CONFIRM_S = 0.25
#: The longest interval between two samples of one record [s] (``input.max_gap_s``, every command's default):
#: a longer one restarts the model from rest.
MAX_GAP_S = 0.1

TAKE, HOLD, JUMP, GAP = "take", "hold", "jump", "gap"


@dataclass
class Verdict:
    """What to do with the samples after one offer.

    Attributes
    ----------
    action : str
        ``take`` (integrate ``samples``, the offered one), ``hold`` (nothing yet), ``jump`` (a new timeline
        earlier than the last: end the record, then integrate ``samples``), ``gap`` (the stream goes on later
        than ``max_gap_ns`` after the last: integrate ``samples``, the first after a gap).
    samples : list of (stamp_ns, payload)
        In stamp order.
    refused : list of (stamp_ns, payload)
        Samples given up: held ones that did not become a timeline, or the offered one.
    reason : str
        Why ``refused`` were: ``stamp_not_increasing`` or ``stamp_out_of_line``.
    """

    action: str
    samples: list = field(default_factory=list)
    refused: list = field(default_factory=list)
    reason: str = ""


class StampGate:
    """Decides sample by sample whether a stamp continues the stream (see the module docstring).

    Parameters
    ----------
    max_gap_ns : int
        The longest interval [ns] between two samples of one timeline (``input.max_gap_s``).
    confirm : int
        Samples in a row that make a timeline of stamps out of line (>= 1; 1 takes every jump at once).
    confirm_ns : int
        How long [ns] held samples must have kept arriving as well (0: the count alone; needs ``offer``'s now_ns).
    monotonic : bool
        The stamps come from a clock that only goes forward (the node's own, on receipt): a later sample always
        continues the held run, as a silence ahead is the host's stall and never a glitch.
    """

    def __init__(self, max_gap_ns: int, confirm: int = CONFIRM_SAMPLES, confirm_ns: int = 0,
                 monotonic: bool = False) -> None:
        if confirm < 1:
            raise ValueError(f"confirm {confirm!r} must be >= 1")
        self.max_gap_ns = int(max_gap_ns)
        self.confirm = int(confirm)
        self.confirm_ns = int(confirm_ns)
        self.monotonic = bool(monotonic)
        self.last_ns: int | None = None
        #: A stamp up to this much [ns] behind the last (not equal to it) is in line too: jitter that a recovered
        #: sample clock puts back in order (core/clock.py); 0 refuses every stamp that is not later.
        self.behind_ns = 0
        self.held: list[tuple[int, Any]] = []
        self._held_since: int | None = None  # arrival time [ns] of the first held sample (offer's now_ns)

    def reset(self) -> None:
        """Forget the timeline: the next sample is taken whatever its stamp."""
        self.last_ns = None
        self.held = []

    def take_in_line(self, t_ns: int) -> bool:
        """The per-sample fast path: True (and the stamp taken) when ``t_ns`` continues the timeline and nothing
        is held; False means nothing happened, and :meth:`offer` decides."""
        last = self.last_ns
        if last is not None and not self.held and last - self.behind_ns < t_ns <= last + self.max_gap_ns \
                and t_ns != last:
            if t_ns > last:
                self.last_ns = t_ns
            return True
        return False

    def offer(self, t_ns: int, payload: Any = None, now_ns: int | None = None) -> Verdict:
        """One sample (stamp [ns], anything to hand back; ``now_ns`` its arrival on a steady clock); what to do now.

        With ``confirm_ns`` and arrival times, held samples also need to have kept coming for that long, with no
        sample of the old timeline among them: a second publisher whose samples arrive in bursts (a busy
        subscriber takes each writer's queue in turn) does not make a timeline of a burst."""
        last = self.last_ns
        if last is None:
            self.last_ns = t_ns
            return Verdict(TAKE, [(t_ns, payload)])
        if last - self.behind_ns < t_ns <= last + self.max_gap_ns and t_ns != last:
            refused, self.held = self.held, []
            self.last_ns = max(t_ns, last)
            return Verdict(TAKE, [(t_ns, payload)], refused, "stamp_out_of_line" if refused else "")
        if last - self.max_gap_ns <= t_ns <= last:
            return Verdict(HOLD, refused=[(t_ns, payload)], reason="stamp_not_increasing")
        refused: list = []
        if self.held and self.held[-1][0] < t_ns and (self.monotonic or t_ns <= self.held[-1][0] + self.max_gap_ns):
            self.held.append((t_ns, payload))
        elif (len(self.held) >= self.confirm and self.held[0][0] > last and t_ns > self.held[-1][0]
              and all(b[0] - a[0] <= self.max_gap_ns for a, b in zip(self.held, self.held[1:]))):
            # a run ahead of the timeline, long enough, and then the stamps fall silent again (a callback that
            # stalls twice within CONFIRM_S): the first gap happened; the new sample is held in its turn
            samples, self.held = self.held, [(t_ns, payload)]
            self._held_since = now_ns
            self.last_ns = samples[-1][0]
            return Verdict(GAP, samples)
        else:
            refused, self.held = self.held, [(t_ns, payload)]
            self._held_since = now_ns
        young = (now_ns is not None and self._held_since is not None and self.confirm_ns
                 and now_ns - self._held_since < self.confirm_ns)
        if len(self.held) < self.confirm or young:
            return Verdict(HOLD, refused=refused, reason="stamp_out_of_line" if refused else "")
        samples, self.held = self.held, []
        self.last_ns = samples[-1][0]
        return Verdict(JUMP if samples[0][0] < last else GAP, samples, refused,
                       "stamp_out_of_line" if refused else "")

    def settle(self) -> Verdict:
        """Decide the held samples now (the stream has gone quiet): ahead of the timeline they are a ``gap`` and
        taken, behind it they are refused; ``hold`` with nothing when none are held."""
        if not self.held:
            return Verdict(HOLD)
        samples, self.held = self.held, []
        if self.last_ns is None or samples[0][0] > self.last_ns:
            self.last_ns = samples[-1][0]
            return Verdict(GAP, samples)
        if len(samples) >= self.confirm:  # a jump back that went on long enough and nothing contradicted
            last, self.last_ns = self.last_ns, samples[-1][0]
            return Verdict(JUMP if samples[0][0] < last else GAP, samples)
        return Verdict(HOLD, refused=samples, reason="stamp_out_of_line")


def refusal(gate: StampGate, t_ns: int, last_ns: int | None, offered: int | None = None) -> str:
    """Why ``gate`` refused a sample stamped ``t_ns`` after the stream's ``last_ns``, with the numbers and what the
    stream did instead (``offered``: the stamp of the sample that decided it, None when the input went quiet)."""
    if last_ns is None:
        return f"stamp {t_ns / NS_PER_S:.6f} s"
    step = (t_ns - last_ns) / NS_PER_S
    if step <= 0 and t_ns >= last_ns - gate.max_gap_ns:
        return f"stamp {t_ns / NS_PER_S:.6f} s is not after the last one, {last_ns / NS_PER_S:.6f} s ({step:+.6f} s)"
    what = "after" if step > 0 else "before"
    held = (f"stamp {t_ns / NS_PER_S:.6f} s, {abs(step):.3f} s {what} the stream's last {last_ns / NS_PER_S:.6f} "
            f"s (beyond input.max_gap_s {gate.max_gap_ns / NS_PER_S:g} s: a pause, a jump or another "
            f"clock), was held and refused: ")
    rule = (f"{gate.confirm} samples in a row, each within input.max_gap_s of the one before and arriving "
            f"over {gate.confirm_ns / NS_PER_S:g} s, make a new timeline")
    if offered is None:
        return held + f"the input went quiet before that ({rule})"
    if last_ns < offered <= last_ns + gate.max_gap_ns:
        return held + (f"the next sample, {offered / NS_PER_S:.6f} s, went on from the stream's old timeline "
                       "(a lone glitch)")
    return held + (f"the next sample, {offered / NS_PER_S:.6f} s, is {(offered - t_ns) / NS_PER_S:+.3f} s from it, "
                   f"so the stream did not go on from it ({rule}); the samples from {offered / NS_PER_S:.6f} s "
                   "on are held in their turn")


@dataclass
class Gated:
    """What the gate made of a whole record's stamps (:func:`gate_record`).

    Attributes
    ----------
    keep : numpy.ndarray
        Indices (M,) of the samples of the record's last timeline, in stamp order.
    refused : collections.Counter
        Samples refused, by the gate's reason (``stamp_not_increasing``, ``stamp_out_of_line``).
    earlier : int
        Samples of the timelines that ended at a jump back (the live node's ``~/exposure/previous`` records).
    jumps : list of int
        The stamps [ns] each jump back went to.
    """

    keep: np.ndarray
    refused: Counter
    earlier: int
    jumps: list


def gate_record(stamps_ns: np.ndarray, max_gap_ns: int, confirm: int = CONFIRM_SAMPLES) -> Gated:
    """A record's samples offered to a :class:`StampGate` in their order, as the live node offers a stream's, and
    settled at the end (the input goes quiet): the samples the node integrates, for offline readers.

    ``stamps_ns`` (N,) int64 [ns]. A lone stamp out of line is refused and the stream goes on; a pause ahead is a
    gap (kept); a jump back that goes on ends the record, and only the last timeline is kept, as the node's
    figures are then of it. Arrival times are not known offline, so ``confirm`` samples in a row confirm a jump
    (the node also waits CONFIRM_S of arrivals: the same samples, later). The node's recovered clock lets the
    gate take jitter up to half a period behind the last stamp; offline, a stamp not after the last is refused.
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    d = np.diff(stamps)
    if np.all((d > 0) & (d <= max_gap_ns)):  # nearly every record: nothing to decide
        return Gated(np.arange(stamps.size), Counter(), 0, [])
    gate = StampGate(max_gap_ns, confirm)
    kept: list[int] = []
    refused: Counter = Counter()
    starts: list[int] = []  # where in ``kept`` each timeline after a jump begins
    jumps: list[int] = []

    def apply(verdict: Verdict) -> None:
        if verdict.refused:
            refused[verdict.reason] += len(verdict.refused)
        if verdict.action == JUMP:
            starts.append(len(kept))
            jumps.append(verdict.samples[0][0])
        kept.extend(i for _, i in verdict.samples)

    for i, t in enumerate(stamps.tolist()):
        if gate.take_in_line(t):
            kept.append(i)
        else:
            apply(gate.offer(t, i))
    apply(gate.settle())
    begin = starts[-1] if starts else 0
    return Gated(np.asarray(kept[begin:], dtype=np.int64), +refused, begin, jumps)
