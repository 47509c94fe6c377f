"""Course bags written with rosbags and read back; offline analysis; errors of the bag commands."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import yaml

from harness import run_cli
from wc_vibration import recordings
from wc_vibration import bags
from wc_vibration.bags import cdr
from wc_vibration.offline import course_bag as recording
from wc_vibration.offline import analysis
from wc_vibration.core import cushions, profiles
from wc_vibration.core.statespace import model_statespace
from wc_vibration.core.stepper import StreamingIntegrator

CLI = [sys.executable, "-m", "wc_vibration.cli"]


@pytest.fixture(scope="module")
def short_course():
    course = profiles.parse_course({"course": {"seed": 5, "rate_hz": 500.0}, "segments": [
        {"name": "concrete", "surface": "B", "length_m": 6},
        {"name": "sill", "obstacle": "threshold", "length_m": 2},
        {"name": "asphalt", "surface": "C", "length_m": 4}]}, "short")
    return profiles.generate(course)


@pytest.fixture(scope="module", params=["mcap", "sqlite3"])
def course_bag(request, tmp_path_factory, short_course):
    path = tmp_path_factory.mktemp(request.param) / "course"
    recording.write_profile_bag(short_course, path, request.param, "course: {seed: 5}")
    return path


def test_bag_holds_the_profile_with_stamps_equal_to_bag_times(course_bag, short_course):
    data = bags.read_topics(course_bag, list(recording.TOPICS))
    for topic, fld, expected in (("/wrc/ground_accel", "accel.linear.z", short_course.a),
                                 ("/wrc/ground_displacement", "point.z", short_course.z)):
        stamps, values = cdr.field_column(data[topic].raw, data[topic].msgtype, [fld])
        assert np.array_equal(values[:, 0], expected)
        assert stamps.tolist() == data[topic].times_ns
    assert [m for m in data["/wrc/segment"].raw] and len(data["/wrc/segment"].raw) == 3
    info = yaml.safe_load((course_bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    custom = info.get("custom_data") or {}
    assert custom.get("wc_vibration.seed") == "5" and "seed" in custom.get("wc_vibration.course", "")


def test_frame_imu_is_model_frame_acceleration_plus_gravity_bias_and_noise(course_bag, short_course):
    data = bags.read_topics(course_bag, ["/wrc/frame_imu"])["/wrc/frame_imu"]
    _, values = cdr.field_column(data.raw, data.msgtype, ["linear_acceleration.z", "orientation_covariance[0]"])
    ss = model_statespace(cushions.get(cushions.default_preset()).parameters(), "ground", "acceleration")
    frame = StreamingIntegrator(ss).step_block(0, 2_000_000, short_course.a)[:, ss.output_index("acceleration", "frame")]
    residual = values[:, 0] - frame - recording.G
    n = residual.size
    assert np.mean(residual) == pytest.approx(recording.IMU_BIAS, abs=4 * recording.IMU_NOISE_STD / np.sqrt(n))
    assert np.std(residual) == pytest.approx(recording.IMU_NOISE_STD, rel=0.05)
    assert np.all(values[:, 1] == -1.0)  # orientation marked absent


def test_analyze_integration_equals_the_node_path_sample_by_sample(course_bag):
    exc = recordings.topic(course_bag, "/wrc/ground_accel", "accel")
    segments, accel, _ = analysis.integrate(exc, "jay_j2_deep_contour", "ground", "accel")
    ss = model_statespace(cushions.get("jay_j2_deep_contour").parameters(), "ground", "acceleration")
    it = StreamingIntegrator(ss)
    rows = [ss.output_index("acceleration", s) for s in ss.segments]
    node = np.array([it.step(int(t), float(u))[rows] for t, u in zip(exc.stamps_ns, exc.values)])
    assert segments == ss.segments
    np.testing.assert_allclose(accel, node, rtol=0, atol=1e-9 * np.max(np.abs(node)))


def test_analyze_drops_bad_samples_like_the_node_and_handles_jitter(tmp_path):
    rng = np.random.default_rng(2)
    t = 10**9 + np.cumsum(rng.integers(1_900_000, 2_100_000, 600)).astype(np.int64)
    u = np.sin(np.arange(600) * 0.05)
    u[[10, 20]] = [np.nan, np.inf]
    t[300] = t[299]  # not after the previous one
    enc = cdr.StampedEncoder("geometry_msgs/msg/AccelStamped", "imu")
    writer = bags.BagWriter(tmp_path / "jitter", "mcap")
    writer.add("/accel", "geometry_msgs/msg/AccelStamped")
    writer.write("/accel", t, enc.encode_many(t, {"accel.linear.z": u}))
    writer.close()
    exc = recordings.topic(tmp_path / "jitter", "/accel", "accel", resample="off")  # as the node takes it
    assert dict(exc.rejected) == {"non_finite": 2, "stamp_not_increasing": 1}
    _, accel, _ = analysis.integrate(exc, "roho_high_profile", "ground", "accel")
    ss = model_statespace(cushions.get("roho_high_profile").parameters(), "ground", "acceleration")
    it = StreamingIntegrator(ss)
    seat = ss.output_index("acceleration", "seat")
    expected = []
    for ti, ui in zip(t.tolist(), u.tolist()):
        try:
            expected.append(it.step(ti, ui)[seat])
        except ValueError:
            pass
    np.testing.assert_allclose(accel[:, ss.segments.index("seat")], expected, rtol=1e-12, atol=1e-12)


def test_analyze_cli_writes_bags_csv_plots_and_json(course_bag, tmp_path):
    out = tmp_path / "out"
    run = run_cli(["analyze", str(course_bag), "--topic", "/wrc/ground_accel", "--input-type", "accel",
                   "--cushion", "jay_j2_deep_contour", "--out", str(out), "--json"])
    assert run.returncode == 0, run.stderr
    (row,) = json.loads(run.stdout)
    assert row["cushion"] == "jay_j2_deep_contour" and row["seat_rms"] > 0
    assert (out / "summary.csv").read_text().startswith("cushion,samples,seat_rms")
    assert (out / "jay_j2_deep_contour.png").stat().st_size > 10_000
    written = bags.read_topics(out / "jay_j2_deep_contour_outputs", ["/wc_vibration/accel/seat"])
    stamps, seat = cdr.field_column(written["/wc_vibration/accel/seat"].raw, "geometry_msgs/msg/AccelStamped",
                                    ["accel.linear.z"])
    source = bags.read_topics(course_bag, ["/wrc/ground_accel"])["/wrc/ground_accel"]
    assert stamps.tolist() == source.times_ns
    assert np.sqrt(np.mean(seat[:, 0] ** 2)) == pytest.approx(row["seat_rms"], rel=1e-12)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no partial output left


def _error(args, cwd=None):
    run = run_cli(args, cwd=cwd)
    assert run.returncode == 2 and run.stdout == "", (run.returncode, run.stdout, run.stderr)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wc-vibration: error: "), run.stderr
    return lines[0]


def test_bag_errors_are_one_line(course_bag, tmp_path):
    """A missing path, a file that is no bag, a topic the bag lacks (the topics it has listed) and one of an
    unsupported type, and a profile onto an existing bag: each one line from the CLI, exit 2."""
    analyze = ["--input-type", "accel"]
    assert "no such file or directory" in _error(["analyze", str(tmp_path / "nope"), "--topic", "/x", *analyze])
    (tmp_path / "notes.txt").write_text("not a bag")
    assert "not a bag" in _error(["analyze", str(tmp_path / "notes.txt"), "--topic", "/x", *analyze])
    msg = _error(["analyze", str(course_bag), "--topic", "/imu/data", *analyze])
    assert "no topic '/imu/data'" in msg and "/wrc/ground_accel (geometry_msgs/msg/AccelStamped)" in msg
    msg = _error(["analyze", str(course_bag), "--topic", "/wrc/segment", *analyze])
    assert "std_msgs/msg/String" in msg and "supported: geometry_msgs/msg/AccelStamped" in msg
    assert "exists already" in _error(["profile", "--out", str(course_bag)])


def test_truncated_and_empty_bags_are_refused(course_bag, tmp_path):
    import shutil

    broken = tmp_path / "broken"
    shutil.copytree(course_bag, broken)
    (storage,) = [p for p in broken.iterdir() if p.suffix in (".mcap", ".db3")]
    data = storage.read_bytes()
    storage.write_bytes(data[: len(data) // 2])
    msg = _error(["analyze", str(broken), "--topic", "/wrc/ground_accel", "--input-type", "accel"])
    assert str(broken) in msg and ("truncated" in msg or "cannot be read" in msg)
    writer = bags.BagWriter(tmp_path / "empty", "mcap")
    writer.add("/accel", "geometry_msgs/msg/AccelStamped")
    writer.close()
    assert "holds no messages" in _error(["analyze", str(tmp_path / "empty"), "--topic", "/accel",
                                          "--input-type", "accel"])


def test_profile_cli_writes_the_default_course(tmp_path):
    run = run_cli(["profile", "--out", str(tmp_path / "wrc.db3bag"), "--storage", "sqlite3", "--rate", "100",
                   "--seed", "9"])
    assert run.returncode == 0, run.stderr
    counts = bags.topics(tmp_path / "wrc.db3bag")
    course = profiles.load_course()
    assert counts["/wrc/ground_accel"] == ("geometry_msgs/msg/AccelStamped", int(round(course.duration_s * 100)) + 1)
    assert counts["/wrc/segment"][1] == len(course.segments)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_blocks_are_read_back_as_rosbags_writes_them_message_by_message(tmp_path, storage):
    """BagWriter.write_block (numpy MCAP chunks; per message on sqlite3) against rosbags' Writer fed one
    message at a time: the same messages, times and metadata through rosbags and through the mcap library."""
    from rosbags.rosbag2 import Writer

    rng = np.random.default_rng(3)
    n = 25_000  # several chunks per block
    stamps = 1_000_000_000 + 1_000_000 * np.arange(n, dtype=np.int64)
    encoders = {"/a": cdr.StampedEncoder("geometry_msgs/msg/AccelStamped", "a"),
                "/imu": cdr.StampedEncoder("sensor_msgs/msg/Imu", "imu_link", {"orientation_covariance[0]": -1.0})}
    fields = {"/a": "accel.linear.z", "/imu": "linear_acceleration.z"}
    blocks = {t: e.encode_block(stamps, {fields[t]: rng.normal(size=n)}) for t, e in encoders.items()}
    fast = bags.BagWriter(tmp_path / "fast", storage)
    for t, e in encoders.items():
        fast.add(t, e.msgtype)
    for lo in range(0, n, 10_000):  # in windows, as the package writes
        for t in encoders:
            fast.write_block(t, stamps[lo:lo + 10_000], blocks[t][lo:lo + 10_000])
    fast.write_block("/a", stamps[:0], blocks["/a"][:0])
    fast.close()
    with Writer(tmp_path / "slow", version=Writer.VERSION_LATEST, storage_plugin=bags.storage_plugin(storage)) as w:
        conns = {t: w.add_connection(t, e.msgtype, typestore=bags.typestore(), offered_qos_profiles=[bags.qos_profile()])
                 for t, e in encoders.items()}
        for k, stamp in enumerate(stamps.tolist()):
            for t in encoders:
                w.write(conns[t], stamp, blocks[t][k].tobytes())
    got, want = (bags.read_topics(tmp_path / p, list(encoders)) for p in ("fast", "slow"))
    for t in encoders:
        assert got[t].times_ns == want[t].times_ns == stamps.tolist()
        assert got[t].raw == want[t].raw
        assert got[t].qos == want[t].qos
    meta = [yaml.safe_load((tmp_path / p / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
            for p in ("fast", "slow")]
    for key in ("message_count", "duration", "starting_time", "topics_with_message_count"):
        assert meta[0][key] == meta[1][key], key
    if storage == "mcap":
        from mcap.reader import make_reader

        def official(path):
            with open(next(path.glob("*.mcap")), "rb") as stream:
                reader = make_reader(stream)
                messages = [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages(log_time_order=True)]
                return sorted(messages), reader.get_summary().statistics.message_count
        assert official(tmp_path / "fast") == official(tmp_path / "slow")
