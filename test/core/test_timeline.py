"""The live stamp gate: a lone stamp off the stream is refused, a stream that goes on from a jump is a new timeline,
two interleaved clocks never make one of the other's samples (core/timeline.py, no ROS)."""

from __future__ import annotations

import pytest

from wc_vibration.core.timeline import GAP, HOLD, JUMP, TAKE, StampGate

DT = 5_000_000  # 200 Hz [ns]
MAX_GAP = 100_000_000


def run(gate: StampGate, stamps: list[int]) -> tuple[list[int], list[int], list[str]]:
    """Stamps taken (in the order handed over), refused, and the actions: the fast path first, as the node does."""
    taken, refused, actions = [], [], []
    for t in stamps:
        if gate.take_in_line(t):
            taken.append(t)
            actions.append(TAKE)
            continue
        v = gate.offer(t, t)
        taken += [s for s, _ in v.samples]
        refused += [s for s, _ in v.refused]
        actions.append(v.action)
    return taken, refused, actions


def test_a_lone_sample_a_second_back_is_refused_and_the_stream_kept():
    stamps = [10_000_000_000 + k * DT for k in range(20)]
    glitch = stamps[:10] + [stamps[9] - 1_000_000_000] + stamps[10:]
    taken, refused, actions = run(StampGate(MAX_GAP, 5), glitch)
    assert taken == stamps and refused == [stamps[9] - 1_000_000_000]
    assert JUMP not in actions


def test_a_lone_sample_a_second_ahead_is_refused_too():
    stamps = [k * DT + 1 for k in range(20)]
    taken, refused, _ = run(StampGate(MAX_GAP, 5), stamps[:10] + [stamps[9] + 1_000_000_000] + stamps[10:])
    assert taken == stamps and refused == [stamps[9] + 1_000_000_000]


@pytest.mark.parametrize("confirm", [1, 3, 10])
def test_a_stream_that_goes_on_from_a_jump_is_a_new_timeline_with_nothing_lost(confirm):
    before = [1000 * 10**9 + k * DT for k in range(10)]
    after = [10 * 10**9 + k * DT for k in range(confirm + 5)]
    taken, refused, actions = run(StampGate(MAX_GAP, confirm), before + after)
    assert taken == before + after and refused == []
    assert actions.count(JUMP) == 1 and actions[len(before) + confirm - 1] == JUMP
    assert actions[len(before):len(before) + confirm - 1] == [HOLD] * (confirm - 1)


def test_a_pause_longer_than_max_gap_is_a_gap_once_the_stream_goes_on():
    stamps = [k * DT + 1 for k in range(10)] + [2 * 10**9 + k * DT for k in range(10)]
    taken, refused, actions = run(StampGate(MAX_GAP, 4), stamps)
    assert taken == stamps and refused == [] and actions.count(GAP) == 1 and JUMP not in actions


def test_two_interleaved_clocks_keep_the_first_and_refuse_every_other_sample():
    sensor = [k * DT + 1 for k in range(200)]  # a sensor clock from 0
    ros = [1_797_000_000 * 10**9 + k * DT for k in range(200)]  # ROS time
    mixed = [t for pair in zip(sensor, ros) for t in pair]
    gate = StampGate(MAX_GAP, 10)
    taken, refused, actions = run(gate, mixed)
    assert taken == sensor and refused == ros[:-1] and [t for t, _ in gate.held] == ros[-1:]  # the last: waiting
    assert JUMP not in actions and GAP not in actions


def test_repeated_and_slightly_earlier_stamps_are_refused_at_once_as_not_increasing():
    gate = StampGate(MAX_GAP, 3)
    assert gate.offer(10 * DT).action == TAKE
    for t in (10 * DT, 10 * DT - 50_000_000, 10 * DT):  # within max_gap behind: never held, never a timeline
        v = gate.offer(t)
        assert v.action == HOLD and v.reason == "stamp_not_increasing" and [s for s, _ in v.refused] == [t]
    assert gate.held == [] and gate.offer(11 * DT).action == TAKE


def test_reset_takes_the_next_stamp_whatever_it_is():
    gate = StampGate(MAX_GAP, 10)
    gate.offer(5 * 10**9)
    gate.reset()
    assert gate.offer(1).action == TAKE and gate.last_ns == 1
    with pytest.raises(ValueError, match="confirm 0"):
        StampGate(MAX_GAP, 0)


def test_samples_held_when_the_stream_stops_are_settled():
    """A stream that stops while samples are held: ahead of the timeline they are a gap and taken (a sensor that
    paused and sent a few more), behind it they are refused."""
    gate = StampGate(MAX_GAP, 10)
    for k in range(5):
        gate.offer(k * DT + 1)
    ahead = [2 * 10**9 + k * DT for k in range(3)]
    assert [gate.offer(t, t).action for t in ahead] == [HOLD] * 3
    v = gate.settle()
    assert v.action == GAP and [t for t, _ in v.samples] == ahead and gate.last_ns == ahead[-1]
    gate.offer(1)  # 2 s back, then quiet
    v = gate.settle()
    assert v.action == HOLD and [t for t, _ in v.refused] == [1] and v.reason == "stamp_out_of_line"
    assert gate.settle().action == HOLD and gate.held == []


