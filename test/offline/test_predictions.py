"""Predicted cushion figures: intervals over both cushion sets and the occupant, rank groups, changes only outside
the intervals, and no ranking outside the band the model was validated in."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness import instruments
from harness import run_cli
from wc_vibration.core import weighting as wt
from wc_vibration.offline import predictions
from wc_vibration.recordings import Record


@pytest.fixture(scope="module")
def phone(tmp_path_factory) -> Path:
    """The tour's phone ride: the default course under the chair, exported as a phone would."""
    folder = tmp_path_factory.mktemp("phone")
    done = run_cli(["profile", "--export", "phone", folder / "phone.csv"])
    assert done.returncode == 0, done.stderr
    return folder / "phone.csv"


def _compare(*args) -> list[dict]:
    done = run_cli(["compare", *map(str, args), "--json"])
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_interval_spans_both_sets_and_the_occupant(phone):
    """The interval of each cushion is the lowest and highest nominal seat VDV of the six runs it spans (either
    set x 72, 80 and 88 kg: 80 kg +- 10 %), each run on its own; ranks 3-5 of Table 2's order share a group."""
    through = ("--recorded-on", "roho_high_profile")
    rows = _compare(phone, *through, "--occupant-mass", 80)
    runs = [{r["cushion"]: r["seat_vdv"] for r in _compare(phone, *through, "--occupant-mass", kg, "--cushion-set", s)}
            for s in ("simulation", "measured") for kg in (72, 80, 88)]
    for row in rows:
        values = [run[row["cushion"]] for run in runs]
        assert row["seat_vdv_ci"] == pytest.approx([min(values), max(values)], rel=1e-9)
        assert row["seat_vdv_ci"][0] <= row["seat_vdv"] <= row["seat_vdv_ci"][1]
        assert row["cushion_set"] == "simulation" and not row["outside_validated_band"]
    # the same intervals whichever set the nominal figures come from
    measured = {r["cushion"]: r for r in _compare(phone, *through, "--occupant-mass", 80, "--cushion-set", "measured")}
    for row in rows:
        assert measured[row["cushion"]]["seat_vdv_ci"] == pytest.approx(row["seat_vdv_ci"], rel=1e-12)
    # ranks 3-5 by Table 2 (0.1-0.2 % apart) are one group: their intervals overlap
    third, fourth, fifth = rows[2:5]
    assert third["rank_group"] == fourth["rank_group"] == fifth["rank_group"]
    for a, b in zip(rows, rows[1:]):
        assert a["seat_vdv"] <= b["seat_vdv"] and a["rank_group"] <= b["rank_group"]
    band = rows[0]["band"]
    assert band["above_fraction"] < band["max_outside_fraction"]


def test_a_ride_outside_the_validated_band_is_not_ranked(tmp_path):
    """A 2 kHz logger in a car (engine and road, 15-300 Hz): most of its weighted power is above 20 Hz; no rank,
    no group, and the reason is printed."""
    path = tmp_path / "car.csv"
    instruments.rate_logger(path, instruments.motion(70.0, seed=5, vertical_rms=1.0, band_hz=(15.0, 300.0)))
    rows = _compare(path, "--point", "frame")
    assert rows[0]["band"]["above_fraction"] > 0.5 and rows[0]["band"]["outside_validated_band"]
    for row in rows:
        assert row["outside_validated_band"] and row["rank"] is None and row["rank_group"] is None
    text = run_cli(["compare", path, "--point", "frame"]).stdout
    assert "outside the model's validated band" in text and "not ranked" in text


