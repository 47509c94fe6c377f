"""A calibration that knows the person: the occupant stated is the occupant fitted with, the adequacy of the model
is tested against noise estimated from the records alone, and a held-out part of the ride is predicted."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from harness import run_cli
from wc_vibration.core import cushions, occupants, profiles
from wc_vibration.core.config import load_yaml
from wc_vibration.core.fit_checks import local_noise
from wc_vibration.offline import course_files as export

COLUMNS = ("--frame-columns", "Frame X,Frame Y,Frame Z", "--seat-columns", "Seat X,Seat Y,Seat Z")
ROHO = cushions.get("roho_high_profile")
C5 = load_yaml("model.yaml")["damping"]["c5"]


@pytest.fixture(scope="module")
def pads(tmp_path_factory) -> dict[str, Path]:
    """The default ride on ROHO High as a logger records frame and seat pad, under three bodies: the paper's, a
    100 kg occupant (the documented scaling rule) and the paper's with seat-pelvis damping c5 x 1.5."""
    folder = tmp_path_factory.mktemp("pads")
    profile = profiles.generate(profiles.load_course(profiles.default_course_path()))
    bodies = {"paper": None, "heavy": occupants.occupant(body_mass_kg=100).overrides(), "c5": {"c5": 1.5 * C5}}
    out = {}
    for name, body in bodies.items():
        out[name] = folder / f"{name}.csv"
        export.write_logger(profile, out[name], ROHO, body)
    return out


def _calibrate(path: Path, *args) -> dict:
    done = run_cli(["calibrate", path, *COLUMNS, *map(str, args), "--json"])
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _holds(fit: dict, name: str, value: float) -> bool:
    low, high = fit["ci95"][name]
    return low <= value <= high


def test_the_stated_occupant_is_fitted_with(pads):
    told = _calibrate(pads["heavy"], "--occupant-mass", 100)
    assert _holds(told, "damping", 834.0) and _holds(told, "stiffness", 94220.0)
    assert told["model_adequate"] and told["occupant"]["body_mass_kg"] == pytest.approx(100.0)
    untold = _calibrate(pads["heavy"])  # the paper's body assumed: the person is taken for the cushion ...
    assert not _holds(untold, "damping", 834.0) and not _holds(untold, "stiffness", 94220.0)
    assert untold["fitted"]["damping"] < 0.85 * 834.0
    assert untold["model_adequate"] is False  # ... and the adequacy test says so
    assert untold["adequacy"]["statistic"] > untold["adequacy"]["limit"]


def test_a_body_the_model_lacks_is_found_out_and_fitted(pads):
    plain = _calibrate(pads["c5"])
    assert plain["model_adequate"] is False and plain["adequacy"]["statistic"] > 10
    assert "c5,k5" in plain["adequacy"]["reason"] and "not told apart" in plain["adequacy"]["reason"]
    body = _calibrate(pads["c5"], "--fit", "damping,stiffness,c5,k5")
    assert body["model_adequate"] is True
    for name, value in (("damping", 834.0), ("stiffness", 94220.0), ("c5", 1.5 * C5)):
        assert _holds(body, name, value), (name, body["ci95"][name])
    text = run_cli(["calibrate", pads["c5"], *COLUMNS]).stdout
    assert "model adequate: no" in text and "not the cushion's" in text


def test_the_paper_body_is_adequate_and_predicts_the_held_out_ride(pads):
    fit = _calibrate(pads["paper"])
    assert fit["model_adequate"] is True and 0.9 < fit["adequacy"]["statistic"] <= fit["adequacy"]["limit"]
    held = fit["held_out"]
    assert held["fit_s"] == pytest.approx(0.7 * 60, abs=1.0) and held["held_out_s"] == pytest.approx(18, abs=1.0)
    for key in ("seat_a_w", "seat_vdv"):
        assert abs(held[key]["error_percent"]) < 1.0
    text = run_cli(["calibrate", pads["paper"], *COLUMNS]).stdout
    assert "occupant assumed: the paper's" in text and "held-out check: fitted on the first 42 s" in text


def test_local_noise_is_the_noise_of_a_known_system():
    """y = H x + e through a resonant H (a 2nd-order filter), e white of known variance: the local estimate at the
    bins is sigma^2 sum w^2 / fs^2 (the DFT of white noise), within its scatter (about 3 % per record: three
    records averaged), whatever H is."""
    fs, n, sigma = 500.0, 30000, 0.2
    b, a = scipy.signal.iirpeak(3.5, 2.0, fs)
    window = scipy.signal.windows.tukey(n, 2 * 2.0 * fs / n)  # 2 s at each end, as record_spectra tapers
    f = np.fft.rfftfreq(n, 1 / fs)
    bins = np.flatnonzero((f > 0.5) & (f < 20))
    ratios = []
    for seed in (7, 8, 9):
        rng = np.random.default_rng(seed)
        x = rng.normal(size=n)
        y = scipy.signal.lfilter(b, a, x) + rng.normal(0.0, sigma, n)
        X, Y = np.fft.rfft(x * window) / fs, np.fft.rfft(y * window) / fs
        ratios.append(np.mean(local_noise(X, Y, bins)) / (sigma ** 2 * np.sum(window ** 2) / fs ** 2))
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.06), ratios


def test_the_page_names_the_occupant_and_refuses_an_inadequate_calibration(pads, tmp_path):
    done = run_cli(["report", pads["heavy"], *COLUMNS, "--current", "roho_high_profile", "--occupant-mass", "100",
                    "--out", tmp_path / "heavy.html", "--json"])
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    pad = data["seat_pad"]
    assert pad["model_adequate"] is True and "100 kg" in pad["occupant"]
    assert 830 < pad["damping"] < 838 and pad["measured_peak"]["f_res_hz"] > 0
    roho, = [r for r in data["predicted"]["rows"] if r["cushion"] == "roho_high_profile"]
    assert roho["label"] == "ROHO High Profile, calibrated to this seat pad"  # its row, not a second one
    page = (tmp_path / "heavy.html").read_text(encoding="utf-8")
    assert "the measured curve's: f_res" in page and "an occupant of 100 kg" in page and "Held-out check" in page
    done = run_cli(["report", pads["c5"], *COLUMNS, "--current", "roho_high_profile", "--out", tmp_path / "c5.html",
                    "--json"])
    data = json.loads(done.stdout)
    assert data["seat_pad"]["model_adequate"] is False
    roho, = [r for r in data["predicted"]["rows"] if r["cushion"] == "roho_high_profile"]
    assert "calibrated" not in roho["label"]
    assert 'id="not-adequate"' in (tmp_path / "c5.html").read_text(encoding="utf-8")
