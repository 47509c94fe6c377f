"""The MCAP fast path gives the per-message path's numbers to the bit, on every kind of bag, or steps aside."""

from __future__ import annotations

import numpy as np
import pytest

from wc_vibration import recordings
from wc_vibration.recordings.formats.bag import read_topics
from wc_vibration import bags
from wc_vibration.bags import cdr
from wc_vibration.offline import course_bag as recording
from wc_vibration.bags.cdr import StampedEncoder
from wc_vibration.bags.columns import read_columns
from wc_vibration.core import profiles

IMU = "sensor_msgs/msg/Imu"
ACCEL = "geometry_msgs/msg/AccelStamped"
IMU_FIELDS = ["linear_acceleration.z", "linear_acceleration_covariance[0]"]


def slow(path, topic, fields):
    data = bags.read_topics(path, [topic])[topic]
    return cdr.field_column(data.raw, data.msgtype, fields)


def fast(path, topic, fields):
    msgtype, count = bags.topics(path)[topic]
    return read_columns(path, topic, msgtype, fields, count)


def same(a, b) -> bool:
    return a is not None and b is not None and np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@pytest.fixture(scope="module")
def course_bag(tmp_path_factory):
    course = profiles.generate(profiles.parse_course({"course": {"seed": 5, "rate_hz": 400.0}, "segments": [
        {"name": "concrete", "surface": "B", "length_m": 4}, {"name": "sill", "obstacle": "threshold", "length_m": 2}]},
        "columns_test"))
    path = tmp_path_factory.mktemp("columns") / "course"
    recording.write_profile_bag(course, path, "mcap")
    return path


def test_the_package_bags_every_topic(course_bag):
    for topic, fields in (("/wrc/frame_imu", IMU_FIELDS), ("/wrc/seat_imu", IMU_FIELDS),
                          ("/wrc/ground_accel", ["accel.linear.z"]), ("/wrc/ground_displacement", ["point.z"])):
        assert same(fast(course_bag, topic, fields), slow(course_bag, topic, fields)), topic


def _official_bag(path, compression, index_types, frame_ids, n=3000, interleave=True):
    """A bare .mcap by the official writer: Imu messages whose frame_id length varies, and another topic."""
    from mcap.writer import CompressionType, IndexType, Writer

    store = bags.typestore()
    rng = np.random.default_rng(7)
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=20_000, compression=getattr(CompressionType, compression),
                        index_types=getattr(IndexType, index_types))
        writer.start(profile="ros2", library="test")
        imu_schema = writer.register_schema(IMU, "ros2msg", store.generate_msgdef(IMU)[0].encode())
        acc_schema = writer.register_schema(ACCEL, "ros2msg", store.generate_msgdef(ACCEL)[0].encode())
        imu = writer.register_channel("/imu", "cdr", imu_schema)
        acc = writer.register_channel("/accel", "cdr", acc_schema)
        encoders = [StampedEncoder(IMU, frame_id) for frame_id in frame_ids]
        accel = StampedEncoder(ACCEL, "base")
        for k in range(n):
            t = 1_000_000_000 + k * 1_000_000
            sec, nsec = divmod(t, 1_000_000_000)
            raw = encoders[k % len(encoders)].encode(sec, nsec, {"linear_acceleration.z": float(rng.normal()),
                                                              "linear_acceleration_covariance[0]": 0.01})
            writer.add_message(imu, log_time=t, data=raw, publish_time=t)
            if interleave:
                writer.add_message(acc, log_time=t, data=accel.encode(sec, nsec, {"accel.linear.z": float(k)}),
                                   publish_time=t)
        writer.finish()
    return path


@pytest.mark.parametrize("compression", ["NONE", "ZSTD", "LZ4"])
def test_official_writer_compressed_chunks_and_varying_frame_ids(tmp_path, compression):
    path = _official_bag(tmp_path / "x.mcap", compression, "ALL", ["imu", "imu_link", "a_much_longer_frame_id", ""])
    got = fast(path, "/imu", IMU_FIELDS)
    assert got is not None and got[0].size == 3000
    assert same(got, slow(path, "/imu", IMU_FIELDS))
    assert same(fast(path, "/accel", ["accel.linear.z"]), slow(path, "/accel", ["accel.linear.z"]))


