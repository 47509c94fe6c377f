"""The day as the Directive and ISO 2631-1 compute it, from instrument files of known content: A(8), the day's
VDV, exposure points and the four times against closed forms; a day of two rides against the combination rule;
the health axis; the MTVV's two detectors; what the record holds (trims, handling at the ends)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness import instruments as ins
from harness import run_cli
from wc_vibration.core import exposure as ex
from wc_vibration.core import weighting as wt

G = 9.80665
COLUMNS = ("--columns", "a_x,a_y,a_z")


def tones(seconds: float, z_rms: float, x_rms: float = 0.0, f: float = 4.0, shock_at_s: float | None = None):
    """A chair moving in sine tones at ``f`` (vertical ``z_rms``, fore-aft ``x_rms`` [m/s^2] r.m.s.), on the 4 kHz
    grid of :class:`instruments.Motion`; optionally one 0.2 s knock of 30 m/s^2 at ``shock_at_s``."""
    fs = 4000.0
    t = np.arange(int(seconds * fs) + 1) / fs
    accel = np.zeros((t.size, 3))
    accel[:, 2] = np.sqrt(2) * z_rms * np.sin(2 * np.pi * f * t)
    accel[:, 0] = np.sqrt(2) * x_rms * np.sin(2 * np.pi * f * t + 0.3)
    if shock_at_s is not None:
        knock = np.abs(t - shock_at_s) < 0.1
        accel[knock, 2] += 30.0 * np.sin(2 * np.pi * 10.0 * (t[knock] - shock_at_s))
    return ins.Motion(t, accel)


def _exposure(path: Path, *args) -> dict:
    done = run_cli(["exposure", path, *COLUMNS, *map(str, args), "--json"])
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_day_of_a_steady_ride_against_the_closed_forms(tmp_path):
    """A 2 kHz logger file of a 4 Hz vertical tone: a_w = a Wk(4 Hz), VDV = (1.5 T)^1/4 a_w; with 0.9 h a day,
    A(8) = a_w (0.9 / 8)^1/2, VDV(day) = VDV (0.9 h / T)^1/4, points = 100 (A(8) / 0.5)^2; the times to the values
    8 h (v / a_w)^2 and T (v / VDV)^4; without --hours, no daily figures and the same times."""
    path = tmp_path / "tone.csv"
    ins.rate_logger(path, tones(130.0, 1.2))
    a_w = 1.2 * float(wt.factor("wk", 4.0))
    got = _exposure(path, "--hours", 0.9)
    duration = got["duration_s"]
    vdv = (1.5 * duration) ** 0.25 * a_w
    assert got["a_w"] == pytest.approx(a_w, rel=3e-3) and got["vdv"] == pytest.approx(vdv, rel=3e-3)
    a8 = a_w * np.sqrt(0.9 / 8)
    vdv_day = vdv * (0.9 * 3600 / duration) ** 0.25
    want = {"a8": a8, "vdv_day": vdv_day, "exposure_points": 100 * (a8 / 0.5) ** 2,
            "time_to_eav_h": 8 * (0.5 / a_w) ** 2, "time_to_elv_h": 8 * (1.15 / a_w) ** 2,
            "time_to_vdv_eav_h": duration / 3600 * (9.1 / vdv) ** 4, "time_to_vdv_elv_h": duration / 3600 * (21 / vdv) ** 4}
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-2), key
    assert got["health_axis"] == "z" and got["daily"]["hours_source"] == "--hours"
    assert got["daily"]["a8_standing"] == ("at or above the action value" if a8 >= 0.5 else "below the action value")
    none = _exposure(path)
    assert none["a8"] is None and none["vdv_day"] is None and none["exposure_points"] is None
    assert none["health_zone"] is None and none["daily_hours"] is None
    assert none["time_to_vdv_eav_h"] == pytest.approx(got["time_to_vdv_eav_h"], rel=1e-12)
    text = run_cli(["exposure", path, *COLUMNS]).stdout
    assert "no daily exposure time given" in text and "A(8) reaches the action value after" in text


def test_a_day_of_two_rides_is_combined_by_energy_and_fourth_power(tmp_path):
    """Two logger files, 0.5 h and 2 h a day: A(8) = sqrt(sum a_w^2 T_i / 8 h), VDV = (sum VDV_i^4 T_i / t_i)^1/4,
    each from the part's own figures (exposure --json of each file alone)."""
    ins.rate_logger(tmp_path / "rough.csv", tones(70.0, 1.5))
    ins.rate_logger(tmp_path / "smooth.csv", tones(90.0, 0.4, f=8.0))
    day = tmp_path / "day.yaml"
    day.write_text("parts:\n  - {source: rough.csv, hours: 0.5, columns: 'a_x,a_y,a_z'}\n"
                   "  - {source: smooth.csv, hours: 2, columns: 'a_x,a_y,a_z', start: 5}\n")
    done = run_cli(["exposure", "--day", day, "--json"])
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout)["day"]
    rough = _exposure(tmp_path / "rough.csv")
    smooth = _exposure(tmp_path / "smooth.csv", "--start", 5)
    a8 = np.sqrt((rough["a_w"] ** 2 * 0.5 + smooth["a_w"] ** 2 * 2) / 8)
    vdv = (rough["vdv"] ** 4 * 0.5 * 3600 / rough["duration_s"] + smooth["vdv"] ** 4 * 2 * 3600 / smooth["duration_s"]) ** 0.25
    assert got["a8"] == pytest.approx(a8, rel=1e-9) and got["vdv_day"] == pytest.approx(vdv, rel=1e-9)
    assert got["daily_hours"] == 2.5 and got["exposure_points"] == pytest.approx(100 * (a8 / 0.5) ** 2, rel=1e-9)
    bad = tmp_path / "bad.yaml"
    bad.write_text("parts:\n  - {source: rough.csv, hours: 0.5, colums: 'a_x,a_y,a_z'}\n")
    refused = run_cli(["exposure", "--day", bad])
    assert refused.returncode == 2 and "parts[0]: unknown key 'colums'" in refused.stderr


