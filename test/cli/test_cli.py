"""The wc-vibration command line, run as a user runs it (the venv's console script)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from wc_vibration.core import cushions
from wc_vibration.core.config import load_yaml

EXE = Path(sys.executable).with_name("wc-vibration")
REFERENCE = load_yaml("reference.yaml")


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(EXE), *args], capture_output=True, text=True, timeout=120)


def test_transmissibility_all_json_matches_table4():
    result = run("transmissibility", "--cushion", "all", "--json")
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)
    assert [r["cushion"] for r in rows] == cushions.preset_names()
    for row in rows:
        expected = REFERENCE["table4_simulated"][row["cushion"]]
        assert abs(row["f_res_hz"] - expected["f_res_hz"]) <= REFERENCE["tolerance"]["f_res_hz"]
        assert abs(row["t_peak"] - expected["t_peak"]) <= REFERENCE["tolerance"]["t_peak"]
        assert row["group"] == REFERENCE["table3_groups"][row["cushion"]]
        preset = cushions.get(row["cushion"])
        assert (row["damping"], row["stiffness"], row["mass"]) == (preset.damping, preset.stiffness, preset.mass)


def test_custom_cushion_and_csv_and_plot(tmp_path):
    csv_path, png_path = tmp_path / "t.csv", tmp_path / "t.png"
    result = run("transmissibility", "--damping", "397", "--stiffness", "76010", "--json",
                 "--csv", str(csv_path), "--plot", str(png_path), "--df", "0.05")
    assert result.returncode == 0, result.stderr
    (row,) = json.loads(result.stdout)
    assert row["cushion"] == "custom" and row["mass"] == 1.5
    # Same c4/k4 as Meridian Wave, so the same figures.
    assert row["f_res_hz"] == pytest.approx(REFERENCE["table4_simulated"]["meridian_wave"]["f_res_hz"], abs=0.1)
    with csv_path.open() as stream:
        table = list(csv.reader(stream))
    assert table[0] == ["frequency_hz", "custom"]
    assert float(table[1][0]) == pytest.approx(0.1) and float(table[-1][0]) == pytest.approx(20.0)
    assert max(float(r[1]) for r in table[1:]) == pytest.approx(row["t_peak"], abs=2e-3)
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png_path.stat().st_size > 20000


def test_text_table_lists_every_cushion():
    result = run("transmissibility")
    assert result.returncode == 0, result.stderr
    for cushion in cushions.presets().values():
        assert cushion.label in result.stdout


def test_modes_of_a_custom_or_library_cushion(tmp_path):
    from wc_vibration.core.frequency import undamped_modes

    base = cushions.get(cushions.default_preset())
    custom = json.loads(run("modes", "--damping", "1300", "--stiffness", "70000", "--json").stdout)
    expected = undamped_modes(base.parameters({"c4": 1300.0, "k4": 70000.0}))
    assert [m["frequency_hz"] for m in custom["undamped"]] == pytest.approx([m.frequency_hz for m in expected])
    library = tmp_path / "lib.yaml"
    library.write_text("presets:\n  mine: {label: Mine, damping: 1300.0, stiffness: 70000.0, mass: %r}\n" % base.mass)
    mine = json.loads(run("modes", "--cushion", "mine", "--cushion-library", library, "--json").stdout)
    assert mine["undamped"] == custom["undamped"] and mine["cushion"] == "mine"
    both = json.loads(run("cushions", "--json").stdout)
    ranked = json.loads(run("compare", "--cushions", "all", "mine", "--cushion-library", library, "--json").stdout)
    assert sorted(r["cushion"] for r in ranked) == sorted([c["cushion"] for c in both] + ["mine"])


def test_modes_json():
    result = run("modes", "--cushion", "comfort_mate_foam", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert len(data["undamped"]) == 8
    assert set(data["undamped"][0]["shape"]) == {"front_tire", "rear_tire", "frame", "seat", "lower_torso",
                                                 "viscera", "upper_torso", "head_neck"}
    # 16 eigenvalues: complex pairs count twice, real (overdamped) poles once.
    assert sum(1 if p["overdamped"] else 2 for p in data["poles"]) == 16
    for pole in data["poles"]:
        assert 0 < pole["damping_ratio"] <= 1 and pole["frequency_hz"] >= pole["damped_frequency_hz"]


def test_cushions_listing():
    result = run("cushions", "--json")
    assert result.returncode == 0
    rows = json.loads(result.stdout)
    assert [r["cushion"] for r in rows] == cushions.preset_names()
    assert {r["cushion"]: r["group"] for r in rows} == REFERENCE["table3_groups"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["transmissibility", "--cushion", "gel"], "unknown cushion 'gel'; valid: jay_j2_deep_contour"),
        (["transmissibility", "--damping", "0", "--stiffness", "5e4"], "--damping: '0' must be a finite number > 0"),
        (["transmissibility", "--stiffness", "-1"], "--stiffness: '-1' must be a finite number > 0"),
        (["transmissibility", "--mass", "nan"], "--mass: 'nan' must be a finite number > 0"),
        (["transmissibility", "--fmin", "5", "--fmax", "2"], "--fmin 5 must be below --fmax 2"),
        (["transmissibility", "--fmin", "5", "--fmax", "5"], "--fmin 5 must be below --fmax 5"),
        (["transmissibility", "--df", "50"], "--df 50 is wider than the band"),
        (["transmissibility", "--damping", "500"], "needs both --damping and --stiffness"),
        (["transmissibility", "--cushion", "all", "--mass", "2"], "not to --cushion all"),
        (["transmissibility", "--cushion", "meridian_wave", "--stiffness", "1e12"], "k4 = 1e+12 N/m exceeds the bound"),
        (["modes", "--cushion", "nope"], "unknown cushion 'nope'"),
        (["transmissibility", "--plot", "/dev/null/x.png"], "/dev/null: cannot make the output's folder"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        ([], "the following arguments are required: command"),
    ],
)
def test_error_paths_are_one_line_exit_2(args, message):
    result = run(*args)
    assert result.returncode == 2
    assert result.stdout == "" or "error" not in result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert message in lines[0] and "Traceback" not in result.stderr


def test_tables_show_both_the_id_and_the_label():
    for args in (("cushions",), ("transmissibility",)):
        result = run(*args)
        assert result.returncode == 0, result.stderr
        header, *lines = result.stdout.splitlines()
        assert header.split()[:2] == ["cushion", "label"]
        for preset in cushions.presets().values():
            assert any(line.startswith(preset.name) and preset.label in line for line in lines), (args, preset.name)


def test_an_output_makes_its_folder_and_one_that_cannot_be_made_is_named(tmp_path):
    """``profile --out out/ride`` from a folder without out/ (the README's tour run from anywhere, as
    ``ros2 bag record -o`` does) and ``--plot a/b/x.png`` make their folders; a file in the way of the folder is
    one line naming that folder, not the hidden partial file, and leaves nothing behind."""
    from harness import one_line_error, run_cli

    from wc_vibration.bags import topics

    done = run_cli(["profile", "--out", "out/ride"], cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "/wrc/ground_accel" in topics(tmp_path / "out" / "ride")
    done = run_cli(["transmissibility", "--cushion", "meridian_wave", "--plot", tmp_path / "a" / "b" / "x.png"])
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "a" / "b" / "x.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (tmp_path / "file").write_text("in the way")
    for args in (["profile", "--out", tmp_path / "file" / "ride"],
                 ["transmissibility", "--cushion", "meridian_wave", "--plot", tmp_path / "file" / "x.png"]):
        line = one_line_error(run_cli(args), f"{tmp_path / 'file'}: cannot make the output's folder")
        assert "partial" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "file", "out"]
