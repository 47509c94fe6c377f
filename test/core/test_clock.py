"""core/clock.py: the sensor's sample clock recovered from the stamps a stream arrives with.

Every stream is made from a known sampling grid (a sensor's steady clock) and stamped the way a driver would
stamp it (test/harness/instruments.py); the recovered places are compared with that grid.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from harness.instruments import late_spell, receipt_jitter, receipt_stalls, usb_bursts
from wc_vibration.core.clock import SampleClock, lower_support_line

T = 5_000_000  # 200 Hz
T0 = 1_766_000_000_000_000_000  # ns since the epoch, as ROS time stamps are (float64 would resolve 256 ns)


def grid(n: int, period: float = T, t0: int = T0) -> np.ndarray:
    return t0 + np.round(np.arange(n) * period).astype(np.int64)


def recover(stamps: np.ndarray, clock: SampleClock | None = None) -> tuple[SampleClock, np.ndarray, np.ndarray]:
    """Push every stamp (payload: its index); the recovered stamps and the indices, in release order."""
    clock = clock or SampleClock()
    out = []
    for i, r in enumerate(stamps):
        out += clock.push(int(r), i)
    out += clock.flush()
    t = np.array([o[0] for o in out], dtype=np.int64)
    index = np.array([o[1] for o in out])
    assert index.tolist() == list(range(stamps.size)), "every sample released once, in order"
    assert np.all(np.diff(t) > 0)
    return clock, t, index


def offset_spread(recovered: np.ndarray, true: np.ndarray) -> float:
    """How far [ns] the recovered places stray from the true grid beyond one constant offset (the latency)."""
    e = (recovered - true).astype(float)
    return float(np.max(np.abs(e - np.median(e))))


def test_the_lower_support_line_is_the_linear_programs_optimum():
    """The line under every point with the least summed distance to them, against scipy's LP solver."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        n = int(rng.integers(5, 300))
        k = np.sort(rng.choice(10 * n, n, replace=False)).astype(float)
        r = 5e6 * k + rng.exponential(2e6, n)
        a, slope = lower_support_line(k, r)
        # maximise sum(a + T k) subject to a + T k_i <= r_i
        lp = scipy.optimize.linprog(c=[-n, -k.sum()], A_ub=np.column_stack([np.ones(n), k]), b_ub=r,
                                    bounds=[(None, None), (None, None)], method="highs")
        assert lp.status == 0
        assert np.sum(r - a - slope * k) == pytest.approx(np.sum(r - lp.x[0] - lp.x[1] * k), rel=1e-9)
        assert np.all(r - a - slope * k >= -1e-6 * np.abs(r))


def test_stamps_of_a_sensor_clock_come_out_unchanged():
    """Stamps already on one period (a sensor's own clock, a bag), 200 Hz and 300 Hz (ns rounded): the
    recovered places are the stamps, so a replay integrates exactly as offline."""
    for period in (T, 1e9 / 300):
        stamps = grid(4000, period)
        clock, t, _ = recover(stamps)
        assert np.array_equal(t, stamps)
        assert clock.lost == clock.phase_steps == clock.rate_changes == 0 and clock.timely
        assert clock.period_ns == pytest.approx(period, abs=0.01)


@pytest.mark.parametrize("stamping, spread_us", [(usb_bursts, 40), (receipt_jitter, 120), (receipt_stalls, 30)])
def test_receipt_stamps_bursts_jitter_and_stalls_are_put_back_on_the_sensors_clock(stamping, spread_us):
    """20 s at 200 Hz stamped on receipt: in bursts of 3 every 15 ms (a USB serial adapter), with +-0.5 ms of
    jitter, and with callbacks delayed by up to 80 ms twice a second (a loaded machine). The recovered places
    follow the sensor's grid to within tens of microseconds (one constant latency apart), at its period, with
    nothing counted lost and at most a few distinct intervals for the model."""
    true = grid(4000)
    stamps = stamping(true)
    assert np.ptp(np.diff(stamps)) > 0.3 * T  # the stamps themselves are far off the grid
    clock, t, _ = recover(stamps)
    assert offset_spread(t, true) < spread_us * 1000
    assert clock.period_ns == pytest.approx(T, rel=2e-5)
    assert clock.lost == 0 and clock.rate_changes == 0
    assert len(set(np.diff(t).tolist())) <= 40  # a few per refit, not one per sample
    assert len(set(np.diff(stamps).tolist())) > 1000


