"""CDR offsets checked against rclpy's own serializer (an independent implementation of the same layout)."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import AccelStamped, PointStamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu

from wc_vibration.bags import cdr

FRAME_IDS = ["", "a", "seat", "imu_link", "wheelchair/frame/imu_0123"]


def _messages(frame_id: str, k: int):
    stamp = dict(sec=1_700_000_000 + k, nanosec=123_456_789 - k)
    accel = AccelStamped()
    accel.header.stamp.sec, accel.header.stamp.nanosec = stamp["sec"], stamp["nanosec"]
    accel.header.frame_id = frame_id
    accel.accel.linear.x, accel.accel.linear.y, accel.accel.linear.z = 1.5 + k, -2.25, 3.125 * (k + 1)
    accel.accel.angular.z = 99.0
    point = PointStamped()
    point.header = accel.header
    point.point.x, point.point.y, point.point.z = 0.1, 0.2, -0.003 * (k + 1)
    imu = Imu()
    imu.header = accel.header
    imu.orientation.w = 0.5
    imu.angular_velocity.z = 7.0
    imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = 0.3, -0.4, 9.81 + k
    imu.linear_acceleration_covariance = [-1.0 if k % 2 else 0.01] + [0.0] * 8
    return accel, point, imu


@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_read_float_matches_rclpy(frame_id):
    accel, point, imu = _messages(frame_id, 3)
    stamp_ns = accel.header.stamp.sec * 1_000_000_000 + accel.header.stamp.nanosec
    assert cdr.read_float(serialize_message(accel), "geometry_msgs/msg/AccelStamped", "accel.linear.z") == \
        (stamp_ns, accel.accel.linear.z)
    assert cdr.read_float(serialize_message(accel), "geometry_msgs/msg/AccelStamped", "accel.linear.x")[1] == 4.5
    assert cdr.read_float(serialize_message(point), "geometry_msgs/msg/PointStamped", "point.z")[1] == point.point.z
    data = serialize_message(imu)
    assert cdr.read_float(data, "sensor_msgs/msg/Imu", "linear_acceleration.z")[1] == imu.linear_acceleration.z
    assert cdr.read_float(data, "sensor_msgs/msg/Imu", "linear_acceleration.y")[1] == -0.4
    assert cdr.read_float(data, "sensor_msgs/msg/Imu", "linear_acceleration_covariance[0]")[1] == -1.0


def test_field_column_decodes_mixed_layouts_in_order():
    msgs, expected = [], []
    for k in range(40):
        _, _, imu = _messages(FRAME_IDS[k % len(FRAME_IDS)], k)
        msgs.append(serialize_message(imu))
        expected.append((imu.header.stamp.sec * 1_000_000_000 + imu.header.stamp.nanosec,
                         imu.linear_acceleration.z, imu.linear_acceleration.x))
    stamps, values = cdr.field_column(msgs, "sensor_msgs/msg/Imu", ["linear_acceleration.z", "linear_acceleration.x"])
    assert stamps.tolist() == [e[0] for e in expected]
    np.testing.assert_array_equal(values, [[e[1], e[2]] for e in expected])


@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_encoder_output_deserializes_with_rclpy(frame_id):
    enc = cdr.AccelStampedEncoder(frame_id)
    msg = deserialize_message(enc.encode(12, 345, -6.5), AccelStamped)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (12, 345, frame_id)
    assert msg.accel.linear.z == -6.5  # the vertical; the components the model does not compute are 0.0, so a
    # tf2 transform of the vector (which multiplies every component) stays finite
    assert [msg.accel.linear.x, msg.accel.linear.y, msg.accel.angular.x, msg.accel.angular.y,
            msg.accel.angular.z] == [0.0] * 5
    assert cdr.frame_id_bytes(enc.encode(1, 2, 0.0)) == frame_id.encode()
    stamps = np.array([5_000_000_001, 6_999_999_999], dtype=np.int64)
    many = [deserialize_message(m, AccelStamped) for m in enc.encode_many(stamps, np.array([1.25, -2.5]))]
    assert [(m.header.stamp.sec, m.header.stamp.nanosec, m.accel.linear.z) for m in many] == \
        [(5, 1, 1.25), (6, 999_999_999, -2.5)]


def test_truncated_or_foreign_buffers_are_refused():
    data = serialize_message(_messages("seat", 0)[2])
    with pytest.raises(cdr.CdrError, match="too short"):
        cdr.read_float(data[:-10], "sensor_msgs/msg/Imu", "linear_acceleration.z")
    with pytest.raises(cdr.CdrError, match="not plain CDR"):
        cdr.read_float(b"\x00\x03" + data[2:], "sensor_msgs/msg/Imu", "linear_acceleration.z")
    with pytest.raises(cdr.CdrError, match="message 1"):
        cdr.field_column([data, data[:20]], "sensor_msgs/msg/Imu", ["linear_acceleration.z"])
