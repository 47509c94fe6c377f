"""Files as people have them: every app's and instrument's export read as it comes (or with the one option its
error names), its figures equal to a plain CSV of the same samples, and the known motion recovered from
rotated, linear and clipped readings. The files are written as each app or instrument writes them
(test/harness/instruments.py)."""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from harness import instruments as ins
from harness import run_cli
from wc_vibration import recordings
from wc_vibration.core import exposure as ex
from wc_vibration.core.errors import InputError
from wc_vibration.core import triaxial
from wc_vibration.core import weighting as wt
from wc_vibration.recordings import RecordError, Spec


@pytest.fixture(scope="module")
def motion() -> ins.Motion:
    return ins.motion(30.0)


def _run(args, cwd):
    done = run_cli(args, cwd)
    return done.returncode, done.stdout, done.stderr


def read(path, **options) -> recordings.Record:
    return recordings.read(Spec(path=str(path), **options))


def figures(record: recordings.Record) -> dict[str, float]:
    """Wk a_w and VDV of the vertical and the a_v of the three axes at the seat."""
    fs = record.rate_hz
    e = ex.metrics(wt.apply_exact("wk", record.values - record.values.mean(), fs), fs, "wk")
    out = {"a_w": e.a_w, "vdv": e.vdv}
    if record.axes is not None:
        three = triaxial.assess(triaxial.weighted_axes(record.axes, fs, "seat", record.pieces()), fs, "seat", 8.0)
        out["a_v"] = three["vector_sum"]["a_v"]
    return out


def truth(m: ins.Motion, record: recordings.Record) -> dict[str, float]:
    """The figures of the motion's own vertical at the record's rate (no sensor, no gravity, no tilt)."""
    fs = record.rate_hz
    t = np.arange(record.values.size) / fs
    z = m.at(t)[:, 2]
    e = ex.metrics(wt.apply_exact("wk", z - z.mean(), fs), fs, "wk")
    return {"a_w": e.a_w, "vdv": e.vdv}


WRITERS = {
    "sensor_logger_folder": (lambda p, m: ins.sensor_logger(p, m)["TotalAcceleration"], "sl", {}),
    "sensor_logger_zip": (lambda p, m: ins.sensor_logger(p, m, as_zip=True)["TotalAcceleration"], "sl.zip", {}),
    "phyphox_comma": (lambda p, m: ins.phyphox(p, m, "comma"), "phyphox.zip", {}),
    "phyphox_tab": (lambda p, m: ins.phyphox(p, m, "tab"), "phyphox.zip", {}),
    "phyphox_semicolon": (lambda p, m: ins.phyphox(p, m, "semicolon"), "phyphox.zip", {}),
    "phyphox_new_per_sensor": (lambda p, m: ins.phyphox(p, m, header="new", per_sensor=True), "phyphox.zip", {}),
    "physics_toolbox": (ins.physics_toolbox, "Physics Toolbox.csv", {}),
    "metawear": (ins.metawear, "MetaWear_2022-08-05T15.26.13.153_Accelerometer.csv", {}),
    "shimmer": (ins.shimmer, "Shimmer_8A3B_Calibrated_SD.csv", {}),
    "xsens": (ins.xsens, "MT_0080005A_000.txt", {}),
    "rate_logger": (ins.rate_logger, "VIB3_0001.csv", {}),
    "labview_lvm": (ins.lvm, "ride.lvm", {}),
    "ni_tdms": (ins.tdms, "ride.tdms", {}),
    "wav": (ins.wav, "meter.wav", {"scale": "0.001", "accel_unit": "g"}),
    "phyphox_xlsx": (ins.phyphox_xlsx, "phyphox.xlsx", {}),
}


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_each_export_reads_as_it_comes_and_equals_a_plain_csv_of_its_samples(kind, motion, tmp_path):
    """Each file read with no option (WAV: its calibration factor, which its error names) gives the figures of
    a plain CSV of the same samples (1e-6) and the motion's own vertical within 1 %."""
    write, name, options = WRITERS[kind]
    written = write(tmp_path / name, motion)
    record = read(tmp_path / name, **options)
    plain = read(ins.plain_csv(tmp_path / "plain.csv", written))
    got, want = figures(record), figures(plain)
    for key in want:
        assert got[key] == pytest.approx(want[key], rel=1e-6), key
    assert record.rate_hz == pytest.approx(plain.rate_hz, rel=1e-9)
    known = truth(motion, record)
    # a 100 Hz clock that jitters is put on a grid by cubic interpolation, which loses 1-2 % of the 20-25 Hz
    # content (0.25 x the rate) that Wk still weights; every other clock holds the motion's a_w within 1 %
    coarse = record.rate_hz < 150 and any("resampled" in n for n in record.notes)
    assert got["a_w"] == pytest.approx(known["a_w"], rel=0.02 if coarse else 0.01)
    assert record.tilt_deg is not None  # aligned to gravity, not taken as it is


