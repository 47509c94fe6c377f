"""The few CDR message layouts wc_vibration reads and writes, decoded and encoded without rclpy or rosbags.

A serialized ROS 2 message is a 4-byte encapsulation header (byte 1: 0 big-endian, 1 little-endian) and
then the CDR body, in which every primitive is aligned to its size counted from the start of the body. The
messages here are a ``std_msgs/Header`` (int32 sec, uint32 nanosec, string frame_id as uint32 length with
its NUL, then the bytes) followed by fixed float64 fields, so the value wanted sits at a fixed distance
from the 8-aligned end of the header. Reading it with :mod:`struct` costs ~1 us where a typed take costs
tens (the node's hot path), and :func:`field_column` decodes the same field of many messages at once with
numpy (offline analysis of bags).

Offsets of float64 fields after the aligned header, from the message definitions (Jazzy):
``geometry_msgs/AccelStamped`` accel.linear.(x, y, z) 0, 8, 16; ``geometry_msgs/PointStamped`` point.(x, y, z)
0, 8, 16; ``sensor_msgs/Imu`` orientation (4) 0, orientation_covariance (9) 32, angular_velocity (3) 104,
angular_velocity_covariance (9) 128, linear_acceleration (3) 200, linear_acceleration_covariance (9) 224.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np

from .errors import CdrError

ENCAPSULATION = 4  # bytes before the CDR body
_FORMAT = {0: ">", 1: "<"}  # CDR_BE, CDR_LE (PL_CDR variants are not used by ROS 2 topics)

FIELDS: dict[str, dict[str, int]] = {
    "geometry_msgs/msg/AccelStamped": {"accel.linear.x": 0, "accel.linear.y": 8, "accel.linear.z": 16,
                                       "accel.angular.x": 24, "accel.angular.y": 32, "accel.angular.z": 40},
    "geometry_msgs/msg/PointStamped": {"point.x": 0, "point.y": 8, "point.z": 16},
    "sensor_msgs/msg/Imu": {"orientation.x": 0, "orientation.y": 8, "orientation.z": 16, "orientation.w": 24,
                            "orientation_covariance[0]": 32,
                            "angular_velocity_covariance[0]": 128,
                            "linear_acceleration.x": 200, "linear_acceleration.y": 208,
                            "linear_acceleration.z": 216, "linear_acceleration_covariance[0]": 224,
                            "linear_acceleration_covariance[4]": 256, "linear_acceleration_covariance[8]": 288},
}
SIZES = {"geometry_msgs/msg/AccelStamped": 48, "geometry_msgs/msg/PointStamped": 24, "sensor_msgs/msg/Imu": 296}


def _aligned(offset: int, size: int) -> int:
    body = offset - ENCAPSULATION
    return ENCAPSULATION + (body + size - 1) // size * size


def byte_order(data: bytes | memoryview) -> str:
    """``'<'`` or ``'>'`` from the encapsulation header; CdrError for anything else."""
    if len(data) < ENCAPSULATION + 12:
        raise CdrError(f"{len(data)} bytes is too short for a stamped message")
    order = _FORMAT.get(data[1]) if data[0] == 0 else None
    if order is None:
        raise CdrError(f"encapsulation {bytes(data[:2]).hex()} is not plain CDR")
    return order


def header(data: bytes | memoryview) -> tuple[int, int, int]:
    """Stamp (ns) and the offset where the header's 8-aligned payload starts.

    Returns
    -------
    stamp_ns, payload_offset, byte order as 0 (big) / 1 (little)
    """
    order = byte_order(data)
    sec, nanosec, length = struct.unpack_from(order + "iII", data, ENCAPSULATION)
    end = ENCAPSULATION + 12 + length
    return sec * 1_000_000_000 + nanosec, _aligned(end, 8), 1 if order == "<" else 0


def frame_id_bytes(data: bytes) -> bytes:
    """The header's frame_id as raw bytes (without its NUL), cheaply (~0.2 us): the node compares it per sample and
    decodes it only when it changes. For a message whose layout a read here has checked (the frame_id starts at
    byte 16, after the encapsulation, the stamp and its length).

    Raises
    ------
    CdrError
        If no NUL ends a frame_id.
    """
    end = data.find(b"\0", ENCAPSULATION + 12)
    if end < 0:
        raise CdrError(f"{len(data)} bytes hold no NUL-terminated frame_id")
    return data[ENCAPSULATION + 12:end]


def read_float(data: bytes | memoryview, msgtype: str, field: str) -> tuple[int, float]:
    """Stamp (ns) and one float64 field of one message.

    Raises
    ------
    CdrError
        If the buffer is shorter than the layout or not plain CDR.
    """
    stamp_ns, payload, little = header(data)
    if len(data) < payload + SIZES[msgtype]:
        raise CdrError(f"{len(data)} bytes is too short for {msgtype} (needs {payload + SIZES[msgtype]})")
    (value,) = struct.unpack_from("<d" if little else ">d", data, payload + FIELDS[msgtype][field])
    return stamp_ns, value


def read_imu(data: bytes | memoryview) -> tuple[int, tuple[float, ...]]:
    """Stamp (ns) and (ax, ay, az, qx, qy, qz, qw, orientation_covariance[0], linear_acceleration_covariance[0])
    of one ``sensor_msgs/Imu`` message: two struct reads (the live node's gravity-aligned input).

    Raises
    ------
    CdrError
        If the buffer is shorter than the layout or not plain CDR.
    """
    msgtype = "sensor_msgs/msg/Imu"
    stamp_ns, payload, little = header(data)
    if len(data) < payload + SIZES[msgtype]:
        raise CdrError(f"{len(data)} bytes is too short for {msgtype} (needs {payload + SIZES[msgtype]})")
    order = "<" if little else ">"
    qx, qy, qz, qw, q_cov = struct.unpack_from(order + "5d", data, payload)
    ax, ay, az, a_cov = struct.unpack_from(order + "4d", data, payload + 200)
    return stamp_ns, (ax, ay, az, qx, qy, qz, qw, q_cov, a_cov)


def field_column(messages: Sequence[bytes | memoryview], msgtype: str,
                 fields: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Stamps and float64 fields of many messages of one type, decoded in bulk.

    Messages whose frame_id has the same length share one layout, so they are decoded together with one
    strided numpy read per group.

    Parameters
    ----------
    messages : sequence of bytes, length N
    msgtype : str
        One of :data:`FIELDS`.
    fields : sequence of str, length F

    Returns
    -------
    stamps_ns : ndarray of int64, shape (N,)
    values : ndarray of float64, shape (N, F)
    """
    n = len(messages)
    stamps = np.empty(n, dtype=np.int64)
    values = np.empty((n, len(fields)), dtype=np.float64)
    if n == 0:
        return stamps, values
    offsets = [FIELDS[msgtype][f] for f in fields]
    groups: dict[tuple[int, int, int], list[int]] = {}
    for i, data in enumerate(messages):
        if len(data) < ENCAPSULATION + 12 or data[0] != 0 or data[1] not in _FORMAT:
            raise CdrError(f"message {i}: not a plain CDR stamped message ({len(data)} bytes)")
        order = _FORMAT[data[1]]
        (length,) = struct.unpack_from(order + "I", data, ENCAPSULATION + 8)
        payload = _aligned(ENCAPSULATION + 12 + length, 8)
        if len(data) < payload + SIZES[msgtype]:
            raise CdrError(f"message {i}: {len(data)} bytes is too short for {msgtype}")
        groups.setdefault((payload, len(data), data[1]), []).append(i)
    for (payload, size, little), index in groups.items():
        order = "<" if little else ">"
        block = np.frombuffer(b"".join(bytes(messages[i]) for i in index), dtype=np.uint8).reshape(len(index), size)
        sec = block[:, 4:8].copy().view(order + "i4").ravel().astype(np.int64)
        nsec = block[:, 8:12].copy().view(order + "u4").ravel().astype(np.int64)
        stamps[index] = sec * 1_000_000_000 + nsec
        for j, off in enumerate(offsets):
            values[index, j] = block[:, payload + off:payload + off + 8].copy().view(order + "f8").ravel()
    return stamps, values


class StampedEncoder:
    """Serialized messages of one stamped type with a fixed frame_id; chosen float64 fields vary.

    Parameters
    ----------
    msgtype : str
        One of :data:`FIELDS`.
    frame_id : str
    constants : dict, optional
        Fields (names in :data:`FIELDS`) set to the same value in every message; all others are zero.
    """

    def __init__(self, msgtype: str, frame_id: str, constants: dict[str, float] | None = None) -> None:
        name = frame_id.encode() + b"\0"
        self.msgtype = msgtype
        self._payload = _aligned(ENCAPSULATION + 12 + len(name), 8)
        buf = bytearray(self._payload + SIZES[msgtype])
        buf[0:4] = b"\x00\x01\x00\x00"
        struct.pack_into("<I", buf, ENCAPSULATION + 8, len(name))
        buf[ENCAPSULATION + 12:ENCAPSULATION + 12 + len(name)] = name
        for key, value in (constants or {}).items():
            struct.pack_into("<d", buf, self._payload + FIELDS[msgtype][key], value)
        self._buf = buf

    def offset(self, name: str) -> int:
        """Byte offset of the float64 field ``name`` in the encoded message."""
        return self._payload + FIELDS[self.msgtype][name]

    def encode(self, sec: int, nanosec: int, values: dict[str, float]) -> bytes:
        """One message with header.stamp = (sec, nanosec) and the given field values."""
        struct.pack_into("<iI", self._buf, ENCAPSULATION, sec, nanosec)
        for key, value in values.items():
            struct.pack_into("<d", self._buf, self.offset(key), value)
        return bytes(self._buf)

    def encode_many(self, stamps_ns: np.ndarray, values: dict[str, np.ndarray]) -> list[bytes]:
        """One message per stamp; ``stamps_ns`` (N,) int64 and every array of ``values`` (N,) float64."""
        block = self.encode_block(stamps_ns, values)
        raw = block.tobytes()
        size = block.shape[1]
        return [raw[i * size:(i + 1) * size] for i in range(block.shape[0])]

    def encode_block(self, stamps_ns: np.ndarray, values: dict[str, np.ndarray]) -> np.ndarray:
        """The messages of :meth:`encode_many` as one array (N, message size) uint8."""
        stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
        n = stamps_ns.size
        block = np.tile(np.frombuffer(bytes(self._buf), dtype=np.uint8), (n, 1))
        sec, nsec = np.divmod(stamps_ns, 1_000_000_000)
        block[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
        block[:, 8:12] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
        for key, column in values.items():
            off = self.offset(key)
            block[:, off:off + 8] = np.ascontiguousarray(column, dtype="<f8").reshape(n).view(np.uint8).reshape(n, 8)
        return block


#: The components of an AccelStamped the vertical model does not compute: 0.0. AccelStamped has no covariance to
#: mark them unknown (REP 145), and tf2 multiplies every component: one NaN would make a transformed z NaN too.
#: docs/node.md says they are not computed.
UNKNOWN_ACCEL = {"accel.linear.x": 0.0, "accel.linear.y": 0.0, "accel.angular.x": 0.0,
                 "accel.angular.y": 0.0, "accel.angular.z": 0.0}


class AccelStampedEncoder(StampedEncoder):
    """geometry_msgs/AccelStamped with a fixed frame_id: only stamp and accel.linear.z change (hot path); the
    other five components are 0.0 (:data:`UNKNOWN_ACCEL`): the model is vertical, and a transform stays finite."""

    def __init__(self, frame_id: str) -> None:
        super().__init__("geometry_msgs/msg/AccelStamped", frame_id, UNKNOWN_ACCEL)
        self._z = self.offset("accel.linear.z")

    def encode(self, sec: int, nanosec: int, z: float) -> bytes:  # type: ignore[override]
        """The message with header.stamp = (sec, nanosec) and accel.linear.z = z [m/s^2]."""
        struct.pack_into("<iI", self._buf, ENCAPSULATION, sec, nanosec)
        struct.pack_into("<d", self._buf, self._z, z)
        return bytes(self._buf)

    def encode_many(self, stamps_ns: np.ndarray, z: np.ndarray) -> list[bytes]:  # type: ignore[override]
        """One message per sample; stamps_ns (N,) int64, z (N,) float64."""
        return super().encode_many(stamps_ns, {"accel.linear.z": z})
