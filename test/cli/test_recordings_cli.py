"""Every offline command on logger and phone files, against the same ride as a bag (profile --export)."""

from __future__ import annotations

import json
import subprocess

import pyarrow.parquet as pq
import pytest
import yaml

from harness import one_line_error, run_cli
from harness import VENV_BIN

EXE = VENV_BIN / "wc-vibration"
TRUTH = {"damping": 1300.0, "stiffness": 70000.0}
FRAME = "Frame X,Frame Y,Frame Z"
SEAT = "Seat X,Seat Y,Seat Z"


def run(*args, cwd=None) -> subprocess.CompletedProcess:
    return run_cli(args, cwd=cwd)


def ok(*args) -> subprocess.CompletedProcess:
    done = run(*args)
    assert done.returncode == 0, (done.stdout, done.stderr)
    return done




@pytest.fixture(scope="module")
def ride(tmp_path_factory):
    """One ride as a bag, a logger file (frame and seat pad, g, ms clock, tilted) and a phone file (frame)."""
    folder = tmp_path_factory.mktemp("ride")
    done = run("profile", "--out", folder / "ride", "--damping", TRUTH["damping"], "--stiffness", TRUTH["stiffness"],
               "--export", "logger", folder / "logger.csv", "--export", "phone", folder / "phone.csv")
    assert done.returncode == 0, done.stderr
    return folder


def exposure(*args) -> dict:
    return json.loads(ok("exposure", *args, "--json").stdout)


def test_exposure_of_logger_and_phone_files_equals_the_bag(ride):
    """`exposure` of the logger and phone exports equals the bag's figures (1e-6, and 1 % for the phone's jittered
    clock, filter and noise), and the notes say how each was read: time unit, g, resampling, the 20 deg tilt."""
    bag = exposure(ride / "ride", "--topic", "/wrc/frame_imu")
    logger = exposure(ride / "logger.csv", "--columns", FRAME)
    phone = exposure(ride / "phone.csv", "--forward", "y")
    for key in ("a_w", "vdv", "mtvv", "crest_factor"):
        assert logger[key] == pytest.approx(bag[key], rel=1e-6)  # no resampling: only the digits written differ
        assert phone[key] == pytest.approx(bag[key], rel=0.01)  # +-20 % clock, 200 Hz, its own filter and noise
    notes = " | ".join(phone["record"]["notes"])
    assert "in ns (since the epoch" in notes and "resampled" in notes and "jitter +-20 %" in notes
    assert "tilted 20." in notes  # the phone lies 18 deg rolled, 9 deg pitched: 20.1 deg off the vertical
    assert "in ms (from the header)" in " ".join(logger["record"]["notes"])
    assert "g (from the header)" in " ".join(logger["record"]["notes"])
    text = ok("exposure", ride / "phone.csv", "--forward", "y").stdout
    assert "resampled to 200." in text and "gravity estimated" in text


def test_exposure_refuses_to_pick_a_column_silently(ride):
    one_line_error(run("exposure", ride / "logger.csv"), "6 candidate columns and no unmistakable x/y/z triple",
                   "Frame X (g)")


def test_analyze_and_compare_on_text_files_equal_the_bag(ride):
    """`analyze` and `compare` of the logger and phone exports of a ride give the bag's figures (1e-6 and 1 %) and
    the same ranking."""
    def seat(*source) -> dict:
        rows = json.loads(ok("analyze", *source, "--point", "frame", "--cushion", "jay_j2_deep_contour", "--json").stdout)
        return rows[0]

    bag = seat(ride / "ride", "--topic", "/wrc/frame_imu")
    logger = seat(ride / "logger.csv", "--columns", FRAME)
    phone = seat(ride / "phone.csv", "--forward", "y")
    for key in ("seat_a_w", "seat_vdv", "head_a_w"):
        assert logger[key] == pytest.approx(bag[key], rel=1e-6)
        assert phone[key] == pytest.approx(bag[key], rel=0.01)
    ranked = [json.loads(ok("compare", *source, "--point", "frame", "--json").stdout) for source in
              ((ride / "ride", "--topic", "/wrc/frame_imu"), (ride / "logger.csv", "--columns", FRAME))]
    assert [r["cushion"] for r in ranked[0]] == [r["cushion"] for r in ranked[1]]
    for a, b in zip(*ranked):
        assert b["seat_vdv"] == pytest.approx(a["seat_vdv"], rel=1e-6)