def test_a_sensor_clock_that_drifts_against_ros_time_is_followed():
    """A sensor 100 ppm slow against the host: the recovered period is the sensor's in host time."""
    true = grid(4000, T * (1 + 1e-4))
    clock, t, _ = recover(usb_bursts(true))
    assert clock.period_ns == pytest.approx(T * (1 + 1e-4), rel=5e-6)
    assert offset_spread(t, true) < 40_000


def test_lost_samples_on_a_sensor_clock_are_counted_and_leave_the_places_exact():
    """Four samples lost (one, two in a row, one): counted as they come, the others at their exact stamps."""
    keep = np.ones(4000, bool)
    keep[[500, 1500, 1501, 3000]] = False
    stamps = grid(4000)[keep]
    clock, t, _ = recover(stamps)
    assert np.array_equal(t, stamps)
    assert clock.lost == 4 and clock.losses == 3


def test_lost_samples_in_bursts_are_found_from_the_envelope_within_a_second_and_a_half():
    """Bursty stamps cannot show a loss sample by sample: the envelope does, within ENVELOPE_S plus a block;
    before that the samples after a loss sit a period early, after it at their places again."""
    true = grid(4000)
    keep = np.ones(4000, bool)
    keep[[500, 1500, 1501, 3000]] = False
    clock, t, _ = recover(usb_bursts(true)[keep])
    assert clock.lost == 4
    settled = np.ones(keep.sum(), bool)
    for lost in (500, 1500, 3000):
        settled[(np.flatnonzero(keep) >= lost) & (np.flatnonzero(keep) < lost + 300)] = False  # 1.5 s after
    assert offset_spread(t[settled], true[keep][settled]) < 50_000  # the refit starts over after each


@pytest.mark.parametrize("extra_ms", [1.5, 2.5, 3.0, 3.5])
def test_a_host_late_for_a_while_is_no_loss(extra_ms):
    """USB bursts whose host gets 0.3-0.7 periods later on every read for 1.5 s (longer than the envelope), then
    on time again: nothing counted lost, no output interval that the exposure would count as a sample missed
    (1.5 periods or more), and the places back on the sensor's grid once the host is."""
    true = grid(2400)
    stamps = late_spell(usb_bursts(true), 3.0, 1.5, int(extra_ms * 1e6))
    clock, t, _ = recover(stamps)
    assert clock.lost == 0 and clock.rate_changes == 0
    assert np.diff(t).max() < 1.5 * T
    assert clock.period_ns == pytest.approx(T, rel=1e-4)
    after = slice(7 * 200, None)  # 2.5 s after the spell
    assert offset_spread(t[after], true[after]) < 50_000


@pytest.mark.parametrize("stamping", [lambda t: t, usb_bursts])
@pytest.mark.parametrize("factor", [2.0, 0.5])
def test_a_change_of_rate_restarts_the_clock_at_the_new_period(stamping, factor):
    """200 Hz, then 100 Hz or 400 Hz: one change of rate, and the clock ends at the new period."""
    first = grid(2000)
    second = first[-1] + np.round(np.arange(1, 2001) * T * factor).astype(np.int64)
    clock, t, _ = recover(stamping(np.concatenate([first, second])))
    assert clock.rate_changes == 1
    assert clock.period_ns == pytest.approx(T * factor, rel=1e-4)
    assert np.diff(t[-500:]).mean() == pytest.approx(T * factor, rel=1e-4)


def test_settling_holds_bursty_stamps_for_settle_s_and_a_sensor_clock_for_ten_samples_over_50_ms():
    clock = SampleClock(settle_s=1.0)
    released = [len(clock.push(int(r))) for r in grid(20)]
    assert released.index(11) == 10 and clock.settled  # 10 samples span 45 ms at 200 Hz: the eleventh settles
    bursty = usb_bursts(grid(400))
    clock = SampleClock(settle_s=1.0)
    counts = np.array([len(clock.push(int(r))) for r in bursty])
    first = int(np.flatnonzero(counts)[0])
    assert (bursty[first] - bursty[0]) >= 1e9 and counts[first] == first + 1