def test_band_shares_against_the_weighting_of_two_tones():
    """5 Hz and 40 Hz tones of known amplitude: the share above 20 Hz is (a2 W(40))^2 / sum (a W(f))^2."""
    fs, seconds = 1000.0, 64.0
    t = np.arange(int(fs * seconds)) / fs
    a1, a2 = 1.0, 2.0
    x = a1 * np.sin(2 * np.pi * 5.0 * t) + a2 * np.sin(2 * np.pi * 40.0 * t)
    record = Record(np.round(t * 1e9).astype(np.int64), x, source="tones")
    shares = predictions.band_shares(record, predictions.validated_band())
    w5, w40 = wt.factor("wk", np.array([5.0, 40.0]))
    want = (a2 * w40) ** 2 / ((a1 * w5) ** 2 + (a2 * w40) ** 2)
    assert shares["above_fraction"] == pytest.approx(want, rel=0.01)
    assert shares["below_fraction"] < 1e-3


def test_groups_and_changes_follow_the_intervals():
    rows = [{"cushion": "a", "seat_vdv": 1.0, "seat_a_w": 0.1, "seat_vdv_ci": [0.9, 1.1], "outside_validated_band": False},
            {"cushion": "b", "seat_vdv": 1.05, "seat_a_w": 0.1, "seat_vdv_ci": [1.0, 1.3], "outside_validated_band": False},
            {"cushion": "c", "seat_vdv": 1.2, "seat_a_w": 0.12, "seat_vdv_ci": [1.15, 1.25], "outside_validated_band": False},
            {"cushion": "d", "seat_vdv": 2.0, "seat_a_w": 0.2, "seat_vdv_ci": [1.9, 2.1], "outside_validated_band": False}]
    predictions._rank(rows, outside=False)
    # b overlaps a (group 1); c overlaps b but not a, the group's first: it opens group 2; d is apart
    assert [r["rank_group"] for r in rows] == [1, 1, 2, 3]
    predictions._changes(rows, "a")
    assert rows[1]["vdv_change_percent"] is None and "not distinguishable" in rows[1]["change_note"]
    assert rows[2]["vdv_change_percent"] == pytest.approx(20.0) and rows[3]["vdv_change_percent"] == pytest.approx(100.0)
    predictions._rank(rows, outside=True)
    assert all(r["rank"] is None and r["rank_group"] is None for r in rows)


def test_the_report_gives_every_cushion_its_interval_and_group(phone, tmp_path):
    page = tmp_path / "r.html"
    done = run_cli(["report", phone, "--current", "roho_high_profile", "--occupant-mass", "80", "--out", page, "--json"])
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    rows = data["predicted"]["rows"]
    assert all(len(r["seat_vdv_ci"]) == 2 and r["rank_group"] is not None for r in rows)
    assert rows[2]["rank_group"] == rows[3]["rank_group"] == rows[4]["rank_group"]
    assert any("interval" in line for line in data["predicted"]["described"])
    current = next(r for r in rows if r["cushion"] == "roho_high_profile")
    for row in rows:
        inside = predictions.overlap(row["seat_vdv_ci"], current["seat_vdv_ci"])
        assert (row["vdv_change_percent"] is None) == (inside or row is current)
    text = page.read_text(encoding="utf-8")
    assert "Table 4 simulated · measured" in text and "3.37/1.18" in text  # ROHO High's measured pair beside it


@pytest.mark.parametrize("kg", [40, 80, 200])
def test_the_recorded_on_cushion_gives_back_the_measured_frame(tmp_path, kg):
    """A phone under the chair of an occupant of ``kg``, inverted through the cushion it was recorded on for that
    occupant: re-driven at the ground, that cushion's frame a_w is the measured one within 0.5 %."""
    path = tmp_path / "phone.csv"
    assert run_cli(["profile", "--export", "phone", path, "--occupant-mass", kg]).returncode == 0
    done = run_cli(["report", path, "--current", "roho_high_profile", "--cushions", "roho_high_profile",
                    "--occupant-mass", kg, "--json"])
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    measured = data["measured"]["vertical"]["a_w"]
    row, = [r for r in data["predicted"]["rows"] if r["cushion"] == "roho_high_profile"]
    assert row["base_a_w"] == pytest.approx(measured, rel=0.005)
