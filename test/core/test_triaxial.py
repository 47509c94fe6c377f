"""ISO 2631-1 on three axes: closed forms per axis and for the totals, every position's factors, and the same
figures from a bag's Imu topic and from a text file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from harness import run_cli
from wc_vibration.core import triaxial
from wc_vibration.core import weighting as wt
from wc_vibration.core.config import load_yaml

FS, T = 1000.0, 120.0
CONFIG = load_yaml("iso2631.yaml")


TAPER_S = 10.0  # a sine faded in and out over 10 s: no start transient for the weighting to answer


def taper() -> np.ndarray:
    t = np.arange(int(FS * T)) / FS
    return np.clip(np.minimum(t, T - t) / TAPER_S, 0, 1) ** 2 * (3 - 2 * np.clip(np.minimum(t, T - t) / TAPER_S, 0, 1))


def sines(amplitudes, freqs) -> np.ndarray:
    t = np.arange(int(FS * T)) / FS
    return np.column_stack([a * np.sin(2 * np.pi * f * t) * taper() for a, f in zip(amplitudes, freqs)])


W2, W4 = float(np.mean(taper() ** 2)), float(np.mean(taper() ** 4))  # the taper's mean square and fourth power


def test_the_factors_of_every_position_are_the_standards():
    expected = {  # ISO 2631-1:1997 7.2.3 (health, seat) and 8.2.2 (comfort), as in the field notes
        "seat": {"x": ("wd", 1.4, 1.0), "y": ("wd", 1.4, 1.0), "z": ("wk", 1.0, 1.0)},
        "back": {"x": ("wc", None, 0.8), "y": ("wd", None, 0.5), "z": ("wd", None, 0.4)},
        "feet": {"x": ("wk", None, 0.25), "y": ("wk", None, 0.25), "z": ("wk", None, 0.4)},
    }
    for position, axes in expected.items():
        got = triaxial.factors(position)
        assert {a: (f.weighting, f.k_health, f.k_comfort) for a, f in got.items()} == axes
    # Wc: f3 = f4 = 8 Hz, Q4 = 0.63, the band limits of the others: |Wc| at 8 Hz against the closed form
    w = wt.get("wc")
    assert (w.f3, w.f4, w.q4, w.f5) == (8.0, 8.0, 0.63, None)
    s = 2j * np.pi * 8.0
    w1, w2, w4 = 2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 8.0
    closed = abs(1 / (1 + w1 / (s / math.sqrt(2)) + (w1 / s) ** 2) / (1 + s / (w2 / math.sqrt(2)) + (s / w2) ** 2)
                 * (1 + s / w4) / (1 + s / (0.63 * w4) + (s / w4) ** 2))
    assert wt.factor("wc", np.array([8.0]))[0] == pytest.approx(closed, rel=1e-12)


@pytest.mark.parametrize("position", ["seat", "back", "feet"])
def test_sines_on_each_axis_give_the_closed_forms(position):
    amplitudes, freqs = (0.9, 0.5, 1.2), (1.0, 2.5, 6.3)
    result = triaxial.exposure(sines(amplitudes, freqs), FS, position, daily_hours=8.0)
    f = triaxial.factors(position)
    k_aw, k_vdv = [], []
    for axis, a, freq in zip("xyz", amplitudes, freqs):
        gain = float(wt.factor(f[axis].weighting, np.array([freq]))[0])
        got = result["axes"][axis]
        a_w, vdv = a / math.sqrt(2) * gain * math.sqrt(W2), a * gain * (3 * T * W4 / 8) ** 0.25
        assert got["a_w"] == pytest.approx(a_w, rel=2e-3)
        assert got["vdv"] == pytest.approx(vdv, rel=5e-3)
        steady = a / math.sqrt(2) * gain  # the running r.m.s. between the fades (a 1 s window: ripple at 6.3 Hz)
        assert got["mtvv"] == pytest.approx(steady, rel=0.015)
        assert got["peak"] == pytest.approx(a * gain, rel=2e-3)
        k_aw.append(f[axis].k_comfort * a_w)
        k_vdv.append(f[axis].k_comfort * vdv)
    assert result["vector_sum"]["a_v"] == pytest.approx(math.sqrt(sum(v * v for v in k_aw)), rel=2e-3)
    assert result["vector_sum"]["vdv"] == pytest.approx(sum(v ** 4 for v in k_vdv) ** 0.25, rel=5e-3)
    if position == "seat":
        health = result["health"]
        scores = {a: f[a].k_health * result["axes"][a]["a_w"] for a in "xyz"}
        assert health["axis"] == max(scores, key=scores.get) == "x"  # 1.4 x 0.9/sqrt2 x Wd(1 Hz) beats z
        assert health["k_a_w"] == pytest.approx(scores["x"])
        assert health["k_vdv"] == pytest.approx(1.4 * result["axes"]["x"]["vdv"])
        assert health["comparable"] == ["z"]  # z's k a_w is above 0.66 of x's, y's is not
        both = result["vector_sum_health"]
        assert both["a_v"] == pytest.approx(math.sqrt(sum(v * v for v in scores.values())))
    else:
        assert "health" not in result


def test_one_dominant_axis_needs_no_vector_sum():
    result = triaxial.exposure(sines((0.05, 0.05, 1.0), (1.0, 1.0, 5.0)), FS, "seat", daily_hours=8.0)
    assert result["health"]["axis"] == "z" and result["health"]["comparable"] == []
    assert "vector_sum_health" not in result


def test_a_tri_axial_record_from_a_bag_and_from_a_text_file_give_the_same_figures(tmp_path):
    """A tri-axial IMU record read from a bag and from its text export gives the same per-axis and vector-sum ISO
    2631-1 figures."""
    made = run_cli(["profile", "--out", tmp_path / "ride", "--speed", "0.5", "--export", "logger",
                    tmp_path / "logger.csv"])
    assert made.returncode == 0, made.stderr

    def figures(*args) -> dict:
        done = run_cli(["exposure", *args, "--json"])
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    bag = figures(tmp_path / "ride", "--topic", "/wrc/seat_imu", "--hours", "8")
    text = figures(tmp_path / "logger.csv", "--columns", "Seat X,Seat Y,Seat Z", "--hours", "8")
    for axis in "xyz":
        for key in ("a_w", "vdv", "mtvv", "crest_factor", "peak"):
            assert text["axes"][axis][key] == pytest.approx(bag["axes"][axis][key], rel=1e-6), (axis, key)
    assert text["vector_sum"]["a_v"] == pytest.approx(bag["vector_sum"]["a_v"], rel=1e-6)
    assert text["health"]["axis"] == bag["health"]["axis"] == "z"
    assert text["health"]["zone"] == bag["health"]["zone"]
    # today's keys of the vertical channel stay
    assert text["a_w"] == pytest.approx(bag["a_w"], rel=1e-6) == text["axes"]["z"]["a_w"]
    plot = tmp_path / "tri.png"
    done = run_cli(["exposure", tmp_path / "logger.csv", "--columns", "Seat X,Seat Y,Seat Z", "--plot", plot, "--hours", "8"])
    assert done.returncode == 0 and plot.stat().st_size > 30_000 and "dominant axis z" in done.stdout
    back = figures(tmp_path / "logger.csv", "--columns", "Seat X,Seat Y,Seat Z", "--position", "back")
    assert back["health"] is None and back["axes"]["x"]["weighting"] == "wc"