def test_a_burst_of_the_other_clock_is_no_timeline_when_arrival_times_are_given():
    """A busy subscriber may take 15 samples of a second publisher in a row: with confirm_ns they must also have
    kept coming for that long, so the stream's next sample refuses them; a real jump is taken once it has."""
    gate = StampGate(MAX_GAP, 10, confirm_ns=250_000_000)
    now = 0
    for k in range(5):
        gate.offer(10**12 + k * DT, None, now)
    burst = [k * DT + 1 for k in range(15)]
    assert all(gate.offer(t, t, now + k * 1000).action == HOLD for k, t in enumerate(burst))
    v = gate.offer(10**12 + 5 * DT, None, now + 20_000)
    assert v.action == TAKE and [t for t, _ in v.refused] == burst
    jump = [10 * 10**9 + k * DT for k in range(60)]
    actions = [gate.offer(t, t, now + 10**9 + k * DT).action for k, t in enumerate(jump)]
    assert actions.count(JUMP) == 1 and actions.index(JUMP) == 50  # 0.25 s of a 200 Hz stream


def test_a_stamp_a_little_behind_the_last_is_taken_with_a_jitter_tolerance_but_a_repeat_is_not():
    """With ``behind_ns`` (the node sets half the recovered period), jitter that reorders two stamps is in line;
    the same stamp twice is still refused as not increasing."""
    gate = StampGate(MAX_GAP)
    gate.behind_ns = 500_000
    assert gate.offer(10_000_000).action == "take"
    assert gate.take_in_line(9_700_000) and gate.last_ns == 10_000_000
    assert not gate.take_in_line(10_000_000)
    verdict = gate.offer(10_000_000)
    assert verdict.refused and verdict.reason == "stamp_not_increasing"
    assert not gate.take_in_line(9_400_000)


def test_the_reason_a_held_stamp_was_refused_says_what_the_stream_did():
    """After a driver pause the refusal names the pause, the rule, and what the next sample did instead."""
    from wc_vibration.core.timeline import refusal

    gate = StampGate(MAX_GAP, 10, 250_000_000)
    last, held = 100 * DT, 100 * DT + 14_500_000_000  # 14.5 s of pause
    glitch = refusal(gate, held, last, last + DT)
    assert "14.500 s after the stream's last" in glitch and "went on from the stream's old timeline" in glitch
    apart = refusal(gate, held, last, held + 300_000_000)
    assert "is +0.300 s from it, so the stream did not go on from it" in apart and "10 samples in a row" in apart
    quiet = refusal(gate, held, last, None)
    assert "the input went quiet before that" in quiet
    assert "is not after the last one" in refusal(gate, last - DT, last, last + DT)


def test_a_run_after_a_silence_that_falls_silent_again_is_a_gap_not_a_glitch():
    """A receipt-stamping callback that stalls twice within the confirmation time: the run after the first
    silence (20 samples, in line with each other) is handed over as a gap when the second silence comes, and
    nothing is refused; the run after the second silence is a gap in its turn."""
    gate = StampGate(MAX_GAP, 10, 250_000_000)
    first = [10_000_000_000 + k * DT for k in range(20)]
    run1 = [first[-1] + 150_000_000 + k * 3_000 for k in range(20)]  # arrive at once after the first stall
    run2 = [run1[-1] + 120_000_000 + k * DT for k in range(30)]
    taken, refused, actions = [], [], []
    for t in first + run1 + run2:
        if gate.take_in_line(t):
            taken.append(t)
            continue
        v = gate.offer(t, t, t)  # arrival times: the stamps themselves (receipt)
        taken += [s for s, _ in v.samples]
        refused += [s for s, _ in v.refused]
        actions.append(v.action)
    taken += [s for s, _ in gate.settle().samples]
    assert refused == [] and taken == first + run1 + run2 and actions.count(GAP) >= 1


@pytest.mark.parametrize("monotonic", [False, True])
def test_two_stalls_around_one_sample(monotonic):
    """Samples every 5 ms to 0.995 s, then one at 1.150 s, then the stream from 1.270 s on: the run that case
    left in a fresh clone's receipt-stamped node (1199 of 1200 samples). Header stamps cannot tell that lone
    sample from a glitch ahead and refuse it; the node's own clock only goes forward, so a monotonic gate keeps it
    and hands the whole run over as one gap."""
    before = [k * DT for k in range(200)]
    lone = 1_150_000_000
    after = [1_270_000_000 + k * DT for k in range(20)]
    gate = StampGate(MAX_GAP, 10, monotonic=monotonic)
    taken, refused, actions = run(gate, before + [lone] + after)
    if monotonic:
        assert taken == before + [lone] + after and refused == []
        assert actions.count(GAP) == 1 and actions.index(GAP) == len(before) + 9  # lone + 9: confirm samples
    else:
        assert taken == before + after and refused == [lone]
        assert actions.count(GAP) == 1 and actions.index(GAP) == len(before) + 10
    assert JUMP not in actions
