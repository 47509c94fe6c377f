"""ISO 2631-1 exposure figures against closed forms, the standard's bands and zones, and the streaming path."""

from __future__ import annotations

import numpy as np
import pytest

from wc_vibration.core import exposure as ex
from wc_vibration.core import exposure_live as live
from wc_vibration.core import weighting as wt
from wc_vibration.core.errors import InputError

FS = 1000.0


def sine(rms: float, f: float, seconds: float, fs: float = FS) -> np.ndarray:
    t = np.arange(int(seconds * fs)) / fs
    return np.sqrt(2) * rms * np.sin(2 * np.pi * f * t)


@pytest.mark.parametrize("weighting", ["wk", "wd", "wb"])
@pytest.mark.parametrize("f", [1.0, 4.0, 8.0, 16.0])
def test_weighted_rms_of_a_sine_is_rms_times_the_factor(weighting, f):
    x = sine(0.5, f, 120.0)
    expected = 0.5 * float(wt.factor(weighting, f))
    # the record starts abruptly: the 0.4 Hz band limit's transient costs up to ~0.15 % over 120 s (1 Hz)
    assert ex.exposure(x, FS, weighting).a_w == pytest.approx(expected, rel=2e-3)
    assert ex.exposure(x, FS, weighting, method="digital").a_w == pytest.approx(expected, rel=5e-3)


def test_metrics_of_a_weighted_sine_follow_the_closed_forms():
    a, seconds = 0.8, 100.0
    e = ex.metrics(sine(a, 5.0, seconds), FS)
    assert e.a_w == pytest.approx(a, rel=1e-9)
    assert e.crest_factor == pytest.approx(np.sqrt(2), rel=1e-4)
    assert e.vdv == pytest.approx((1.5 * seconds) ** 0.25 * a, rel=1e-6)
    assert e.mtvv == pytest.approx(a, rel=1e-3)  # every full 1 s window holds 5 periods
    assert e.evdv == pytest.approx(1.4 * a * seconds ** 0.25)
    assert e.vdv_ratio == pytest.approx(1.5 ** 0.25, rel=1e-6) and e.rms_sufficient


def test_shocks_trip_the_ratio_rules():
    x = sine(0.3, 5.0, 60.0)
    x[30_000:30_050] += 25.0  # one 50 ms shock
    e = ex.metrics(x, FS)
    assert e.crest_factor > ex.CREST_FACTOR_LIMIT and e.mtvv_ratio > ex.MTVV_RATIO_LIMIT
    assert not e.rms_sufficient
    # running r.m.s. closed form: 50 samples of ~25 in a 1000-sample window
    assert e.mtvv == pytest.approx(np.sqrt((50 * 25.0 ** 2 + 950 * 0.3 ** 2) / 1000), rel=0.05)


@pytest.mark.parametrize("a_w, band", [
    (0.2, "not uncomfortable"), (0.4, "a little uncomfortable"),
    (0.55, "a little uncomfortable to fairly uncomfortable"), (0.7, "fairly uncomfortable"),
    (0.9, "fairly uncomfortable to uncomfortable"), (1.3, "uncomfortable to very uncomfortable"),
    (2.2, "very uncomfortable to extremely uncomfortable"), (3.0, "extremely uncomfortable")])
def test_comfort_bands_of_annex_c(a_w, band):
    assert ex.comfort_band(a_w) == band


def test_health_guidance_zone_of_annex_b():
    seconds = 8 * 3600.0
    # 8 h: r.m.s. rule 0.45-0.9; a sine's daily VDV is (1.5 T)^1/4 a_w
    zone = ex.health_zone(0.6, (1.5 * seconds) ** 0.25 * 0.6, seconds, 8.0)
    assert zone["rms_limits"] == pytest.approx([0.45, 0.9])
    assert zone["rms_rule"] == "caution zone" and zone["vdv_rule"] == "caution zone"
    assert zone["daily_vdv"] == pytest.approx((1.5 * seconds) ** 0.25 * 0.6)
    # 2 h: the r.m.s. zone doubles (a_w T^1/2 constant): 0.6 is below it
    short = ex.health_zone(0.6, 1.0, 60.0, 2.0)
    assert short["rms_limits"] == pytest.approx([0.9, 1.8]) and short["rms_rule"] == "below caution zone"
    # VDV extrapolated from 60 s to 2 h: 1.0 * 120^1/4 = 3.3 < 8.5
    assert short["daily_vdv"] == pytest.approx(120 ** 0.25) and short["zone"] == "below caution zone"
    assert ex.health_zone(1.2, 30.0, 3600.0, 8.0)["zone"] == "above caution zone"
    with pytest.raises(InputError, match="daily exposure"):
        ex.health_zone(1.0, 1.0, 1.0, 0.0)