def test_a_file_without_message_indexes_falls_back(tmp_path):
    path = _official_bag(tmp_path / "x.mcap", "ZSTD", "NONE", ["imu"])
    assert fast(path, "/imu", IMU_FIELDS) is None
    readings = read_topics(path, ["/imu"], "imu")["/imu"]  # the per-message path, same numbers
    stamps, values = slow(path, "/imu", IMU_FIELDS)
    assert np.array_equal(readings.stamps_ns, stamps) and np.array_equal(readings.values[:, 2], values[:, 0])
    assert readings.orientation is None  # a zero quaternion is no orientation


def test_sqlite3_and_split_bags(course_bag, tmp_path):
    # sqlite3: not MCAP, the fast path steps aside
    course = profiles.generate(profiles.parse_course({"course": {"seed": 2, "rate_hz": 200.0}, "segments": [
        {"name": "concrete", "surface": "A", "length_m": 3}]}, "sqlite"))
    db = tmp_path / "db"
    recording.write_profile_bag(course, db, "sqlite3")
    assert fast(db, "/wrc/ground_accel", ["accel.linear.z"]) is None
    # a bag directory of two MCAP files, each holding part of the topic
    data = bags.read_topics(course_bag, ["/wrc/frame_imu"])["/wrc/frame_imu"]
    half = len(data.raw) // 2
    split = tmp_path / "split"
    writer = bags.BagWriter(tmp_path / "p0", "mcap")
    writer.add("/wrc/frame_imu", IMU)
    writer.write("/wrc/frame_imu", data.times_ns[:half], data.raw[:half])
    writer.close()
    writer = bags.BagWriter(tmp_path / "p1", "mcap")
    writer.add("/wrc/frame_imu", IMU)
    writer.write("/wrc/frame_imu", data.times_ns[half:], data.raw[half:])
    writer.close()
    import yaml

    split.mkdir()
    infos = []
    for k in (0, 1):
        (file,) = (tmp_path / f"p{k}").glob("*.mcap")
        file.rename(split / f"p{k}_0.mcap")
        infos.append(yaml.safe_load((tmp_path / f"p{k}" / "metadata.yaml").read_text())["rosbag2_bagfile_information"])
    info = infos[0]
    info["relative_file_paths"] = ["p0_0.mcap", "p1_0.mcap"]
    info["files"] = infos[0]["files"] + infos[1]["files"]
    info["message_count"] = len(data.raw)
    info["topics_with_message_count"][0]["message_count"] = len(data.raw)
    info["duration"]["nanoseconds"] = data.times_ns[-1] - data.times_ns[0] + 1
    (split / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
    got = fast(split, "/wrc/frame_imu", IMU_FIELDS)
    assert got is not None and got[0].size == len(data.raw)
    assert same(got, slow(split, "/wrc/frame_imu", IMU_FIELDS))


def test_a_truncated_file_is_the_same_clear_error(course_bag, tmp_path):
    (file,) = course_bag.glob("*.mcap")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    msgtype, count = bags.topics(course_bag)["/wrc/frame_imu"]
    assert read_columns(cut, "/wrc/frame_imu", msgtype, IMU_FIELDS, count) is None
    with pytest.raises(bags.BagError, match="cut.mcap"):
        recordings.topic(cut, "/wrc/frame_imu", "imu")


def test_course_markers_through_the_index_equal_rosbags(course_bag):
    from wc_vibration.bags.columns import read_raw

    data = bags.read_topics(course_bag, ["/wrc/segment"])["/wrc/segment"]
    times, raw = read_raw(course_bag, "/wrc/segment", len(data.raw))
    assert times == data.times_ns and raw == data.raw
    assert recordings.topic(course_bag, "/wrc/ground_accel", "accel").segments == [
        (t, bags.typestore().deserialize_cdr(m, "std_msgs/msg/String").data) for t, m in zip(times, raw)]
