"""Measured transmissibility, Deviation and the calibration fits (core), and `wc-vibration calibrate`."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from harness import REPO, one_line_error, run_cli
from wc_vibration.core import calibration as cal
from wc_vibration.core import cushions
from wc_vibration.core.config import load_yaml
from wc_vibration.core.frequency import find_peak, seat_transmissibility
from wc_vibration.core.statespace import model_statespace
from wc_vibration.core.stepper import StreamingIntegrator

EXE = Path(sys.executable).with_name("wc-vibration")
REFERENCE = load_yaml("reference.yaml")
TRUTH = {"damping": 1300.0, "stiffness": 70000.0}  # a cushion that is no preset
START = "roho_high_profile"


def run(*args) -> subprocess.CompletedProcess:
    return run_cli(args)


def truth_params():
    return cushions.get(START).parameters({"c4": TRUTH["damping"], "k4": TRUTH["stiffness"]})


def presets():
    return {c.name: c.parameters() for c in cushions.presets().values()}




def test_noise_free_model_curve_is_recovered_exactly_with_zero_deviation():
    f = np.arange(0.5, 20.01, 0.25)
    measured = cal.curve(f, seat_transmissibility(truth_params(), f))
    start = cushions.get(START).parameters()
    result = cal.fit_curve(measured, start, start_name=START, other_starts=presets().values())
    assert result.fitted["damping"] == pytest.approx(TRUTH["damping"], rel=1e-6)
    assert result.fitted["stiffness"] == pytest.approx(TRUTH["stiffness"], rel=1e-6)
    assert result.deviation_percent_after < 1e-6
    # Deviation before is the definition applied to the start cushion, computed here independently
    t0 = seat_transmissibility(start, f)
    expected = 100 * np.sqrt(np.sum((t0 - measured.magnitude) ** 2) / np.sum(measured.magnitude ** 2))
    assert result.deviation_percent_before == pytest.approx(expected, rel=1e-12)
    peak = find_peak(truth_params())
    assert (result.f_res_hz, result.t_peak) == pytest.approx((peak.f_res_hz, peak.t_peak), rel=1e-9)


def test_a_value_the_seat_does_not_feel_is_reported_not_identifiable():
    f = np.arange(0.5, 20.01, 0.25)
    rng = np.random.default_rng(3)
    noisy = seat_transmissibility(truth_params(), f) * (1 + 0.01 * rng.standard_normal(f.size))
    result = cal.fit_curve(cal.curve(f, noisy), truth_params(), fit=["damping", "k7"])
    assert result.identifiable["damping"] is True
    assert result.identifiable["k7"] is False and "interval spans more than a factor 10" in result.notes["k7"]


def test_95_percent_intervals_cover_the_truth_in_repeated_measurements():
    """Coverage over 100 noisy curves (0.5 % relative error per bin): the intervals are no decoration."""
    f = np.arange(0.5, 20.01, 0.25)
    exact = seat_transmissibility(truth_params(), f)
    start = cushions.get(START).parameters()
    covered = {name: 0 for name in TRUTH}
    for seed in range(100):
        noisy = exact * (1 + 0.005 * np.random.default_rng(seed).standard_normal(f.size))
        result = cal.fit_curve(cal.curve(f, noisy), start)
        for name, truth in TRUTH.items():
            covered[name] += result.ci95[name][0] <= truth <= result.ci95[name][1]
    assert all(85 <= n <= 100 for n in covered.values()), covered


def simulate_frame_and_seat(seconds: float, fs: float = 500.0, seed: int = 1):
    """Frame (seat-base) and seat accelerations of the truth cushion for a broadband frame input."""
    import scipy.signal

    rng = np.random.default_rng(seed)
    n = int(seconds * fs)
    frame = scipy.signal.lfilter(*scipy.signal.butter(4, 40.0, fs=fs), rng.standard_normal(n))
    ss = model_statespace(truth_params(), "frame", "acceleration")
    dt = int(round(1e9 / fs))
    seat = StreamingIntegrator(ss, max_gap_s=1.0).step_block(0, dt, frame)[:, ss.output_index("acceleration", "seat")]
    return dt * np.arange(n, dtype=np.int64), frame, seat


def test_measured_transmissibility_matches_the_model_across_clocks_and_gaps():
    t, frame, seat = simulate_frame_and_seat(60.0)
    # the seat sensor runs on its own clock: half a sample later; interpolated onto the frame stamps
    shift = int(0.5e9 / 500.0) // 10
    seat_t = t + shift
    seat_at = np.interp(seat_t, t, seat)
    # a 1 s gap in the frame record: the estimate restarts across it instead of bridging it
    keep = (t < 25e9) | (t > 26e9)
    measured = cal.measured_transmissibility(t[keep], frame[keep] + 9.81, seat_t, seat_at - 0.03)
    expected_segments = (1 + (int(25 * 500) - 2000) // 1000) + (1 + (int(34 * 500) - 1 - 2000) // 1000)
    assert measured.segments == expected_segments
    good = measured.coherence > 0.95
    assert good.sum() >= 70
    np.testing.assert_allclose(measured.magnitude[good], seat_transmissibility(truth_params(), measured.frequency_hz[good]),
                               rtol=0.03)
    with pytest.raises(cal.CalibrationError, match="longest is 3.00 s"):
        cal.measured_transmissibility(t[:1501], frame[:1501], t[:1501], seat[:1501])
    incoherent = np.random.default_rng(9).standard_normal(t.size)
    measured = cal.measured_transmissibility(t, frame, t, incoherent)
    with pytest.raises(cal.CalibrationError, match="no coherent band"):
        cal.deviation_percent(truth_params(), measured)


def test_peak_target_is_recovered_and_unreachable_ones_refused():
    peak = find_peak(truth_params())
    fit = cal.fit_peak(peak.f_res_hz, peak.t_peak, cushions.get(START).parameters(), presets())
    assert fit.reached and fit.plausible
    assert fit.damping == pytest.approx(TRUTH["damping"], rel=1e-3)
    assert fit.stiffness == pytest.approx(TRUTH["stiffness"], rel=1e-3)
    with pytest.raises(cal.CalibrationError, match="T_seat\\(0\\) = 1 for every positive cushion"):
        cal.fit_peak(3.0, 0.95, truth_params(), presets())


def test_paper_fits_every_cushion_to_its_measured_pair():
    """`calibrate --paper`: Table 2 reproduces every Table 4 simulated value within the paper's tolerance, and each
    reachable Table 4 measured pair is hit by the fitted cushion within 0.2 % as the model itself computes it;
    the unreachable one (T_peak < 1) is said to be."""
    result = run("calibrate", "--paper", "--json")
    assert result.returncode == 0, result.stderr
    rows = {r["cushion"]: r for r in json.loads(result.stdout)}
    measured = REFERENCE["table4_measured"]
    assert set(rows) == set(measured) == set(cushions.preset_names())
    for name, row in rows.items():
        simulated = REFERENCE["table4_simulated"][name]
        assert abs(row["table2"]["f_res_hz"] - simulated["f_res_hz"]) <= REFERENCE["tolerance"]["f_res_hz"]
        assert abs(row["table2"]["t_peak"] - simulated["t_peak"]) <= REFERENCE["tolerance"]["t_peak"]
        target = measured[name]
        if target["t_peak"] < 1.0:
            assert not row["reached"] and "unreachable" in row["reason"]
            continue
        assert row["reached"], row
        # the fitted cushion, checked by the model itself
        params = cushions.get(name).parameters({"c4": row["fitted"]["damping"], "k4": row["fitted"]["stiffness"]})
        peak = find_peak(params)
        assert peak.f_res_hz == pytest.approx(target["f_res_hz"], rel=2e-3)
        assert peak.t_peak == pytest.approx(target["t_peak"], rel=2e-3)
    assert not rows["jay_j2_deep_contour"]["reached"]
    assert not rows["vector_with_vicair"]["plausible"]
    text = run("calibrate", "--paper")
    assert text.returncode == 0 and "Jay J2 Deep Contour" in text.stdout and "unreachable" in text.stdout


@pytest.fixture(scope="module")
def ride(tmp_path_factory):
    """A course bag whose frame and seat IMUs ride on the truth cushion (noise and bias as documented)."""
    bag = tmp_path_factory.mktemp("ride") / "ride"
    result = run("profile", "--out", bag, "--damping", TRUTH["damping"], "--stiffness", TRUTH["stiffness"])
    assert result.returncode == 0, result.stderr
    return bag


def test_a_fit_from_records_does_not_move_with_the_welch_segment(ride):
    """The cushion is fitted to the records themselves (every DFT bin of the frame-driven model), so the Welch
    segment changes only the curve shown beside it: 2, 4 and 16 s segments give the same c4 and k4, each
    interval holding the truth (a fit to the Welch curve gave c4 901 [852, 954], 848.7 [835.5, 862.1] and
    828.1 [823.7, 832.4] for a true 834 on the default ride)."""
    fits = []
    for segment in ("2", "4", "16"):
        result = run("calibrate", ride, "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu",
                     "--start-cushion", START, "--segment", segment, "--json")
        assert result.returncode == 0, result.stderr
        fits.append(json.loads(result.stdout))
    for out in fits:
        assert out["fitted"] == fits[0]["fitted"] and out["ci95"] == fits[0]["ci95"]
        assert out["method"].startswith("records")
        for name, truth in TRUTH.items():
            low, high = out["ci95"][name]
            assert low <= truth <= high and high / low < 1.05, (name, low, high)
    assert fits[0]["measured"] != fits[2]["measured"]  # the Welch curve's peak does move with the segment


def test_calibrate_recovers_the_cushion_from_a_bag_and_saves_it(ride, tmp_path):
    """From a ride recorded on a known cushion, `calibrate` fits c4 and k4 within 2 % with 95 % intervals that hold
    the truth, saves the fit to a library file (umask honoured, provenance kept) that `transmissibility` and
    `compare` then use by name; saving over it needs --force and a preset's name is refused."""
    library = tmp_path / "lib.yaml"
    plot = tmp_path / "cal.png"
    result = run("calibrate", ride, "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu",
                 "--start-cushion", START, "--json", "--plot", plot, "--save", "measured_roho", "--cushion-library", library)
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout.split("\nsaved cushion")[0])
    for key in ("fitted", "ci95", "correlation", "deviation_percent_before", "deviation_percent_after",
                "f_res_hz", "t_peak", "measured", "start", "identifiable"):
        assert key in out
    for name, truth in TRUTH.items():
        assert out["fitted"][name] == pytest.approx(truth, rel=0.02)
        low, high = out["ci95"][name]
        assert low <= truth <= high, (name, low, high)
        assert out["identifiable"][name] is True
    assert out["deviation_percent_after"] < 2.0 < out["deviation_percent_before"]
    assert plot.stat().st_size > 10_000
    umask = os.umask(0)
    os.umask(umask)
    assert library.stat().st_mode & 0o777 == 0o666 & ~umask  # follows the umask (mkstemp alone gives 0600)
    saved = yaml.safe_load(library.read_text())["presets"]["measured_roho"]
    assert saved["damping"] == out["fitted"]["damping"] and saved["stiffness"] == out["fitted"]["stiffness"]
    assert saved["provenance"]["source"].endswith("/wrc/frame_imu -> /wrc/seat_imu")
    assert saved["provenance"]["deviation_percent"] == pytest.approx(out["deviation_percent_after"])
    # the saved cushion is used by name beside the presets
    tr = run("transmissibility", "--cushion", "measured_roho", "--cushion-library", library, "--json")
    assert tr.returncode == 0, tr.stderr
    assert json.loads(tr.stdout)[0]["t_peak"] == pytest.approx(out["t_peak"], rel=1e-3)
    co = run("compare", ride, "--topic", "/wrc/ground_accel", "--input-type", "accel", "--cushions", "measured_roho",
             START, "--cushion-library", library, "--json")
    assert co.returncode == 0, co.stderr
    assert {r["cushion"] for r in json.loads(co.stdout)} == {"measured_roho", START}
    # saving again needs --force; a preset's name is refused
    again = run("calibrate", "--f-res", 3.3, "--t-peak", 1.3, "--save", "measured_roho", "--cushion-library", library)
    one_line_error(again, "already holds 'measured_roho'; --force replaces it")
    forced = run("calibrate", "--f-res", 3.3, "--t-peak", 1.3, "--save", "measured_roho", "--cushion-library", library,
                 "--force")
    assert forced.returncode == 0, forced.stderr
    one_line_error(run("calibrate", "--f-res", 3.3, "--t-peak", 1.3, "--save", START, "--cushion-library", library),
                   "is a built-in preset")