def test_what_an_export_read_is_said(motion, tmp_path):
    """The notes name the app, the file read inside the export and the clock chosen."""
    ins.sensor_logger(tmp_path / "sl", motion)
    notes = " | ".join(read(tmp_path / "sl").notes)
    assert "export: Sensor Logger; read TotalAcceleration.csv" in notes and "dropped the first 1 row" in notes
    ins.metawear(tmp_path / "mw.csv", motion)
    notes = " | ".join(read(tmp_path / "mw.csv").notes)
    assert "clock epoc (ms)" in notes and "not read: timestamp (-0500), elapsed (s)" in notes
    ins.physics_toolbox(tmp_path / "ptb.csv", motion)
    notes = " | ".join(read(tmp_path / "ptb.csv").notes)
    assert "the accelerometer's own rows" in notes
    ins.xsens(tmp_path / "xs.txt", motion)
    notes = " | ".join(read(tmp_path / "xs.txt").notes)
    assert "SampleTimeFine in ticks of 0.0001 s, unwrapped 1 time(s)" in notes


def test_physics_toolbox_held_copies_would_be_a_jittered_clock(motion, tmp_path):
    """Read as one table without the layout (every row a sample), the held copies repeat whole rows: the
    layout keeps the accelerometer's own rows, whose count is the written one."""
    written = ins.physics_toolbox(tmp_path / "ptb.csv", motion)
    record = read(tmp_path / "ptb.csv", resample="off")
    assert record.values.size == written.stamps_ns.size
    np.testing.assert_array_equal(record.stamps_ns, written.stamps_ns)


@pytest.mark.parametrize("files", [("Accelerometer", "Gravity"), ("Accelerometer", "Orientation")])
def test_linear_acceleration_with_its_gravity_or_orientation_gives_the_total_files_vertical(files, motion, tmp_path):
    """Sensor Logger's linear Accelerometer.csv with Gravity.csv (or Orientation.csv) of the same recording
    gives the vertical of its TotalAcceleration.csv within 1 %, the tilt of the mount included."""
    ins.sensor_logger(tmp_path / "total", motion, files=("TotalAcceleration",))
    ins.sensor_logger(tmp_path / "linear", motion, files=files)
    total, linear = read(tmp_path / "total"), read(tmp_path / "linear")
    a, b = figures(total), figures(linear)
    assert b["a_w"] == pytest.approx(a["a_w"], rel=0.01) and b["a_v"] == pytest.approx(a["a_v"], rel=0.01)
    assert linear.tilt_deg == pytest.approx(total.tilt_deg, abs=0.2)
    assert any(f"with {files[1]}.csv" in n for n in linear.notes)


def test_linear_acceleration_alone_is_read_in_the_sensors_axes(motion, tmp_path):
    """phyphox's "Linear Acceleration" of a phone lying flat is the vertical within 1 %; the same phone on its
    side is read with --vertical, and the note says how it was taken."""
    ins.phyphox(tmp_path / "flat.zip", motion, linear=True, per_sensor=True, tilt=(0.0, 0.0, 0.0))
    flat = read(tmp_path / "flat.zip")
    assert flat.tilt_deg is None and any("vertical = sensor z (--vertical)" in n for n in flat.notes)
    assert figures(flat)["a_w"] == pytest.approx(truth(motion, flat)["a_w"], rel=0.01)
    ins.phyphox(tmp_path / "side.zip", motion, linear=True, per_sensor=True, tilt=(90.0, 0.0, 0.0))
    side = read(tmp_path / "side.zip", vertical="-y")
    assert figures(side)["a_w"] == pytest.approx(figures(flat)["a_w"], rel=1e-6)
    assert figures(read(tmp_path / "side.zip"))["a_w"] < 0.6 * figures(flat)["a_w"]  # z is horizontal there