def test_streaming_accumulator_equals_the_whole_record():
    rng = np.random.default_rng(3)
    x = rng.standard_normal(25_000) * 0.5 + sine(0.4, 6.0, 25.0)
    whole = ex.metrics(wt.apply("wk", x, FS), FS)
    running = live.RunningExposure(FS, "wk")
    for lo in range(0, x.size, 333):
        running.add(x[lo:lo + 333])
    got = running.figures(daily_hours=8.0)
    assert got["a_w"] == pytest.approx(whole.a_w, rel=1e-12)
    assert got["vdv"] == pytest.approx(whole.vdv, rel=1e-12)
    assert got["mtvv"] == pytest.approx(whole.mtvv, rel=1e-12)
    assert got["crest_factor"] == pytest.approx(whole.crest_factor, rel=1e-12)
    weighted = wt.apply("wk", x, FS)
    assert got["running_a_w"] == pytest.approx(np.sqrt(np.mean(weighted[-1000:] ** 2)), rel=1e-9)
    assert "health_zone" not in got and got["comfort"] is None  # 25 s: no assessment under the 60 s rule
    assert "a record of 25.0 s is shorter than the 60 s" in got["note"]
    running.reset()
    assert running.figures() == {"samples": 0}


def test_seat_percent_and_bad_records():
    assert ex.seat_percent(0.6, 0.8) == pytest.approx(75.0)
    with pytest.raises(InputError, match="seat-base a_w"):
        ex.seat_percent(0.6, 0.0)
    with pytest.raises(InputError, match="non-finite"):
        ex.exposure(np.array([0.0, np.nan, 1.0]), FS)
    with pytest.raises(InputError, match="at least 2 samples"):
        ex.exposure(np.array([1.0]), FS)
    with pytest.raises(InputError, match="unknown weighting 'wz'"):
        ex.exposure(np.zeros(10), FS, "wz")


def test_tracker_splits_by_cushion_and_restarts_on_a_rate_change():
    tracker = live.ExposureTracker(("seat", "head_neck"))
    tracker.set_cushion("a")
    x = sine(0.5, 4.0, 4.0)
    stamps = 1_000_000_000 + np.arange(x.size) * 1_000_000
    for k in range(x.size):
        tracker.push(int(stamps[k]), (x[k], 2 * x[k]))
        if k == 1999:
            tracker.set_cushion("b")
        elif k % 500 == 499:
            tracker.flush()
    tracker.flush()
    weighted = wt.apply("wk", x, FS)
    seat = tracker.figures("seat", 8.0)
    assert seat["a_w"] == pytest.approx(np.sqrt(np.mean(weighted ** 2)), rel=1e-12)
    assert tracker.figures("head_neck")["a_w"] == pytest.approx(2 * seat["a_w"], rel=1e-12)
    parts = seat["per_cushion"]
    assert parts["a"]["a_w"] == pytest.approx(np.sqrt(np.mean(weighted[:2000] ** 2)), rel=1e-12)
    assert parts["b"]["duration_s"] == pytest.approx(2.0)
    assert tracker.method == "sections"
    # the same stream at 2 kHz: two flushes in a row at the new rate are a change, the figures restart
    fast = stamps[-1] + np.arange(1, 1001) * 500_000
    tracker.push_block(fast[:500], np.column_stack([x[:500], x[:500]]))
    tracker.flush()
    assert tracker.rate_changes == 0 and tracker.fs_hz == pytest.approx(1000.0)  # one flush out of line: not yet
    tracker.push_block(fast[500:], np.column_stack([x[500:1000], x[500:1000]]))
    tracker.flush()
    assert tracker.rate_changes == 1 and tracker.fs_hz == pytest.approx(2000.0)
    assert tracker.rate_change == "1000.0 Hz -> 2000.0 Hz"
    assert tracker.figures("seat")["samples"] == 500


def test_tracker_keeps_its_rate_through_jittered_stamps():
    """A 200 Hz sensor stamped on receipt (each stamp off by up to +-0.5 ms, a tenth of its interval), flushed
    about once a second as the node does, the first flush catching 20 samples only (the node's timer fires
    whenever it fires): one record of 30 s, no rate change, the rate within 0.05 %, and the figures those of
    the same samples evenly stamped."""
    fs = 200.0
    rng = np.random.default_rng(7)
    x = sine(1.0, 4.0, 30.0, fs)
    even = np.arange(x.size) * 5_000_000
    jittered = even + rng.integers(-500_000, 500_001, x.size)
    figures = []
    for stamps in (jittered, even):
        tracker = live.ExposureTracker(("seat",))
        for lo, hi in zip([0, *range(20, x.size, 200)], [*range(20, x.size, 200), x.size]):
            tracker.push_block(stamps[lo:hi], x[lo:hi, None])
            tracker.flush()
        tracker.flush(end=True)
        assert tracker.rate_changes == 0 and tracker.fs_hz == pytest.approx(fs, rel=5e-4)
        figures.append(tracker.figures("seat"))
    assert figures[0]["duration_s"] == pytest.approx(30.0, rel=5e-4)
    assert figures[0]["a_w"] == pytest.approx(figures[1]["a_w"], rel=5e-3)