def test_the_documented_calibration_figures_are_what_the_command_prints(ride):
    """docs/calibration.md quotes the fit of its own example (the ride of the `ride` fixture): keep them equal."""
    import re

    text = (REPO / "docs" / "calibration.md").read_text(encoding="utf-8")
    quoted = re.search(r"It recovers c4 ([\d,]+) N·s/m \[([\d,]+), ([\d,]+)\] and k4 ([\d,]+) N/m "
                       r"\[([\d,]+), ([\d,]+)\]", text)
    assert quoted, "the sentence with the example's figures is gone from docs/calibration.md"
    c, c_lo, c_hi, k, k_lo, k_hi = (int(g.replace(",", "")) for g in quoted.groups())
    result = run("calibrate", ride, "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert (round(out["fitted"]["damping"]), *map(round, out["ci95"]["damping"])) == (c, c_lo, c_hi)
    assert (round(out["fitted"]["stiffness"]), *map(round, out["ci95"]["stiffness"])) == (k, k_lo, k_hi)


def test_transmissibility_csv_reads_back_as_a_measured_curve(tmp_path):
    """What `transmissibility --csv` writes, `calibrate --curve` reads: a model curve recovers its cushion."""
    truth = cushions.get("comfort_mate_foam")
    curve = tmp_path / "t.csv"
    assert run("transmissibility", "--cushion", truth.name, "--csv", curve).returncode == 0
    fit = run("calibrate", "--curve", curve, "--start-cushion", START, "--json")
    assert fit.returncode == 0, fit.stderr
    out = json.loads(fit.stdout)
    assert out["fitted"]["damping"] == pytest.approx(truth.damping, rel=1e-3)
    assert out["fitted"]["stiffness"] == pytest.approx(truth.stiffness, rel=1e-3)
    every = tmp_path / "all.csv"
    assert run("transmissibility", "--csv", every).returncode == 0
    one_line_error(run("calibrate", "--curve", every), "of 7 cushions: write one cushion's curve")
    one_line_error(run("calibrate", "--paper", "--plot", tmp_path / "p.png"), "with no curve to draw")
    assert not (tmp_path / "p.png").exists()


def test_calibrate_from_a_csv_curve_equals_the_bag(ride, tmp_path):
    """The measured curve of the bag, exported as a CSV (as from a signal analyser), gives the fit to that curve
    (computed here with core.calibration.fit_curve); the bag itself is fitted from its records, and agrees
    within the curve fit's interval."""
    from wc_vibration import recordings
    from wc_vibration.offline.calibration import measured_from_records

    frame, seat = recordings.read_many([recordings.Spec(str(ride), topic=t) for t in ("/wrc/frame_imu", "/wrc/seat_imu")])
    measured = measured_from_records(frame, seat)
    path = tmp_path / "curve.csv"
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["frequency_hz", "magnitude", "coherence"])
        writer.writerows(zip(map(repr, measured.frequency_hz.tolist()), map(repr, measured.magnitude.tolist()),
                             map(repr, measured.coherence.tolist())))
    from_csv = run("calibrate", "--curve", path, "--json")
    from_bag = run("calibrate", ride, "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu", "--json")
    assert from_csv.returncode == 0 and from_bag.returncode == 0, (from_csv.stderr, from_bag.stderr)
    csv_fit, bag_fit = json.loads(from_csv.stdout), json.loads(from_bag.stdout)
    from wc_vibration.core import calibration as cal

    start = cushions.get(START)
    here = cal.fit_curve(measured, start.parameters(), other_starts=[c.parameters() for c in cushions.presets().values()
                                                                    if c.name != START])
    for name, truth in TRUTH.items():
        assert csv_fit["fitted"][name] == pytest.approx(here.fitted[name], rel=1e-6)
        assert csv_fit["ci95"][name][0] <= truth <= csv_fit["ci95"][name][1]
        assert csv_fit["ci95"][name][0] <= bag_fit["fitted"][name] <= csv_fit["ci95"][name][1]
    assert csv_fit["deviation_percent_after"] == pytest.approx(here.deviation_percent_after, rel=1e-6)