def test_a_gap_keeps_the_period_and_a_restart_forgets_it():
    clock, _, _ = recover(usb_bursts(grid(1000)))
    clock.resume()
    assert clock.settled and clock.period_ns == pytest.approx(T, rel=1e-5)
    after = grid(10, t0=T0 + 10_000_000_000)
    out = [clock.push(int(r)) for r in after]
    assert out[0] == [(after[0], None)]  # the first sample after a gap sets the phase
    clock.restart()
    assert not clock.settled and clock.period_ns is None
    earlier = grid(12)  # a new timeline may go back in time: all at their stamps
    released = sum((clock.push(int(r)) for r in earlier), [])
    assert [t for t, _ in released] == earlier.tolist()


def test_bad_settings_are_refused_with_the_value():
    with pytest.raises(ValueError, match="settle_s 0"):
        SampleClock(settle_s=0)
    with pytest.raises(ValueError, match="window_s nan"):
        SampleClock(window_s=float("nan"))
    with pytest.raises(ValueError, match="increasing"):
        lower_support_line(np.array([1.0, 1.0]), np.array([0.0, 1.0]))


def test_stamps_that_jitter_out_of_order_are_put_back_at_their_places():
    """1 kHz stamped with 0.5 ms (s.d.) of jitter: one stamp in twelve is earlier than the one before it. Their
    places come out in order on the sensor's grid, none squeezed (no interval under half a period)."""
    rng = np.random.default_rng(8)
    true = grid(8000, 1_000_000)
    stamps = true + np.round(rng.normal(0, 500_000, true.size)).astype(np.int64)
    assert np.mean(np.diff(stamps) <= 0) > 0.05
    clock = SampleClock()
    out = []
    for i, r in enumerate(stamps):
        out += clock.push(int(r), i)
    out += clock.flush()
    t = np.array([o[0] for o in out])
    assert [o[1] for o in out] == list(range(true.size)) and np.diff(t).min() > 500_000
    assert clock.period_ns == pytest.approx(1_000_000, rel=1e-4) and clock.lost == 0
    # Normal jitter reaches ever earlier: each new earliest stamp moves the line down a little (0.29 ms over 6 s
    # here, a 50 ppm time scale); receipt stamps, never earlier than the sample, do not do that.
    assert offset_spread(t[2000:], true[2000:]) < 400_000


def test_a_steady_share_of_lost_samples_is_counted_not_taken_for_a_slower_rate():
    """Every 20th sample of a sensor clock lost (5 %, best effort under load): 50 of 1,000 counted, each at once,
    the others at their stamps, no change of rate (a sample held for its lateness is noted once decided)."""
    keep = np.arange(1000) % 20 != 10
    stamps = grid(1000)[keep]
    clock, t, _ = recover(stamps)
    assert clock.lost == clock.losses == 50 and clock.rate_changes == 0 and clock.timely
    assert np.array_equal(t, stamps)


def test_a_drivers_first_samples_published_at_once_are_no_fast_clock():
    """A driver whose first dozen samples go out 50 us apart (its middleware warming up), then every 5 ms: seen
    by hand with `ros2 launch` and a Python driver, where the exposure first read 264.9 Hz. The clock settles at
    200 Hz, the first samples at their places a period apart, and no change of rate is counted."""
    stamps = grid(1000)
    stamps[:12] = stamps[11] - (11 - np.arange(12)) * 50_000
    clock, t, _ = recover(stamps)
    assert clock.period_ns == pytest.approx(T, rel=1e-6) and clock.rate_changes == 0
    assert np.all(np.diff(t) == T)


def test_a_silence_made_up_by_a_catch_up_is_a_stall_and_one_that_is_not_a_pause():
    """Receipt stamps silent for 150 ms: when the 30 samples of the silence then arrive at once before the stream
    goes on, the host stalled; when the stream just goes on, the sensor paused (a sensor clock's gap looks so)."""
    clock, _, _ = recover(usb_bursts(grid(400)))
    last = int(T0 + 400 * T)
    on = [last + 150_000_000 + k * T for k in range(50)]  # 0.25 s of the stream after the silence
    caught_up = [last + 150_000_000 + k * 3_000 for k in range(30)] + [last + 150_000_000 + (k + 1) * T
                                                                         for k in range(50)]
    assert clock.is_stall(last, caught_up) and not clock.is_stall(last, on)
    sensor, _, _ = recover(grid(400))
    assert sensor.is_stall(last, caught_up) and not sensor.is_stall(last, on)