def test_the_health_axis_is_the_highest_k_a_w(tmp_path):
    """Fore-aft 1.4 k a_w above the vertical (a phone in a car): x is the health axis, and its A(8) the day's."""
    path = tmp_path / "car.csv"
    x_rms, z_rms = 0.45, 0.5
    ins.rate_logger(path, tones(70.0, z_rms, x_rms=x_rms, f=2.0))
    got = _exposure(path, "--hours", 1)
    kx = 1.4 * got["axes"]["x"]["a_w"]
    assert kx > got["axes"]["z"]["a_w"]
    assert got["health_axis"] == "x" and got["a8"] == pytest.approx(kx * np.sqrt(1 / 8), rel=1e-9)


def test_the_exponential_detector_against_a_direct_integral():
    """ISO 2631-1 eq. 3, a_w(t0) = [1/tau int a^2(t) exp((t - t0)/tau) dt]^1/2, integrated directly (a
    convolution with the exponential kernel): the MTVV of a knock within 1 %; the linear one is the worst second's
    r.m.s. and reads higher."""
    fs = 500.0
    t = np.arange(int(40 * fs)) / fs
    rng = np.random.default_rng(2)
    x = 0.3 * rng.normal(size=t.size)
    knock = np.abs(t - 20.0) < 0.15
    x[knock] += 12.0 * np.sin(2 * np.pi * 6.0 * t[knock])
    kernel = np.exp(-np.arange(int(8 * fs)) / fs) / fs  # tau = 1 s, 8 tau long
    direct = float(np.sqrt(np.max(np.convolve(x * x, kernel)[:t.size])))
    exponential = ex.metrics(x, fs, mtvv_method="exponential").mtvv
    linear = ex.metrics(x, fs).mtvv
    assert exponential == pytest.approx(direct, rel=0.01)
    assert linear > exponential and ex.metrics(x, fs, mtvv_method="exponential").mtvv_method == "exponential"
    with pytest.raises(Exception, match="unknown; valid: linear, exponential"):
        ex.metrics(x, fs, mtvv_method="peak")


