"""wc-vibration weighting / exposure / compare, and the ISO 2631-1 figures of analyze, as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from harness import run_cli
from wc_vibration import recordings
from wc_vibration.offline import course_bag as recording
from wc_vibration.core import cushions, profiles
from wc_vibration.core import weighting as wt
from wc_vibration.core.frequency import find_peak

CLI = [sys.executable, "-m", "wc_vibration.cli"]


def run(args, code=0):
    done = run_cli(args)
    assert done.returncode == code, (done.returncode, done.stdout, done.stderr)
    return done


def error(args) -> str:
    done = run(args, code=2)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wc-vibration: error: ") and done.stdout == "", done.stderr
    return lines[0]


@pytest.mark.parametrize("rate", [100.0, 1000.0, 5000.0])
def test_weighting_lists_analog_and_achieved_digital_factors(rate):
    """`weighting --rate`: the analog factors of ISO 2631-1 Table 3, the digital sections' achieved response and
    error at that rate computed independently, and which weighting the live node uses there."""
    out = json.loads(run(["weighting", "--weighting", "wd", "--rate", rate, "--json"]).stdout)
    rows = {r["frequency_hz"]: r for r in out["factors"]}
    assert list(rows) == wt.NOMINAL_HZ.tolist()
    assert rows[1.0]["analog"] == pytest.approx(1.011, abs=0.002) and rows[8.0]["analog"] == pytest.approx(0.253, abs=0.002)
    for f, r in rows.items():
        if f > 0.45 * rate:
            assert r["digital"] is None
        else:
            achieved = abs(wt.digital_response("wd", rate, np.array([f]))[0])
            assert r["digital"] == pytest.approx(achieved) and r["error_percent"] == pytest.approx(100 * (achieved / r["analog"] - 1))
    assert out["max_error_percent"] == pytest.approx(100 * wt.digital_error("wd", rate))
    assert out["live_node_uses"] == ("exact_fir" if rate < 999 else "digital")
    assert all(abs(r["exact_fir_error_percent"]) < 0.25 for r in rows.values() if r["exact_fir"] is not None)
    text = run(["weighting", "--rate", rate]).stdout
    assert "largest error of the sections" in text and "the live node uses" in text and "WK" in text


def test_exposure_of_a_logger_csv(tmp_path):
    """`exposure` of a 200 Hz logger CSV with gravity in it: a_w, VDV, MTVV and crest factor of a sine against their
    closed forms, the comfort band and the 4 h zone limits; a missing column, an uneven clock with --resample
    off, a bad cell and a missing file are one line each."""
    fs, f, a, seconds = 200.0, 5.0, 0.7, 120.0
    t = np.arange(int(seconds * fs)) / fs
    csv = tmp_path / "seat.csv"
    with open(csv, "w") as stream:
        stream.write("time_s,x,seat_z\n")
        for ti, zi in zip(t, np.sqrt(2) * a * np.sin(2 * np.pi * f * t) + 9.81):
            stream.write(f"{ti:.6f},0.0,{zi:.9f}\n")
    out = json.loads(run(["exposure", csv, "--column", "seat_z", "--hours", "4", "--json"]).stdout)
    a_w = a * float(wt.factor("wk", f))
    assert out["a_w"] == pytest.approx(a_w, rel=2e-3)  # gravity in the record: removed by the weighting
    assert out["crest_factor"] == pytest.approx(np.sqrt(2), rel=0.04)  # the abrupt start overshoots a little
    assert out["vdv"] == pytest.approx((1.5 * seconds) ** 0.25 * a_w, rel=5e-3)
    assert out["mtvv"] == pytest.approx(a_w, rel=0.02)
    assert out["comfort"] == "fairly uncomfortable" and out["rate_hz"] == pytest.approx(fs)
    limits = out["health_zone"]["rms_limits"]
    assert limits == pytest.approx([0.45 * np.sqrt(2), 0.9 * np.sqrt(2)])  # 4 h: sqrt(8/4) wider
    assert "a_w (weighted r.m.s.)" in run(["exposure", csv, "--column", "seat_z"]).stdout
    assert "no column 'z'; columns: time_s, x, seat_z" in error(["exposure", csv, "--column", "z"])
    uneven = tmp_path / "uneven.csv"
    uneven.write_text("t,a\n0,0\n0.01,1\n0.02,0\n0.05,1\n0.06,0\n")
    assert "not uniformly sampled" in error(["exposure", uneven, "--resample", "off"])
    bad = tmp_path / "bad.csv"
    bad.write_text("t,a\n0,0\n0.01,oops\n")
    assert str(bad) in error(["exposure", bad])
    assert "no such file" in error(["exposure", tmp_path / "missing.csv"])


@pytest.mark.parametrize("content, message", [
    ("t,a\n0,1\n0.01,2,3\n0.02,1\n", "line 3 has 3 fields, the header 2"),
    ("0,1\n0.01,2\n0.02,3\n", "line 1 holds numbers, not a header"),
    ("hello world\nthis is text\n", "line 1: cannot tell the delimiter"),
    ("t,a\n0,1\n0.01,x\n0.02,1\n", "line 3, column 'a': 'x' is not a number"),
    ("t,a\n0,1\n0.01,inf\n0.02,1\n0.03,1\n", "line 3, column 'a': the value is not finite"),
    ("t,a\n0,1\n0.01,1\n", "2 data rows; a record needs at least 4"),
    ("t,a\n0,1\n0.001,2\n0.002,1\n0.003,2\n", "a record of 0.004 s (4 samples at 1000 Hz) is shorter than the 1 s"),
])
def test_exposure_csv_errors_name_the_line(tmp_path, content, message):
    path = tmp_path / "x.csv"
    path.write_text(content)
    text = error(["exposure", path])
    assert message in text and "Warning" not in text


def test_a_record_too_short_for_an_assessment_gets_figures_but_no_band(tmp_path):
    path = tmp_path / "ten_seconds.csv"
    t = np.arange(2000) / 200.0
    path.write_text("t,a\n" + "".join(f"{ti},{np.sin(2 * np.pi * 4 * ti)}\n" for ti in t))
    out = json.loads(run(["exposure", path, "--json"]).stdout)
    assert out["a_w"] > 0 and out["comfort"] is None and out["health_zone"] is None
    assert "shorter than the 60 s" in out["notes"]["comfort"]
    assert "n/a: a record of 10.0 s" in run(["exposure", path]).stdout


def test_output_into_a_closed_pipe_exits_quietly():
    exe = [sys.executable, "-m", "wc_vibration.cli", "transmissibility", "--df", "0.0005", "--csv", "/dev/stdout"]
    done = subprocess.run(" ".join(exe) + " | head -1", shell=True, capture_output=True, text=True, timeout=120)
    assert done.stdout.startswith("frequency_hz,") and done.stderr == ""


@pytest.fixture(scope="module")
def small_course(tmp_path_factory):
    path = tmp_path_factory.mktemp("course") / "course.yaml"
    path.write_text(yaml.safe_dump({"course": {"name": "small", "seed": 4, "rate_hz": 500.0}, "segments": [
        {"name": "concrete", "surface": "B", "length_m": 8},
        {"name": "sill", "obstacle": "threshold", "length_m": 2},
        {"name": "asphalt", "surface": "C", "length_m": 6}]}))
    return path


def test_compare_ranks_every_cushion_on_the_same_course(small_course, tmp_path):
    """`compare` ranks all seven presets by seat VDV with each row's f_res/T_peak equal to the model's peak and SEAT
    % to its definition, draws the plot, gives the same figures from the same course as a bag, and refuses a
    bag without --topic and an unknown cushion in one line."""
    plot = tmp_path / "compare.png"
    rows = json.loads(run(["compare", "--course", small_course, "--hours", "2", "--json", "--plot", plot]).stdout)
    assert sorted(r["cushion"] for r in rows) == sorted(cushions.presets())
    assert [r["rank"] for r in rows] == list(range(1, 8))
    vdv = [r["seat_vdv"] for r in rows]
    assert vdv == sorted(vdv)
    for r in rows:
        for key in ("seat_a_w", "head_a_w", "seat_percent", "t_peak", "f_res_hz", "group", "comfort"):
            assert key in r
        peak = find_peak(cushions.get(r["cushion"]).parameters())
        assert r["t_peak"] == pytest.approx(peak.t_peak) and r["f_res_hz"] == pytest.approx(peak.f_res_hz)
        assert r["seat_percent"] == pytest.approx(100 * r["seat_a_w"] / r["base_a_w"])
    assert plot.stat().st_size > 20_000
    # the same course as a bag gives the same figures
    bag = tmp_path / "course_bag"
    recording.write_profile_bag(profiles.generate(profiles.load_course(small_course)), bag, "mcap", "x")
    again = json.loads(run(["compare", bag, "--topic", "/wrc/ground_accel", "--input-type", "accel",
                            "--cushions", rows[0]["cushion"], rows[-1]["cushion"], "--hours", "2", "--json"]).stdout)
    assert [r["cushion"] for r in again] == [rows[0]["cushion"], rows[-1]["cushion"]]
    assert again[0]["seat_vdv"] == pytest.approx(rows[0]["seat_vdv"], rel=1e-9)
    table = run(["compare", "--course", small_course, "--cushions", "meridian_wave"]).stdout
    assert "ranked by seat VDV" in table and "meridian_wave" in table
    assert "is a bag: name the topic with --topic" in error(["compare", bag])
    assert "unknown cushion 'nope'; valid: jay_j2_deep_contour" in error(["compare", "--course", small_course,
                                                                  "--cushions", "nope"])


def test_analyze_reports_the_iso_figures(small_course, tmp_path):
    """`analyze` of a course bag gives the seat a_w, VDV, comfort band and zone of `compare --course` on the same
    course to 1e-9, and writes them to summary.csv."""
    bag = tmp_path / "bag"
    recording.write_profile_bag(profiles.generate(profiles.load_course(small_course)), bag, "sqlite3", "x")
    (row,) = json.loads(run(["analyze", bag, "--topic", "/wrc/ground_accel", "--input-type", "accel",
                             "--cushion", "meridian_wave", "--json", "--out", tmp_path / "out"]).stdout)
    (ref,) = [r for r in json.loads(run(["compare", "--course", small_course, "--cushions", "meridian_wave",
                                         "--json"]).stdout)]
    assert row["seat_a_w"] == pytest.approx(ref["seat_a_w"], rel=1e-9)
    assert row["seat_vdv"] == pytest.approx(ref["seat_vdv"], rel=1e-9)
    assert row["health_zone"] == ref["health_zone"] and row["seat_comfort"] == ref["comfort"]
    assert "seat_vdv" in (tmp_path / "out" / "summary.csv").read_text().splitlines()[0]


def test_compare_weights_the_excitation_once_and_equals_weighting_the_outputs():
    """figures() integrates the weighted excitation (the model and the weighting commute); the independent
    order -- integrate, then weight every output exactly -- gives the same figures but at the record's edges."""
    from wc_vibration.core import exposure as ex
    from wc_vibration.offline import analysis, comparison

    exc = comparison.course_excitation(profiles.load_course())
    fs = recordings.sample_rate(exc.stamps_ns, "course")
    for name in ("jay_j2_deep_contour", "comfort_mate_foam"):
        segments, accel, _ = analysis.integrate(exc, name, "ground", "accel")
        seat, head, base = ex.exposures(accel[:, [segments.index(s) for s in ("seat", "head_neck", "frame")]], fs)
        got = comparison.figures(exc, name)
        for key, ref in (("seat_a_w", seat.a_w), ("head_a_w", head.a_w), ("base_a_w", base.a_w)):
            assert got[key] == pytest.approx(ref, rel=1e-7), key
        for key, ref in (("seat_vdv", seat.vdv), ("seat_mtvv", seat.mtvv), ("head_vdv", head.vdv)):
            assert got[key] == pytest.approx(ref, rel=1e-9), key
    assert set(comparison.weighings(exc)) == {"wk"}  # weighted once for both cushions
