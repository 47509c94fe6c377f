"""recordings/: text tables as instruments write them, clocks, resampling, gravity and tilt, checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wc_vibration import recordings
from wc_vibration.core import exposure as ex
from wc_vibration.core import weighting as wt
from wc_vibration.recordings import RecordError, Spec, checks, clocks, text
from harness.instruments import broadband

G = 9.80665
EPOCH_NS = 1_765_800_000 * 1_000_000_000  # 2025-12-15


def figures(values: np.ndarray, fs: float) -> tuple[float, float]:
    e = ex.exposure(values, fs, "wk")
    return e.a_w, e.vdv


def write(path, header: str, rows: list[str]) -> str:
    path.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return str(path)


# -- text tables -----------------------------------------------------------------------------------------
def test_phyphox_dialects_give_the_same_record(tmp_path):
    """phyphox's three CSV dialects (comma, tab, semicolon with decimal comma) of one recording."""
    t = np.arange(2000) / 500.0
    z = G + broadband(t)
    cells = [(f"{a:.6E}", "1.000000E-02", "-2.000000E-02", f"{b:.6E}") for a, b in zip(t, z)]
    names = ['"Time (s)"', '"Acceleration x (m/s^2)"', '"Acceleration y (m/s^2)"', '"Acceleration z (m/s^2)"']
    comma = write(tmp_path / "comma.csv", ",".join(names), [",".join(c) for c in cells])
    tab = write(tmp_path / "tab.csv", "\t".join(names), ["\t".join(c) for c in cells])
    semi = write(tmp_path / "semi.csv", ";".join(names), [";".join(c).replace(".", ",") for c in cells])
    sep = write(tmp_path / "sep.csv", "sep=;\n" + ";".join(names), [";".join(c).replace(".", ",") for c in cells])
    records = [recordings.read(Spec(p)) for p in (comma, tab, semi, sep)]
    for r in records[1:]:
        assert np.array_equal(r.stamps_ns, records[0].stamps_ns)
        np.testing.assert_allclose(r.axes, records[0].axes, rtol=0, atol=1e-12)
    r = records[0]
    assert r.rate_hz == pytest.approx(500.0)
    assert any("as x, y, z" in n for n in r.notes) and any("from the header" in n for n in r.notes)


def test_fast_and_line_by_line_paths_agree(tmp_path):
    t = np.arange(3000) / 1000.0
    z = G + broadband(t)
    rows = [f"{a:.4f},{b:.9f}" for a, b in zip(t, z)]
    plain = write(tmp_path / "plain.csv", "time_s,az", rows)
    with_comment = write(tmp_path / "comment.csv", "time_s,az", rows[:1500] + ["# a marker the logger wrote"] + rows[1500:])
    lay = text.layout(plain)
    fast = text._read_fast(lay, 0, [1])
    slow = text._read_slow(lay, 0, [1])
    assert fast is not None and np.array_equal(fast[0], slow[0]) and np.array_equal(fast[1], slow[1])
    assert text._read_fast(text.layout(with_comment), 0, [1]) is None  # a comment among the rows: slow path
    a, b = recordings.read(Spec(plain)), recordings.read(Spec(with_comment))
    assert np.array_equal(a.stamps_ns, b.stamps_ns) and np.array_equal(a.values, b.values)


def test_a_time_column_of_whole_numbers_that_later_has_decimals_is_still_read_fast(tmp_path):
    """The layout's whole-number hint (int64 time, no inference) is checked by the parser: a later cell with
    decimals makes it parse again with inference, and both paths still agree."""
    ms = np.arange(3000, dtype=float)
    ms[2500:] += 0.25  # a logger that starts writing fractions of a millisecond
    z = G + broadband(ms / 1000.0)
    path = write(tmp_path / "mixed.csv", "Timestamp (ms),az", [f"{a:g},{b:.9f}" for a, b in zip(ms, z)])
    lay = text.layout(path)
    assert 0 in lay.integer_columns
    fast = text._read_fast(lay, 0, [1])
    slow = text._read_slow(lay, 0, [1])
    assert fast is not None and fast[0].dtype == np.float64
    assert np.array_equal(fast[0], slow[0]) and np.array_equal(fast[1], slow[1])


def test_meter_export_with_preamble_unit_row_and_whitespace(tmp_path):
    t = np.arange(1200) / 400.0
    z = broadband(t)
    path = tmp_path / "meter.txt"
    path.write_text("# HVM export\n# channel 3\n\ntime      az     ax\n  s     m/s^2  m/s^2\n"
                    + "".join(f"{a:8.4f}  {b: .6f}  0.0\n" for a, b in zip(t, z)), encoding="utf-8")
    lay = text.layout(path)
    assert lay.names == ["time", "az", "ax"] and lay.units == ["s", "m/s2", "m/s2"] and lay.first_data_line == 6
    r = recordings.read(Spec(str(path), columns=("az",)))
    np.testing.assert_allclose(r.values, z, atol=1e-6)
    assert r.rate_hz == pytest.approx(400.0)