def test_a_trimmed_record_equals_the_same_samples_cut_beforehand(tmp_path):
    """--start 5 --end 50 gives the figures of the file whose rows outside 5-50 s were deleted before reading."""
    path = tmp_path / "ride.csv"
    ins.rate_logger(path, ins.motion(70.0, seed=4), rate_hz=500.0)
    lines = path.read_text().splitlines()
    head = [line for line in lines if not line[:1].isdigit()]
    rows = [line for line in lines if line[:1].isdigit()]
    kept = [r for r in rows if 5 * 500 <= int(r.split(",")[0]) <= 50 * 500]
    cut = tmp_path / "cut.csv"
    cut.write_text("\n".join(head + kept) + "\n")
    trimmed, before = _exposure(path, "--start", 5, "--end", 50), _exposure(cut)
    for key in ("a_w", "vdv", "mtvv", "crest_factor", "duration_s"):
        assert trimmed[key] == pytest.approx(before[key], rel=1e-9), key
    assert any("trimmed to 5-50 s" in n for n in trimmed["record"]["notes"])
    refused = run_cli(["exposure", path, *COLUMNS, "--start", 50, "--end", 5])
    assert refused.returncode == 2 and "must come after --start" in refused.stderr


def test_handling_at_an_end_is_named_with_its_trim(tmp_path):
    """A knock 1.5 s before the end (the phone picked up) is the worst second: named, with the --end that leaves it
    out; with that trim, no check fires and the MTVV falls to the ride's."""
    path = tmp_path / "picked_up.csv"
    ins.rate_logger(path, tones(70.0, 0.5, shock_at_s=68.0), rate_hz=500.0)
    got = _exposure(path)
    check, = got["record"]["checks"]
    end = float(check.split("--end ")[1].split()[0])
    assert "within 3 s of the end" in check and 65.0 < end < 67.5
    trimmed = _exposure(path, "--end", end)
    assert trimmed["record"]["checks"] == [] and trimmed["mtvv"] < 0.5 * got["mtvv"]


@pytest.fixture(scope="module")
def ride(tmp_path_factory) -> Path:
    """The default course as a logger (frame and seat pad) and a phone under the chair record it."""
    folder = tmp_path_factory.mktemp("ride")
    done = run_cli(["profile", "--export", "logger", folder / "logger.csv", "--export", "phone", folder / "phone.csv"])
    assert done.returncode == 0, done.stderr
    return folder


SEAT = "Seat X,Seat Y,Seat Z"


def _report(*args) -> tuple[dict, str]:
    page = Path(args[0]).with_suffix(".html")
    done = run_cli(["report", *map(str, args), "--out", page, "--json"])
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout), page.read_text(encoding="utf-8")


def test_a_report_without_a_day_gives_the_times_and_with_one_the_values(ride, tmp_path):
    """The seat pad alone (--placement seat), no --hours: no daily zone and no A(8), the times to each value shown;
    with --hours 0.9: A(8) = k a_w (0.9 / 8)^1/2 and the day's VDV against the action and limit values."""
    source = tmp_path / "pad.csv"
    source.write_bytes((ride / "logger.csv").read_bytes())
    common = ("--columns", SEAT, "--placement", "seat", "--current", "roho_high_profile", "--cushions",
              "roho_high_profile", "meridian_wave")
    data, page = _report(source, *common)
    day = data["measured"]["daily"]
    assert day["a8"] is None and day["vdv_day"] is None and data["measured"]["three"].get("health") is None
    assert all(r["health_zone"] is None for r in data["predicted"]["rows"])
    assert "no daily exposure time given" in page and "action value reached after [h], at this level" in page
    seat = _exposure(source, "--columns", SEAT)
    assert day["time_to_vdv_eav_h"] == pytest.approx(seat["time_to_vdv_eav_h"], rel=1e-9)
    data, page = _report(source, *common, "--hours", 0.9)
    day = data["measured"]["daily"]
    assert day["a8"] == pytest.approx(seat["a_w"] * np.sqrt(0.9 / 8), rel=1e-9)
    assert day["vdv_day"] == pytest.approx(seat["vdv"] * (0.9 * 3600 / seat["duration_s"]) ** 0.25, rel=1e-9)
    assert day["a8_standing"] == "below the action value" and day["vdv_standing"] == "at or above the action value"
    assert "0.9 h a day (--hours)" in page and "exposure points" in page