def test_calibrate_from_one_logger_file_recovers_the_cushion(ride, tmp_path):
    """`calibrate` from one logger file holding frame and seat columns recovers the cushion with intervals holding
    the truth, equal to the bag's fit to 1e-4."""
    library = tmp_path / "lib.yaml"
    done = ok("calibrate", ride / "logger.csv", "--frame-columns", FRAME, "--seat-columns", SEAT, "--json",
              "--save", "from_logger", "--cushion-library", library)
    out = json.loads(done.stdout.split("\nsaved cushion")[0])
    for name, truth in TRUTH.items():
        low, high = out["ci95"][name]
        assert low <= truth <= high, (name, low, high)
    saved = yaml.safe_load(library.read_text())["presets"]["from_logger"]
    assert saved["provenance"]["source"].endswith("logger.csv [Frame X (g),Frame Y (g),Frame Z (g)] -> [Seat X (g),Seat Y (g),Seat Z (g)]")
    bag = json.loads(ok("calibrate", ride / "ride", "--frame-topic", "/wrc/frame_imu", "--seat-topic", "/wrc/seat_imu",
                        "--json").stdout)
    for name in TRUTH:
        assert out["fitted"][name] == pytest.approx(bag["fitted"][name], rel=1e-4)
    one_line_error(run("calibrate", ride / "logger.csv", "--frame-topic", "/x", "--seat-topic", "/y"),
                   "a text file needs --frame-columns and --seat-columns")


def test_a_study_of_text_files_equals_the_same_bags(ride, tmp_path):
    """A study of the same ride as bag, logger CSV and phone export: the logger's rows equal the bag's to 1e-6, the
    phone's within 1 %; a file missing a column fails its own cases only."""
    spec = tmp_path / "files.yaml"
    spec.write_text(yaml.safe_dump({"name": "files", "cushions": {"names": ["roho_high_profile", "comfort_mate_foam"]},
                                    "excitations": [
                                        {"name": "logged", "files": [str(ride / "logger.csv")], "columns": FRAME,
                                         "point": "frame"},
                                        {"name": "phoned", "files": [str(ride / "*.csv")], "columns": "x,y,z",
                                         "forward": "y", "point": "frame"},
                                        {"name": "bagged", "bags": [str(ride / "ride")], "topic": "/wrc/frame_imu",
                                         "input_type": "imu", "point": "frame"}],
                                    "metrics": ["seat_a_w", "seat_vdv"]}))
    done = run("study", spec, "--out", tmp_path / "out.parquet", "--workers", "0")
    # the glob matches logger.csv too, which has no x,y,z columns: its cases fail with the reason, the others run
    assert done.returncode == 1, done.stderr
    rows = pq.read_table(tmp_path / "out.parquet").to_pylist()
    failed = [r for r in rows if r["status"] != "ok"]
    assert len(failed) == 2 and all("logger.csv" in r["error"] and "no column 'x'" in r["error"] for r in failed)
    by = {(r["set"], r["cushion"]): r for r in rows if r["status"] == "ok"}
    for cushion in ("roho_high_profile", "comfort_mate_foam"):
        assert by[("logged", cushion)]["seat_vdv"] == pytest.approx(by[("bagged", cushion)]["seat_vdv"], rel=1e-6)
        assert by[("phoned", cushion)]["seat_vdv"] == pytest.approx(by[("bagged", cushion)]["seat_vdv"], rel=0.01)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"excitations": [{"files": [str(ride / "logger.csv")], "time_unit": "hours"}]}))
    one_line_error(run("study", bad, "--out", tmp_path / "never.parquet"), "bad.yaml: excitations[0]",
                   "time unit 'hours' unknown")
    assert not (tmp_path / "never.parquet").exists()