def test_iso_date_times_and_epoch_clocks(tmp_path):
    t = np.arange(600) / 200.0
    z = broadband(t)
    iso = [f"2026-03-14T10:15:{30 + a:09.6f},{b:.6f}" for a, b in zip(t, z)]
    r = recordings.read(Spec(write(tmp_path / "iso.csv", "datetime,vertical", iso)))
    assert r.rate_hz == pytest.approx(200.0) and any("ISO-8601" in n for n in r.notes)
    ns = [f"{EPOCH_NS + int(round(a * 1e9))},{b:.6f}" for a, b in zip(t, z)]
    r = recordings.read(Spec(write(tmp_path / "ns.csv", "timestamp,vertical", ns)))
    assert r.stamps_ns[0] == EPOCH_NS and any("in ns (since the epoch" in n for n in r.notes)
    ms = [f"{a * 1e3:.3f},{b:.6f}" for a, b in zip(t, z)]  # milliseconds from the start, no unit in the header
    r = recordings.read(Spec(write(tmp_path / "ms.csv", "time,vertical", ms)))
    assert r.rate_hz == pytest.approx(200.0) and any("in ms (by the median interval)" in n for n in r.notes)
    with pytest.raises(RecordError, match=r"in s the median interval 5 is 0.2 Hz.*--time-unit ms gives 200 Hz"):
        recordings.read(Spec(str(tmp_path / "ms.csv"), time_unit="s"))


def test_acceleration_units_from_header_or_gravity(tmp_path):
    t = np.arange(1000) / 500.0
    z = broadband(t)
    in_g = [f"{a:.4f},0.01,0.02,{1 + b / G:.9f}" for a, b in zip(t, z)]
    header = write(tmp_path / "g.csv", "t,ax [g],ay [g],az [g]", in_g)
    guessed = write(tmp_path / "g_nounit.csv", "t,ax,ay,az", in_g)
    a, b = recordings.read(Spec(header)), recordings.read(Spec(guessed))
    np.testing.assert_allclose(a.values, b.values, atol=1e-12)
    assert any("g (from the header)" in n for n in a.notes) and any("gravity reads 1" in n for n in b.notes)


@pytest.mark.parametrize("header, rows, message", [
    ("t,a", ["0,1", "0.01,2,3", "0.02,1", "0.03,1"], "line 3 has 3 fields, the header 2"),
    ("t,a", ["0,1", "0.01,x", "0.02,1", "0.03,1"], "line 3, column 'a': 'x' is not a number"),
    ("t,a", ["0,1", "0.01,nan", "0.02,1", "0.03,1"], "line 3, column 'a': the value is not finite"),
    ("t,a", ["0,1", "0.01,1", "0.005,1", "0.03,1"], "line 4, column 't': the time goes backwards"),
    ("t,a", ["0,1", "0.01,1", "0.01,1", "0.03,1"], "line 4, column 't': the time repeats"),
    ("t,a,b", ["0,1,2", "0.01,1,2", "0.02,1,2", "0.03,1,2"], "2 candidate columns and no unmistakable x/y/z"),
    ("a,b", ["0,1", "0.01,1", "0.02,1", "0.03,1"], "no column is named like a time"),
    ("t,a", ["0,0", "0.01,0", "0.02,0", "0.03,0"], "a is all zero over all 4 samples"),
    ("t;a", ["0;1", "0,01;x", "0,02;1", "0,03;1"], "line 3, column 'a': 'x' is not a number"),
])
def test_bad_files_name_the_line_and_the_column(tmp_path, header, rows, message):
    path = write(tmp_path / "bad.csv", header, rows)
    with pytest.raises(RecordError, match=message) as err:
        recordings.read(Spec(path))
    assert str(err.value).startswith(path) and "\n" not in str(err.value)


def test_columns_by_index_and_missing_column(tmp_path):
    t = np.arange(400) / 200.0
    path = write(tmp_path / "x.csv", "time,a,b", [f"{a},{math.sin(9 * a)},{math.cos(9 * a)}" for a in t])
    by_index = recordings.read(Spec(path, columns=("3",)))
    by_name = recordings.read(Spec(path, columns=("b",)))
    assert np.array_equal(by_index.values, by_name.values)
    with pytest.raises(RecordError, match="no column 'c'; columns: time, a, b"):
        recordings.read(Spec(path, columns=("c",)))