def test_the_sensors_place_is_said_and_a_seat_record_is_inverted_through_its_cushion(ride, tmp_path):
    """The phone alone: "assumed" at the frame, the hint naming --current (which report has). The logger's seat
    pad as the only record with --placement seat --current roho_high_profile: measured as the seat, and ROHO
    High's predicted seat a_w within 1 % of the seat pad's measured one."""
    phone = tmp_path / "phone.csv"
    phone.write_bytes((ride / "phone.csv").read_bytes())
    data, page = _report(phone, "--cushions", "roho_high_profile", "meridian_wave")
    assert data["settings"]["placement"] == "unknown" and "assumed" in page
    assert any("give --current CUSHION" in n for n in data["predicted"]["notes"])
    assert not any("--recorded-on" in n for n in data["predicted"]["notes"])
    pad = tmp_path / "pad.csv"
    pad.write_bytes((ride / "logger.csv").read_bytes())
    data, page = _report(pad, "--columns", SEAT, "--placement", "seat", "--current", "roho_high_profile",
                         "--cushions", "roho_high_profile", "meridian_wave")
    measured = data["measured"]["vertical"]["a_w"]
    roho, = [r for r in data["predicted"]["rows"] if r["cushion"] == "roho_high_profile"]
    assert data["measured"]["at"] == "seat" and roho["seat_a_w"] == pytest.approx(measured, rel=0.01)
    assert "seat (--placement seat)" in page
    refused = run_cli(["report", pad, "--columns", SEAT, "--placement", "seat", "--out", tmp_path / "x.html"])
    assert refused.returncode == 2 and "give --current CUSHION" in refused.stderr


def test_the_day_is_a_section_of_the_report(ride, tmp_path):
    """report --day FILE: the page's day is exposure --day's, part by part, and says so."""
    day = tmp_path / "day.yaml"
    day.write_text(f"parts:\n  - {{source: {ride / 'logger.csv'}, hours: 0.5, columns: '{SEAT}'}}\n"
                   f"  - {{source: {ride / 'logger.csv'}, hours: 1.5, columns: '{SEAT}', start: 20}}\n")
    done = run_cli(["exposure", "--day", day, "--json"])
    assert done.returncode == 0, done.stderr
    alone = json.loads(done.stdout)["day"]
    phone = tmp_path / "phone.csv"
    phone.write_bytes((ride / "phone.csv").read_bytes())
    data, page = _report(phone, "--current", "roho_high_profile", "--cushions", "roho_high_profile", "--day", day)
    got = data["day"]["figures"]
    assert got["a8"] == pytest.approx(alone["a8"], rel=1e-12) and got["vdv_day"] == pytest.approx(alone["vdv_day"],
                                                                                                 rel=1e-12)
    assert [p["hours"] for p in data["day"]["parts"]] == [0.5, 1.5] and 'id="day-parts"' in page


def test_a_sensor_picked_up_at_the_end_is_named_by_its_turn(tmp_path):
    """The logger's last 2 s with gravity along its x instead of its z (turned 90 deg: picked up): the reader says
    so with the --end that leaves it out; that trim reads without the warning."""
    path = tmp_path / "turned.csv"
    ins.rate_logger(path, ins.motion(70.0, seed=6), rate_hz=200.0)
    lines = path.read_text().splitlines()
    out = []
    for line in lines:
        cells = line.split(",")
        if line[:1].isdigit() and int(cells[0]) >= (70.0 - 2.5) * 200:
            cells[1], cells[3] = cells[3], cells[1]  # x <-> z: the sensor on its side
        out.append(",".join(cells))
    path.write_text("\n".join(out) + "\n")
    got = _exposure(path)
    turned, = [w for w in got["record"]["warnings"] if "turns" in w]
    end = float(turned.split("--end ")[1].split()[0])
    assert 66.0 < end < 67.6 and "picked up?" in turned
    assert not [w for w in _exposure(path, "--end", end - 0.5)["record"]["warnings"] if "turns" in w]
