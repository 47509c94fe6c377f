"""WRC-like course profiles: consistency, ISO 8608 level, obstacles, determinism, calibration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wc_vibration.core import cushions, profiles, weighting
from wc_vibration.core.errors import ConfigError
from wc_vibration.core.statespace import model_statespace
from wc_vibration.core.stepper import StreamingIntegrator


def _course(segments, **head):
    return profiles.parse_course({"course": {"seed": 7, **head}, "segments": segments}, "test")


def test_displacement_velocity_acceleration_are_consistent():
    """Differentiate z and v numerically (a five-point stencil, O(h^4) where smooth) and integrate a and v
    back (trapezoid): both agree with the analytic series."""
    from scipy.integrate import cumulative_trapezoid

    p = profiles.generate(profiles.load_course())
    h = 1 / p.course.rate_hz
    stencil = (p.z[:-4] - 8 * p.z[1:-3] + 8 * p.z[3:-1] - p.z[4:]) / (12 * h)
    assert np.max(np.abs(stencil - p.v[2:-2])) < 5e-3 * np.max(np.abs(p.v))
    assert np.sqrt(np.mean((stencil - p.v[2:-2]) ** 2)) < 2e-3 * np.sqrt(np.mean(p.v ** 2))
    # Obstacle edges are only C2 (the jerk jumps), where differentiating a twice is inexact; integrating is not.
    # A drop's free fall starts and ends with a jump of a by g; the trapezoid rule errs by up to h*g/2 at each.
    jumps = int(np.count_nonzero(np.abs(np.diff(p.a)) > 0.5 * 9.80665))
    for f, df, allowance in ((p.z, p.v, 0.0), (p.v, p.a, jumps * h * 9.80665 / 2)):
        integrated = f[0] + cumulative_trapezoid(df, dx=h, initial=0.0)
        assert np.max(np.abs(integrated - f)) < 5e-3 * np.max(np.abs(f - f[0])) + allowance  # drift over 60 s


def test_roughness_variance_matches_the_iso8608_class():
    lo, hi = 0.05, 60.0
    for cls in "ABC":
        # 2^19 samples: the record is one whole period of the synthesis, so its variance is the PSD's integral
        c = _course([{"surface": cls, "length_m": (2 ** 19 - 1) / 1000}], contact_length_m=0.0,
                    band_cycles_per_m=[lo, hi])
        z = profiles.generate(c).z
        assert z.size == 2 ** 19
        expected = profiles.ISO8608_GD_N0[cls] * profiles.N0 ** 2 * (1 / lo - 1 / hi)  # integral of Gd(n)
        assert np.var(z) == pytest.approx(expected, rel=0.02)


def test_enveloping_removes_short_wavelengths():
    segs = [{"surface": "A", "length_m": 100}]
    rigid = profiles.generate(_course(segs, contact_length_m=0.0)).a
    enveloped = profiles.generate(_course(segs, contact_length_m=0.05)).a
    assert np.std(enveloped) < 0.5 * np.std(rigid)


def test_obstacles_have_their_heights_and_wheel_rounded_spans():
    c = _course([{"name": "flat", "gd_n0": 1e-15, "length_m": 2},
                 {"name": "curb", "gd_n0": 1e-15, "obstacle": "curb_drop", "height_m": 0.05, "offset_m": 1.0,
                  "length_m": 3},
                 {"name": "sill", "gd_n0": 1e-15, "obstacle": "threshold", "height_m": 0.02, "top_m": 0.05,
                  "offset_m": 1.0, "length_m": 2}],
                wheel_radius_m=0.0635)
    p = profiles.generate(c)
    x = p.t * c.speed_m_s
    assert p.z[x < 2.9] == pytest.approx(0.0, abs=1e-6)
    assert p.z[(x > 3.2) & (x < 5.9)] == pytest.approx(-0.05, abs=1e-6)
    assert p.z[x > 5].max() == pytest.approx(-0.05 + 0.02, abs=1e-6)  # the sill on the lower level
    # a step up is rounded over the wheel's contact span with the edge, sqrt(h (2R - h)): the sill's 20 mm, ~46 mm
    moving = np.flatnonzero(np.abs(p.v[(x > 5.9) & (x < 6.07)]) > 1e-4)
    span = (moving[-1] - moving[0] + 1) / c.rate_hz * c.speed_m_s
    assert span == pytest.approx(np.sqrt(0.02 * (2 * 0.0635 - 0.02)), abs=2e-3)
    # a drop is ridden: free fall at exactly -g from the edge, never faster, then the landing
    g = 9.80665
    assert p.a[(x > 2.5) & (x < 4.0)].min() >= -g - 1e-4  # (the 1e-15 roughness adds ~1e-5)
    falling = (x > 3.0 + 1e-3) & (x < 3.0 + 0.05)
    assert p.a[falling] == pytest.approx(-g, abs=1e-4)
    assert p.a[(x > 3.0) & (x < 3.3)].max() > 2 * g  # the landing impact
    assert [name for name, _ in p.segment_starts] == ["flat", "curb", "sill"]
    assert [t for _, t in p.segment_starts] == pytest.approx([0.0, 2.0, 5.0])


def test_seed_is_deterministic_and_matters():
    c = profiles.load_course()
    a, b = profiles.generate(c), profiles.generate(c)
    assert np.array_equal(a.a, b.a)
    assert not np.array_equal(a.a, profiles.generate(c.with_options(seed=c.seed + 1)).a)


def test_default_course_seat_vibration_is_in_the_measured_range():
    """Seat Wk-weighted r.m.s. on real manual wheelchairs is roughly 0.5-1.6 m/s^2 (field notes)."""
    p = profiles.generate(profiles.load_course())
    ss = model_statespace(cushions.get(cushions.default_preset()).parameters(), "ground", "acceleration")
    y = StreamingIntegrator(ss).step_block(0, int(1e9 / p.course.rate_hz), p.a)
    seat = y[:, ss.output_index("acceleration", "seat")]
    a_w = np.sqrt(np.mean(weighting.apply_exact("wk", seat, p.course.rate_hz) ** 2))
    assert 0.5 <= a_w <= 1.6


@pytest.mark.parametrize("segment, message", [
    ({"length_m": 5, "obstacle": "pothole"}, "obstacle 'pothole' unknown; valid: threshold"),
    ({"length_m": 5, "surface": "Z"}, "surface 'Z' is not an ISO 8608 class"),
    ({"length_m": -1}, "'length_m': -1 must be a finite number in (0, 100000]"),
    ({"surface": "A"}, "'length_m' is required"),
    ({"length_m": 1.5, "obstacle": "slats", "count": 6}, "beyond the segment's length_m 1.5"),
])
def test_bad_course_entries_are_named(segment, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        profiles.generate(_course([{"name": "bad", **segment}]))


def test_options_are_validated():
    with pytest.raises(ConfigError, match="speed_m_s"):
        profiles.load_course().with_options(speed_m_s=-1.0)
    assert dataclasses.replace(profiles.load_course(), seed=3).seed == 3