# -- clocks ----------------------------------------------------------------------------------------------
def test_a_jittered_clock_resampled_gives_the_uniform_records_figures():
    """+-20 % jitter at 200 Hz (a phone): after resampling, a_w and VDV within 1 % of the uniform record's."""
    rng = np.random.default_rng(3)
    duration = 120.0
    t_uniform = np.arange(int(duration * 200)) / 200.0
    a_w, vdv = figures(broadband(t_uniform), 200.0)
    t = np.cumsum((1 + rng.uniform(-0.2, 0.2, int(duration * 200 * 1.1))) / 200.0)
    t = t[t < duration]
    stamps = EPOCH_NS + np.round(t * 1e9).astype(np.int64)
    c = clocks.clock(stamps)
    assert c.jitter == pytest.approx(0.2, abs=0.01) and clocks.needs_resampling(c)
    grid_t, grid_v = clocks.resample(stamps, broadband(t)[:, None], c.rate_hz)
    assert np.all(np.diff(grid_t) == np.diff(grid_t)[0])  # one whole-nanosecond interval
    got = figures(grid_v[:, 0], 1e9 / np.diff(grid_t)[0])
    assert got[0] == pytest.approx(a_w, rel=0.01) and got[1] == pytest.approx(vdv, rel=0.01)
    # the method's own error against the truth at the grid's instants
    truth = broadband((grid_t - EPOCH_NS) * 1e-9)
    w = wt.apply_exact("wk", grid_v[:, 0] - truth, 1e9 / np.diff(grid_t)[0])
    assert np.sqrt(np.mean(w ** 2)) < 0.01 * a_w


def test_the_chunked_interpolation_is_the_cubic_hermite_spline_of_three_point_slopes():
    """clocks._hermite works in passes of HERMITE_CHUNK grid points: across many passes (and their edges) it is
    scipy's CubicHermiteSpline with the slopes of the parabola through each sample and its neighbours
    (numpy.gradient, second order inside, one-sided at the ends)."""
    from scipy.interpolate import CubicHermiteSpline

    rng = np.random.default_rng(11)
    n = 5 * clocks.HERMITE_CHUNK + 123
    t = np.cumsum(1.0 + rng.uniform(-0.2, 0.2, n)) * 5e6  # ns, a +-20 % clock at 200 Hz
    y = np.asfortranarray(rng.normal(size=(n, 3)))
    grid = t[0] + np.arange(int((t[-1] - t[0]) // 5e6) + 1) * 5e6
    got = clocks._hermite(t, y, grid)
    for j in range(3):
        reference = CubicHermiteSpline(t, y[:, j], np.gradient(y[:, j], t, edge_order=1))(grid)
        np.testing.assert_allclose(got[:, j], reference, rtol=1e-9, atol=1e-9)


def test_a_gap_splits_the_record_and_is_never_interpolated_across():
    t = np.concatenate([np.arange(0, 10, 0.005), np.arange(10.5, 20, 0.005)])
    t = t + np.random.default_rng(1).uniform(-0.001, 0.001, t.size)
    stamps = np.round(t * 1e9).astype(np.int64)
    c = clocks.clock(stamps)
    assert len(c.gaps) == 1 and c.gaps[0][1] == pytest.approx(0.505, abs=0.003)
    grid_t, _ = clocks.resample(stamps, broadband(t)[:, None], 200.0)
    inside = (grid_t > stamps[1999]) & (grid_t < stamps[2000])
    assert not np.any(inside)
    assert len(recordings.pieces(grid_t)) == 2


def test_resampling_to_a_lower_rate_filters_first():
    t = np.arange(40000) / 1000.0
    tone = np.sin(2 * np.pi * 180 * t)  # above the 100 Hz target's Nyquist: must not alias to 80 Hz
    stamps = np.round(t * 1e9).astype(np.int64)
    _, v = clocks.resample(stamps, tone[:, None], 100.0)
    assert v.shape[0] == 4000 and np.sqrt(np.mean(v[200:-200, 0] ** 2)) < 1e-3


# -- checks ----------------------------------------------------------------------------------------------
def test_a_slow_record_says_which_band_is_lost():
    lines = checks.rate(100.0, "phone.csv")
    top, lost = checks.band_lost(100.0)
    assert top == 40.0 and 0.0 < lost < 0.2 and f"{100 * lost:.1f} % low" in lines[0] and "~40 Hz" in lines[0]
    assert checks.rate(1000.0, "x") == []
    with pytest.raises(RecordError, match="too slow"):
        checks.rate(5.0, "x")


def test_one_channel_off_the_vertical_or_beside_gravity_is_warned(tmp_path):
    t = np.arange(2000) / 500.0
    z = broadband(t)
    tilted = write(tmp_path / "tilted.csv", "t,a", [f"{a},{G * math.cos(math.radians(40)) + b}" for a, b in zip(t, z)])
    r = recordings.read(Spec(tilted))
    assert any("~40 deg off the vertical" in w for w in r.warnings)
    wrong = write(tmp_path / "wrong.csv", "t,ax,ay,az", [f"{a},{b},{G},0.01" for a, b in zip(t, z)])
    r = recordings.read(Spec(wrong, columns=("ax",)))
    assert any("carries no gravity" in w and "ay" in w for w in r.warnings)