def test_bad_files_are_one_line_and_nothing_is_written(ride, tmp_path):
    """Malformed text exports (bad cells, unknown units, too few rows, ...) are one line, exit 2, and no output file
    is left."""
    lines = (ride / "logger.csv").read_text().splitlines()
    truncated = tmp_path / "truncated.csv"
    truncated.write_text("\n".join(lines[:5000] + [lines[5000][:20]] + lines[5001:6000]) + "\n")
    out = tmp_path / "analysis"
    one_line_error(run("analyze", truncated, "--columns", FRAME, "--out", out), str(truncated), "line 5001 has 2 fields, the header 7")
    assert not out.exists()
    swapped = tmp_path / "swapped.csv"
    swapped.write_text("\n".join(lines[:3000] + [lines[3001], lines[3000]] + lines[3002:6000]) + "\n")
    one_line_error(run("exposure", swapped, "--columns", FRAME), "line 3002, column 'Timestamp (ms)': the time goes "
                   "backwards")
    one_line_error(run("exposure", ride / "logger.csv", "--columns", "Frame X,Frame Y"),
                   "give one column (a vertical channel) or three")
    one_line_error(run("exposure", ride / "logger.csv", "--columns", FRAME, "--time-unit", "s"),
                   "in s the median interval 1 is 1 Hz, not an accelerometer", "--time-unit ms gives 1000 Hz")
    one_line_error(run("exposure", ride / "ride", "--columns", FRAME), "is a bag: name the topic with --topic")
    exists = run("profile", "--export", "logger", ride / "logger.csv")
    one_line_error(exists, "exists already")


def test_a_low_rate_phone_is_warned_with_the_band_it_loses(ride, tmp_path):
    lines = (ride / "phone.csv").read_text().splitlines()
    slow = tmp_path / "slow.csv"
    slow.write_text("\n".join(lines[:1] + lines[1::2]) + "\n")  # every other sample: ~100 Hz
    done = ok("exposure", slow, "--forward", "y")
    warnings = [line for line in done.stderr.splitlines() if line.startswith("wc-vibration: warning: ")]
    assert len(warnings) == 1 and "keeps content to ~40 Hz" in warnings[0] and "% low" in warnings[0]


def _interrupted(args: list, scratch_parent, name: str) -> subprocess.CompletedProcess:
    """Run the CLI, send Ctrl-C (SIGINT to its process group) once it is writing ``name``, and collect it."""
    import os
    import signal
    import time

    proc = subprocess.Popen([str(EXE), *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not any(p.name.startswith(f".{name}.partial-") for p in scratch_parent.iterdir()):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "it never started writing"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return subprocess.CompletedProcess(args, proc.returncode, out, err)


def test_ctrl_c_is_one_line_exit_130_and_leaves_nothing(tmp_path):
    """SIGINT during a long text-file command is one line, exit 130, and leaves neither the output nor a partial
    file."""
    long_ride = run("profile", "--out", tmp_path / "long", "--speed", "0.2")  # 5 minutes at 1 kHz
    assert long_ride.returncode == 0, long_ride.stderr
    for args, name in ((["analyze", tmp_path / "long", "--topic", "/wrc/ground_accel", "--cushion", "all", "--out",
                         tmp_path / "analysis"], "analysis"),
                       (["profile", "--out", tmp_path / "again", "--speed", "0.05"], "again")):
        done = _interrupted(args, tmp_path, name)
        assert done.returncode == 130, (done.returncode, done.stderr)
        assert done.stderr.strip().splitlines() == ["wc-vibration: interrupted (nothing half-written is left behind)"]
        assert not (tmp_path / name).exists()
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(f".{name}.partial-")]