def test_tracker_weights_low_rates_exactly():
    """At 100 Hz (a typical seat IMU) the live figures equal the offline exact ones, 2 s late."""
    fs = 100.0
    x = sine(0.5, 18.0, 60.0, fs) + np.random.default_rng(1).standard_normal(6000) * 0.3
    tracker = live.ExposureTracker(("seat",))
    stamps = np.arange(x.size) * 10_000_000
    tracker.set_cushion("a")
    for lo in range(0, x.size, 100):
        tracker.push_block(stamps[lo:lo + 100], x[lo:lo + 100, None])
        tracker.flush()
        if lo == 2900:
            tracker.set_cushion("b")  # from sample 3000 on, although the weighting is 2 s behind
    assert tracker.method == "exact" and tracker.weighting_error == 0.0
    got = tracker.figures("seat")
    assert got["samples"] == x.size - 200
    assert got["per_cushion"]["a"]["duration_s"] == pytest.approx(30.0)
    assert got["per_cushion"]["b"]["duration_s"] == pytest.approx(28.0)
    offline = wt.apply_exact("wk", x, fs)[: x.size - 200]
    assert got["a_w"] == pytest.approx(np.sqrt(np.mean(offline ** 2)), rel=1e-3)
    assert got["vdv"] == pytest.approx((np.sum(offline ** 4) / fs) ** 0.25, rel=1e-3)
    # the sections would have been about 7 % low at 18 Hz
    assert abs(wt.digital_response("wk", fs, np.array([18.0]))[0]) < 0.95 * wt.factor("wk", 18.0)


def test_tracker_counts_every_sample_when_the_record_ends_or_has_a_gap():
    """The exact weighting holds the last 2 s back; an ended record (end=True) and a gap weigh them too,
    as apply_exact does offline with a record that ends there (zeros after it)."""
    fs = 100.0
    x = sine(0.4, 5.0, 30.0, fs) + np.random.default_rng(2).standard_normal(3000) * 0.2
    y = sine(0.7, 9.0, 30.0, fs)
    stamps = np.arange(x.size, dtype=np.int64) * 10_000_000
    tracker = live.ExposureTracker(("seat",))
    for lo in range(0, x.size, 250):
        tracker.push_block(stamps[lo:lo + 250], x[lo:lo + 250, None])
        tracker.flush()
    assert tracker.figures("seat")["samples"] == x.size - 200 and tracker.held == 200
    tracker.flush(end=True)
    assert tracker.figures("seat")["samples"] == x.size and tracker.held == 0
    offline = wt.apply_exact("wk", x, fs)
    # within the FIR's truncation (< 1e-4 of the response's energy); leaving the 2 s out would be ~3 % off
    assert tracker.figures("seat")["a_w"] == pytest.approx(np.sqrt(np.mean(offline ** 2)), rel=1e-3)
    # a second record after a 5 s gap: the first is ended at the gap, the second by end=True
    later = stamps[-1] + 5_000_000_000 + np.arange(y.size, dtype=np.int64) * 10_000_000
    tracker.push_block(later, y[:, None])
    tracker.flush(end=True)
    both = np.concatenate([offline, wt.apply_exact("wk", y, fs)])
    got = tracker.figures("seat")
    assert got["samples"] == x.size + y.size
    assert got["a_w"] == pytest.approx(np.sqrt(np.mean(both ** 2)), rel=1e-3)
    assert got["vdv"] == pytest.approx((np.sum(both ** 4) / fs) ** 0.25, rel=1e-3)


def test_samples_lost_on_the_way_are_no_change_of_rate():
    """A 1 kHz best-effort stream that loses a fifth of its samples at random, flushed once a second: the rate stays
    1 kHz (within 0.1 %) and never changes; the figures are those of the samples that came."""
    rng = np.random.default_rng(3)
    stamps = np.arange(30_000, dtype=np.int64) * 1_000_000
    kept = stamps[rng.random(stamps.size) > 0.2]
    x = np.sin(2 * np.pi * 4.0 * kept * 1e-9)
    tracker = live.ExposureTracker(("seat",))
    for lo in range(0, kept.size, 800):
        tracker.push_block(kept[lo:lo + 800], x[lo:lo + 800, None])
        tracker.flush()
    tracker.flush(end=True)
    assert tracker.rate_changes == 0 and tracker.fs_hz == pytest.approx(1000.0, rel=1e-3)
    assert tracker.figures("seat")["samples"] == kept.size


def test_times_to_the_directives_values_at_a_records_level():
    """A(8) = k a_w (T / 8 h)^1/2 and VDV (T / T_record)^1/4 (Directive 2002/44/EC, config/iso2631.yaml): at
    k a_w 0.25 m/s^2 the A(8) action value 0.5 is reached after 32 h, the limit 1.15 after 169.28 h; a record of
    1 h at the VDV action value 9.1 reaches it after 1 h and the limit 21 after (21 / 9.1)^4 h; a level of 0
    never."""
    from wc_vibration.core.daily import times_to_values

    t = times_to_values(0.25, 9.1, 3600.0)
    assert t["time_to_eav_h"] == pytest.approx(32.0) and t["time_to_elv_h"] == pytest.approx(169.28)
    assert t["time_to_vdv_eav_h"] == pytest.approx(1.0) and t["time_to_vdv_elv_h"] == pytest.approx((21 / 9.1) ** 4)
    assert set(times_to_values(0.0, 0.0, 60.0).values()) == {float("inf")}