def test_the_forward_axis_is_chosen_from_gravity_and_only_a_given_one_is_refused(motion, tmp_path):
    """A phone standing with x near the vertical reads without --forward (the axis most perpendicular to
    gravity, said); its a_v is that of naming the axis; --forward x is refused naming the angle."""
    ins.rate_logger(tmp_path / "upright.csv", motion, tilt=(0.0, -86.0, 0.0))
    auto = read(tmp_path / "upright.csv")
    note = next(n for n in auto.notes if n.startswith("gravity"))
    assert "forward = sensor y (chosen" in note and "x is 86 deg off it" in note
    named = read(tmp_path / "upright.csv", forward="y")
    assert figures(auto)["a_v"] == pytest.approx(figures(named)["a_v"], rel=1e-9)
    assert figures(auto)["a_w"] == pytest.approx(truth(motion, auto)["a_w"], rel=0.01)
    with pytest.raises(InputError, match=r"forward axis x is within [34]\.\d deg of the vertical"):
        read(tmp_path / "upright.csv", forward="x")


def test_a_clipped_sensor_is_warned_and_its_vertical_kept_within_one_percent(motion, tmp_path):
    """A logger whose range clips the largest peaks: the warning names the channel, the value and the runs;
    the vertical a_w stays within 1 % of the motion's."""
    ins.rate_logger(tmp_path / "clip.csv", motion, clip_g=1.15)
    record = read(tmp_path / "clip.csv")
    clipped = [w for w in record.warnings if "is clipped" in w]
    assert clipped and "a_z is clipped" in clipped[0] and "maximum 1.15" in clipped[0]
    assert figures(record)["a_w"] == pytest.approx(truth(motion, record)["a_w"], rel=0.01)
    ins.rate_logger(tmp_path / "ok.csv", motion)
    assert not any("clipped" in w for w in read(tmp_path / "ok.csv").warnings)


def test_held_values_coarse_steps_and_a_rate_that_changes_are_warned(motion, tmp_path):
    """Each of what real sensors do is one warning saying what it does to the figures."""
    t = np.arange(0, 29.0, 1 / 200)
    g = ins.sensor(motion, t, (0.0, 0.0, 0.0)) / ins.G
    held = g.copy()
    held[1::4] = held[0:-1:4][: held[1::4].shape[0]]  # every fourth row repeats the one before
    rows = "\n".join(f"{k / 200:.3f},{a:.5f},{b:.5f},{c:.5f}" for k, (a, b, c) in enumerate(held))
    (tmp_path / "held.csv").write_text("time_s,ax_g,ay_g,az_g\n" + rows + "\n")
    assert any("repeat the row before exactly" in w for w in read(tmp_path / "held.csv").warnings)
    coarse = np.round(g / 0.05) * 0.05
    rows = "\n".join(f"{k / 200:.3f},{a:.2f},{b:.2f},{c:.2f}" for k, (a, b, c) in enumerate(coarse))
    (tmp_path / "coarse.csv").write_text("time_s,ax_g,ay_g,az_g\n" + rows + "\n")
    warned = [w for w in read(tmp_path / "coarse.csv").warnings if "coarsely quantised" in w]
    assert warned and "steps of 0.49 m/s^2" in warned[0]
    slow = np.concatenate([np.arange(0, 15, 1 / 200), np.arange(15, 29, 1 / 100)])  # the screen locks at 15 s
    g = ins.sensor(motion, slow, (0.0, 0.0, 0.0)) / ins.G
    rows = "\n".join(f"{tk:.4f},{a:.6f},{b:.6f},{c:.6f}" for tk, (a, b, c) in zip(slow, g))
    (tmp_path / "lock.csv").write_text("time_s,ax_g,ay_g,az_g\n" + rows + "\n")
    changed = [w for w in read(tmp_path / "lock.csv").warnings if "the rate changes within the file" in w]
    assert changed and "100 Hz in" in changed[0] and "(from 15.0 s), 200 Hz elsewhere" in changed[0]


def test_a_researchers_sheet_and_the_rate_options(motion, tmp_path):
    """A workbook with a title row and one channel is read; a file with no clock and no stated rate names
    --rate, and reads with it; --rate beside a clock replaces it (said)."""
    written, t = ins.researcher_xlsx(tmp_path / "ride.xlsx", motion)
    sheet = read(tmp_path / "ride.xlsx")
    assert sheet.rate_hz == pytest.approx(500.0) and sheet.axes is None
    assert figures(sheet)["a_w"] == pytest.approx(truth(motion, sheet)["a_w"], rel=0.01)
    ins.rate_logger(tmp_path / "vib.csv", motion)
    body = (tmp_path / "vib.csv").read_text().splitlines()
    (tmp_path / "norate.csv").write_text("\n".join(body[2:]))  # the header block gone: no rate, no clock
    with pytest.raises(RecordError, match="give the rate with --rate HZ"):
        read(tmp_path / "norate.csv")
    assert read(tmp_path / "norate.csv", rate="2000").rate_hz == pytest.approx(2000.0)


