"""Figures a vibration scientist can defend, on the package's own rides: the input point follows the source,
``--recorded-on`` drives every cushion with the excitation the frame recording implies, the ISO 2631-1 rules
(the 60 s rule, zones only at the body's supports, the headline of the position) are applied alike everywhere.

The truth is the ground-driven figure of the same ride (``/wrc/ground_accel``, which every frame and seat topic
of the bag was computed from).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from harness import run_cli
from wc_vibration.core import cushions

CLI = [sys.executable, "-m", "wc_vibration.cli"]
RECORDED_ON = "roho_high_profile"  # the cushion profile's sensors ride on by default


def _run(*args, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return run_cli(args, cwd=cwd)


def _json(*args) -> list | dict:
    done = _run(*args, "--json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.fixture(scope="module")
def rides(tmp_path_factory) -> Path:
    """The default ride (60 s at 1 m/s, 1 kHz) as a bag and as a phone's export, and the same course at 2 m/s
    (30 s), all on ROHO High Profile."""
    folder = tmp_path_factory.mktemp("figures")
    for args in (["--out", folder / "ride", "--export", "phone", folder / "ride_phone.csv"],
                 ["--out", folder / "fast", "--speed", "2"]):
        done = _run("profile", *args)
        assert done.returncode == 0, done.stderr
    return folder


def _by_cushion(rows: list[dict], key: str = "seat_a_w") -> dict[str, float]:
    return {r["cushion"]: r[key] for r in rows}


def test_the_input_point_follows_the_source_and_says_why(rides):
    """A course's ground topic (frame_id 'ground') drives the tire contacts, a frame IMU and a phone file the
    frame, a displacement the ground; each command says which and why; --point overrides."""
    for topic, point in (("/wrc/ground_accel", "ground"), ("/wrc/frame_imu", "frame"),
                         ("/wrc/ground_displacement", "ground")):
        out = _run("compare", rides / "ride", "--topic", topic, "--cushions", RECORDED_ON)
        assert out.returncode == 0, out.stderr
        assert f"input at the {point} (by the source: " in out.stdout, (topic, out.stdout)
        row, = _json("compare", rides / "ride", "--topic", topic, "--cushions", RECORDED_ON)
        assert row["point"] == point
    phone = _run("compare", rides / "ride_phone.csv", "--cushions", RECORDED_ON)
    assert "input at the frame (by the source: an acceleration" in phone.stdout, phone.stdout
    assert "--recorded-on CUSHION" in phone.stdout  # the error every other cushion carries is said
    given = _run("compare", rides / "ride", "--topic", "/wrc/frame_imu", "--point", "ground", "--cushions",
                 RECORDED_ON)
    assert "input at the ground\n" in given.stdout
    row, = _json("analyze", rides / "ride", "--topic", "/wrc/frame_imu", "--cushion", RECORDED_ON)
    assert row["point"] == "frame" and row["measured_triaxial"]["note"]  # the seat base: no band, no zone
    assert "health" not in row["measured_triaxial"]


@pytest.mark.parametrize("ride", ["ride", "fast"])
def test_recorded_on_reproduces_the_ground_driven_truth_for_every_cushion(rides, ride):
    """Driven at the frame with the one recorded frame motion, the cushions other than the recorded one err
    (up to +14 % on the default ride); with --recorded-on every cushion is within 2 % of the truth."""
    truth = _by_cushion(_json("compare", rides / ride, "--topic", "/wrc/ground_accel"))
    framed = _by_cushion(_json("compare", rides / ride, "--topic", "/wrc/frame_imu"))
    rows = _json("compare", rides / ride, "--topic", "/wrc/frame_imu", "--recorded-on", RECORDED_ON)
    inferred = _by_cushion(rows)
    assert set(truth) == set(inferred) == set(cushions.presets())
    errors = {c: inferred[c] / truth[c] - 1 for c in truth}
    assert max(abs(e) for e in errors.values()) < 0.02, errors
    assert max(abs(framed[c] / truth[c] - 1) for c in truth) > 0.05  # what --recorded-on is for
    assert {r["point"] for r in rows} == {"ground"} and {r["recorded_on"] for r in rows} == {RECORDED_ON}
    assert any("|Z3/Z0| of the recorded-on cushion" in line for line in rows[0]["drive_notes"])
    vdv_truth = _by_cushion(_json("compare", rides / ride, "--topic", "/wrc/ground_accel"), "seat_vdv")
    assert [r["cushion"] for r in rows] == sorted(vdv_truth, key=vdv_truth.get)  # the ranking of the truth


def test_recorded_on_needs_a_frame_acceleration(rides):
    """--recorded-on refuses a source that drives the ground (it inverts the frame's response) and an unknown
    cushion, in one line each."""
    done = _run("compare", rides / "ride", "--topic", "/wrc/ground_accel", "--recorded-on", RECORDED_ON)
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "takes an acceleration recorded on the frame; this source drives the ground" in done.stderr
    done = _run("compare", rides / "ride", "--topic", "/wrc/frame_imu", "--recorded-on", "nope")
    assert done.returncode == 2 and "unknown cushion 'nope'" in done.stderr


def test_the_60_s_rule_is_one_rule_in_every_command_and_the_study(rides, tmp_path):
    """A 30 s ride gets figures and no band or zone in exposure, compare, analyze and a study's rows; the
    phone's export of the 60 s ride (59.998 s at its median rate) is a minute to within a sample."""
    seat = _json("exposure", rides / "fast", "--topic", "/wrc/seat_imu")
    assert seat["a_w"] > 0 and seat["comfort"] is None and seat["health_zone"] is None
    row, = _json("compare", rides / "fast", "--topic", "/wrc/ground_accel", "--cushions", RECORDED_ON)
    assert row["comfort"] is None and row["health_zone"] is None and "shorter than the 60 s" in row["assessment_note"]
    text = _run("compare", rides / "fast", "--topic", "/wrc/ground_accel", "--cushions", RECORDED_ON).stdout
    assert "caution zone" not in text and "n/a: a record of 30.0 s" in text
    row, = _json("analyze", rides / "fast", "--topic", "/wrc/ground_accel", "--cushion", RECORDED_ON)
    assert row["seat_a_w"] > 0 and row["health_zone"] is None and row["seat_comfort"] is None
    study = tmp_path / "fast.yaml"
    study.write_text(yaml.safe_dump({"name": "fast", "cushions": {"names": [RECORDED_ON]},
                                     "excitations": [{"name": "fast", "bags": [str(rides / "fast")],
                                                      "topic": "/wrc/ground_accel", "input_type": "accel"}],
                                     "metrics": ["seat_a_w", "health_zone", "comfort"]}), encoding="utf-8")
    done = _run("study", study, "--out", tmp_path / "r.parquet", "--workers", "0")
    assert done.returncode == 0, done.stderr
    from wc_vibration.offline import results

    row, = results.read(tmp_path / "r.parquet").to_pylist()
    assert row["seat_a_w"] > 0 and row["health_zone"] is None and row["comfort"] is None and row["point"] == "ground"
    phone = _json("exposure", rides / "ride_phone.csv", "--hours", "8")
    assert 59.99 < phone["duration_s"] < 60.0 and phone["comfort"] and phone["health_zone"]


def test_the_headline_follows_the_position(rides):
    """exposure --position back weights the vertical Wd with k 0.4 and gives no Annex B zone; the feet Wk with
    k 0.4; the seat Wk, k 1, and its zone."""
    seat = _json("exposure", rides / "ride", "--topic", "/wrc/seat_imu", "--hours", "8")
    back = _json("exposure", rides / "ride", "--topic", "/wrc/seat_imu", "--position", "back", "--hours", "8")
    feet = _json("exposure", rides / "ride", "--topic", "/wrc/seat_imu", "--position", "feet", "--hours", "8")
    assert (seat["weighting"], seat["k"], back["weighting"], back["k"], feet["weighting"], feet["k"]) == \
        ("wk", 1.0, "wd", 0.4, "wk", 0.4)
    assert seat["health_zone"]["zone"] and back["health_zone"] is None and feet["health_zone"] is None
    assert "seat surface only" in back["notes"]["health_zone"]
    assert back["a_w"] != seat["a_w"] and feet["a_w"] == pytest.approx(seat["a_w"], rel=1e-12)
    assert feet["k_a_w"] == pytest.approx(0.4 * seat["a_w"], rel=1e-12)
    assert back["axes"]["z"]["a_w"] == pytest.approx(back["a_w"], rel=1e-9)  # the headline is the block's z
    text = _run("exposure", rides / "ride", "--topic", "/wrc/seat_imu", "--position", "back").stdout
    head = text.split("three axes at the")[0]
    assert "weighting WD, k 0.4 (back)" in head and "caution zone" not in head