@pytest.mark.parametrize("content, message", [
    ("frequency_hz,magnitude\n1,1.1\n2,1.3,0.9\n", "line 3 has 3 fields, the header 2"),
    ("1.0,1.1\n2.0,1.3\n", "line 1 must be the header"),
    ("frequency_hz,magnitude\n1,1.1\n2,high\n3,1.2\n", "line 3: 'high' is not a number"),
    ("frequency_hz,magnitude,coherence\n1,1.1,0.9\n2,1.3,1.4\n3,1.2,0.9\n", "coherence 1.4 at line 3 is not in [0, 1]"),
])
def test_bad_curves_are_one_line_errors(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    one_line_error(run("calibrate", "--curve", path), message)


def test_calibrate_argument_errors(ride, tmp_path):
    """Every way `calibrate` can be asked wrongly (an unreachable peak, no source, two sources, an unknown fit name,
    a missing topic, a segment as long as the record, --save without a library, a library value out of bounds)
    is one readable line and exit 2."""
    one_line_error(run("calibrate", "--f-res", 3.3, "--t-peak", 0.99), "T_peak 0.99 is unreachable")
    one_line_error(run("calibrate"), "give one of SOURCE, --curve, --f-res with --t-peak, or --paper")
    one_line_error(run("calibrate", "--paper", "--f-res", 3), "(got --f-res/--t-peak, --paper)")
    one_line_error(run("calibrate", "--f-res", 3.3, "--t-peak", 1.3, "--fit", "damping,spring"),
                   "cannot fit 'spring'; valid: damping, stiffness, mass")
    one_line_error(run("calibrate", ride, "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/seat"),
                   "no topic '/seat'")
    one_line_error(run("calibrate", ride, "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu",
                       "--segment", 100), "is one Welch segment (100 s) long")
    one_line_error(run("calibrate", "--f-res", 3.3, "--t-peak", 1.3, "--save", "x"), "--save NAME needs "
                   "--cushion-library")
    bad = tmp_path / "lib.yaml"
    bad.write_text("presets:\n  roho_high_profile: {damping: 1, stiffness: 2, mass: 3}\n")
    one_line_error(run("compare", "--cushions", "all", "--cushion-library", bad), "below the lower bound")


def test_record_fit_intervals_hold_the_truth_at_about_their_rate():
    """The 95 % intervals of the record fit over 14 seeded default rides, two on each preset (each ride's frame
    and seat IMUs as a course bag records them, its own noise): each interval holds the true c4 and k4 in at
    least 12 of the 14 fits (bench_calibration.py measures the rate over 70 rides: 97.1 % and 94.3 %)."""
    from wc_vibration.offline.course_bag import imu_readings
    from wc_vibration.core import profiles
    from wc_vibration.core.transfer_fit import fit_records

    course = profiles.load_course(profiles.default_course_path())
    start = cushions.get(START)
    others = [c.parameters() for c in cushions.presets().values() if c.name != START]
    held = {"damping": 0, "stiffness": 0}
    for i, truth in enumerate(list(cushions.presets().values()) * 2):
        profile = profiles.generate(course.with_options(None, None, 1000 + i))
        frame, seat = imu_readings(profile, truth)
        t = np.round(profile.t * 1e9).astype(np.int64)
        result = fit_records(t, frame, t, seat, start.parameters(), other_starts=others)
        for name, value in (("damping", truth.damping), ("stiffness", truth.stiffness)):
            low, high = result.ci95[name]
            held[name] += low <= value <= high
    assert min(held.values()) >= 12, held
