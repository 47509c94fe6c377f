"""The node's ~/exposure status without a daily time (rclpy-free: the message built from a tracker): no verdict,
the times at the level so far to the Directive's values, as numbers and said."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from wc_vibration.core import exposure_live as live
from wc_vibration.core.daily import times_to_values
from wc_vibration.nodes.vibration.statuses import exposure_status, figure_numbers


def _tracker(seconds: float = 70.0, fs: float = 100.0) -> live.ExposureTracker:
    t = np.arange(int(seconds * fs)) / fs
    x = 1.2 * np.sin(2 * np.pi * 4.0 * t)
    tracker = live.ExposureTracker(("seat",))
    tracker.set_cushion("roho_high_profile")
    tracker.push_block((t * 1e9).astype(np.int64), x[:, None])
    tracker.flush(end=True)
    return tracker


def test_without_a_daily_time_the_status_gives_the_times_to_the_values():
    tracker = _tracker()
    figures = tracker.figures("seat", None, at_support=True)
    numbers = figure_numbers(figures, tracker.fs_hz, True)
    status = exposure_status("wc_vibration", "seat", figures, tracker, "roho_high_profile", "/wc_vibration", numbers)
    values = {kv.key: kv.value for kv in status.values}
    want = times_to_values(figures["a_w"], figures["vdv"], figures["duration_s"])
    assert numbers["time_to_vdv_eav_h"] == pytest.approx(want["time_to_vdv_eav_h"], rel=1e-12)
    assert values["health_zone"] == "none" and values["a8 [m*s^-2]"] == "nan"
    hours = want["time_to_vdv_eav_h"]
    said = f"{60 * hours:.0f} min" if hours < 1 else f"{hours:.1f} h"
    assert f"the VDV action value is reached in {said}" in status.message
    assert "no daily time given (exposure.daily_hours)" in status.message and "None" not in status.message
    assert status.level == DiagnosticStatus.OK


def test_with_a_daily_time_the_status_gives_the_zone_and_the_day():
    tracker = _tracker()
    figures = tracker.figures("seat", 1.0, at_support=True)
    numbers = figure_numbers(figures, tracker.fs_hz, True)
    status = exposure_status("wc_vibration", "seat", figures, tracker, "roho_high_profile", "/wc_vibration", numbers)
    assert "health guidance:" in status.message
    assert numbers["a8"] == pytest.approx(figures["a_w"] * np.sqrt(1.0 / 8), rel=1e-9)