@pytest.mark.parametrize("make, options, message", [
    (lambda p, m: ins.wav(p, m), {}, "give --scale FACTOR"),
    (lambda p, m: ins.tdms(p, m), {"columns": ("Acc W",)}, "no column 'Acc W'; columns: Acc X, Acc Y, Acc Z"),
    (lambda p, m: ins.phyphox_xlsx(p, m), {"sheet": "Sheet9"}, "no sheet 'Sheet9'; sheets: Raw Data"),
])
def test_every_refusal_names_the_way(make, options, message, motion, tmp_path):
    path = tmp_path / "file"
    make(path, motion)
    with pytest.raises(RecordError, match=message):
        read(path, **options)


def test_damaged_binary_files_and_exports_are_one_line(motion, tmp_path):
    """A truncated TDMS, WAV, zip or workbook is a RecordError naming the file and the damage, never a traceback
    nor the values a library fills in past the cut."""
    for name, make, what in (("a.wav", ins.wav, "not a readable WAV"), ("a.xlsx", ins.phyphox_xlsx, "not a readable workbook"),
                             ("a.zip", lambda p, m: ins.phyphox(p, m), "a damaged or truncated zip")):
        make(tmp_path / name, motion)
        data = (tmp_path / name).read_bytes()
        (tmp_path / f"cut_{name}").write_bytes(data[: len(data) // 3])
        with pytest.raises(RecordError, match=f"cut_{name}: {what}"):
            read(tmp_path / f"cut_{name}", scale="0.001")
    ins.tdms(tmp_path / "a.tdms", motion)
    data = (tmp_path / "a.tdms").read_bytes()
    (tmp_path / "cut.tdms").write_bytes(data[: len(data) // 3])
    with pytest.raises(RecordError, match="cut.tdms: a truncated or damaged TDMS file"):
        read(tmp_path / "cut.tdms")
    (tmp_path / "junk.tdms").write_bytes(b"TDSm" + bytes(range(256)) * 4)
    with pytest.raises(RecordError, match="junk.tdms: (not a readable TDMS file|no numeric channel)"):
        read(tmp_path / "junk.tdms")


def test_a_folder_of_twenty_mixed_exports_is_one_table(motion, tmp_path):
    """`exposure FOLDER` over twenty exports of every kind: one table, a row each; the two that cannot be read
    are listed with their reason and make the exit 1; without them it is 0; --json a list, --csv the table."""
    folder = tmp_path / "rides"
    folder.mkdir()
    makers = [(kind, WRITERS[kind]) for kind in sorted(WRITERS) if kind != "wav"]
    for kind, (write, name, _) in makers:
        write(folder / f"{kind}{Path(name).suffix}", motion)
    ins.sensor_logger(folder / "sl_linear", motion, files=("Accelerometer", "Gravity"))
    ins.phyphox(folder / "phyphox_linear.zip", motion, linear=True)
    ins.shimmer(folder / "second_shimmer.csv", motion)
    ins.xsens(folder / "second_xsens.txt", motion)
    ins.wav(folder / "meter.wav", motion)  # no --scale: fails
    (folder / "notes.txt").write_text("ride 3, seat pad, subject 7\n")  # no table: fails
    assert len(list(folder.iterdir())) == 20
    code, out, err = _run(["exposure", str(folder), "--csv", str(tmp_path / "t.csv")], tmp_path)
    assert code == 1, err
    assert "20 source(s): 18 read, 2 failed" in out
    assert "meter.wav: a WAV holds raw values" in out and "notes.txt:" in out
    for kind, _ in makers:
        assert kind in out
    rows = (tmp_path / "t.csv").read_text().splitlines()
    assert len(rows) == 21 and rows[0].startswith("source,read,duration_s")
    (folder / "meter.wav").unlink()
    (folder / "notes.txt").unlink()
    code, out, err = _run(["exposure", str(folder / "*"), "--json"], tmp_path)
    assert code == 0, err
    listed = json.loads(out)
    assert len(listed) == 18 and all("a_w" in item and "error" not in item for item in listed)
    code, out, err = _run(["exposure", str(tmp_path / "none*.csv")], tmp_path)
    assert code == 1 and "no file matches the pattern" in out


def test_a_figure_of_a_phyphox_file_keeps_its_title_inside(motion, tmp_path):
    """The tri-axial figure of a phyphox export: the title names the file without its folders and columns,
    fits the figure at its saved size, and the footer holds the full source."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    deep = tmp_path / "a folder with a long name for the rides of subject 7" / "session 2025-12-06 morning"
    deep.mkdir(parents=True)
    ins.phyphox(deep / "Acceleration with g 2025-12-06 05-47-22.zip", motion, header="old")
    saved = []
    original = plt.Figure.savefig

    def keep(fig, *args, **kwargs):
        saved.append(fig)
        return original(fig, *args, **kwargs)

    plt.Figure.savefig = keep
    try:
        code, out, err = _run(["exposure", str(deep / "Acceleration with g 2025-12-06 05-47-22.zip"), "--plot",
                                  str(tmp_path / "f.png")], tmp_path)
    finally:
        plt.Figure.savefig = original
    assert code == 0, err
    fig = saved[0]
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(fig).get_renderer()
    box = fig.bbox
    title = fig._suptitle
    assert "Acceleration with g 2025-12-06 05-47-22.zip!Raw Data.csv" in title.get_text()
    assert "Acceleration x" not in title.get_text()
    extent = title.get_window_extent(renderer)
    assert extent.x0 >= box.x0 and extent.x1 <= box.x1
    footer = [t for t in fig.texts if t.get_text().startswith("source: ")]
    assert footer and "Raw Data.csv [Acceleration x (m/s^2)" in footer[0].get_text().replace("\n", " ")
    extent = footer[0].get_window_extent(renderer)
    assert extent.x0 >= box.x0 and extent.x1 <= box.x1 and extent.y0 >= box.y0


def test_zip_members_are_read_from_a_temporary_copy_that_is_removed(motion, tmp_path, monkeypatch):
    """An export zip is unpacked into a temporary folder for the read and nothing of it stays behind."""
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    ins.phyphox(tmp_path / "p.zip", motion)
    read(tmp_path / "p.zip")
    assert list((tmp_path / "tmp").iterdir()) == []
    with zipfile.ZipFile(tmp_path / "p.zip") as z:
        assert "Raw Data.csv" in z.namelist()
    shutil.rmtree(tmp_path / "tmp")


def test_compare_over_several_recordings_ranks_each_and_lists_failures(motion, tmp_path):
    """`compare A B C`: each recording's cushions ranked as `compare A` alone ranks them, a row per source and
    cushion, the one that fails listed with its reason and exit 1; --csv writes the same rows."""
    ins.xsens(tmp_path / "xs.txt", motion)
    ins.tdms(tmp_path / "ride.tdms", motion)
    ins.wav(tmp_path / "meter.wav", motion)
    cushions = ["--cushions", "jay_j2_deep_contour", "meridian_wave"]
    code, out, err = _run(["compare", "xs.txt", "ride.tdms", "meter.wav", *cushions, "--csv", "c.csv"], tmp_path)
    assert code == 1, err
    assert "3 source(s): 2 compared, 1 failed" in out and "meter.wav: a WAV holds raw values" in out
    code, alone, err = _run(["compare", "ride.tdms", *cushions, "--json"], tmp_path)
    assert code == 0, err
    single = {r["cushion"]: r for r in json.loads(alone)}
    rows = (tmp_path / "c.csv").read_text().splitlines()
    assert rows[0] == ("source,driven_at,cushion,rank,rank_group,seat_a_w,seat_vdv,seat_vdv_low,seat_vdv_high,head_a_w,"
                       "seat_percent,outside_validated_band,error") and len(rows) == 6
    for line in rows[1:]:
        source, driven, cushion, rank, group, seat_a_w, seat_vdv, low, high, *_ = line.split(",")
        if source == "ride.tdms":
            assert driven == "frame" and int(rank) == single[cushion]["rank"]
            assert int(group) == single[cushion]["rank_group"]
            assert [float(low), float(high)] == pytest.approx(single[cushion]["seat_vdv_ci"], rel=1e-12)
            assert float(seat_a_w) == pytest.approx(single[cushion]["seat_a_w"], rel=1e-12)
